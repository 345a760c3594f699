# SPDX-License-Identifier: GPL-2.0-only
"""The driver's robustness (`tbbm impact`, `tbbm pack`, `tbbm report`): Ctrl-C, user errors as
one line, the step budget, one rule for seeds and multipliers."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_runner import one_line_error, run_cli






# --------------------------------------------------------------------------------
# Ctrl-C
# --------------------------------------------------------------------------------
def _thermo_steps(log: Path) -> list[int]:
    try:
        text = log.read_text(errors="replace")
    except FileNotFoundError:
        return []
    return [int(s) for s in re.findall(r"^\s+(\d+)\s+[-+0-9.eE]+\s", text, flags=re.M)]


def _interrupt(tmp_path: Path, nprocs: int) -> tuple[subprocess.CompletedProcess, float, Path]:
    """Start a 3 ms quick impact (about 39,000 steps, several seconds), send SIGINT once the log
    shows it running past step 400, and return (the process, seconds from signal to exit, folder)."""
    out = tmp_path / f"run{nprocs}"
    p = subprocess.Popen([sys.executable, "-m", "tbbm.cli", "impact", "--quick", "--duration", "3e-3",
                          "--np", str(nprocs), "--out", str(out)],
                         cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while max(_thermo_steps(out / "log.lammps"), default=0) < 400:
        assert p.poll() is None, p.communicate()
        assert time.time() < deadline, "the run did not start"
        time.sleep(0.05)
    t = time.time()
    p.send_signal(signal.SIGINT)
    try:
        stdout, stderr = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        stdout, stderr = p.communicate()
        pytest.fail(f"tbbm impact --np {nprocs} ignored SIGINT:\n{stdout}\n{stderr}")
    waited = time.time() - t
    return subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr), waited, out


@pytest.mark.parametrize("nprocs", [1, 2])
def test_ctrl_c_stops_the_run_and_leaves_a_partial_run(tmp_path, nprocs):
    """SIGINT stops `tbbm impact` (in-process and under mpirun) at once: exit 130, one line, no
    traceback; status.json is unfinished and records the last complete frame; `tbbm report`
    (np 1) and `tbbm analyze` (np 2) then cover the finished part, marked partial."""
    proc, waited, out = _interrupt(tmp_path, nprocs)
    assert waited < 3.0, f"took {waited:.1f} s to stop"
    assert proc.returncode == 130, (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = [l for l in proc.stderr.splitlines() if l.startswith("tbbm impact:")]
    assert len(lines) == 1 and re.match(r"tbbm impact: interrupted at step \d+ \(t = .* ms", lines[0]), proc.stderr
    assert str(out) in lines[0] and "partial results" in lines[0]
    assert re.search(r"tbbm impact: \d+ steps \(", proc.stdout)       # announced before the run
    status = json.loads((out / "status.json").read_text())
    params = json.loads((out / "params.json").read_text())
    assert status["finished"] is False and status["interrupted"] is True
    frame = status["last_frame"]
    k = max(1, round(params["scenario"]["dump_every"] / params["timestep"]))
    assert frame["frames"] >= 2 and frame["step"] > 0 and frame["step"] % k == 0
    assert frame["step"] <= status["last_step"] < params["steps"]
    assert not (out / "tbbm.stop").exists()

    from tbbm import analysis

    with pytest.raises(ValueError, match="is not a finished run"):
        analysis.Run.open(out)
    r = analysis.Run.open(out, partial=True)
    assert r.partial
    # everything read ends at the last complete frame, and tells the same story there
    brk, fb, th = r.breaks(), r.final_bonds(), r.thermo()
    assert len(brk) == 0 or brk.step.max() <= frame["step"]
    assert th["Step"][-1] <= frame["step"]
    assert len(brk) == (~fb.intact).sum()
    t, _ = r.damage()
    assert len(t) == frame["frames"] and t[-1] == pytest.approx(frame["step"] * r.dt - r.t0)

    if nprocs == 1:
        rep = run_cli("report", str(out), cwd=tmp_path)
        assert rep.returncode == 0, rep.stderr
        text = (out / "report" / "report.md").read_text()
        assert "(partial)" in text.splitlines()[0] and "interrupted at step" in text
    else:
        ana = run_cli("analyze", str(out), cwd=tmp_path)
        assert ana.returncode == 0, ana.stderr
        assert "partial" in ana.stdout and "interrupted at step" in ana.stdout


def test_report_of_a_missing_folder_says_so(tmp_path):
    for cmd in ("report", "analyze"):
        err = one_line_error(run_cli(cmd, str(tmp_path / "nope"), cwd=tmp_path, timeout=60))
        assert "nope: no such folder" in err
    (tmp_path / "empty").mkdir()
    err = one_line_error(run_cli("report", str(tmp_path / "empty"), cwd=tmp_path, timeout=60))
    assert "no status.json" in err


# --------------------------------------------------------------------------------
# user errors: one line, before packing
# --------------------------------------------------------------------------------
def _unwritable(tmp_path: Path) -> Path:
    """A folder path that cannot be created, as any user (root included)."""
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        return ro / "run"
    if not os.path.isdir("/sys/kernel"):
        pytest.skip("needs /sys (running as root, so permissions cannot make a folder unwritable)")
    return Path("/sys/tbbm-run")


@pytest.mark.parametrize("case", ["under_a_file", "unwritable", "velocity_inf", "velocity_too_high",
                                  "duration_inf", "duration_below_a_dump", "bad_number"])
def test_impact_user_errors_are_one_line_before_packing(tmp_path, case):
    (tmp_path / "afile").write_text("")
    args = {"under_a_file": ["--out", str(tmp_path / "afile" / "sub")],
            "unwritable": ["--out", str(_unwritable(tmp_path))],
            "velocity_inf": ["--velocity", "inf"],
            "velocity_too_high": ["--velocity", "1000"],
            "duration_inf": ["--duration", "inf"],
            "duration_below_a_dump": ["--duration=1e-9"],
            "bad_number": ["--velocity", "fast"]}[case]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "r")]
    proc = run_cli("impact", "--quick", "--no-progress", *args, cwd=tmp_path)
    err = one_line_error(proc)
    assert "packing" not in proc.stdout    # refused before packing
    assert err.startswith("tbbm impact: ")
    expect = {"under_a_file": "is not a folder", "unwritable": "cannot write", "velocity_inf": "velocity",
              "velocity_too_high": "velocity", "duration_inf": "duration",
              "duration_below_a_dump": "duration must be >= 2e-05 s", "bad_number": "--velocity"}[case]
    assert expect in err
    assert not (tmp_path / "r").exists()


def test_pack_user_errors_are_one_line_before_packing(tmp_path):
    (tmp_path / "afile").write_text("")
    for args, expect in [([str(tmp_path / "afile" / "a.data")], "is not a folder"),
                         ([str(tmp_path), "--n", "50"], "is a folder"),
                         (["a.data", "--density", "inf"], "--density"),
                         (["a.data", "--multiplier", "0.5"], "multiplier must be in [1, 3], got 0.5"),
                         (["a.data", "--mould", "inf"], "mould_diameter")]:
        proc = run_cli("pack", *args, cwd=tmp_path, timeout=60)
        err = one_line_error(proc)
        assert err.startswith("tbbm pack: ") and expect in err, err
        assert proc.stdout == ""
    assert not (tmp_path / "a.data").exists()


@pytest.mark.parametrize("seed", ["0", "-3", "2147483648"])
def test_one_seed_rule_for_pack_and_impact(tmp_path, seed):
    """create_tbbm_bonds reads the seed as a positive 32-bit integer; pack and impact both refuse
    anything else, with the same words."""
    rule = "--seed must be an integer in [1, 2147483647]"
    err_pack = one_line_error(run_cli("pack", "a.data", "--n", "50", "--seed", seed, cwd=tmp_path, timeout=60))
    err_impact = one_line_error(run_cli("impact", "--quick", "--seed", seed, "--out", "r", cwd=tmp_path, timeout=60))
    assert rule in err_pack and rule in err_impact
    assert err_pack.replace("tbbm pack: ", "") == err_impact.replace("tbbm impact: ", "")


def test_seed_and_multiplier_rules_in_the_library():
    from tbbm.packing import PackingParams
    from tbbm.scenarios import BondParams

    for bad in (0, -1, 2 ** 31):
        with pytest.raises(ValueError, match=r"seed must be an integer in \[1, 2147483647\]"):
            PackingParams(seed=bad)
        with pytest.raises(ValueError, match=r"seed must be an integer in \[1, 2147483647\]"):
            BondParams(seed=bad)
    PackingParams(seed=2 ** 31 - 1)
    with pytest.raises(ValueError, match=r"multiplier must be in \[1, 3\]"):
        BondParams(multiplier=0.5)


# --------------------------------------------------------------------------------
# the step budget
# --------------------------------------------------------------------------------
def test_step_budget(tmp_path):
    """--velocity 1e-6 would take about 10 s of simulated fall (1.3e8 steps): refused before
    packing; a run over --max-steps is refused after packing (the time step needs the packing)
    unless --force, and every run says how many steps it takes."""
    proc = run_cli("impact", "--quick", "--velocity", "1e-6", "--out", "slow", cwd=tmp_path)
    err = one_line_error(proc)
    assert "steps" in err and "over the budget of 5000000" in err and "--force" in err
    assert "packing" not in proc.stdout and not (tmp_path / "slow").exists()

    # --quick: 2849 steps, at least 2159 by the bound before packing
    proc = run_cli("impact", "--quick", "--no-report", "--no-progress", "--max-steps", "2500", "--out", "over",
                   cwd=tmp_path)
    err = one_line_error(proc)
    assert re.search(r"2849 steps \(0\.22\d* ms simulated at dt = 7\.72\d*e-08 s\) are over the budget of 2500",
                     err), err
    assert "packing" in proc.stdout
    assert not (tmp_path / "over").exists()    # the folder it made for the check is gone again

    proc = run_cli("impact", "--quick", "--no-report", "--no-progress", "--max-steps", "1000", "--force",
                   "--out", "forced", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "tbbm impact: 2849 steps (" in proc.stdout
    assert json.loads((tmp_path / "forced" / "status.json").read_text())["finished"] is True


# --------------------------------------------------------------------------------
# the rendered input: the stop file, the limits of ImpactScenario
# --------------------------------------------------------------------------------
def test_stop_file_ends_repeated_impacts(tmp_path):
    """The input stops at the next check (STOP_CHECK_EVERY steps) once tbbm.stop exists, skips the remaining
    impacts and still writes final.bonds; `lmp -in` alone honours it the same way."""
    import tbbm
    from tbbm import lammps_data
    from tbbm import packing as pk
    from tbbm.scenarios import STOP_CHECK_EVERY, STOP_FILE, ImpactScenario

    p = pk.pack(pk.PackingParams(n_particles=60, porosity=0.5, seed=4))
    s = ImpactScenario(duration=0.02e-3, dump_every=0.01e-3, bond_dump_every=0.01e-3, impacts=3)
    dt = s.timestep(p)
    lammps_data.write_data(tmp_path / "a.data", positions=s.place(p), radii=p.radii, density=s.density,
                           box_margin=1e-3)
    (tmp_path / "in.impact").write_text(s.render("a.data", dt))
    (tmp_path / STOP_FILE).write_text("")
    old = os.getcwd()
    os.chdir(tmp_path)
    try:
        L = tbbm.new_lammps(["-log", "log.lammps"])
        L.file("in.impact")
        step = L.extract_global("ntimestep")
        L.close()
    finally:
        os.chdir(old)
    log = (tmp_path / "log.lammps").read_text()
    assert step == STOP_CHECK_EVERY and log.count("Loop time") == 1 and "tbbm impact 2 of 3" not in log
    assert f"fix-id tbbm_stop met on step {STOP_CHECK_EVERY}" in log
    assert (tmp_path / "final.bonds").exists()


@pytest.mark.parametrize("kwargs,text", [
    (dict(velocity=float("inf")), "velocity must be > 0 m/s and at most 100 m/s"),
    (dict(velocity=100.5), "velocity must be > 0 m/s and at most 100 m/s"),
    (dict(velocity=float("nan")), "velocity must be > 0 m/s"),
    (dict(duration=float("inf")), "duration must be >= 0.0001 s"),
    (dict(duration=1e-9), "duration must be >= 0.0001 s"),
    (dict(duration=1e-5, dump_every=2e-5), "duration must be >= 2e-05 s"),
    (dict(gap=float("inf")), "gap must be finite"),
    (dict(dump_every=0.0), "dump_every and bond_dump_every must be finite and > 0"),
])
def test_scenario_limits(kwargs, text):
    from tbbm.scenarios import ImpactScenario

    with pytest.raises(ValueError, match=re.escape("ImpactScenario: " + text)):
        ImpactScenario(**kwargs)
    ImpactScenario(velocity=100.0, duration=1e-4)    # the limits themselves are allowed


def test_a_lammps_error_is_one_message_not_a_traceback(tmp_path):
    """A run LAMMPS stops (here an impact at twice the critical step, which blows up) ends
    `tbbm impact` with exit 1 and LAMMPS' message, naming the log; no Python traceback."""
    proc = run_cli("impact", "--quick", "--out", str(tmp_path / "r"), "--no-report", "--no-progress",
                   "--set", "dt_fraction=2", "--set", "dt_check=warn", cwd=tmp_path)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    assert "LAMMPS stopped the run" in proc.stderr and "blowing up" in proc.stderr and "log.lammps" in proc.stderr


def test_impact_refuses_a_run_without_dumps(tmp_path):
    """dumps=no is for the bench's timing runs: tbbm impact needs the dumps for its status,
    analysis and report, and says so in one line before packing."""
    err = one_line_error(run_cli("impact", "--quick", "--out", str(tmp_path / "r"), "--set", "dumps=no",
                                 cwd=tmp_path))
    assert "dumps=no is for timing runs" in err and not (tmp_path / "r" / "in.impact").exists()


def test_impact_of_your_own_packing(tmp_path):
    """--packing FILE: the run uses the file's particles (placed by the scene: the same shape,
    translated), params.json names the file; a file it cannot use is refused in one line."""
    import numpy as np  # noqa: PLC0415

    from tbbm.lammps_data import read_data  # noqa: PLC0415

    proc = run_cli("pack", "mine.data", "--n", "60", "--porosity", "0.5", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    proc = run_cli("impact", "--quick", "--packing", "mine.data", "--set", "duration=2e-5", "--set",
                   "dump_every=1e-5", "--out", "run", "--no-progress", "--no-report", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    params = json.loads((tmp_path / "run" / "params.json").read_text())
    assert params["packing_source"].endswith("mine.data") and params["packing"]["shape"] == "file"
    mine, used = read_data(tmp_path / "mine.data"), read_data(tmp_path / "run" / "agglomerate.data")
    shift = used.positions - mine.positions
    np.testing.assert_allclose(shift, np.broadcast_to(shift[0], shift.shape), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(used.diameters, mine.diameters)
    (tmp_path / "bad.txt").write_text("x y z r\n0 0 0 0.001\n0.003 0 0 -0.001\n")
    err = one_line_error(run_cli("impact", "--quick", "--packing", "bad.txt", "--out", "r2", cwd=tmp_path))
    assert "bad.txt:3: radius -0.001 must be > 0" in err and not (tmp_path / "r2").exists()
