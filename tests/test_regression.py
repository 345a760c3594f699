# SPDX-License-Identifier: GPL-2.0-only
"""Regression references of the engine (LAMMPS unittest/force-styles style).

The scene, the stored quantities, the tolerance and the regeneration command
are described in tests/regression.py and tests/README.md.  After an intended
change of the engine:

    python tests/regression.py --regenerate

and commit tests/data/regression_scene.yaml.
"""

from __future__ import annotations

import numpy as np
import pytest

import regression as reg
from kernel_targets import runnable_targets
from mpi_runner import mpi_run, needs_mpi


@pytest.fixture(scope="module")
def states():
    return reg.compute_states()


@pytest.fixture(scope="module")
def ref():
    assert reg.DATA.exists(), f"no reference file {reg.DATA}: create it with {reg.REGENERATE}"
    return reg.read_reference()


def test_matches_references(states, ref):
    """run 0 and +10 steps: forces, torques, per-atom virial, pe, evdwl, pressure tensor,
    wall force at 1e-12 of each quantity's largest magnitude; bond/contact counts equal."""
    bad = reg.compare(states, ref)
    if bad:
        pytest.fail(reg.report(bad), pytrace=False)


def test_scene_exercises_every_path(states):
    """The preparation leaves what the references are meant to guard (with margins, so
    that a changed bond law keeps them): loaded intact bonds in every load component,
    broken bonds, particle contacts with tangential history (one on a broken bond) and
    wall contacts."""
    for st in ("init", "run"):
        c = states[st]["counts"]
        assert c["bonds_intact"] >= 30 and c["bonds_broken"] >= 1, c
        assert c["contacts"] >= 3 and c["wall_contacts"] >= 5, c
        assert c["bonds_intact"] + c["bonds_broken"] == c["bonds_created"], c
    bonds = states["init"]["bond_state"]
    intact = np.array([v for v in bonds.values() if v[-1] == 0])
    s = reg.SLOT
    # end rotations (rad): 1e-6 rad is a moment of about 6e-8 N m on these bonds
    N, Ta, Tb = intact[:, s["N"]], intact[:, s["TA"]:s["TA"] + 3], intact[:, s["TB"]:s["TB"] + 3]
    assert (N > 0).any() and (N < 0).any(), "bonds both stretched and compressed"
    for name, col in (("twist", Ta[:, 0] - Tb[:, 0]), ("bending y", Ta[:, 1]), ("bending z", Ta[:, 2]),
                      ("bending y at b", Tb[:, 1]), ("bending z at b", Tb[:, 2])):
        assert (np.abs(col) > 1e-6).sum() >= 10, f"too few bonds carry {name}"
    broken = [k for k, v in bonds.items() if v[-1] != 0]
    assert (6, 18) in broken, "the weak bond that turns into a contact must have failed"


def test_virial_consistent(states):
    """The per-atom virial (compute stress/atom NULL pair) sums to the global one
    (compute pressure NULL pair times the volume)."""
    V = states["volume"]
    for st in ("init", "run"):
        total = -states[st]["atom_virial"].sum(0) / V
        err, _ = reg.worst_rel(total, states[st]["stress"])
        assert err < 1e-13, f"{st}: sum of per-atom virials differs from the global virial by {err:.2e}"


def test_detects_a_change(ref):
    """The comparison fails, naming the quantities and the regenerate command, when one
    coefficient of the scene changes by 1e-6 relative (the contact friction)."""
    scene = reg.scene_input()
    assert "mu_s 0.1 " in scene
    changed = reg.compute_states(scene.replace("mu_s 0.1 ", "mu_s 0.1000001 ", 1))
    bad = reg.compare(changed, ref)
    text = reg.report(bad)
    assert any(b.startswith("run_forces: max relative difference") for b in bad), text
    assert any(b.startswith("scene:") for b in bad), text
    assert reg.REGENERATE in text


@needs_mpi
def test_two_ranks_match_references(ref, tmp_path):
    """The same scene on `mpirun -np 2 lmp`, the box split at x = 2 mm through the bonded
    block: same references, same tolerance.  (Observed: within 1e-15 of the one-rank
    values; the ranks add a ghost atom's force contributions in another order.)"""
    log = mpi_run(2, tmp_path, reg.mpi_input(2), timeout=60)
    assert "2 by 1 by 1 MPI processor grid" in log
    bad = reg.compare(reg.read_mpi_run(tmp_path), ref)
    if bad:
        pytest.fail(reg.report(bad, "mpirun -np 2"), pytrace=False)


@pytest.mark.parametrize("target", runnable_targets())
def test_every_kernel_target_matches_references(ref, target, monkeypatch):
    """The references hold, at the same tolerance, with each batched-kernel target this CPU
    runs forced by TBBM_KERNEL: x86-64-v3 and v4 at the references' 1e-12 in a native build
    (they contract the same products into FMA; only the vector width differs), the x86-64
    baseline, whose log says it has no FMA, at reg.EPSILON_NO_FMA (see there)."""
    monkeypatch.setenv("TBBM_KERNEL", target)
    states = reg.compute_states()
    if target == "x86-64":
        assert not states["fma"], "the log must say the baseline kernel has no FMA"
    bad = reg.compare(states, ref)
    if bad:
        pytest.fail(reg.report(bad, f"TBBM_KERNEL={target}"), pytrace=False)


def test_log_names_the_kernel(tmp_path, monkeypatch):
    """The first run's log names the kernel: the best this CPU runs, or the forced one; a
    target the CPU lacks or an unknown name stops with the names it may take."""
    monkeypatch.delenv("TBBM_KERNEL", raising=False)
    best = runnable_targets()[-1]
    log = mpi_run(1, tmp_path, reg.mpi_input(1), timeout=60)
    assert f"pair_style tbbm: beam kernel {best} (" in log and "the best this CPU runs of" in log, log[-2000:]
    assert log.count("beam kernel") == 1, "said once, not at every run"
    monkeypatch.setenv("TBBM_KERNEL", runnable_targets()[0])
    log = mpi_run(1, tmp_path, reg.mpi_input(1), timeout=60)
    assert f"beam kernel {runnable_targets()[0]} (" in log and "forced by TBBM_KERNEL" in log
    monkeypatch.setenv("TBBM_KERNEL", "avx9000")
    with pytest.raises(Exception) as err:
        mpi_run(1, tmp_path, reg.mpi_input(1), timeout=60)
    assert "TBBM_KERNEL=avx9000: unknown kernel target 'avx9000'; compiled in:" in str(err.value)
