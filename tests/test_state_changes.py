# SPDX-License-Identifier: GPL-2.0-only
"""State changes between runs keep the bond state right: none gives a silently wrong answer.

- Run setup adds no increment, whichever way the run starts: `run N`, `run N pre no`,
  after `reset_timestep` (a setup recognised by its step number alone would make
  `reset_timestep` + `run N pre no` add one spurious step at full-step omega).
"""

from __future__ import annotations

import numpy as np
import pytest

import tbbm
import scenes
from mpi_runner import mpi_run, needs_mpi

R = 0.75e-3


#: bonds, then each of three atoms its own velocity and spin: every bond component moves
SPINNING = """create_tbbm_bonds all multiplier 1.2
set atom 1 vx 0.01 vy 0.02 omega 100 -50 80
set atom 2 vx -0.01 vz 0.015 omega -30 60 20
set atom 3 vy -0.02 omega 10 20 -90
fix integ all nve/sphere
timestep 1e-7
thermo_style custom step
"""


def spinning_triplet(L) -> None:
    """Three bonded spheres, each with its own velocity and spin: every bond component moves."""
    scenes.box(L, -0.01, 0.01)
    scenes.spheres(L, [(0, 0, 0), (2 * R, 0, 0), (0, 2 * R, 0)], 2 * R)
    scenes.pair(L, "contacts no", scenes.PAPER_COEFFS)
    L.commands_string(SPINNING)    # (no pe on thermo: LAMMPS itself refuses it after reset_timestep + run pre no)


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


@pytest.mark.parametrize("axis", [(0, 0, 1), (1, 2, 3), (1, -2, 2), (1, 0, 0)])
def test_rigid_move_between_runs_keeps_the_bonds(tmp_path, axis):
    """displace_atoms ... rotate 30 deg of a loaded bonded triplet: the loads of the next run 0
    are the rotated loads, for every axis.  A bond alone cannot see a turn about its own axis
    (following each bond's chord alone, the forces are 24 % off for the oblique axes and 39 %
    for the x axis, along bond 1-2): each particle's turn is fitted to its two bonds, and the
    frames turn with it.  Lengths, N and the stored end
    rotations (frame components) are unchanged, both frame axes turn exactly with the body, the
    bonds stay intact, and the log says how many bonds were moved."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        spinning_triplet(L)
        L.command("run 200")
        L.command("unfix integ")
        L.command("velocity all set 0 0 0 units box")
        L.command("set group all omega 0 0 0")
        L.command("run 0 post no")
        f0, t0 = scenes.by_id(L, "f"), scenes.by_id(L, "torque")
        bonds0 = scenes.bond_state(L)
        centre = scenes.by_id(L, "x").mean(0)
        L.command(f"displace_atoms all rotate {centre[0]:.17g} {centre[1]:.17g} {centre[2]:.17g} "
                  f"{axis[0]} {axis[1]} {axis[2]} 30 units box")
        L.command("run 0 post no")
        f1, t1 = scenes.by_id(L, "f"), scenes.by_id(L, "torque")
        bonds1 = scenes.bond_state(L)
        L.command("compute b all tbbm/bonds")
        L.command("fix integ all nve/sphere")
        L.command("run 100")
        intact = np.array(L.numpy.extract_compute("b", 0, 1))[0]
    finally:
        L.close()
    Q = rotation_matrix(axis, np.radians(30))
    s = scenes.SLOT
    for k in bonds0:
        # (N = k_a (L - L0) inherits the round-off of the rotated positions: 1e-15 k_a L0)
        assert bonds1[k][s["LPREV"]] == pytest.approx(bonds0[k][s["LPREV"]], rel=1e-14)
        assert bonds1[k][s["N"]] == pytest.approx(bonds0[k][s["N"]], abs=1e-15 * bonds0[k][s["KA"]] * bonds0[k][s["L0"]])
        ta = slice(s["TA"], s["TB"] + 3)
        np.testing.assert_allclose(bonds1[k][ta], bonds0[k][ta], rtol=0, atol=1e-15)
        for axis_slot in ("X", "Y"):
            v = slice(s[axis_slot], s[axis_slot] + 3)
            np.testing.assert_allclose(bonds1[k][v], Q @ bonds0[k][v], rtol=0, atol=1e-12)
    # forces: the round-off of N above, 1e-15 k_a L0 against N ~ 1e-3 k_a L0
    assert np.abs(f1 - f0 @ Q.T).max() < 1e-10 * np.abs(f0).max()
    assert np.abs(t1 - t0 @ Q.T).max() < 1e-12 * np.abs(t0).max()
    assert intact == 2, "the bonds must survive the rigid move"
    assert "pair tbbm: 2 bonds were moved since their last step" in log.read_text()
    assert "moved bonds have no end" not in log.read_text()


def bent_doublet(L) -> None:
    """Two bonded spheres along x, end b turned about z: a bending moment."""
    scenes.box(L, -0.01, 0.01)
    scenes.spheres(L, [(0, 0, 0), (2 * R, 0, 0)], 2 * R)
    scenes.pair(L, "contacts no", scenes.PAPER_COEFFS)
    L.commands_string("""create_tbbm_bonds all multiplier 1.2
set atom 2 omega 0 0 200
fix integ all nve/sphere
timestep 1e-7
run 20
unfix integ
velocity all set 0 0 0 units box
set group all omega 0 0 0
run 0 post no
""")


@pytest.mark.parametrize("axis,warns", [((1, -2, 2), True), ("bond", False), ((0, 0, 1), True)])
def test_moved_doublet_warns_that_its_turn_about_the_axis_is_unknown(tmp_path, axis, warns):
    """A bonded doublet has no second bond to fix its turn about the bond axis: a turn that moves
    the bond (oblique axis, or z normal to it) warns that the bending moments may point the wrong
    way, with their size; a turn about the bond axis itself does not move the bond (no word)."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        bent_doublet(L)
        if axis == "bond":
            x = scenes.by_id(L, "x")
            axis = x[1] - x[0]
        L.command(f"displace_atoms all rotate 0 0 0 {axis[0]:.17g} {axis[1]:.17g} {axis[2]:.17g} 30 units box")
        L.command("run 0 post no")
    finally:
        L.close()
    text = log.read_text()
    said = "1 moved bonds have no end whose bonds turned together" in text
    assert said == warns, text[-2000:]
    if warns:
        m = float(text.split("largest |M| = ")[1].split(")")[0])
        assert m > 0


def test_moved_atoms_that_would_break_bonds_warn(tmp_path):
    """A bond file read onto atoms that moved (here: one sphere set 0.3 mm away, 15 % strain)
    loads the bond with kN at step 1: a warning counts the bonds that break at the first step."""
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


ROTATED_CLUSTER = scenes.HEADER + """
processors * 1 1
boundary f f f
region box block -0.01 0.01 -0.01 0.01 -0.01 0.01
create_box 1 box
create_atoms 1 single -0.0005 0 0 units box
create_atoms 1 single 0.001 0 0 units box
create_atoms 1 single 0.00175 0.0012990381056766581 0 units box
set group all diameter 0.0015 density 2650
pair_style tbbm contacts no
pair_coeff * * {coeffs}
""" + SPINNING + """run 200
unfix integ
velocity all set 0 0 0 units box
set group all omega 0 0 0
run 0 post no
write_dump all custom before.dump id x y z fx fy fz tqx tqy tqz modify format float %.17g
displace_atoms all rotate -0.0001 0.0004 0.0003 1 -2 2 30 units box
run 0 post no
write_dump all custom after.dump id x y z fx fy fz tqx tqy tqz modify format float %.17g
"""


def read_dump_rows(path) -> np.ndarray:
    rows = np.loadtxt(path, skiprows=9)
    return rows[np.argsort(rows[:, 0])]


@needs_mpi
def test_rotated_cluster_on_two_ranks(tmp_path):
    """The particles' turns are fitted from bonds that cross ranks: a bonded V of three, 1 on
    rank 0, 2 and 3 on rank 1, turned 30 degrees about an oblique axis, has the rotated loads,
    the same as on 1 rank.  Only the middle atom 2 has two bonds: its fit needs bond 1-2, kept
    on rank 0 (reverse comm of the sums), and bond 1-2 needs its turn (forward comm)."""
    got = {}
    for n in (1, 2):
        log = mpi_run(n, tmp_path / f"np{n}", ROTATED_CLUSTER.format(coeffs=scenes.PAPER_COEFFS))
        assert "pair tbbm: 2 bonds were moved since their last step" in log
        assert "moved bonds have no end" not in log
        got[n] = (read_dump_rows(tmp_path / f"np{n}" / "before.dump"), read_dump_rows(tmp_path / f"np{n}" / "after.dump"))
    before, after = got[1]
    Q = rotation_matrix((1, -2, 2), np.radians(30))
    f0, t0, f1, t1 = before[:, 4:7], before[:, 7:10], after[:, 4:7], after[:, 7:10]
    assert np.abs(f1 - f0 @ Q.T).max() < 1e-10 * np.abs(f0).max()
    assert np.abs(t1 - t0 @ Q.T).max() < 1e-10 * np.abs(t0).max()
    for a, b in zip(got[1], got[2]):
        scale = np.abs(a[:, 4:]).max(axis=0)
        assert (np.abs(a[:, 4:] - b[:, 4:]) <= 1e-12 * scale).all()
