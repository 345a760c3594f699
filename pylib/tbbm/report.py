# SPDX-License-Identifier: GPL-2.0-only
"""Figures and a Markdown report from a finished run folder (the paper's
Figs 13, 17 and 18 so far, and where the energy went: the ledger of compute tbbm/energy),
written into ``<run>/report/``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .analysis import ENERGY_TERMS, EnergyLedger, EnergyPartition, Run
from .layout import BOND_COLUMNS
from .scenarios import IMPACT_NUMBERS


def _plt():
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return plt


def figures(run: Run, outdir: Path, rose_time: float | None = None) -> dict[str, Path]:
    """PNG figures; returns name -> path.  `rose_time`: the time after first contact of the
    force rose (the nearest per-bond dump; None: every per-bond dump)."""
    plt = _plt()
    outdir.mkdir(parents=True, exist_ok=True)
    th = run.thermo()
    t_ms = (th["Step"] * run.dt - run.t0) * 1e3
    made = {}

    ser = run.series()
    ts = ser["t"] * 1e3
    fig, ax = plt.subplots(2, 3, figsize=(13, 6.4))
    ax[0, 0].plot(ts, ser["damage"], "o-", ms=3)
    ax[0, 0].set(xlabel="time after first contact (ms)", ylabel="mean damage ratio", title="damage (Fig 13a)")
    ax[0, 1].plot(t_ms, run.column("kinetic") * 1e3)
    ax[0, 1].set(xlabel="time after first contact (ms)", ylabel="translational kinetic energy (mJ)",
                 title="translational energy (Fig 13b)")
    ax[0, 2].plot(ts, ser["vz"], label="mean vertical velocity")
    ax[0, 2].plot(ts, ser["vh"], label="mean horizontal speed")
    ax[0, 2].set(xlabel="time after first contact (ms)", ylabel="m/s", title="velocities (Fig 13d)")
    ax[0, 2].legend()
    ax[1, 0].plot(ts, ser["z_com"] * 1e3)
    ax[1, 0].set(xlabel="time after first contact (ms)", ylabel="centre of mass height (mm)", title="Fig 13e")
    rate = np.gradient(ser["damage"], ser["t"]) if len(ts) > 2 else np.zeros_like(ts)
    ax[1, 1].plot(ser["displacement"] * 1e3, rate, "o-", ms=3)
    ax[1, 1].set(xlabel="displacement of the centre of mass (mm)", ylabel="damage rate (1/s)", title="Fig 14")
    ax[1, 2].plot(t_ms, run.column("rotational") * 1e6, color="tab:orange")
    ax[1, 2].set(xlabel="time after first contact (ms)", ylabel="rotational kinetic energy (uJ)",
                 title="rotational energy (Fig 13c)")
    fig.tight_layout()
    made["damage_energy"] = outdir / "damage_energy.png"
    fig.savefig(made["damage_energy"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    ax[0].plot(t_ms, run.column("broken_tension"), label="tension")
    ax[0].plot(t_ms, run.column("broken_shear"), label="shear")
    ax[0].plot(t_ms, run.column("broken_compression"), label="compression")
    ax[0].set(xlabel="time after first contact (ms)", ylabel="broken bonds", title="failures by mode (Fig 17)")
    ax[0].legend()
    ax[1].plot(t_ms, run.column("near_tensile"), label="above 80 % of tensile strength")
    ax[1].plot(t_ms, run.column("near_shear"), label="above 80 % of shear strength")
    ax[1].set(xlabel="time after first contact (ms)", ylabel="intact bonds", title="highly loaded bonds (Fig 18)")
    ax[1].legend()
    fig.tight_layout()
    made["bonds"] = outdir / "bonds.png"
    fig.savefig(made["bonds"], dpi=120)
    plt.close(fig)

    if run.energy():
        made["energy"] = energy_figure(run, outdir / "energy.png")
    made["fields"] = fields_figure(run, outdir / "fields.png")
    made["force_rose"] = force_rose_figure(run, outdir / "force_rose.png", rose_time)
    made["fragments"] = fragment_figure(run, outdir / "fragments.png")
    from .export import bond_network, damage_snapshots, write_vtk  # noqa: PLC0415

    made["snapshots"] = damage_snapshots(run, outdir / "snapshots.png")
    made["bond_network"] = bond_network(run, outdir / "bond_network.png")
    write_vtk(run, outdir)
    return made


def fragment_figure(run: Run, path: Path) -> Path:
    """Fragment size distribution by mass: cumulative mass fraction finer than a fragment's
    equivalent diameter, relative to the parent's (t10 is the value at 1/10)."""
    plt = _plt()
    fr = run.fragments()
    rel = np.sort((fr.masses / fr.total_mass) ** (1.0 / 3.0))    # equivalent diameter / parent's
    mass = np.sort(fr.masses / fr.total_mass)
    cum = np.cumsum(mass)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.step(rel, cum, where="post")
    ax.axvline(0.1, color="grey", ls=":", label=f"t10 = {fr.t10():.3f}")
    ax.set(xscale="log", xlabel="fragment size / agglomerate size (equivalent diameters)",
           ylabel="cumulative mass fraction", title=f"{fr.count} fragments")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def rose_snapshots(run: Run, rose_time: float | None = None) -> list[tuple[float, np.ndarray]]:
    """The per-bond dumps of the force rose: the one nearest `rose_time` after first contact
    (the paper's Fig 19 is at 0.26 ms), or all with None."""
    snaps = run.bond_snapshots()
    if rose_time is None or not snaps:
        return snaps
    k = int(np.argmin([abs(t - rose_time) for t, _ in snaps]))
    return [snaps[k]]


def force_rose_figure(run: Run, path: Path, rose_time: float | None = None) -> Path:
    """Fig 19: mean tensile and compressive force of the intact bonds by the elevation of their
    axis from the plane (0: horizontal, 90 deg: vertical), for the per-bond dump nearest
    `rose_time` after first contact (None: every per-bond dump)."""
    from .analysis import elevation_rose  # noqa: PLC0415

    plt = _plt()
    snaps = rose_snapshots(run, rose_time)
    fig, axes = plt.subplots(1, len(snaps), figsize=(max(5.0, 3.4 * len(snaps)), 3.6), squeeze=False,
                             subplot_kw={"projection": "polar"})
    for ax, (t, a) in zip(axes[0], snaps):
        col = BOND_COLUMNS.index
        intact = a[:, col("state")] == 0
        centres, mt, mc = elevation_rose(a[intact][:, col("nx"):col("nz") + 1], a[intact][:, col("N")])
        width = 0.5 * np.pi / len(centres)
        ax.bar(centres, mt, width=width, color="tab:red", alpha=0.7, label="tension")
        ax.bar(centres, mc, width=width, color="tab:blue", alpha=0.5, label="compression")
        ax.set_thetamin(0)
        ax.set_thetamax(90)
        ax.set_title(f"t = {t * 1e3:.3f} ms", fontsize=9)
        ax.tick_params(labelsize=7)
    axes[0][0].legend(loc="upper right", fontsize=7)
    fig.suptitle("mean bond force (N) by elevation of the bond axis from the plane (Fig 19)", fontsize=10)
    fig.subplots_adjust(left=0.04, right=0.98, bottom=0.08, top=0.8, wspace=0.35)    # tight_layout: slow on polar axes
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fields_figure(run: Run, path: Path, t_stress: float = 0.26e-3) -> Path:
    """Fig 20: coarse-grained damage (last frame) and maximum principal stress (the frame nearest
    `t_stress` after contact) on the vertical plane through the agglomerate's centre."""
    from .fields import coarse_grain, max_principal  # noqa: PLC0415

    plt = _plt()
    cols = ("radius", "damage", "sxx", "syy", "szz", "sxy", "sxz", "syz")
    frames = list(run.frames(cols))
    t_all = np.array([f[0] for f in frames])
    last = frames[-1]
    near = frames[int(np.argmin(np.abs(t_all - t_stress)))]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.2))
    for k, (fr, title) in enumerate(((last, "damage ratio"), (near, "max principal stress (MPa)"))):
        t, x, c = fr
        width = 1.5 * 2 * float(np.mean(c["radius"]))
        centre = x.mean(axis=0)
        if k == 0:
            f = coarse_grain(x, c["damage"], width, centre, normal_axis=1, normalise="average", n=61)
            img = f.values
        else:
            s6 = np.column_stack([c[n] for n in cols[2:]])
            f = coarse_grain(x, s6, width, centre, normal_axis=1, n=61)
            img = max_principal(f.values) / 1e6
        im = ax[k].imshow(img, origin="lower", extent=[f.u[0] * 1e3, f.u[-1] * 1e3, f.v[0] * 1e3, f.v[-1] * 1e3],
                          cmap="viridis" if k == 0 else "coolwarm")
        fig.colorbar(im, ax=ax[k])
        ax[k].set(xlabel="x (mm)", ylabel="z (mm)", title=f"{title}, t = {t * 1e3:.3f} ms")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


#: the ledger's terms as the report names them
ENERGY_LABELS = {
    "ke_trans": "translational kinetic", "ke_rot": "rotational kinetic", "bond_elastic": "bonds, elastic",
    "contact_normal_elastic": "contacts, normal elastic", "contact_tangential_elastic": "contacts, tangential elastic",
    "wall_normal_elastic": "wall, normal elastic", "wall_tangential_elastic": "wall, tangential elastic",
    "damping_normal": "contacts, normal damping", "damping_tangential": "contacts, tangential damping",
    "sliding": "contacts, sliding", "rolling": "contacts, rolling friction",
    "wall_damping_normal": "wall, normal damping", "wall_damping_tangential": "wall, tangential damping",
    "wall_sliding": "wall, sliding", "wall_rolling": "wall, rolling friction",
    "released_at_failure": "released by failing bonds", "appeared_at_handover": "appeared at hand-over",
    "work_gravity": "work of gravity", "work_walls": "work of moving walls", "work_other": "work of other loads",
    "start_energy": "start energy (kinetic + elastic)", "residual": "residual (integration error)",
}
#: the bands of the energy figure, bottom up: (label, terms, tab20 colour); kinetic blue, elastic
#: green, damping orange and red, friction purple and pink, released brown
ENERGY_BANDS = (
    ("translational kinetic", ("ke_trans",), 0), ("rotational kinetic", ("ke_rot",), 1),
    ("bonds, elastic", ("bond_elastic",), 4),
    ("contacts, elastic", ("contact_normal_elastic", "contact_tangential_elastic"), 5),
    ("wall, elastic", ("wall_normal_elastic", "wall_tangential_elastic"), 16),
    ("contacts, normal damping", ("damping_normal",), 2), ("contacts, tangential damping", ("damping_tangential",), 3),
    ("wall, normal damping", ("wall_damping_normal",), 6), ("wall, tangential damping", ("wall_damping_tangential",), 7),
    ("contacts, sliding", ("sliding",), 8), ("contacts, rolling", ("rolling",), 9),
    ("wall, sliding", ("wall_sliding",), 12), ("wall, rolling", ("wall_rolling",), 13),
    ("released by failing bonds", ("released_at_failure",), 10),
)
#: the inputs, drawn as a line over the bands
ENERGY_INPUTS = ("start_energy", "appeared_at_handover", "work_gravity", "work_walls", "work_other")


def energy_figure(run: Run, path: Path) -> Path:
    """Where the energy goes (mJ against the time after first contact): the ledger's terms as
    stacked bands (a term below zero, sliding that the ledger books negative, is stacked downward
    from zero, hatched), the inputs (start energy + appeared at hand-over + external work) as a
    dashed line; beside it the residual as % of the initial kinetic energy.  With several impacts
    each has its own ledger from its relaunch (dotted lines)."""
    plt = _plt()
    colours = plt.get_cmap("tab20").colors
    impacts = run.energy()

    def joined(names: tuple[str, ...]) -> np.ndarray:    # mJ, the impacts one after the other
        return np.concatenate([led.sum(names) for led in impacts]) * 1e3

    t = np.concatenate([led.step * run.dt - run.t0 for led in impacts]) * 1e3
    fig, (ax, ax_r) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [2.3, 1]})
    bands = [joined(names) for _, names, _ in ENERGY_BANDS]
    cols = [colours[c] for _, _, c in ENERGY_BANDS]
    ax.stackplot(t, [np.maximum(b, 0.0) for b in bands], colors=cols, labels=[b[0] for b in ENERGY_BANDS])
    ax.stackplot(t, [np.minimum(b, 0.0) for b in bands], colors=cols, hatch="//", edgecolor="white", lw=0)
    ax.plot(t, joined(ENERGY_INPUTS), "k--", lw=1.2, label="in: start + appeared at hand-over + work")
    notes = []    # the inputs of each impact, under the figure
    for k, led in enumerate(impacts):
        if k:
            ax.axvline(t[sum(len(x) for x in impacts[:k])], color="k", ls=":", lw=0.8)
        p = led.partition()
        notes.append((f"impact {k + 1}: " if len(impacts) > 1 else "")
                     + f"start {led['start_energy'][0] * 1e3:.4g} mJ (kinetic {p.initial_kinetic * 1e3:.4g}); "
                     f"work {p.work * 1e3:.3g} mJ (gravity {led['work_gravity'][-1] * 1e3:.3g}, walls "
                     f"{led['work_walls'][-1] * 1e3:.3g}, other {led['work_other'][-1] * 1e3:.3g}); "
                     f"appeared at hand-over {p.appeared * 1e3:.4g} mJ")
    fig.text(0.01, 0.01, "\n".join(notes), va="bottom", fontsize=7.5)
    ax.set(xlabel="time after first contact (ms)", ylabel="energy (mJ)", title="where the energy goes")
    ax.legend(fontsize=6.5, loc="center left", bbox_to_anchor=(1.0, 0.5))
    for k, led in enumerate(impacts):
        tk = (led.step * run.dt - run.t0) * 1e3
        ax_r.plot(tk, 100 * led["residual"] / led.initial_kinetic, color="k", lw=1,
                  label="residual" if k == 0 else None)
    ax_r.axhline(0, color="0.6", lw=0.5)
    ax_r.set(xlabel="time after first contact (ms)", ylabel="% of the initial kinetic energy",
             title="residual (integration error)")
    fig.tight_layout(rect=(0, 0.035 * len(notes), 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def energy_partition(run: Run) -> EnergyPartition | None:
    """The run's energy partition at the end, summed over its impacts (None without a ledger)."""
    impacts = run.energy()
    return sum((led.partition() for led in impacts[1:]), impacts[0].partition()) if impacts else None


def sliding_note(led: EnergyLedger) -> str:
    """A sentence on sliding booked negative by more than 1 % of the initial kinetic energy ("" if
    not): sliding also carries the tangential springs' energy change as their stiffness follows the
    overlap, which can release energy in contacts that stick (docs/energy.md)."""
    k0 = led.initial_kinetic
    sliding = led.sum(("sliding", "wall_sliding"))[-1]
    if sliding >= -0.01 * k0:
        return ""
    tangential = led.sum(("damping_tangential", "sliding", "wall_damping_tangential", "wall_sliding"))[-1]
    return (f"Sliding is booked negative ({100 * sliding / k0:.1f} % of the initial kinetic energy): it also "
            "carries the tangential springs' energy change as their stiffness follows the overlap at a fixed "
            "stretch, which contacts that stick can give back. Tangential damping and sliding together, "
            f"{100 * tangential / k0:.1f} %, are what the tangential forces dissipated.")


def energy_lines(run: Run) -> list[str]:
    """The report's energy section: the figure and the ledger at the end of each impact, J and %
    of the impact's initial kinetic energy (lines of Markdown; [] for a run without a ledger)."""
    impacts = run.energy()
    if not impacts:
        return []
    several = len(impacts) > 1
    head = "| term | " + " | ".join(f"{'impact ' + str(k + 1) + ': ' if several else ''}J | %"
                                     for k in range(len(impacts))) + " |"
    lines = ["## Energy", "",
             "The ledger of `compute tbbm/energy` (docs/compute_tbbm_energy.md): kinetic and elastic energy "
             "now, energy dissipated and released since the start, against the start energy, the energy "
             "that appeared at hand-over and the external work; the residual is what the integration does not "
             "keep. In the table, % of the impact's initial kinetic energy"
             + (" (each impact from its relaunch)" if several else "") + ".", "",
             "![energy](energy.png)", "", head, "|---|" + "---:|---:|" * len(impacts)]
    terms = tuple(ENERGY_TERMS)
    groups = (("at the start", ("start_energy",)), ("now", terms[:7]), ("dissipated", terms[7:15]),
              ("released and appeared", terms[15:17]), ("external work", terms[17:20]), ("balance", ("residual",)))
    for group, names in groups:
        for name in names:
            cells = [f"{led[name][-1]:.6g} | {100 * led[name][-1] / led.initial_kinetic:.3f}" for led in impacts]
            lines.append(f"| {group}: {ENERGY_LABELS[name]} | " + " | ".join(cells) + " |")
    parts = [led.partition() for led in impacts]
    lines.append("| initial kinetic energy | " + " | ".join(f"{p.initial_kinetic:.6g} | 100" for p in parts) + " |")
    lines.append("| closure: residual / start energy, at the end (largest over the run) | "
                 + " | ".join(f"{led.closure[-1]:.3g} ({np.abs(led.closure).max():.3g}) |" for led in impacts) + " |")
    for k, led in enumerate(impacts):
        note = sliding_note(led)
        if note:
            lines += ["", (f"Impact {k + 1}: " if several else "") + note]
    return lines + [""]


def _peak(t: np.ndarray, v: np.ndarray, fmt: str, scale: float = 1.0, absolute: bool = False, unit: str = "") -> str:
    """'<peak> <unit> at t = <time> ms' of a series (the largest |v| with `absolute`)."""
    if not len(v):
        return "none"
    k = int(np.argmax(np.abs(v) if absolute else v))
    return f"{v[k] * scale:{fmt}}{' ' + unit if unit else ''} at t = {t[k] * 1e3:.4f} ms"


def headline(run: Run) -> list[tuple[str, str]]:
    """The report's table: (quantity, value) rows.  The two damage measures are named: the bond
    damage (broken / created bonds, of the whole agglomerate) and the mean particle damage ratio
    (each particle's broken / initial bonds, averaged over particles: Fig 13a)."""
    th = run.thermo()
    b = run.final_bonds()
    fr = run.fragments()
    brk = run.breaks()
    s = run.params["scenario"]
    n_bonds = len(b.id_a)
    modes = {m: int((b.state == k).sum()) for k, m in ((1, "tension"), (2, "shear"), (3, "compression"), (4, "flip"))}
    t = th["Step"] * run.dt - run.t0
    td, dmg = run.damage()
    rows = [("run", run.describe_partial())] if run.partial else []
    rows += [
        ("impact", f"{s['velocity']} m/s at {s['angle']} deg"),
        ("simulated time after first contact",
         f"{((run.last_frame_step if run.partial else th['Step'][-1]) * run.dt - run.t0) * 1e3:.3f} ms"),
        ("bonds created", f"{n_bonds}"),
        ("broken bonds: tension / shear / compression / flip",
         f"{modes['tension']} / {modes['shear']} / {modes['compression']} / {modes['flip']}"),
        ("bond damage (broken / created bonds)", f"{(n_bonds - int(b.intact.sum())) / max(n_bonds, 1):.4f}"),
        ("mean particle damage ratio at the end (Fig 13a: per particle broken / initial bonds, averaged)",
         f"{dmg[-1]:.4f}" if len(dmg) else "none"),
        ("first failure after contact", f"{(brk.time.min() - run.t0) * 1e6:.2f} us" if len(brk) else "none"),
        ("peak bonds above 80 % of tensile strength", _peak(t, run.column("near_tensile"), ".0f")),
        ("peak bonds above 80 % of shear strength", _peak(t, run.column("near_shear"), ".0f")),
        ("peak wall force (normal)", _peak(t, run.column("wall_force_z"), ".4g", absolute=True, unit="N")),
        ("peak rotational kinetic energy", _peak(t, run.column("rotational"), ".4g", 1e6, unit="uJ")),
    ]
    if len(td) > 1:    # between frames: the rate over each dump interval, at its middle
        rate = np.diff(dmg) / np.diff(td)
        rows.append(("peak rate of the mean particle damage ratio (over a dump interval, at its middle)",
                     _peak(0.5 * (td[1:] + td[:-1]), rate, ".4g", unit="1/s")))
    rows += [
        ("fragments (intact-bond clusters)", f"{fr.count}"),
        ("largest survived cluster (mass fraction)", f"{fr.largest_fraction:.4f}"),
        ("t10 (mass fraction below 1/10 of the parent size)", f"{fr.t10():.4f}"),
        ("translational kinetic energy: start / end", f"{run.column('kinetic')[0] * 1e3:.3f} / {run.column('kinetic')[-1] * 1e3:.3f} mJ"),
    ]
    z = run.fracture_zone()
    rows += [
        ("fracture zone (particle damage >= 0.1): particles, mean particle damage", f"{z.count}, {z.mean_damage:.3f}"),
        ("fracture zone in the initial coordinates (Fig 12): height / base radius / cone half-angle",
         f"{z.height * 1e3:.2f} mm / {z.base_radius * 1e3:.2f} mm / {z.half_angle:.1f} deg"),
    ]
    return rows


def write_series_csv(run: Run, outdir: Path) -> list[Path]:
    """The time series as CSV: `thermo.csv` (every thermo row: time after first contact, energies,
    bond counts, wall force) and `frames.csv` (every atom-dump frame: the Fig 13 series)."""
    th = run.thermo()
    t = th["Step"] * run.dt - run.t0
    names = {"kinetic": "translational_ke_J", "rotational": "rotational_ke_J", "intact": "intact_bonds",
             "broken_tension": "broken_tension", "broken_shear": "broken_shear",
             "broken_compression": "broken_compression", "near_tensile": "near_tensile_strength",
             "near_shear": "near_shear_strength", "wall_force_z": "wall_force_z_N"}
    cols = [k for k in names if run.scene.THERMO.get(k) in th]
    a = np.column_stack([t, th["Step"]] + [run.column(k) for k in cols])
    p1 = outdir / "thermo.csv"
    np.savetxt(p1, a, delimiter=",", header=",".join(["time_s", "step"] + [names[k] for k in cols]), comments="",
               fmt="%.10g")
    ser = run.series()
    keys = ("t", "damage", "vz", "vh", "z_com", "displacement")
    heads = ("time_s", "mean_particle_damage", "mean_vz_m_s", "mean_horizontal_speed_m_s", "z_com_m",
             "displacement_m")
    p2 = outdir / "frames.csv"
    np.savetxt(p2, np.column_stack([ser[k] for k in keys]), delimiter=",", header=",".join(heads), comments="",
               fmt="%.10g")
    return [p1, p2]


#: the numbers of `numbers` a sweep compares, with what each is (the impact's)
NUMBERS = IMPACT_NUMBERS
#: the energy partition at the end (EnergyPartition, summed over impacts), in `numbers` of a run
#: with a ledger: each as % of the initial kinetic energy
ENERGY_NUMBERS = {
    "energy_damping_pct": "dissipated by damping",
    "energy_friction_pct": "dissipated by friction (sliding, rolling)",
    "energy_released_pct": "released by failing bonds",
    "energy_kinetic_pct": "kinetic energy left",
    "energy_appeared_pct": "appeared at hand-over",
    "energy_residual_pct": "residual",
}


def numbers(run: Run) -> dict[str, float]:
    """The run's outcome as numbers (keys and meanings: NUMBERS), for analysis.json and sweeps."""
    th = run.thermo()
    b = run.final_bonds()
    fr = run.fragments()
    brk = run.breaks()
    _, dmg = run.damage()
    t = th["Step"] * run.dt - run.t0
    created = len(b.id_a)
    out = {
        "bonds_created": float(created),
        "broken_bonds": float(created - int(b.intact.sum())),
        "broken_tension": float((b.state == 1).sum()),
        "broken_shear": float((b.state == 2).sum()),
        "broken_compression": float((b.state == 3).sum()),
        "bond_damage": (created - int(b.intact.sum())) / max(created, 1),
        "particle_damage": float(dmg[-1]) if len(dmg) else 0.0,
        "first_failure_us": float((brk.time.min() - run.t0) * 1e6) if len(brk) else float("nan"),
        "peak_near_tensile": float(run.column("near_tensile").max()),
        "peak_near_tensile_t_ms": float(t[int(np.argmax(run.column("near_tensile")))] * 1e3),
        "peak_wall_force_N": float(np.abs(run.column("wall_force_z")).max()),
        "peak_wall_force_t_ms": float(t[int(np.argmax(np.abs(run.column("wall_force_z"))))] * 1e3),
        "fragments": float(fr.count),
        "largest_fraction": fr.largest_fraction,
        "t10": fr.t10(),
        "ke_end_mJ": float(run.column("kinetic")[-1] * 1e3),
    }
    part = energy_partition(run)
    if part is not None:
        pct = part.percent()
        out.update({key: pct[key.split("_")[1]] for key in ENERGY_NUMBERS})
    return out


def parameter_lines(run: Run) -> list[str]:
    """The report's last section: every parameter of the run (params.json) with its unit."""
    from .overrides import flatten  # noqa: PLC0415
    from .scene import PARAMETER_UNITS  # noqa: PLC0415

    p = run.params
    values = p.get("values") or flatten(p["scenario"])
    asked = p.get("overrides") or {}
    lines = ["## Parameters", "",
             f"packing seed {p.get('packing_seed', p.get('packing', {}).get('seed'))}, strength seed "
             f"{p.get('strength_seed', p['scenario']['bonds']['seed'])}; time step {p['timestep']:.6g} s, "
             f"{p['steps']} steps" + (f"; set for this run: "
                                      + ", ".join(f"`{k}={v}`" for k, v in asked.items()) if asked else ""),
             *([f"packing read from `{p['packing_source']}`"] if p.get("packing_source") else []),
             "", "| parameter | value | unit |", "|---|---|---|"]
    for k, v in values.items():
        unit = "" if isinstance(v, (str, bool)) or v is None else PARAMETER_UNITS.get(k.rsplit(".", 1)[-1], "")
        lines.append(f"| {k} | {v!r} | {unit} |" if isinstance(v, str) else f"| {k} | {v} | {unit} |")
    return lines


def impact_sections(run: Run, figs: dict[str, Path], rose_time: float | None) -> list[str]:
    """The impact report's lines after its headline and main figure."""
    csvs = write_series_csv(run, figs["damage_energy"].parent)
    roses = rose_snapshots(run, rose_time)
    lines = ["Time series: " + " and ".join(f"`{p.name}`" for p in csvs) + " (CSV). Force rose (by elevation "
             "of the bond axis from the plane) at t = " + ", ".join(f"{t * 1e3:.4f}" for t, _ in roses) + " ms"
             + (f" (the per-bond dump nearest the {rose_time * 1e3:.4g} ms asked for)" if rose_time is not None
                else "") + ".", ""]
    if rose_time is not None and roses and abs(roses[0][0] - rose_time) > 0.01 * max(abs(rose_time), 1e-4):
        lines[-2] += (f" **The nearest per-bond dump is {abs(roses[0][0] - rose_time) * 1e3:.4g} ms from the time "
                      f"asked for**: per-bond dumps are every bond_dump_every = "
                      f"{run.params['scenario']['bond_dump_every']:g} s (rounded to atom dumps, counted from the "
                      "start, not from first contact); rerun with smaller ones "
                      "(e.g. `--set dump_every=2e-5 --set bond_dump_every=2e-5`) "
                      "for a rose closer to it.")
    lines += [f"![{name}]({p.name})" for name, p in list(figs.items())[1:] if name != "energy"]
    lines += ["", "3D: `particles.vtk` (radius, damage) and `bonds.vtk` (state per bond) open in ParaView and "
              "OVITO.", ""]
    return lines + energy_lines(run)


def write_report(run_dir: str | Path, partial: bool = True, rose_time: float | None = None) -> Path:
    """`<run>/report/report.md`: the headline numbers and the main figure first, then the scene's
    other figures and sections, the parameters (with units) last.  An interrupted run (with
    `partial`) is reported up to its last complete frame, marked partial in the title."""
    run = Run.open(run_dir, partial=partial)
    scene = run.scene
    options = {"rose_time": rose_time}
    outdir = run.path / "report"
    figs = scene.figures(run, outdir, options)
    rows = scene.headline(run)
    fr = run.fragments()
    lines = [f"# tbbm {scene.name} report: {run.path.name}" + (" (partial)" if run.partial else ""), "",
             f"{scene.title[0].upper()}{scene.title[1:]}.", ""]
    if run.partial:
        lines += [f"**{run.describe_partial()}.**", ""]
    lines += ["## Results", "", "| quantity | value |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in rows if k != "run"]
    main, path = next(iter(figs.items()))
    lines += ["", f"![{main}]({path.name})", ""]
    lines += scene.report_sections(run, figs, options)
    lines += [""] + parameter_lines(run) + [""]
    report = outdir / "report.md"
    report.write_text("\n".join(lines))
    np.savetxt(outdir / "fragment_masses.txt", fr.masses, header="fragment masses (kg), largest first")
    return report
