# SPDX-License-Identifier: GPL-2.0-only
"""pair_style tbbm law truss: bonds that carry an axial force only, with 8 doubles of state.

- A pulled doublet: N = k_a (L - L0) with k_a = E pi R_B^2 / L0, no torque, and it breaks in
  tension at the step where N / A first reaches sigma_T; pushed, in compression at sigma_C.
- On a scene that loads its bonds axially only (a chain pulled along its axis) the truss law
  gives the beam's positions and forces, to round-off, over 2000 steps.
- Its state survives write_tbbm_bonds / read_tbbm_bonds and restart files; a file or a store of
  the other law is refused; the outputs (compute tbbm/bond/local, tbbm/bonds, the energy
  ledger) read it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import scenes
import tbbm

R = 1e-3
L0 = 2 * R
LAM = 0.45
A = math.pi * (LAM * R) ** 2
KA = 3e9 * A / L0


def doublet(L, law: str = "truss", coeffs: str = scenes.PAPER_COEFFS) -> None:
    scenes.box(L, -0.01, 0.01)
    scenes.spheres(L, [(0, 0, 0), (L0, 0, 0)], 2 * R)
    scenes.pair(L, f"law {law} contacts no", coeffs)
    L.commands_string("create_tbbm_bonds all multiplier 1.2\ncompute bl all tbbm/bond/local\n"
                      "compute bn all tbbm/bonds\ncompute br all tbbm/breaks\ntimestep 1e-8\n")


def row(L) -> np.ndarray:
    return np.array(L.numpy.extract_compute("bl", 2, 2))[0]


def test_axial_force_and_outputs_of_a_stretched_truss(lmp):
    doublet(lmp)
    dl = 0.5 * 23e6 * A / KA    # half the tensile strength
    lmp.command(f"set atom 2 x {L0 + dl:.17g} y 1e-5")    # stretched and turned: no moment either way
    lmp.command("run 0")
    r = row(lmp)
    length = math.hypot(L0 + dl, 1e-5)
    n = KA * (length - L0)
    assert r[scenes.ROW["L"]] == pytest.approx(length, rel=1e-14)
    assert r[scenes.ROW["N"]] == pytest.approx(n, rel=1e-9)
    assert r[scenes.ROW["SIG_T"]] == pytest.approx(n / A, rel=1e-9)
    assert r[scenes.ROW["SHEAR"]] == r[scenes.ROW["TWIST"]] == r[scenes.ROW["BEND"]] == 0.0
    np.testing.assert_allclose(r[scenes.ROW["X"]:scenes.ROW["X"] + 3], [(L0 + dl) / length, 1e-5 / length, 0],
                               rtol=0, atol=1e-15)
    assert r[scenes.ROW["ENERGY"]] == pytest.approx(n * n / (2 * KA), rel=1e-9)
    f = scenes.by_id(lmp, "f")
    np.testing.assert_allclose(f[0], n * np.array([(L0 + dl), 1e-5, 0]) / length, rtol=1e-9)
    np.testing.assert_array_equal(scenes.by_id(lmp, "torque"), np.zeros((2, 3)))


@pytest.mark.parametrize("speed,mode,strength", [(0.05, 1, 23e6), (-0.5, 3, 300e6)])
def test_truss_breaks_at_its_strength(lmp, speed, mode, strength):
    """Pulled (pushed) at a constant speed, the bond breaks at the first step whose axial stress
    reaches sigma_T (sigma_C), in that mode."""
    doublet(lmp)
    lmp.commands_string(f"group b id 2\nfix pull b move linear {speed} 0 0\n")
    steps = int(1.2 * strength * A / KA / abs(speed) / 1e-8)
    lmp.command(f"run {steps}")
    brk = np.array(lmp.numpy.extract_compute("br", 2, 2)).reshape(-1, 11)
    assert len(brk) == 1 and brk[0, 7] == mode
    step = int(brk[0, 0])
    # the axial stress of the breaking step, from the positions of that step
    stress = KA * abs(speed) * step * 1e-8 / A
    assert stress >= strength and KA * abs(speed) * (step - 1) * 1e-8 / A < strength
    col = 8 if mode == 1 else 10
    assert brk[0, col] == pytest.approx(stress, rel=1e-6)


def axial_chain(L, law: str) -> None:
    scenes.box(L, -0.01, 0.03)
    scenes.chain(L, 6, R)
    scenes.pair(L, f"law {law} contacts no", scenes.PAPER_COEFFS.replace("cov 0", "cov 0.2"))
    L.commands_string("""create_tbbm_bonds all multiplier 1.2 seed 7
set atom 1 vx -0.3
set atom 7 vx 0.4
set atom 4 vx 0.1
fix integ all nve/sphere
timestep 1e-8
run 2000
""")


def test_truss_equals_the_beam_on_an_axial_scene():
    """A chain pulled along its axis (every bond axial, none bent or twisted): the truss law's
    positions, velocities and forces are the beam's to round-off over 2000 steps, and the same
    bonds break (the beam's frame and rotations carry nothing here)."""
    out = {}
    for law in ("beam", "truss"):
        L = tbbm.new_lammps()
        try:
            axial_chain(L, law)
            out[law] = {k: scenes.by_id(L, k) for k in ("x", "v", "f")}
            out[law]["broken"] = sorted(k for k, v in scenes.bond_state(L).items() if v[-1] != 0)
        finally:
            L.close()
    for k in ("x", "v", "f"):
        scale = np.abs(out["beam"][k]).max()
        assert np.abs(out["truss"][k] - out["beam"][k]).max() <= 1e-12 * scale, k
    assert out["truss"]["broken"] == out["beam"]["broken"]


def test_truss_state_in_bond_files_and_restarts(lmp, tmp_path):
    doublet(lmp)
    lmp.command("set atom 2 x 0.0020003")
    lmp.command("run 0")
    before = row(lmp)
    lmp.command(f"write_tbbm_bonds {tmp_path / 's.bonds'}")
    lmp.command(f"write_restart {tmp_path / 's.restart'}")
    text = (tmp_path / "s.bonds").read_text()
    assert "law truss\n" in text
    (rec,) = [ln for ln in text.splitlines() if ln.startswith("1 2 ")]
    assert len(rec.split()) == 3 + 8    # ids, state and the truss's 8 values
    # a beam pair style cannot read truss records
    B = tbbm.new_lammps()
    try:
        doublet(B, "beam")
        with pytest.raises(Exception, match=r"the file holds bonds of law truss, the pair style's law is beam"):
            B.command(f"read_tbbm_bonds {tmp_path / 's.bonds'}")
    finally:
        B.close()
    # the restart keeps the law and the state
    C = tbbm.new_lammps()
    try:
        C.command(f"read_restart {tmp_path / 's.restart'}")
        C.commands_string("compute bl all tbbm/bond/local\nrun 0\n")
        np.testing.assert_allclose(row(C), before, rtol=1e-14, atol=0)
    finally:
        C.close()
    lmp.command(f"read_tbbm_bonds {tmp_path / 's.bonds'}")
    lmp.command("run 0")
    np.testing.assert_array_equal(row(lmp), before)


def test_law_changes_and_switches_are_refused(lmp):
    doublet(lmp)
    with pytest.raises(Exception, match=r"law beam asked for, but the store holds 1 bonds and contacts of law truss"):
        lmp.command("pair_style tbbm law beam contacts no")
    with pytest.raises(Exception, match=r"keywords beam, bending and twisting are for law beam"):
        lmp.command("pair_style tbbm law truss bending no")
    with pytest.raises(Exception, match=r"keyword law must be beam or truss, got rod"):
        lmp.command("pair_style tbbm law rod")


def test_truss_energy_ledger_closes(tmp_path):
    """The energy ledger with truss bonds: a vibrating bonded triangle, undamped, conserves its
    energy (residual below 1e-9 of the start energy over 5000 steps)."""
    L = tbbm.new_lammps()
    try:
        scenes.box(L, -0.01, 0.01)
        scenes.spheres(L, [(0, 0, 0), (L0, 0, 0), (R, math.sqrt(3) * R, 0)], 2 * R)
        scenes.pair(L, "law truss contacts no")
        L.commands_string("""create_tbbm_bonds all multiplier 1.2
compute e all tbbm/energy
set atom 1 vx 0.02 vy -0.01
set atom 3 vy 0.03
fix integ all nve/sphere
timestep 1e-8
thermo_style custom step c_e[1] c_e[3] c_e[21] c_e[22]
run 5000
""")
        e = np.array(L.numpy.extract_compute("e", 0, 1))
    finally:
        L.close()
    start, residual = e[20], e[21]
    assert start > 0 and abs(residual) < 1e-9 * start
    assert e[2] > 0    # the bonds hold elastic energy


def tumbling_cluster(L, options: str) -> None:
    """A bonded 13-sphere FCC cluster thrown apart: bonds stretch, turn and break."""
    scenes.box(L, -0.02, 0.02)
    scenes.spheres(L, scenes.fcc_ball(2 * R, 2.05 * R, 0.0, 1), 2 * R)
    scenes.pair(L, f"{options} contacts no", scenes.PAPER_COEFFS.replace("cov 0", "cov 0.3"))
    L.commands_string("""create_tbbm_bonds all multiplier 1.2 seed 3
velocity all create 1e-12 4 dist gaussian mom no rot no loop local
variable vx atom 12*x/0.002
variable vy atom 9*y/0.002
variable vz atom -6*z/0.002
velocity all set v_vx v_vy v_vz
set atom 1 omega 300 0 -200
fix integ all nve/sphere
timestep 1e-8
run 3000
""")


def test_beam_without_bending_and_twisting_is_the_truss(tmp_path):
    """`bending no twisting no` keeps the beam's records but needs only the axial step: it gives
    the truss law's positions, velocities and breaks bit for bit on a cluster whose bonds turn,
    and its frames stay orthonormal (its bond file reads back)."""
    out = {}
    for options in ("law truss", "bending no twisting no"):
        L = tbbm.new_lammps()
        try:
            tumbling_cluster(L, options)
            out[options] = {k: scenes.by_id(L, k) for k in ("x", "v", "f")}
            state = scenes.bond_state(L)
            out[options]["broken"] = sorted(k for k, v in state.items() if v[-1] != 0)
            if options.startswith("bending"):
                L.command(f"write_tbbm_bonds {tmp_path / 'b.bonds'}")
                L.command(f"read_tbbm_bonds {tmp_path / 'b.bonds'}")
                for v in state.values():
                    x, y = v[scenes.SLOT["X"]:scenes.SLOT["X"] + 3], v[scenes.SLOT["Y"]:scenes.SLOT["Y"] + 3]
                    assert abs(np.dot(x, y)) < 1e-12 and abs(np.linalg.norm(y) - 1) < 1e-12
        finally:
            L.close()
    a, b = out["law truss"], out["bending no twisting no"]
    assert a["broken"] and a["broken"] == b["broken"]
    for k in ("x", "v", "f"):
        np.testing.assert_array_equal(a[k], b[k])
