# SPDX-License-Identifier: GPL-2.0-only
"""Tests of tbbm.packing and tbbm.lammps_data (fast: small packings)."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats
from scipy.spatial.distance import pdist, squareform

try:
    import tbbm.packing  # noqa: F401
except ImportError:  # running from a checkout without the package installed
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "pylib"))

from tbbm.lammps_data import read_data, write_data  # noqa: E402
from tbbm.packing import (  # noqa: E402
    Packing,
    PackingParams,
    _resolve_sizes,
    bond_pairs,
    coordination,
    draw_diameters,
    overlap_stats,
    pack,
)

D_MEAN = 1.5e-3


@pytest.fixture(scope="module")
def small():
    """A 400-particle agglomerate at the paper's porosity (about 1 s)."""
    return pack(n_particles=400, seed=11)


# --------------------------------------------------------------------------------
# packing
# --------------------------------------------------------------------------------
def test_same_seed_same_packing_other_seed_other_packing():
    a = pack(n_particles=150, porosity=0.48, seed=5)
    b = pack(n_particles=150, porosity=0.48, seed=5)
    c = pack(n_particles=150, porosity=0.48, seed=6)
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.radii, b.radii)
    assert a.porosity == b.porosity and a.max_overlap == b.max_overlap
    assert not np.array_equal(a.radii, c.radii)


def test_porosity_within_001_of_target(small):
    assert small.n == 400
    assert abs(small.porosity - 0.43) < 0.01
    # independently: Monte Carlo solid fraction of the mould
    rm = 0.5 * small.mould_diameter
    rng = np.random.default_rng(0)
    m = 400_000
    v = rng.standard_normal((m, 3))
    pts = v / np.linalg.norm(v, axis=1)[:, None] * (rm * rng.random(m) ** (1 / 3))[:, None]
    from scipy.spatial import cKDTree

    d, i = cKDTree(small.positions).query(pts, k=6)
    solid = np.any(d <= small.radii[i], axis=1).mean()
    assert abs((1 - solid) - 0.43) < 0.01
    # every sphere inside the mould, up to the overlap bound
    reach = np.linalg.norm(small.positions, axis=1) + small.radii
    assert reach.max() <= rm + 0.01 * D_MEAN


def test_max_overlap_bounded_and_mean_much_lower(small):
    x, r = small.positions, small.radii
    dist = squareform(pdist(x))
    ov = (r[:, None] + r[None, :] - dist)[np.triu_indices(small.n, 1)]
    ov = ov[ov > 0]
    assert ov.max() <= 0.01 * D_MEAN
    assert ov.max() == pytest.approx(min(small.max_overlap, ov.max()))
    assert small.max_overlap <= 0.01 * D_MEAN
    assert small.mean_overlap == pytest.approx(ov.mean(), rel=1e-12)
    assert small.mean_overlap < 0.25 * small.max_overlap
    mx, mean, cnt = overlap_stats(x, r, small.mould_diameter)
    assert (mx, cnt) == (small.max_overlap, small.n_overlapping)


def test_diameters_within_cut_and_distribution():
    p = PackingParams()
    d = draw_diameters(np.random.default_rng(1), 200_000, p)
    assert d.min() >= 1.4e-3 and d.max() <= 1.7e-3
    a, b = (1.4e-3 - 1.5e-3) / 0.05e-3, (1.7e-3 - 1.5e-3) / 0.05e-3
    ref = stats.truncnorm(a, b, loc=1.5e-3, scale=0.05e-3)
    assert d.mean() == pytest.approx(ref.mean(), rel=1e-4)
    assert d.std() == pytest.approx(ref.std(), rel=1e-2)


def test_packing_diameters_within_cut(small):
    d = small.diameters
    assert d.min() >= 1.4e-3 and d.max() <= 1.7e-3


def test_fix_two_report_the_third():
    # N and porosity fixed (the paper's case): mould ~29.05 mm
    d, dm = _resolve_sizes(np.random.default_rng(12345), PackingParams())
    assert d.size == 4104
    assert dm == pytest.approx(29.05e-3, abs=0.05e-3)
    # mould and porosity fixed: N follows, porosity as close as one particle allows
    pk = pack(mould_diameter=0.010, porosity=0.45, seed=2)
    vm = math.pi / 6 * 0.010**3
    assert pk.mould_diameter == 0.010
    assert abs(pk.porosity - 0.45) < 1.1 * (math.pi / 6 * 1.7e-3**3) / vm
    assert pk.n == pytest.approx((1 - 0.45) * vm / (math.pi / 6 * 1.5e-3**3), rel=0.05)
    # mould and N fixed: porosity follows
    pk2 = pack(mould_diameter=0.010, n_particles=120, seed=2)
    assert pk2.n == 120
    assert pk2.porosity == pytest.approx(1 - np.sum(4 / 3 * np.pi * pk2.radii**3) / vm)
    with pytest.raises(ValueError, match="at most two"):
        PackingParams(n_particles=10, porosity=0.4, mould_diameter=0.01)


def test_bad_params_and_impossible_porosity():
    with pytest.raises(ValueError, match="porosity"):
        PackingParams(porosity=1.5)
    with pytest.raises(ValueError, match="d_min"):
        PackingParams(d_min=2e-3)
    with pytest.raises(RuntimeError, match="raise the porosity"):
        pack(n_particles=200, porosity=0.30, seed=1)


@pytest.mark.parametrize("seed", [12345, 1, 2, 3, 4, 5, 6, 7, 8, 9])
def test_small_loose_packing_is_reached(seed):
    """10 particles at porosity 0.6 fit easily (a mould 2.9 d_mean across; 10
    spheres need about 2.7), but the relaxation can jam in a local minimum
    (seeds 4 and 12345 did); shaking gets it out."""
    pk = pack(n_particles=10, porosity=0.6, seed=seed)
    assert pk.n == 10
    assert pk.porosity == pytest.approx(0.6, abs=1e-12)
    assert pk.max_overlap <= pk.params.max_overlap * pk.params.d_mean


def test_coordination_counts_pairs_within_multiplier(small):
    nb, per = coordination(small, 1.2)
    x, r = small.positions, small.radii
    dist = squareform(pdist(x))
    iu = np.triu_indices(small.n, 1)
    ref = int(np.sum(dist[iu] <= 1.2 * (r[:, None] + r[None, :])[iu]))
    assert nb == ref
    assert per == pytest.approx(2 * ref / small.n)
    assert 6.0 < per < 11.0
    pairs = bond_pairs(small, 1.2)
    assert pairs.shape == (nb, 2) and np.all(pairs[:, 0] < pairs[:, 1])
    # a hand-made pair: bonded at 1.2 iff |d| <= 1.2 (R1 + R2)
    two = Packing(positions=np.array([[0, 0, 0], [2.39e-3, 0, 0]], float),
                  radii=np.array([1e-3, 1e-3]), params=PackingParams(), porosity=0.5,
                  max_overlap=0.0, mean_overlap=0.0, method="hand", mould_diameter=1e-2)
    assert coordination(two, 1.2) == (1, 1.0)
    assert coordination(two, 1.19) == (0, 0.0)


def test_save_load_round_trip(small, tmp_path):
    f = tmp_path / "p.npz"
    small.save(f)
    back = Packing.load(f)
    assert np.array_equal(back.positions, small.positions)
    assert np.array_equal(back.radii, small.radii)
    assert back.params == small.params and back.porosity == small.porosity


# --------------------------------------------------------------------------------
# data files
# --------------------------------------------------------------------------------
def test_write_read_round_trip_exact(small, tmp_path):
    f = tmp_path / "a.data"
    info = write_data(f, small, density=2650.0, box_margin=1e-3)
    d = read_data(f)
    assert d.atom_style == "sphere" and d.n_atoms == small.n
    assert np.array_equal(d.positions, small.positions)
    assert np.array_equal(d.diameters, 2 * small.radii)
    assert np.all(d.densities == 2650.0) and np.all(d.types == 1)
    assert np.array_equal(d.ids, np.arange(1, small.n + 1))
    assert d.total_mass == pytest.approx(small.mass(2650.0), rel=1e-14)
    assert info["mass"] == pytest.approx(small.mass(2650.0), rel=1e-14)
    lo = np.min(small.positions - small.radii[:, None], axis=0)
    hi = np.max(small.positions + small.radii[:, None], axis=0)
    assert np.allclose(d.box[:, 0], lo - 1e-3) and np.allclose(d.box[:, 1], hi + 1e-3)

    g = tmp_path / "b.data"
    pairs = bond_pairs(small, 1.2)
    write_data(g, small, atom_style="bpm/sphere", molecule=7, bonds=pairs,
               extra_bond_per_atom=16, extra_special_per_atom=20)
    e = read_data(g)
    assert e.atom_style == "bpm/sphere" and np.all(e.molecules == 7)
    assert np.array_equal(e.positions, small.positions)
    assert np.array_equal(e.bonds[:, :2], pairs) and np.all(e.bonds[:, 2] == 1)
    assert e.header["extra_bond_per_atom"] == 16 and e.header["bond_types"] == 1


def test_explicit_box_and_errors(small, tmp_path):
    box = ((-0.02, 0.02), (-0.02, 0.02), (-0.03, 0.02))
    write_data(tmp_path / "c.data", small, box=box)
    assert np.array_equal(read_data(tmp_path / "c.data").box, np.array(box))
    with pytest.raises(ValueError, match="does not contain"):
        write_data(tmp_path / "d.data", small, box=((-1e-3, 1e-3),) * 3)
    with pytest.raises(ValueError, match="atom_style"):
        write_data(tmp_path / "d.data", small, atom_style="granular")
    with pytest.raises(ValueError, match="bpm/sphere"):
        write_data(tmp_path / "d.data", small, bonds=[[0, 1]])


def _lmp() -> str | None:
    cand = Path(sys.executable).parent / "lmp"
    return str(cand) if cand.exists() else shutil.which("lmp")


@pytest.mark.skipif(_lmp() is None, reason="the lammps wheel's lmp is not installed")
@pytest.mark.parametrize("style", ["sphere", "bpm/sphere"])
def test_data_file_through_lammps(small, tmp_path, style):
    """LAMMPS reads our file (atom count, total mass) and its write_data comes
    back through our reader bit for bit."""
    rho = np.where(np.arange(small.n) % 2 == 0, 2650.0, 2500.0)
    kw = {"bonds": bond_pairs(small, 1.2)} if style == "bpm/sphere" else {}
    write_data(tmp_path / "in.data", small, density=rho, atom_style=style, **kw)
    (tmp_path / "in.lmp").write_text(
        f"units si\natom_style {style}\natom_modify map array\n"
        "read_data in.data\n"
        "variable m equal mass(all)\nvariable n equal count(all)\n"
        'print "CHECK ${n} $(v_m:%.17g)"\n'
        "write_data out.data\n"
    )
    env = dict(os.environ, OMP_NUM_THREADS="1")
    p = subprocess.run([_lmp(), "-in", "in.lmp", "-log", "none", "-echo", "none"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    line = [ln for ln in p.stdout.splitlines() if ln.startswith("CHECK")][-1]
    n, mass = int(line.split()[1]), float(line.split()[2])
    ref_mass = float(np.sum(rho * 4 / 3 * np.pi * small.radii**3))
    assert n == small.n
    assert mass == pytest.approx(ref_mass, rel=1e-13)
    back = read_data(tmp_path / "out.data")
    assert back.atom_style == style and back.n_atoms == small.n
    assert np.array_equal(back.positions, small.positions)
    # LAMMPS keeps radius and per-atom mass, so diameter and density come back to ~1 ulp
    assert np.allclose(back.diameters, 2 * small.radii, rtol=1e-15, atol=0)
    assert np.allclose(back.densities, rho, rtol=1e-14, atol=0)
    assert back.images is not None and np.all(back.images == 0)
    if style == "bpm/sphere":
        got = np.sort(back.bonds[:, :2], axis=1)
        got = got[np.lexsort((got[:, 1], got[:, 0]))]
        assert np.array_equal(got, kw["bonds"])
