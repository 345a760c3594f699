# SPDX-License-Identifier: GPL-2.0-only
"""Portable bond state: write_data + write_tbbm_bonds, then read_data + read_tbbm_bonds.

write_data cannot carry the bond state itself (read_data reads at most 255
characters per line; one atom's state is ~465 numbers), so the state travels
in a companion text file.  These tests assert that it comes back bit for bit
and that the continued runs agree.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import tbbm
import scenes
from tbbm.layout import SLOT

COEFFS = scenes.PAPER_COEFFS.replace("cov 0", "cov 0.1")


def cluster(L) -> None:
    """A 4x4x4 jittered bonded block hitting a wall hard enough to break bonds and make contacts
    (at 4 m/s most of its 144 bonds break and six contacts remain at step 800)."""
    scenes.box(L, -0.02, 0.02)
    rng = np.random.default_rng(3)
    d = 1.5e-3
    pts = [(d * i + 1e-5 * rng.standard_normal(), d * j + 1e-5 * rng.standard_normal(),
            0.8e-3 + d * k + 1e-5 * rng.standard_normal())
           for i in range(4) for j in range(4) for k in range(4)]
    scenes.spheres(L, pts, d)
    scenes.pair(L, "", COEFFS)
    L.commands_string(f"""
create_tbbm_bonds all multiplier 1.2 seed 7
fix wall all tbbm/wall plane 0 0 0 0 0 1 {scenes.STEEL_WALL}
fix integ all nve/sphere
velocity all set 0.3 -0.2 -4
timestep 5e-8
compute bn all tbbm/bonds
run 800
unfix wall
""")


def test_bond_state_round_trip(tmp_path):
    data, bonds = tmp_path / "state.data", tmp_path / "state.bonds"
    A = tbbm.new_lammps()
    cluster(A)
    A.command(f"write_data {data}")
    A.command(f"write_tbbm_bonds {bonds}")
    st_a = scenes.bond_state(A)
    n_broken = sum(1 for s in st_a.values() if s[-1] != 0)
    assert n_broken > 0, "the scene must break some bonds"
    assert any(line.startswith("contacts") and int(line.split()[1]) > 0 for line in bonds.read_text().splitlines()), \
        "the scene must leave contacts with tangential history"

    B = tbbm.new_lammps()
    B.commands_string(scenes.HEADER + f"read_data {data}\n")
    scenes.pair(B, "", COEFFS)
    B.command(f"read_tbbm_bonds {bonds}")
    B.commands_string("fix integ all nve/sphere\ntimestep 5e-8\n")
    st_b = scenes.bond_state(B)
    assert st_a.keys() == st_b.keys()
    for key in st_a:
        np.testing.assert_array_equal(st_a[key], st_b[key])

    # same continuation (both start a new run from the same state)
    A.command("run 500")
    B.command("run 500")
    xa, xb = scenes.by_id(A, "x"), scenes.by_id(B, "x")
    np.testing.assert_allclose(xb, xa, rtol=0, atol=1e-15)
    # to round-off: the read contacts are summed in the file's order (1.7e-16 absolute measured, in a
    # rotation of 1e-4 rad, with the default continuous hand-over); a lost value differs by far more.
    # N = k_a (L - L0) carries the absolute round-off of L, so it is compared at the scale k_a L0
    # (an ulp of L is 2.9e-16 k_a L0, 2.9e-12 of this N with the baseline kernel and no FMA)
    sa, sb = scenes.bond_state(A), scenes.bond_state(B)
    for key in sa:
        n_scale = sa[key][SLOT["KA"]] * sa[key][SLOT["L0"]]
        np.testing.assert_allclose(sb[key][SLOT["N"]], sa[key][SLOT["N"]], rtol=0, atol=1e-13 * n_scale)
        other = np.arange(len(sa[key])) != SLOT["N"]
        np.testing.assert_allclose(sb[key][other], sa[key][other], rtol=1e-12, atol=1e-15)
    A.close()
    B.close()


def test_write_data_stays_readable_without_fix(tmp_path):
    """A data file written while bonds exist reads back with plain read_data."""
    L = tbbm.new_lammps()
    cluster(L)
    L.command(f"write_data {tmp_path / 'plain.data'}")
    M = tbbm.new_lammps()
    M.commands_string(scenes.HEADER + f"read_data {tmp_path / 'plain.data'}\n")
    assert M.get_natoms() == 64
    L.close()
    M.close()


def test_read_tbbm_bonds_bad_file(lmp, tmp_path):
    scenes.box(lmp)
    scenes.spheres(lmp, [(0, 0, 0), (1.5e-3, 0, 0)], 1.5e-3)
    scenes.pair(lmp)
    bad = tmp_path / "bad.bonds"
    bad.write_text("version 2\nbonds 1\n1 2 0 1.5e-3\n")
    with pytest.raises(Exception, match=r"read_tbbm_bonds: .*bad.bonds: line 3: expected 28 numbers, found 4"):
        lmp.command(f"read_tbbm_bonds {bad}")
    with pytest.raises(Exception, match=r"read_tbbm_bonds: .*cannot open file"):
        lmp.command(f"read_tbbm_bonds {tmp_path / 'nope'}")


def test_read_tbbm_bonds_refuses_the_old_layout(lmp, tmp_path):
    """Files of tbbm 0.1 (end moments, no version line) and unknown versions stop with an error
    that says how to regenerate them; the state is left as it was."""
    scenes.box(lmp)
    scenes.spheres(lmp, [(0, 0, 0), (1.5e-3, 0, 0)], 1.5e-3)
    scenes.pair(lmp)
    lmp.command("create_tbbm_bonds all")
    good = tmp_path / "good.bonds"
    lmp.command(f"write_tbbm_bonds {good}")
    text = good.read_text()
    assert "\nversion 2\n" in text
    old = tmp_path / "old.bonds"
    old.write_text(text.replace("version 2\n", ""))
    with pytest.raises(Exception, match=r"read_tbbm_bonds: .*old.bonds: line \d+: no 'version' line before the "
                                         r"records: the file was written by tbbm 0.1 .*regenerate it with "
                                         r"write_tbbm_bonds"):
        lmp.command(f"read_tbbm_bonds {old}")
    future = tmp_path / "future.bonds"
    future.write_text(text.replace("version 2\n", "version 3\n"))
    with pytest.raises(Exception, match=r"read_tbbm_bonds: .*future.bonds: line \d+: version 3 is not the "
                                         r"bond-state layout 2"):
        lmp.command(f"read_tbbm_bonds {future}")
    assert list(scenes.bond_state(lmp)) == [(1, 2)]


def test_restart_of_the_old_layout_is_refused(tmp_path):
    """A restart file whose pair section lacks the layout marker (tbbm 0.1 wrote the settings
    first: beam_timoshenko = 1) is refused instead of reinterpreting moments as rotations.
    The old file is made from a new one by replacing the marker by what 0.1 wrote there."""
    import struct
    A = tbbm.new_lammps()
    scenes.box(A)
    scenes.spheres(A, [(0, 0, 0), (1.5e-3, 0, 0)], 1.5e-3)
    scenes.pair(A)
    A.command("create_tbbm_bonds all")
    A.command(f"write_restart {tmp_path / 'new.restart'}")
    A.close()
    data = (tmp_path / "new.restart").read_bytes()
    marker = struct.pack("<i", 0x7BB20005)
    assert data.count(marker) == 1
    (tmp_path / "old.restart").write_bytes(data.replace(marker, struct.pack("<i", 1)))
    B = tbbm.new_lammps()
    try:
        B.command(f"read_restart {tmp_path / 'new.restart'}")    # the marked file reads
        B.close()
        B = tbbm.new_lammps()
        with pytest.raises(Exception, match=r"pair_style tbbm: this restart file was written by tbbm 0.1, before "
                                             r"the energy-consistent bond law.*Regenerate it"):
            B.command(f"read_restart {tmp_path / 'old.restart'}")
    finally:
        B.close()


def _bond_file_scene(L, tmp_path):
    """Three spheres in a row, bonded 1-2 and 2-3, sphere 4 touching 3 (an unbonded contact
    after one step); returns the text of its bond file."""
    scenes.box(L)
    scenes.spheres(L, [(0, 0, 0), (1.5e-3, 0, 0), (3e-3, 0, 0)], 1.5e-3)
    scenes.spheres(L, [(4.49e-3, 0, 0)], 1.5e-3)
    scenes.pair(L)
    L.commands_string("create_tbbm_bonds single 1 2\ncreate_tbbm_bonds single 2 3\n"
                      "velocity all set 0 0 0 units box\nset atom 4 vx -0.1\n"
                      "fix integ all nve/sphere\ntimestep 1e-8\nrun 10\nunfix integ\n")
    good = tmp_path / "good.bonds"
    L.command(f"write_tbbm_bonds {good}")
    return good.read_text()


def _edit_record(text: str, section: str, row: int, column: int, value: str) -> str:
    """Replace column `column` (0-based) of record `row` of `section`."""
    lines = text.splitlines()
    at = next(i for i, l in enumerate(lines) if l.startswith(section + " ")) + 1 + row
    words = lines[at].split()
    words[column] = value
    lines[at] = " ".join(words)
    return "\n".join(lines) + "\n"


BAD_RECORDS = [
    # (what, edit(text) -> text, message)
    ("duplicated bond", lambda t: t.replace("bonds 2\n", "bonds 3\n").replace(
        "\ncontacts", "\n" + next(l for l in t.splitlines() if l.startswith("1 2 ")) + "\ncontacts"),
     "bond 1 2 is listed twice"),
    ("state 7", lambda t: _edit_record(t, "bonds", 0, 2, "7"), "state 7 is not 0 (intact) .. 4 (flipped)"),
    ("L0 = 0", lambda t: _edit_record(t, "bonds", 0, 3, "0"), "bond 1 2: L0 must be > 0"),
    ("negative k_a", lambda t: _edit_record(t, "bonds", 0, 3 + 16, "-1e5"), "bond 1 2: stiffness constants"),
    ("zero frame", lambda t: _edit_record(_edit_record(_edit_record(t, "bonds", 1, 5, "0"), "bonds", 1, 6, "0"),
                                          "bonds", 1, 7, "0"), "bond 2 3: the frame x, y is not orthonormal"),
    ("NaN rotation", lambda t: _edit_record(t, "bonds", 0, 3 + 9, "nan"), "'nan' is not a number"),
    ("rotation above pi", lambda t: _edit_record(t, "bonds", 0, 3 + 9, "3.5"), "bond 1 2: an end rotation exceeds pi"),
    ("contact with a missing atom", lambda t: _edit_record(t, "contacts", 0, 1, "99"),
     "contact 3 99: atom 99 does not exist"),
    ("contact on an intact bond", lambda t: _edit_record(t, "contacts", 0, 1, "2").replace("\n3 2 ", "\n2 3 "),
     "contact 2 3 is also an intact bond"),
    ("empty file", lambda t: "", "no 'version' line: not a write_tbbm_bonds file"),
    ("no bonds section", lambda t: "version 2\ncontacts 0\n", "no 'bonds' section"),
]


@pytest.mark.parametrize("what,edit,message", BAD_RECORDS, ids=[b[0] for b in BAD_RECORDS])
def test_read_tbbm_bonds_validates_every_record(lmp, tmp_path, what, edit, message):
    """A record the pair style cannot have written stops read_tbbm_bonds with the line and the
    reason, and leaves the state as it was (the good file, the control, reads)."""
    text = _bond_file_scene(lmp, tmp_path)
    assert "contacts 1\n3 4 " in text, "the scene must have one contact"
    before = scenes.bond_state(lmp)
    bad = tmp_path / "bad.bonds"
    bad.write_text(edit(text))
    with pytest.raises(Exception, match=r"read_tbbm_bonds: .*bad.bonds: .*" + re.escape(message)):
        lmp.command(f"read_tbbm_bonds {bad}")
    after = scenes.bond_state(lmp)
    assert after.keys() == before.keys() and all(np.array_equal(after[k], before[k]) for k in after)
    lmp.command(f"read_tbbm_bonds {tmp_path / 'good.bonds'}")


def test_wall_contacts_travel_in_the_bond_file(tmp_path):
    """write_tbbm_bonds writes each fix tbbm/wall's tangential springs ('wall ID N'); reading the
    file gives them back to the wall of the same ID, and stops with an error if no such wall
    is defined."""
    A = tbbm.new_lammps()
    scenes.box(A)
    scenes.spheres(A, [(0, 0, 0.74e-3), (1.5e-3, 0, 0.74e-3)], 1.5e-3)
    scenes.pair(A)
    A.commands_string(f"""create_tbbm_bonds all
fix w all tbbm/wall plane 0 0 0 0 0 1 {scenes.STEEL_WALL}
velocity all set 0.2 0 0 units box
fix integ all nve/sphere
timestep 1e-8
run 20
""")
    path = tmp_path / "s.bonds"
    A.command(f"write_tbbm_bonds {path}")
    A.close()
    text = path.read_text()
    assert "\nwall w 2\n" in text
    B = tbbm.new_lammps()
    try:
        scenes.box(B)
        scenes.spheres(B, [(0, 0, 0.74e-3), (1.5e-3, 0, 0.74e-3)], 1.5e-3)
        scenes.pair(B)
        with pytest.raises(Exception, match=r"read_tbbm_bonds: .*s.bonds: the file has wall contacts of fix w, "
                                             r"which is not a fix tbbm/wall here; define that wall"):
            B.command(f"read_tbbm_bonds {path}")
        B.command(f"fix w all tbbm/wall plane 0 0 0 0 0 1 {scenes.STEEL_WALL}")
        B.command(f"read_tbbm_bonds {path}")
        B.command(f"write_tbbm_bonds {tmp_path / 'again.bonds'}")
    finally:
        B.close()
    body = lambda t: [l for l in t.splitlines() if not l.startswith("#")]    # noqa: E731
    assert body((tmp_path / "again.bonds").read_text()) == body(text)
