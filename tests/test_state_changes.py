# SPDX-License-Identifier: GPL-2.0-only
"""State changes between runs keep the bond state right (issue: no silent wrong answers).

- Run setup adds no increment, whichever way the run starts: `run N`, `run N pre no`,
  after `reset_timestep` (the setup used to be recognised by its step number, so
  `reset_timestep` + `run N pre no` added one spurious step at full-step omega).
"""

from __future__ import annotations

import numpy as np
import pytest

import tbbm
import scenes

R = 0.75e-3


def spinning_triplet(L) -> None:
    """Three bonded spheres, each with its own velocity and spin: every bond component moves."""
    scenes.box(L, -0.01, 0.01)
    scenes.spheres(L, [(0, 0, 0), (2 * R, 0, 0), (0, 2 * R, 0)], 2 * R)
    scenes.pair(L, "contacts no", scenes.PAPER_COEFFS)
    L.commands_string("""create_tbbm_bonds all multiplier 1.2
set atom 1 vx 0.01 vy 0.02 omega 100 -50 80
set atom 2 vx -0.01 vz 0.015 omega -30 60 20
set atom 3 vy -0.02 omega 10 20 -90
fix integ all nve/sphere
timestep 1e-7
thermo_style custom step
""")    # (no pe on thermo: LAMMPS itself refuses it after reset_timestep + run pre no)


def final_state(L) -> dict[str, np.ndarray]:
    return {k: scenes.by_id(L, k) for k in ("x", "v", "omega")} | {
        "bonds": np.array([v for _, v in sorted(scenes.bond_state(L).items())])}


@pytest.mark.parametrize("second", ["run 300", "run 300 pre no", "reset_timestep 0\nrun 300",
                                    "reset_timestep 0\nrun 300 pre no", "reset_timestep 5000\nrun 300 pre no"])
def test_run_setup_adds_no_increment(second):
    """A run split in two equals one run, to round-off, for every way the second run starts."""
    A = tbbm.new_lammps()
    B = tbbm.new_lammps()
    try:
        spinning_triplet(A)
        A.command("run 600")
        ref = final_state(A)
        spinning_triplet(B)
        B.command("run 300")
        B.commands_string(second)
        got = final_state(B)
    finally:
        A.close()
        B.close()
    for k in ("x", "v", "omega"):
        scale = np.abs(ref[k]).max()
        assert np.abs(got[k] - ref[k]).max() <= 1e-13 * scale, f"{k} differs after '{second}'"
    rot = slice(scenes.SLOT["TA"] + 0, scenes.SLOT["TB"] + 3)
    assert np.abs(got["bonds"][:, rot] - ref["bonds"][:, rot]).max() <= 1e-12 * np.abs(ref["bonds"][:, rot]).max()


def rotation_matrix(axis, angle) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


@pytest.mark.parametrize("axis", [(0, 0, 1), (1, 2, 3)])
def test_rigid_move_between_runs_keeps_the_bonds(tmp_path, axis):
    """displace_atoms ... rotate 30 deg of a loaded bonded triplet used to break both bonds in
    tension at step 1.  Now each frame follows its chord by the minimal rotation: lengths, N
    and the stored end rotations are unchanged, the axes turn exactly with the body, the bonds
    stay intact, and the log says how many bonds were moved.  The turn of a rigid rotation
    about each bond's own axis cannot be seen from two positions: the forces of the next run 0
    are the rotated ones only for a rotation normal to the bonds (axis z: the triplet lies in
    the xy plane to ~1e-4 rad, so to 1e-4); about an oblique axis the bending moments keep
    their frame components in a frame turned about the chord only."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        spinning_triplet(L)
        L.command("run 200")
        L.command("unfix integ")
        L.command("velocity all set 0 0 0 units box")
        L.command("set group all omega 0 0 0")
        L.command("run 0 post no")
        f0 = scenes.by_id(L, "f")
        bonds0 = scenes.bond_state(L)
        centre = scenes.by_id(L, "x").mean(0)
        L.command(f"displace_atoms all rotate {centre[0]:.17g} {centre[1]:.17g} {centre[2]:.17g} "
                  f"{axis[0]} {axis[1]} {axis[2]} 30 units box")
        L.command("run 0 post no")
        f1 = scenes.by_id(L, "f")
        bonds1 = scenes.bond_state(L)
        L.command("compute b all tbbm/bonds")
        L.command("fix integ all nve/sphere")
        L.command("run 100")
        intact = np.array(L.numpy.extract_compute("b", 0, 1))[0]
    finally:
        L.close()
    Q = rotation_matrix(axis, np.radians(30))
    for k in bonds0:
        # lengths, N and the stored rotations (frame components) unchanged; the frame turned
        # (N = k_a (L - L0) inherits the round-off of the rotated positions: 1e-15 k_a L0)
        s = scenes.SLOT
        assert bonds1[k][s["LPREV"]] == pytest.approx(bonds0[k][s["LPREV"]], rel=1e-14)
        assert bonds1[k][s["N"]] == pytest.approx(bonds0[k][s["N"]], abs=1e-15 * bonds0[k][s["KA"]] * bonds0[k][s["L0"]])
        ta = slice(scenes.SLOT["TA"], scenes.SLOT["TB"] + 3)
        np.testing.assert_allclose(bonds1[k][ta], bonds0[k][ta], rtol=0, atol=1e-15)
        x = slice(scenes.SLOT["X"], scenes.SLOT["X"] + 3)
        np.testing.assert_allclose(bonds1[k][x], Q @ bonds0[k][x], rtol=0, atol=1e-12)
    if axis == (0, 0, 1):
        assert np.abs(f1 - f0 @ Q.T).max() < 1e-4 * np.abs(f0).max()
    assert intact == 2, "the bonds must survive the rigid move"
    assert "pair tbbm: 2 bonds were moved since their last step" in log.read_text()


def test_moved_atoms_that_would_break_bonds_warn(tmp_path):
    """A bond file read onto atoms that moved (here: one sphere set 0.3 mm away, 15 % strain)
    used to load the bond with kN at step 1 without a word: now a warning counts the bonds that
    break at the first step."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        spinning_triplet(L)
        L.command("run 10")
        L.command(f"write_tbbm_bonds {tmp_path / 's.bonds'}")
        x2 = scenes.by_id(L, "x")[1]
        L.command(f"set atom 2 x {x2[0] + 0.3e-3:.17g}")
        L.command(f"read_tbbm_bonds {tmp_path / 's.bonds'}")
        L.command("run 0 post no")
    finally:
        L.close()
    text = log.read_text()
    assert "pair tbbm: 1 bonds were moved since their last step" in text
    assert "pair_style tbbm: 1 bonds moved between runs now exceed a strength" in text
