# SPDX-License-Identifier: GPL-2.0-only
"""Agglomerates packed to a target porosity by collective rearrangement.

The paper (Chen et al. 2022, sec. 3.3) builds its agglomerate with the
collective rearrangement technique of Labra and Onate: spheres with a
truncated Gaussian size distribution are inserted at random, at low density,
into a spherical mould; their overlaps are then relaxed iteratively until the
assembly reaches the target porosity with an acceptably small maximum overlap.

This module does the same, reproducibly from a seed:

1. Draw the diameters from a Gaussian truncated to ``[d_min, d_max]``
   (:func:`scipy.stats.truncnorm`, seeded :class:`numpy.random.Generator`).
2. Fix two of (mould diameter, particle count, porosity) and derive the
   third (:meth:`PackingParams.resolve`).  Porosity here is the mould's:
   ``1 - sum(particle volumes) / mould volume``, with every particle inside
   the mould (up to the overlap bound).
3. Insert every centre at random inside the mould with all radii shrunk so
   that the solid fraction is low (``insert_solid_fraction``, 0.2 by default).
4. Grow the radii back to full size in ``growth_steps`` stages.  After each
   stage relax the overlaps: minimise the overlap energy
   ``sum(max(0, Ri + Rj - |xi - xj|)**2) + sum(max(0, |xi| + Ri - Rm)**2)``
   with L-BFGS.  Its gradient is the vector sum of the overlap-removal
   displacements of every particle, evaluated for all pairs at once
   (vectorised numpy) on a :class:`scipy.spatial.cKDTree` pair list with a
   Verlet skin.  L-BFGS is this projection scheme with a step length and
   curvature memory chosen for it, so it converges in tens of iterations
   where a plain Jacobi sweep needs thousands.
5. At full size, relax until the largest overlap (particle-particle or
   particle-mould) is below ``target_overlap``; fail with a clear message if
   it cannot get below ``max_overlap`` (a porosity below what random packing
   in this mould can reach).

Lengths are in metres.  The paper's case (N = 4104, porosity 0.43) packs in
a few seconds and puts the mould at about 29.05 mm: 4104 spheres of mean
diameter 1.5 mm fill a 30 mm sphere only to porosity ~0.485.

The mould is a sphere (the paper's), a cylinder or a box, centred at the
origin (the cylinder's axis along z); see :class:`Mould`.  The wall term of
the energy is then, per particle, the squared overlaps with the curved wall
and the two end faces (cylinder) or with each face (box), and porosity is
the mould's porosity for every shape.  The sphere's arithmetic is kept
apart, so a spherical packing does not depend on the other shapes' code.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats
from scipy.spatial import cKDTree

__all__ = [
    "PackingParams",
    "Packing",
    "Mould",
    "SHAPES",
    "pack",
    "coordination",
    "bond_pairs",
    "overlap_stats",
    "draw_diameters",
]

#: Defaults used when fewer than two of (N, porosity, mould diameter) are given.
DEFAULT_N = 4104
DEFAULT_POROSITY = 0.43

#: Mould shapes :func:`pack` makes; ``"file"`` marks a packing read from a file
#: (:mod:`tbbm.packing_io`), which has params but cannot be packed.
SHAPES = ("sphere", "cylinder", "box")
FILE_SHAPE = "file"
#: The PackingParams fields that size each shape's mould.
DIMENSIONS = {
    "sphere": ("mould_diameter",),
    "cylinder": ("mould_diameter", "mould_height"),
    "box": ("mould_lx", "mould_ly", "mould_lz"),
    FILE_SHAPE: ("mould_diameter",),
}
_ALL_DIMENSIONS = ("mould_diameter", "mould_height", "mould_lx", "mould_ly", "mould_lz")

#: Seeds are 32-bit positive integers: ``create_tbbm_bonds ... seed`` reads them with LAMMPS'
#: ``inumeric`` (an ``int``) and refuses 0 and negatives; the packing uses the same rule so that
#: one seed works for both (``tbbm pack`` and ``tbbm impact`` alike).
SEED_MAX = 2**31 - 1


def check_seed(seed, name: str = "seed") -> None:
    """Raise ``ValueError`` unless `seed` is an integer in [1, SEED_MAX] (`name` starts the message)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 1 <= seed <= SEED_MAX:
        raise ValueError(f"{name} must be an integer in [1, {SEED_MAX}] (create_tbbm_bonds reads a "
                         f"positive 32-bit integer), got {seed}")


@dataclass
class PackingParams:
    """What to pack.  Give at most two of ``n_particles``, ``porosity`` and
    the mould's size; the third is derived.  Missing ones are filled with
    the paper's values (porosity 0.43 first, then N = 4104), so
    ``PackingParams()`` is the paper's agglomerate and
    ``PackingParams(mould_diameter=0.03)`` is a 30 mm mould at porosity 0.43.

    ``shape`` is the mould: ``"sphere"`` (size: ``mould_diameter``),
    ``"cylinder"`` (axis along z; size: ``mould_diameter`` and
    ``mould_height``; one of them alone stands for both, a cylinder as tall
    as it is wide) or ``"box"`` (size: the edges ``mould_lx``, ``mould_ly``,
    ``mould_lz``, all three or none).  Without a size the count and the
    porosity give the mould's volume and the shape is the square one: a
    cylinder of height = diameter, a cube.  ``"file"`` marks the params of
    a packing read from a file (:func:`tbbm.packing_io.load_packing`);
    :func:`pack` refuses it.

    Lengths in metres.  ``max_overlap`` and ``target_overlap`` are fractions
    of ``d_mean``.
    """

    n_particles: int | None = None
    porosity: float | None = None
    mould_diameter: float | None = None
    d_mean: float = 1.5e-3
    d_sd: float = 0.05e-3
    d_min: float = 1.4e-3
    d_max: float = 1.7e-3
    seed: int = 12345
    max_overlap: float = 0.01
    target_overlap: float = 0.001
    insert_solid_fraction: float = 0.2
    growth_steps: int = 6
    stage_iterations: int = 60
    max_iterations: int = 5000
    shape: str = "sphere"
    mould_height: float | None = None
    mould_lx: float | None = None
    mould_ly: float | None = None
    mould_lz: float | None = None

    def __post_init__(self) -> None:
        if self.shape not in SHAPES + (FILE_SHAPE,):
            raise ValueError(
                f"PackingParams: shape must be one of {', '.join(SHAPES)}, got {self.shape!r}"
            )
        own = DIMENSIONS[self.shape]
        for name in _ALL_DIMENSIONS:
            if getattr(self, name) is not None and name not in own:
                raise ValueError(
                    f"PackingParams: {name} does not size a {self.shape} mould (its size: "
                    f"{', '.join(own)}), got {name} = {getattr(self, name)}"
                )
        given = [v is not None for v in (self.n_particles, self.porosity, self._size_given())]
        if sum(given) == 3:
            if self.shape in ("sphere", FILE_SHAPE):
                raise ValueError(
                    "PackingParams: give at most two of n_particles, porosity, mould_diameter "
                    "(the third is derived)"
                )
            raise ValueError(
                f"PackingParams: give at most two of n_particles, porosity and the {self.shape}'s "
                f"size ({', '.join(own)}); the third is derived"
            )
        if self.n_particles is not None and int(self.n_particles) < 1:
            raise ValueError(f"PackingParams: n_particles must be >= 1, got {self.n_particles}")
        if self.porosity is not None and not (0.0 < self.porosity < 1.0):
            raise ValueError(f"PackingParams: porosity must be in (0, 1), got {self.porosity}")
        for name in own:
            v = getattr(self, name)
            if v is not None and not 0 < v < math.inf:
                raise ValueError(f"PackingParams: {name} must be finite and > 0 m, got {v}")
        have = [k for k in own if getattr(self, k) is not None]
        if self.shape == "box" and 0 < len(have) < 3:
            raise ValueError(
                f"PackingParams: a box mould needs all of mould_lx, mould_ly, mould_lz or none, "
                f"got {' and '.join(have)} only"
            )
        check_seed(self.seed, "PackingParams: seed")
        if not (0 < self.d_min <= self.d_mean <= self.d_max):
            raise ValueError(
                "PackingParams: need 0 < d_min <= d_mean <= d_max, got "
                f"{self.d_min}, {self.d_mean}, {self.d_max}"
            )
        if self.d_sd < 0:
            raise ValueError(f"PackingParams: d_sd must be >= 0, got {self.d_sd}")
        if not (0 < self.target_overlap <= self.max_overlap):
            raise ValueError(
                "PackingParams: need 0 < target_overlap <= max_overlap, got "
                f"{self.target_overlap}, {self.max_overlap}"
            )
        if not (0 < self.insert_solid_fraction < 1):
            raise ValueError(
                "PackingParams: insert_solid_fraction must be in (0, 1), got "
                f"{self.insert_solid_fraction}"
            )
        if self.growth_steps < 1 or self.stage_iterations < 1 or self.max_iterations < 1:
            raise ValueError("PackingParams: growth_steps, stage_iterations, max_iterations >= 1")

    def _size_given(self) -> bool | None:
        """True if any dimension of the mould is given, else None (for counting what is fixed)."""
        return True if any(getattr(self, k) is not None for k in DIMENSIONS[self.shape]) else None

    def mould(self) -> "Mould | None":
        """The mould as given (a cylinder's missing dimension equal to the other), or None
        when its size is to be derived from the count and the porosity."""
        if not self._size_given():
            return None
        if self.shape == "cylinder":
            d = self.mould_diameter if self.mould_diameter is not None else self.mould_height
            h = self.mould_height if self.mould_height is not None else self.mould_diameter
            return Mould("cylinder", (float(d), float(h)))
        return Mould(self.shape, tuple(float(getattr(self, k)) for k in DIMENSIONS[self.shape]))

    def fixed(self) -> tuple[int | None, float | None, float | None]:
        """(n_particles, porosity, mould size) with defaults filled in so
        that exactly two are set.  The size is ``mould_diameter`` for the
        sphere and the mould's volume (m^3) for the other shapes."""
        n, phi = self.n_particles, self.porosity
        if self.shape in ("sphere", FILE_SHAPE):
            size = self.mould_diameter
        else:
            m = self.mould()
            size = None if m is None else m.volume
        if sum(v is not None for v in (n, phi, size)) < 2 and phi is None:
            phi = DEFAULT_POROSITY
        if sum(v is not None for v in (n, phi, size)) < 2 and n is None:
            n = DEFAULT_N
        return (None if n is None else int(n)), phi, size

    def expected_count(self) -> int:
        """The particle count, or (mould and porosity given) its estimate from d_mean."""
        n, phi, size = self.fixed()
        if n is not None:
            return n
        if self.shape in ("sphere", FILE_SHAPE):
            return max(1, round((1.0 - phi) * (size / self.d_mean) ** 3))
        return max(1, round((1.0 - phi) * size / (math.pi / 6.0 * self.d_mean**3)))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Mould:
    """A mould centred at the origin, lengths in metres: ``"sphere"``
    (dims: diameter), ``"cylinder"`` (diameter, height; axis along z) or
    ``"box"`` (lx, ly, lz).  ``"file"`` (dims: diameter) is the sphere about
    a read packing's centroid that holds every particle."""

    shape: str
    dims: tuple[float, ...]

    NAMES = {"sphere": ("diameter",), "cylinder": ("diameter", "height"), "box": ("lx", "ly", "lz"),
             FILE_SHAPE: ("diameter",)}

    @property
    def volume(self) -> float:
        if self.shape == "cylinder":
            d, h = self.dims
            return math.pi / 4.0 * d * d * h
        if self.shape == "box":
            return float(np.prod(self.dims))
        return math.pi * self.dims[0] ** 3 / 6.0

    @property
    def equivalent_diameter(self) -> float:
        """The diameter of the sphere of the mould's volume (the sphere's own diameter)."""
        if self.shape in ("sphere", FILE_SHAPE):
            return self.dims[0]
        return (6.0 * self.volume / math.pi) ** (1.0 / 3.0)

    @property
    def bounding_diameter(self) -> float:
        """The diameter of the smallest sphere about the origin that holds the mould."""
        return float(math.sqrt(sum(v * v for v in self.dims)))

    def to_dict(self) -> dict:
        return {"shape": self.shape, **dict(zip(self.NAMES[self.shape], self.dims))}

    @classmethod
    def from_dict(cls, d: dict) -> "Mould":
        return cls(d["shape"], tuple(float(d[k]) for k in cls.NAMES[d["shape"]]))

    def describe(self) -> str:
        """e.g. ``cylinder, diameter 10.000 mm, height 20.000 mm``."""
        dims = ", ".join(f"{k} {v * 1e3:.3f} mm" for k, v in zip(self.NAMES[self.shape], self.dims))
        return f"{'bounding sphere' if self.shape == FILE_SHAPE else self.shape}, {dims}"

    @staticmethod
    def of_volume(shape: str, volume: float) -> "Mould":
        """The square mould of `shape` with this volume: a cylinder as tall as wide, a cube."""
        if shape == "cylinder":
            d = (4.0 * volume / math.pi) ** (1.0 / 3.0)
            return Mould("cylinder", (d, d))
        if shape == "box":
            a = volume ** (1.0 / 3.0)
            return Mould("box", (a, a, a))
        return Mould(shape, ((6.0 * volume / math.pi) ** (1.0 / 3.0),))


#: Peak memory of :func:`pack` per particle (measured: 1.0 kB/particle from
#: 8,000 to 32,000 particles; positions, gradient, the L-BFGS history of 10
#: pairs, the pair list and the k-d tree), with a margin
BYTES_PER_PARTICLE = 1200


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (MemAvailable of
    /proc/meminfo), or None where the system does not say."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def check_memory(p: PackingParams, available: int | None = None) -> None:
    """Refuse a packing that cannot fit in memory, before anything is drawn."""
    available = available_memory() if available is None else available
    n = p.expected_count()
    need = n * BYTES_PER_PARTICLE
    if available is not None and need > available:
        raise MemoryError(
            f"pack: {n:,} particles need about {need / 2**30:.1f} GiB of memory "
            f"({BYTES_PER_PARTICLE} bytes each) and {available / 2**30:.1f} GiB is available; "
            "pack fewer particles (or on a larger machine)"
        )


@dataclass
class Packing:
    """A packed agglomerate, centred at the origin.

    ``positions`` (N, 3) and ``radii`` (N,) in metres.  ``porosity`` is the
    mould porosity ``1 - sum(4/3 pi R^3) / V_mould`` (the sphere's
    ``V_mould = pi D^3 / 6``).  ``max_overlap`` is the largest
    particle-particle or particle-mould overlap (m); ``mean_overlap`` the
    mean over the overlapping particle pairs (m, 0 if none).

    ``mould`` is the mould as :meth:`Mould.to_dict` (empty: the sphere of
    ``mould_diameter``).  ``mould_diameter`` is the sphere's diameter, and
    for the other shapes the diameter of the smallest sphere about the
    origin that holds the mould (for a packing read from a file: the sphere
    about its centroid that holds every particle), so that it always
    bounds the agglomerate.  :attr:`size` is the characteristic size.
    """

    positions: np.ndarray
    radii: np.ndarray
    params: PackingParams
    porosity: float
    max_overlap: float
    mean_overlap: float
    method: str
    mould_diameter: float
    n_overlapping: int = 0
    iterations: int = 0
    elapsed_s: float = 0.0
    info: dict = field(default_factory=dict)
    mould: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.radii.shape[0])

    @property
    def shape(self) -> str:
        return self.mould.get("shape", self.params.shape)

    def mould_shape(self) -> Mould:
        """The mould as a :class:`Mould` (the sphere of ``mould_diameter`` if none is stored)."""
        if self.mould:
            return Mould.from_dict(self.mould)
        return Mould(self.params.shape if self.params.shape == FILE_SHAPE else "sphere",
                     (float(self.mould_diameter),))

    @property
    def size(self) -> float:
        """The agglomerate's characteristic size (m): the sphere's diameter (for a packing read
        from a file, its bounding sphere's); for a cylinder or a box the diameter of the sphere
        of the mould's volume."""
        return float(self.mould_shape().equivalent_diameter)

    @property
    def diameters(self) -> np.ndarray:
        return 2.0 * self.radii

    def mass(self, density: float = 2650.0) -> float:
        """Total particle mass (kg) at the given density (kg/m^3)."""
        return float(density * 4.0 / 3.0 * math.pi * np.sum(self.radii**3))

    def summary(self) -> str:
        d = self.params.d_mean
        where = (f"mould diameter = {self.mould_diameter * 1e3:.3f} mm" if self.shape == "sphere"
                 else f"mould {self.mould_shape().describe()}")
        return (
            f"N = {self.n}, {where}, "
            f"porosity = {self.porosity:.4f}, max overlap = {self.max_overlap / d:.2e} d_mean, "
            f"mean overlap = {self.mean_overlap / d:.2e} d_mean "
            f"({self.n_overlapping} overlapping pairs), {self.iterations} iterations, "
            f"{self.elapsed_s:.2f} s [{self.method}]"
        )

    # -- persistence (used by bench/ for its cache) ---------------------------------
    def save(self, path: str | Path) -> None:
        """Save as a compressed .npz (positions, radii, scalar results, params)."""
        import json

        np.savez_compressed(
            Path(path),
            positions=self.positions,
            radii=self.radii,
            meta=np.array(
                json.dumps(
                    {
                        "params": self.params.to_dict(),
                        "porosity": self.porosity,
                        "max_overlap": self.max_overlap,
                        "mean_overlap": self.mean_overlap,
                        "method": self.method,
                        "mould_diameter": self.mould_diameter,
                        "n_overlapping": self.n_overlapping,
                        "iterations": self.iterations,
                        "elapsed_s": self.elapsed_s,
                        "info": self.info,
                        "mould": self.mould,
                    }
                )
            ),
        )

    @classmethod
    def load(cls, path: str | Path) -> "Packing":
        import json

        with np.load(Path(path), allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            pos = np.array(z["positions"], dtype=np.float64)
            rad = np.array(z["radii"], dtype=np.float64)
        meta["params"] = PackingParams(**meta["params"])
        return cls(positions=pos, radii=rad, **meta)


# ----------------------------------------------------------------------------------
# size distribution
# ----------------------------------------------------------------------------------
def draw_diameters(rng: np.random.Generator, n: int, p: PackingParams) -> np.ndarray:
    """n diameters (m) from a Gaussian(d_mean, d_sd) truncated to [d_min, d_max]."""
    if p.d_sd == 0.0:
        return np.full(n, p.d_mean)
    a = (p.d_min - p.d_mean) / p.d_sd
    b = (p.d_max - p.d_mean) / p.d_sd
    return stats.truncnorm.rvs(a, b, loc=p.d_mean, scale=p.d_sd, size=n, random_state=rng)


def _sphere_volume(r):
    return 4.0 / 3.0 * math.pi * np.asarray(r) ** 3


def _resolve_sizes(rng: np.random.Generator, p: PackingParams):
    """Draw the diameters and return (diameters, mould diameter) for the two
    quantities fixed by the user (the diameter of the sphere holding the
    mould, for the other shapes)."""
    d, mould = _resolve_mould(rng, p)
    return d, (mould.dims[0] if mould.shape == "sphere" else mould.bounding_diameter)


def _resolve_mould(rng: np.random.Generator, p: PackingParams) -> tuple[np.ndarray, Mould]:
    """Draw the diameters and return (diameters, mould) for the two quantities
    fixed by the user."""
    if p.shape not in SHAPES:
        raise ValueError(f"pack: shape {p.shape!r} is a packing read from a file and cannot be packed; "
                         f"give one of {', '.join(SHAPES)}")
    n, phi, size = p.fixed()
    sphere = p.shape == "sphere"
    if n is not None:
        d = draw_diameters(rng, n, p)
        if size is None:  # N and porosity fixed: the mould follows
            vs = float(np.sum(_sphere_volume(d / 2)))
            if sphere:
                dm = (6.0 * vs / (math.pi * (1.0 - phi))) ** (1.0 / 3.0)
                return d, Mould("sphere", (float(dm),))
            return d, Mould.of_volume(p.shape, vs / (1.0 - phi))
        return d, (Mould("sphere", (float(size),)) if sphere else p.mould())
    # mould and porosity fixed: draw until the solid volume is reached
    if sphere:
        dm = size
        v_target = (1.0 - phi) * math.pi * dm**3 / 6.0
        mould = Mould("sphere", (float(dm),))
    else:
        mould = p.mould()
        v_target = (1.0 - phi) * mould.volume
    v_mean = math.pi / 6.0 * p.d_mean**3
    chunk = max(64, int(1.2 * v_target / v_mean) + 64)
    d = np.empty(0)
    while True:
        d = np.concatenate([d, draw_diameters(rng, chunk, p)])
        cum = np.cumsum(_sphere_volume(d / 2))
        if cum[-1] >= v_target:
            break
    k = int(np.searchsorted(cum, v_target))  # cum[k] >= v_target > cum[k-1]
    if k > 0 and abs(cum[k - 1] - v_target) <= abs(cum[k] - v_target):
        k -= 1
    return d[: k + 1], mould


# ----------------------------------------------------------------------------------
# overlap energy, its gradient, and the pair list it needs
# ----------------------------------------------------------------------------------
class _Walls:
    """The faces of a cylinder or a box mould as half-sizes (the units of the
    positions): cylinder (radius, half height), box (half edges).  The wall
    overlaps of a particle of radius s R at x are, cylinder:
    sqrt(x^2 + y^2) + s R - Rc and |z| + s R - H/2; box: |x_k| + s R - L_k/2
    for each axis k (only the face it is nearer can be reached, since every
    particle is smaller than the box)."""

    def __init__(self, shape: str, half: tuple[float, ...]):
        self.shape = shape
        self.half = half

    def overlaps(self, x: np.ndarray, sr: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, slice]]:
        """[(overlap (N,), d overlap / d x on the axes of `axes` (N, k), axes)] per wall term."""
        if self.shape == "cylinder":
            rc, hz = self.half
            rho = np.sqrt(np.einsum("ij,ij->i", x[:, :2], x[:, :2]))
            return [(rho + sr - rc, x[:, :2] / np.maximum(rho, 1e-12)[:, None], slice(0, 2)),
                    (np.abs(x[:, 2]) + sr - hz, np.sign(x[:, 2:3]), slice(2, 3))]
        return [(np.abs(x[:, k]) + sr - self.half[k], np.sign(x[:, k:k + 1]), slice(k, k + 1))
                for k in range(3)]

    def reach(self, x: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Each particle's largest wall overlap (negative: clear of every wall)."""
        return np.max(np.column_stack([w for w, _, _ in self.overlaps(x, r)]), axis=1)

    def insert(self, rng: np.random.Generator, inset: np.ndarray) -> np.ndarray:
        """One uniform random point per particle in the mould shrunk by inset[i] on every side."""
        n = inset.shape[0]
        u = rng.random((n, 3))
        if self.shape == "cylinder":
            rc, hz = self.half
            rho = np.maximum(rc - inset, 0.0) * np.sqrt(u[:, 0])
            th = 2.0 * math.pi * u[:, 1]
            z = np.maximum(hz - inset, 0.0) * (2.0 * u[:, 2] - 1.0)
            return np.column_stack([rho * np.cos(th), rho * np.sin(th), z])
        lim = np.maximum(np.asarray(self.half)[None, :] - inset[:, None], 0.0)
        return lim * (2.0 * u - 1.0)

    def pull_in(self, y: np.ndarray, r: np.ndarray) -> np.ndarray:
        """y with every particle moved onto the nearest point where it touches no wall."""
        if self.shape == "cylinder":
            rc, hz = self.half
            rho = np.linalg.norm(y[:, :2], axis=1)
            limit = np.maximum(rc - r, 0.0)
            out = rho > limit
            y[out, :2] *= (limit[out] / rho[out])[:, None]
            lz = np.maximum(hz - r, 0.0)
            y[:, 2] = np.clip(y[:, 2], -lz, lz)
            return y
        lim = np.maximum(np.asarray(self.half)[None, :] - r[:, None], 0.0)
        return np.clip(y, -lim, lim)


class _OverlapEnergy:
    """E = sum_pairs h(delta_ij)^2 + sum_i h(w_i)^2 in units of d_mean, with
    h(x) = max(x, 0); delta_ij = s (Ri + Rj) - |xi - xj|, w_i = |xi| + s Ri - Rm
    for the sphere (for the other shapes one w per wall, :class:`_Walls`).
    The pair list is a cKDTree list with a Verlet skin, rebuilt whenever some
    particle has moved more than half the skin since the last build, so the
    energy is always exact."""

    def __init__(self, radii: np.ndarray, mould_radius: float, skin: float = 0.25,
                 walls: _Walls | None = None):
        self.r = radii
        self.rm = mould_radius
        self.walls = walls
        self.skin = skin
        self.scale = 1.0
        self.x_ref: np.ndarray | None = None
        self.i = self.j = None
        self.rsum = None
        self.n_builds = 0
        self.n_evals = 0
        self.last_max = math.inf

    def set_scale(self, s: float) -> None:
        self.scale = s
        self.x_ref = None

    def _update_pairs(self, x: np.ndarray) -> None:
        if self.x_ref is not None:
            disp2 = np.max(np.einsum("ij,ij->i", x - self.x_ref, x - self.x_ref))
            if disp2 <= (0.5 * self.skin) ** 2:
                return
        cut = 2.0 * self.scale * float(self.r.max()) + self.skin
        pairs = cKDTree(x).query_pairs(cut, output_type="ndarray")
        self.i = pairs[:, 0].astype(np.intp)
        self.j = pairs[:, 1].astype(np.intp)
        self.rsum = self.r[self.i] + self.r[self.j]
        self.x_ref = x.copy()
        self.n_builds += 1

    def __call__(self, flat: np.ndarray):
        self.n_evals += 1
        x = flat.reshape(-1, 3)
        n = x.shape[0]
        self._update_pairs(x)
        s = self.scale
        g = np.zeros_like(x)
        e = 0.0
        mx = 0.0
        # particle-particle
        if self.i.size:
            dx = x[self.i] - x[self.j]
            dist = np.sqrt(np.einsum("ij,ij->i", dx, dx))
            delta = s * self.rsum - dist
            m = delta > 0.0
            if np.any(m):
                dm = delta[m]
                e += _dot(dm, dm)
                mx = float(dm.max())
                # dE/dxi = -2 delta (xi - xj)/|xi - xj|
                f = dx[m] * (-2.0 * dm / np.maximum(dist[m], 1e-12))[:, None]
                im, jm = self.i[m], self.j[m]
                for k in range(3):
                    g[:, k] += np.bincount(im, weights=f[:, k], minlength=n)
                    g[:, k] -= np.bincount(jm, weights=f[:, k], minlength=n)
        # particle-mould
        if self.walls is not None:
            for w, dw, axes in self.walls.overlaps(x, s * self.r):
                m = w > 0.0
                if np.any(m):
                    wm = w[m]
                    e += _dot(wm, wm)
                    mx = max(mx, float(wm.max()))
                    g[m, axes] += dw[m] * (2.0 * wm)[:, None]
            self.last_max = mx
            return e, g.ravel()
        rad = np.sqrt(np.einsum("ij,ij->i", x, x))
        w = rad + s * self.r - self.rm
        m = w > 0.0
        if np.any(m):
            wm = w[m]
            e += _dot(wm, wm)
            mx = max(mx, float(wm.max()))
            g[m] += x[m] * (2.0 * wm / np.maximum(rad[m], 1e-12))[:, None]
        self.last_max = mx
        return e, g.ravel()


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    # einsum, not BLAS: a threaded BLAS ddot spins badly on a busy machine
    return float(np.einsum("i,i->", a, b))


def _random_in_ball(rng: np.random.Generator, limit: np.ndarray) -> np.ndarray:
    """One uniform random point in the ball of radius limit[i], for each i."""
    n = limit.shape[0]
    v = rng.standard_normal((n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    u = rng.random(n) ** (1.0 / 3.0)
    return v * (u * limit)[:, None]


SHAKES = 20
SHAKE_KICK = 0.2
SHAKE_WITHIN = 5.0


def _shake(rng: np.random.Generator, x: np.ndarray, r: np.ndarray, rm: float,
           walls: _Walls | None = None) -> np.ndarray:
    """x with every particle kicked by a Gaussian of SHAKE_KICK d_mean per
    axis, pulled back inside the mould (units of d_mean)."""
    y = x + SHAKE_KICK * rng.standard_normal(x.shape)
    if walls is not None:
        return walls.pull_in(y, r)
    dist = np.linalg.norm(y, axis=1)
    limit = np.maximum(rm - r, 0.0)
    out = dist > limit
    y[out] *= (limit[out] / dist[out])[:, None]
    return y


def _lbfgs(fun, x0, maxiter, stop, m=10, max_step=0.2):
    """Minimise fun (returning (f, grad)) by L-BFGS with an Armijo backtracking
    line search, from x0, for at most maxiter iterations or until stop() is
    true.  Steps are capped so that no particle moves more than max_step
    (units of d_mean) at once.  Returns (x, iterations).

    A small numpy implementation instead of scipy's L-BFGS-B: the bound
    handling there costs more than the energy itself for 10^4 particles, and
    its threaded BLAS calls slow down badly on a busy machine."""
    x = x0.copy()
    f, g = fun(x)
    hist: list[tuple[np.ndarray, np.ndarray, float]] = []
    nit = 0
    while nit < maxiter and not stop():
        q = -g
        alphas = []
        for s_k, y_k, rho in reversed(hist):
            a = rho * _dot(s_k, q)
            q = q - a * y_k
            alphas.append(a)
        if hist:
            s_k, y_k, _ = hist[-1]
            q *= _dot(s_k, y_k) / _dot(y_k, y_k)
        for (s_k, y_k, rho), a in zip(hist, reversed(alphas)):
            b = rho * _dot(y_k, q)
            q = q + (a - b) * s_k
        d = q
        gd = _dot(g, d)
        if not hist or gd >= 0.0:  # first step, or not a descent direction: steepest descent
            hist.clear()
            d = -g
            gd = -_dot(g, g)
        if gd == 0.0:
            break
        dmax = float(np.sqrt(np.max(np.einsum("ij,ij->i", d.reshape(-1, 3), d.reshape(-1, 3)))))
        step = min(1.0, max_step / dmax) if dmax > 0 else 1.0
        while True:
            xn = x + step * d
            fn, gn = fun(xn)
            if fn <= f + 1e-4 * step * gd:
                break
            step *= 0.5
            if step * dmax < 1e-14:
                return x, nit
        s_k = xn - x
        y_k = gn - g
        sy = _dot(s_k, y_k)
        if sy > 1e-12 * _dot(y_k, y_k):
            hist.append((s_k, y_k, 1.0 / sy))
            if len(hist) > m:
                hist.pop(0)
        x, f, g = xn, fn, gn
        nit += 1
    return x, nit


def overlap_stats(positions, radii, mould_diameter: float | None = None, *, mould: Mould | None = None):
    """(max overlap, mean overlap over overlapping pairs, n overlapping pairs)
    in the units of the input.  The mould overlap |x| + R - Rm counts in the
    maximum when ``mould_diameter`` is given; for a cylinder or a box mould
    give ``mould`` (its wall overlaps count alike)."""
    x = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    mx, mean, cnt = 0.0, 0.0, 0
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        delta = r[i] + r[j] - np.linalg.norm(x[i] - x[j], axis=1)
        pos = delta[delta > 0]
        cnt = int(pos.size)
        if cnt:
            mx, mean = float(pos.max()), float(pos.mean())
    if mould is not None and mould.shape in ("cylinder", "box"):
        w = _Walls(mould.shape, _half_sizes(mould, 1.0)).reach(x, r)
        mx = max(mx, float(w.max(initial=0.0)))
    elif mould is not None or mould_diameter is not None:
        w = np.linalg.norm(x, axis=1) + r - 0.5 * (mould.dims[0] if mould is not None else mould_diameter)
        mx = max(mx, float(w.max(initial=0.0)))
    return mx, mean, cnt


def _half_sizes(mould: Mould, unit: float) -> tuple[float, ...]:
    """A cylinder's (radius, half height) or a box's half edges, in units of `unit`."""
    return tuple(0.5 * v / unit for v in mould.dims)


# ----------------------------------------------------------------------------------
# the packer
# ----------------------------------------------------------------------------------
def pack(params: PackingParams | None = None, progress: bool = False, **overrides) -> Packing:
    """Pack an agglomerate in a spherical, cylindrical or box mould
    (``shape``).  ``pack()`` is the paper's (a sphere, N = 4104, porosity
    0.43); keyword overrides go to :class:`PackingParams`.
    ``progress=True`` shows a tqdm bar (quiet by default)."""
    if params is None:
        params = PackingParams(**overrides)
    elif overrides:
        params = dataclasses.replace(params, **overrides)
    p = params
    t0 = time.perf_counter()
    c0 = time.process_time()
    check_memory(p)
    rng = np.random.default_rng(p.seed)
    diam, mould = _resolve_mould(rng, p)
    sphere = mould.shape == "sphere"
    dm = mould.dims[0] if sphere else mould.bounding_diameter
    n = diam.shape[0]
    vs = float(np.sum(_sphere_volume(diam / 2)))
    vm = math.pi * dm**3 / 6.0 if sphere else mould.volume
    porosity = 1.0 - vs / vm
    if porosity <= 0.0:
        where = f"{dm * 1e3:.3f} mm mould" if sphere else f"mould ({mould.describe()})"
        raise ValueError(
            f"pack: {n} particles do not fit in a {where} (solid fraction "
            f"{vs / vm:.3f} >= 1)"
        )

    # dimensionless: lengths in units of d_mean
    L = p.d_mean
    r = 0.5 * diam / L
    rm = 0.5 * dm / L
    walls = None if sphere else _Walls(mould.shape, _half_sizes(mould, L))
    if sphere and 2.0 * r.max() > 2.0 * rm:
        raise ValueError(f"pack: mould diameter {dm} m is smaller than the largest particle")
    if not sphere and 2.0 * r.max() > 2.0 * min(walls.half):
        names = Mould.NAMES[mould.shape]
        k = int(np.argmin(mould.dims))
        raise ValueError(
            f"pack: the {mould.shape}'s {names[k]} {mould.dims[k]} m is smaller than the largest "
            f"particle ({float(diam.max())} m across)"
        )
    solid = 1.0 - porosity
    s0 = min(1.0, (p.insert_solid_fraction / solid) ** (1.0 / 3.0))
    if sphere:
        x = _random_in_ball(rng, np.maximum(rm - s0 * r, 0.0))
    else:
        x = walls.insert(rng, s0 * r)

    energy = _OverlapEnergy(r, rm, walls=walls)
    scales = [s0 + (1.0 - s0) * k / p.growth_steps for k in range(1, p.growth_steps + 1)]
    if s0 >= 1.0:
        scales = [1.0]
    goal = p.target_overlap
    bound = p.max_overlap
    iters = 0
    shakes = 0

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(scales), desc="packing", unit="stage")

    def _relax(x0, maxiter, stop_at):
        x1, nit = _lbfgs(energy, x0.ravel(), maxiter, lambda: energy.last_max <= stop_at)
        energy(x1)  # refresh last_max for the returned iterate
        return x1.reshape(-1, 3), nit

    for k, s in enumerate(scales):
        energy.set_scale(s)
        last = k == len(scales) - 1
        if not last:
            x, nit = _relax(x, p.stage_iterations, stop_at=goal * s)
            iters += nit
        else:
            # relax in chunks.  When a chunk no longer shrinks the largest
            # overlap the packing is jammed: small packings jam in a local
            # minimum at porosities they can reach, so shake the particles
            # (a random kick of SHAKE_KICK d_mean) up to SHAKES times, while the
            # largest overlap is within SHAKE_WITHIN x max_overlap; then give up
            # (the porosity is too low for this mould)
            prev = math.inf
            while iters < p.max_iterations:
                x, nit = _relax(x, min(200, p.max_iterations - iters), stop_at=goal)
                iters += nit
                if energy.last_max <= goal:
                    break
                if nit == 0 or energy.last_max > 0.8 * prev:
                    if shakes == SHAKES or energy.last_max > SHAKE_WITHIN * bound:
                        break
                    shakes += 1
                    x = _shake(rng, x, r, rm, walls)
                    prev = math.inf
                    continue
                prev = energy.last_max
        if bar is not None:
            bar.update(1)
            bar.set_postfix(scale=f"{s:.3f}", max_overlap=f"{energy.last_max:.1e}")
    if bar is not None:
        bar.close()

    positions = x * L
    radii = r * L
    if sphere:
        mx, mean, cnt = overlap_stats(positions, radii, dm)
    else:
        mx, mean, cnt = overlap_stats(positions, radii, mould=mould)
    if mx > bound * L * (1 + 1e-9):
        raise RuntimeError(
            f"pack: could not relax the overlaps below max_overlap = {bound} d_mean "
            f"(reached {mx / L:.3g} d_mean after {iters} iterations) at porosity "
            f"{porosity:.4f}: random packing in this mould cannot be that dense; "
            f"raise the porosity (or the mould {'diameter' if sphere else 'size'}), "
            "or raise max_iterations"
        )
    if sphere:
        core = _core_porosity(positions, radii, dm, depth=2.0 * p.d_mean)
    else:
        core = _core_porosity_walls(positions, radii, mould, depth=2.0 * p.d_mean)
    elapsed = time.perf_counter() - t0
    return Packing(
        positions=positions,
        radii=radii,
        params=p,
        porosity=float(porosity),
        max_overlap=mx,
        mean_overlap=mean,
        method=(
            f"collective rearrangement: random insertion at solid fraction "
            f"{s0**3 * solid:.2f}, {len(scales)} growth stages, L-BFGS overlap relaxation "
            "on a cKDTree pair list"
        ),
        mould_diameter=float(dm),
        n_overlapping=cnt,
        iterations=iters,
        elapsed_s=elapsed,
        info={
            "cpu_s": time.process_time() - c0,
            "pair_list_builds": energy.n_builds,
            "shakes": shakes,
            "energy_evaluations": energy.n_evals,
            "core_porosity": core,
            "d_mean_drawn": float(diam.mean()),
            "d_sd_drawn": float(diam.std()),
        },
        mould=mould.to_dict(),
    )


def _core_porosity(positions, radii, mould_diameter, depth, n_samples=50_000, seed=0):
    """Porosity of the sphere of radius Rm - depth (away from the mould wall),
    by Monte Carlo sampling (for information: the wall layer is looser)."""
    rc = 0.5 * mould_diameter - depth
    if rc <= 0:
        return float("nan")
    rng = np.random.default_rng(seed)
    pts = _random_in_ball(rng, np.full(n_samples, rc))
    tree = cKDTree(positions)
    dist, idx = tree.query(pts, k=8)
    inside = np.any(dist <= radii[idx], axis=1)
    return float(1.0 - inside.mean())


def _core_porosity_walls(positions, radii, mould: Mould, depth, n_samples=50_000, seed=0):
    """Porosity of a cylinder or a box mould shrunk by `depth` on every side,
    by Monte Carlo sampling (nan if nothing is left)."""
    walls = _Walls(mould.shape, _half_sizes(mould, 1.0))
    if min(walls.half) - depth <= 0:
        return float("nan")
    rng = np.random.default_rng(seed)
    pts = walls.insert(rng, np.full(n_samples, depth))
    dist, idx = cKDTree(positions).query(pts, k=min(8, len(radii)))
    dist, idx = dist.reshape(n_samples, -1), idx.reshape(n_samples, -1)
    inside = np.any(dist <= radii[idx], axis=1)
    return float(1.0 - inside.mean())


# ----------------------------------------------------------------------------------
# bonds at a contact-radius multiplier
# ----------------------------------------------------------------------------------
def bond_pairs(packing: Packing, multiplier: float = 1.2) -> np.ndarray:
    """(M, 2) int array of index pairs i < j with |xi - xj| <= multiplier (Ri + Rj),
    sorted by (i, j)."""
    if multiplier <= 0:
        raise ValueError(f"bond_pairs: multiplier must be > 0, got {multiplier}")
    x, r = packing.positions, packing.radii
    pairs = cKDTree(x).query_pairs(2.0 * multiplier * float(r.max()), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    i, j = pairs[:, 0], pairs[:, 1]
    d = np.linalg.norm(x[i] - x[j], axis=1)
    keep = d <= multiplier * (r[i] + r[j])
    out = np.sort(pairs[keep], axis=1).astype(np.int64)
    order = np.lexsort((out[:, 1], out[:, 0]))
    return out[order]


def coordination(packing: Packing, multiplier: float = 1.2) -> tuple[int, float]:
    """(number of bonds, bonds per particle) at the contact-radius multiplier:
    pairs with |ri - rj| <= multiplier (Ri + Rj).  Bonds per particle is the
    coordination number 2 n_bonds / N (the paper's 8.5 for 17,414 bonds)."""
    nb = int(bond_pairs(packing, multiplier).shape[0])
    return nb, 2.0 * nb / packing.n


def report(packing: Packing, multiplier: float = 1.2) -> str:
    """A few lines on a packing: count and mould (shape, dimensions), porosity (bulk and away
    from the mould wall), the size distribution, overlaps and the bond count at the
    contact-radius multiplier."""
    d = packing.diameters
    nb, per = coordination(packing, multiplier)
    core = packing.info.get("core_porosity", float("nan"))
    mould = packing.mould_shape()
    if mould.shape == FILE_SHAPE:
        where = f"read from {packing.info.get('source', 'a file')}; {mould.describe()}"
        bulk = f"porosity: {packing.porosity:.4f} (of the bounding sphere)"
    else:
        where = f"mould {mould.describe()}"
        if mould.shape != "sphere":
            where += f" (size: volume-equivalent sphere {packing.size * 1e3:.3f} mm)"
        bulk = (f"porosity: {packing.porosity:.4f} (bulk), {core:.4f} "
                "(more than 2 mean diameters from the wall)")
    return "\n".join([
        f"particles: {packing.n}; {where}",
        bulk,
        f"diameters: mean {d.mean() * 1e3:.4f} mm, sd {d.std() * 1e3:.4f} mm, "
        f"min {d.min() * 1e3:.4f} mm, max {d.max() * 1e3:.4f} mm",
        f"overlaps: max {packing.max_overlap / packing.params.d_mean:.2e}, "
        f"mean {packing.mean_overlap / packing.params.d_mean:.2e} mean diameters",
        f"bonds at contact-radius multiplier {multiplier}: {nb} ({per:.2f} per particle)",
        f"method: {packing.method}; {packing.elapsed_s:.2f} s",
    ])
