# SPDX-License-Identifier: GPL-2.0-only
"""Scenarios: dataclasses of parameters (defaults = the paper's Tables 3-5) that
render plain LAMMPS inputs for the tbbm styles.

Here the materials, the bond and pair options, the paper's time step and the agglomerate impact
on a plane (normal or oblique); the crushing scene is in :mod:`tbbm.crush`.  The inputs they
render run with ``lmp -in`` alone, next to their data file.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from .packing import Packing, PackingParams, bond_pairs, check_seed
from .scene import Scene, register


@dataclass
class ContactMaterial:
    """Elastic material and contact coefficients (SI)."""

    G: float          # shear modulus, Pa
    nu: float         # Poisson's ratio
    e: float          # restitution coefficient
    mu_s: float       # static friction
    mu_r: float       # rolling friction

    def __post_init__(self) -> None:
        if not 0 < self.G < math.inf:
            raise ValueError(f"ContactMaterial: G must be finite and > 0 Pa, got {self.G}")
        if not -1 < self.nu < 0.5:
            raise ValueError(f"ContactMaterial: nu must be in (-1, 0.5), got {self.nu}")
        if not 0 < self.e <= 1:
            raise ValueError(f"ContactMaterial: e must be in (0, 1], got {self.e}")
        if not (0 <= self.mu_s < math.inf and 0 <= self.mu_r < math.inf):
            raise ValueError(f"ContactMaterial: mu_s and mu_r must be finite and >= 0, got {self.mu_s}, {self.mu_r}")

    def keywords(self) -> str:
        return f"G {self.G:.17g} nu {self.nu:.17g} e {self.e:.17g} mu_s {self.mu_s:.17g} mu_r {self.mu_r:.17g}"


def glass() -> ContactMaterial:
    return ContactMaterial(G=26e9, nu=0.2, e=0.6, mu_s=0.1, mu_r=0.045)


def steel() -> ContactMaterial:
    return ContactMaterial(G=81e9, nu=0.3, e=0.9, mu_s=0.5, mu_r=0.045)


def check_multiplier(multiplier: float, name: str = "multiplier") -> None:
    """The contact-radius multiplier rule of ``create_tbbm_bonds``, for every caller (``tbbm pack``
    counts bonds with it, ``tbbm impact`` makes them): in [1, 3]."""
    if not 1 <= multiplier <= 3:
        raise ValueError(f"{name} must be in [1, 3], got {multiplier} (the range create_tbbm_bonds accepts)")


@dataclass
class BondParams:
    """Binder bonds (Table 4): beam modulus, Poisson, radius factor, strengths and scatter."""

    E: float = 3e9
    nu: float = 0.4
    lam: float = 0.45
    sigma_c: float = 300e6
    sigma_t: float = 23e6
    sigma_s: float = 10e6
    cov: float = 0.1
    multiplier: float = 1.2
    seed: int = 12345    # the strength draw's seed (create_tbbm_bonds); `strength_seed` in overrides

    def __post_init__(self) -> None:
        for name in ("E", "lam", "sigma_c", "sigma_t", "sigma_s"):
            if not 0 < getattr(self, name) < math.inf:
                raise ValueError(f"BondParams: {name} must be finite and > 0, got {getattr(self, name)}")
        if not -1 < self.nu < 0.5:
            raise ValueError(f"BondParams: nu must be in (-1, 0.5), got {self.nu}")
        if not 0 <= self.cov <= 1:
            raise ValueError(f"BondParams: cov must be in [0, 1] (as pair_coeff), got {self.cov}")
        if self.lam > 1:
            raise ValueError(f"BondParams: lam must be in (0, 1] (as pair_coeff lambda), got {self.lam}")
        check_multiplier(self.multiplier, "BondParams: multiplier")
        check_seed(self.seed, "BondParams: seed")

    def keywords(self) -> str:
        return (f"bond_E {self.E:.17g} bond_nu {self.nu:.17g} lambda {self.lam:.17g} "
                f"sigma_c {self.sigma_c:.17g} sigma_t {self.sigma_t:.17g} sigma_s {self.sigma_s:.17g} "
                f"cov {self.cov:.17g}")


@dataclass
class PairOptions:
    """The switches of ``pair_style tbbm`` (docs/pair_tbbm.md); the defaults are the style's, and
    only the values that differ from them are written into the input."""

    beam: str = "timoshenko"
    bending: bool = True
    twisting: bool = True
    rolling: bool = True
    contacts: bool = True
    clamp: bool = False
    handover: str = "continuous"
    shear_factor: float = 4.0 / 3.0
    dt_check: str = "error"
    guard_every: int = 0
    law: str = "beam"               # the bond law: beam (Timoshenko) or truss (axial force only)

    def __post_init__(self) -> None:
        if self.law not in ("beam", "truss"):
            raise ValueError(f"PairOptions: law must be beam or truss, got {self.law!r}")
        if self.law == "truss" and (self.beam != "timoshenko" or not self.bending or not self.twisting):
            raise ValueError("PairOptions: beam, bending and twisting are for law beam; a truss has no bending or "
                             "twisting")
        if self.beam not in ("timoshenko", "euler"):
            raise ValueError(f"PairOptions: beam must be timoshenko or euler, got {self.beam!r}")
        if self.handover not in ("paper", "parallel", "continuous"):
            raise ValueError(f"PairOptions: handover must be paper, parallel or continuous, got {self.handover!r}")
        if self.dt_check not in ("error", "warn", "stability", "no"):
            raise ValueError(f"PairOptions: dt_check must be error, warn, stability or no, got {self.dt_check!r}")
        if isinstance(self.guard_every, bool) or not isinstance(self.guard_every, int) or self.guard_every < 0:
            raise ValueError(f"PairOptions: guard_every must be an integer >= 0 (steps between the stability "
                             f"guard's checks besides those at neighbor builds), got {self.guard_every!r}")
        for name in ("bending", "twisting", "rolling", "contacts", "clamp"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"PairOptions: {name} must be yes or no (a bool), got {getattr(self, name)!r}")
        if not 0 < self.shear_factor < math.inf:
            raise ValueError(f"PairOptions: shear_factor must be finite and > 0, got {self.shear_factor}")

    def keywords(self) -> str:
        """The ``pair_style tbbm`` keywords that differ from the defaults ("" for the defaults)."""
        out = []
        for f in dataclasses.fields(self):
            v, d = getattr(self, f.name), f.default
            if v == d:
                continue
            text = ("yes" if v else "no") if isinstance(v, bool) else f"{v:.17g}" if isinstance(v, float) else str(v)
            out.append(f"{f.name} {text}")
        return " ".join(out)


# the settings every tbbm input needs
HEADER = """units       si
atom_style  sphere
atom_modify map array
comm_modify vel yes
newton      on
"""


def _two_spheres(title: str, half_box: float, separation: float, diameter: float, bond: BondParams) -> str:
    """Input lines for two spheres on the x axis (ids 1 at the origin, 2 at `separation`) under
    pair_style tbbm without contacts, with `bond`'s coefficients."""
    h = f"{half_box:.17g}"
    return f"""# {title}
{HEADER}region      box block -{h} {h} -{h} {h} -{h} {h}
create_box  1 box
create_atoms 1 single 0 0 0 units box
create_atoms 1 single {separation:.17g} 0 0 units box
set         type 1 diameter {diameter:.17g} density 2650
pair_style  tbbm contacts no
pair_coeff  * * {glass().keywords()} {bond.keywords()}
"""


def bonded_agglomerate(scene, data_file: str) -> str:
    """The input lines every agglomerate scene starts with: the settings, the data file, the pair
    style with the scene's particle and bond coefficients, and the bonds."""
    pair = scene.pair.keywords()
    return f"""{HEADER}boundary    m m m
neighbor    0.2e-3 bin

read_data   {data_file}

pair_style  tbbm{(" " + pair) if pair else ""}
pair_coeff  * * {scene.particle.keywords()} &
            {scene.bonds.keywords()}
create_tbbm_bonds all multiplier {scene.bonds.multiplier:.17g} seed {scene.bonds.seed}
"""


def rayleigh_step(radius, density: float, particle: ContactMaterial):
    """The Rayleigh critical step of spheres of `radius` (eq 18): pi R sqrt(rho / G) / (0.1631 nu + 0.8766)."""
    return math.pi * radius * math.sqrt(density / particle.G) / (0.1631 * particle.nu + 0.8766)


def critical_step(packing: Packing, density: float, particle: ContactMaterial, bonds: BondParams) -> float:
    """The critical step of eqs 18-21 of a packing, as the pair style's time-step check computes it
    (``compute tbbm/timestep`` value 3): min(Rayleigh, bond) with

    * Rayleigh = pi R_min sqrt(rho / G) / (0.1631 nu + 0.8766), the smallest particle (eq 19);
    * bond = 2 sqrt(m_min / K_b,max) (eq 20 with its lambda^2 correction), m_min the lightest
      bonded particle and K_b,max = max E_B pi R_B^2 / L0 over the bonds at ``bonds.multiplier``.

    This is the paper's rule, not the stability limit of the bonded system (which the pair style
    reports beside it, ``compute tbbm/timestep`` value 4, and which is lower for clusters)."""
    r = packing.radii
    rayleigh = float(rayleigh_step(r, density, particle).min())
    pairs = bond_pairs(packing, bonds.multiplier)
    if len(pairs) == 0:
        return rayleigh
    i, j = pairs[:, 0], pairs[:, 1]
    l0 = np.linalg.norm(packing.positions[j] - packing.positions[i], axis=1)
    rb = bonds.lam * np.minimum(r[i], r[j])
    ka_max = float((bonds.E * (math.pi * rb * rb) / l0).max())
    bonded = np.unique(pairs)
    m_min = float((density * (4.0 * math.pi / 3.0 * r[bonded] * r[bonded] * r[bonded])).min())
    return min(rayleigh, 2.0 * math.sqrt(m_min / ka_max))


#: impact speeds above this are refused (see ImpactScenario)
VELOCITY_MAX = 100.0
#: the largest dt_fraction (of the eqs 18-21 step) accepted, with pair.dt_check warn, stability or no (stability
#: studies)
DT_FRACTION_MAX = 10.0
#: the run stops at the next multiple of this many steps once STOP_FILE exists (each check makes
#: LAMMPS compute energies and virials that step: every 10 steps cost 5 % of the loop)
STOP_CHECK_EVERY = 100
#: made next to the input to end a run cleanly (tbbm.run makes it on Ctrl-C)
STOP_FILE = "tbbm.stop"


#: the numbers of an impact a sweep compares (tbbm.report.numbers), with what each is
IMPACT_NUMBERS = {
    "bonds_created": "bonds created",
    "broken_bonds": "broken bonds (all modes)",
    "broken_tension": "broken bonds in tension",
    "broken_shear": "broken bonds in shear",
    "broken_compression": "broken bonds in compression",
    "bond_damage": "bond damage: broken / created bonds",
    "particle_damage": "mean particle damage ratio at the end (Fig 13a)",
    "first_failure_us": "first failure after contact (us)",
    "peak_near_tensile": "peak bonds above 80 % of tensile strength",
    "peak_near_tensile_t_ms": "time of that peak after first contact (ms)",
    "peak_wall_force_N": "peak normal wall force (N, magnitude)",
    "peak_wall_force_t_ms": "time of that peak after first contact (ms)",
    "fragments": "fragments (intact-bond clusters)",
    "largest_fraction": "largest survived cluster (mass fraction)",
    "t10": "t10 (mass fraction below 1/10 of the parent size)",
    "ke_end_mJ": "translational kinetic energy at the end (mJ)",
}

@register
@dataclass
class ImpactScenario(Scene):
    """A bonded agglomerate hitting a steel plane (the paper's case by default).

    ``angle`` is the impact angle from the plane's normal (0 = normal impact).  Time
    zero is first contact: the agglomerate starts ``gap`` above the plane, so the run
    lasts gap / v_n + ``duration``.  With ``impacts`` > 1 the run repeats: every particle
    (fragments and debris too) is lifted so that the lowest is ``gap`` above the plane and
    launched again, keeping spins and bond damage (the paper's fatigue outlook); times in the
    analysis stay relative to the first contact.

    Limits: ``velocity`` in (0, VELOCITY_MAX] m/s (the time step is fixed by the particles, not the
    speed: at 100 m/s a sphere already moves 1 % of the smallest radius per step); ``duration`` at
    least one atom-dump interval ``dump_every``, so the run holds a frame after first contact.
    The rendered input stops cleanly (``fix halt ... error soft``, checked every STOP_CHECK_EVERY
    steps) once a file STOP_FILE appears next to it, then still writes ``final.bonds``.

    With ``energy`` the thermo output also carries the energy ledger (``compute energy all
    tbbm/energy``, its 22 terms as columns ``c_energy[1]`` ... ``c_energy[22]``, ENERGY_TERMS of
    tbbm.analysis), every ``thermo_every`` steps and at the first and last step of each run.
    """

    velocity: float = 4.0
    angle: float = 0.0
    spin: float = 0.0               # rad/s about the y axis through the centre of mass, before impact
    duration: float = 4e-3
    gap: float = 10e-6
    density: float = 2650.0
    gravity: float = 9.81
    particle: ContactMaterial = field(default_factory=glass)
    wall: ContactMaterial = field(default_factory=steel)
    bonds: BondParams = field(default_factory=BondParams)
    dt_fraction: float = 0.1
    dump_every: float = 0.1e-3      # simulated seconds between atom dumps
    bond_dump_every: float = 0.5e-3    # between per-bond dumps (force rose); rounded to atom dumps
    thermo_every: int = 200
    restart_every: float = 1e-3     # simulated seconds between restart files (rounded to atom dumps; 0: none)
    impacts: int = 1                # repeated impacts (fatigue): relaunched from `gap` above the plane
    dumps: bool = True              # atom, bond and break dumps and restart files (off: timing runs)
    energy: bool = True             # the energy ledger (compute tbbm/energy) in the thermo output
    pair: PairOptions = field(default_factory=PairOptions)
    packing: PackingParams = field(default_factory=PackingParams)    # the agglomerate to pack

    name: ClassVar[str] = "impact"
    title: ClassVar[str] = "agglomerate impact on a steel plane"
    input_file: ClassVar[str] = "in.impact"
    summary: ClassVar[str] = "run an agglomerate impact on a steel plane (the paper's case by default)"
    epilog: ClassVar[str] = (
        "Parameters: defaults are the paper's (Tables 3-5); --quick, then --scenario, then the flags, then --set, each "
        "over the one before. Everything is checked before packing; the run's step count is printed before it "
        "starts. Ctrl-C stops a run within a second (LAMMPS checks every 100 steps): exit status 130, status.json "
        "unfinished with the last complete frame, and `tbbm report RUN_DIR` reports the finished part, marked "
        "partial; `tbbm continue RUN_DIR` goes on from its last restart file.")
    QUICK: ClassVar[dict] = {"packing.n_particles": 400, "packing.porosity": 0.45, "duration": 0.2e-3,
                             "dump_every": 0.02e-3, "bond_dump_every": 0.06e-3}
    flags: ClassVar[tuple] = (
        ("--velocity", "velocity", float, f"impact speed, m/s, in (0, {VELOCITY_MAX:g}] (default 4)"),
        ("--angle", "angle", float, "angle from the plane's normal, degrees [0, 90)"),
        ("--duration", "duration", float, "simulated time after first contact, s (default 4e-3, 2e-4 with "
                                          "--quick); at least one atom-dump interval (1e-4 s, 2e-5 s with --quick)"),
        ("--impacts", "impacts", int, "repeated impacts, each relaunched from the gap (>= 1)"))
    length_flags: ClassVar[tuple] = ("--velocity", "--duration")
    THERMO: ClassVar[dict] = {"time": "v_t", "kinetic": "KinEng", "rotational": "c_rot", "intact": "c_bonds[1]",
                              "broken_tension": "c_bonds[2]", "broken_shear": "c_bonds[3]",
                              "broken_compression": "c_bonds[4]", "near_tensile": "c_bonds[5]",
                              "near_shear": "c_bonds[6]", "wall_force_z": "f_wall[3]"}
    main_force: ClassVar[tuple] = ("wall_force_z", "wall force z (N)")
    NUMBERS: ClassVar[dict] = IMPACT_NUMBERS
    SHOWN: ClassVar[tuple] = ("bond_damage", "particle_damage", "broken_bonds", "fragments", "largest_fraction",
                              "t10")

    def __post_init__(self) -> None:
        if isinstance(self.thermo_every, bool) or not (isinstance(self.thermo_every, int) and self.thermo_every >= 1):
            raise ValueError(f"ImpactScenario: thermo_every must be an integer >= 1 (steps), got {self.thermo_every}")
        if not (isinstance(self.impacts, int) and self.impacts >= 1):
            raise ValueError(f"ImpactScenario: impacts must be an integer >= 1, got {self.impacts}")
        if not 0 < self.velocity <= VELOCITY_MAX:
            raise ValueError(f"ImpactScenario: velocity must be > 0 m/s and at most {VELOCITY_MAX:g} m/s (beyond, "
                             "a sphere moves more than 1 % of its radius per time step and the Hertz contact "
                             f"lasts under ~20 steps), got {self.velocity}")
        if not 0 <= self.angle < 90:
            raise ValueError(f"ImpactScenario: angle must be in [0, 90) degrees, got {self.angle}")
        if not 0 < self.density < math.inf:
            raise ValueError(f"ImpactScenario: density must be finite and > 0 kg/m^3, got {self.density}")
        if not abs(self.gravity) < math.inf:
            raise ValueError(f"ImpactScenario: gravity must be finite (m/s^2), got {self.gravity}")
        if not 0 < self.dump_every < math.inf or not 0 < self.bond_dump_every < math.inf:
            raise ValueError(f"ImpactScenario: dump_every and bond_dump_every must be finite and > 0 s, got "
                             f"{self.dump_every}, {self.bond_dump_every}")
        if not self.duration < math.inf or not self.duration >= self.dump_every:
            raise ValueError(f"ImpactScenario: duration must be >= {self.dump_every:g} s (one atom-dump interval: "
                             f"the run must hold a frame after first contact) and finite, got {self.duration:g}")
        if not 0 <= self.gap < math.inf:
            raise ValueError(f"ImpactScenario: gap must be finite and >= 0 m, got {self.gap}")
        if not 0 <= self.restart_every < math.inf:
            raise ValueError(f"ImpactScenario: restart_every must be finite and >= 0 s (0: no restart files), got "
                             f"{self.restart_every}")
        limit = 1.0 if self.pair.dt_check == "error" else DT_FRACTION_MAX
        if not 0 < self.dt_fraction <= limit:
            raise ValueError(f"ImpactScenario: dt_fraction must be in (0, 1], got {self.dt_fraction}"
                             + (f" (up to {DT_FRACTION_MAX:g} with pair.dt_check=warn, stability or no: above the "
                                "critical step pair_style tbbm stops the run unless told to warn)"
                                if self.dt_fraction > 1 and limit == 1 else ""))
        if not abs(self.spin) < math.inf:
            raise ValueError(f"ImpactScenario: spin must be finite (rad/s), got {self.spin}")
        if not isinstance(self.energy, bool):
            raise ValueError(f"ImpactScenario: energy must be yes or no (a bool), got {self.energy!r}")

    def time_origin(self) -> float:
        """First contact: the fall through the gap at the normal speed."""
        return self.gap / (self.velocity * math.cos(math.radians(self.angle)))

    def steps(self, dt: float) -> int:
        """Steps from the start to at least `duration` after first contact, a whole number of
        dump intervals (so the last dump holds the last failures)."""
        vn = self.velocity * math.cos(math.radians(self.angle))
        n = int(math.ceil((self.gap / vn + self.duration) / dt))
        k = self.dump_steps(dt)
        return int(math.ceil(n / k)) * k

    def total_steps(self, dt: float) -> int:
        """Steps of the whole run: `steps(dt)` for each of the `impacts`."""
        return self.steps(dt) * self.impacts

    def simulated_time(self) -> float:
        """Simulated seconds of the whole run: per impact the fall through the gap, then `duration`."""
        return (self.time_origin() + self.duration) * self.impacts

    def place(self, packing: Packing) -> np.ndarray:
        """Positions with the agglomerate centred in x, y and its lowest point `gap` above z = 0."""
        x = packing.positions - packing.positions.mean(axis=0)
        x[:, 2] += self.gap - (x[:, 2] - packing.radii).min()
        return x

    def box(self, x: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """From the plane z = 0 to 1 mm beyond the largest sphere."""
        b = super().box(x, radii)
        b[2, 0] = 0.0
        return b

    def headline(self, run):
        from .report import headline  # noqa: PLC0415

        return headline(run)

    def numbers(self, run):
        from .report import numbers  # noqa: PLC0415

        return numbers(run)

    def figures(self, run, outdir, options):
        from .report import figures  # noqa: PLC0415

        return figures(run, outdir, rose_time=options.get("rose_time"))

    def report_sections(self, run, figs, options):
        from .report import impact_sections  # noqa: PLC0415

        return impact_sections(run, figs, options.get("rose_time"))

    def render(self, data_file: str, dt: float, steps: int | str | None = None, extra_thermo: str = "",
               probes: str = "") -> str:
        """The LAMMPS input: reads `data_file` (written from `place(packing)`) and runs the impact
        with time step `dt` (normally `timestep(packing)`), for `steps` time steps if given (a
        benchmark's fixed count, or a LAMMPS variable such as ``${steps}``) instead of
        `duration` after first contact.  `extra_thermo`: more thermo columns after the scene's
        own (e.g. " v_zc"); `probes`: commands put before the thermo output is set (the computes,
        variables and dumps that such columns and other probes need)."""
        vn = self.velocity * math.cos(math.radians(self.angle))
        vt = self.velocity * math.sin(math.radians(self.angle))
        t0 = self.gap / vn
        return f"""# tbbm impact scenario (rendered by tbbm.scenarios.ImpactScenario)
# v = {self.velocity} m/s at {self.angle} deg from the normal; t = 0 at first contact (t0 = {t0:.6g} s)
{bonded_agglomerate(self, data_file)}
{self._setup(dt, extra_thermo=extra_thermo, probes=probes)}
{self._launch(vt, vn)}
{self._runs(dt, vt, vn, steps)}write_tbbm_bonds final.bonds
"""

    def _launch(self, vt: float, vn: float) -> str:
        """The initial velocities: the impact velocity, plus with `spin` a rigid rotation about the
        y axis through the centre of mass (v += w x (r - r_cm), omega = w)."""
        if self.spin == 0:
            return f"velocity all set {vt:.17g} 0 {-vn:.17g}\n"
        w = f"{self.spin:.17g}"
        return f"""# spin {w} rad/s about y through the centre of mass
variable tbbm_xc equal xcm(all,x)
variable tbbm_zc equal xcm(all,z)
variable tbbm_vx atom {vt:.17g}+{w}*(z-v_tbbm_zc)
variable tbbm_vz atom {-vn:.17g}-{w}*(x-v_tbbm_xc)
velocity all set v_tbbm_vx 0 v_tbbm_vz
set group all omega 0 {w} 0
"""

    def render_continue(self, restart_file: str, dt: float, step: int) -> str:
        """The input that continues a run from `restart_file` (written at `step`): the same fixes,
        computes, thermo and dumps (appended, from the next snapshot after `step`), up to the
        run's last step; only for one impact."""
        if self.impacts != 1:
            raise ValueError("ImpactScenario: only a run of one impact can be continued from a restart file "
                             f"(this one has impacts = {self.impacts})")
        return f"""# tbbm impact scenario, continued from {restart_file} (step {step})
log         log.lammps append
read_restart {restart_file}
neighbor    0.2e-3 bin
comm_modify vel yes

{self._setup(dt, continue_after=step)}
run {self.steps(dt)} upto
write_tbbm_bonds final.bonds
"""

    def _setup(self, dt: float, continue_after: int | None = None, extra_thermo: str = "", probes: str = "") -> str:
        """Fixes, computes, thermo, dumps, restart files and the stop file check: the same for a
        new run and for a continuation (whose dumps append, from the first snapshot after
        `continue_after`)."""
        vn = self.velocity * math.cos(math.radians(self.angle))
        dump_steps = self.dump_steps(dt)
        t0 = self.gap / vn
        bond_steps = dump_steps * max(1, int(round(self.bond_dump_every / self.dump_every)))
        more = "" if continue_after is None else f" append yes delay {continue_after + 1}"
        restart = self.restart_steps(dt)
        energy = ("# the energy ledger (docs/energy.md): summed every step, read at thermo steps\n"
                  "compute energy all tbbm/energy\n") if self.energy else ""
        energy_columns = " c_energy[*]" if self.energy else ""
        dumps = f"""compute breaks all tbbm/breaks
compute stress all stress/atom NULL virial
dump atoms all custom {dump_steps} atoms.dump id type radius x y z vx vy vz omegax omegay omegaz c_dmg[1] c_dmg[2] c_dmg[3] &
     c_stress[1] c_stress[2] c_stress[3] c_stress[4] c_stress[5] c_stress[6]
dump_modify atoms sort id format float %.17g colname c_dmg[1] damage colname c_dmg[2] bonds0 colname c_dmg[3] bonds &
     colname c_stress[1] sxx colname c_stress[2] syy colname c_stress[3] szz colname c_stress[4] sxy &
     colname c_stress[5] sxz colname c_stress[6] syz{more}
dump brk all local {dump_steps} breaks.dump c_breaks[*]
dump_modify brk format float %.17g{more}
compute bl all tbbm/bond/local
dump bnd all local {bond_steps} bonds.dump c_bl[*]
dump_modify bnd format float %.10g{more}
{f"restart {restart} restart.*.tbbm" if restart else "# no restart files (restart_every 0)"}
""" if self.dumps else "# no dumps and no restart files (dumps no)\n"
        return f"""fix wall all tbbm/wall plane 0 0 0 0 0 1 {self.wall.keywords()}
fix grav all gravity {self.gravity:.17g} vector 0 0 -1
fix integ all nve/sphere

compute bonds all tbbm/bonds
compute dmg all tbbm/atom
compute rot all erotate/sphere
{energy}# on several ranks, the cut planes follow the work as the fragments spread (on one, nothing):
# every 1000 steps, to equal sums of 1 + intact bonds per atom
variable tbbm_work atom 1+c_dmg[3]
fix tbbm_balance all balance 1000 1.05 shift xyz 10 1.05 weight var tbbm_work
variable t equal time-{t0:.17g}

timestep {dt:.17g}

{probes}thermo_style custom step v_t ke c_rot c_bonds[1] c_bonds[2] c_bonds[3] c_bonds[4] c_bonds[5] c_bonds[6] f_wall[3]{energy_columns}{extra_thermo}
thermo_modify norm no format float %.10g flush yes
thermo {self.thermo_every}

{dumps}
# a file {STOP_FILE} next to this input (tbbm makes it on Ctrl-C) ends the run cleanly
variable tbbm_stop equal is_file({STOP_FILE})
fix tbbm_stop all halt {STOP_CHECK_EVERY} v_tbbm_stop > 0.5 error soft message yes
"""

    def _runs(self, dt: float, vt: float, vn: float, steps: int | str | None = None) -> str:
        """One run per impact; before each later one, every particle is lifted so that the lowest
        is `gap` above the plane and launched again (spins and bond state kept)."""
        n = self.steps(dt) if steps is None else steps if isinstance(steps, str) else int(steps)
        if self.impacts == 1:
            return f"run {n}\n"
        return f"""variable zr atom z-radius
compute zlow all reduce min v_zr
variable impact loop {self.impacts}
label next_impact
print "tbbm impact ${{impact}} of {self.impacts}"
run {n}
if "$(step) < $(v_impact*{n})" then "jump SELF tbbm_end"
if "${{impact}} < {self.impacts}" then &
  "variable lift equal {self.gap:.17g}-c_zlow" &
  "displace_atoms all move 0 0 $(v_lift) units box" &
  "velocity all set {vt:.17g} 0 {-vn:.17g}"
next impact
jump SELF next_impact
label tbbm_end
"""


@dataclass
class TensileTest:
    """The binder tensile calibration (Figs 4-5): one bond of length `length` and radius
    `bond_radius` between two spheres, one held, one pulled at `speed` along the bond.
    Thermo prints the strain and the bond's axial stress N/A."""

    length: float = 12.5e-3
    bond_radius: float = 0.67e-3
    sphere_radius: float = 1e-3
    speed: float = 0.03
    strain_max: float = 0.01
    bond: BondParams = field(default_factory=lambda: BondParams(cov=0.0, sigma_t=1e12, sigma_s=1e12, sigma_c=1e12))
    dt: float = 1e-7
    thermo_every: int = 1000

    def steps(self) -> int:
        return int(math.ceil(self.strain_max * self.length / (self.speed * self.dt)))

    def render(self) -> str:
        area = math.pi * self.bond_radius ** 2
        return _two_spheres("tbbm binder tensile test (rendered by tbbm.scenarios.TensileTest)", 2 * self.length,
                            self.length, 2 * self.sphere_radius, self.bond) + f"""create_tbbm_bonds single 1 2 bond_radius {self.bond_radius:.17g}
group       held id 1
group       pulled id 2
fix         hold held move linear 0 0 0
fix         pull pulled move linear {self.speed:.17g} 0 0
compute     bl all tbbm/bond/local
compute     n all reduce max c_bl[4] inputs local
variable    strain equal (x[2]-x[1]-{self.length:.17g})/{self.length:.17g}
variable    stress equal c_n/{area:.17g}
timestep    {self.dt:.17g}
thermo_style custom step time v_strain v_stress
thermo_modify format float %.12g
thermo      {self.thermo_every}
run         {self.steps()}
"""


@dataclass
class PullOff:
    """The doublet pull-off (Fig 6): two touching spheres bonded with R_B = lambda R, pulled
    apart at `speed` (the result is rate-independent) until the bond fails."""

    radius: float = 0.75e-3
    speed: float = 1e-3
    bond: BondParams = field(default_factory=lambda: BondParams(cov=0.0))
    dt: float = 1e-8
    max_displacement: float = 20e-6
    thermo_every: int = 2000

    def steps(self) -> int:
        return int(math.ceil(self.max_displacement / (self.speed * self.dt)))

    def render(self) -> str:
        return _two_spheres("tbbm doublet pull-off (rendered by tbbm.scenarios.PullOff)", 10 * self.radius,
                            2 * self.radius, 2 * self.radius, self.bond) + f"""create_tbbm_bonds all multiplier {self.bond.multiplier:.17g}
group       pulled id 2
fix         pull pulled move linear {self.speed:.17g} 0 0
compute     bonds all tbbm/bonds
compute     br all tbbm/breaks
variable    disp equal x[2]-x[1]-{2 * self.radius:.17g}
variable    force equal -fx[2]
timestep    {self.dt:.17g}
thermo_style custom step v_disp v_force c_bonds[1] c_bonds[2]
thermo_modify format float %.12g
thermo      {self.thermo_every}
dump        brk all local {self.thermo_every} breaks.dump c_br[*]
dump_modify brk format float %.17g
run         {self.steps()}
"""


@dataclass
class CantileverScenario:
    """Beam verification case 8b: `n` touching spheres of radius `radius` bonded in a row along
    x, sphere 1 clamped, a tip load along y sized for a deflection of 1e-4 of the length; relaxed
    with damping critical for the lowest mode.  `expected()` is Timoshenko (or Euler-Bernoulli)
    theory, v = P l^3 / 3EI + P l / (kappa G A) with kappa = 9/10."""

    n: int = 10
    radius: float = 1e-3
    lam: float = 0.45
    beam: str = "timoshenko"
    bond: BondParams = field(default_factory=lambda: BondParams(cov=0.0, sigma_c=1e12, sigma_t=1e12,
                                                                  sigma_s=1e12))
    dt: float = 5e-7
    decay: float = 18.0     # run for decay / omega_1

    def __post_init__(self) -> None:
        if self.n < 1:
            raise ValueError(f"CantileverScenario: n must be >= 1, got {self.n}")
        if self.beam not in ("timoshenko", "euler"):
            raise ValueError(f"CantileverScenario: beam must be timoshenko or euler, got {self.beam!r}")
        self.bond = dataclasses.replace(self.bond, lam=self.lam)

    def expected(self) -> float:
        """Tip deflection per unit load, m/N."""
        rb = self.lam * self.radius
        E, nu = self.bond.E, self.bond.nu
        EI = E * math.pi * rb ** 4 / 4
        kGA = 0.9 * E / (2 * (1 + nu)) * math.pi * rb ** 2
        ell = 2 * self.radius * self.n
        return ell ** 3 / (3 * EI) + (ell / kGA if self.beam == "timoshenko" else 0.0)

    def load(self) -> float:
        return 1e-4 * 2 * self.radius * self.n / self.expected()

    def render(self) -> str:
        mass = 2650 * 4 / 3 * math.pi * self.radius ** 3
        omega1 = math.sqrt(1 / (self.expected() * mass * (1 + 0.24 * (self.n - 1))))
        steps = int(math.ceil(self.decay / (omega1 * self.dt)))
        d = 2 * self.radius
        atoms = "\n".join(f"create_atoms 1 single {d * i:.17g} 0 0 units box" for i in range(self.n + 1))
        tip = self.n + 1
        return f"""# tbbm cantilever verification (rendered by tbbm.scenarios.CantileverScenario)
{HEADER}region      box block -0.1 0.1 -0.1 0.1 -0.1 0.1
create_box  1 box
{atoms}
set         type 1 diameter {d:.17g} density 2650
pair_style  tbbm contacts no beam {self.beam}
pair_coeff  * * {glass().keywords()} {self.bond.keywords()}
create_tbbm_bonds all multiplier 1.2
group       tip id {tip}
group       free id 2:{tip}
fix         load tip addforce 0 {self.load():.17g} 0
fix         integ free nve/sphere
fix         damp free viscous {2 * mass * omega1:.17g}
fix         dampw free viscous/sphere {2 * 0.4 * mass * self.radius ** 2 * omega1:.17g}
variable    deflection equal y[{tip}]/{self.load():.17g}
timestep    {self.dt:.17g}
thermo_style custom step v_deflection
thermo_modify format float %.12g
thermo      {steps}
run         {steps}
"""
