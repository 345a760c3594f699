# SPDX-License-Identifier: GPL-2.0-only
"""The bond store (fix tbbm/store) keeps every record through what moves them: the rewrite in
keeper order at each neighbor build (intact bonds first), atom sorting, migration between
ranks.  A cluster hits a wall hard enough to break bonds; the run that rebuilds its lists,
sorts its atoms and (on 2 ranks) migrates at every step must end with the same bonds, broken
ones included with the state they broke at, as the run that rebuilds only when it must.

Tolerance: the rebuilt runs sum each atom's forces in another order (sorted atoms), so they
differ from the reference by round-off that the impact amplifies, about 1e-13 after these
400 steps; 1e-9 leaves room and still catches a record swapped or lost (O(1) differences)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mpi_runner import mpi_run, needs_mpi
from scenes import PAPER_COEFFS, STEEL_WALL, fcc_ball, read_state_file, write_spheres_data

CENTRES, RADII = fcc_ball(1.7e-3, 3.2 * 1.7e-3, 0.03e-3, 3, radii=(0.70e-3, 0.85e-3))
Z_WALL = float(CENTRES[:, 2].min() - 0.851e-3)
N_STEPS = 400
RTOL = 1e-9


def script(every_step: bool) -> str:
    churn = ("neigh_modify every 1 delay 0 check no\natom_modify sort 1 0.5e-3\n" if every_step
             else "atom_modify sort 0 0\n")
    return f"""units si
atom_style sphere
atom_modify map array
comm_modify vel yes
newton on
boundary f f f
read_data atoms.data
{churn}pair_style tbbm
pair_coeff * * {PAPER_COEFFS.replace("cov 0", "cov 0.2")}
create_tbbm_bonds all multiplier 1.2 seed 7
fix w all tbbm/wall plane 0 0 {Z_WALL:.17g} 0 0 1 {STEEL_WALL}
fix integ all nve/sphere
timestep 7.7e-8
velocity all set 0 0.5 -20
compute b all tbbm/bonds
thermo_style custom step c_b[1] c_b[2] c_b[3] c_b[4] c_b[7]
thermo 100
run {N_STEPS}
write_tbbm_bonds final.bonds
"""


def run(tmp: Path, ranks: int, every_step: bool) -> tuple[dict, dict]:
    tmp.mkdir(parents=True, exist_ok=True)
    write_spheres_data(tmp / "atoms.data", CENTRES, RADII, 0.02)
    mpi_run(ranks, tmp, script(every_step))
    return read_state_file(tmp / "final.bonds")


def assert_same(ref: tuple[dict, dict], got: tuple[dict, dict]) -> None:
    (rb, rc), (gb, gc) = ref, got    # bond values: the slots, then the state
    assert sorted(gb) == sorted(rb), "the set of bonds changed"
    assert {k: v[-1] for k, v in gb.items()} == {k: v[-1] for k, v in rb.items()}, "bond states differ"
    broken = [k for k, v in rb.items() if v[-1] != 0]
    assert len(broken) >= 10, f"the scene must break bonds to test their records ({len(broken)} broke)"
    worst = max(np.max(np.abs(gb[k][:-1] - v[:-1]) / np.abs(v[:-1]).max()) for k, v in rb.items())
    assert worst < RTOL, f"bond values differ by {worst:.3g} (relative)"
    assert sorted(gc) == sorted(rc), "the set of contacts changed"


@needs_mpi
def test_records_survive_rebuilds_and_sorting(tmp_path):
    ref = run(tmp_path / "ref", 1, every_step=False)
    assert_same(ref, run(tmp_path / "churn", 1, every_step=True))


@needs_mpi
@pytest.mark.parametrize("every_step", [False, True])
def test_records_survive_migration(tmp_path, every_step):
    ref = run(tmp_path / "ref", 1, every_step=False)
    assert_same(ref, run(tmp_path / "np2", 2, every_step=every_step))
