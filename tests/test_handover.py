# SPDX-License-Identifier: GPL-2.0-only
"""The three hand-over rules of pair_style tbbm (keyword handover; docs/pair_tbbm.md).

Scene: a touching bonded pair driven head on at 0.5 m/s each (e = 1: no damping; sigma_c =
1 MPa), so that the bond fails in compression while the spheres overlap.

* paper: contacts only between unbonded pairs; at the failing step the force is the Hertz
  force of the whole overlap, and its elastic energy appears from nothing (the ledger's
  `handover`, 8/15 E* sqrt(R*) delta^2.5 with the half-step work term);
* continuous: the contact starts from the overlap at failure: no force jump, nothing appears;
* parallel: the contact acts beside the bond while the spheres overlap, so failure hands
  nothing over.

The ledger's residual (the trapezoidal error of the stiff contact at this step, 8e-8 s) was
measured at 2.1e-4, 2.4e-5 and 5.6e-6 of the start energy for the three rules, falling to
1.3e-5, 2.3e-7 and 9.4e-7 at a quarter of the step; the tolerances are 2.5x the measured values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import tbbm
from scenes import PAPER_COEFFS, box, pair, spheres
from test_energy_ledger import NAMES
from test_hard_cases import counts, energy_probe, probe

R = 1e-3
V0 = 0.5
E_STAR = 1.0 / (2 * (1 - 0.2 ** 2) / (2 * 26e9 * 1.2))
N_STEPS = 600


def head_on(rule: str) -> tuple[dict, dict, np.ndarray]:
    L = tbbm.new_lammps()
    try:
        box(L, -0.01, 0.01)
        spheres(L, [(-R, 0, 0), (R, 0, 0)], 2 * R)
        pair(L, f"handover {rule}", PAPER_COEFFS.replace("e 0.6", "e 1").replace("sigma_c 300e6", "sigma_c 1e6"))
        L.commands_string(f"""create_tbbm_bonds all multiplier 1.2
set atom 1 vx {V0}
set atom 2 vx {-V0}
fix integ all nve/sphere
timestep 8e-8
compute b all tbbm/bonds
compute e all tbbm/energy
""")
        names = energy_probe(L, 1, {"bc": "c_b[4]", "fx1": "fx[1]", "x1": "x[1]", "x2": "x[2]", "vx1": "vx[1]",
                                    "ho": "c_e[17]", "un": "c_e[4]", "res": "c_e[22]"})
        L.command(f"run {N_STEPS}")
        s = probe(L, names, N_STEPS + 1)
        led = dict(zip(NAMES, (float(x) for x in L.numpy.extract_compute("e", 0, 1))))
        c = counts(L)
    finally:
        L.close()
    assert c[3] == 1 and c[0] == 0, f"{rule}: expected one compressive failure: {c}"
    return s, led, c


def failing_step(s: dict) -> int:
    k = int(np.argmax(s["bc"] > 0))
    assert 2 * R - (s["x2"][k] - s["x1"][k]) > 0, "the bond must break while the spheres overlap"
    return k


def test_paper_rule_creates_the_hertz_energy_of_the_overlap():
    s, led, _ = head_on("paper")
    k = failing_step(s)
    delta = 2 * R - (s["x2"][k] - s["x1"][k])
    hertz = 8 / 15 * E_STAR * math.sqrt(R / 2) * delta ** 2.5
    # the half-step term: minus half the elastic force's work over the step, |F| * 2 v dt / 2
    fel = 4 / 3 * E_STAR * math.sqrt(R / 2) * delta ** 1.5
    assert led["appeared_at_handover"] == pytest.approx(hertz, abs=fel * 2 * V0 * 8e-8)
    assert led["appeared_at_handover"] > 0.5 * hertz
    assert abs(led["residual"]) < 5e-4 * led["start_energy"]


def test_continuous_rule_starts_the_contact_from_the_overlap_at_failure():
    """No force at the failing step (the bond is gone, the contact is at its reference); the
    pair goes on approaching against a contact that builds from zero and rebounds; nothing
    appears (handover 0 exactly) and the energy is conserved (e = 1) to the ledger's residual."""
    s, led, _ = head_on("continuous")
    k = failing_step(s)
    assert s["fx1"][k] == 0.0
    assert s["un"][k] == 0.0 and s["un"][k + 5] > 0.0, "the contact must build up after the failure"
    assert led["appeared_at_handover"] == 0.0
    assert np.all(s["ho"] == 0.0)
    assert abs(led["residual"]) < 6e-5 * led["start_energy"]
    assert s["vx1"][-1] < -0.5 * V0, "the pair must rebound"


def test_parallel_rule_acts_beside_the_bond():
    """While bonded and overlapping, the pair already feels Hertz beside the bond (its energy is
    in the ledger before failure); failure hands nothing over."""
    s, led, _ = head_on("parallel")
    k = failing_step(s)
    delta = 2 * R - (s["x2"] - s["x1"])
    before = np.nonzero((delta > 0) & (np.arange(len(delta)) < k))[0]
    assert len(before) >= 5
    m = before[-1]
    assert s["un"][m] == pytest.approx(8 / 15 * E_STAR * math.sqrt(R / 2) * delta[m] ** 2.5, rel=1e-9)
    assert abs(led["appeared_at_handover"]) < 1e-12 * led["start_energy"]
    assert abs(led["residual"]) < 1.5e-5 * led["start_energy"]
