# SPDX-License-Identifier: GPL-2.0-only
"""Slow compression of the agglomerate between two platens (diametral crushing), the other
standard test of agglomerate strength besides the drop (Antonyuk et al. 2005, Dosta et al. 2016).

The agglomerate rests on a fixed bottom platen (``fix bottom ... tbbm/wall``, normal +z) and a top
platen (normal -z) starts ``gap`` above it and closes at ``speed``.  Time zero is the top platen's
first contact, so the platen displacement is ``speed * t``.  The run stops at ``max_strain`` of the
agglomerate's height, or once the platen force, averaged over each check interval, has fallen
below ``(1 - drop)`` of its peak after a bond broke, whichever comes first.

The default speed, 0.025 m/s, loads a 30 mm agglomerate to its peak over ~18 ms.  That it is slow
enough is measured, not assumed (docs/validation.md section 8: halving it moves the mean peak
force, work to fracture and stiffness of 5 seeds by 0.0, 0.3 and 0.8 standard errors; 0.05 m/s
moved them by 1.4 to 2.3 and the first-failure force by 25 %).  The outcome:
the force-displacement curve (both platens: their difference is printed), first-failure and peak
force, the displacement at the peak, the work to fracture (the area under the curve up to the
peak), the initial stiffness (the secant between 10 % and 40 % of the peak force on the loading
branch), broken bonds by mode against displacement, fragments, and the crack planes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from .packing import Mould, Packing, PackingParams
from .scenarios import (STOP_CHECK_EVERY, STOP_FILE, BondParams, ContactMaterial, PairOptions, bonded_agglomerate,
                        glass, steel)
from .scene import Scene, register, thermo_keywords

#: closing speeds above this are refused: the test is no longer slow (a 1.5 mm sphere's Hertz
#: contact with the platen lasts ~30 steps at 10 m/s)
SPEED_MAX = 10.0


def nominal_height(p: PackingParams) -> float:
    """The agglomerate's height along the loading axis z, before packing: the mould's (the
    sphere's diameter, the cylinder's height, the box's lz), from the count and porosity when
    no size is given (mean particle volume from d_mean and d_sd)."""
    m = p.mould()
    if m is None:
        n, phi, _ = p.fixed()
        cv2 = (p.d_sd / p.d_mean) ** 2
        m = Mould.of_volume(p.shape, n * math.pi / 6.0 * p.d_mean**3 * (1.0 + 3.0 * cv2) / (1.0 - phi))
    return m.dims[1] if m.shape == "cylinder" else m.dims[2] if m.shape == "box" else m.dims[0]


@register
@dataclass
class CrushScenario(Scene):
    """A bonded agglomerate crushed between two steel platens (see the module)."""

    speed: float = 0.025            # m/s, closing speed of the top platen (the bottom one stays)
    max_strain: float = 0.2         # stop at this platen displacement / nominal height
    drop: float = 0.5               # stop when the force has fallen by this share of its peak
    gap: float = 10e-6              # m, top platen above the agglomerate at the start
    density: float = 2650.0
    gravity: float = 0.0            # m/s^2 along -z (0: the test is slow, gravity is negligible)
    particle: ContactMaterial = field(default_factory=glass)
    platen: ContactMaterial = field(default_factory=steel)
    bonds: BondParams = field(default_factory=BondParams)
    dt_fraction: float = 0.1
    check_every: float = 0.002      # strain between stop checks (and of the force averages)
    dump_every: float = 1e-3        # simulated seconds between atom dumps
    bond_dump_every: float = 5e-3   # between per-bond dumps; rounded to atom dumps
    thermo_every: int = 200
    restart_every: float = 0.0      # crush runs are not continued: no restart files
    dumps: bool = True
    energy: bool = True
    pair: PairOptions = field(default_factory=PairOptions)
    packing: PackingParams = field(default_factory=PackingParams)

    name: ClassVar[str] = "crush"
    title: ClassVar[str] = "agglomerate crushed between two platens"
    input_file: ClassVar[str] = "in.crush"
    summary: ClassVar[str] = "crush the agglomerate slowly between two platens (force-displacement, fracture)"
    epilog: ClassVar[str] = (
        "The agglomerate between a fixed bottom platen and a top one closing at --speed (docs/crush.md): the run "
        "stops at --max-strain of its height or once the platen force fell by --drop of its peak after a bond "
        "broke. Parameters as tbbm impact: --quick, then --scenario, the flags, --set. Ctrl-C stops it cleanly "
        "(exit status 130); a crush run cannot be continued.")
    QUICK: ClassVar[dict] = {"packing.n_particles": 400, "packing.porosity": 0.45, "speed": 0.2,
                             "dump_every": 0.2e-3, "bond_dump_every": 1e-3, "thermo_every": 100}
    flags: ClassVar[tuple] = (
        ("--speed", "speed", float, f"closing speed of the top platen, m/s, in (0, {SPEED_MAX:g}] (default 0.025)"),
        ("--max-strain", "max_strain", float, "stop at this displacement / agglomerate height, (0, 0.9] (0.2)"),
        ("--drop", "drop", float, "stop when the force fell by this share of its peak, (0, 1] (0.5)"))
    length_flags: ClassVar[tuple] = ("--speed", "--max-strain")
    THERMO: ClassVar[dict] = {"time": "v_t", "displacement": "v_disp", "kinetic": "KinEng", "rotational": "c_rot",
                              "intact": "c_bonds[1]", "broken_tension": "c_bonds[2]", "broken_shear": "c_bonds[3]",
                              "broken_compression": "c_bonds[4]", "broken_flip": "c_bonds[8]",
                              "force_top": "f_top[4]", "force_bottom": "f_bottom[4]"}
    main_force: ClassVar[tuple] = ("force_top", "top platen force (N)")
    stops_on_outcome: ClassVar[bool] = True
    NUMBERS: ClassVar[dict] = {
        "peak_force_N": "peak (fracture) force (N)", "peak_displacement_um": "displacement at the peak (um)",
        "first_failure_force_N": "first-failure force (N)",
        "first_failure_displacement_um": "displacement at the first failure (um)",
        "work_to_fracture_mJ": "work to fracture (mJ)", "stiffness_N_per_m": "initial secant stiffness (N/m)",
        "platen_imbalance": "platens' largest force difference up to the peak / peak force",
        "platen_imbalance_mean": "platens' mean force difference up to the peak / peak force",
        "bonds_created": "bonds created", "broken_bonds": "broken bonds (all modes)",
        "bond_damage": "bond damage: broken / created bonds", "fragments": "fragments (intact-bond clusters)",
        "largest_fraction": "largest fragment (mass fraction)"}
    SHOWN: ClassVar[tuple] = ("peak_force_N", "peak_displacement_um", "work_to_fracture_mJ", "stiffness_N_per_m",
                              "bond_damage", "largest_fraction")

    def __post_init__(self) -> None:
        if not 0 < self.speed <= SPEED_MAX:
            raise ValueError(f"CrushScenario: speed must be > 0 and at most {SPEED_MAX:g} m/s, got {self.speed}")
        if not 0 < self.max_strain <= 0.9:
            raise ValueError(f"CrushScenario: max_strain must be in (0, 0.9], got {self.max_strain}")
        if not 0 < self.drop <= 1:
            raise ValueError(f"CrushScenario: drop must be in (0, 1], got {self.drop}")
        if not 0 <= self.gap < math.inf:
            raise ValueError(f"CrushScenario: gap must be finite and >= 0 m, got {self.gap}")
        if not 0 < self.density < math.inf:
            raise ValueError(f"CrushScenario: density must be finite and > 0 kg/m^3, got {self.density}")
        if not abs(self.gravity) < math.inf:
            raise ValueError(f"CrushScenario: gravity must be finite (m/s^2), got {self.gravity}")
        if not 0 < self.check_every <= self.max_strain:
            raise ValueError(f"CrushScenario: check_every must be in (0, max_strain = {self.max_strain}], got "
                             f"{self.check_every}")
        if not 0 < self.dump_every < math.inf or not 0 < self.bond_dump_every < math.inf:
            raise ValueError("CrushScenario: dump_every and bond_dump_every must be finite and > 0 s")
        if not 0 < self.dt_fraction <= 1:
            raise ValueError(f"CrushScenario: dt_fraction must be in (0, 1], got {self.dt_fraction}")
        if isinstance(self.thermo_every, bool) or not (isinstance(self.thermo_every, int) and self.thermo_every >= 1):
            raise ValueError(f"CrushScenario: thermo_every must be an integer >= 1 (steps), got {self.thermo_every}")
        if self.restart_every != 0:
            raise ValueError("CrushScenario: restart_every must be 0: a crush run cannot be continued")
        if not isinstance(self.energy, bool):
            raise ValueError(f"CrushScenario: energy must be yes or no (a bool), got {self.energy!r}")

    # --- time ------------------------------------------------------------------------------
    def height(self) -> float:
        """The agglomerate's height before it is placed (`nominal_height`); the input uses the
        placed one."""
        return nominal_height(self.packing)

    def max_displacement(self, height: float | None = None) -> float:
        return self.max_strain * (self.height() if height is None else height)

    def time_origin(self) -> float:
        return self.gap / self.speed

    def simulated_time(self, height: float | None = None) -> float:
        return self.time_origin() + self.max_displacement(height) / self.speed

    def check_steps(self, dt: float, height: float | None = None) -> int:
        """Steps between stop checks: `check_every` of the height, a whole number of thermo rows."""
        h = self.height() if height is None else height
        n = max(1, int(round(self.check_every * h / self.speed / dt)))
        return int(math.ceil(n / self.thermo_every)) * self.thermo_every

    def steps(self, dt: float, height: float | None = None) -> int:
        """The most steps: to `max_strain` of `height` (default: the nominal one), a whole number
        of check intervals."""
        k = self.check_steps(dt, height)
        return int(math.ceil(self.simulated_time(height) / dt / k)) * k

    # --- input -----------------------------------------------------------------------------
    def place(self, packing: Packing) -> np.ndarray:
        """Centred in x, y; the lowest sphere touches the bottom platen z = 0."""
        x = packing.positions - packing.positions.mean(axis=0)
        x[:, 2] -= (x[:, 2] - packing.radii).min()
        return x

    def box(self, x: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """From the bottom platen z = 0 (or the lowest sphere's round-off below it) up."""
        b = super().box(x, radii)
        b[2, 0] = min(0.0, float((x[:, 2] - radii).min()))
        return b

    def render_extra(self, x: np.ndarray, radii: np.ndarray) -> dict:
        return {"top": float((x[:, 2] + radii).max())}

    def render(self, data_file: str, dt: float, steps: int | str | None = None, top: float | None = None) -> str:
        """The input.  `top`: the top of the placed agglomerate (the highest sphere's top, from
        `render_extra`); the top platen starts `gap` above it."""
        if top is None:
            raise ValueError("CrushScenario.render needs the top of the placed agglomerate (top=...)")
        n = self.steps(dt, top) if steps is None else steps if isinstance(steps, str) else int(steps)
        chunk = self.check_steps(dt, top) if isinstance(n, str) else min(self.check_steps(dt, top), n)
        t0 = self.time_origin()
        dump_steps = self.dump_steps(dt)
        bond_steps = dump_steps * max(1, int(round(self.bond_dump_every / self.dump_every)))
        energy = "compute energy all tbbm/energy\n" if self.energy else ""
        dumps = f"""compute breaks all tbbm/breaks
dump atoms all custom {dump_steps} atoms.dump id type radius x y z vx vy vz omegax omegay omegaz c_dmg[1] c_dmg[2] c_dmg[3]
dump_modify atoms sort id format float %.17g colname c_dmg[1] damage colname c_dmg[2] bonds0 colname c_dmg[3] bonds
dump brk all local {dump_steps} breaks.dump c_breaks[*]
dump_modify brk format float %.17g
compute bl all tbbm/bond/local
dump bnd all local {bond_steps} bonds.dump c_bl[*]
dump_modify bnd format float %.10g
""" if self.dumps else "# no dumps (dumps no)\n"
        grav = f"fix grav all gravity {self.gravity:.17g} vector 0 0 -1\n" if self.gravity else ""
        columns = thermo_keywords(self.THERMO.values())
        return f"""# tbbm crush scenario (rendered by tbbm.crush.CrushScenario)
# top platen closes at {self.speed} m/s; t = 0 at its first contact (t0 = {t0:.6g} s); stops at
# {self.max_strain} of the height ({self.max_displacement(top):.6g} m) or a drop of {self.drop} of the peak force
{bonded_agglomerate(self, data_file)}
fix bottom all tbbm/wall plane 0 0 0 0 0 1 {self.platen.keywords()}
fix top all tbbm/wall plane 0 0 {top + self.gap:.17g} 0 0 -1 {self.platen.keywords()} velocity 0 0 {-self.speed:.17g}
{grav}fix integ all nve/sphere

compute bonds all tbbm/bonds
compute dmg all tbbm/atom
compute rot all erotate/sphere
{energy}variable tbbm_work atom 1+c_dmg[3]
fix tbbm_balance all balance 1000 1.05 shift xyz 10 1.05 weight var tbbm_work
variable t equal time-{t0:.17g}
variable disp equal {self.speed:.17g}*v_t

timestep {dt:.17g}

thermo_style custom step {columns}{" c_energy[*]" if self.energy else ""}
thermo_modify norm no format float %.10g flush yes
thermo {self.thermo_every}

{dumps}
variable tbbm_stop equal is_file({STOP_FILE})
fix tbbm_stop all halt {STOP_CHECK_EVERY} v_tbbm_stop > 0.5 error soft message yes

# the platen force averaged over each check interval of {chunk} steps
variable tbbm_force equal f_top[4]
fix tbbm_favg all ave/time 1 {chunk} {chunk} v_tbbm_force
variable tbbm_broken equal c_bonds[2]+c_bonds[3]+c_bonds[4]+c_bonds[8]
variable tbbm_peak internal 0
run {chunk}
label tbbm_crush
variable tbbm_f internal $(f_tbbm_favg)
if "${{tbbm_f}} > ${{tbbm_peak}}" then "variable tbbm_peak internal ${{tbbm_f}}"
if "$(step) >= {n} || $(v_tbbm_stop) > 0.5" then "jump SELF tbbm_crush_end"
if "$(v_tbbm_broken) > 0 && ${{tbbm_f}} < $({1.0 - self.drop:.17g}*v_tbbm_peak)" then "jump SELF tbbm_crush_end"
run {chunk} pre no post no
jump SELF tbbm_crush
label tbbm_crush_end
print "tbbm crush: stopped at step $(step), displacement $(v_disp:%.6g) m, peak force ${{tbbm_peak}} N (mean over {chunk} steps)"
write_tbbm_bonds final.bonds
"""

    # --- outcome ---------------------------------------------------------------------------
    def headline(self, run):
        c = curve(run)
        rows = [("run", run.describe_partial())] if run.partial else []
        fr = run.fragments()
        b = run.final_bonds()
        n_bonds = len(b.id_a)
        modes = [int((b.state == k).sum()) for k in (1, 2, 3, 4)]
        cracks = crack_planes(run)
        rows += [
            ("crush", f"platen speed {self.speed} m/s, agglomerate height {c.height * 1e3:.3f} mm"),
            ("peak (fracture) force", f"{c.peak_force:.4g} N at displacement {c.peak_displacement * 1e6:.2f} um "
                                      f"(strain {c.peak_displacement / c.height:.4f})"),
            ("first-failure force", f"{c.first_failure_force:.4g} N at {c.first_failure_displacement * 1e6:.2f} um"
             if c.first_failure_displacement == c.first_failure_displacement else "none"),
            ("work to fracture (area up to the peak)", f"{c.work_to_fracture * 1e3:.4g} mJ"),
            ("initial stiffness (secant, 10 % to 40 % of the peak force)", f"{c.stiffness:.4g} N/m"),
            ("platens' forces up to the peak: largest / mean difference over the peak force (the bonds are "
             "undamped: failures make the agglomerate ring)", f"{c.imbalance:.3g} / {c.imbalance_mean:.3g}"),
            ("bonds created", f"{n_bonds}"),
            ("broken bonds: tension / shear / compression / flip", " / ".join(str(m) for m in modes)),
            ("bond damage (broken / created bonds)", f"{sum(modes) / max(n_bonds, 1):.4f}"),
            ("fragments (intact-bond clusters)", f"{fr.count}"),
            ("largest fragment (mass fraction)", f"{fr.largest_fraction:.4f}"),
            ("crack planes through the loading axis (azimuth of the normal)",
             ", ".join(f"{a:.0f} deg" for a in cracks) if cracks else "none"),
            ("final displacement", f"{c.displacement[-1] * 1e6:.2f} um"),
        ]
        return rows

    def numbers(self, run):
        c = curve(run)
        fr = run.fragments()
        b = run.final_bonds()
        created = len(b.id_a)
        return {"peak_force_N": c.peak_force, "peak_displacement_um": c.peak_displacement * 1e6,
                "first_failure_force_N": c.first_failure_force,
                "first_failure_displacement_um": c.first_failure_displacement * 1e6,
                "work_to_fracture_mJ": c.work_to_fracture * 1e3, "stiffness_N_per_m": c.stiffness,
                "platen_imbalance": c.imbalance, "platen_imbalance_mean": c.imbalance_mean,
                "bonds_created": float(created),
                "broken_bonds": float(created - int(b.intact.sum())),
                "bond_damage": (created - int(b.intact.sum())) / max(created, 1),
                "fragments": float(fr.count), "largest_fraction": fr.largest_fraction}

    def figures(self, run, outdir: Path, options):
        from .report import fragment_figure  # noqa: PLC0415

        outdir.mkdir(parents=True, exist_ok=True)
        made = {"force_displacement": force_displacement_figure(run, outdir / "force_displacement.png"),
                "damage": damage_figure(run, outdir / "damage.png"),
                "fragments": fragment_figure(run, outdir / "fragments.png")}
        return made


# ----------------------------------------------------------------------------------------
# the force-displacement curve and what is read from it
# ----------------------------------------------------------------------------------------
@dataclass
class CrushCurve:
    displacement: np.ndarray        # m, top platen after first contact (thermo rows from t = 0)
    force_top: np.ndarray           # N, sum of the top platen's normal forces
    force_bottom: np.ndarray
    broken: np.ndarray              # broken bonds (all modes) at each row
    height: float                   # m, of the placed agglomerate
    peak_force: float
    peak_displacement: float
    first_failure_force: float      # N, at the row where the first bond had broken (nan: none)
    first_failure_displacement: float
    work_to_fracture: float         # J
    stiffness: float                # N/m
    imbalance: float                # largest |F_top - F_bottom| / peak force, up to the peak
    imbalance_mean: float           # mean of the same over the thermo rows up to the peak


def curve(run) -> CrushCurve:
    th = run.thermo()
    col = run.scene.THERMO
    t = th[col["time"]]
    keep = t >= 0
    d = th[col["displacement"]][keep]
    ft, fb = th[col["force_top"]][keep], th[col["force_bottom"]][keep]
    broken = sum(th[col[k]][keep] for k in ("broken_tension", "broken_shear", "broken_compression", "broken_flip"))
    height = _placed_height(run)
    k = int(np.argmax(ft)) if len(ft) else 0
    peak, dpeak = (float(ft[k]), float(d[k])) if len(ft) else (0.0, 0.0)
    first = np.flatnonzero(broken > 0)
    ff, fd = (float(ft[first[0]]), float(d[first[0]])) if len(first) else (float("nan"), float("nan"))
    work = float(np.trapezoid(ft[: k + 1], d[: k + 1])) if k > 0 else 0.0
    stiffness = _secant(d[: k + 1], ft[: k + 1], peak)
    # on the loading branch (after the peak the fragments' own motion parts the two forces)
    diff = np.abs(ft[: k + 1] - fb[: k + 1])
    imbalance = float(diff.max() / peak) if peak > 0 else float("nan")
    imbalance_mean = float(diff.mean() / peak) if peak > 0 else float("nan")
    return CrushCurve(d, ft, fb, broken, height, peak, dpeak, ff, fd, work, stiffness, imbalance, imbalance_mean)


def _placed_height(run) -> float:
    data = run.data()
    z, r = data.positions[:, 2], data.radii
    return float((z + r).max() - (z - r).min())


def _secant(d: np.ndarray, f: np.ndarray, peak: float) -> float:
    """(F(40 %) - F(10 %)) / (d(40 %) - d(10 %)) on the loading branch, each crossing
    interpolated linearly between the thermo rows (nan when the branch has no such span)."""
    if peak <= 0 or len(d) < 3:
        return float("nan")

    def at(level: float) -> float:
        k = int(np.argmax(f >= level * peak))
        if k == 0:
            return float(d[0])
        return float(np.interp(level * peak, [f[k - 1], f[k]], [d[k - 1], d[k]]))

    d10, d40 = at(0.1), at(0.4)
    return 0.3 * peak / (d40 - d10) if d40 > d10 else float("nan")


def crack_planes(run, min_share: float = 0.2) -> list[float]:
    """Azimuths (deg, [0, 180)) of the normals of the meridian planes (planes through the
    loading axis z) along which the agglomerate split: a histogram of the azimuths of the broken
    bonds' midpoints about the axis through the centre, folded onto [0, 180); a crack plane
    through the axis with normal azimuth a holds midpoints at a + 90 and a + 270.  Peaks holding at
    least `min_share` of the broken bonds are reported."""
    brk = run.breaks()
    if len(brk) < 10:
        return []
    data = run.data()
    centre = data.positions.mean(axis=0)
    xy = np.column_stack([brk.x - centre[0], brk.y - centre[1]])
    far = np.hypot(xy[:, 0], xy[:, 1]) > 0.1 * _placed_height(run)    # the axis itself has no azimuth
    az = np.degrees(np.arctan2(xy[far, 1], xy[far, 0])) % 180.0
    if len(az) < 10:
        return []
    hist, edges = np.histogram(az, bins=18, range=(0, 180))
    share = hist / len(az)
    out = []
    for k in range(len(hist)):
        left, right = share[k - 1], share[(k + 1) % len(hist)]
        if share[k] >= min_share * 0.5 and share[k] >= left and share[k] > right and share[k] + max(left, right) >= min_share:
            out.append(float((0.5 * (edges[k] + edges[k + 1]) + 90.0) % 180.0))
    return out


def force_displacement_figure(run, path: Path) -> Path:
    from .report import _plt  # noqa: PLC0415

    plt = _plt()
    c = curve(run)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    um = c.displacement * 1e6
    ax[0].plot(um, c.force_top, label="top platen")
    ax[0].plot(um, c.force_bottom, label="bottom platen", alpha=0.7)
    ax[0].plot([c.peak_displacement * 1e6], [c.peak_force], "k^", label=f"peak {c.peak_force:.3g} N")
    if c.first_failure_displacement == c.first_failure_displacement:
        ax[0].plot([c.first_failure_displacement * 1e6], [c.first_failure_force], "rv",
                   label=f"first failure {c.first_failure_force:.3g} N")
    ax[0].set(xlabel="platen displacement (um)", ylabel="force (N)", title="force against displacement")
    ax[0].legend()
    th = run.thermo()
    col = run.scene.THERMO
    keep = th[col["time"]] >= 0
    for key, label in (("broken_tension", "tension"), ("broken_shear", "shear"),
                       ("broken_compression", "compression")):
        ax[1].plot(um, th[col[key]][keep], label=label)
    ax[1].set(xlabel="platen displacement (um)", ylabel="broken bonds", title="failures by mode")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def damage_figure(run, path: Path) -> Path:
    """The particles in their initial places, coloured by their damage at the end, seen along
    the loading axis and from the side, with the crack planes drawn in the top view."""
    from .report import _plt  # noqa: PLC0415

    plt = _plt()
    frames = list(run.frames(("damage",)))
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.6))
    if frames:
        _, x0, _ = frames[0]
        _, _, last = frames[-1]
        dmg = last["damage"]
        c = x0.mean(axis=0)
        for a, (i, j, name) in zip(ax, ((0, 1, "top view (along the load)"), (0, 2, "side view"))):
            sc = a.scatter((x0[:, i] - c[i]) * 1e3, (x0[:, j] - c[j]) * 1e3, c=dmg, s=8, cmap="viridis", vmin=0,
                           vmax=max(0.5, float(dmg.max())))
            a.set(aspect="equal", xlabel="x (mm)", ylabel=("y" if j == 1 else "z") + " (mm)", title=name)
        r = 0.6 * float(np.ptp(x0[:, 0])) * 1e3
        for az in crack_planes(run):
            t = np.radians(az + 90.0)    # the plane's trace is normal to its normal
            ax[0].plot([-r * np.cos(t), r * np.cos(t)], [-r * np.sin(t), r * np.sin(t)], "r--", lw=1)
        fig.colorbar(sc, ax=ax, label="particle damage ratio at the end")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
