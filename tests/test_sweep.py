# SPDX-License-Identifier: GPL-2.0-only
"""`tbbm sweep`: a parameter times strength seeds, --jobs, resume, the comparison."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from cli_runner import run_cli

# a tiny quick run: 120 spheres, one dump interval after contact (a few seconds each)
TINY = ["--quick", "--set", "n_particles=120", "--set", "porosity=0.5", "--set", "duration=2e-5"]



def test_sweep_runs_resumes_and_compares(tmp_path):
    out = tmp_path / "sw"
    args = ["sweep", *TINY, "--vary", "sigma_s=5e6,20e6", "--seeds", "2", "--jobs", "2", "--out", str(out),
            "--no-progress", "--no-report"]    # taken as tbbm impact takes them
    proc = run_cli(*args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "4 runs, 0 done already, 4 to run (2 at once)" in proc.stdout
    names = sorted(p.name for p in (out / "runs").iterdir())
    assert names == ["sigma_s=20e6_ss12345_ps12345", "sigma_s=20e6_ss12346_ps12345",
                     "sigma_s=5e6_ss12345_ps12345", "sigma_s=5e6_ss12346_ps12345"]
    numbers = {}
    for n in names:
        p = json.loads((out / "runs" / n / "params.json").read_text())
        sigma, ss = n.split("_ss")[0].split("=")[1], int(n.split("_ss")[1].split("_")[0])
        assert p["values"]["bonds.sigma_s"] == float(sigma) and p["strength_seed"] == ss
        assert p["packing_seed"] == 12345 and p["values"]["packing.n_particles"] == 120
        numbers[n] = json.loads((out / "runs" / n / "analysis.json").read_text())["numbers"]
    # the two strength seeds differ (else the spread over seeds means nothing)
    assert numbers[names[0]]["broken_bonds"] != numbers[names[1]]["broken_bonds"] or \
        numbers[names[0]]["first_failure_us"] != numbers[names[1]]["first_failure_us"]
    rows = list(csv.DictReader(open(out / "comparison.csv")))
    assert [r["sigma_s"] for r in rows] == ["5e6", "20e6"] and all(r["runs"] == "2" for r in rows)
    for r in rows:
        vals = [numbers[n]["bond_damage"] for n in names if n.startswith(f"sigma_s={r['sigma_s']}_")]
        assert float(r["bond_damage_mean"]) == pytest.approx(np.mean(vals), rel=1e-5)
        assert float(r["bond_damage_std"]) == pytest.approx(np.std(vals, ddof=1), rel=1e-5, abs=1e-9)
    md = (out / "comparison.md").read_text()
    assert "| 5e6 | 2 |" in md and "±" in md and "broken / created bonds" in md
    assert (out / "outcome.png").stat().st_size > 1000 and (out / "series.png").stat().st_size > 1000
    _energy_columns(out, rows, numbers, md)

    # cut off: one run lost its status (killed mid-run); the others are kept as they are
    cut = out / "runs" / names[2]
    (cut / "status.json").unlink()
    kept = {n: (out / "runs" / n / "status.json").stat().st_mtime_ns for n in names if n != names[2]}
    proc = run_cli(*args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "4 runs, 3 done already, 1 to run" in proc.stdout and names[2] in proc.stdout
    assert json.loads((cut / "status.json").read_text())["finished"] is True
    assert {n: (out / "runs" / n / "status.json").stat().st_mtime_ns for n in kept} == kept

    # an analysis.json copied in from another run (other seed) is not taken for this run's
    (out / "runs" / names[1] / "analysis.json").write_bytes((out / "runs" / names[0] / "analysis.json").read_bytes())
    proc = run_cli(*args, cwd=tmp_path)
    assert proc.returncode == 0 and "4 runs, 3 done already, 1 to run" in proc.stdout, proc.stdout + proc.stderr
    again = json.loads((out / "runs" / names[1] / "analysis.json").read_text())["numbers"]
    assert again == numbers[names[1]] != numbers[names[0]]

    # another plan in the same folder is refused
    proc = run_cli("sweep", *TINY, "--vary", "sigma_s=1e6", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2 and "holds another sweep" in proc.stderr and "\n" not in proc.stderr.strip()


def _energy_columns(out, rows, numbers, md):
    """The energy partition at the end per grid point: mean and spread over the seeds of each run's
    numbers, in the CSV and in a table of comparison.md; runs without a ledger (made before it,
    or with energy=no) are left out of it, and with none the columns are gone."""
    from tbbm.report import ENERGY_NUMBERS
    from tbbm.sweep import comparison

    text = md[md.index("Energy at the end"):]
    assert "| sigma_s | runs | " + " | ".join(ENERGY_NUMBERS.values()) + " |" in text
    for r in rows:
        for key in ENERGY_NUMBERS:
            vals = [numbers[n][key] for n in numbers if n.startswith(f"sigma_s={r['sigma_s']}_")]
            assert float(r[f"{key}_mean"]) == pytest.approx(np.mean(vals), rel=1e-5, abs=1e-9), key
            assert float(r[f"{key}_std"]) == pytest.approx(np.std(vals, ddof=1), rel=1e-5, abs=1e-9), key
        assert f"| {r['sigma_s']} | 2 | {float(r['energy_damping_pct_mean']):.4g} ± " in text
    # one run without a ledger: its grid point's partition is the other run's
    names = sorted(numbers)
    older = out / "runs" / names[0] / "analysis.json"
    data = json.loads(older.read_text())
    data["numbers"] = {k: v for k, v in data["numbers"].items() if k not in ENERGY_NUMBERS}
    older.write_text(json.dumps(data))
    comparison(out)
    row = next(r for r in csv.DictReader(open(out / "comparison.csv")) if names[0].startswith(f"sigma_s={r['sigma_s']}_"))
    assert float(row["energy_residual_pct_mean"]) == pytest.approx(numbers[names[1]]["energy_residual_pct"], rel=1e-5)
    for n in names:
        path = out / "runs" / n / "analysis.json"
        data = json.loads(path.read_text())
        data["numbers"] = {k: v for k, v in data["numbers"].items() if k not in ENERGY_NUMBERS}
        path.write_text(json.dumps(data))
    comparison(out)
    assert "energy_" not in (out / "comparison.csv").read_text()
    assert "Energy at the end" not in (out / "comparison.md").read_text()


@pytest.mark.parametrize("args,text", [
    (["--vary", "sigma=1,2"], "--vary: unknown parameter 'sigma'; closest: sigma_t, sigma_s"),
    (["--vary", "cov=0.1,2"], "--vary: BondParams: cov must be in [0, 1]"),
    (["--vary", "cov"], "--vary: expected KEY=V1,V2,..., got 'cov'"),
    (["--vary", "sigma_s=10e6,10e6"], "--vary: sigma_s lists the value 10e6 twice (10e6 and 10e6)"),
    (["--vary", "sigma_s=10e6,1e7"], "--vary: sigma_s lists the value 1e7 twice (10e6 and 1e7)"),
    (["--seeds", "0"], "--seeds must be >= 1"),
    (["--jobs", "0"], "--jobs must be >= 1"),
])
def test_sweep_refuses_before_running(tmp_path, monkeypatch, capsys, args, text):
    from tbbm.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "--quick", *args, "--out", "sw"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    assert err.startswith("tbbm sweep: ") and text in err, err
    assert not (tmp_path / "sw").exists()
