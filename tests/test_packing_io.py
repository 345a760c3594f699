# SPDX-License-Identifier: GPL-2.0-only
"""Tests of tbbm.packing_io: reading a packing made elsewhere (fast: small packings)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

try:
    import tbbm.packing_io  # noqa: F401
except ImportError:  # running from a checkout without the package installed
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "pylib"))

from tbbm.lammps_data import write_data  # noqa: E402
from tbbm.packing import bond_pairs, pack, report  # noqa: E402
from tbbm.packing_io import load_packing, save_table  # noqa: E402


@pytest.fixture(scope="module")
def small():
    return pack(n_particles=80, porosity=0.47, seed=3)


def _bounding(x, r):
    c = x.mean(axis=0)
    return 2 * np.max(np.linalg.norm(x - c, axis=1) + r)


def test_data_file_round_trip(small, tmp_path):
    f = tmp_path / "a.data"
    write_data(f, small, density=2650.0)
    got = load_packing(f)
    assert np.array_equal(got.positions, small.positions) and np.array_equal(got.radii, small.radii)
    assert got.params.shape == "file" and got.shape == "file" and got.n == small.n
    assert got.info["source"] == str(f) and got.info["format"] == "LAMMPS data file"
    dm = _bounding(small.positions, small.radii)
    assert got.mould_diameter == pytest.approx(dm, rel=1e-15) and got.size == got.mould_diameter
    assert got.porosity == pytest.approx(1 - np.sum(small.radii**3) / (dm / 2) ** 3, rel=1e-12)
    assert got.max_overlap <= small.max_overlap
    # it goes where a packed agglomerate goes
    assert np.array_equal(bond_pairs(got, 1.2), bond_pairs(small, 1.2))
    assert f"read from {f}" in report(got) and "bounding sphere" in report(got)
    # a bpm/sphere file too
    write_data(tmp_path / "b.data", small, atom_style="bpm/sphere", bonds=bond_pairs(small, 1.2))
    assert np.array_equal(load_packing(tmp_path / "b.data").positions, small.positions)


def test_table_round_trip(small, tmp_path):
    f = save_table(small, tmp_path / "a.txt")
    got = load_packing(f)
    assert np.array_equal(got.positions, small.positions) and np.array_equal(got.radii, small.radii)
    assert got.info["format"] == "table"
    again = save_table(got, tmp_path / "b.txt")
    assert np.array_equal(load_packing(again).radii, small.radii)


def test_table_forms(small, tmp_path):
    """Commas or whitespace, comments, a header in any column order, a diameter column."""
    x, r = small.positions, small.radii
    rows = ["# made elsewhere", "z, r, x, y   # the header"]
    rows += [f"{p[2]:.17g}, {ri:.17g},{p[0]:.17g}, {p[1]:.17g}  # particle {k}" for k, (p, ri) in enumerate(zip(x, r))]
    (tmp_path / "c.csv").write_text("\n".join(rows) + "\n")
    got = load_packing(tmp_path / "c.csv")
    assert np.array_equal(got.positions, x) and np.array_equal(got.radii, r)
    rows = ["x\ty\tz\tdiameter"] + [f"{p[0]:.17g}\t{p[1]:.17g}\t{p[2]:.17g}\t{2 * ri:.17g}" for p, ri in zip(x, r)]
    (tmp_path / "d.txt").write_text("\n".join(rows) + "\n")
    assert np.array_equal(load_packing(tmp_path / "d.txt").radii, r)
    # no header at all
    rows = [f"{p[0]:.17g} {p[1]:.17g} {p[2]:.17g} {ri:.17g}" for p, ri in zip(x, r)]
    (tmp_path / "e.txt").write_text("\n".join(rows) + "\n")
    assert np.array_equal(load_packing(tmp_path / "e.txt").positions, x)


def test_millimetres_with_units_mm(small, tmp_path):
    xm, rm = small.positions * 1e3, small.radii * 1e3
    rows = [f"{p[0]:.17g} {p[1]:.17g} {p[2]:.17g} {ri:.17g}" for p, ri in zip(xm, rm)]
    (tmp_path / "mm.txt").write_text("\n".join(rows) + "\n")
    got = load_packing(tmp_path / "mm.txt", units="mm")
    assert np.array_equal(got.positions, xm * 1e-3) and np.array_equal(got.radii, rm * 1e-3)
    assert got.info["units"] == "mm"
    assert np.allclose(got.positions, small.positions, rtol=1e-14, atol=0)
    write_data(tmp_path / "mm.data", positions=xm, radii=rm)
    got = load_packing(tmp_path / "mm.data", units="mm")
    assert np.array_equal(got.radii, rm * 1e-3)
    with pytest.raises(ValueError, match=rf"radii up to {rm.max():g} m .*if the file is in mm, give --packing-units "
                                         "mm"):
        load_packing(tmp_path / "mm.txt")
    with pytest.raises(ValueError, match="if the file is in metres, give --packing-units m"):
        load_packing(save_table(small, tmp_path / "m.txt"), units="um")


GOOD = ["0 0 0 0.001", "0.0021 0 0 0.001", "0 0.0021 0 0.001"]


@pytest.mark.parametrize("rows,kw,match", [
    (["# nothing", "x y z r"], {}, r"t\.txt: no particles"),
    (GOOD + ["0 0 nan 0.001"], {}, r"t\.txt:4: non-finite value"),
    (GOOD + ["0 0 inf 0.001"], {}, r"t\.txt:4: non-finite value"),
    (["x y z r"] + GOOD + ["0 0 0.005 -0.001"], {}, r"t\.txt:5: radius -0\.001 must be > 0"),
    (GOOD + ["0 0 0.005 0"], {}, r"t\.txt:4: radius 0\.0 must be > 0"),
    (GOOD + ["0 0 0.5 0.2"], {}, r"radii from 0\.001 to 0\.2 m \(largest/smallest = 200, allowed up to 100\)"),
    (["0 0 0 0.75", "2 0 0 0.75"], {}, r"radii up to 0\.75 m \(allowed up to 0\.05 m\): if the file is in mm, "
                                       "give --packing-units mm"),
    (GOOD + ["0.0021 0 0 0.001"], {}, r"t\.txt: lines 2 and 4: duplicate position \(0\.0021, 0, 0\); 1 duplicate"),
    (GOOD + ["0 0 0.0019 0.001"], {}, r"1 overlap\(s\) larger than 5 % of the smaller radius, the largest 10 % "
                                      r"\(lines 1 and 4\)"),
    (GOOD + ["0 0 0.0019 0.001"], {"max_overlap": 0.2}, None),
    (GOOD, {"max_particles": 2}, r"t\.txt: 3 particles, more than the limit of 2; raise max_particles"),
    (GOOD + ["1 2 3"], {}, r"t\.txt:4: expected 4 numbers \(x y z r\), got 3"),
    (GOOD + ["1 2 three 4"], {}, r"t\.txt:4: expected 4 numbers"),
    (["x y z q"] + GOOD, {}, r"t\.txt:1: a header must name the 4 columns"),
    (GOOD, {"units": "inch"}, "units must be one of m, cm, mm, um, got 'inch'"),
])
def test_refusals_are_one_line(tmp_path, rows, kw, match):
    f = tmp_path / "t.txt"
    f.write_text("\n".join(rows) + "\n")
    if match is None:
        assert load_packing(f, **kw).n == len(rows)
        return
    with pytest.raises(ValueError, match=match) as e:
        load_packing(f, **kw)
    assert "\n" not in str(e.value) and str(f) in str(e.value)


def test_data_file_refusals_name_the_line(small, tmp_path):
    f = tmp_path / "a.data"
    write_data(f, small)
    lines = f.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("Atoms")) + 2 + 4    # the fifth atom
    words = lines[k].split()
    words[5] = "nan"
    lines[k] = " ".join(words)
    (tmp_path / "b.data").write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=rf"b\.data:{k + 1}: non-finite value"):
        load_packing(tmp_path / "b.data")
    text = f.read_text().replace("Atoms # sphere", "Atoms # atomic")
    (tmp_path / "c.data").write_text(text)
    with pytest.raises(ValueError, match=r"c\.data: not a readable LAMMPS data file of atom_style sphere"):
        load_packing(tmp_path / "c.data")
    # overlapping atoms in a data file: the lines named are the atoms' lines
    x = np.array([[0, 0, 0], [1.8e-3, 0, 0], [0, 3e-3, 0]], float)
    write_data(tmp_path / "d.data", positions=x, radii=np.full(3, 1e-3))
    with pytest.raises(ValueError, match=r"the largest 20 % \(lines \d+ and \d+\)"):
        load_packing(tmp_path / "d.data")


def test_bounding_sphere_of_a_hand_made_packing(tmp_path):
    """Two touching spheres of radius 1 mm: the bounding sphere about their centroid is 4 mm across."""
    (tmp_path / "two.txt").write_text("0.01 0 0 0.001\n0.012 0 0 0.001\n")
    got = load_packing(tmp_path / "two.txt")
    assert got.mould_diameter == pytest.approx(4e-3, rel=1e-12)
    assert got.porosity == pytest.approx(1 - 2 / 8, rel=1e-12)
    assert got.info["centre"] == pytest.approx([0.011, 0, 0])
    assert got.params.d_mean == pytest.approx(2e-3) and got.params.d_max == 2e-3
    assert math.isfinite(got.size) and got.size == got.mould_diameter
