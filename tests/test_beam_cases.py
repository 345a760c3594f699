# SPDX-License-Identifier: GPL-2.0-only
"""Analytic verification cases 8a-8h of docs/model.md, run through LAMMPS.

Common chain set-up (section 8): spheres of R = 1 mm touching (L0 = 2 mm),
rho = 2650, E_B = 3 GPa, nu_B = 0.4, R_B = lambda R = 0.45 mm; no gravity and
no Hertz contact (contacts no: bonded pairs never see Hertz anyway).
Static cases relax with mass-proportional damping (fix viscous on v and
fix viscous/sphere on omega, critical for the lowest mode), with loads small
enough that the geometric deviation from linear theory stays near 1e-8.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import scenes
from scenes import ROW, SLOT

E_B, NU_B = 3e9, 0.4
RHO = 2650.0
R = 1e-3
L0 = 2 * R
MASS = RHO * 4 / 3 * math.pi * R ** 3
INERTIA = 0.4 * MASS * R ** 2


def chain_coeffs(lam: float) -> str:
    return (f"G 26e9 nu 0.2 e 0.6 mu_s 0.1 mu_r 0.045 bond_E {E_B} bond_nu {NU_B} lambda {lam} "
            "sigma_c 1e12 sigma_t 1e12 sigma_s 1e12 cov 0")


def make_chain(L, n: int, lam: float = 0.45, beam: str = "timoshenko", extra: str = "") -> None:
    scenes.box(L, -0.1, 0.1)
    scenes.chain(L, n, R, RHO)
    scenes.pair(L, f"contacts no beam {beam} {extra}", chain_coeffs(lam))
    L.command("create_tbbm_bonds all multiplier 1.2")


def relax(L, omega1: float, dt: float, group: str, t_decay: float = 18.0, extra: str = "") -> None:
    """Damped dynamics of `group`, critical for the lowest mode omega1, for t_decay/omega1
    (`extra`: more commands after the damping fixes, e.g. supports)."""
    L.commands_string(f"""
fix integ {group} nve/sphere
fix damp {group} viscous {2 * MASS * omega1:.17g}
fix dampw {group} viscous/sphere {2 * INERTIA * omega1:.17g}
{extra}
timestep {dt}
""")
    L.command(f"run {int(math.ceil(t_decay / (omega1 * dt)))}")


def tip_rotation(L, a: int, b: int, comp: int) -> float:
    """Rotation of sphere b about local axis comp (1 = y, 2 = z) from the state of bond (a, b):
    the chord rotation plus the end's stored deformational rotation (small rotations)."""
    s = scenes.bond_state(L)[(a, b)]
    phi_b = s[SLOT["TB"] + comp]
    x = s[SLOT["X"]:SLOT["X"] + 3]
    chord = math.atan2(x[1], x[0]) if comp == 2 else -math.atan2(x[2], x[0])
    return chord + phi_b


def cantilever_theory(n: int, rb: float, timoshenko: bool = True) -> tuple[float, float]:
    c = scenes.beam_constants(E_B, NU_B, rb, L0)
    ell = n * L0
    v = ell ** 3 / (3 * c["EI"]) + (ell / c["kGA"] if timoshenko else 0.0)
    return v, ell ** 2 / (2 * c["EI"])


# ---------------------------------------------------------------- (a) axial
def test_axial_stiffness_and_tensile_calibration(lmp):
    """8a: k_a = 3.3846e5 N/m, F = 1.0154e4 t, sigma/eps = 3 GPa; failure at 95.83 um, 32.436 N."""
    L = lmp
    scenes.box(L, -0.05, 0.05)
    scenes.spheres(L, [(0, 0, 0), (12.5e-3, 0, 0)], 2e-3, RHO)
    scenes.pair(L, "contacts no", chain_coeffs(0.45).replace("sigma_t 1e12", "sigma_t 23e6"))
    L.commands_string("""
create_tbbm_bonds single 1 2 bond_radius 0.67e-3
group a id 1
group b id 2
fix ma a move linear 0 0 0
fix mb b move linear 0.03 0 0
compute br all tbbm/breaks
timestep 1e-7
run 10000
""")
    s = scenes.bond_state(L)[(1, 2)]
    A = math.pi * 0.67e-3 ** 2
    ka = E_B * A / 12.5e-3
    assert s[SLOT["KA"]] == pytest.approx(3.3846e5, rel=1e-4)
    t = 10000 * 1e-7
    assert s[SLOT["N"]] == pytest.approx(ka * 0.03 * t, rel=1e-9)
    assert s[SLOT["N"]] / t == pytest.approx(1.0154e4, rel=1e-4)
    f = scenes.by_id(L, "f")
    assert f[1, 0] == pytest.approx(-s[SLOT["N"]], rel=1e-9)    # b pulled back towards a
    assert f[0, 0] == pytest.approx(s[SLOT["N"]], rel=1e-9)
    stress, strain = s[SLOT["N"]] / A, (s[SLOT["LPREV"]] - 12.5e-3) / 12.5e-3
    assert stress / strain == pytest.approx(3.0e9, rel=1e-9)

    # failure: first step with N >= sigma_T A, i.e. dL >= 23 MPa L0 / E
    dl_fail = 23e6 * 12.5e-3 / E_B
    assert dl_fail == pytest.approx(95.83e-6, rel=1e-4)
    step_fail = math.ceil(dl_fail / (0.03 * 1e-7) - 1e-9)
    L.command("run 25000")
    L.command("run 0")
    rows = L.numpy.extract_compute("br", 2, 2)    # local array
    assert rows is not None and len(rows) == 1
    step, tbreak, mode, sig_t = rows[0][0], rows[0][1], rows[0][7], rows[0][8]
    assert mode == 1    # tension
    assert step == step_fail
    assert tbreak == pytest.approx(3.194e-3, rel=2e-4)
    assert sig_t == pytest.approx(23e6, rel=1e-4)    # one step overshoots by 3e-5
    assert sig_t * A == pytest.approx(32.436, rel=1e-4)


# ---------------------------------------------------------------- (b) cantilever
CANTILEVER = [
    # n, lambda, v/P Timoshenko, v/P Euler-Bernoulli (docs/model.md, table of case 8b)
    (1, 0.45, 3.086014e-5, 2.759990e-5),
    (2, 1.0, 1.037454e-5, 9.054148e-6),
    (10, 0.45, 2.763250e-2, 2.759990e-2),
    (20, 0.45, 2.208644e-1, 2.207992e-1),
]


@pytest.mark.parametrize("n,lam,vt,ve", CANTILEVER)
@pytest.mark.parametrize("beam", ["timoshenko", "euler"])
def test_cantilever_tip_load(lmp, n, lam, vt, ve, beam):
    """8b: tip deflection P l^3/3EI + P l/kGA and rotation P l^2/2EI, loads along y and z."""
    L = lmp
    rb = lam * R
    timo = beam == "timoshenko"
    v_theory, rot_theory = cantilever_theory(n, rb, timo)
    assert v_theory == pytest.approx(vt if timo else ve, rel=1e-6)
    make_chain(L, n, lam, beam)
    P = 1e-4 * n * L0 / v_theory    # tip deflection 1e-4 of the length
    tip = n + 1
    m_eff = MASS * (1 + 0.24 * (n - 1))
    omega1 = math.sqrt(1 / (v_theory * m_eff))
    L.commands_string(f"""
group tip id {tip}
group free id 2:{tip}
fix load tip addforce 0 {P:.17g} {P / 2:.17g}
""")
    dt = 2e-7 if lam > 0.5 else 5e-7
    relax(L, omega1, dt, "free")
    x = scenes.by_id(L, "x")
    assert x[-1, 1] / P == pytest.approx(v_theory, rel=1e-4)
    assert x[-1, 2] / (P / 2) == pytest.approx(v_theory, rel=1e-4)    # same w along z
    assert tip_rotation(L, n, tip, 2) / P == pytest.approx(rot_theory, rel=1e-4)
    assert tip_rotation(L, n, tip, 1) / (P / 2) == pytest.approx(-rot_theory, rel=1e-4)    # theta_y = -theta_z


# ---------------------------------------------------------------- (c) simply supported
@pytest.mark.parametrize("n,lam,expected", [(20, 0.45, 1.381625e-2), (4, 1.0, 5.187272e-6)])
def test_simply_supported_midpoint_load(lmp, n, lam, expected):
    """8c static: v = P l^3/48EI + P l/(4 kGA) at the middle sphere; end rotation P l^2/16EI."""
    L = lmp
    c = scenes.beam_constants(E_B, NU_B, lam * R, L0)
    ell = n * L0
    v_theory = ell ** 3 / (48 * c["EI"]) + ell / (4 * c["kGA"])
    assert v_theory == pytest.approx(expected, rel=1e-6)
    make_chain(L, n, lam)
    P = 1e-4 * ell / v_theory
    mid = n // 2 + 1
    omega1 = math.sqrt(1 / (v_theory * MASS * (0.5 * (n - 1) + 1)))
    L.commands_string(f"""
group mid id {mid}
group ends id 1 {n + 1}
fix load mid addforce 0 {P:.17g} 0
""")
    relax(L, omega1, 2e-7 if lam > 0.5 else 5e-7, "all", extra="fix pin ends setforce 0 0 0")
    x = scenes.by_id(L, "x")
    assert x[mid - 1, 1] / P == pytest.approx(v_theory, rel=1e-4)
    if n == 20:
        end_rot = -tip_rotation(L, n, n + 1, 2)    # rotation at the far support
        assert end_rot / P == pytest.approx(ell ** 2 / (16 * c["EI"]), rel=1e-4)
        assert ell ** 2 / (16 * c["EI"]) == pytest.approx(1.034996, rel=1e-6)


def pinned_chain_mode(n: int, rb: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Lowest bending mode of the discrete pinned chain: lumped masses, sphere rotary inertia,
    exact Timoshenko elements (dofs v_i, theta_z,i; v_0 = v_n = 0)."""
    c = scenes.beam_constants(E_B, NU_B, rb, L0)
    k12 = 2 * (c["k4"] + c["k2"]) / L0 ** 2
    k6 = (c["k4"] + c["k2"]) / L0
    ke = np.array([[k12, k6, -k12, k6], [k6, c["k4"], -k6, c["k2"]],
                   [-k12, -k6, k12, -k6], [k6, c["k2"], -k6, c["k4"]]])
    nd = 2 * (n + 1)
    K = np.zeros((nd, nd))
    for e in range(n):
        K[2 * e:2 * e + 4, 2 * e:2 * e + 4] += ke
    M = np.diag([MASS, INERTIA] * (n + 1))
    keep = [d for d in range(nd) if d not in (0, 2 * n)]
    w2, vec = scipy.linalg.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)])
    full = np.zeros(nd)
    full[keep] = vec[:, 0]
    return math.sqrt(w2[0]) / (2 * math.pi), full[0::2], full[1::2]


@pytest.mark.parametrize("n,lam,f_doc", [(10, 0.45, 514.10), (10, 1.0, 2519.92)])
def test_simply_supported_first_frequency(lmp, tmp_path, n, lam, f_doc):
    """8c dynamic: first frequency equals the discrete eigenvalue to 1e-4."""
    f1, v_shape, w_shape = pinned_chain_mode(n, lam * R)
    assert f1 == pytest.approx(f_doc, abs=0.006)
    L = lmp
    make_chain(L, n, lam)
    V0 = 1e-3
    scale = V0 / np.max(np.abs(v_shape))
    for i in range(n + 1):
        L.command(f"set atom {i + 1} vy {scale * v_shape[i]:.17g} omega 0 0 {scale * w_shape[i]:.17g}")
    mid = n // 2 + 1
    out = tmp_path / "ymid.txt"
    dt = 5e-8 if lam > 0.5 else 2e-7
    periods = 4
    L.commands_string(f"""
group ends id 1 {n + 1}
fix integ all nve/sphere
fix pin ends setforce 0 0 0
variable ymid equal y[{mid}]
fix out all print 1 "$(step) ${{ymid}}" file {out} screen no
timestep {dt}
run {int(periods / (f1 * dt)) + 10}
""")
    data = np.loadtxt(out, comments="#")
    t, y = data[:, 0] * dt, data[:, 1]
    s = np.sign(y)
    idx = np.nonzero(s[1:] * s[:-1] < 0)[0]
    tz = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    half_periods = np.diff(tz)
    assert len(half_periods) >= 2 * periods - 2
    f_meas = 1 / (2 * half_periods.mean())
    assert f_meas == pytest.approx(f1, rel=1e-4)


# ---------------------------------------------------------------- (d) torsion
def test_torsion_static(lmp):
    """8d static: phi = T l / GJ = 289.799 rad/(N m) for N = 10, read from the bond state."""
    L = lmp
    n = 10
    make_chain(L, n)
    c = scenes.beam_constants(E_B, NU_B, 0.45 * R, L0)
    phi_per_T = n * L0 / c["GJ"]
    assert phi_per_T == pytest.approx(289.799, rel=1e-5)
    T = 1e-4 / phi_per_T
    omega1 = math.pi / 2 / (n * L0) * math.sqrt(c["GJ"] * L0 / INERTIA)    # clamped-free rod
    L.commands_string(f"""
group tip id {n + 1}
group free id 2:{n + 1}
fix twist tip tbbm/addtorque {T:.17g} 0 0
""")
    relax(L, omega1, 5e-7, "free", t_decay=20)
    st = scenes.bond_state(L)
    # twist = sum over the bonds of the ends' relative rotation about the axis
    phi = sum(s[SLOT["TB"]] - s[SLOT["TA"]] for s in st.values())
    assert phi / T == pytest.approx(phi_per_T, rel=1e-4)
    for r in scenes.bond_rows(L).values():    # every bond carries the torque: +T at b, -T at a
        assert r[ROW["MB"]] == pytest.approx(T, rel=1e-4)
        assert r[ROW["MA"]] == pytest.approx(-T, rel=1e-4)


def test_torsion_frequency(lmp, tmp_path):
    """8d dynamic: a free sphere twisting on one bond oscillates at sqrt(k_t/I_p)/2pi = 14.03 kHz."""
    L = lmp
    make_chain(L, 1)
    c = scenes.beam_constants(E_B, NU_B, 0.45 * R, L0)
    f_theory = math.sqrt(c["kt"] / INERTIA) / (2 * math.pi)
    assert f_theory == pytest.approx(14.03e3, rel=1e-3)
    out = tmp_path / "wx.txt"
    dt = 2e-8
    L.commands_string(f"""
set atom 2 omega 1.0 0 0
group tip id 2
fix integ tip nve/sphere
compute w tip property/atom omegax
compute wsum tip reduce sum c_w
variable wx equal c_wsum
fix out all print 1 "$(step) ${{wx}}" file {out} screen no
timestep {dt}
run {int(6 / (f_theory * dt))}
""")
    data = np.loadtxt(out, comments="#")
    t, w = data[:, 0] * dt, data[:, 1]
    s = np.sign(w)
    idx = np.nonzero(s[1:] * s[:-1] < 0)[0]
    tz = t[idx] - w[idx] * (t[idx + 1] - t[idx]) / (w[idx + 1] - w[idx])
    f_meas = 1 / (2 * np.diff(tz).mean())
    assert f_meas == pytest.approx(f_theory, rel=1e-4)


# ---------------------------------------------------------------- (e) pure bending
@pytest.mark.parametrize("beam", ["timoshenko", "euler"])
def test_pure_bending(lmp, beam):
    """8e: couple on the tip: theta = M l/EI, v_i = M x_i^2/2EI (2.069993 m/(N m) at the tip),
    independent of Phi; a couple about y gives w_tip/M = -2.069993."""
    L = lmp
    n = 10
    make_chain(L, n, beam=beam)
    c = scenes.beam_constants(E_B, NU_B, 0.45 * R, L0)
    ell = n * L0
    assert ell ** 2 / (2 * c["EI"]) == pytest.approx(2.069993, rel=1e-6)
    M = 1e-4 * ell / (ell ** 2 / (2 * c["EI"]))
    v_tip = ell ** 2 / (2 * c["EI"])
    omega1 = math.sqrt(1 / ((ell ** 3 / (3 * c["EI"])) * MASS * (1 + 0.24 * (n - 1))))
    L.commands_string(f"""
group tip id {n + 1}
group free id 2:{n + 1}
fix couple tip tbbm/addtorque 0 {M / 2:.17g} {M:.17g}
""")
    relax(L, omega1, 5e-7, "free")
    x = scenes.by_id(L, "x")
    xi = 2 * R * np.arange(n + 1)
    np.testing.assert_allclose(x[1:, 1] / M, xi[1:] ** 2 / (2 * c["EI"]), rtol=1e-4)
    assert x[-1, 1] / M == pytest.approx(v_tip, rel=1e-4)
    assert x[-1, 2] / (M / 2) == pytest.approx(-v_tip, rel=1e-4)
    assert tip_rotation(L, n, n + 1, 2) / M == pytest.approx(ell / c["EI"], rel=1e-4)
    assert ell / c["EI"] == pytest.approx(206.9993, rel=1e-6)


# ---------------------------------------------------------------- (f) doublet failure
DOUBLET_R = 0.75e-3


def doublet(L, coeff_extra: str = "") -> None:
    scenes.box(L, -0.01, 0.01)
    scenes.spheres(L, [(0, 0, 0), (2 * DOUBLET_R, 0, 0)], 2 * DOUBLET_R, RHO)
    coeffs = scenes.PAPER_COEFFS + coeff_extra
    scenes.pair(L, "contacts no", coeffs)
    L.commands_string("""
create_tbbm_bonds all multiplier 1.2
compute br all tbbm/breaks
compute bl all tbbm/bond/local
""")


def break_row(L):
    L.command("run 0")
    rows = L.numpy.extract_compute("br", 2, 2)
    assert rows is not None and len(rows) == 1, "exactly one break expected"
    return rows[0]


def test_doublet_pull_off(lmp):
    """8f: pull-off at F = sigma_T A = 8.2305 N, dL = 11.500 um, within one step."""
    L = lmp
    doublet(L)
    v, dt = 1e-3, 1e-8
    L.commands_string(f"""
group b id 2
fix mb b move linear {v} 0 0
timestep {dt}
run 1200000
""")
    row = break_row(L)
    A = math.pi * (0.45 * DOUBLET_R) ** 2
    assert A == pytest.approx(3.5785e-7, rel=1e-4)
    dl_break = row[0] * v * dt
    assert dl_break == pytest.approx(11.500e-6, abs=v * dt)
    assert row[7] == 1
    assert row[8] * A == pytest.approx(8.2305, rel=1e-4)


@pytest.mark.parametrize("kind", ["bending", "twist"])
def test_doublet_bending_and_twist_failure(lmp, kind):
    """8f: pure bending fails in tension at M = 6.9445e-4 N m (relative rotation 0.034074 rad);
    pure twist fails in shear at T = 6.0387e-4 N m (0.041481 rad).  Rotations are imposed
    kinematically: no integrator, constant omega_a = -omega_b."""
    L = lmp
    doublet(L)
    w, dt = 1.0, 1e-7
    if kind == "bending":
        L.command(f"set atom 1 omega 0 {w} 0")
        L.command(f"set atom 2 omega 0 {-w} 0")
        rel_expected, mode, moment = 0.034074, 1, 6.9445e-4
    else:
        L.command(f"set atom 1 omega {w} 0 0")
        L.command(f"set atom 2 omega {-w} 0 0")
        rel_expected, mode, moment = 0.041481, 2, 6.0387e-4
    L.command(f"timestep {dt}")
    L.command("run 300000")
    row = break_row(L)
    rel = 2 * w * dt * row[0]
    assert rel == pytest.approx(rel_expected, abs=2 * w * dt + 5e-7)
    assert row[7] == mode
    r = scenes.bond_rows(L)[(1, 2)]
    m_break = abs(r[ROW["MA"] + (1 if kind == "bending" else 0)])
    assert m_break == pytest.approx(moment, rel=1e-4)


def test_doublet_transverse_offset(lmp):
    """8f: transverse offset with rotations held: M_a = M_b = Q L0/2; tension fails first at
    Q = 0.92593 N, w = 12.544 um in linear theory (shear stress then 3.45 MPa).

    The model is geometrically exact: the offset also stretches the bond by w^2/2L0, whose
    axial stress (0.1 MPa) adds to the 23 MPa bending stress, so the bond breaks 0.45 % before
    the linear value.  The exact break point of this kinematics is solved below and must be
    hit within one step; the linear values are checked to that 0.5 %."""
    L = lmp
    doublet(L)
    v, dt = 1e-3, 1e-8
    L.commands_string(f"""
group b id 2
fix mb b move linear 0 {v} 0
timestep {dt}
run 1400000
""")
    row = break_row(L)
    w_break = row[0] * v * dt
    rb, l0 = 0.45 * DOUBLET_R, 2 * DOUBLET_R
    c = scenes.beam_constants(E_B, NU_B, rb, l0)

    def tensile(w):
        m = (c["k4"] + c["k2"]) * math.atan(w / l0)
        n = c["ka"] * (math.hypot(l0, w) - l0)
        return n / c["A"] + rb * m / c["I"] - 23e6

    w_exact = scipy.optimize.brentq(tensile, 1e-6, 20e-6, xtol=1e-15)
    assert w_break == pytest.approx(w_exact, abs=1.01 * v * dt)
    assert w_break == pytest.approx(12.544e-6, rel=5e-3)
    assert row[7] == 1
    r = scenes.bond_rows(L)[(1, 2)]
    q = (r[ROW["MA"] + 2] + r[ROW["MB"] + 2]) / r[ROW["L"]]
    assert abs(q) == pytest.approx(0.92593, rel=5e-3)
    assert r[ROW["MA"] + 2] == pytest.approx(r[ROW["MB"] + 2], rel=1e-6)
    assert row[9] == pytest.approx(3.45e6, rel=5e-3)


# ---------------------------------------------------------------- (g) energy
@pytest.mark.parametrize("dt,max_dev,max_drift", [(5.12e-7, 3.7e-3, 1.5e-5), (1.02e-7, 1.5e-4, 7e-7)])
def test_energy_undamped_pair(lmp, tmp_path, dt, max_dev, max_drift):
    """8g: KE + rotational KE + bond energy of a free pair; deviation at most 2x the prototype's,
    drift below 1e-4 (and 2x the prototype's)."""
    L = lmp
    doublet(L)
    L.commands_string("""
set atom 1 vx 0.01 vy 0.02 vz -0.015 omega 100 -50 80
set atom 2 vx -0.01 vy -0.02 vz 0.015 omega -30 60 20
fix integ all nve/sphere
compute rot all erotate/sphere
variable etot equal ke+c_rot+pe
""")
    out = tmp_path / "e.txt"
    L.commands_string(f"""
timestep {dt}
thermo_style custom step ke c_rot pe
fix out all print 10 "$(step) ${{etot}}" file {out} screen no
run {int(round(2e-3 / dt))}
""")
    e = np.loadtxt(out, comments="#")[:, 1]
    e0 = e[0]
    assert e0 == pytest.approx(1.5934e-8, rel=1e-4)
    dev = np.max(np.abs(e - e0)) / e0
    n = len(e) // 10
    drift = abs(e[-n:].mean() - e[:n].mean()) / e0
    assert dev <= 2 * max_dev
    assert drift <= 2 * max_drift < 1e-4


# ---------------------------------------------------------------- (h) rigid-body invariance
def test_rigid_translation_block(lmp):
    """8h: a 3x3x3 bonded block (54 bonds) translating at (1, -2, 0.5) m/s keeps every load < 1e-9 N."""
    L = lmp
    scenes.box(L, -0.05, 0.05)
    pts = [(2 * R * i, 2 * R * j, 2 * R * k) for i in range(3) for j in range(3) for k in range(3)]
    scenes.spheres(L, pts, 2 * R, RHO)
    scenes.pair(L, "contacts yes", chain_coeffs(0.45))
    L.commands_string("""
create_tbbm_bonds all multiplier 1.2
velocity all set 1 -2 0.5
fix integ all nve/sphere
compute bn all tbbm/bonds
timestep 2e-7
run 2000
""")
    assert L.numpy.extract_compute("bn", 0, 1)[0] == 54
    rows = scenes.bond_rows(L)
    assert len(rows) == 54
    loads = np.array([np.r_[r[ROW["N"]], r[ROW["MA"]:ROW["MA"] + 3], r[ROW["MB"]:ROW["MB"] + 3]]
                      for r in rows.values()])
    assert np.max(np.abs(loads)) < 1e-9
    assert np.max(np.abs(scenes.by_id(L, "f"))) < 1e-9


@pytest.mark.parametrize("axis", [(0, 0, 1), (1, 0, 0), (1, 2, 3)])
@pytest.mark.parametrize("steps_per_turn", [100, 10000])
def test_prestressed_rigid_rotation(lmp, axis, steps_per_turn):
    """8h: pull a pair to N0 = 1 N, bend it by rotating a alone, then rotate both rigidly
    (fix move rotate: exact positions, omega set) by 90 and 360 degrees: local N and M
    unchanged to 1e-10."""
    L = lmp
    doublet(L)
    ka = scenes.beam_constants(E_B, NU_B, 0.45 * DOUBLET_R, 2 * DOUBLET_R)["ka"]
    dt = 1e-7
    L.commands_string(f"""
timestep {dt}
set atom 2 x {2 * DOUBLET_R + 1.0 / ka:.17g}
run 1
set atom 1 omega 0 {1e-3 / dt} {0.5e-3 / dt}
run 1
set atom 1 omega 0 0 0
run 1
""")
    def loads():
        r = scenes.bond_rows(L)[(1, 2)]
        return np.r_[r[ROW["N"]], r[ROW["MA"]:ROW["MA"] + 3], r[ROW["MB"]:ROW["MB"] + 3]]

    def rotations():
        s = scenes.bond_state(L)[(1, 2)]
        return s[SLOT["TA"]:SLOT["TB"] + 3]

    loads0, rot0 = loads(), rotations()
    assert loads0[0] == pytest.approx(1.0, rel=1e-9)
    assert np.max(np.abs(loads0[1:])) > 1e-5    # really bent
    period = steps_per_turn * dt
    cx = 0.5 * (2 * DOUBLET_R + 1.0 / ka)
    L.command(f"fix spin all move rotate {cx:.17g} 0 0 {axis[0]} {axis[1]} {axis[2]} {period:.17g}")
    for turns in (0.25, 1.0):
        L.command(f"run {int(round(steps_per_turn * (turns - (0.25 if turns == 1.0 else 0))))}")
        # N and the moments, each to its own scale.  The moments inherit the round-off of the
        # axis (~1e-16 rad a step, a random walk into the stored rotation): 1.1e-10 of a 1e-3 rad
        # bend after 12,500 steps, hence 1e-9 for them (a first-order frame error is 1e-4)
        now, tol = loads(), 1e-10 if steps_per_turn <= 100 else 1e-9
        assert np.max(np.abs(now - loads0)) < 1e-10 * np.max(np.abs(loads0))    # docs/model.md 8h's measure
        assert abs(now[0] - loads0[0]) < 1e-10 * abs(loads0[0])
        assert np.max(np.abs(now[1:] - loads0[1:])) < tol * np.max(np.abs(loads0[1:]))
        assert np.max(np.abs(rotations() - rot0)) < tol * np.max(np.abs(rot0))


def test_free_spin_pair(lmp):
    """8h: a pair spinning at 5000 rad/s about an axis normal to the bond conserves angular
    momentum to 1e-12 and carries a mean axial force m Omega^2 L0/2 = 0.08780 N within 0.1 %."""
    L = lmp
    scenes.box(L, -0.01, 0.01)
    h = DOUBLET_R
    scenes.spheres(L, [(-h, 0, 0), (h, 0, 0)], 2 * DOUBLET_R, RHO)
    scenes.pair(L, "contacts no", scenes.PAPER_COEFFS)
    W = 5000.0
    m = RHO * 4 / 3 * math.pi * DOUBLET_R ** 3
    L.commands_string(f"""
create_tbbm_bonds all multiplier 1.2
set atom 1 vy {-W * h:.17g} omega 0 0 {W}
set atom 2 vy {W * h:.17g} omega 0 0 {W}
fix integ all nve/sphere
timestep 1e-7
""")

    def angmom():
        x, v, w = (scenes.by_id(L, k) for k in ("x", "v", "omega"))
        return m * np.cross(x, v).sum(axis=0) + 0.4 * m * DOUBLET_R ** 2 * w.sum(axis=0)

    l0 = angmom()
    n_samples, nsum = 0, 0.0
    for _ in range(200):    # ~1.3 turns, sampled every 63 steps
        L.command("run 63 pre no post no")
        nsum += scenes.bond_state(L)[(1, 2)][SLOT["N"]]
        n_samples += 1
    l1 = angmom()
    assert np.max(np.abs(l1 - l0)) / np.linalg.norm(l0) < 1e-12
    n_expected = m * W ** 2 * 2 * DOUBLET_R / 2
    assert n_expected == pytest.approx(0.08780, rel=1e-3)
    assert nsum / n_samples == pytest.approx(n_expected, rel=1e-3)
