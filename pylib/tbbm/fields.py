# SPDX-License-Identifier: GPL-2.0-only
"""Coarse-grained fields on a plane (the paper's Fig 20): damage and maximum
principal stress, with a Gaussian kernel (default width 1.5 particle diameters).

Particle stresses come from LAMMPS' `compute stress/atom` (stress x volume, tension
positive as the pair style tallies it); smoothing them with a kernel normalised to
1/volume gives a stress field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass
class PlaneField:
    """Values on a regular grid of a plane: u, v are the in-plane coordinates (m)."""

    u: np.ndarray
    v: np.ndarray
    values: np.ndarray    # (nv, nu) or (nv, nu, k)


def _grid(center, normal_axis: int, half_width: float, n: int):
    axes = [a for a in range(3) if a != normal_axis]
    u = np.linspace(center[axes[0]] - half_width, center[axes[0]] + half_width, n)
    v = np.linspace(center[axes[1]] - half_width, center[axes[1]] + half_width, n)
    uu, vv = np.meshgrid(u, v)
    pts = np.zeros((uu.size, 3))
    pts[:, axes[0]] = uu.ravel()
    pts[:, axes[1]] = vv.ravel()
    pts[:, normal_axis] = center[normal_axis]
    return u, v, pts


def coarse_grain(positions: np.ndarray, weights: np.ndarray, width: float, center, normal_axis: int = 1,
                 half_width: float | None = None, n: int = 81, normalise: str = "volume") -> PlaneField:
    """Gaussian-kernel field on the plane through `center` normal to `normal_axis`.

    normalise = "volume": sum_p w_p phi(x - x_p), phi a 3D Gaussian of std `width` normalised to
    1/volume (for extensive quantities such as stress x volume); "average": the kernel-weighted
    mean of w_p (for per-particle ratios such as damage).
    """
    if not width > 0:
        raise ValueError(f"coarse_grain: width must be > 0 m, got {width}")
    if normalise not in ("volume", "average"):
        raise ValueError(f"coarse_grain: normalise must be 'volume' or 'average', got {normalise!r}")
    positions = np.asarray(positions, dtype=float)
    w = np.asarray(weights, dtype=float)
    if half_width is None:
        half_width = float(np.abs(positions - np.asarray(center)).max())
    u, v, pts = _grid(np.asarray(center, dtype=float), normal_axis, half_width, n)
    tree = cKDTree(positions)
    k = 5.0    # kernel cut at 5 widths (its edge value is e^-12.5 of the peak), renormalised to unit mass
    cut = k * width
    inside = math.erf(k / math.sqrt(2.0)) - math.sqrt(2.0 / math.pi) * k * math.exp(-0.5 * k * k)
    shape = (len(pts),) + w.shape[1:]
    acc = np.zeros(shape)
    norm = np.zeros(len(pts))
    c3 = (2 * np.pi * width ** 2) ** -1.5 / inside
    for g, nbrs in enumerate(tree.query_ball_point(pts, cut)):
        if not nbrs:
            continue
        d2 = ((positions[nbrs] - pts[g]) ** 2).sum(axis=1)
        phi = c3 * np.exp(-0.5 * d2 / width ** 2)
        acc[g] = np.tensordot(phi, w[nbrs], axes=(0, 0))
        norm[g] = phi.sum()
    col = (-1,) + (1,) * (acc.ndim - 1)
    if normalise == "average":
        with np.errstate(invalid="ignore", divide="ignore"):
            acc = acc / norm.reshape(col)
    # outside the material (no particle within one kernel width) the field is undefined
    outside = tree.query(pts, distance_upper_bound=width)[0] == np.inf
    acc[outside] = np.nan
    return PlaneField(u=u, v=v, values=acc.reshape((n, n) + w.shape[1:]))


def max_principal(stress6: np.ndarray) -> np.ndarray:
    """Largest eigenvalue of symmetric tensors given as (..., 6): xx yy zz xy xz yz."""
    s = np.asarray(stress6)
    m = np.empty(s.shape[:-1] + (3, 3))
    m[..., 0, 0], m[..., 1, 1], m[..., 2, 2] = s[..., 0], s[..., 1], s[..., 2]
    m[..., 0, 1] = m[..., 1, 0] = s[..., 3]
    m[..., 0, 2] = m[..., 2, 0] = s[..., 4]
    m[..., 1, 2] = m[..., 2, 1] = s[..., 5]
    out = np.full(s.shape[:-1], np.nan)
    ok = np.isfinite(s).all(axis=-1)    # NaN marks points outside the material
    out[ok] = np.linalg.eigvalsh(m[ok])[..., -1]
    return out
