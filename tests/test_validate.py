# SPDX-License-Identifier: GPL-2.0-only
"""`tbbm validate --quick`: every part of the validation report runs and its numbers hold where
there is a reference (theory, an independent recount, the rank count); and the claim
measurements (`tbbm.claims`) on series whose answer is known."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from cli_runner import run_cli

from tbbm import claims

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate")
    proc = run_cli("validate", "--quick", "--out", str(out), "--work", str(out / "work"), cwd=REPO, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return out, json.loads((out / "validation.json").read_text()), proc.stdout


def test_report_has_every_part_and_a_verdict_per_claim(quick):
    out, data, _ = quick
    text = (out / "validation.md").read_text()
    for title in ("## 1. Calibration", "## 2. The paper's case", "### 2.1 Why the 80 % count", "## 3. The Appendix",
                  "## 4. Speed against error", "## 5. Only what the scene needs", "## 6. LAMMPS' BPM peer",
                  "## 7. Hard cases", "## 8. Crushing between two platens"):
        assert title in text
    figs = {"calibration", "paper_series", "force_rose", "fields", "appendix", "work_precision", "crush"}
    assert figs <= {p.stem for p in (out / "validation").glob("*.png")}
    assert len(data["claims"]) >= 18
    for c in data["claims"]:
        assert c["verdict"] in ("reproduced", "not reproduced", "within the seed spread"), c
        assert c["measured"] and c["criterion"]
    # every claim is in the table with its verdict
    assert text.count("| **") == len(data["claims"])


def test_energy_of_the_papers_run(quick):
    """Section 2.2: the partition of the paper's run at its end from its own ledger, its residual
    against the 0.1 % target, the hand-over rule of its input; the other runs go without the
    ledger (it costs every step: their loop times stay comparable)."""
    from tbbm.analysis import Run
    from tbbm.validate import RESIDUAL_TARGET_PCT

    out, data, _ = quick
    text = (out / "validation.md").read_text()
    section = text[text.index("### 2.2 Energy"):]
    e = data["numbers"]["paper"]["energy_ledger"]
    (led,) = Run.open(out / "work" / "runs" / "paper").energy()
    pct = led.partition().percent()
    assert e["percent"] == pytest.approx(pct, rel=1e-12)
    assert f"| dissipated by damping (normal, tangential; contacts and wall) | {led.partition().damping * 1e3:.4g} | " \
        f"{pct['damping']:.3f} |" in section
    largest = float(np.abs(led["residual"]).max() / led.initial_kinetic * 100)
    assert e["residual_largest_pct"] == pytest.approx(largest) and largest <= RESIDUAL_TARGET_PCT
    assert f"at\nmost {largest:.3g} % in magnitude over the run: within the target of 0.1 %" in section
    assert "Hand-over rule: continuous (the contact of a pair whose bond failed starts" in section
    assert e["handover"] == "continuous"    # the default: no keyword in the input
    assert (out / "validation" / "paper_energy.png").stat().st_size > 20000
    params = json.loads((out / "work" / "runs" / "hard_ranks=1" / "params.json").read_text())
    assert params["scenario"]["energy"] is False


def test_handover_rule_read_from_the_input(tmp_path):
    from tbbm.validate import handover_rule

    (tmp_path / "a.in").write_text("pair_style  tbbm\npair_coeff * * G 1\n")
    (tmp_path / "b.in").write_text("pair_style  tbbm beam euler handover overlap rolling no\n")
    (tmp_path / "c.in").write_text("# pair_style tbbm handover x\npair_style tbbm\n")
    (tmp_path / "d.in").write_text("pair_style tbbm handover paper\n")
    # no keyword: the pair style's default
    assert [handover_rule(tmp_path / f"{k}.in") for k in "abcd"] == ["continuous", "overlap", "continuous", "paper"]


def test_calibration_against_theory(quick):
    """Figs 5-6: E_B = 3 GPa to 1e-9; the pull-off at 23 MPa (the step overshoots by < 1e-3)."""
    cal = quick[1]["numbers"]["calibration"]
    assert cal["slope_Pa"] == pytest.approx(3e9, rel=1e-9)
    assert cal["pull_off_stress_Pa"] == pytest.approx(23e6, rel=1e-3)
    assert cal["pull_off_force_N"] == pytest.approx(23e6 * math.pi * (0.45 * 0.75e-3) ** 2, rel=1e-3)
    assert cal["modes"] == [1]


def test_probe_recount_matches_the_compute(quick):
    """The per-bond samples of the probe, recounted in Python (sigma_T >= 0.8 sigma_T,b of intact
    bonds), give compute tbbm/bonds value 5 at the same steps: the early peak of the thermo count
    every 10 steps and of the recount agree within the sampling (the recount sees every 20 us)."""
    nums = quick[1]["numbers"]["paper"]["near80"]
    own, fine = nums["readings"]["own"], nums["fine"]
    assert own["early_peak"] > 0
    # the unsmoothed recount's peak can only be above the 150-step average of the same count
    assert own["early_peak"] >= 0.8 * fine["early_peak"]
    assert abs(own["early_peak_t"] - fine["early_peak_t"]) <= 30e-6


def test_probe_recount_exact(quick):
    """Exactly: at every sampled step, the recount equals the thermo count of that step."""
    from tbbm.analysis import read_local_dump, thermo

    out = quick[0]
    probe = out / "work" / "probe"
    th = thermo(probe / "log.lammps")
    by_step = dict(zip(th["Step"].astype(int), th["c_bonds[5]"]))
    checked = 0
    for step, a in read_local_dump(probe / "probe.dump"):
        if step in by_step and a.size:
            intact = a[:, 6] == 0
            assert int((intact & (a[:, 2] >= 0.8 * a[:, 4])).sum()) == by_step[step], step
            checked += 1
    assert checked >= 5


def test_ranks_give_the_same_breaks(quick):
    hard = quick[1]["numbers"]["hard_cases"]
    r1, r2 = hard["hard_ranks=1"], hard["hard_ranks=2"]
    assert r1["survived"] and r2["survived"]
    assert r1["broken_bonds"] == r2["broken_bonds"] and r1["broken_tension"] == r2["broken_tension"]
    assert r1["particle_damage"] == pytest.approx(r2["particle_damage"], rel=1e-12)


def test_the_stability_guard_stops_the_hard_dt_cases(quick):
    """The hard cases at 0.5 and 0.9 of the setup's stability limit run with dt_check stability
    guard_every 1: the stability guard stops them (before, the overlap check stopped the blow-up),
    with a limit below the step, and the report's row says so with the step."""
    out, data, _ = quick
    text = (out / "validation.md").read_text()
    hard = data["numbers"]["hard_cases"]
    for share in ("0.5", "0.9"):
        n = hard[f"hard_dt={share}limit"]
        assert n["guard_step"] > 0 and n["guard_limit"] > 0 and not n["survived"]
        row = re.search(rf"^\| dt={share}limit \| stopped by the stability guard at step (\d+) \(limit (\S+) s "
                        r"below the step (\S+) s\) \|", text, re.M)
        assert row and int(row.group(1)) == n["guard_step"], text[-3000:]
        assert float(row.group(2)) < float(row.group(3))


def test_paired_study_differences(quick):
    """The shared base runs are reused: dt_fraction 0.1, sigma_s 10 MPa and CoV 0.1 are the same
    runs, so their summaries are identical; CoV 0.5 draws a wider strength spread and breaks more
    bonds in shear than CoV 0 (with sigma_s 10 MPa)."""
    s = quick[1]["numbers"]["studies"]["summary"]
    assert s["dt_fraction=0.1"] == s["sigma_s=10e6"] == s["cov=0.1"]
    assert s["cov=0.5"]["broken_shear"][0] > s["cov=0"]["broken_shear"][0]


def test_validate_resumes(quick, tmp_path):
    """A second validate over the same work folder reruns nothing."""
    out = quick[0]
    proc = run_cli("validate", "--quick", "--only", "hard", "--out", str(tmp_path), "--work", str(out / "work"),
                   cwd=REPO, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "runs to do" not in proc.stdout


def test_validate_refuses_unknown_part(tmp_path):
    from cli_runner import one_line_error

    err = one_line_error(run_cli("validate", "--quick", "--only", "everything", "--out", str(tmp_path), cwd=REPO))
    assert "unknown part" in err and "calibration" in err


# ---------------------------------------------------------------- the measurements on known series
def test_peaks_early_and_late():
    t = np.linspace(0, 0.5e-3, 501)
    v = np.exp(-((t - 0.07e-3) / 0.02e-3) ** 2) * 60 + np.exp(-((t - 0.3e-3) / 0.05e-3) ** 2) * 20
    p = claims.peaks(t, v)
    assert p["early_peak_t"] == pytest.approx(0.07e-3, abs=1.1e-6)
    assert p["late_peak_t"] == pytest.approx(0.3e-3, abs=1.1e-6)
    assert p["peak"] == pytest.approx(60, rel=1e-3) and p["late_peak"] == pytest.approx(20, rel=1e-2)


def test_energy_history_finds_the_dip():
    t = np.linspace(0, 1e-3, 1001)
    rot = np.interp(t, [0, 0.1e-3, 0.2e-3, 0.5e-3, 1e-3], [0, 1.0, 0.7, 2.0, 1.5])
    ke = 1.0 - 0.9 * np.minimum(t / 0.4e-3, 1)
    e = claims.energy_history(t, ke, rot, window=1)
    assert e["rot_dip_depth"] == pytest.approx(0.3, abs=1e-3)
    assert e["rot_dip_t"] == pytest.approx(0.2e-3, abs=1.1e-6)
    assert e["rot_peak_t"] == pytest.approx(0.5e-3, abs=1.1e-6)
    assert e["ke_lost_by_0.5ms"] == pytest.approx(0.9, abs=1e-3)
    mono = claims.energy_history(t, ke, t.copy(), window=1)
    assert mono["rot_dip_depth"] == 0.0


def test_near_strength_readings():
    """Bond 1 reaches 80 % at the second sample and falls back; bond 2 stays at 50 %; bond 3
    reaches it, then breaks: 'own' counts the present, 'ever' the history of intact bonds."""
    def rows(s1, s2, s3, state3):    # id_a id_b sigma_T sigma_S sigma_T,b sigma_S,b state
        return np.array([[1, 2, s1, 0, 10, 10, 0], [2, 3, s2, 0, 10, 10, 0], [3, 4, s3, 0, 20, 10, state3]], float)

    frames = [(0.0, rows(1, 5, 1, 0)), (1.0, rows(9, 5, 17, 0)), (2.0, rows(2, 5, 0, 1))]
    r = claims.near_strength_counts(frames, 0.8, mean_strength=10.0)
    assert r["own"].tolist() == [0, 2, 0]
    assert r["ever"].tolist() == [0, 2, 1]
    assert r["mean"].tolist() == [0, 2, 0]


def test_paired_difference():
    from tbbm.validate import paired

    a = {(1, 1): 1.0, (2, 1): 2.0, (3, 1): 3.5}
    b = {(1, 1): 0.5, (2, 1): 1.5, (3, 1): 2.5, (4, 1): 9.0}
    d, se, n = paired(a, b)
    assert n == 3 and d == pytest.approx(2.0 / 3) and se == pytest.approx(np.std([0.5, 0.5, 1.0], ddof=1) / 3 ** 0.5)


def test_crush_record_per_speed(quick):
    """The crushing record: per speed the seeds' peak force and work to fracture (mean of the
    runs' own numbers), and the quasi-static reading as a yes or no."""
    _, data, _ = quick
    crush = data["numbers"]["crush"]
    for v, runs in crush["runs"].items():
        assert len(runs) == 2
        peaks = [r["peak_force_N"] for r in runs]
        assert crush["stats"][v]["peak_force_N"][0] == pytest.approx(np.mean(peaks), rel=1e-12)
        assert all(p > 0 for p in peaks) and all(r["work_to_fracture_mJ"] > 0 for r in runs)
    assert isinstance(crush["quasi_static"], bool)


def test_verdicts_recomputed_from_the_stored_report(quick):
    """Every claim of a report follows from its stored numbers and plan through the rows of
    tbbm.verdicts: recomputed from validation.json, the verdicts equal the report's own."""
    from types import SimpleNamespace

    from tbbm.verdicts import ROWS, judge

    _, data, _ = quick
    again = judge(ROWS, data["numbers"], SimpleNamespace(**data["plan"]))
    assert [v.__dict__ for v in again] == data["claims"]
    assert len(again) == len(ROWS)    # the quick plan runs every part


def test_a_new_claim_is_one_row():
    """A row with its metric is judged where its part's numbers are present, and left out where
    they are not; its text may name the plan's values."""
    from types import SimpleNamespace

    from tbbm.verdicts import Row, judge

    rows = (Row("calibration", "Fig X", "slope at {plan.name} with {ranks} ranks", "within 1 %",
                lambda n, plan: (f"{n['calibration']['slope_Pa']:.3g} Pa", n["calibration"]["slope_Pa"] > 1.0)),
            Row("missing", "Fig Y", "not measured", "never", lambda n, plan: ("", True)),
            Row("calibration", "Fig Z", "spread", "neutral", lambda n, plan: ("0", None)))
    got = judge(rows, {"calibration": {"slope_Pa": 3e9}}, SimpleNamespace(name="quick", ranks=(1, 2)))
    assert [(v.figure, v.claim, v.measured, v.verdict) for v in got] == [
        ("Fig X", "slope at quick with 1, 2 ranks", "3e+09 Pa", "reproduced"),
        ("Fig Z", "spread", "0", "within the seed spread")]
