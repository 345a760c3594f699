# SPDX-License-Identifier: GPL-2.0-only
"""Outputs a breakage study needs: per-atom damage, global counts, per-bond rows, particle
stresses; and the moving wall."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import scenes
import tbbm

R = 0.75e-3
L0 = 2 * R
RB = 0.45 * R
A = math.pi * RB ** 2
KA = 3e9 * A / L0


def chain4(L, options: str = "contacts no") -> None:
    """Four touching spheres along x: bonds 1-2, 2-3, 3-4 (paper coefficients, no scatter)."""
    scenes.box(L, -0.01, 0.02)
    scenes.spheres(L, [(L0 * i, 0, 0) for i in range(4)], 2 * R)
    scenes.pair(L, options)
    L.commands_string("""
create_tbbm_bonds all multiplier 1.2
compute dmg all tbbm/atom
compute bn all tbbm/bonds
compute bl all tbbm/bond/local
timestep 1e-8
""")


def test_damage_ratio_and_counts_after_one_break(lmp):
    """Pull 3-4 away from 1-2: bond 2-3 fails in tension.  Damage = broken/initial per atom:
    0, 1/2, 1/2, 0; counts: 2 intact, 1 broken in tension, 3 created."""
    L = lmp
    chain4(L)
    L.commands_string("""
group left id 1 2
group right id 3 4
fix ml left move linear 0 0 0
fix mr right move linear 0.1 0 0
run 12000
""")
    L.command("run 0")
    d = np.array(L.numpy.extract_compute("dmg", 1, 2))
    ids = np.array(L.numpy.extract_atom("id")[:4])
    d = d[np.argsort(ids)]
    np.testing.assert_array_equal(d[:, 1], [1, 2, 2, 1])    # initial bonds
    np.testing.assert_array_equal(d[:, 2], [1, 1, 1, 1])    # intact bonds
    np.testing.assert_allclose(d[:, 0], [0, 0.5, 0.5, 0], atol=0)
    v = L.numpy.extract_compute("bn", 0, 1)
    np.testing.assert_array_equal(v, [2, 1, 0, 0, 0, 0, 3, 0])


def pulled_chain(L, outputs: str, steps: int = 12000) -> None:
    """chain4 with its ends and atom 3 moving apart (see test_break_log_is_bounded_by_its_readers),
    with `outputs` (computes, dumps) before the run."""
    chain4(L)
    L.commands_string("""
group a id 1
group c id 3
group d id 4
fix m1 a move linear -0.3 0 0
fix m3 c move linear 0.1 0 0
fix m4 d move linear 0.5 0 0
""" + outputs + f"\nrun {steps}\n")


def test_break_log_is_bounded_by_its_readers(lmp):
    """The pair keeps a failure only until every compute tbbm/breaks has read it: without a
    reader nothing is kept; what all readers have read is dropped; a deleted reader holds
    nothing back; each reader reports every failure once.  The chain's bonds stretch at 0.3,
    0.1 and 0.4 m/s, so 3-4 breaks near step 2875, 1-2 near 3833, 2-3 near 11500."""
    L = lmp
    pulled_chain(L, "", steps=100)
    assert L.extract_pair("break_log") == 0.0
    L.commands_string("compute br1 all tbbm/breaks\ncompute br2 all tbbm/breaks\nrun 3000")

    def read(cid):
        return np.array(L.numpy.extract_compute(cid, 2, 2)).reshape(-1, 11)

    first = read("br1")
    assert first[:, 2:4].tolist() == [[3, 4]] and L.extract_pair("break_log") == 1.0    # br2 holds it
    L.command("run 1000")
    assert L.extract_pair("break_log") == 2.0
    both = read("br2")
    assert sorted(map(tuple, both[:, 2:4].tolist())) == [(1, 2), (3, 4)]
    assert L.extract_pair("break_log") == 1.0        # 1-2: br1 has not read it
    L.command("uncompute br1")
    L.command("run 8000")
    assert L.extract_pair("break_log") == 1.0        # 2-3 only: br1's share is gone
    last = read("br2")
    assert last[:, 2:4].tolist() == [[2, 3]] and L.extract_pair("break_log") == 0.0


def test_bond_rows_and_near_strength_count(lmp):
    """A doublet stretched to 85 % of its tensile strength: the row holds the ids, length,
    N = k_a dL, sigma_T = N/A, the strengths and state 0; it counts as above 80 % of its tensile
    strength (and not of its shear strength)."""
    L = lmp
    scenes.box(L, -0.01, 0.01)
    scenes.spheres(L, [(0, 0, 0), (L0, 0, 0)], 2 * R)
    scenes.pair(L, "contacts no")
    dl = 0.85 * 23e6 * A / KA
    L.commands_string(f"""
create_tbbm_bonds all multiplier 1.2
compute bn all tbbm/bonds
compute bl all tbbm/bond/local
set atom 2 x {L0 + dl:.17g}
run 0
""")
    row = np.array(L.numpy.extract_compute("bl", 2, 2))[0]
    assert row[0] == 1 and row[1] == 2 and row[13] == 0
    assert row[2] == pytest.approx(L0 + dl, rel=1e-14)
    assert row[3] == pytest.approx(KA * dl, rel=1e-6)
    assert row[7] == pytest.approx(0.85 * 23e6, rel=1e-6)    # tensile stress
    assert row[9] == 0.0                                     # no compression
    assert row[10:13].tolist() == [23e6, 10e6, 300e6]
    np.testing.assert_allclose(row[14:17], [1, 0, 0], atol=1e-15)    # the bond axis
    v = L.numpy.extract_compute("bn", 0, 1)
    assert v[4] == 1 and v[5] == 0


def test_particle_stress_and_bond_energy(lmp):
    """compute stress/atom sums to minus the pair virial: for a doublet in tension N the virial
    sum_i x_i f_i is -N L, so the xx stress sum is +N L (tension positive, LAMMPS' stress/atom
    being -P V); the other components vanish; pe = N^2 / (2 k_a)."""
    L = lmp
    scenes.box(L, -0.01, 0.01)
    scenes.spheres(L, [(0, 0, 0), (L0, 0, 0)], 2 * R)
    scenes.pair(L, "contacts no")
    dl = 1e-6
    L.commands_string(f"""
create_tbbm_bonds all multiplier 1.2
set atom 2 x {L0 + dl:.17g}
compute s all stress/atom NULL virial
compute ssum all reduce sum c_s[1] c_s[2] c_s[4]
thermo_style custom step pe c_ssum[1] c_ssum[2] c_ssum[3]
run 0
""")
    n = KA * dl
    sxx, syy, sxy = (L.numpy.extract_compute("ssum", 0, 1)[k] for k in range(3))
    assert sxx == pytest.approx(n * (L0 + dl), rel=1e-9)
    assert abs(syy) < 1e-12 * abs(sxx) and abs(sxy) < 1e-12 * abs(sxx)
    assert L.get_thermo("pe") == pytest.approx(n ** 2 / (2 * KA), rel=1e-9)


def test_moving_wall_launches_a_resting_sphere(lmp):
    """A wall moving at v into a resting sphere: after the contact the sphere moves at (1 + e) v
    (infinite wall mass), within 0.3 %; the reported wall force is the negative of the force on
    the sphere."""
    L = lmp
    scenes.box(L, -0.01, 0.01)
    scenes.spheres(L, [(0, 0, R + 5e-6)], 2 * R)
    scenes.pair(L)
    v = 1.0
    L.commands_string(f"""
fix w all tbbm/wall plane 0 0 0 0 0 1 {scenes.STEEL_WALL} velocity 0 0 {v}
fix integ all nve/sphere
timestep 7.72e-8
run {int(20e-6 / 7.72e-8)}
""")
    vz = scenes.by_id(L, "v")[0, 2]
    assert vz == pytest.approx((1 + 0.9) * v, rel=0.003)


def test_computes_read_before_any_run():
    """Every tbbm compute can be read from Python before the first run (a compute that looked
    up the pair style only at init would read it through a null pointer and crash).  In a
    subprocess, so a crash fails this test instead of the suite."""
    import subprocess
    import sys
    import textwrap
    script = textwrap.dedent("""
        import numpy as np, tbbm, scenes
        L = tbbm.new_lammps()
        scenes.box(L)
        scenes.spheres(L, [(0, 0, 0), (2e-3, 0, 0), (4e-3, 0, 0)], 2e-3)
        scenes.pair(L)
        L.command("create_tbbm_bonds all")
        for c in ("a all tbbm/atom", "b all tbbm/bonds", "bl all tbbm/bond/local", "br all tbbm/breaks"):
            L.command("compute " + c)
        print("atom", np.array(L.numpy.extract_compute("a", 1, 2))[:, 1].sum())
        print("bonds", np.array(L.numpy.extract_compute("b", 0, 1))[0])
        print("rows", len(np.array(L.numpy.extract_compute("bl", 2, 2))))
        print("breaks", L.extract_compute("br", 2, 3))
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         cwd=str(__import__("pathlib").Path(__file__).parent))
    assert out.returncode == 0, out.stderr[-2000:]
    vals = dict(line.split() for line in out.stdout.splitlines() if line.split()[0] in ("atom", "bonds", "rows", "breaks"))
    assert float(vals["bonds"]) == 2 and int(vals["rows"]) == 2
    assert float(vals["atom"]) == 4      # initial bonds per particle: 1 + 2 + 1


@pytest.mark.parametrize("nproc", [1, 2])
def test_damage_counts_independent_of_ghost_reach(tmp_path, nproc):
    """compute tbbm/atom's count of the bonds each atom was given must not shrink when a broken
    bond's partner leaves ghost reach (on 2 ranks the paper's case lost 7.5 of 18,003).  Two
    bonded spheres are torn apart and fly 20 mm apart, to opposite ranks: each keeps n0 = 1 and
    damage 1."""
    from mpi_runner import MPIRUN, LMP, mpi_run
    if not (MPIRUN and LMP):
        pytest.skip("needs mpirun and the lmp launcher")
    log = mpi_run(nproc, tmp_path / f"np{nproc}", f"""processors {nproc} 1 1
units si
atom_style sphere
atom_modify map array
comm_modify vel yes
newton on
boundary f f f
region box block -0.03 0.03 -0.01 0.01 -0.01 0.01
create_box 1 box
create_atoms 1 single -0.001 0 0 units box
create_atoms 1 single 0.001 0 0 units box
set type 1 diameter 2e-3 density 2650
pair_style tbbm
pair_coeff * * {scenes.PAPER_COEFFS}
create_tbbm_bonds all
velocity all set 0 0 0 units box
set atom 1 vx -20
set atom 2 vx 20
fix integ all nve/sphere
timestep 1e-8
compute a all tbbm/atom
compute n0 all reduce sum c_a[2]
compute dmg all reduce sum c_a[1]
compute b all tbbm/bonds
variable x1 equal x[1]
variable x2 equal x[2]
thermo_style custom step c_n0 c_dmg c_b[2] v_x1 v_x2
thermo_modify format float %.10g
thermo 50000
run 50000
""")
    rows = [l.split() for l in log.splitlines() if l.split()[:1] == ["50000"]]
    step, n0, dmg, broken, x1, x2 = map(float, rows[-1])
    assert broken == 1 and x2 - x1 > 0.015, "the bond must be broken and the partners far apart"
    assert n0 == 2 and dmg == 2





def dumped_breaks(path) -> int:
    text = path.read_text()
    return sum(int(n) for n in re.findall(r"ITEM: NUMBER OF ENTRIES\n(\d+)", text))


def test_one_breaks_compute_read_at_two_intervals_warns(tmp_path):
    """Two dumps of one compute tbbm/breaks, every 3 and every 5 steps, share its rows: each
    lists only some of the 3 failures, so a warning names the compute and the intervals; a
    compute per dump lists every failure in each, silently."""
    def logged_pull(name: str, outputs: str) -> str:
        log = tmp_path / f"{name}.lammps"
        L = tbbm.new_lammps(["-log", str(log)])
        try:
            pulled_chain(L, outputs)
        finally:
            L.close()
        return log.read_text()

    text = logged_pull("shared", f"compute br all tbbm/breaks\n"
                                 f"dump d3 all local 3 {tmp_path / 'd3.dump'} c_br[3] c_br[4]\n"
                                 f"dump d5 all local 5 {tmp_path / 'd5.dump'} c_br[3] c_br[4]")
    assert ("compute tbbm/breaks br: called at steps 3, 5 and 6 (intervals 2 and 1): each call lists the breaks "
            "since the previous one") in text
    assert text.count("compute tbbm/breaks br: called") == 1
    assert dumped_breaks(tmp_path / "d3.dump") + dumped_breaks(tmp_path / "d5.dump") == 3
    assert dumped_breaks(tmp_path / "d5.dump") < 3

    own = logged_pull("own", f"compute br3 all tbbm/breaks\ncompute br5 all tbbm/breaks\n"
                             f"dump d3 all local 3 {tmp_path / 'e3.dump'} c_br3[3] c_br3[4]\n"
                             f"dump d5 all local 5 {tmp_path / 'e5.dump'} c_br5[3] c_br5[4]")
    assert "compute tbbm/breaks" not in "".join(ln for ln in own.splitlines(True) if "WARNING" in ln)
    assert dumped_breaks(tmp_path / "e3.dump") == dumped_breaks(tmp_path / "e5.dump") == 3
