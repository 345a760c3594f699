# SPDX-License-Identifier: GPL-2.0-only
"""The bond law is hyperelastic (docs/model.md §2b): its loads are the
gradient of the stored energy U = N^2/2k_a + theta^T K theta / 2, so an
undamped bonded system keeps its energy over long runs.

- Case 8g long run: the free pair, 2e5 steps at 0.1, 0.3, 0.5 and 0.9 of its
  stability limit 2/omega_max: no secular drift, bounded oscillation.  The
  incremental (Option B) moment law drifted +9.6e-4 at 0.1 and x300 at 0.9.
- Force and torque are minus the gradient of U: central differences of the
  pair energy of a bonded 13-sphere cluster with stored rotations, against
  each particle's position and against a small rotation of each particle.
"""

from __future__ import annotations

import numpy as np
import pytest

import tbbm
from scenes import box, by_id, pair, spheres
from test_hard_cases import R, STRONG, energy_probe, fcc_ball, free_pair, omega_max, probe


# ---------------------------------------------------------------- 8g long run

@pytest.mark.parametrize("fraction", [0.1, 0.3, 0.5, 0.9])
def test_free_pair_energy_long_run(fraction):
    """2e5 steps of the 8g pair at `fraction` of 2/omega_max: drift (mean of the last tenth
    minus mean of the first tenth, over E0) below 1e-5; the second half's largest deviation at
    most 1.1x the first half's (velocity Verlet's energy error oscillates, it must not grow)."""
    dt = fraction * 2.0 / omega_max()
    n = 200_000
    every = 1     # every step: sparser samples alias the fast modes and bias the means
    L = tbbm.new_lammps()
    try:
        free_pair(L, dt)
        names = energy_probe(L, every)
        L.command(f"run {n}")
        e = probe(L, names, n // every + 1)["E"]
        intact = np.array(L.numpy.extract_compute("b", 0, 1))[0]
    finally:
        L.close()
    e0 = e[0]
    assert e0 == pytest.approx(1.5934e-8, rel=1e-4)      # section 8g
    assert intact == 1 and np.isfinite(e).all()
    tenth = len(e) // 10
    drift = abs(e[-tenth:].mean() - e[:tenth].mean()) / e0
    half = len(e) // 2
    first, second = np.abs(e[:half] - e0).max() / e0, np.abs(e[half:] - e0).max() / e0
    print(f"fraction {fraction}: drift {drift:.2e}, max deviation {first:.3e} then {second:.3e}")
    assert drift < 1e-5, f"energy drift {drift:.3e} over 2e5 steps at {fraction} of the limit"
    assert second <= 1.1 * first, f"energy oscillation grows: {first:.3e} then {second:.3e}"


# ---------------------------------------------------------------- loads = -grad U

# centre + 12 neighbours of the FCC ball, 0.06 mm gaps: 36 bonds
CLUSTER = fcc_ball(1.56e-3, 1.6e-3, 0.01e-3, 5)


def loaded_cluster(L):
    """The cluster bonded, then driven for 300 steps with random velocities and spins so that
    every bond is stretched, bent and twisted (rotations of order 1e-3 rad stored), then
    stopped: no integrator, v = omega = 0."""
    box(L, -0.01, 0.01)
    spheres(L, CLUSTER, 2 * R)
    pair(L, "contacts no", STRONG)
    rng = np.random.default_rng(11)
    L.command("create_tbbm_bonds all multiplier 1.2")
    for i in range(len(CLUSTER)):
        v, w = rng.normal(0, 0.05, 3), rng.normal(0, 150.0, 3)
        L.command(f"set atom {i + 1} vx {v[0]:.17g} vy {v[1]:.17g} vz {v[2]:.17g} "
                  f"omega {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}")
    L.commands_string("""fix integ all nve/sphere
timestep 1e-7
thermo_style custom step pe
thermo_modify format float %.17g
run 300
unfix integ
velocity all set 0 0 0 units box
set group all omega 0 0 0
compute bl all tbbm/bond/local
""")


def energy_after_one_step(L, state: str) -> float:
    """Restore the bond state, take one step without moving anything further, return U."""
    L.command(f"read_tbbm_bonds {state}")
    L.command("run 1 post no")
    return L.get_thermo("pe")


def test_loads_are_minus_the_energy_gradient(tmp_path):
    """F_k = -dU/dx_k and tau_k = -dU/dalpha_k (a rotation alpha of particle k alone),
    central differences with eps = 1e-9 m and 1e-7 rad, to 1e-6 of the largest load.  The
    rotational check fails without the inverse-Jacobian and axial-mean terms of section 2b."""
    L = tbbm.new_lammps()
    try:
        loaded_cluster(L)
        state = tmp_path / "state.bonds"
        L.command(f"write_tbbm_bonds {state}")
        L.command("run 0 post no")
        rows = np.array(L.numpy.extract_compute("bl", 2, 2))
        assert len(rows) == 36
        assert np.abs(rows[:, 17:23]).max() > 1e-5, "moments must be non-trivial"
        f0, t0, x0 = by_id(L, "f"), by_id(L, "torque"), by_id(L, "x")
        u0 = L.get_thermo("pe")
        assert u0 > 0
        dt = 1e-7
        eps_x, eps_a = 1e-9, 1e-7
        n = len(CLUSTER)
        fd_f, fd_t = np.zeros((n, 3)), np.zeros((n, 3))
        for k in range(n):
            L.command(f"group g{k + 1} id {k + 1}")
        for k in range(n):
            for c in range(3):
                # the displacement happens within the step (fix move, exact v dt), as in a run:
                # a move between runs would be taken as a rigid one (the frame follows the chord)
                u = []
                for sgn in (1, -1):
                    v = np.zeros(3)
                    v[c] = sgn * eps_x / dt
                    L.command(f"fix mv g{k + 1} move linear {v[0]:.17g} {v[1]:.17g} {v[2]:.17g}")
                    u.append(energy_after_one_step(L, state))
                    L.command("unfix mv")
                    L.command(f"set atom {k + 1} x {x0[k, 0]:.17g} y {x0[k, 1]:.17g} z {x0[k, 2]:.17g} "
                              "vx 0 vy 0 vz 0 omega 0 0 0")
                fd_f[k, c] = -(u[0] - u[1]) / (2 * eps_x)
                u = []
                for sgn in (1, -1):
                    w = np.zeros(3)
                    w[c] = sgn * eps_a / dt
                    L.command(f"set atom {k + 1} omega {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}")
                    u.append(energy_after_one_step(L, state))
                L.command(f"set atom {k + 1} omega 0 0 0")
                fd_t[k, c] = -(u[0] - u[1]) / (2 * eps_a)
    finally:
        L.close()
    ferr = np.abs(fd_f - f0).max() / np.abs(f0).max()
    terr = np.abs(fd_t - t0).max() / np.abs(t0).max()
    print(f"force vs -dU/dx: {ferr:.2e}; torque vs -dU/dalpha: {terr:.2e}")
    assert ferr < 1e-6, f"force differs from -grad U by {ferr:.3e} of the largest force"
    assert terr < 1e-6, f"torque differs from -dU/dalpha by {terr:.3e} of the largest torque"
