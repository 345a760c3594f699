# SPDX-License-Identifier: GPL-2.0-only
"""Hard cases of docs/model.md §9: 1 (time step near the limit),
3 (large rotations), 4 (10-50 m/s impacts, hand-over to Hertz), 5 (periodic
and processor boundaries) and 7 (degenerate bonds).

"Survive" (section 9): no NaN or Inf, no lost atoms, energy bounded (and
non-increasing with dissipation), momenta conserved to round-off when there
are no walls and no rolling friction, loads objective, identical results
across rank counts.

Energies: E = translational + rotational kinetic energy + pair energy; the
pair energy is the bonds' elastic energy (section 8g formula, from the stored
loads) plus the Hertz normal energy of particle-particle contacts.  The wall's
elastic energy is not tallied, so during wall contact E is lower than the
mechanical energy: "E <= E0" is still the test of no spurious energy.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import tbbm
from mpi_runner import mpi_run, needs_mpi
from scenes import (by_id as local_by_id, PAPER_COEFFS, SLOT, STEEL_WALL, beam_constants, bond_state, box, pair,
                    fcc_ball, max_rel, spheres, timoshenko_element, two_spheres)

R = 0.75e-3                # sphere radius of cases 8f/8g
RHO = 2650.0
L0 = 2 * R                 # touching pair
MASS = RHO * 4.0 / 3.0 * math.pi * R ** 3
INERTIA = 0.4 * MASS * R * R
BEAM = beam_constants(3e9, 0.4, 0.45 * R, L0)
STRONG = PAPER_COEFFS.replace("sigma_c 300e6 sigma_t 23e6 sigma_s 10e6",
                              "sigma_c 300e12 sigma_t 23e12 sigma_s 10e12")   # never fails



# --------------------------------------------------------------------------- helpers


def energy_probe(L, every: int, extra: dict | None = None) -> list[str]:
    """fix vector `probe` sampling E (and `extra` name: expression pairs) every `every` steps."""
    L.commands_string("""compute ke all ke
compute erot all erotate/sphere
compute pe all pe
variable E equal c_ke+c_erot+c_pe
""")
    names = ["E"]
    for name, expr in (extra or {}).items():
        L.command(f"variable {name} equal {expr}")
        names.append(name)
    L.command(f"fix probe all vector {every} " + " ".join(f"v_{n}" for n in names))
    return names


def probe(L, names: list[str], nrows: int) -> dict[str, np.ndarray]:
    if len(names) == 1:      # fix vector with one value is a global vector
        a = np.array([[L.extract_fix("probe", 0, 1, i)] for i in range(nrows)])
    else:
        a = np.array([[L.extract_fix("probe", 0, 2, i, j) for j in range(len(names))] for i in range(nrows)])
    return {n: a[:, j] for j, n in enumerate(names)}


def counts(L) -> np.ndarray:
    """compute b tbbm/bonds: intact, broken T/S/C, near T/S, created, flipped."""
    return np.array(L.numpy.extract_compute("b", 0, 1), dtype=float).copy()


def angular_momentum(L) -> np.ndarray:
    x, v, w = local_by_id(L, "x"), local_by_id(L, "v"), local_by_id(L, "omega")
    m, r = local_by_id(L, "rmass"), local_by_id(L, "radius")
    return (m[:, None] * np.cross(x, v)).sum(0) + ((0.4 * m * r * r)[:, None] * w).sum(0)


def momentum(L) -> np.ndarray:
    return (local_by_id(L, "rmass")[:, None] * local_by_id(L, "v")).sum(0)


# 177 monodisperse spheres, 0.06 mm gaps (no overlap at creation), 804 bonds
BALL = fcc_ball(1.56e-3, 3.0 * 1.56e-3, 0.01e-3, 3)


def timoshenko_pair_matrices() -> tuple[np.ndarray, np.ndarray]:
    """12x12 stiffness (docs/model.md §3, bond along x) and mass matrix of the free pair."""
    K = timoshenko_element(BEAM["ka"], BEAM["kt"], BEAM["k4"], BEAM["k2"], L0)
    M = np.diag([MASS] * 3 + [INERTIA] * 3 + [MASS] * 3 + [INERTIA] * 3)
    return K, M


def omega_max() -> float:
    K, M = timoshenko_pair_matrices()
    assert np.allclose(K, K.T)
    mh = np.diag(1.0 / np.sqrt(np.diag(M)))
    w2 = np.linalg.eigvalsh(mh @ K @ mh)
    assert np.sum(np.abs(w2) < 1e-9 * w2.max()) == 6, "six rigid-body modes"
    return math.sqrt(w2.max())






def read_atom_dump(path: Path) -> tuple[list[str], np.ndarray]:
    lines = path.read_text().splitlines()
    start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    a = np.array([[float(v) for v in l.split()] for l in lines[start + 1:]])
    return lines[start].split()[2:], a[np.argsort(a[:, 0])]




# =========================================================================== case 1

def free_pair(L, dt: float) -> None:
    """Case 8g: undamped free pair with the 8f geometry and mixed initial motion."""
    box(L, -0.02, 0.02, boundary="m m m")
    spheres(L, [(0.0, 0.0, 0.0), (L0, 0.0, 0.0)], 2 * R)
    pair(L, "contacts no dt_check warn", STRONG)
    L.commands_string(f"""create_tbbm_bonds all multiplier 1.2
set atom 1 vx 0.01 vy 0.02 vz -0.015 omega 100 -50 80
set atom 2 vx -0.01 vy -0.02 vz 0.015 omega -30 60 20
fix integ all nve/sphere
timestep {dt:.17g}
compute b all tbbm/bonds
""")


def test_dt_near_limit_free_pair(tmp_path):
    """Bounded at 0.9 x 2/omega_max, diverging at 1.1 x, with the growth rate of
    velocity Verlet's unstable root.  omega_max is the largest eigenfrequency of
    the pair's 12x12 Timoshenko system (here the axial mode sqrt(2 k_a / m)).

    Note: the pair's eqs 18-21 check (2 sqrt(m_min/K_b,max), single mass on a spring) puts
    the critical step sqrt(2) higher; its stability check finds 2/omega_max itself and would
    refuse 1.1 x with `dt_check error`.  The scene runs with `dt_check warn`: at 0.9 x only the
    10 % warning, at 1.1 x the stability warning too (asserted here)."""
    wmax = omega_max()
    dt_crit = 2.0 / wmax
    assert dt_crit == pytest.approx(2.0 / math.sqrt(2 * BEAM["ka"] / MASS), rel=1e-9)

    # 0.9 x: energy oscillates (the modified energy of Verlet at omega dt = 1.8) but stays bounded
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        free_pair(L, 0.9 * dt_crit)
        names = energy_probe(L, 10)
        n = 20000
        L.command(f"run {n}")
        e = probe(L, names, n // 10 + 1)["E"]
        intact = counts(L)[0]
    finally:
        L.close()
    E0 = e[0]
    assert E0 == pytest.approx(1.5934e-8, rel=1e-4)      # section 8g
    assert np.isfinite(e).all() and intact == 1
    first, second = np.abs(e[: len(e) // 2] - E0).max() / E0, np.abs(e[len(e) // 2:] - E0).max() / E0
    assert second < 1.0, f"energy not bounded at 0.9 dt_crit: max |dE|/E0 = {second:.3g}"
    assert second < 1.5 * first + 0.05, f"energy grows at 0.9 dt_crit: {first:.3g} then {second:.3g}"
    assert "above 10% of the critical step" in log.read_text()
    assert "above the stability limit" not in log.read_text()

    # 1.1 x: the axial mode grows by |lambda| per step, lambda^2 - (2 - x^2) lambda + 1 = 0, x = omega dt
    x = 1.1 * dt_crit * wmax
    lam = abs(((2 - x * x) - math.sqrt((2 - x * x) ** 2 - 4)) / 2)
    log = tmp_path / "log-above.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        free_pair(L, 1.1 * dt_crit)
        names = energy_probe(L, 1)
        L.command("run 12")
        e = probe(L, names, 13)["E"]
    finally:
        L.close()
    assert f"is above the stability limit {dt_crit:#.7g} s of the bonded system" in log.read_text()
    assert e[12] > 1e6 * e[0], f"no divergence at 1.1 dt_crit: E12/E0 = {e[12] / e[0]:.3g}"
    growth = e[7:13] / e[6:12]
    assert growth == pytest.approx(lam ** 2, rel=0.03), f"growth per step {growth}, Verlet root^2 {lam ** 2:.4f}"


# =========================================================================== case 3

OMEGA = 1.0e4
DT_SPIN = 0.1 * 2.0 / math.sqrt(2 * BEAM["ka"] / MASS)       # 10 % of the pair's limit
TURNS = 100
N_SPIN = int(round(TURNS * 2 * math.pi / OMEGA / DT_SPIN))    # 173688 steps


def refresh_state(L) -> None:
    """After `set` moved bonded atoms the stored loads are those of the last step
    until the next increment (run setup adds none, hard case 6); one step of
    1e-30 s recomputes N = k_a (L - L0) without moving anything."""
    L.commands_string("timestep 1e-30\nrun 1 post no\nreset_timestep 0\n")
    L.command(f"timestep {DT_SPIN:.17g}")


def test_spinning_pair_axial_force_objective():
    """Prestressed pair spinning at 1e4 rad/s about z, bond in the xy plane, 100
    turns (the axis sweeps 36000 degrees): the axial force stays m Omega^2 L / 2
    (to 1e-3 at every sample, mean to 1e-3 of m Omega^2 L0 / 2), angular momentum
    is conserved to 1e-12, the bond never flips or breaks."""
    n_ss = lambda L: MASS * OMEGA ** 2 * L / 2          # noqa: E731 - centripetal force
    lss = L0 / (1.0 - MASS * OMEGA ** 2 / (2 * BEAM["ka"]))   # k_a (L - L0) = m Omega^2 L / 2
    L = tbbm.new_lammps()
    try:
        box(L, -0.01, 0.01)
        spheres(L, [(-L0 / 2, 0, 0), (L0 / 2, 0, 0)], 2 * R)
        pair(L, "", PAPER_COEFFS)
        v = OMEGA * lss / 2
        L.commands_string(f"""create_tbbm_bonds all multiplier 1.2
set atom 1 x {-lss / 2:.17g} vx 0 vy {-v:.17g} vz 0 omega 0 0 {OMEGA}
set atom 2 x {lss / 2:.17g} vx 0 vy {v:.17g} vz 0 omega 0 0 {OMEGA}
fix integ all nve/sphere
compute b all tbbm/bonds
compute bl all tbbm/bond/local
compute rN all reduce max c_bl[4] inputs local
compute rL all reduce max c_bl[3] inputs local
""")
        refresh_state(L)
        names = energy_probe(L, 50, {"N": "c_rN", "L": "c_rL", "ax": "x[2]-x[1]", "ay": "y[2]-y[1]"})
        L.command("run 0 post no")
        H0, P0 = angular_momentum(L), momentum(L)
        L.command(f"run {N_SPIN}")
        s = probe(L, names, N_SPIN // 50 + 1)
        H1, P1 = angular_momentum(L), momentum(L)
        c = counts(L)
    finally:
        L.close()
    assert np.isfinite(s["N"]).all()
    assert c[0] == 1 and c[7] == 0, f"bond broke or flipped: {c}"
    err = s["N"] / n_ss(s["L"]) - 1
    assert np.abs(err).max() < 1e-3, f"axial force off m Omega^2 L/2 by {np.abs(err).max():.3e}"
    assert s["N"].mean() == pytest.approx(n_ss(L0), rel=1e-3)
    assert np.linalg.norm(H1 - H0) < 1e-12 * np.linalg.norm(H0), f"angular momentum drift {H1 - H0}"
    assert np.linalg.norm(P1 - P0) < 1e-12 * MASS * OMEGA * L0
    swept = np.abs(np.diff(np.unwrap(np.arctan2(s["ay"], s["ax"])))).sum()
    assert swept == pytest.approx(TURNS * 2 * math.pi, rel=1e-2)
    assert np.abs(s["E"] / s["E"][0] - 1).max() < 1e-6


@pytest.fixture(scope="module", params=[0.1, 0.3], ids=["dt0.1", "dt0.3"])
def tumbling_triplet(request):
    """L-shaped bonded triplet (bonds 1-2 and 1-3), started as a rigid body spinning
    at 1e4 rad/s about (1,1,1)/sqrt(3), a non-principal axis: it tumbles and its
    bonds are bent and stretched by the centrifugal loads; 100 turns, at 0.1 and
    0.3 of the pair's stability limit 2/omega_max (3.6e-3 and 1.1e-2 rad per
    step).  Strengths are raised so that only the kinematics are tested."""
    dt = request.param / 0.1 * DT_SPIN
    nsteps = int(round(TURNS * 2 * math.pi / OMEGA / dt))
    pts = np.array([(0, 0, 0), (L0, 0, 0), (0, L0, 0)], float)
    pts -= pts.mean(0)
    axis = np.ones(3) / math.sqrt(3)
    L = tbbm.new_lammps()
    try:
        box(L, -0.01, 0.01)
        spheres(L, pts, 2 * R)
        pair(L, "contacts no", STRONG)    # no contacts: the Rayleigh step would stop the 0.3 run
        L.command("create_tbbm_bonds all multiplier 1.2")
        for i, p in enumerate(pts):
            v, w = OMEGA * np.cross(axis, p), OMEGA * axis
            L.command(f"set atom {i + 1} vx {v[0]:.17g} vy {v[1]:.17g} vz {v[2]:.17g} "
                      f"omega {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}")
        L.commands_string(f"""fix integ all nve/sphere
timestep {dt:.17g}
compute b all tbbm/bonds
compute bl all tbbm/bond/local
compute rT all reduce max c_bl[8] inputs local
""")
        every = 10
        names = energy_probe(L, every, {"sT": "c_rT", "ax": "x[2]-x[1]", "ay": "y[2]-y[1]", "az": "z[2]-z[1]"})
        L.command("run 0 post no")
        H0, P0 = angular_momentum(L), momentum(L)
        L.command(f"run {nsteps}")
        out = probe(L, names, nsteps // every + 1)
        out.update(H0=H0, P0=P0, H1=angular_momentum(L), P1=momentum(L), counts=counts(L),
                   finite=all(np.isfinite(local_by_id(L, k)).all() for k in ("x", "v", "f", "omega", "torque")),
                   fraction=request.param)
    finally:
        L.close()
    return out


def test_tumbling_triplet_objective(tumbling_triplet):
    """Angular momentum conserved to 1e-12, momentum stays zero, no flip, no
    break, axes swing through 180+ degrees."""
    s = tumbling_triplet
    assert s["finite"] and np.isfinite(s["E"]).all()
    c = s["counts"]
    assert c[0] == 2 and c[7] == 0, f"bonds broke or flipped: {c}"
    dH = np.linalg.norm(s["H1"] - s["H0"]) / np.linalg.norm(s["H0"])
    assert dH < 1e-12, f"angular momentum drift {dH:.3e}"
    assert np.linalg.norm(s["P1"] - s["P0"]) < 1e-12 * MASS * OMEGA * L0
    ax = np.stack([s["ax"], s["ay"], s["az"]], 1)
    ax /= np.linalg.norm(ax, axis=1)[:, None]
    assert np.degrees(np.arccos(np.clip(ax @ ax[0], -1, 1))).max() > 170.0
    steps = np.degrees(np.arccos(np.clip((ax[1:] * ax[:-1]).sum(1), -1, 1)))
    assert steps.sum() > 180.0 * TURNS


def test_tumbling_triplet_energy_conserved(tumbling_triplet):
    """No dissipation: E = KE + rotational KE + bond energy stays within 1e-4 over 100 turns
    at 0.1 of the limit and within 1e-3 at 0.3 (section 2b; the incremental moment law gains
    x9.5 at 0.1 and flips a bond at 0.3)."""
    s = tumbling_triplet
    e = s["E"]
    drift = np.abs(e / e[0] - 1).max()
    tol = 1e-4 if s["fraction"] == 0.1 else 1e-3
    print(f"triplet at {s['fraction']} of the limit: max |E/E0 - 1| = {drift:.2e}, "
          f"max tensile stress {s['sT'].max() / 1e6:.0f} MPa")
    assert drift < tol, f"energy of a free tumbling triplet changed by {drift:.3g}"


# =========================================================================== case 4

@pytest.mark.parametrize("speed", [10.0, 50.0])
def test_high_speed_impact(speed):
    """A 177-sphere bonded ball (804 bonds, cov 0.1) hits the steel wall at 10 and
    50 m/s: mass breakage, no NaN, no lost atoms, wall overlaps of several % of R,
    and the energy never exceeds its initial value (bond failures and the hand-over
    to Hertz contacts add none), with a clear loss at the end."""
    L = tbbm.new_lammps()
    try:
        box(L, -0.03, 0.03)
        spheres(L, BALL, 2 * R)
        pair(L, "", PAPER_COEFFS.replace("cov 0", "cov 0.1"))
        z_wall = BALL[:, 2].min() - R - 1e-6
        L.commands_string(f"""create_tbbm_bonds all multiplier 1.2 seed 4
fix w all tbbm/wall plane 0 0 {z_wall:.17g} 0 0 1 {STEEL_WALL}
velocity all set 0 0 {-speed} units box
fix integ all nve/sphere
timestep 8e-8
compute b all tbbm/bonds
compute zmin all reduce min z
""")
        n = 4000
        names = energy_probe(L, 10, {"zmin": "c_zmin", "nwall": "f_w[5]"})
        L.command(f"run {n}")
        s = probe(L, names, n // 10 + 1)
        c = counts(L)
        natoms = L.get_natoms()
        finite = all(np.isfinite(local_by_id(L, k)).all() for k in ("x", "v", "f", "omega", "torque"))
    finally:
        L.close()
    assert finite and np.isfinite(s["E"]).all()
    assert natoms == len(BALL)
    assert c[6] == 804
    broken = c[1] + c[2] + c[3] + c[7]
    assert broken > (0.5 if speed < 20 else 0.9) * c[6], f"too little breakage at {speed} m/s: {c}"
    overlap = (R - (s["zmin"] - z_wall)).max() / R
    assert overlap > (0.01 if speed < 20 else 0.03), f"wall overlap only {overlap:.3%} of R"
    E0 = s["E"][0]
    assert s["E"].max() <= E0 * (1 + 1e-9), f"energy rose above its initial value: {s['E'].max() / E0:.6f} E0"
    assert s["E"][-1] < 0.6 * E0


def test_bond_broken_under_overlap_hands_over_to_hertz():
    """Head-on approach of a touching bonded pair (e = 1, so no damping; sigma_c =
    1 MPa), with the paper's hand-over rule: the bond fails in compression while the spheres overlap, and on that
    very step the force on the particles is exactly the Hertz force of the
    overlap (no bond load left, no double counting); the pair then rebounds
    elastically with no more energy than it had."""
    v0 = 0.5
    L = tbbm.new_lammps()
    try:
        box(L, -0.01, 0.01)
        spheres(L, [(-R, 0, 0), (R, 0, 0)], 2 * R)
        pair(L, "handover paper", PAPER_COEFFS.replace("e 0.6", "e 1").replace("sigma_c 300e6", "sigma_c 1e6"))
        L.commands_string(f"""create_tbbm_bonds all multiplier 1.2
set atom 1 vx {v0}
set atom 2 vx {-v0}
fix integ all nve/sphere
timestep 8e-8
compute b all tbbm/bonds
""")
        names = energy_probe(L, 1, {"bc": "c_b[4]", "fx1": "fx[1]", "fy1": "fy[1]", "x1": "x[1]",
                                    "x2": "x[2]", "vx1": "vx[1]"})
        n = 600
        L.command(f"run {n}")
        s = probe(L, names, n + 1)
        c = counts(L)
    finally:
        L.close()
    assert c[3] == 1 and c[0] == 0, f"expected one compressive failure: {c}"
    k = int(np.argmax(s["bc"] > 0))
    delta = 2 * R - (s["x2"] - s["x1"])
    assert delta[k] > 0, "the bond must break while the spheres overlap"
    E, nu = 2 * 26e9 * 1.2, 0.2
    e_star = 1.0 / (2 * (1 - nu * nu) / E)
    hertz = -4.0 / 3.0 * e_star * math.sqrt(R / 2) * delta[k] ** 1.5      # on atom 1, along -x
    assert s["fx1"][k] == pytest.approx(hertz, rel=1e-12)
    assert abs(s["fy1"][k]) < 1e-12 * abs(hertz)
    assert s["fx1"][k - 1] != pytest.approx(-4.0 / 3.0 * e_star * math.sqrt(R / 2) * delta[k - 1] ** 1.5, rel=1e-3)
    after = s["E"][k:]
    assert np.abs(after / after[0] - 1).max() < 1e-3, "Hertz contact with e = 1 must conserve energy"
    assert after.max() <= s["E"][0]
    assert s["vx1"][-1] < -0.9 * v0, "the pair must rebound"


# =========================================================================== case 5

BOX_HALF = 0.01
RNG5 = np.random.default_rng(7)
V5 = np.array([20.0, -10.0, 5.0]) + RNG5.normal(0.0, 1.0, (len(BALL), 3))     # drift + agitation
W5 = RNG5.normal(0.0, 2000.0, (len(BALL), 3))
N5 = 1500


def periodic_cluster(L, centre: np.ndarray) -> None:
    """The ball centred at `centre` (wrapped into the periodic box), agitated and drifting."""
    box(L, -BOX_HALF, BOX_HALF, boundary="p p p")
    pts = (BALL + centre + BOX_HALF) % (2 * BOX_HALF) - BOX_HALF
    spheres(L, pts, 2 * R)
    pair(L, "rolling no", PAPER_COEFFS.replace("cov 0", "cov 0.1"))
    L.command("create_tbbm_bonds all multiplier 1.2 seed 5")
    for i in range(len(BALL)):
        v, w = V5[i], W5[i]
        L.command(f"set atom {i + 1} vx {v[0]:.17g} vy {v[1]:.17g} vz {v[2]:.17g} "
                  f"omega {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}")
    L.commands_string("fix integ all nve/sphere\ntimestep 8e-8\ncompute b all tbbm/bonds\n")


def test_periodic_boundary_equals_shifted_system():
    """A bonded ball straddling the corner x = y = box edge of a periodic box,
    drifting across it at 20 m/s while bonds break and contacts form, equals the
    same ball placed in the middle of the box: displacements, velocities, forces,
    torques and bond states to 1e-9 (round-off: the coordinates differ by the
    shift).  No walls, no rolling friction: momentum conserved to round-off."""
    corner = np.array([BOX_HALF, BOX_HALF, 0.0])
    out = []
    for centre in (corner, np.zeros(3)):
        L = tbbm.new_lammps()
        try:
            periodic_cluster(L, centre)
            L.command("run 0 post no")
            x0, img0, p0 = local_by_id(L, "x"), local_by_id(L, "image"), momentum(L)
            L.command(f"run {N5}")
            s = {k: local_by_id(L, k) for k in ("x", "v", "f", "omega", "torque")}
            s.update(x0=x0, crossed=int((local_by_id(L, "image") != img0).sum()), p0=p0, p1=momentum(L),
                     bonds=bond_state(L), counts=counts(L), natoms=L.get_natoms())
        finally:
            L.close()
        out.append(s)
    a, b = out
    assert a["natoms"] == b["natoms"] == len(BALL)
    assert a["crossed"] > 20 and b["crossed"] == 0, (a["crossed"], b["crossed"])
    assert b["counts"][1] + b["counts"][2] > 20, "bonds must break for the test to mean something"
    assert np.array_equal(a["counts"], b["counts"])
    span = 2 * BOX_HALF
    d = (a["x"] - corner) - b["x"]
    d -= span * np.round(d / span)                  # same point modulo the box
    assert np.abs(d).max() < 1e-9 * np.abs(b["x"]).max()
    for k in ("v", "f", "omega", "torque"):
        assert max_rel(b[k], a[k]) < 1e-9, f"{k} differs by {max_rel(b[k], a[k]):.3e}"
    assert a["bonds"].keys() == b["bonds"].keys()
    keys = sorted(b["bonds"])
    A = np.array([a["bonds"][q] for q in keys])
    B = np.array([b["bonds"][q] for q in keys])
    assert np.array_equal(A[:, -1], B[:, -1])
    for col in range(A.shape[1] - 1):
        assert max_rel(B[:, col], A[:, col]) < 1e-9, f"bond slot {col} differs"
    for s in (a, b):
        assert np.linalg.norm(s["p1"] - s["p0"]) < 1e-12 * np.linalg.norm(s["p0"])


@needs_mpi
def test_periodic_two_ranks_equal_one(tmp_path):
    """The straddling periodic ball on 1 rank and on 2 ranks (processors 2 1 1:
    rank boundaries at x = 0 and at the periodic edge, both through the ball)."""
    restart = tmp_path / "periodic.restart"
    L = tbbm.new_lammps()
    try:
        periodic_cluster(L, np.array([BOX_HALF, BOX_HALF, 0.0]))
        L.command(f"write_restart {restart}")
    finally:
        L.close()
    cols = "id xu yu zu vx vy vz fx fy fz omegax omegay omegaz tqx tqy tqz"
    dumps = []
    for nproc in (1, 2):
        d = tmp_path / f"np{nproc}"
        mpi_run(nproc, d, f"""processors {nproc} 1 1
read_restart {restart}
fix integ all nve/sphere
timestep 8e-8
compute b all tbbm/bonds
compute bl all tbbm/bond/local
thermo_style custom step atoms ke c_b[1] c_b[2] c_b[3]
thermo 500
dump d all custom {N5} atoms.dump {cols}
dump_modify d sort id format float %.17g
dump dl all local {N5} bonds.dump c_bl[*]
dump_modify dl format float %.17g
run {N5}
""")
        names, atoms = read_atom_dump(d / "atoms.dump")
        assert names == cols.split()
        lines = (d / "bonds.dump").read_text().splitlines()
        start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ENTRIES"))
        bonds = np.array([[float(v) for v in l.split()] for l in lines[start + 1:]])
        dumps.append((atoms, bonds[np.lexsort((bonds[:, 1], bonds[:, 0]))]))
    (a1, b1), (a2, b2) = dumps
    assert a1.shape == a2.shape == (len(BALL), 16)
    assert np.isfinite(a1).all() and np.isfinite(a2).all()
    for c in range(1, 16):
        assert max_rel(a1[:, c], a2[:, c]) < 1e-9, f"{cols.split()[c]} differs by {max_rel(a1[:, c], a2[:, c]):.3e}"
    assert b1.shape == b2.shape
    for c in (0, 1, 10, 11, 12, 13):          # partners, strengths, state: identical
        assert np.array_equal(b1[:, c], b2[:, c])
    assert (b1[:, 13] > 0).sum() > 20
    for c in range(2, 10):
        assert max_rel(b1[:, c], b2[:, c]) < 1e-9


@pytest.mark.parametrize("setting, message", [("newton off on", "newton on"), ("comm_modify vel no", "ghost velocities")])
def test_settings_that_would_break_rank_independence_are_refused(lmp, setting, message):
    """The pair needs newton on (each pair computed once, by its keeper's rank) and
    ghost velocities (the bond update uses the partner's omega); anything else is
    refused rather than silently giving rank-dependent results."""
    two_spheres(lmp, [(-R, 0, 0), (R, 0, 0)], 2 * R, lo=-0.01, hi=0.01)
    lmp.commands_string(f"create_tbbm_bonds all multiplier 1.2\n{setting}\nfix integ all nve/sphere\ntimestep 1e-8\n")
    with pytest.raises(Exception, match=message):
        lmp.command("run 1")


# =========================================================================== case 7



def test_zero_length_bond_is_an_error(lmp):
    two_spheres(lmp, [(0, 0, 0), (0, 0, 0)], 2 * R, lo=-0.01, hi=0.01)
    with pytest.raises(Exception, match="zero-length"):
        lmp.command("create_tbbm_bonds single 1 2")


def test_zero_length_bond_is_an_error_group(lmp):
    two_spheres(lmp, [(1e-3, 0, 0), (1e-3, 0, 0)], 2 * R, lo=-0.01, hi=0.01)
    with pytest.raises(Exception, match="zero-length"):
        lmp.command("create_tbbm_bonds all multiplier 1.2")


def test_zero_bond_radius_is_an_error(lmp):
    two_spheres(lmp, [(-R, 0, 0), (R, 0, 0)], 2 * R, lo=-0.01, hi=0.01)
    with pytest.raises(Exception, match="bond_radius"):
        lmp.command("create_tbbm_bonds single 1 2 bond_radius 0")


def test_zero_lambda_is_an_error(lmp):
    box(lmp, -0.01, 0.01)
    spheres(lmp, [(-R, 0, 0), (R, 0, 0)], 2 * R)
    lmp.command("pair_style tbbm")
    with pytest.raises(Exception, match="lambda"):
        lmp.command("pair_coeff * * " + PAPER_COEFFS.replace("lambda 0.45", "lambda 0"))


def test_zero_radius_is_an_error(lmp):
    """R = 0 after bonding: the pair's run check refuses it (zero mass cannot be
    set at all: LAMMPS rejects `set mass 0`)."""
    two_spheres(lmp, [(-R, 0, 0), (R, 0, 0)], 2 * R, lo=-0.01, hi=0.01)
    lmp.commands_string("create_tbbm_bonds all multiplier 1.2\nset atom 1 diameter 0\ntimestep 1e-9\n")
    with pytest.raises(Exception, match="radius"):
        lmp.command("run 0")
    with pytest.raises(Exception):
        lmp.command("set atom 2 mass 0")


def test_vanishing_bond_length_stiffness_caught_by_dt_check(lmp):
    """L0 = 1 nm: k_a ~ 1/L0 makes the critical step 4e-9 s; the run is refused, not NaN."""
    two_spheres(lmp, [(0, 0, 0), (1e-9, 0, 0)], 2 * R, lo=-0.01, hi=0.01)
    lmp.commands_string("create_tbbm_bonds single 1 2\nfix integ all nve/sphere\ntimestep 8e-8\n")
    with pytest.raises(Exception, match="exceeds the critical step"):
        lmp.command("run 1")


@pytest.mark.parametrize("options", ["", "contacts no"])
def test_bond_flipped_within_one_step_breaks_with_mode_4(lmp, options):
    """Swap the two ends by `set`: the axis reverses within one step, the bond
    breaks as flipped (mode 4) and no load or NaN results."""
    two_spheres(lmp, [(-R, 0, 0), (R, 0, 0)], 2 * R, options, lo=-0.01, hi=0.01)
    lmp.commands_string("""create_tbbm_bonds all multiplier 1.2
compute b all tbbm/bonds
compute br all tbbm/breaks
fix integ all nve/sphere
timestep 8e-8
set atom 1 vx 0.1 vy 0.05
set atom 2 vx -0.1 vy -0.05
run 10
""")
    lmp.command(f"set atom 1 x {R:.17g} y 0 z 0")
    lmp.command(f"set atom 2 x {-R:.17g} y 0 z 0")
    lmp.command("run 1")
    c = counts(lmp)
    assert c[7] == 1 and c[0] == 0, f"expected one flipped bond: {c}"
    rows = np.array(lmp.numpy.extract_compute("br", 2, 2)).reshape(-1, 11)
    assert rows.shape[0] == 1 and rows[0, 7] == 4
    for k in ("x", "v", "f", "omega", "torque"):
        assert np.isfinite(local_by_id(lmp, k)).all()


@pytest.mark.parametrize("options", ["", "contacts no"])
def test_coincident_bonded_atoms_error_or_break_without_nan(lmp, options):
    """Both ends of a bond moved onto one point (L = 0): either a deliberate error
    or the bond breaks (as degenerate/flipped); never NaN forces, positions or
    stored bond state."""
    two_spheres(lmp, [(-R, 0, 0), (R, 0, 0)], 2 * R, options, lo=-0.01, hi=0.01)
    lmp.commands_string("""create_tbbm_bonds all multiplier 1.2
compute b all tbbm/bonds
fix integ all nve/sphere
timestep 8e-8
run 5
set atom * x 0 y 0 z 0
""")
    try:
        lmp.command("run 2")
    except Exception as exc:  # noqa: BLE001 - LAMMPS raises plain Exception
        assert "tbbm" in str(exc), f"not a deliberate error: {exc}"
        return
    c = counts(lmp)
    assert c[0] == 0, f"the zero-length bond stayed intact: {c}"
    for k in ("x", "v", "f", "omega", "torque"):
        assert np.isfinite(local_by_id(lmp, k)).all(), f"{k} is not finite"
    (state,) = bond_state(lmp).values()
    assert np.isfinite(state).all(), f"stored bond state has NaN: {state}"


@pytest.mark.parametrize("target", ["pair", "wall"])
def test_blow_up_stops_with_a_clear_error(lmp, target):
    """A time step far too large for a hard contact: the overlap runs away within a few steps;
    the styles stop once it passes half the smaller radius, saying that the run is blowing up and
    what to do (not LAMMPS' 'Too many neighbor bins' many steps later); below that the contact
    runs as before."""
    two_spheres(lmp, [(-R, 0, 0), (R + 1e-6, 0, 0)], 2 * R, "contacts yes dt_check no", lo=-0.05, hi=0.05)
    if target == "wall":
        lmp.commands_string(f"""delete_atoms group all
create_atoms 1 single 0 0 {R + 1e-6} units box
set type 1 diameter {2 * R} density 2650
fix wall all tbbm/wall plane 0 0 0 0 0 1 {STEEL_WALL}
velocity all set 0 0 -50
""")
    else:
        lmp.commands_string("set atom 1 vx 50\nset atom 2 vx -50")
    # 1e-5 s: the spheres close 0.67 R (the wall 0.33 R) per step; a few hundred steps of
    # 1e-8 s would resolve this contact
    lmp.commands_string("fix integ all nve/sphere\ntimestep 1e-5")
    with pytest.raises(Exception, match=r"the run is blowing up .*Reduce the time step"):
        lmp.command("run 20")


def test_compression_failure_hands_energy_to_hertz(tmp_path):
    """A bonded pair driven together until the bond fails in compression (sigma_C = 300 MPa at
    0.2 mm overlap, 10 % of a radius): the Hertz contact that takes over is 14x stiffer there
    and holds 0.2 J more than the bond did.  That is the paper's model (handover paper); the run
    ends with a warning that gives the energy, equal to 8/15 E* sqrt(R*) delta^2.5 - N^2 / 2 k_a at the
    break (to 1e-4)."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        box(L, -0.01, 0.01)
        spheres(L, [(0, 0, 0), (2e-3, 0, 0)], 2e-3)
        pair(L, "rolling no handover paper", PAPER_COEFFS)
        L.commands_string("""create_tbbm_bonds all
group b id 2
fix push b move linear -1 0 0
compute br all tbbm/breaks
compute bl all tbbm/bond/local
timestep 1e-8
thermo_style custom step
run 25000
""")
        row = np.array(L.numpy.extract_compute("br", 2, 2)).reshape(-1, 11)[0]
        (bond,) = bond_state(L).values()
    finally:
        L.close()
    assert row[7] == 3, "the bond fails in compression"
    length, n_axial, ka = bond[SLOT["LPREV"]], bond[SLOT["N"]], bond[SLOT["KA"]]
    delta, rstar = 2e-3 - length, 0.5e-3
    estar = 1.0 / (2 * (1 - 0.2 ** 2) / (2 * 26e9 * 1.2))      # glass-glass, E = 2 G (1 + nu)
    expected = 8 / 15 * estar * math.sqrt(rstar) * delta ** 2.5 - n_axial ** 2 / (2 * ka)
    assert delta == pytest.approx(2.0e-4, rel=0.05) and expected > 0.1
    text = log.read_text()
    m = re.search(r"pair_style tbbm: 1 bonds broke while their particles overlapped; the Hertz contacts that "
                  r"took over held (\S+) J more", text)
    assert m, "the run must end with the hand-over warning"
    assert float(m.group(1)) == pytest.approx(expected, rel=1e-4)
