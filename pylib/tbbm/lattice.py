# SPDX-License-Identifier: GPL-2.0-only
"""Regular packings for tests and measures that need a known, repeatable bonded body (the
agglomerates of studies come from ``tbbm.packing``)."""

from __future__ import annotations

import math

import numpy as np


def fcc_ball(spacing: float, radius: float, jitter: float, seed: int, radii: tuple[float, float] | None = None):
    """Centres of an FCC packing (nearest-neighbour distance `spacing`) inside a ball of
    `radius`, each moved by a seeded uniform jitter of at most `jitter` per component; with
    `radii` = (lo, hi) also the spheres' radii, uniform in [lo, hi] from the same stream:
    (centres, radii)."""
    a = spacing * math.sqrt(2.0)
    n = int(math.ceil(radius / a)) + 1
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    grid = np.array([(i, j, k) for i in range(-n, n + 1) for j in range(-n, n + 1) for k in range(-n, n + 1)], float)
    pts = ((grid[:, None, :] + basis[None]) * a).reshape(-1, 3)
    pts = pts[np.linalg.norm(pts, axis=1) <= radius]
    rng = np.random.default_rng(seed)
    centres = pts + rng.uniform(-jitter, jitter, pts.shape)
    return centres if radii is None else (centres, rng.uniform(radii[0], radii[1], len(pts)))
