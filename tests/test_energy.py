# SPDX-License-Identifier: GPL-2.0-only
"""The energy ledger on the Python side: reading compute tbbm/energy from the thermo output
(tbbm.analysis.energy_ledger), the partition and the per-impact ledgers on a hand-made log
with known answers; short impacts whose ledgers close, to second order in the time step; the
report's energy section."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tbbm import packing as pk
from tbbm.analysis import (CUMULATIVE, DAMPING, ELASTIC, ENERGY_TERMS, FRICTION, KINETIC, WORK, EnergyPartition,
                           Run, energy_ledger)
from tbbm.run import run_impact
from tbbm.scenarios import ImpactScenario

NAMES = tuple(ENERGY_TERMS)


def _row(**terms: float) -> dict[str, float]:
    """The 22 terms of one row (0 where not given), start_energy 10 J, the residual closing the
    balance exactly (as the ledger's would without integration error)."""
    r = {n: 0.0 for n in NAMES}
    r.update(terms, start_energy=10.0)
    left = sum(r[n] for n in KINETIC + ELASTIC + DAMPING + FRICTION) + r["released_at_failure"]
    r["residual"] = left - 10.0 - r["appeared_at_handover"] - sum(r[n] for n in WORK)
    return r


def _log(path: Path, *runs: list[tuple[int, dict[str, float]]]) -> Path:
    """A LAMMPS log with one thermo table per run: Step, two other columns, then c_energy[1..22]."""
    lines = ["LAMMPS (22 Jul 2025 - Update 4)"]
    for rows in runs:
        lines.append("   Step   v_t   KinEng   " + "   ".join(f"c_energy[{k}]" for k in range(1, 23)))
        lines += [f"  {step}  0.5  {r['ke_trans']:.10g}  " + "  ".join(f"{r[n]:.10g}" for n in NAMES) for step, r in rows]
        lines.append(f"Loop time of 0.1 on 1 procs for {rows[-1][0] - rows[0][0]} steps with 10 atoms")
    path.write_text("\n".join(lines) + "\n")
    return path


START = _row(ke_trans=9.0, ke_rot=1.0)
MID = _row(ke_trans=5.0, ke_rot=1.0, bond_elastic=1.5, damping_normal=0.5, released_at_failure=1.0,
           appeared_at_handover=0.2, work_gravity=0.01)
END = _row(ke_trans=2.0, ke_rot=0.5, bond_elastic=1.0, contact_normal_elastic=0.2, contact_tangential_elastic=0.1,
           wall_normal_elastic=0.3, damping_normal=1.0, damping_tangential=3.0, sliding=-1.5, rolling=0.4,
           wall_damping_normal=0.6, wall_damping_tangential=0.2, wall_sliding=0.1, wall_rolling=0.2,
           released_at_failure=2.0, appeared_at_handover=0.1, work_gravity=0.05, work_walls=0.02, work_other=0.01)
# the relaunch of a second impact: velocities set again (kinetic energy back up by 7 J, which no
# term sees, so the run's residual jumps), the particles lifted (gravity's work down by 0.01 J)
RELAUNCH = _row(**{**{n: END[n] for n in NAMES[:20]}, "ke_trans": 9.0, "work_gravity": 0.04})
LATER = _row(**{**{n: RELAUNCH[n] for n in NAMES[:20]}, "ke_trans": 4.0, "damping_normal": 2.0,
                "released_at_failure": 3.0, "work_gravity": 0.045, "sliding": 1.5})


def test_partition_of_a_hand_made_log(tmp_path):
    """One impact: the rows as written, the partition at the end by the groups of the ledger."""
    led = energy_ledger(_log(tmp_path / "log.lammps", [(0, START), (200, MID), (400, END)]))
    assert led.step.tolist() == [0, 200, 400]
    for n in NAMES:
        np.testing.assert_allclose(led[n], [START[n], MID[n], END[n]], rtol=1e-9, atol=1e-15, err_msg=n)
    p = led.partition()
    expected = EnergyPartition(initial_kinetic=10.0, kinetic=2.5, elastic=1.6, damping=1 + 3 + 0.6 + 0.2,
                               friction=-1.5 + 0.4 + 0.1 + 0.2, released=2.0, appeared=0.1, work=0.08,
                               residual=END["residual"])
    for f in expected.__dataclass_fields__:
        assert getattr(p, f) == pytest.approx(getattr(expected, f), rel=1e-9, abs=1e-12), f
    assert p.residual == pytest.approx(2.5 + 1.6 + 4.8 - 0.8 + 2.0 - 10.0 - 0.1 - 0.08)
    assert p.percent()["damping"] == pytest.approx(48.0) and p.percent()["friction"] == pytest.approx(-8.0)
    np.testing.assert_allclose(led.closure, led["residual"] / 10.0)
    (only,) = led.impacts()    # no step repeats: one impact, as written
    np.testing.assert_array_equal(only.values, led.values)


def test_relaunch_starts_a_ledger_and_a_continuation_replaces_rows(tmp_path):
    """Two impacts: the log has two rows at the relaunch step; the second impact's ledger starts
    at the second (its start energy the kinetic and elastic energy there, its sums from zero),
    and closes where the run's own residual jumped.  A run continued from a restart at step 200
    replaces the rows from 200 on."""
    led = energy_ledger(_log(tmp_path / "a.log", [(0, START), (400, END)], [(400, RELAUNCH), (800, LATER)]))
    assert led.step.tolist() == [0, 400, 400, 800]
    first, second = led.impacts()
    assert first.step.tolist() == [0, 400] and second.step.tolist() == [400, 800]
    assert second.initial_kinetic == pytest.approx(9.5)
    assert second["start_energy"][0] == pytest.approx(9.5 + 1.0 + 0.2 + 0.1 + 0.3)
    for n in CUMULATIVE:
        assert second[n][0] == 0.0, n
    assert second["damping_normal"][-1] == pytest.approx(1.0) and second["released_at_failure"][-1] == pytest.approx(1.0)
    assert second["work_gravity"][-1] == pytest.approx(0.005) and second["sliding"][-1] == pytest.approx(3.0)
    assert led["residual"][2] - led["residual"][1] == pytest.approx(7.01)
    # the second impact's own balance: -5 J kinetic, +1 damping, +3 sliding, +1 released against
    # +0.005 J of gravity's work leave a residual of -0.005 J, not the run's 7 J jump
    assert second["residual"].tolist() == pytest.approx([0.0, -0.005], abs=1e-8)
    left = second.sum(KINETIC + ELASTIC + DAMPING + FRICTION) + second["released_at_failure"]
    right = second["start_energy"] + second["appeared_at_handover"] + second.sum(WORK) + second["residual"]
    np.testing.assert_allclose(left, right, rtol=0, atol=1e-8)
    both = first.partition() + second.partition()
    assert both.initial_kinetic == pytest.approx(10 + 9.5) and both.released == pytest.approx(2.0 + 1.0)

    cont = energy_ledger(_log(tmp_path / "b.log", [(0, START), (200, MID), (400, MID)], [(200, MID), (400, END)]))
    assert cont.step.tolist() == [0, 200, 400]
    assert cont["sliding"][-1] == pytest.approx(-1.5)
    (tmp_path / "plain.log").write_text("   Step   KinEng\n  0  1.0\nLoop time of 0.1 on 1 procs for 0 steps\n")
    assert energy_ledger(tmp_path / "plain.log") is None


# |residual| / start energy a short impact must stay below: the residual is velocity Verlet's
# error, second order in the time step; at 4 m/s and the paper's dt_fraction 0.1 five packings of
# 120 spheres gave 0.5e-4 to 2.0e-4 at most over the run (20 m/s: up to 9.3e-4).  A term the
# ledger missed would show as more than 1e-3 (the wall's dissipation alone is several %).
CLOSURE_TOL = 1e-3


def short_impact(folder: Path, dt_fraction: float = 0.1, **kw) -> Run:
    """120 spheres at 4 m/s, 0.1 ms after first contact (bonds break, the wall and the contacts
    dissipate): about 0.2 s of LAMMPS."""
    p = pk.pack(pk.PackingParams(n_particles=120, porosity=0.5, seed=3))
    s = ImpactScenario(**{"duration": 0.1e-3, "dump_every": 0.02e-3, "bond_dump_every": 0.1e-3,
                          "dt_fraction": dt_fraction, "packing": p.params, **kw})
    run_impact(s, p, folder, progress=False)
    return Run.open(folder)


@pytest.fixture(scope="module")
def short_runs(tmp_path_factory) -> dict[float, Run]:
    base = tmp_path_factory.mktemp("energy")
    return {f: short_impact(base / f"dt{f:g}", f) for f in (0.1, 0.05)}


def test_a_short_impact_closes_to_second_order(short_runs):
    """The ledger closes to CLOSURE_TOL, and its residual is the integration's error: halving the
    time step divides it by about 4 (4.1 measured); its kinetic energy is LAMMPS' own."""
    worst = {}
    for f, run in short_runs.items():
        (led,) = run.energy()
        th = run.thermo()
        np.testing.assert_allclose(led["ke_trans"], th["KinEng"], rtol=1e-9)
        np.testing.assert_allclose(led["ke_rot"], th["c_rot"], rtol=1e-9, atol=1e-12 * led.initial_kinetic)
        assert led.step[-1] == th["Step"][-1] == run.params["steps"]
        p = led.partition()
        assert p.released > 0 and len(run.breaks()) > 0
        assert led["wall_damping_normal"][-1] > 0 and led["damping_normal"][-1] > 0
        worst[f] = float(np.abs(led.closure).max())
        assert worst[f] < CLOSURE_TOL, f"dt_fraction {f}: |residual| / start up to {worst[f]:.3g}"
    assert 3 < worst[0.1] / worst[0.05] < 5, worst


def test_repeated_impacts_get_a_ledger_each(tmp_path):
    """impacts = 2: the relaunch puts energy in that no term sees (the run's own residual jumps
    by more than 10 % of the start energy), and each impact's ledger from its relaunch closes."""
    from tbbm.analysis import energy_ledger

    run = short_impact(tmp_path / "r", impacts=2, duration=0.04e-3)
    impacts = run.energy()
    assert len(impacts) == 2
    n = run.params["steps"]
    assert impacts[0].step[-1] == impacts[1].step[0] == n and impacts[1].step[-1] == 2 * n
    raw = energy_ledger(run.path / "log.lammps")
    assert np.abs(raw.closure).max() > 0.1
    for led in impacts:
        assert np.abs(led.closure).max() < CLOSURE_TOL
    # the relaunch sets the velocities of the start again (spins are kept)
    assert impacts[1]["ke_trans"][0] == pytest.approx(impacts[0]["ke_trans"][0], rel=1e-9)


def test_report_has_the_energy_section(short_runs, tmp_path):
    """tbbm report: the energy section, its figure and the 22 terms at the end (J: the ledger's
    last row; % of the initial kinetic energy) with the closure; the partition in the run's
    numbers (analysis.json, sweeps).  A run without the ledger has none of them."""
    import re

    from tbbm.report import ENERGY_LABELS, ENERGY_NUMBERS, numbers, write_report

    run = short_runs[0.1]
    text = write_report(run.path).read_text()
    (led,) = run.energy()
    k0 = led.initial_kinetic
    section = text[text.index("\n## Energy\n"):]
    assert "![energy](energy.png)" in section
    for name, label in ENERGY_LABELS.items():
        v = led[name][-1]
        assert re.search(rf"^\| [a-z ]+: {re.escape(label)} \| {v:.6g} \| {100 * v / k0:.3f} \|$", section, re.M), name
    assert f"| initial kinetic energy | {k0:.6g} | 100 |" in section
    assert (f"| closure: residual / start energy, at the end (largest over the run) | {led.closure[-1]:.3g} "
            f"({np.abs(led.closure).max():.3g}) |") in section
    sliding = led["sliding"][-1] + led["wall_sliding"][-1]
    assert ("Sliding is booked negative" in section) == (sliding < -0.01 * k0)
    png = (run.path / "report" / "energy.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20000
    nums, pct = numbers(run), led.partition().percent()
    for key in ENERGY_NUMBERS:
        assert nums[key] == pytest.approx(pct[key.split("_")[1]], rel=1e-12), key

    off = short_impact(tmp_path / "off", energy=False)
    assert off.energy() == []
    assert "## Energy" not in write_report(off.path).read_text()
    assert not (off.path / "report" / "energy.png").exists() and not set(ENERGY_NUMBERS) & set(numbers(off))
