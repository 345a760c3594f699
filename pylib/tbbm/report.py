"""Figures and a Markdown report from a finished run folder (the paper's
Figs 13, 17 and 18 so far), written into ``<run>/report/``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .analysis import Run


def _plt():
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return plt


def figures(run: Run, outdir: Path) -> dict[str, Path]:
    """PNG figures; returns name -> path."""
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
    ax[0, 1].plot(t_ms, th["KinEng"] * 1e3, label="translational")
    ax[0, 1].plot(t_ms, th["c_rot"] * 1e3, label="rotational")
    ax[0, 1].set(xlabel="time after first contact (ms)", ylabel="kinetic energy (mJ)", title="energies (Fig 13b-c)")
    ax[0, 1].legend()
    ax[0, 2].plot(ts, ser["vz"], label="mean vertical velocity")
    ax[0, 2].plot(ts, ser["vh"], label="mean horizontal speed")
    ax[0, 2].set(xlabel="time after first contact (ms)", ylabel="m/s", title="velocities (Fig 13d)")
    ax[0, 2].legend()
    ax[1, 0].plot(ts, ser["z_com"] * 1e3)
    ax[1, 0].set(xlabel="time after first contact (ms)", ylabel="centre of mass height (mm)", title="Fig 13e")
    rate = np.gradient(ser["damage"], ser["t"]) if len(ts) > 2 else np.zeros_like(ts)
    ax[1, 1].plot(ser["displacement"] * 1e3, rate, "o-", ms=3)
    ax[1, 1].set(xlabel="displacement of the centre of mass (mm)", ylabel="damage rate (1/s)", title="Fig 14")
    ax[1, 2].axis("off")
    fig.tight_layout()
    made["damage_energy"] = outdir / "damage_energy.png"
    fig.savefig(made["damage_energy"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    ax[0].plot(t_ms, th["c_bonds[2]"], label="tension")
    ax[0].plot(t_ms, th["c_bonds[3]"], label="shear")
    ax[0].plot(t_ms, th["c_bonds[4]"], label="compression")
    ax[0].set(xlabel="time after first contact (ms)", ylabel="broken bonds", title="failures by mode (Fig 17)")
    ax[0].legend()
    ax[1].plot(t_ms, th["c_bonds[5]"], label="above 80 % of tensile strength")
    ax[1].plot(t_ms, th["c_bonds[6]"], label="above 80 % of shear strength")
    ax[1].set(xlabel="time after first contact (ms)", ylabel="intact bonds", title="highly loaded bonds (Fig 18)")
    ax[1].legend()
    fig.tight_layout()
    made["bonds"] = outdir / "bonds.png"
    fig.savefig(made["bonds"], dpi=120)
    plt.close(fig)

    made["fields"] = fields_figure(run, outdir / "fields.png")
    made["force_rose"] = force_rose_figure(run, outdir / "force_rose.png")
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


def force_rose_figure(run: Run, path: Path) -> Path:
    """Fig 19: mean tensile and compressive bond force by axis orientation (x-z plane), for the
    per-bond dumps of the run."""
    from .analysis import force_rose  # noqa: PLC0415

    plt = _plt()
    snaps = run.bond_snapshots()
    fig, axes = plt.subplots(1, len(snaps), figsize=(3.2 * len(snaps), 3.4), squeeze=False,
                             subplot_kw={"projection": "polar"})
    for ax, (t, a) in zip(axes[0], snaps):
        intact = a[:, 13] == 0
        centres, mt, mc = force_rose(a[intact][:, 14:17], a[intact][:, 3])
        width = np.pi / len(centres)
        for off in (0.0, np.pi):    # a bond axis and its opposite
            ax.bar(centres + off, mt, width=width, color="tab:red", alpha=0.7, label="tension" if off == 0 else None)
            ax.bar(centres + off, mc, width=width, color="tab:blue", alpha=0.5,
                   label="compression" if off == 0 else None)
        ax.set_title(f"t = {t * 1e3:.2f} ms", fontsize=9)
        ax.tick_params(labelsize=7)
    axes[0][0].legend(loc="lower left", fontsize=7)
    fig.suptitle("mean bond force (N) by axis orientation, x-z plane (Fig 19)", fontsize=10)
    fig.tight_layout()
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


def headline(run: Run) -> list[tuple[str, str]]:
    """The report's table: (quantity, value) rows."""
    th = run.thermo()
    b = run.final_bonds()
    fr = run.fragments()
    brk = run.breaks()
    s = run.params["scenario"]
    n_bonds = len(b.id_a)
    modes = {m: int((b.state == k).sum()) for k, m in ((1, "tension"), (2, "shear"), (3, "compression"), (4, "flip"))}
    peak_t = float(th["c_bonds[5]"].max())
    rows = [("run", run.describe_partial())] if run.partial else []
    rows += [
        ("impact", f"{s['velocity']} m/s at {s['angle']} deg"),
        ("simulated time after first contact",
         f"{((run.last_frame_step if run.partial else th['Step'][-1]) * run.dt - run.t0) * 1e3:.3f} ms"),
        ("bonds created", f"{n_bonds}"),
        ("broken: tension / shear / compression / flip",
         f"{modes['tension']} / {modes['shear']} / {modes['compression']} / {modes['flip']}"),
        ("damage ratio (broken / created)", f"{(n_bonds - int(b.intact.sum())) / max(n_bonds, 1):.4f}"),
        ("first failure after contact", f"{(brk.time.min() - run.t0) * 1e6:.2f} us" if len(brk) else "none"),
        ("peak bonds above 80 % of tensile strength", f"{peak_t:.0f}"),
        ("fragments (intact-bond clusters)", f"{fr.count}"),
        ("largest survived cluster (mass fraction)", f"{fr.largest_fraction:.4f}"),
        ("t10 (mass fraction below 1/10 of the parent size)", f"{fr.t10():.4f}"),
        ("kinetic energy: start / end", f"{th['KinEng'][0] * 1e3:.3f} / {th['KinEng'][-1] * 1e3:.3f} mJ"),
    ]
    z = run.fracture_zone()
    rows += [
        ("fracture zone (damage >= 0.1): particles, mean damage", f"{z.count}, {z.mean_damage:.3f}"),
        ("fracture zone: height / base radius / cone half-angle",
         f"{z.height * 1e3:.2f} mm / {z.base_radius * 1e3:.2f} mm / {z.half_angle:.1f} deg"),
    ]
    return rows


def parameter_lines(run: Run) -> list[str]:
    """The report's header: every parameter of the run (params.json), as a Markdown table."""
    from .overrides import flatten  # noqa: PLC0415

    p = run.params
    values = p.get("values") or flatten(p["scenario"])
    asked = p.get("overrides") or {}
    lines = ["## Parameters", "",
             f"packing seed {p.get('packing_seed', p.get('packing', {}).get('seed'))}, strength seed "
             f"{p.get('strength_seed', p['scenario']['bonds']['seed'])}; time step {p['timestep']:.6g} s, "
             f"{p['steps']} steps per impact" + (f"; set for this run: "
                                                  + ", ".join(f"`{k}={v}`" for k, v in asked.items()) if asked else ""),
             "", "| parameter | value |", "|---|---|"]
    lines += [f"| {k} | {v!r} |" if isinstance(v, str) else f"| {k} | {v} |" for k, v in values.items()]
    return lines


#: the numbers of `numbers` a sweep compares, with what each is
NUMBERS = {
    "bonds_created": "bonds created",
    "broken_bonds": "broken bonds (all modes)",
    "broken_tension": "broken bonds in tension",
    "broken_shear": "broken bonds in shear",
    "broken_compression": "broken bonds in compression",
    "bond_damage": "bond damage: broken / created bonds",
    "particle_damage": "mean particle damage ratio at the end (Fig 13a)",
    "first_failure_us": "first failure after contact (us)",
    "peak_near_tensile": "peak bonds above 80 % of tensile strength",
    "fragments": "fragments (intact-bond clusters)",
    "largest_fraction": "largest survived cluster (mass fraction)",
    "t10": "t10 (mass fraction below 1/10 of the parent size)",
    "ke_end_mJ": "translational kinetic energy at the end (mJ)",
}


def numbers(run: Run) -> dict[str, float]:
    """The run's outcome as numbers (keys and meanings: NUMBERS), for analysis.json and sweeps."""
    th = run.thermo()
    b = run.final_bonds()
    fr = run.fragments()
    brk = run.breaks()
    _, dmg = run.damage()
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
        "peak_near_tensile": float(th["c_bonds[5]"].max()),
        "fragments": float(fr.count),
        "largest_fraction": fr.largest_fraction,
        "t10": fr.t10(),
        "ke_end_mJ": float(th["KinEng"][-1] * 1e3),
    }
    return out


def write_report(run_dir: str | Path, partial: bool = True) -> Path:
    """`<run>/report/report.md` with the headline numbers and the figures.  An interrupted run
    (with `partial`) is reported up to its last complete frame, marked partial in the title."""
    run = Run.open(run_dir, partial=partial)
    outdir = run.path / "report"
    figs = figures(run, outdir)
    rows = headline(run)
    fr = run.fragments()
    lines = [f"# tbbm impact report: {run.path.name}" + (" (partial)" if run.partial else ""), ""]
    if run.partial:
        lines += [f"**{run.describe_partial()}.**", ""]
    lines += parameter_lines(run) + [""]
    lines += ["## Results", "", "| quantity | value |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in rows]
    lines += [""] + [f"![{name}]({p.name})" for name, p in figs.items()]
    lines += ["", "3D: `particles.vtk` (radius, damage) and `bonds.vtk` (state per bond) open in ParaView and "
              "OVITO.", ""]
    report = outdir / "report.md"
    report.write_text("\n".join(lines))
    np.savetxt(outdir / "fragment_masses.txt", fr.masses, header="fragment masses (kg), largest first")
    return report
