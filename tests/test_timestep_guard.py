# SPDX-License-Identifier: GPL-2.0-only
"""The time-step check of pair_style tbbm (docs/pair_tbbm.md, "Time-step check").

Two limits are checked at the setup of every run:

* eqs 18-21 (docs/model.md §7, the paper's rule): critical = min(Rayleigh, bond) with
  bond = 2 sqrt(m_min / K_b,max); an error above it, a warning above 10 % of it;
* the linear stability limit 2 / omega_max of velocity Verlet, omega_max from the bonds'
  12 x 12 Timoshenko element and the contacts' Hertz tangent stiffness (Lanczos); an error
  above it.  eqs 18-21 ignore that a bonded particle sits between springs: a free pair is
  unstable above 0.71 of the bond step, an FCC ball above 0.35, a 150-sphere agglomerate
  above 0.41.

The stability limits below were measured with bench/timestep_limits.py (undamped nve/sphere,
3000 steps, "diverged" = energy x 1000 or atoms lost): each bracket is 0.9994 .. 1.0002 of
2/omega_max from numpy eigvalsh of the assembled system.  The tests refuse 1 % above and run
1 % below them, and check on this build that 1 % above really diverges and 1 % below does not.
Scenes use `contacts no`: with contacts the Rayleigh step (eqs 18-21) is below these limits
and would refuse first.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import scenes
import tbbm
from mpi_runner import mpi_run, needs_mpi
from scenes import SLOT
from test_hard_cases import BALL, STRONG

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "inputs" / "impact" / "agglomerate.data"
R = 0.75e-3

# measured divergence thresholds (s): (largest stable, smallest diverging), bench/timestep_limits.py
MEASURED = {
    "pair": (3.61530e-06, 3.61816e-06),
    "fcc": (1.83174e-06, 1.83319e-06),
    "agg": (1.89656e-06, 1.89806e-06),
}
SCENES = list(MEASURED)

_V = r"(none|\S+ s)"
LINE = re.compile(r"pair tbbm time step check: Rayleigh " + _V + r", bond " + _V
                  + r"(?: \(m_min (\S+) kg, K_b,max (\S+) N/m\))?; critical " + _V + r" \(eqs 18-21\); "
                  r"stability limit " + _V + r" \(2/omega_max of the bonds and contacts, (\d+) Lanczos steps\); "
                  r"timestep (\S+) s")


def agglomerate_subset(n: int = 150) -> tuple[np.ndarray, np.ndarray]:
    """The n spheres of the committed packing nearest its centroid (positions centred, radii)."""
    from tbbm import lammps_data
    d = lammps_data.read_data(DATA)
    c = d.positions.mean(axis=0)
    order = np.sort(np.argsort(np.linalg.norm(d.positions - c, axis=1), kind="stable")[:n])
    return d.positions[order] - c, d.radii[order]


AGG_X, AGG_R = agglomerate_subset()


def build(L, scene: str, dt: float, options: str = "contacts no") -> None:
    """The scene, bonded (unbreakable bonds), undamped, with small deterministic motion."""
    if scene == "pair":     # case 8g: the free pair with mixed initial motion
        scenes.box(L, -0.02, 0.02, boundary="f f f")
        scenes.spheres(L, [(0.0, 0.0, 0.0), (2 * R, 0.0, 0.0)], 2 * R)
    elif scene == "fcc":    # 177 spheres, 804 bonds (test_hard_cases.BALL)
        scenes.box(L, -0.03, 0.03, boundary="f f f")
        scenes.spheres(L, BALL, 2 * R)
    elif scene == "agg":    # 150 spheres of the paper's packing, 553 bonds
        scenes.box(L, -0.03, 0.03, boundary="f f f")
        for i, (p, r) in enumerate(zip(AGG_X, AGG_R)):
            L.command(f"create_atoms 1 single {p[0]:.17g} {p[1]:.17g} {p[2]:.17g} units box")
            L.command(f"set atom {i + 1} diameter {2 * r:.17g} density 2650")
    scenes.pair(L, options, STRONG)
    L.command("create_tbbm_bonds all multiplier 1.2")
    if scene == "pair":
        L.commands_string("set atom 1 vx 0.01 vy 0.02 vz -0.015 omega 100 -50 80\n"
                          "set atom 2 vx -0.01 vy -0.02 vz 0.015 omega -30 60 20\n")
    else:
        rng = np.random.default_rng(11)
        for i in range(L.get_natoms()):
            v, w = rng.normal(0, 1e-3, 3), rng.normal(0, 5.0, 3)
            L.command(f"set atom {i + 1} vx {v[0]:.17g} vy {v[1]:.17g} vz {v[2]:.17g} "
                      f"omega {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}")
    L.commands_string(f"""fix integ all nve/sphere
timestep {dt:.17g}
compute ke all ke
compute erot all erotate/sphere
compute pe all pe
variable E equal c_ke+c_erot+c_pe
thermo_style custom step v_E
thermo_modify lost ignore
""")


def energies(L, steps: int, chunk: int) -> np.ndarray:
    """E every `chunk` steps (inf once it diverged: atoms lost, a bond partner gone, E x 1e6)."""
    n0 = L.get_natoms()
    L.command("run 0")
    e = [L.extract_variable("E")]
    for _ in range(steps // chunk):
        try:
            L.command(f"run {chunk} pre no post no")
        except Exception:        # a bond partner left the box
            return np.array(e + [math.inf])
        e.append(L.extract_variable("E") if L.get_natoms() == n0 else math.inf)
        if not np.isfinite(e[-1]) or e[-1] > 1e6 * e[0]:
            break
    return np.array(e)


def assembled(L) -> tuple[np.ndarray, np.ndarray]:
    """The 6N x 6N stiffness of the intact bonds (section 3 element, global components; the
    element matrix written out here independently of the C++) and the lumped masses."""
    ids = scenes.by_id(L, "id").astype(int)
    x, m, r = scenes.by_id(L, "x"), scenes.by_id(L, "rmass"), scenes.by_id(L, "radius")
    index = {int(t): k for k, t in enumerate(ids)}
    K = np.zeros((6 * len(ids), 6 * len(ids)))
    for (a, b), s in scenes.bond_state(L).items():
        if s[-1] != 0:
            continue
        ia, ib = index[a], index[b]
        xh = (x[ib] - x[ia]) / np.linalg.norm(x[ib] - x[ia])
        ka, kt, k4, k2, l0 = (s[SLOT[k]] for k in ("KA", "KT", "K4", "K2", "L0"))
        Kloc = scenes.timoshenko_element(ka, kt, k4, k2, l0)
        y = np.cross(xh, np.eye(3)[np.argmin(np.abs(xh))])      # any frame about the axis
        y /= np.linalg.norm(y)
        Rm = np.array([xh, y, np.cross(xh, y)])                   # local = Rm global
        T = np.kron(np.eye(4), Rm)
        Ke = T.T @ Kloc @ T
        dofs = np.r_[6 * ia:6 * ia + 6, 6 * ib:6 * ib + 6]
        K[np.ix_(dofs, dofs)] += Ke
    inertia = 0.4 * m * r * r
    return K, np.column_stack([m, m, m, inertia, inertia, inertia]).ravel()


def omega_max(K: np.ndarray, M: np.ndarray) -> float:
    h = 1 / np.sqrt(M)
    return math.sqrt(np.linalg.eigvalsh(h[:, None] * K * h[None, :]).max())


def check_line(text: str) -> dict:
    """The last printed check line: the steps as strings without " s" ("none" where none)."""
    found = LINE.findall(text)
    assert found, text[-3000:]
    g = [v[:-2] if v.endswith(" s") else v for v in found[-1]]
    return dict(rayleigh=g[0], bond=g[1], m_min=g[2], kb_max=g[3], critical=g[4], stable=g[5],
                iterations=int(g[6]), timestep=g[7])


def msg(*parts: str) -> str:
    return r"^ERROR(?: on proc \d+)?: " + ".*".join(re.escape(p) for p in parts)


# --------------------------------------------------------------------------- eqs 18-21


@pytest.mark.parametrize("scene", ["fcc", "agg"])
def test_printed_critical_step_is_eqs_18_21_primary_form(tmp_path, scene):
    """The printed bond step is 2 sqrt(m_min / K_b,max) (lightest bonded particle, stiffest
    bond: the paper's eq 20), to 7 significant digits, not the old min over bonds of
    2 sqrt(min(m_a, m_b) / k_a) (which differs for the polydisperse agglomerate)."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        build(L, scene, 1e-9)
        L.command("run 0")
        st = scenes.bond_state(L)
        mass = dict(zip(scenes.by_id(L, "id").astype(int), scenes.by_id(L, "rmass")))
    finally:
        L.close()
    m = check_line(log.read_text())
    rayleigh, bond, m_min, kb_max, crit = (m[k] for k in ("rayleigh", "bond", "m_min", "kb_max", "critical"))
    assert rayleigh == "none"                        # contacts no
    ka = np.array([s[16] for s in st.values()])      # slot KA
    bonded = {t for key in st for t in key}
    expected = 2 * math.sqrt(min(mass[t] for t in bonded) / ka.max())
    assert bond == f"{expected:#.7g}" and crit == bond
    assert len(bond.split("e")[0].replace(".", "")) == 7     # 7 significant digits, trailing zeros too
    assert float(m_min) == pytest.approx(min(mass[t] for t in bonded), rel=1e-6)
    assert float(kb_max) == pytest.approx(ka.max(), rel=1e-6)
    old = min(2 * math.sqrt(min(mass[a], mass[b]) / s[16]) for (a, b), s in st.items())
    if scene == "agg":
        assert abs(old / expected - 1) > 0.03       # the two forms really differ here


def test_driver_critical_step_equals_lammps():
    """tbbm.scenarios.critical_step of the committed packing equals the pair style's value
    (compute tbbm/timestep value 3) for the impact scenario's materials and bonds."""
    from tbbm import lammps_data
    from tbbm.packing import Packing, PackingParams
    from tbbm.scenarios import ContactMaterial, ImpactScenario, critical_step

    s = ImpactScenario()
    d = lammps_data.read_data(DATA)
    p = Packing(positions=d.positions, radii=d.radii, params=PackingParams(), porosity=0.0, max_overlap=0.0,
                mean_overlap=0.0, method="data file", mould_diameter=0.0)
    driver = critical_step(p, s.density, s.particle, s.bonds)
    L = tbbm.new_lammps()
    try:
        L.commands_string(scenes.HEADER + f"boundary m m m\nread_data {DATA}\n")
        L.command(f"pair_style tbbm contacts no")     # the bond step alone, then with contacts
        L.command(f"pair_coeff * * {s.particle.keywords()} {s.bonds.keywords()}")
        L.command(f"create_tbbm_bonds all multiplier {s.bonds.multiplier:.17g} seed {s.bonds.seed}")
        L.commands_string("compute ts all tbbm/timestep\ntimestep 1e-9\nrun 0\n")
        bond_only = L.numpy.extract_compute("ts", 0, 1).copy()
        L.command(f"pair_style tbbm")
        L.command(f"pair_coeff * * {s.particle.keywords()} {s.bonds.keywords()}")
        L.command("run 0")
        full = L.numpy.extract_compute("ts", 0, 1).copy()
    finally:
        L.close()
    assert full[2] == pytest.approx(driver, rel=1e-12)
    assert driver == pytest.approx(full[0], rel=1e-12)              # Rayleigh governs the paper's case
    soft = ContactMaterial(G=1e-3, nu=s.particle.nu, e=s.particle.e, mu_s=s.particle.mu_s, mu_r=s.particle.mu_r)
    assert critical_step(p, s.density, soft, s.bonds) == pytest.approx(bond_only[1], rel=1e-12)   # bond step
    assert bond_only[1] == pytest.approx(4.437976e-06, rel=1e-6)


def test_compute_values_and_extract(tmp_path):
    """compute tbbm/timestep: 9 values equal to the printed line and to Pair::extract; the
    ratios use the current timestep; before any run it is an error, not a crash."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        build(L, "fcc", 1e-7)
        L.command("compute ts all tbbm/timestep")
        with pytest.raises(Exception, match="compute tbbm/timestep: no values yet"):
            L.numpy.extract_compute("ts", 0, 1)
        with pytest.raises(Exception, match="compute tbbm/timestep: no values yet"):
            L.extract_compute("ts", 0, 1)
        assert L.extract_pair("dt_stable") == 0.0
        L.command("thermo_style custom step c_ts[*]")
        L.command("run 0")
        v = L.numpy.extract_compute("ts", 0, 1).copy()
        ext = [L.extract_pair(k) for k in ("dt_rayleigh", "dt_bond", "dt_critical", "dt_stable", "omega_max")]
        L.command("timestep 2e-7")
        L.command("run 0")
        v2 = L.numpy.extract_compute("ts", 0, 1).copy()
        K, M = assembled(L)
    finally:
        L.close()
    assert len(v) == 9
    assert list(v[:4]) + [v[6]] == ext
    m = check_line(log.read_text())
    assert v[0] == 0.0 and m["rayleigh"] == "none"
    assert (m["bond"], m["critical"], m["stable"]) == (f"{v[1]:#.7g}", f"{v[2]:#.7g}", f"{v[3]:#.7g}")
    assert v[1] == pytest.approx(2 * math.sqrt(v[7] / v[8]), rel=1e-15) and v[2] == v[1]
    assert v[3] == pytest.approx(2 / v[6], rel=1e-15)
    assert v[4] == pytest.approx(1e-7 / v[2], rel=1e-15) and v[5] == pytest.approx(1e-7 / v[3], rel=1e-15)
    assert v2[5] == pytest.approx(2e-7 / v[3], rel=1e-15) and v2[3] == v[3] and v2[4] == 2 * v[4]
    assert v[3] == pytest.approx(2 / omega_max(K, M), rel=1e-5)


# --------------------------------------------------------------------------- stability limit


@pytest.mark.parametrize("scene", SCENES)
def test_stability_limit_matches_eigenvalues_and_measurement(scene):
    """2/omega_max from Lanczos equals numpy eigvalsh of the assembled system to 1e-5 (and is
    not above it: the reported omega^2 is the Ritz value plus its residual), and lies inside
    the measured divergence bracket (widened by 0.1 %).  eqs 18-21 overestimate it by 1/0.71,
    1/0.35, 1/0.41."""
    L = tbbm.new_lammps()
    try:
        build(L, scene, 1e-9)
        L.commands_string("compute ts all tbbm/timestep\nrun 0\n")
        v = L.numpy.extract_compute("ts", 0, 1).copy()
        K, M = assembled(L)
    finally:
        L.close()
    exact = 2 / omega_max(K, M)
    assert v[3] == pytest.approx(exact, rel=1e-5) and v[3] <= exact * (1 + 1e-12)
    lo, hi = MEASURED[scene]
    assert 0.999 * lo <= v[3] <= 1.001 * hi
    ratio = {"pair": 0.7071, "fcc": 0.354, "agg": 0.411}[scene]
    assert v[3] / v[2] == pytest.approx(ratio, abs=0.002)


@pytest.mark.parametrize("scene", SCENES)
def test_refused_just_above_the_limit_runs_just_below(scene):
    """dt_check error (the default): 1 % above the measured limit the run is refused with the
    stability message naming both numbers; 1 % below it runs and the energy stays bounded.
    And the limit is real: with dt_check no, 1 % above diverges within a few hundred steps."""
    lo, hi = MEASURED[scene]
    above, below = 1.01 * hi, 0.99 * lo
    L = tbbm.new_lammps()
    try:
        build(L, scene, above)
        L.command("compute ts all tbbm/timestep")
        with pytest.raises(Exception, match=msg(f"pair_style tbbm: timestep {above:.7g} s is above the stability "
                                                "limit ", " s of the bonded system (2/omega_max, omega_max = ",
                                                "rad/s", "use a timestep below ")) as err:
            L.command("run 0")
        stable = L.numpy.extract_compute("ts", 0, 1)[3]
        assert f"limit {stable:#.7g} s" in str(err.value)
    finally:
        L.close()

    L = tbbm.new_lammps()
    try:
        build(L, scene, below)
        e = energies(L, 3000, 100)
    finally:
        L.close()
    assert len(e) == 31 and np.isfinite(e).all(), f"diverged at 0.99 x the limit: {e[-3:]}"
    first, second = e[:16].max() / e[0], e[15:].max() / e[0]
    assert second < 20 and second < 1.3 * first, f"energy grows below the limit: {first:.3g} then {second:.3g}"

    L = tbbm.new_lammps()
    try:
        build(L, scene, above, "contacts no dt_check no")
        e = energies(L, 600, 20)
    finally:
        L.close()
    assert not (np.isfinite(e[-1]) and e[-1] < 1e6 * e[0]), f"no divergence at 1.01 x the limit: {e[-1] / e[0]:.3g}"


@pytest.mark.parametrize("mode", ["warn", "no"])
def test_dt_check_warn_and_no(tmp_path, mode):
    """Above both limits: dt_check warn gives the two warnings (the run goes on), dt_check no
    neither; the printed line is there in both cases.  Between them (above the stability
    limit, below the critical step): warn gives the 10 % and the stability warnings."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        build(L, "pair", 6e-6, f"contacts no dt_check {mode}")
        L.command("run 2")
        L.command("timestep 4e-6")
        L.command("run 2")
        assert L.get_thermo("step") == 4
    finally:
        L.close()
    text = log.read_text()
    assert len(LINE.findall(text)) == 2, text[-3000:]
    warnings = [re.sub(r" \(\S+:\d+\)$", "", l) for l in text.splitlines()
                if l.startswith("WARNING: pair_style tbbm")]      # without the (file:line) suffix
    if mode == "no":
        assert warnings == []
        return
    assert warnings == [
        "WARNING: pair_style tbbm: timestep 6e-06 s exceeds the critical step 5.115940e-06 s",
        "WARNING: pair_style tbbm: timestep 6e-06 s is above the stability limit 3.617516e-06 s of the bonded "
        "system (2/omega_max): the run will diverge",
        "WARNING: pair_style tbbm: timestep 4e-06 s is above 10% of the critical step 5.115940e-06 s",
        "WARNING: pair_style tbbm: timestep 4e-06 s is above the stability limit 3.617516e-06 s of the bonded "
        "system (2/omega_max): the run will diverge",
    ], "\n".join(warnings)


def test_critical_step_error_keeps_its_wording(lmp):
    """Above eqs 18-21 the old error comes first (the stability limit is lower still)."""
    build(lmp, "pair", 6e-6)
    with pytest.raises(Exception, match=msg("pair_style tbbm: timestep 6e-06 s exceeds the critical step "
                                            "5.115940e-06 s (use a timestep <= 5.115940e-07 s, 10% of critical, "
                                            "or pair_style tbbm dt_check warn)")):
        lmp.command("run 0")


def test_contact_stiffness_enters_the_stability_limit(lmp):
    """Two unbonded spheres pressed together by 2 um: omega_max is that of the Hertz tangent
    stiffness S_n = 2 E* sqrt(R* delta), S_t = 8 G* sqrt(R* delta) at the contact point
    (numpy, the 12 x 12 contact element from its energy), and it changes with the overlap."""
    Ra, Rb, delta = 0.7e-3, 0.8e-3, 2e-6
    scenes.box(lmp, -0.01, 0.01, ntypes=1)
    lmp.command(f"create_atoms 1 single 0 0 0 units box")
    lmp.command(f"create_atoms 1 single {Ra + Rb - delta:.17g} 0 0 units box")
    lmp.command(f"set atom 1 diameter {2 * Ra:.17g} density 2650")
    lmp.command(f"set atom 2 diameter {2 * Rb:.17g} density 2650")
    scenes.pair(lmp, "dt_check warn")
    lmp.commands_string("compute ts all tbbm/timestep\nfix integ all nve/sphere\ntimestep 1e-9\nrun 0\n")
    w = lmp.numpy.extract_compute("ts", 0, 1)[6]
    G, nu = 26e9, 0.2
    E = 2 * G * (1 + nu)
    Es = 1 / (2 * (1 - nu * nu) / E)
    Gs = 1 / (2 * (2 - nu) / G)
    Rs = Ra * Rb / (Ra + Rb)
    Sn, St = 2 * Es * math.sqrt(Rs * delta), 8 * Gs * math.sqrt(Rs * delta)
    # energy Sn dn^2/2 + St |t|^2/2 with n = x, t = Q (ua - ub) + (Ra ta + Rb tb) x n
    B = np.zeros((3, 12))                 # rows: dn, t_y, t_z
    B[0, 0], B[0, 6] = 1, -1
    for row, c in ((1, 1), (2, 2)):
        B[row, c], B[row, 6 + c] = 1, -1
    # (theta x x)_y = theta_z, (theta x x)_z = -theta_y
    B[1, 5], B[1, 11] = Ra, Rb
    B[2, 4], B[2, 10] = -Ra, -Rb
    K = B.T @ np.diag([Sn, St, St]) @ B
    m = 2650 * 4 / 3 * math.pi * np.array([Ra ** 3, Rb ** 3])
    inertia = 0.4 * m * np.array([Ra, Rb]) ** 2
    M = np.r_[[m[0]] * 3, [inertia[0]] * 3, [m[1]] * 3, [inertia[1]] * 3]
    assert w == pytest.approx(omega_max(K, M), rel=1e-6)
    # no overlap: no contact, nothing to bound
    lmp.command(f"set atom 2 x {Ra + Rb + 1e-6:.17g}")
    lmp.command("run 0")
    assert lmp.numpy.extract_compute("ts", 0, 1)[3] == 0.0


@needs_mpi
def test_stability_limit_periodic_and_two_ranks(tmp_path):
    """The FCC ball straddling the corner of a periodic box (bonds across the boundary, the
    Lanczos vector moved through ghosts and reverse comm) on 1 and 2 ranks: the same printed
    limit as the ball in open space (7 digits), and the same value to 1e-9 between rank counts."""
    L = tbbm.new_lammps()
    try:
        build(L, "fcc", 1e-9)
        L.commands_string("compute ts all tbbm/timestep\nrun 0\n")
        free = L.numpy.extract_compute("ts", 0, 1)[3]
    finally:
        L.close()
    half = 0.01
    pts = (BALL + np.array([half, half, 0.0]) + half) % (2 * half) - half
    restart = tmp_path / "ball.restart"
    L = tbbm.new_lammps()
    try:
        scenes.box(L, -half, half, boundary="p p p")
        scenes.spheres(L, pts, 2 * R)
        scenes.pair(L, "contacts no", STRONG)
        L.command("create_tbbm_bonds all multiplier 1.2")
        L.command(f"write_restart {restart}")
    finally:
        L.close()
    values = []
    for nproc in (1, 2):
        log = mpi_run(nproc, tmp_path / f"np{nproc}", f"""processors {nproc} 1 1
read_restart {restart}
compute ts all tbbm/timestep
fix integ all nve/sphere
timestep 1e-9
thermo_style custom step c_ts[4]
thermo_modify format float %.17g
run 0
""")
        assert check_line(log)["stable"] == f"{free:#.7g}"
        row = re.search(r"^\s*0\s+(\S+)\s*$", log, re.M)
        values.append(float(row.group(1)))
    assert values[0] == pytest.approx(free, rel=1e-9)
    assert values[1] == pytest.approx(values[0], rel=1e-9)


def test_timestep_kernels(tmp_path):
    """C++ unit tests of the stability kernels (tbbm_timestep.h): the bond element equals
    T^T K_local T of section 3, rigid modes load-free, the contact element's energy, the
    tridiagonal eigenvalue helper."""
    cxx = shutil.which("c++") or shutil.which("g++")
    if cxx is None:
        pytest.fail("a C++ compiler (c++ or g++) is needed to build the kernel tests")
    exe = tmp_path / "test_timestep_kernels"
    subprocess.run([cxx, "-std=c++17", "-O3", "-march=native", "-fno-math-errno", "-Wall", "-Werror",
                    f"-I{ROOT / 'src_lammps'}", str(ROOT / "tests" / "kernels" / "test_timestep_kernels.cpp"),
                    "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True)
    print(out.stdout)
    assert out.returncode == 0 and " 0 failed" in out.stdout, out.stdout
