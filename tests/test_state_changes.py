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
