# SPDX-License-Identifier: GPL-2.0-only
"""Coarse-grained fields: a uniform stress comes back uniform, a uniform ratio stays the ratio."""

from __future__ import annotations

import numpy as np
import pytest

from tbbm.fields import coarse_grain, max_principal


def lattice(d: float, n: int) -> np.ndarray:
    g = (np.arange(n) - (n - 1) / 2) * d
    return np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T


def test_uniform_stress_field():
    """Particles on a cubic lattice (cell volume d^3) each carrying stress x volume = S d^3: the
    field inside the block equals S to the kernel's lattice-sum and cut-off error (about 1e-6 at
    width 1.5 d, cut at 5 widths)."""
    d = 1.5e-3
    x = lattice(d, 21)
    S = np.array([3.0, -1.0, 2.0, 0.5, 0.0, -0.25]) * 1e6
    w = np.tile(S * d ** 3, (len(x), 1))
    f = coarse_grain(x, w, width=1.5 * d, center=(0, 0, 0), normal_axis=1, half_width=3 * d, n=7)
    np.testing.assert_allclose(f.values.reshape(-1, 6), np.tile(S, (49, 1)), rtol=0, atol=3e-6 * 3e6)
    sig1 = max_principal(f.values)
    assert sig1.shape == (7, 7)
    assert float(sig1[3, 3]) == pytest.approx(float(max_principal(S)), rel=3e-6)


def test_uniform_damage_average_and_bad_arguments():
    d = 1.5e-3
    x = lattice(d, 11)
    f = coarse_grain(x, np.full(len(x), 0.25), width=1.5 * d, center=(0, 0, 0), normalise="average", n=5,
                     half_width=2 * d)
    np.testing.assert_allclose(f.values, 0.25, rtol=1e-12)
    with pytest.raises(ValueError, match="width must be > 0"):
        coarse_grain(x, np.ones(len(x)), width=0, center=(0, 0, 0))
    with pytest.raises(ValueError, match="normalise must be"):
        coarse_grain(x, np.ones(len(x)), width=d, center=(0, 0, 0), normalise="sum")


def test_max_principal_of_a_rotated_tensor():
    rng = np.random.default_rng(1)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    t = q @ np.diag([5.0, -2.0, 1.0]) @ q.T
    s6 = np.array([t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2]])
    assert max_principal(s6) == pytest.approx(5.0, rel=1e-12)


def test_field_is_undefined_outside_the_material():
    d = 1.5e-3
    x = lattice(d, 5)    # a 6 mm block; the grid reaches 15 mm out
    f = coarse_grain(x, np.ones(len(x)), width=1.5 * d, center=(0, 0, 0), half_width=15e-3, n=11,
                     normalise="average")
    assert np.isnan(f.values[0, 0]) and f.values[5, 5] == pytest.approx(1.0)
