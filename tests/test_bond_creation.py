# SPDX-License-Identifier: GPL-2.0-only
"""create_tbbm_bonds: which pairs are bonded, bond radius, strengths (eqs 22-24)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import scenes
from scenes import SLOT
from scipy.spatial import cKDTree

from tbbm import lammps_data

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "inputs" / "impact" / "agglomerate.data"


def load_agglomerate(L, opts: str = "") -> None:
    L.commands_string(scenes.HEADER + f"boundary m m m\nread_data {DATA}\n")
    scenes.pair(L, opts, scenes.PAPER_COEFFS.replace("cov 0", "cov 0.1"))


def test_bonds_match_brute_force_pairs(lmp):
    """Every pair with |r_ab| <= 1.2 (R_a + R_b) is bonded, and no other (numpy cKDTree count)."""
    load_agglomerate(lmp)
    lmp.command("create_tbbm_bonds all multiplier 1.2 seed 5")
    st = scenes.bond_state(lmp)
    data = lammps_data.read_data(DATA)
    expected = set()
    x, r = data.positions, data.radii
    tree = cKDTree(x)
    for i, j in tree.query_pairs(1.2 * 2 * r.max()):
        if np.linalg.norm(x[i] - x[j]) <= 1.2 * (r[i] + r[j]):
            a, b = sorted((int(data.ids[i]), int(data.ids[j])))
            expected.add((a, b))
    assert set(st) == expected
    assert len(st) == 18003    # the committed packing: 8.77 bonds per particle


def test_bond_radius_and_strength_statistics(lmp):
    """R_B = lambda min(R) (physical, D1); strengths S (1 + 0.1 Z) truncated at |Z| <= 10: mean S
    and CoV 0.1 within sampling error of 18003 bonds (3 standard errors)."""
    load_agglomerate(lmp)
    lmp.command("create_tbbm_bonds all multiplier 1.2 seed 5")
    st = scenes.bond_state(lmp)
    data = lammps_data.read_data(DATA)
    rad = dict(zip(data.ids.astype(int), data.radii))
    rb = np.array([s[SLOT["RB"]] for s in st.values()])
    rb_expected = np.array([0.45 * min(rad[a], rad[b]) for a, b in st])
    np.testing.assert_allclose(rb, rb_expected, rtol=1e-15)
    n = len(st)
    for key, mean in (("STR_T", 23e6), ("STR_S", 10e6), ("STR_C", 300e6)):
        v = np.array([s[SLOT[key]] for s in st.values()]) / mean
        assert abs(v.mean() - 1) < 3 * 0.1 / math.sqrt(n)
        assert abs(v.std() - 0.1) < 3 * 0.1 / math.sqrt(2 * n)
    # independent draws: tensile and shear strengths uncorrelated
    t = np.array([s[SLOT["STR_T"]] for s in st.values()])
    s_ = np.array([s[SLOT["STR_S"]] for s in st.values()])
    assert abs(np.corrcoef(t, s_)[0, 1]) < 3 / math.sqrt(n)


def test_strengths_depend_only_on_seed_and_ids(lmp):
    """The same pair gets the same strengths whatever else is bonded (rank/order independence)."""
    load_agglomerate(lmp)
    lmp.command("group half id 1:2000")
    lmp.command("create_tbbm_bonds half multiplier 1.2 seed 5")
    part = scenes.bond_state(lmp)
    lmp.command("create_tbbm_bonds all multiplier 1.2 seed 5")
    full = scenes.bond_state(lmp)
    assert len(part) < len(full)
    for key, s in part.items():
        np.testing.assert_array_equal(s, full[key])


def test_radius_contact_variant(lmp):
    """radius contact: R_B = lambda x multiplier x min(R) (the other reading of D1)."""
    scenes.box(lmp)
    scenes.spheres(lmp, [(0, 0, 0), (2.2e-3, 0, 0)], 2e-3)
    scenes.pair(lmp)
    lmp.command("create_tbbm_bonds all multiplier 1.2 radius contact")
    (s,) = scenes.bond_state(lmp).values()
    assert s[SLOT["RB"]] == pytest.approx(0.45 * 1.2 * 1e-3, rel=1e-15)
    c = scenes.beam_constants(3e9, 0.4, 0.54e-3, 2.2e-3)
    assert s[SLOT["KA"]] == pytest.approx(c["ka"], rel=1e-14)
    assert s[SLOT["K4"]] == pytest.approx(c["k4"], rel=1e-14)
    assert s[SLOT["K2"]] == pytest.approx(c["k2"], rel=1e-14)


def test_time_step_check_uses_the_actual_particles_and_bonds(tmp_path):
    """The printed critical step is eq 18: min of eq 19 (Rayleigh, smallest particle) and eq 20
    with the lambda^2 correction, 2 sqrt(m_min / K_b,max) (lightest bonded particle, stiffest
    bond), computed here with numpy; 7 significant digits."""
    import re

    import tbbm

    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    load_agglomerate(L)
    L.command("create_tbbm_bonds all multiplier 1.2 seed 5")
    L.command("timestep 7.72e-8")
    L.command("run 0")
    st = scenes.bond_state(L)
    L.close()
    text = log.read_text()
    m = re.search(r"Rayleigh ([0-9.e+-]+) s, bond ([0-9.e+-]+) s \(m_min [0-9.e+-]+ kg, K_b,max [0-9.e+-]+ N/m\); "
                  r"critical ([0-9.e+-]+) s", text)
    assert m, text[-2000:]
    rayleigh, bond, crit = (float(g) for g in m.groups())
    data = lammps_data.read_data(DATA)
    r = data.radii
    G, nu = 26e9, 0.2
    t_r = (math.pi * r * math.sqrt(2650 / G) / (0.1631 * nu + 0.8766)).min()
    assert rayleigh == pytest.approx(t_r, rel=1e-6)        # printed with 7 digits
    assert rayleigh == pytest.approx(7.722e-7, rel=2e-3)   # the paper's R_min = 0.70 mm
    mass = dict(zip(data.ids.astype(int), 2650 * 4 / 3 * math.pi * r ** 3))
    bonded = {t for key in st for t in key}
    t_b = 2 * math.sqrt(min(mass[t] for t in bonded) / max(s[SLOT["KA"]] for s in st.values()))
    assert bond == pytest.approx(t_b, rel=1e-6)
    assert crit == min(rayleigh, bond)
    assert "above 10% of the critical step" not in text
