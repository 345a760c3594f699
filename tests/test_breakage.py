# SPDX-License-Identifier: GPL-2.0-only
"""`tbbm breakage`: the definition of broken, Vogel & Peukert's master curve, Wilson intervals, the
maximum-likelihood fit and its uncertainty, and the sweep folder read into breakage.csv/.md/.png."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from tbbm import breakage as bk
from tbbm.analysis import BOND_FILE_VERSION, NVALUES
from tbbm.cli import main, params_digest
from tbbm.errors import UserError
from tbbm.lammps_data import write_data

F_TRUE, W_TRUE, SIZE = 2.0, 5.0, 0.03       # kg J^-1 m^-1, J/kg, m
ENERGIES = np.linspace(8.0, 80.0, 8)         # S from 0.16 to 0.99


def _draw(rng: np.random.Generator, per_level: int, impacts: int = 1):
    e = np.repeat(ENERGIES, per_level)
    p = bk.master_curve(e, F_TRUE, W_TRUE, SIZE, impacts)
    return e, np.full(e.size, SIZE), np.full(e.size, impacts), rng.random(e.size) < p


# --------------------------------------------------------------------------------
# the definition, the model, the interval
# --------------------------------------------------------------------------------
def test_broken_means_largest_fragment_below_the_threshold():
    assert bk.is_broken(0.8999) and not bk.is_broken(0.9) and not bk.is_broken(1.0)
    assert bk.is_broken(0.49, threshold=0.5) and not bk.is_broken(0.6, threshold=0.5)
    assert "less than 0.9 of the agglomerate's mass" in bk.definition(0.9)
    for bad in (0.0, -0.1, 1.5, math.nan):
        with pytest.raises(UserError, match="--threshold must be in"):
            bk.check_threshold(bad)


def test_master_curve_hand_values():
    f, w_min, x = 2.0, 5.0, 0.03
    # at and below the threshold nothing breaks
    assert np.all(bk.master_curve([-1.0, 0.0, 3.0, 5.0], f, w_min, x) == 0.0)
    # f x k (W - W_min) = 1 and 2
    w1 = w_min + 1.0 / (f * x)
    assert bk.master_curve(w1, f, w_min, x) == pytest.approx(1 - math.exp(-1), rel=1e-12)
    assert bk.master_curve(w_min + 2.0 / (f * x), f, w_min, x) == pytest.approx(1 - math.exp(-2), rel=1e-12)
    # k impacts act as a k times larger size: the same S at half the energy above W_min
    assert bk.master_curve(w_min + 0.5 / (f * x), f, w_min, x, impacts=2) == pytest.approx(1 - math.exp(-1))
    assert bk.master_curve(1e9, f, w_min, x) == pytest.approx(1.0)


@pytest.mark.parametrize("hits, n, low, high", [
    (0, 10, 0.0, 0.2775),        # Newcombe, Stat Med 17 (1998) 857, Table II: 0/10
    (5, 10, 0.2366, 0.7634),     # (p + z^2/2n -+ z sqrt(p q / n + z^2/4n^2)) / (1 + z^2/n), z = 1.96
    (81, 263, 0.2553, 0.3662),   # Newcombe, Table II: 81/263
])
def test_wilson_interval_textbook(hits, n, low, high):
    lo, hi = bk.wilson_interval(hits, n)
    assert lo == pytest.approx(low, abs=6e-5) and hi == pytest.approx(high, abs=6e-5)


@pytest.mark.parametrize("energy, broken, text", [
    ([4.0] * 6, [1, 0, 1, 0, 0, 1], "one velocity only"),
    ([1.0, 1.0, 4.0, 4.0, 9.0, 9.0], [0] * 6, "none of the 6 runs broke"),
    ([1.0, 1.0, 4.0, 4.0, 9.0, 9.0], [1] * 6, "all 6 runs broke"),
    ([1.0, 1.0, 4.0, 4.0, 9.0, 9.0], [0, 0, 0, 0, 1, 1], "the outcomes are separated"),
    # 0/3, 1/2 at a step, then 3/3: the likelihood grows towards a step at 4 J/kg
    ([1.0] * 3 + [4.0] * 2 + [9.0] * 3, [0, 0, 0, 1, 0, 1, 1, 1],
     "the outcomes change at one energy: every run below W_m,kin = 4 J/kg held"),
])
def test_undetermined_fits_are_refused(energy, broken, text):
    n = len(energy)
    with pytest.raises(bk.FitUndetermined, match=text) as exc:
        bk.fit_master_curve(energy, [0.01] * n, [1] * n, np.array(broken, dtype=bool))
    assert isinstance(exc.value, UserError)


# --------------------------------------------------------------------------------
# the fit
# --------------------------------------------------------------------------------
def test_fit_recovers_the_truth_and_its_errors_shrink_as_one_over_root_n():
    rng = np.random.default_rng(20030101)
    small = bk.fit_master_curve(*_draw(rng, 200))
    large = bk.fit_master_curve(*_draw(rng, 800))
    for fit in (small, large):
        assert not fit.notes, fit.notes
        assert abs(fit.f_mat - F_TRUE) < 3 * fit.se_f_mat, (fit.f_mat, fit.se_f_mat)
        assert abs(fit.w_min - W_TRUE) < 3 * fit.se_w_min, (fit.w_min, fit.se_w_min)
        # both estimates are informative: the errors are a fraction of the values
        assert fit.se_f_mat < 0.1 * F_TRUE and fit.se_w_min < 0.2 * W_TRUE
    # four times the samples: half the standard errors (1/sqrt(4)), within 20 %
    assert large.se_f_mat / small.se_f_mat == pytest.approx(0.5, rel=0.2)
    assert large.se_w_min / small.se_w_min == pytest.approx(0.5, rel=0.2)
    # with many samples the profile-likelihood interval is +- 1.96 standard errors, within 15 %
    for est, se, (lo, hi) in ((large.f_mat, large.se_f_mat, large.f_mat_interval),
                              (large.w_min, large.se_w_min, large.w_min_interval)):
        assert lo < est < hi
        assert 0.5 * (hi - lo) == pytest.approx(1.96 * se, rel=0.15)


def test_observed_information_is_the_curvature_of_the_log_likelihood():
    rng = np.random.default_rng(7)
    data = _draw(rng, 100, impacts=2)
    fit = bk.fit_master_curve(*data)
    theta = np.array([fit.f_mat, fit.w_min])
    step = 1e-4 * np.abs(theta)

    def nll(t):
        return -bk.log_likelihood(t[0], t[1], *data)

    hess = np.empty((2, 2))
    for i in range(2):
        for j in range(2):
            ei, ej = np.eye(2)[i] * step[i], np.eye(2)[j] * step[j]
            hess[i, j] = (nll(theta + ei + ej) - nll(theta + ei - ej) - nll(theta - ei + ej)
                          + nll(theta - ei - ej)) / (4 * step[i] * step[j])
    assert np.linalg.inv(fit.covariance) == pytest.approx(hess, rel=1e-3)
    # the maximum: no step of either parameter raises the likelihood
    ll = bk.log_likelihood(fit.f_mat, fit.w_min, *data)
    assert ll == pytest.approx(fit.log_likelihood, rel=1e-12)
    for d in (np.array([1, 0]), np.array([0, 1]), np.array([1, 1])):
        for sign in (-1, 1):
            t = theta + sign * d * step
            assert bk.log_likelihood(t[0], t[1], *data) <= ll + 1e-9


def test_band_holds_the_fitted_curve_and_narrows_with_more_data():
    rng = np.random.default_rng(11)
    small, large = bk.fit_master_curve(*_draw(rng, 50)), bk.fit_master_curve(*_draw(rng, 800))
    w = np.array([10.0, 20.0, 40.0])
    widths = []
    for fit in (small, large):
        lo, hi = fit.band(w, SIZE)
        s = fit.probability(w, SIZE)
        assert np.all(lo <= s) and np.all(s <= hi) and np.all(hi - lo > 0)
        widths.append(hi - lo)
    assert np.all(widths[1] < 0.75 * widths[0])


# --------------------------------------------------------------------------------
# a sweep folder, through the command line
# --------------------------------------------------------------------------------
# four spheres of 1 mm about the origin, centres 2 mm out: a bounding sphere of 5 mm
POSITIONS = np.array([[2e-3, 0, 0], [-2e-3, 0, 0], [0, 2e-3, 0], [0, -2e-3, 0]])
RADII = np.full(4, 0.5e-3)


def _fake_sweep(root: Path, fractions: dict, sigma_t=None, unfinished=()) -> Path:
    """A sweep folder as tbbm sweep --vary velocity=... --seeds N leaves it: sweep.json, and per run
    params.json, status.json, agglomerate.data and analysis.json (numbers, params_sha256)."""
    seeds = list(range(12345, 12345 + len(next(iter(fractions.values())))))
    points = []
    for v, fr in fractions.items():
        for ss, largest in zip(seeds, fr):
            name = f"velocity={v}_ss{ss}_ps12345"
            points.append({"name": name, "values": {"velocity": v}, "strength_seed": ss, "packing_seed": 12345})
            run = root / "runs" / name
            run.mkdir(parents=True)
            values = {"velocity": float(v), "angle": 0.0, "impacts": 1, "bonds.seed": ss, "packing.seed": 12345,
                      "bonds.sigma_t": (sigma_t or {}).get((v, ss), 23e6)}
            params = {"scenario": {"velocity": float(v), "angle": 0.0, "impacts": 1, "gap": 1e-5},
                      "values": values, "strength_seed": ss, "packing_seed": 12345, "timestep": 1e-7, "steps": 10}
            (run / "params.json").write_text(json.dumps(params, indent=2))
            write_data(run / "agglomerate.data", positions=POSITIONS, radii=RADII, density=2650.0)
            if name in unfinished:
                (run / "status.json").write_text(json.dumps({"finished": False}))
                continue
            (run / "status.json").write_text(json.dumps({"finished": True}))
            numbers = {"largest_fraction": largest, "bond_damage": 1.0 - largest,
                       "particle_damage": 0.5 * (1 - largest), "fragments": 2.0}
            (run / "analysis.json").write_text(json.dumps({"numbers": numbers, "params_sha256": params_digest(run)}))
    plan = {"vary": [["velocity", [str(v) for v in fractions]]], "strength_seeds": seeds, "packing_seeds": [12345],
            "base": {}}
    (root / "sweep.json").write_text(json.dumps({"plan": plan, "points": points}, indent=2))
    return root


FRACTIONS = {"1": [0.99, 0.97, 0.95, 0.93],       # 0 of 4 below 0.9
             "2": [0.99, 0.95, 0.92, 0.60],       # 1
             "3": [0.97, 0.91, 0.50, 0.40],       # 2
             "4": [0.95, 0.30, 0.20, 0.10]}       # 3


def _wilson(k: int, n: int, z: float = 1.959963984540054):
    p = k / n
    centre, half = p + z * z / (2 * n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)


def test_cli_writes_table_fit_and_figure(tmp_path, capsys):
    sweep = _fake_sweep(tmp_path / "sw", FRACTIONS, unfinished={"velocity=4_ss12348_ps12345"})
    assert main(["breakage", str(sweep)]) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "largest_fraction < 0.9" in out and "velocity=4_ss12348_ps12345" in out
    rows = list(csv.DictReader(open(sweep / "breakage.csv")))
    assert [float(r["W_m_kin_J_kg"]) for r in rows] == [0.5, 2.0, 4.5, 8.0]     # v^2 / 2
    assert [int(r["runs"]) for r in rows] == [4, 4, 4, 3]                       # the unfinished run left out
    assert [int(r["broken"]) for r in rows] == [0, 1, 2, 2]                     # 0.10 was the unfinished one
    for r in rows:
        k, n = int(r["broken"]), int(r["runs"])
        assert float(r["S"]) == pytest.approx(k / n, rel=1e-5)
        lo, hi = _wilson(k, n)
        assert float(r["S_wilson_low"]) == pytest.approx(lo, abs=1e-6)
        assert float(r["S_wilson_high"]) == pytest.approx(hi, rel=1e-5)
        assert float(r["size_m"]) == pytest.approx(5e-3, rel=1e-6)
        assert 0 <= float(r["S_fit"]) <= 1 and r["threshold"] == "0.9"
        fr = FRACTIONS[r["velocity_m_s"]][:n]
        assert float(r["bond_damage_mean"]) == pytest.approx(1 - np.mean(fr), rel=1e-5)
        assert float(r["bond_damage_std"]) == pytest.approx(np.std(fr, ddof=1), rel=1e-5)
        assert float(r["largest_fraction_mean"]) == pytest.approx(np.mean(fr), rel=1e-5)
    # the fitted S rises with the energy and the fit is the one of the runs' outcomes
    assert np.all(np.diff([float(r["S_fit"]) for r in rows]) >= 0)
    fit = bk.fit_master_curve([0.5] * 4 + [2.0] * 4 + [4.5] * 4 + [8.0] * 3, [5e-3] * 15, [1] * 15,
                              [0] * 4 + [0, 0, 0, 1] + [0, 0, 1, 1] + [0, 1, 1])
    assert float(rows[2]["S_fit"]) == pytest.approx(fit.probability(4.5, 5e-3), rel=1e-4)
    md = (sweep / "breakage.md").read_text()
    assert "largest_fraction < 0.9" in md and "f_mat (kg J^-1 m^-1)" in md and "W_m,min (J/kg)" in md
    assert f"{fit.f_mat:.4g}" in md and "profile-likelihood" in md and "5 mm" in md
    assert "![breakage probability](breakage.png)" in md
    # these outcomes put the maximum on W_m,min = 0.5 J/kg, where every run held: said so
    assert "corner of the likelihood at W_m,min = 0.5 J/kg" in md and "(no standard error)" in md
    assert (sweep / "breakage.png").stat().st_size > 5000

    # another definition of broken: other counts, stated in the outputs
    assert main(["breakage", str(sweep), "--threshold", "0.55"]) == 0
    rows = list(csv.DictReader(open(sweep / "breakage.csv")))
    assert [int(r["broken"]) for r in rows] == [0, 0, 2, 2] and rows[0]["threshold"] == "0.55"
    assert "largest_fraction < 0.55" in (sweep / "breakage.md").read_text()


def test_cli_undetermined_fit_is_one_line_and_keeps_the_table(tmp_path, capsys):
    sweep = _fake_sweep(tmp_path / "sw", {"1": [0.99, 0.95, 0.92], "2": [0.5, 0.3, 0.2]})
    assert main(["breakage", str(sweep)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("tbbm breakage: no fit: the outcomes are separated") and "\n" not in err
    rows = list(csv.DictReader(open(sweep / "breakage.csv")))
    assert [int(r["broken"]) for r in rows] == [0, 3] and all(r["S_fit"] == "nan" for r in rows)
    assert "**Not fitted:** the outcomes are separated" in (sweep / "breakage.md").read_text()
    assert (sweep / "breakage.png").exists()


def test_cli_refuses_what_is_not_one_material_sweep(tmp_path, capsys):
    assert main(["breakage", str(tmp_path)]) == 2
    assert "not a sweep folder (no sweep.json" in capsys.readouterr().err
    sweep = _fake_sweep(tmp_path / "sw", {"1": [0.99, 0.5], "2": [0.5, 0.3]}, sigma_t={("2", 12346): 30e6})
    assert main(["breakage", str(sweep)]) == 2
    assert "the runs differ in bonds.sigma_t" in capsys.readouterr().err
    assert main(["breakage", str(sweep), "--threshold", "1.2"]) == 2
    assert "--threshold must be in (0, 1]" in capsys.readouterr().err


def test_a_number_missing_from_analysis_json_comes_from_the_run_files(tmp_path, capsys):
    """largest_fraction and bond_damage not recorded: the fragments of final.bonds (Run.fragments)."""
    sweep = _fake_sweep(tmp_path / "sw", {"1": [0.99, 0.99], "2": [0.2, 0.99], "3": [0.2, 0.99], "4": [0.2, 0.2]})
    run = sweep / "runs" / "velocity=2_ss12345_ps12345"
    analysis = json.loads((run / "analysis.json").read_text())
    del analysis["numbers"]["largest_fraction"], analysis["numbers"]["bond_damage"]
    (run / "analysis.json").write_text(json.dumps(analysis))
    # bonds 1-3 intact, 2-4 broken: fragments {1, 3}, {2}, {4} of equal spheres
    zeros = " ".join(["0"] * NVALUES)
    (run / "final.bonds").write_text(f"version {BOND_FILE_VERSION}\nbonds\n1 3 0 {zeros}\n2 4 1 {zeros}\n")
    assert main(["breakage", str(sweep)]) == 0, capsys.readouterr().err
    rows = list(csv.DictReader(open(sweep / "breakage.csv")))
    assert [int(r["broken"]) for r in rows] == [0, 1, 1, 2]
    assert float(rows[1]["largest_fraction_mean"]) == pytest.approx((0.5 + 0.99) / 2, rel=1e-6)
    assert float(rows[1]["bond_damage_mean"]) == pytest.approx((0.01 + 0.5) / 2, rel=1e-6)
