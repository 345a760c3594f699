# SPDX-License-Identifier: GPL-2.0-only
"""`tbbm continue`: a run that was cut off goes on from its last restart file."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
from tbbm.layout import ENERGY_TERMS
import pytest

from tbbm import packing as pk
from tbbm.analysis import Run, dump_frames
from tbbm.run import restart_files, run_impact
from tbbm.scenarios import ImpactScenario
from cli_runner import run_cli



def cut_off(src: Path, dst: Path, step: int) -> None:
    """A copy of the finished run `src` as a run killed just after `step` would leave it: the log
    ends there, each dump ends in half a frame after it, no final.bonds, no later restart files,
    status.json unfinished."""
    import shutil

    shutil.copytree(src, dst)
    for name in ("atoms.dump", "breaks.dump", "bonds.dump"):
        fr = dump_frames(dst / name)
        end = max(e for s, e in fr if s <= step)
        nxt = [e for s, e in fr if s > step]
        data = (dst / name).read_bytes()
        (dst / name).write_bytes(data[:end + ((nxt[0] - end) // 2 if nxt else 0)])
    log = (dst / "log.lammps").read_text().splitlines()
    k = next(i for i, l in enumerate(log) if re.match(rf"\s+{step}\s", l))
    (dst / "log.lammps").write_text("\n".join(log[:k + 1]) + "\n")
    for s, p in restart_files(dst):
        if s > step:
            p.unlink()
    (dst / "final.bonds").unlink()
    st = json.loads((dst / "status.json").read_text())
    st.update(finished=False, interrupted=True, last_step=step)
    (dst / "status.json").write_text(json.dumps(st))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    p = pk.pack(pk.PackingParams(n_particles=120, porosity=0.5, seed=3))
    s = ImpactScenario(duration=0.1e-3, dump_every=0.02e-3, bond_dump_every=0.02e-3, restart_every=0.04e-3,
                       packing=p.params)
    out = tmp_path_factory.mktemp("ref") / "run"
    run_impact(s, p, out, progress=False, keep_restarts=True)
    return out


def test_continue_from_the_last_restart(reference, tmp_path):
    ref = Run.open(reference)
    steps = [s for s, _ in restart_files(reference)]
    assert len(steps) >= 3 and "restart " in (reference / "in.impact").read_text()
    every = ref.params["scenario"]["thermo_every"]
    cut = (sorted(steps)[1] // every + 1) * every    # the first thermo row past the second restart file
    assert sorted(steps)[1] < cut < sorted(steps)[2]
    cut_off(reference, tmp_path / "run", cut)
    proc = run_cli("continue", str(tmp_path / "run"), "--no-progress", "--no-report", cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    status = json.loads((tmp_path / "run" / "status.json").read_text())
    assert status["finished"] is True and status["continued_from"] == sorted(steps)[1]
    assert restart_files(tmp_path / "run") == []    # finished: its restart files are gone
    run = Run.open(tmp_path / "run")
    # every dump holds each step once, the same steps as the uncut run; the thermo steps increase
    for name in ("atoms.dump", "breaks.dump", "bonds.dump"):
        assert [s for s, _ in dump_frames(tmp_path / "run" / name)] == [s for s, _ in dump_frames(reference / name)]
    th = run.thermo()
    assert np.all(np.diff(th["Step"]) > 0) and th["Step"][-1] == ref.thermo()["Step"][-1]
    # the same failures (no failure twice: the break records up to the restart are kept, the
    # continuation's start after it) and, to the setup's velocity round-off, the same motion
    b, rb = run.breaks(), ref.breaks()
    pairs = set(zip(b.id_a.astype(int), b.id_b.astype(int)))
    assert len(pairs) == len(b)
    assert abs(len(b) - len(rb)) <= 0.02 * len(rb) + 1
    assert (~run.final_bonds().intact).sum() == len(b)
    x, y = list(run.frames()), list(ref.frames())
    assert max(float(np.abs(p[1] - q[1]).max()) for p, q in zip(x, y)) < 1e-6
    # the energy ledger goes on from the restart file: one ledger with the uncut run's rows (and the
    # continuation's first, at the restart step), its start the uncut run's, its terms too to 1e-5
    # of the kinetic energy (the motion differs by the setup's round-off), closed.  Tangential
    # damping and sliding are compared as their sum: a contact at the Coulomb cap books its
    # tangential force to one or the other, and the setup's round-off can tip it (2.8e-7 J
    # between the two, 6e-5 of the kinetic energy, measured; the sum agrees to 1e-9 of it)
    (led,), (ref_led,) = run.energy(), ref.energy()
    assert sorted(set(ref_led.step) | {status["continued_from"]}) == led.step.tolist()
    same = np.isin(led.step, ref_led.step)
    assert led["start_energy"][-1] == ref_led["start_energy"][-1]

    def merged(ledger, rows):
        v = ledger.values[rows].copy()
        names = list(ENERGY_TERMS)
        for damp, slide in (("damping_tangential", "sliding"), ("wall_damping_tangential", "wall_sliding")):
            v[:, names.index(damp)] += v[:, names.index(slide)]
            v[:, names.index(slide)] = 0.0
        return v

    np.testing.assert_allclose(merged(led, same), merged(ref_led, slice(None)), rtol=0,
                               atol=1e-5 * ref_led.initial_kinetic)
    assert abs(led.closure).max() < 1e-3


def test_continue_refusals(reference, tmp_path):
    proc = run_cli("continue", str(reference), cwd=tmp_path)
    assert proc.returncode == 2 and "is finished; nothing to continue" in proc.stderr
    first = min(s for s, _ in restart_files(reference))
    cut_off(reference, tmp_path / "early", first - first % 200)    # a thermo row before the first restart file
    proc = run_cli("continue", str(tmp_path / "early"), cwd=tmp_path)
    assert proc.returncode == 2 and "no complete restart file to continue from" in proc.stderr
    assert "\n" not in proc.stderr.strip()
    proc = run_cli("continue", str(tmp_path / "nope"), cwd=tmp_path)
    assert proc.returncode == 2 and "nope: no such folder" in proc.stderr
    with pytest.raises(ValueError, match="only a run of one impact can be continued"):
        ImpactScenario(impacts=2).render_continue("r", 1e-8, 10)


def test_finished_runs_drop_their_restart_files(tmp_path):
    p = pk.pack(pk.PackingParams(n_particles=60, porosity=0.5, seed=4))
    s = ImpactScenario(duration=0.06e-3, dump_every=0.02e-3, restart_every=0.02e-3, packing=p.params)
    run_impact(s, p, tmp_path / "a", progress=False)
    assert "restart " in (tmp_path / "a" / "in.impact").read_text() and restart_files(tmp_path / "a") == []
    run_impact(s, p, tmp_path / "b", progress=False, keep_restarts=True)
    assert len(restart_files(tmp_path / "b")) >= 2


def test_a_restart_file_of_another_state_is_refused(reference, tmp_path):
    """A restart file that is not this run's state at its step (copied in from another run; here
    an earlier one of this run renamed to the later step) is refused: its atoms are compared with
    atoms.dump at that step first (continued, it would make the atoms jump in the run's dumps)."""
    steps = sorted(s for s, _ in restart_files(reference))
    every = Run.open(reference).params["scenario"]["thermo_every"]
    cut = (steps[1] // every + 1) * every
    cut_off(reference, tmp_path / "run", cut)
    files = dict(restart_files(tmp_path / "run"))
    files[steps[1]].write_bytes(files[steps[0]].read_bytes())
    proc = run_cli("continue", str(tmp_path / "run"), "--no-progress", "--no-report", cwd=tmp_path)
    err = proc.stderr.strip()
    assert proc.returncode == 2 and "\n" not in err, proc.stderr
    assert f"restart.{steps[1]}.tbbm does not belong to this run: at step {steps[1]}" in err, err
