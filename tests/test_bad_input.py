# SPDX-License-Identifier: GPL-2.0-only
"""Bad input: every error class of the tbbm styles stops LAMMPS with a message
that names the command and the keyword (or the allowed range / the fix).

How these tests avoid passing vacuously:

* the scene is built *outside* ``pytest.raises``; only the one command that is
  expected to fail runs inside it, so a typo in the set-up cannot count as the
  expected error;
* the ``match`` regex is anchored at the start of LAMMPS's own error line
  (``ERROR: ...`` or ``ERROR on proc 0: ...``) and cannot run past it, so the
  echoed ``Last input line: ...`` (which repeats the command and keyword
  anyway) can never satisfy it;
* every scene has a control test: the same scene without the defect runs
  (``run 0`` or a few steps), so the error really comes from the defect.

A check that the C++ does not make belongs here as an ``xfail(strict=True)``
test that states the reason.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import scenes
import tbbm
from scenes import HEADER, PAPER_COEFFS, STEEL_WALL

TWO = [(0.0, 0.0, 0.0), (2e-3, 0.0, 0.0)]    # two touching spheres of R = 1 mm
DIAM = 2e-3


def msg(*parts: str) -> str:
    """Regex: a LAMMPS error line whose message holds ``parts`` in this order (literal text)."""
    return r"^ERROR(?: on proc \d+)?: " + ".*".join(re.escape(p) for p in parts)


def coeffs(drop: tuple[str, ...] = (), **override: str) -> str:
    """PAPER_COEFFS with keywords dropped or replaced (``lambda_`` for ``lambda``)."""
    toks = PAPER_COEFFS.split()
    kv = dict(zip(toks[::2], toks[1::2]))
    for k in drop:
        kv.pop(k)
    for k, v in override.items():
        kv[k.rstrip("_")] = v
    return " ".join(f"{k} {v}" for k, v in kv.items())


def two_spheres(L, options: str = "", pair_coeffs: str = PAPER_COEFFS, centres=TWO) -> None:
    scenes.two_spheres(L, centres, DIAM, options, pair_coeffs)


def n_bonds(L) -> int:
    """Bonds stored so far (0 before the pair style has created its storage)."""
    return len(scenes.bond_state(L))


def two_types(L) -> None:
    """Sphere 1 of type 1, sphere 2 of type 2, touching; pair_style tbbm, no coefficients yet."""
    scenes.box(L, ntypes=2)
    scenes.spheres(L, [TWO[0]], DIAM, atype=1)
    scenes.spheres(L, [TWO[1]], DIAM, atype=2)
    L.command("pair_style tbbm")


def test_scenes_run(lmp):
    """Control: the two-sphere scene with the paper's coefficients bonds and runs."""
    two_spheres(lmp)
    lmp.command("create_tbbm_bonds all")
    lmp.command("fix nve all nve/sphere")
    lmp.command("run 5")
    assert lmp.get_thermo("step") == 5
    assert list(scenes.bond_state(lmp)) == [(1, 2)]


# ---------------------------------------------------------------------------
# pair_coeff value ranges
# ---------------------------------------------------------------------------

BAD_PAIR_COEFF = [
    # (keyword, bad value, expected range text); E replaces G (a material takes one of them)
    ("E", "0", "E must be > 0"),
    ("E", "-62.4e9", "E must be > 0"),
    ("G", "0", "G must be > 0"),
    ("G", "-26e9", "G must be > 0"),
    ("bond_E", "0", "bond_E must be > 0"),
    ("bond_E", "-3e9", "bond_E must be > 0"),
    ("nu", "0.5", "nu must be in (-1, 0.5)"),
    ("nu", "-1", "nu must be in (-1, 0.5)"),
    ("nu", "0.7", "nu must be in (-1, 0.5)"),
    ("bond_nu", "0.5", "bond_nu must be in (-1, 0.5)"),
    ("bond_nu", "-1.5", "bond_nu must be in (-1, 0.5)"),
    ("e", "0", "e must be in (0, 1]"),
    ("e", "-0.6", "e must be in (0, 1]"),
    ("e", "1.01", "e must be in (0, 1]"),
    ("mu_s", "-0.1", "mu_s must be >= 0"),
    ("mu_r", "-0.045", "mu_r must be >= 0"),
    ("lambda", "0", "lambda must be > 0"),
    ("lambda", "-0.45", "lambda must be > 0"),
    ("lambda", "1.01", "lambda must be <= 1 (the bond radius lambda min(R_a, R_b) cannot exceed the smaller particle)"),
    ("lambda", "5", "lambda must be <= 1 (the bond radius lambda min(R_a, R_b) cannot exceed the smaller particle)"),
    ("cov", "-0.1", "cov must be >= 0"),
    ("cov", "1.5", "cov must be <= 1 (strengths are truncated to [0, 2 S] by redrawing; above 1 most draws are redrawn)"),
    ("cov_t", "20", "cov_t must be <= 1 (strengths are truncated to [0, 2 S] by redrawing; above 1 most draws are redrawn)"),
    ("cov_c", "-0.1", "cov_c must be >= 0"),
    ("cov_t", "-0.2", "cov_t must be >= 0"),
    ("cov_s", "-0.3", "cov_s must be >= 0"),
    ("sigma_c", "0", "sigma_c must be > 0"),
    ("sigma_t", "-23e6", "sigma_t must be > 0"),
    ("sigma_s", "0", "sigma_s must be > 0"),
]


@pytest.mark.parametrize("key,value,text", BAD_PAIR_COEFF, ids=[f"{k}={v}" for k, v, _ in BAD_PAIR_COEFF])
def test_pair_coeff_out_of_range(lmp, key, value, text):
    scenes.box(lmp)
    scenes.spheres(lmp, TWO, DIAM)
    lmp.command("pair_style tbbm")
    line = coeffs(drop=("G",), E=value) if key == "E" else coeffs(**{key: value})
    assert f"{key} {value}" in line
    with pytest.raises(Exception, match=msg("pair_coeff (tbbm): ", f"{text}, got {value}")):
        lmp.command(f"pair_coeff * * {line}")


GOOD_EDGES = [dict(e="1"), dict(mu_s="0", mu_r="0"), dict(cov="0"), dict(cov="1"), dict(lambda_="1"),
              dict(nu="-0.99", bond_nu="0.49"),
              dict(cov_c="0.1", cov_t="0.2", cov_s="0.3")]


@pytest.mark.parametrize("edge", GOOD_EDGES, ids=[",".join(e) for e in GOOD_EDGES])
def test_pair_coeff_edge_values_accepted(lmp, edge):
    """Control: values on the closed ends of the ranges are accepted and run."""
    two_spheres(lmp, pair_coeffs=coeffs(**edge))
    lmp.command("create_tbbm_bonds all")
    lmp.command("run 2")
    assert lmp.get_thermo("step") == 2


@pytest.mark.parametrize("key", ["E", "G"])
def test_pair_coeff_material_needs_nu(lmp, key):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg("pair_coeff (tbbm): a material needs nu together with E or G")):
        lmp.command(f"pair_coeff * * {key} 26e9")


def test_pair_coeff_nu_alone(lmp):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg("pair_coeff (tbbm): a material needs nu together with E or G")):
        lmp.command("pair_coeff * * nu 0.2")


def test_pair_coeff_E_and_G(lmp):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg("pair_coeff (tbbm): give either E or G for a material, not both")):
        lmp.command("pair_coeff * * E 62.4e9 G 26e9 nu 0.2")


def test_pair_coeff_material_on_mixed_pair(lmp):
    two_types(lmp)
    with pytest.raises(Exception, match=msg("pair_coeff (tbbm): material keywords E/G/nu", "not on 1 2")):
        lmp.command("pair_coeff 1 2 G 26e9 nu 0.2")


def test_pair_coeff_keyword_without_value(lmp):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg("pair_coeff (tbbm): every keyword needs a value")):
        lmp.command("pair_coeff * * G 26e9 nu")


# ---------------------------------------------------------------------------
# missing coefficients and materials (found at run 0, by init)
# ---------------------------------------------------------------------------

CONTACT_12 = "e 0.6 mu_s 0.1 mu_r 0.045"


def test_mixed_pair_coefficients_missing(lmp):
    two_types(lmp)
    lmp.command(f"pair_coeff 1 1 {PAPER_COEFFS}")
    lmp.command(f"pair_coeff 2 2 {PAPER_COEFFS}")
    with pytest.raises(Exception, match=msg("pair_style tbbm: pair_coeff 1 2 is missing contact coefficient(s): "
                                            "e mu_s mu_r")):
        lmp.command("run 0")


def test_mixed_pair_coefficients_partly_missing(lmp):
    two_types(lmp)
    lmp.command(f"pair_coeff 1 1 {PAPER_COEFFS}")
    lmp.command(f"pair_coeff 2 2 {PAPER_COEFFS}")
    lmp.command("pair_coeff 1 2 e 0.5")
    with pytest.raises(Exception, match=msg("pair_style tbbm: pair_coeff 1 2 is missing contact coefficient(s): mu_s mu_r")):
        lmp.command("run 0")


def head_on_restitution(L, v: float = 1.0) -> float:
    """Restitution of the contact of spheres 1 and 2 (unbonded, touching along x): they
    approach at 2 v, the contact lasts about 560 steps of 1e-8 s; separation speed over
    approach speed once they are apart.  Without the clamp it equals the pair's e to 1e-3
    (docs/model.md §6, D4), so it tells which e the pair has."""
    L.command(f"set atom 1 vx {v}")
    L.command(f"set atom 2 vx {-v}")
    L.command("fix nve all nve/sphere")
    L.command("timestep 1e-8")
    L.command("run 2000")
    x, vx = scenes.by_id(L, "x")[:, 0], scenes.by_id(L, "v")[:, 0]
    assert x[1] - x[0] > DIAM, "still in contact"
    return (vx[1] - vx[0]) / (2 * v)


# Hertz normal force of two touching glass spheres pushed delta = 10 um into each other
# (E = 2 G (1 + nu) = 62.4 GPa, E* = E / 2 (1 - nu^2), R* = R / 2): 30.6 N
OVERLAP = 10e-6
HERTZ_FORCE = 4 / 3 * (62.4e9 / (2 * (1 - 0.2 ** 2))) * math.sqrt(DIAM / 4) * OVERLAP ** 1.5


def test_mixed_pair_coefficients_accumulate(lmp):
    """Control: keywords accumulate over pair_coeff lines of the same pair.  Pair 1 2 gets
    e, mu_s and mu_r on three lines, each incomplete alone (a line that replaced the earlier
    ones would leave 'missing contact coefficient(s)'), and its contact has the first line's
    e = 0.5, not the 0.6 of the types' own lines."""
    two_types(lmp)
    lmp.command(f"pair_coeff 1 1 {PAPER_COEFFS}")
    lmp.command(f"pair_coeff 2 2 {PAPER_COEFFS}")
    lmp.command("pair_coeff 1 2 e 0.5")
    lmp.command("pair_coeff 1 2 mu_s 0.2")
    lmp.command("pair_coeff 1 2 mu_r 0.045")
    assert head_on_restitution(lmp) == pytest.approx(0.5, rel=1e-3)


def test_mixed_pair_coefficients_given(lmp):
    """Control: pair_coeff 2 1 (which LAMMPS swaps to 1 2) gives pair 1 2 its coefficients:
    the scene runs and the contact of spheres 1 and 2 has that line's e = 0.5, not the 0.6
    of pair_coeff 1 1 and 2 2."""
    two_types(lmp)
    lmp.command(f"pair_coeff 1 1 {PAPER_COEFFS}")
    lmp.command(f"pair_coeff 2 2 {PAPER_COEFFS}")
    lmp.command(f"pair_coeff 2 1 {CONTACT_12.replace('e 0.6', 'e 0.5')}")
    assert head_on_restitution(lmp) == pytest.approx(0.5, rel=1e-3)


def test_contacts_no_needs_no_contact_coefficients(lmp):
    """Control: with contacts no, a type pair needs no e/mu_s/mu_r: the run starts, and two
    spheres pushed 10 um into each other feel no force (contacts are off)."""
    two_types(lmp)
    lmp.command(f"set atom 2 x {DIAM - OVERLAP}")
    lmp.command("pair_style tbbm contacts no")
    lmp.command("pair_coeff 1 1 G 26e9 nu 0.2")
    lmp.command("pair_coeff 2 2 G 26e9 nu 0.2")
    lmp.command("run 0")
    assert np.all(scenes.by_id(lmp, "f") == 0.0)
    assert lmp.get_thermo("pe") == 0.0


@pytest.mark.parametrize("missing", ["bond_E", "bond_nu", "lambda", "sigma_c", "sigma_t", "sigma_s"])
def test_incomplete_bond_definition(lmp, missing):
    two_spheres(lmp, pair_coeffs=coeffs(drop=(missing,)))
    with pytest.raises(Exception, match=msg("pair_style tbbm: pair_coeff 1 1 has an incomplete bond definition",
                                            f"missing: {missing}")):
        lmp.command("run 0")


def test_no_bond_keywords_is_fine_without_bonds(lmp):
    """Control: a type pair with no bond keywords at all is a contact-only pair: the run
    starts (no 'incomplete bond definition'), and two spheres pushed 10 um into each other
    feel the Hertz force 4/3 E* sqrt(R*) delta^1.5 = 30.6 N, pushing them apart."""
    two_spheres(lmp, pair_coeffs="G 26e9 nu 0.2 " + CONTACT_12, centres=[TWO[0], (DIAM - OVERLAP, 0.0, 0.0)])
    lmp.command("run 0")
    f = scenes.by_id(lmp, "f")
    assert f[0] == pytest.approx([-HERTZ_FORCE, 0.0, 0.0], rel=1e-9, abs=1e-12)
    assert f[1] == pytest.approx([HERTZ_FORCE, 0.0, 0.0], rel=1e-9, abs=1e-12)


def test_material_missing_for_a_type(lmp):
    two_types(lmp)
    lmp.command(f"pair_coeff 1 1 {PAPER_COEFFS}")
    lmp.command(f"pair_coeff 2 2 {CONTACT_12}")    # no E/G and nu for type 2
    lmp.command(f"pair_coeff 1 2 {CONTACT_12}")
    with pytest.raises(Exception, match=msg("pair_style tbbm: no material for atom type 2: give E (or G) and nu "
                                            "on pair_coeff 2 2")):
        lmp.command("run 0")


# ---------------------------------------------------------------------------
# requirements on the atom style, communication and the run
# ---------------------------------------------------------------------------

def header_scene(L, header: str, region: str = "block -0.05 0.05 -0.05 0.05 -0.05 0.05") -> None:
    L.commands_string(header + f"\nregion box {region}\ncreate_box 1 box\n")
    scenes.spheres(L, TWO, DIAM)
    scenes.pair(L)


REQUIREMENTS = {
    "no_map": (HEADER.replace("atom_modify map array\n", ""),
               "pair_style tbbm requires an atom map: add 'atom_modify map array'"),
    "no_ghost_velocity": (HEADER.replace("comm_modify vel yes\n", ""),
                          "pair_style tbbm requires ghost velocities: add 'comm_modify vel yes'"),
    "newton_off": (HEADER.replace("newton on", "newton off"), "pair_style tbbm requires 'newton on'"),
}


@pytest.mark.parametrize("case", list(REQUIREMENTS))
def test_requirements(lmp, case):
    header, text = REQUIREMENTS[case]
    assert header != HEADER
    header_scene(lmp, header)
    with pytest.raises(Exception, match=msg(text)):
        lmp.command("run 0")


def test_requirements_control(lmp):
    """Control: the same scene with the full header runs: the pair style gets past the
    checks of its init to the time-step check of the run's setup, which finds the
    Rayleigh step of these 1 mm glass spheres, 1.103106e-6 s."""
    header_scene(lmp, HEADER)
    assert lmp.extract_pair("dt_rayleigh") == 0.0      # no run set up yet
    lmp.command("run 0")
    assert lmp.extract_pair("dt_rayleigh") == pytest.approx(1.103106e-6, rel=1e-6)


def atomic_scene(L) -> None:
    L.commands_string(HEADER.replace("atom_style sphere", "atom_style atomic") + """
region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
create_box 1 box
create_atoms 1 single 0 0 0 units box
create_atoms 1 single 0.002 0 0 units box
mass 1 1e-5
""")


def test_atom_style_without_radius_pair(lmp):
    atomic_scene(lmp)
    scenes.pair(lmp)
    with pytest.raises(Exception, match=msg("pair_style tbbm requires atom attributes radius, rmass, omega and "
                                            "torque (use atom_style sphere)")):
        lmp.command("run 0")


def test_atom_style_without_radius_wall(lmp):
    atomic_scene(lmp)
    with pytest.raises(Exception, match=msg("fix tbbm/wall requires atom attributes radius, rmass, omega and "
                                            "torque (atom_style sphere)")):
        lmp.command(f"fix w all tbbm/wall plane 0 0 -0.01 0 0 1 {STEEL_WALL}")


def test_triclinic(lmp):
    header_scene(lmp, HEADER, region="prism -0.05 0.05 -0.05 0.05 -0.05 0.05 0.01 0 0")
    with pytest.raises(Exception, match=msg("pair_style tbbm does not support triclinic boxes")):
        lmp.command("run 0")


def test_minimize(lmp):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg("pair_style tbbm cannot be used with minimize")):
        lmp.command("minimize 0 0 10 10")


def test_zero_radius(lmp):
    two_spheres(lmp)
    lmp.command("set atom 1 diameter 0")
    with pytest.raises(Exception, match=msg("pair_style tbbm: atom 1 has radius 0 and mass", "both must be > 0")):
        lmp.command("run 0")


def test_unbonded_atoms_at_same_position(lmp):
    two_spheres(lmp, centres=[TWO[0], TWO[0]])
    with pytest.raises(Exception, match=msg("pair_style tbbm: atoms 1 and 2 are at the same position")):
        lmp.command("run 0")


def shell(n: int, big: float = 3e-3, small: float = 0.5e-3, gap: float = -0.02e-3):
    """A sphere of diameter `big` at the origin and n spheres of diameter `small` on a
    Fibonacci shell around it, each `gap` from touching it (negative: overlapping)."""
    dist = 0.5 * (big + small) + gap
    pts = []
    for k in range(n):
        z = 1 - 2 * (k + 0.5) / n
        phi = k * math.pi * (3 - math.sqrt(5))
        rho = math.sqrt(1 - z * z)
        pts.append((dist * rho * math.cos(phi), dist * rho * math.sin(phi), dist * z))
    return pts


def test_many_contacts_and_bonds_on_one_atom(lmp):
    """Storage grows with the atom: a large sphere (ID 1, the keeper) touches 40 small ones
    (the old fixed slots held 16 contacts and 16 bonds and stopped beyond): 40 contacts with
    their tangential springs, then 40 bonds."""
    scenes.box(lmp)
    scenes.spheres(lmp, [(0.0, 0.0, 0.0)], 3e-3)
    scenes.spheres(lmp, shell(40), 0.5e-3)
    scenes.pair(lmp)
    lmp.command("group big id 1")
    lmp.command("velocity big set 0 0 0.01")    # sliding past the equator's contacts: springs not zero
    lmp.command("fix integ all nve/sphere")
    lmp.command("timestep 1e-9")
    lmp.command("run 5")
    bonds, contacts = scenes.stored_state(lmp)
    assert bonds == {}
    assert sorted(contacts) == [(1, j) for j in range(2, 42)]
    assert max(np.linalg.norm(xi) for xi in contacts.values()) > 1e-12
    lmp.command("create_tbbm_bonds all multiplier 1.05")
    bonds, contacts = scenes.stored_state(lmp)
    assert sorted(bonds) == [(1, j) for j in range(2, 42)]
    lmp.command("run 5")
    bonds, contacts = scenes.stored_state(lmp)
    assert len(bonds) == 40 and contacts == {}


@pytest.mark.parametrize("key", ["max_bonds", "max_contacts"])
def test_slot_keywords_are_gone(lmp, key):
    scenes.box(lmp)
    with pytest.raises(Exception, match=msg(f"pair_style tbbm: keyword {key} is gone: each atom now stores as "
                                            "many bonds and contacts as it has (remove the keyword)")):
        lmp.command(f"pair_style tbbm {key} 16")


def test_store_id_taken(lmp):
    """A user fix with the store's ID is refused by name, not silently used."""
    two_spheres(lmp)
    lmp.command("fix tbbm_store all property/atom i_foo")
    with pytest.raises(Exception, match=msg("pair_style tbbm: fix tbbm_store is a fix property/atom, not the bond "
                                            "store fix tbbm/store; use another ID for that fix")):
        lmp.command("run 0")


def test_store_id_control(lmp):
    """Control: a user fix property/atom under another ID lives beside the pair style's own
    store: both fixes exist after the run, the user's per-atom vector keeps its values, and
    the store holds the bond made afterwards."""
    two_spheres(lmp)
    lmp.command("fix foo all property/atom i_foo")
    lmp.command("set atom 1 i_foo 7")
    lmp.command("run 0")
    assert {"foo", "tbbm_store"} <= set(lmp.available_ids("fix"))
    assert list(scenes.by_id(lmp, "i_foo")) == [7, 0]
    lmp.command("create_tbbm_bonds all")
    assert list(scenes.bond_state(lmp)) == [(1, 2)]


# ---------------------------------------------------------------------------
# create_tbbm_bonds
# ---------------------------------------------------------------------------

def test_zero_length_bond_single(lmp):
    two_spheres(lmp, centres=[TWO[0], TWO[0]])
    with pytest.raises(Exception, match=msg("create_tbbm_bonds: atoms 1 and 2 are at the same position "
                                            "(zero-length bond)")):
        lmp.command("create_tbbm_bonds single 1 2")


def test_zero_length_bond_group(lmp):
    two_spheres(lmp, centres=[TWO[0], TWO[0]])
    with pytest.raises(Exception, match=msg("create_tbbm_bonds: atoms 1 and 2 are at the same position")):
        lmp.command("create_tbbm_bonds all")


def test_single_bond_control(lmp):
    two_spheres(lmp)
    lmp.command("create_tbbm_bonds single 2 1")
    assert list(scenes.bond_state(lmp)) == [(1, 2)]


def test_create_bonds_without_pair_style(lmp):
    scenes.box(lmp)
    scenes.spheres(lmp, TWO, DIAM)
    with pytest.raises(Exception, match=msg("create_tbbm_bonds requires pair_style tbbm")):
        lmp.command("create_tbbm_bonds all")


def test_create_bonds_with_other_pair_style(lmp):
    scenes.box(lmp)
    scenes.spheres(lmp, TWO, DIAM)
    lmp.command("pair_style zero 0.01")
    lmp.command("pair_coeff * *")
    with pytest.raises(Exception, match=msg("create_tbbm_bonds requires pair_style tbbm")):
        lmp.command("create_tbbm_bonds all")


def test_bond_coefficients_missing_at_creation(lmp):
    two_spheres(lmp, pair_coeffs="G 26e9 nu 0.2 " + CONTACT_12)
    lmp.command("run 0")    # a valid contact-only scene
    with pytest.raises(Exception, match=msg("create_tbbm_bonds: no bond coefficients for atom types 1 1 (give "
                                            "bond_E, bond_nu, lambda, sigma_c, sigma_t, sigma_s in pair_coeff)")):
        lmp.command("create_tbbm_bonds all")


def test_bond_coefficients_missing_for_mixed_pair(lmp):
    two_types(lmp)
    lmp.command(f"pair_coeff 1 1 {PAPER_COEFFS}")
    lmp.command(f"pair_coeff 2 2 {PAPER_COEFFS}")
    lmp.command(f"pair_coeff 1 2 {CONTACT_12}")
    with pytest.raises(Exception, match=msg("create_tbbm_bonds: no bond coefficients for atom types 1 2")):
        lmp.command("create_tbbm_bonds all")


BAD_CREATE = [
    ("all foo 1", "create_tbbm_bonds: unknown keyword foo (allowed: multiplier, radius, seed, strengths)"),
    ("all bond_radius 1e-3", "create_tbbm_bonds: unknown keyword bond_radius (allowed: multiplier, radius, seed, "
                             "strengths)"),
    ("single 1 2 foo 1", "create_tbbm_bonds: unknown keyword foo (allowed: multiplier, radius, seed, strengths, "
                         "bond_radius)"),
    ("all multiplier 0.9", "create_tbbm_bonds: keyword multiplier must be in [1, 3], got 0.9"),
    ("all multiplier 3.5", "create_tbbm_bonds: keyword multiplier must be in [1, 3], got 3.5"),
    ("all radius foo", "create_tbbm_bonds: keyword radius must be physical or contact, got foo"),
    ("all seed 0", "create_tbbm_bonds: keyword seed must be a positive integer, got 0"),
    ("all strengths foo", "create_tbbm_bonds: keyword strengths must be independent or shared, got foo"),
    ("single 1 2 bond_radius 0", "create_tbbm_bonds: keyword bond_radius must be > 0, got 0"),
    ("all seed", "create_tbbm_bonds: keyword seed needs a value"),
    ("nogroup", "create_tbbm_bonds: group nogroup does not exist"),
    ("single 1", "create_tbbm_bonds single: expected two atom IDs"),
    ("single 1 1", "create_tbbm_bonds single: atom IDs must be two different positive IDs, got 1 1"),
]


@pytest.mark.parametrize("args,text", BAD_CREATE, ids=[a for a, _ in BAD_CREATE])
def test_create_bonds_bad_arguments(lmp, args, text):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg(text)):
        lmp.command(f"create_tbbm_bonds {args}")
    assert n_bonds(lmp) == 0


_MISSING_ID_SCRIPT = textwrap.dedent("""
    import tbbm
    L = tbbm.new_lammps()
    L.commands_string('''{header}
    region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
    create_box 1 box
    create_atoms 1 single 0 0 0 units box
    create_atoms 1 single 0.002 0 0 units box
    set atom * diameter 0.002 density 2650
    pair_style tbbm
    pair_coeff * * {coeffs}
    ''')
    try:
        L.command('create_tbbm_bonds single 1 7')
        print('NO ERROR')
    except Exception as e:
        print(str(e).splitlines()[0])
""")


def test_create_bonds_single_missing_atom():
    # in a subprocess: the unchecked map lookup can crash the interpreter
    script = _MISSING_ID_SCRIPT.format(header=HEADER, coeffs=PAPER_COEFFS)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, f"crashed (rc {out.returncode}): {out.stdout} {out.stderr[-500:]}"
    assert re.search(msg("create_tbbm_bonds single: atom ID 7 does not exist"), out.stdout), out.stdout


# ---------------------------------------------------------------------------
# bond partner missing
# ---------------------------------------------------------------------------

def bonded_then_delete(L, centres) -> None:
    """Bond 1-2 (and nothing else), then delete atom 2 keeping the other IDs."""
    two_spheres(L, centres=centres)
    L.command("create_tbbm_bonds single 1 2")
    assert list(scenes.bond_state(L)) == [(1, 2)]
    L.command("run 0")    # fine while the partner exists
    L.command("group partner id 2")
    L.command("delete_atoms group partner compress no")
    assert L.get_natoms() == len(centres) - 1


@pytest.mark.parametrize("centres", [[TWO[0], TWO[1], (0.02, 0, 0)], TWO], ids=["middle id", "highest id"])
def test_bond_partner_deleted(lmp, centres):
    """A deleted partner (compress no) does not stop the run: its bond is removed at the next
    run (a third sphere keeps the highest ID in the first case, so the map is rebuilt over
    ID 2)."""
    bonded_then_delete(lmp, centres)
    lmp.command("run 0")
    assert scenes.bond_state(lmp) == {}


# ---------------------------------------------------------------------------
# time step check
# ---------------------------------------------------------------------------

def test_timestep_above_critical(lmp):
    two_spheres(lmp)
    lmp.command("create_tbbm_bonds all")
    lmp.command("run 0")    # default 1e-8 s is fine
    lmp.command("timestep 1e-5")
    # Rayleigh step of R = 1 mm glass: pi R sqrt(rho/G) / (0.1631 nu + 0.8766) = 1.103106e-6 s
    with pytest.raises(Exception, match=msg("pair_style tbbm: timestep 1e-05 s exceeds the critical step "
                                            "1.103106e-06 s (use a timestep <= 1.103106e-07 s, 10% of critical, "
                                            "or pair_style tbbm dt_check warn)")):
        lmp.command("run 0")


def test_timestep_above_bond_critical(lmp):
    """contacts no: the bond step governs, 2 sqrt(m_min / K_b,max) = 6.821253e-6 s."""
    two_spheres(lmp, "contacts no")
    lmp.command("create_tbbm_bonds all")
    lmp.command("timestep 1e-5")
    with pytest.raises(Exception, match=msg("pair_style tbbm: timestep 1e-05 s exceeds the critical step "
                                            "6.821253e-06 s")):
        lmp.command("run 0")


def test_timestep_above_stability_limit(lmp):
    """contacts no, between the two limits: the pair's axial mode sqrt(2 k_a / m) puts the
    stability limit at 2/omega_max = 4.823354e-6 s, below the critical step 6.821253e-6 s."""
    two_spheres(lmp, "contacts no")
    lmp.command("create_tbbm_bonds all")
    lmp.command("timestep 4.8e-6")
    lmp.command("run 0")    # control: below the stability limit (only the 10% warning)
    lmp.command("timestep 5e-6")
    with pytest.raises(Exception, match=msg("pair_style tbbm: timestep 5e-06 s is above the stability limit "
                                            "4.823354e-06 s of the bonded system (2/omega_max, omega_max = "
                                            "414649.2 rad/s from the stiffness of the bonds and contacts): the "
                                            "run would diverge; use a timestep below 4.823354e-06 s, or "
                                            "pair_style tbbm dt_check warn")):
        lmp.command("run 0")


@pytest.mark.parametrize("dt,warning", [
    ("1e-5", "WARNING: pair_style tbbm: timestep 1e-05 s exceeds the critical step 1.103106e-06 s"),
    ("5e-7", "WARNING: pair_style tbbm: timestep 5e-07 s is above 10% of the critical step 1.103106e-06 s"),
])
def test_timestep_warn_runs(tmp_path, dt, warning):
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        two_spheres(L, "dt_check warn")
        L.command("create_tbbm_bonds all")
        L.command("fix nve all nve/sphere")
        L.command(f"timestep {dt}")
        L.command("run 3")
        assert L.get_thermo("step") == 3
    finally:
        L.close()
    text = log.read_text()
    assert warning in text
    assert "pair tbbm time step check: Rayleigh 1.103106e-06 s, bond 6.821253e-06 s" in text


def test_timestep_check_no(tmp_path):
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        two_spheres(L, "dt_check no")
        L.command("timestep 1e-5")
        L.command("run 1")
    finally:
        L.close()
    assert "WARNING: pair_style tbbm" not in log.read_text()


# ---------------------------------------------------------------------------
# pair_style keywords
# ---------------------------------------------------------------------------

BAD_PAIR_STYLE = [
    ("foo 1", "pair_style tbbm: unknown keyword foo (allowed: law, beam, bending, twisting, rolling, contacts, clamp, "
              "handover, shear_factor, dt_check, guard_every)"),
    ("handover sideways", "pair_style tbbm: keyword handover must be paper, parallel or continuous, got sideways"),
    ("shear_factor 0", "pair_style tbbm: keyword shear_factor must be > 0, got 0"),
    ("shear_factor -1.3", "pair_style tbbm: keyword shear_factor must be > 0, got -1.3"),
    ("beam foo", "pair_style tbbm: keyword beam must be timoshenko or euler, got foo"),
    ("dt_check foo", "pair_style tbbm: keyword dt_check must be error, warn, stability or no, got foo"),
    ("guard_every -1", "pair_style tbbm: keyword guard_every must be an integer >= 0 (steps between the stability "
                       "guard's checks besides those at neighbor builds; 0: at neighbor builds only), got -1"),
    ("guard_every 2.5", "pair_style tbbm: keyword guard_every must be an integer >= 0"),
    ("guard_every", "pair_style tbbm: keyword guard_every needs a value"),
    ("beam", "pair_style tbbm: keyword beam needs a value"),
]


@pytest.mark.parametrize("args,text", BAD_PAIR_STYLE, ids=[a for a, _ in BAD_PAIR_STYLE])
def test_pair_style_bad_keywords(lmp, args, text):
    scenes.box(lmp)
    with pytest.raises(Exception, match=msg(text)):
        lmp.command(f"pair_style tbbm {args}")


def test_pair_style_good_keywords(tmp_path):
    """Control: every keyword at a valid value is accepted, and those that differ from the
    defaults act: `beam euler` makes the bond's stiffness Euler-Bernoulli (k4 = 4 EI/L0,
    k2 = 2 EI/L0; Timoshenko's are 24 % and 48 % lower here), `shear_factor 1` makes the
    shear stress Q/A (4/3 Q/A by default), `dt_check warn` lets a time step above the
    critical step run with a warning instead of stopping."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        two_spheres(L, "beam euler bending yes twisting yes rolling no contacts yes clamp no shear_factor 1 "
                       "dt_check warn guard_every 5")
        L.command("create_tbbm_bonds all")
        state = scenes.bond_state(L)[(1, 2)]
        k = scenes.beam_constants(3e9, 0.4, 0.45e-3, DIAM, timoshenko=False)
        assert state[scenes.SLOT["K4"]] == pytest.approx(k["k4"], rel=1e-12)
        assert state[scenes.SLOT["K2"]] == pytest.approx(k["k2"], rel=1e-12)
        L.command("set atom 2 omega 0 0 10")    # bends the bond about z: shear, no twist
        L.command("fix nve all nve/sphere")
        L.command("timestep 1e-5")
        L.command("run 1")
        assert L.get_thermo("step") == 1
        row = scenes.bond_rows(L)[(1, 2)]
    finally:
        L.close()
    assert row[scenes.ROW["SHEAR"]] > 0 and row[scenes.ROW["TWIST"]] == 0.0
    assert row[scenes.ROW["SIG_S"]] == pytest.approx(row[scenes.ROW["SHEAR"]] / k["A"], rel=1e-12)
    assert "WARNING: pair_style tbbm: timestep 1e-05 s exceeds the critical step 1.103106e-06 s" in log.read_text()


@pytest.mark.parametrize("key", ["bending", "twisting", "rolling", "contacts", "clamp"])
def test_pair_style_bad_logical_names_keyword(lmp, key):
    scenes.box(lmp)
    with pytest.raises(Exception, match=msg("pair_style tbbm", f"keyword {key} must be yes or no", "foo")):
        lmp.command(f"pair_style tbbm {key} foo")


# ---------------------------------------------------------------------------
# pair_coeff keywords
# ---------------------------------------------------------------------------

def test_pair_coeff_unknown_keyword(lmp):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg("pair_coeff (tbbm): unknown keyword foo (allowed: E, G, nu, e, mu_s, "
                                            "mu_r, bond_E, bond_nu, lambda, sigma_c, sigma_t, sigma_s, cov, "
                                            "cov_c, cov_t, cov_s)")):
        lmp.command(f"pair_coeff * * {PAPER_COEFFS} foo 1")


# ---------------------------------------------------------------------------
# fix tbbm/wall
# ---------------------------------------------------------------------------

WALL = "fix w all tbbm/wall plane 0 0 -0.00099 0 0 1"    # 10 um overlap with both spheres


def wall_keys(drop: tuple[str, ...] = (), **override: str) -> str:
    toks = STEEL_WALL.split()
    kv = dict(zip(toks[::2], toks[1::2]))
    for k in drop:
        kv.pop(k)
    kv.update(override)
    return " ".join(f"{k} {v}" for k, v in kv.items())


def test_wall_control(lmp):
    """Control: the wall touches both spheres and runs."""
    two_spheres(lmp)
    lmp.command(f"{WALL} {STEEL_WALL} velocity 0 0 0.1")
    lmp.command("fix nve all nve/sphere")
    lmp.command("run 2")
    assert lmp.get_thermo("step") == 2
    assert lmp.extract_fix("w", 0, 1, 4) == 2.0    # two contacts


BAD_WALL = [
    (wall_keys(nu="0.5"), "fix tbbm/wall: nu must be in (-1, 0.5), got 0.5"),
    (wall_keys(nu="-1"), "fix tbbm/wall: nu must be in (-1, 0.5), got -1"),
    (wall_keys(e="0"), "fix tbbm/wall: e must be in (0, 1], got 0"),
    (wall_keys(e="1.5"), "fix tbbm/wall: e must be in (0, 1], got 1.5"),
    (wall_keys(mu_s="-0.5"), "fix tbbm/wall: mu_s must be >= 0, got -0.5"),
    (wall_keys(mu_r="-0.045"), "fix tbbm/wall: mu_r must be >= 0, got -0.045"),
    (wall_keys(G="0"), "fix tbbm/wall: G must be > 0, got 0"),
    ("E -210e9 " + wall_keys(drop=("G",)), "fix tbbm/wall: E must be > 0, got -210e9"),
    ("E 210e9 " + STEEL_WALL, "fix tbbm/wall: give exactly one of E or G for the wall material"),
    (wall_keys(drop=("G",)), "fix tbbm/wall: give exactly one of E or G for the wall material"),
    (wall_keys(drop=("nu",)), "fix tbbm/wall: keywords nu, e, mu_s and mu_r are all required"),
    (wall_keys(drop=("e",)), "fix tbbm/wall: keywords nu, e, mu_s and mu_r are all required"),
    (wall_keys(drop=("mu_s",)), "fix tbbm/wall: keywords nu, e, mu_s and mu_r are all required"),
    (wall_keys(drop=("mu_r",)), "fix tbbm/wall: keywords nu, e, mu_s and mu_r are all required"),
    (STEEL_WALL + " foo 1", "fix tbbm/wall: unknown keyword foo (allowed: E, G, nu, e, mu_s, mu_r, velocity)"),
    (STEEL_WALL + " velocity 0 1", "fix tbbm/wall: keyword velocity needs three values"),
    (STEEL_WALL + " e", "fix tbbm/wall: keyword e needs a value"),
]


@pytest.mark.parametrize("keys,text", BAD_WALL, ids=[t.split(": ")[1][:40] + f"[{i}]" for i, (_, t) in
                                                     enumerate(BAD_WALL)])
def test_wall_bad_keywords(lmp, keys, text):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg(text)):
        lmp.command(f"{WALL} {keys}")


@pytest.mark.parametrize("geometry,text", [
    ("plane 0 0 0 0 0 0", "fix tbbm/wall: the plane normal must be non-zero"),
    ("plane 0 0 0 0 0", "fix tbbm/wall: expected 'plane px py pz nx ny nz' followed by keywords"),
    ("zplane 0 0 0 0 0 1", "fix tbbm/wall: expected 'plane px py pz nx ny nz' followed by keywords"),
])
def test_wall_bad_geometry(lmp, geometry, text):
    two_spheres(lmp)
    keys = "" if geometry == "plane 0 0 0 0 0" else f" {STEEL_WALL}"    # too short only without keywords
    with pytest.raises(Exception, match=msg(text)):
        lmp.command(f"fix w all tbbm/wall {geometry}{keys}")


def test_wall_without_pair_style(lmp):
    scenes.box(lmp)
    scenes.spheres(lmp, TWO, DIAM)
    lmp.command(f"{WALL} {STEEL_WALL}")
    with pytest.raises(Exception, match=msg("fix tbbm/wall requires pair_style tbbm")):
        lmp.command("run 0")


def test_wall_unknown_keyword_non_numeric(lmp):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg("fix tbbm/wall: unknown keyword bogus")):
        lmp.command(f"{WALL} {STEEL_WALL} bogus yes")


# ---------------------------------------------------------------------------
# fix tbbm/addtorque and the computes
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("cmd,text", [
    ("fix t all tbbm/addtorque 0 0", "fix tbbm/addtorque: expected three torque components tx ty tz"),
    ("compute c all tbbm/atom 1", "compute tbbm/atom takes no arguments after the group"),
    ("compute c all tbbm/bond/local 1", "compute tbbm/bond/local takes no arguments after the group"),
    ("compute c all tbbm/breaks 1", "compute tbbm/breaks takes no arguments after the group"),
    ("compute c all tbbm/bonds foo 1", "compute tbbm/bonds: unknown keyword foo (allowed: near)"),
    ("compute c all tbbm/bonds near 0", "compute tbbm/bonds: keyword near must be in (0, 1], got 0"),
    ("compute c all tbbm/bonds near 1.5", "compute tbbm/bonds: keyword near must be in (0, 1], got 1.5"),
])
def test_fix_compute_bad_arguments(lmp, cmd, text):
    two_spheres(lmp)
    with pytest.raises(Exception, match=msg(text)):
        lmp.command(cmd)


@pytest.mark.parametrize("style", ["tbbm/atom", "tbbm/bonds", "tbbm/bond/local", "tbbm/breaks"])
def test_compute_without_pair_style(lmp, style):
    scenes.box(lmp)
    scenes.spheres(lmp, TWO, DIAM)
    lmp.command("pair_style zero 0.01")
    lmp.command("pair_coeff * *")
    lmp.command(f"compute c all {style}")
    with pytest.raises(Exception, match=msg(f"compute {style} requires pair_style tbbm")):
        lmp.command("run 0")


def test_pair_style_before_the_box(lmp):
    """pair_style may come before the box (as in `L.command('pair_style tbbm')`); its per-type
    arrays are sized when the box exists, so two types given later are stored and used."""
    lmp.command("pair_style tbbm")
    lmp.commands_string(scenes.HEADER + """
region b block -0.01 0.01 -0.01 0.01 -0.01 0.01
create_box 2 b
create_atoms 1 single 0 0 0
create_atoms 2 single 0.0014 0 0
set type * diameter 0.0015 density 2650
pair_coeff 1 1 G 26e9 nu 0.2 e 0.6 mu_s 0.1 mu_r 0.045
pair_coeff 2 2 G 81e9 nu 0.3 e 0.9 mu_s 0.5 mu_r 0.045
""")
    with pytest.raises(Exception, match=msg("pair_style tbbm: pair_coeff 1 2 is missing contact coefficient(s): e mu_s mu_r")):
        lmp.command("run 0")
    lmp.command("pair_coeff 1 2 e 0.7 mu_s 0.3 mu_r 0.045")
    lmp.command("run 0")
    f = scenes.by_id(lmp, "f")
    assert f[0, 0] < 0 < f[1, 0]    # the overlapping pair repels


# fix tbbm/wall placed inside the particles
@pytest.mark.parametrize("z_wall,warned", [(-0.7e-3, True), (-1.0e-3, False), (-0.995e-3, False)])
def test_wall_inside_particles_warns(tmp_path, z_wall, warned):
    """A wall 0.7 mm below the centres of two spheres of R = 1 mm (overlap 0.3 mm) warns once, at
    the first run, with the count and the largest overlap; a wall 0.5 % into them (below the 1 %
    threshold) or below them does not."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        two_spheres(L)
        L.command(f"fix w all tbbm/wall plane 0 0 {z_wall} 0 0 1 {STEEL_WALL}")
        L.command("run 0")
        L.command("run 0")
    finally:
        L.close()
    text = log.read_text()
    expected = "fix tbbm/wall: 2 particles start inside the wall by more than 1% of their radius (largest overlap 0.0003 m, up to 30% of a radius)"
    if warned:
        assert text.count("fix tbbm/wall: 2 particles start inside the wall") == 1, "warned once, at the first run"
        assert expected in text
    else:
        assert "start inside the wall" not in text


def test_wall_far_inside_particles_stops(lmp):
    """Centres past the wall (overlap 120 % of the radius): Hertz means nothing there; the
    first force call stops with the message that names the placement."""
    two_spheres(lmp)
    lmp.command(f"fix w all tbbm/wall plane 0 0 0.2e-3 0 0 1 {STEEL_WALL}")
    with pytest.raises(Exception, match=r"fix tbbm/wall: atom \d+ is 1\.2 of its radius inside the wall .*placed "
                                        r"inside the wall"):
        lmp.command("run 0")


def test_restart_of_the_slot_layout_is_refused(tmp_path):
    """A restart file of tbbm 0.2 (fixed slots in fix property/atom, magic 0x7bb20002) cannot
    be read as the variable store: refused, saying how to carry the state over.  The file is
    made by this version and its magic patched (the layouts differ only after it)."""
    A = tbbm.new_lammps()
    two_spheres(A)
    A.command("create_tbbm_bonds all")
    path = tmp_path / "r.restart"
    A.command(f"write_restart {path}")
    A.close()
    raw = bytearray(path.read_bytes())
    new, old = (0x7bb20005).to_bytes(4, "little"), (0x7bb20002).to_bytes(4, "little")
    assert raw.count(new) == 1
    path.write_bytes(bytes(raw.replace(new, old)))
    B = tbbm.new_lammps()
    try:
        with pytest.raises(Exception, match=msg("pair_style tbbm: this restart file was written by tbbm 0.2",
                                                "Carry the state over with write_tbbm_bonds")):
            B.command(f"read_restart {path}")
    finally:
        B.close()


@pytest.mark.parametrize("options", ["", "rolling no"])
def test_bond_survives_restart(tmp_path, options):
    """Control of the above: this version's restart file brings the bond back, stress free."""
    A = tbbm.new_lammps()
    two_spheres(A)
    A.command("create_tbbm_bonds all")
    A.command(f"write_restart {tmp_path / 'r.restart'}")
    A.close()
    B = tbbm.new_lammps()
    try:
        B.command(f"read_restart {tmp_path / 'r.restart'}")
        B.command(f"pair_style tbbm {options}")
        B.command("run 0")
        assert list(scenes.bond_state(B)) == [(1, 2)]
        assert abs(B.get_thermo("pe")) < 1e-12
    finally:
        B.close()


def test_guard_settings_survive_restart_and_old_files_are_read(tmp_path):
    """dt_check and guard_every are in the restart file (magic 0x7bb20005); files of the layouts
    before the bond law (0x7bb20004: read as beam) and before guard_every (0x7bb20003, no
    guard_every after dt_check: guard_every 0) are still read: the files are made by this
    version, their magic patched and the newer values cut out."""
    A = tbbm.new_lammps()
    two_spheres(A, "dt_check stability guard_every 7")
    A.command("create_tbbm_bonds all")
    path = tmp_path / "r.restart"
    A.command(f"write_restart {path}")
    A.close()

    def guard_line(restart):
        log = tmp_path / "log.lammps"
        B = tbbm.new_lammps(["-log", str(log)])
        try:
            B.command(f"read_restart {restart}")
            B.commands_string("fix integ all nve/sphere\ntimestep 1e-9\nrun 14\n")
            assert list(scenes.bond_state(B)) == [(1, 2)]
        finally:
            B.close()
        (line,) = [ln for ln in log.read_text().splitlines() if ln.startswith("pair tbbm stability guard:")]
        return line

    assert "; checked at the setup and 0 neighbor builds and 2 more steps (guard_every 7): " in guard_line(path)
    raw = bytearray(path.read_bytes())
    new = (0x7bb20005).to_bytes(4, "little")
    assert raw.count(new) == 1
    at = raw.index(new)
    # magic, 7 switches (the last: handover), dt_check (3: stability), guard_every (7), the shear
    # factor (8 bytes), then the bond law (0: beam); a file of 0x7bb20004 has no law, one of
    # 0x7bb20003 neither handover nor guard_every
    assert raw[at + 32:at + 40] == (3).to_bytes(4, "little") + (7).to_bytes(4, "little")
    assert raw[at + 48:at + 52] == (0).to_bytes(4, "little")
    before_law = raw[:at] + (0x7bb20004).to_bytes(4, "little") + raw[at + 4:at + 48] + raw[at + 52:]
    (tmp_path / "before_law.restart").write_bytes(bytes(before_law))
    assert "(guard_every 7): " in guard_line(tmp_path / "before_law.restart")
    old = (raw[:at] + (0x7bb20003).to_bytes(4, "little") + raw[at + 4:at + 28] + raw[at + 32:at + 36]
           + raw[at + 40:at + 48] + raw[at + 52:])
    (tmp_path / "old.restart").write_bytes(bytes(old))
    assert "; checked at the setup and 0 neighbor builds: " in guard_line(tmp_path / "old.restart")


@pytest.mark.parametrize("integrator,warned", [("nve", True), ("nvt temp 300 300 1e-6", True),
                                               ("nve/sphere", False), ("nvt/sphere temp 300 300 1e-6", False)])
def test_translation_only_integrator_warns(tmp_path, integrator, warned):
    """fix nve (no rotational integration) with bonds warns, naming the fix (the bonds would
    carry 3x the bending moments and gain 24 % energy in 3000 steps); sphere integrators do not."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        two_spheres(L)
        L.command("create_tbbm_bonds all")
        L.command(f"fix integ all {integrator}")
        L.command("timestep 1e-8")
        L.command("run 1")
    finally:
        L.close()
    text = log.read_text()
    assert ("integrates positions but not angular velocities" in text) == warned
    if warned:
        assert f"pair_style tbbm: fix integ ({integrator.split()[0]}) integrates positions" in text


# atom IDs: bonds name their partners by ID
def chain_plus_one(L):
    """Chain 1-2-3-4 (touching, bonded) plus an unbonded sphere 5 far away."""
    scenes.box(L)
    scenes.spheres(L, [(2e-3 * i, 0, 0) for i in range(4)] + [(0, 0.02, 0)], DIAM)
    scenes.pair(L)
    L.command("create_tbbm_bonds all")
    L.command("run 0")
    assert sorted(scenes.bond_state(L)) == [(1, 2), (2, 3), (3, 4)]


@pytest.mark.parametrize("change", ["delete_atoms group gone", "reset_atoms id"])
def test_renumbered_atoms_stop_with_an_error(lmp, change):
    """delete_atoms (compress yes) or reset_atoms id stops the next run with an error: the
    bonds name their partners by ID and would be rewired to whichever atom has the old ID
    afterwards (a bond 2-'3' of 4.47 mm, 2359 N, broken at step 1)."""
    chain_plus_one(lmp)
    lmp.command("group gone id 3")
    if change == "reset_atoms id":
        lmp.command("delete_atoms group gone compress no")
        lmp.command("run 0")
    lmp.command(change)
    with pytest.raises(Exception, match=msg("pair_style tbbm: atom IDs changed since the bonds were made",
                                            "delete_atoms ... compress no")):
        lmp.command("run 0")


def test_deleted_partners_remove_their_bonds(tmp_path):
    """delete_atoms ... compress no: the bonds and contacts of the deleted atom go away (and are
    counted) and the run goes on; the rest is untouched and unloaded."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        chain_plus_one(L)
        L.command("group gone id 3")
        L.command("delete_atoms group gone compress no")
        L.command("fix integ all nve/sphere")
        L.command("timestep 1e-8")
        L.command("run 10")
        assert sorted(scenes.bond_state(L)) == [(1, 2)]
        assert np.abs(scenes.by_id(L, "f")).max() < 1e-9
    finally:
        L.close()
    # 2-3 is kept by atom 2 and removed; 3-4 was kept by atom 3 and went with it
    assert log.read_text().count("pair tbbm: removed 1 intact bonds, 0 broken bonds and 0 contacts whose "
                                 "partner atom was deleted") == 1


# ------------------------------------------------------------------ inputs that would run with wrong physics

def test_bond_wider_than_its_particles_is_refused(lmp):
    """lambda 1 with contact radii (multiplier 3) would make R_B = 3 mm for 1 mm spheres, around
    the lambda <= 1 rule: refused; a given bond_radius above the smaller radius likewise."""
    scenes.box(lmp)
    scenes.spheres(lmp, [(0, 0, 0), (0.002, 0, 0)], 0.002)
    scenes.pair(lmp, "", scenes.PAPER_COEFFS.replace("lambda 0.45", "lambda 1"))
    with pytest.raises(Exception, match=msg("create_tbbm_bonds: the bond of atoms 1 and 2 would have radius 0.003 m, "
                                            "more than the smaller particle's radius 0.001 m (lambda 1 x contact "
                                            "multiplier 3)")):
        lmp.command("create_tbbm_bonds all radius contact multiplier 3")
    with pytest.raises(Exception, match=r"would have radius 0\.0012 m, more than .* \(bond_radius\)"):
        lmp.command("create_tbbm_bonds single 1 2 bond_radius 0.0012")
    lmp.command("create_tbbm_bonds all radius contact multiplier 1")    # 1 mm: as wide as the particles


def test_unfix_of_the_store_is_refused_at_the_next_run(lmp):
    """unfix tbbm_store between runs is refused at the next run, with the number of records it
    took (going on would silently start from no bonds at all, 'created 0')."""
    scenes.box(lmp)
    scenes.spheres(lmp, [(0, 0, 0), (0.002, 0, 0)], 0.002)
    scenes.pair(lmp)
    lmp.commands_string("create_tbbm_bonds all\nfix integ all nve/sphere\ntimestep 1e-8\nrun 0\nunfix tbbm_store\n")
    with pytest.raises(Exception, match=r"pair_style tbbm: fix tbbm_store was deleted \(unfix tbbm_store\) and with it "
                                        r"the state of 1 bonds and contacts; do not unfix it"):
        lmp.command("run 10")


def test_a_partner_lost_during_the_run_is_named_as_such(tmp_path):
    """A bonded partner lost during a run (thermo_modify lost ignore) stops the run with a
    message that names both causes, a lost or deleted partner and a too short ghost cutoff
    (not only 'raise comm_modify cutoff')."""
    L = tbbm.new_lammps()
    try:
        scenes.box(L, -0.003, 0.003)
        scenes.spheres(L, [(0, 0, 0), (0.002, 0, 0)], 0.002)
        scenes.pair(L, "", scenes.PAPER_COEFFS.replace("sigma_t 23e6", "sigma_t 1e12"))
        L.commands_string("create_tbbm_bonds all\nfix integ all nve/sphere\nthermo_modify lost ignore\n"
                          "set atom 2 vx 2000\ntimestep 1e-7\ncompute b all tbbm/bonds\n")
        with pytest.raises(Exception, match=r"bond partner 2 of atom 1 is not on this rank or its ghosts: either it "
                                            r"was lost or deleted during the run"):
            L.command("run 100")
    finally:
        L.close()


def test_timestep_raised_then_run_pre_no_is_stopped_by_the_guard(lmp):
    """'timestep' raised between runs, then 'run N pre no' skips the setup's check (unchecked,
    the run would blow up and end with 'Lost atoms'): the stability guard checks at the first
    step of such a run and stops it."""
    scenes.box(lmp)
    scenes.spheres(lmp, scenes.fcc_ball(2e-3, 2.05e-3, 0.0, 1), 2e-3)
    scenes.pair(lmp, "contacts no")
    lmp.commands_string("create_tbbm_bonds all\nfix nve all nve/sphere\nset atom 1 vx 0.1\ntimestep 5e-8\n"
                        "run 100\ntimestep 5e-6\n")
    with pytest.raises(Exception, match=r"pair_style tbbm: stability guard at step 101: timestep 5e-06 s is above "
                                        r"the stability limit 2\.7696\d*e-06 s"):
        lmp.command("run 1000 pre no")


@pytest.mark.parametrize("units", ["metal", "real", "electron"])
def test_units_with_conversion_factors_are_refused(lmp, units):
    """The damping and the time-step check ignore LAMMPS' conversion factors, so these unit
    styles are refused (a wall impact's restitution would be 4.5e-6 in metal, 0.998 in real
    and 0.903 in electron; 0.90001 in si, cgs, lj, micro and nano)."""
    lmp.commands_string(f"units {units}\natom_style sphere\natom_modify map array\ncomm_modify vel yes\n"
                        "region b block -10 10 -10 10 -10 10\ncreate_box 1 b\ncreate_atoms 1 single 0 0 0\n"
                        "set atom 1 diameter 2 density 2\n")
    scenes.pair(lmp)
    lmp.command("fix nve all nve/sphere")
    with pytest.raises(Exception, match=msg(f"pair_style tbbm does not support units {units}")):
        lmp.command("run 0")


def test_neigh_modify_exclude_is_refused(lmp):
    """neigh_modify exclude is refused: the style's own cell list does not see exclusions, so
    two unbonded spheres excluded by type 1 2 would collide as if there were none."""
    scenes.box(lmp, ntypes=2)
    scenes.spheres(lmp, [(0, 0, 0)], 0.002)
    scenes.spheres(lmp, [(0.00201, 0, 0)], 0.002, atype=2)
    scenes.pair(lmp)
    lmp.commands_string("neigh_modify exclude type 1 2\nfix nve all nve/sphere\n")
    with pytest.raises(Exception, match=msg("pair_style tbbm does not honour neigh_modify exclude")):
        lmp.command("run 0")


@pytest.mark.parametrize("units", ["si", "cgs", "micro", "nano", "lj"])
def test_consistent_unit_styles_are_accepted(lmp, units):
    """The styles without conversion factors (the wall impact's restitution 0.90001 in each) run
    (the time-step check is off: each style's default step is not this scene's)."""
    lmp.commands_string(f"units {units}\natom_style sphere\natom_modify map array\ncomm_modify vel yes\n"
                        "region b block -10 10 -10 10 -10 10\ncreate_box 1 b\ncreate_atoms 1 single 0 0 0\n"
                        "set atom 1 diameter 2 density 2\n")
    scenes.pair(lmp, "dt_check no")
    lmp.commands_string("fix nve all nve/sphere\nrun 0\n")


def test_rerun_is_refused(lmp, tmp_path):
    """rerun is refused: a dump holds positions, not the particles' total rotations (a rerun of
    a pulled and sheared doublet would reproduce N but give bending moments 0, not 2.97e-6 N m)."""
    scenes.box(lmp)
    scenes.spheres(lmp, [(0, 0, 0), (0.002, 0, 0)], 0.002)
    scenes.pair(lmp, "contacts no")
    dump = tmp_path / "d.dump"
    lmp.commands_string(f"create_tbbm_bonds all\nset atom 2 vx 0.01 vy 0.01\nfix nve all nve/sphere\ntimestep 1e-8\n"
                        f"dump d all custom 50 {dump} id x y z vx vy vz\nrun 100\nundump d\n")
    with pytest.raises(Exception, match=msg("pair_style tbbm cannot be used with rerun: the bond moments come from "
                                            "each particle's total rotation")):
        lmp.command(f"rerun {dump} dump x y z vx vy vz")
