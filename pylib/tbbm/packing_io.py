# SPDX-License-Identifier: GPL-2.0-only
"""Reading a packing made elsewhere, so that it can stand in for a packed agglomerate.

:func:`load_packing` reads

* a LAMMPS data file of ``atom_style sphere`` (or ``bpm/sphere``), as
  :func:`tbbm.lammps_data.read_data` reads it (diameters and positions; the
  densities and types are not kept), or
* a text table of ``x y z r`` per line, separated by whitespace or commas,
  ``#`` starting a comment; the first line may be a header naming the columns
  (``x y z r``, in any order, ``radius`` for ``r``, or ``d``/``diameter``
  for a diameter column),

scales it from ``units`` to metres and checks it before anything uses it
(each refusal a one-line ``ValueError`` naming the file, and the line where
there is one): particles present, values finite, radii > 0, no radius spread
suggesting mixed units (max/min > :data:`MAX_RADIUS_RATIO`), no radii that
look like millimetres read as metres (> :data:`MAX_RADIUS_M`), no duplicate
positions, no overlap above ``max_overlap`` x the smaller radius, and at most
``max_particles`` particles.

The :class:`~tbbm.packing.Packing` it returns has ``params.shape == "file"``;
its mould is the sphere about the particles' centroid that holds every
particle (``mould_diameter``, ``size`` and ``porosity`` refer to it).  The
positions are kept as read (not centred); ``info["centre"]`` is that centroid
and ``info["source"]`` the path.

:func:`save_table` writes a packing as such a table (``%.17g``: the round
trip is exact).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from .lammps_data import read_data
from .packing import FILE_SHAPE, Packing, PackingParams, overlap_stats

__all__ = ["load_packing", "save_table", "UNITS", "MAX_PARTICLES"]

#: Length units a file may be in, as metres per unit.
UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6}
#: More particles than this are refused unless ``max_particles`` is raised (or None).
MAX_PARTICLES = 2_000_000
#: A larger largest/smallest radius ratio suggests that two units are mixed.
MAX_RADIUS_RATIO = 100.0
#: A radius above this (m) in a file read as metres is most likely in millimetres.
MAX_RADIUS_M = 0.05
#: A radius below this (m) after scaling from mm, cm or um suggests a file in metres.
MIN_RADIUS_M = 1e-7
#: Default overlap bound: a fraction of the smaller radius of the pair.
MAX_OVERLAP = 0.05

_COLUMN_NAMES = {"x": "x", "y": "y", "z": "z", "r": "r", "radius": "r", "d": "d", "diameter": "d"}
_SPLIT = re.compile(r"[,\s]+")


def load_packing(path: str | Path, *, units: str = "m", max_overlap: float = MAX_OVERLAP,
                 max_particles: int | None = MAX_PARTICLES) -> Packing:
    """Read and check a packing from a LAMMPS data file or an ``x y z r`` table (see the
    module's notes); lengths in the file are in `units` (m, cm, mm, um).  `max_overlap` is
    the largest overlap accepted, as a fraction of the smaller radius of the pair;
    `max_particles` the largest count accepted (None: no limit)."""
    path = Path(path)
    if units not in UNITS:
        raise ValueError(f"load_packing: {path}: units must be one of {', '.join(UNITS)}, got {units!r}")
    if not 0 <= max_overlap < math.inf:
        raise ValueError(f"load_packing: max_overlap must be finite and >= 0, got {max_overlap}")
    text = path.read_text()
    if _is_data_file(text):
        x, r, lines = _read_data_file(path, text)
        fmt = "LAMMPS data file"
    else:
        x, r, lines = _read_table(path, text)
        fmt = "table"
    _check(path, x, r, lines, units, max_overlap, max_particles)
    scale = UNITS[units]
    if scale != 1.0:
        x, r = x * scale, r * scale
    return _as_packing(path, x, r, fmt, units, max_overlap)


def save_table(packing: Packing, path: str | Path) -> Path:
    """Write the packing's ``x y z r`` (m) as a table that :func:`load_packing` reads back
    bit for bit."""
    path = Path(path)
    rows = [f"{p[0]:.17g} {p[1]:.17g} {p[2]:.17g} {ri:.17g}" for p, ri in zip(packing.positions, packing.radii)]
    head = [f"# {packing.n} particles, lengths in m ({packing.shape} packing)", "x y z r"]
    path.write_text("\n".join(head + rows) + "\n")
    return path


# ----------------------------------------------------------------------------------
# the two formats
# ----------------------------------------------------------------------------------
def _is_data_file(text: str) -> bool:
    """A LAMMPS data file has an ``N atoms`` header line and an ``Atoms`` section."""
    head = re.search(r"^\s*\d+\s+atoms\s*(#.*)?$", text, re.MULTILINE)
    return head is not None and re.search(r"^\s*Atoms\b", text, re.MULTILINE) is not None


def _read_data_file(path: Path, text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions, radii, line number of each atom) from a LAMMPS data file."""
    try:
        d = read_data(path)
    except (ValueError, IndexError, KeyError) as exc:
        msg = str(exc).replace("\n", " ")
        raise ValueError(f"load_packing: {path}: not a readable LAMMPS data file of atom_style sphere "
                         f"({msg})") from None
    return d.positions, d.radii, _atom_lines(text, d.ids)


def _atom_lines(text: str, ids: np.ndarray) -> np.ndarray:
    """The line number (1-based) of each atom (in the order of `ids`) in the Atoms section."""
    all_lines = text.splitlines()
    start = next(k for k, ln in enumerate(all_lines) if ln.split("#", 1)[0].strip() == "Atoms")
    where: dict[int, int] = {}
    for k in range(start + 1, len(all_lines)):
        s = all_lines[k].split("#", 1)[0].strip()
        if not s:
            if where:
                break
            continue
        try:
            where[int(s.split()[0])] = k + 1
        except ValueError:
            break
    return np.array([where.get(int(i), 0) for i in ids], dtype=np.int64)


def _read_table(path: Path, text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions, radii, line number of each particle) from an ``x y z r`` table."""
    order = ("x", "y", "z", "r")
    rows: list[list[float]] = []
    lines: list[int] = []
    seen_data = False
    for k, raw in enumerate(text.splitlines(), start=1):
        s = raw.split("#", 1)[0].strip().strip(",")
        if not s:
            continue
        words = _SPLIT.split(s)
        try:
            vals = [float(w) for w in words]
        except ValueError:
            if seen_data:
                raise ValueError(f"load_packing: {path}:{k}: expected 4 numbers (x y z r), got {raw.strip()!r}") \
                    from None
            order = _header(path, k, words, raw)
            seen_data = True
            continue
        seen_data = True
        if len(vals) != 4:
            raise ValueError(f"load_packing: {path}:{k}: expected 4 numbers (x y z r), got {len(vals)}: "
                             f"{raw.strip()!r}")
        rows.append(vals)
        lines.append(k)
    if not rows:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64)
    a = np.array(rows, dtype=np.float64)
    col = {name: a[:, k] for k, name in enumerate(order)}
    r = col["r"] if "r" in col else 0.5 * col["d"]
    return np.column_stack([col["x"], col["y"], col["z"]]), r, np.array(lines, dtype=np.int64)


def _header(path: Path, k: int, words: list[str], raw: str) -> tuple[str, ...]:
    """The column order a header line names (x, y, z and r or d, in any order)."""
    names = tuple(_COLUMN_NAMES.get(w.lower(), "?") for w in words)
    if len(names) != 4 or sorted(names) not in (["r", "x", "y", "z"], ["d", "x", "y", "z"]):
        raise ValueError(f"load_packing: {path}:{k}: a header must name the 4 columns x, y, z and r "
                         f"(or radius, d, diameter), got {raw.strip()!r}")
    return names


# ----------------------------------------------------------------------------------
# checks
# ----------------------------------------------------------------------------------
def _check(path: Path, x: np.ndarray, r: np.ndarray, lines: np.ndarray, units: str, max_overlap: float,
           max_particles: int | None) -> None:
    """Refuse what cannot be a packing in `units` (lengths not yet scaled)."""
    n = r.shape[0]

    def at(i: int) -> str:
        return f"{path}:{lines[i]}" if lines[i] > 0 else f"{path} (particle {i + 1})"

    def pair(i: int, j: int) -> str:
        return f"lines {lines[i]} and {lines[j]}" if lines[i] > 0 and lines[j] > 0 else \
            f"particles {i + 1} and {j + 1}"
    if n == 0:
        raise ValueError(f"load_packing: {path}: no particles")
    if max_particles is not None and n > max_particles:
        raise ValueError(f"load_packing: {path}: {n:,} particles, more than the limit of {max_particles:,}; "
                         "raise max_particles to read it")
    bad = ~(np.all(np.isfinite(x), axis=1) & np.isfinite(r))
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ValueError(f"load_packing: {at(i)}: non-finite value (x y z r = {x[i, 0]} {x[i, 1]} {x[i, 2]} "
                         f"{r[i]}); {int(bad.sum())} such particle(s)")
    if np.any(r <= 0):
        i = int(np.argmax(r <= 0))
        raise ValueError(f"load_packing: {at(i)}: radius {r[i]} must be > 0 ({int(np.sum(r <= 0))} such "
                         "particle(s))")
    scale = UNITS[units]
    lo, hi = float(r.min()), float(r.max())
    if hi / lo > MAX_RADIUS_RATIO:
        raise ValueError(f"load_packing: {path}: radii from {lo * scale:g} to {hi * scale:g} m (largest/smallest "
                         f"= {hi / lo:.3g}, allowed up to {MAX_RADIUS_RATIO:g}): are two units mixed?")
    if hi * scale > MAX_RADIUS_M:
        hint = ("if the file is in mm, give --packing-units mm (units='mm')" if units == "m"
                else f"check the units (read as {units})")
        raise ValueError(f"load_packing: {path}: radii up to {hi * scale:g} m (allowed up to {MAX_RADIUS_M:g} m): "
                         f"{hint}")
    if hi * scale < MIN_RADIUS_M:
        raise ValueError(f"load_packing: {path}: radii up to {hi * scale:g} m after reading them in {units} "
                         f"(allowed from {MIN_RADIUS_M:g} m): if the file is in metres, give --packing-units m")
    tree = cKDTree(x)
    dup = tree.query_pairs(1e-9 * lo, output_type="ndarray")
    if len(dup):
        i, j = sorted(int(v) for v in dup[0])
        raise ValueError(f"load_packing: {path}: {pair(i, j)}: duplicate position "
                         f"({x[i, 0]:g}, {x[i, 1]:g}, {x[i, 2]:g}); {len(dup)} duplicate pair(s)")
    pairs = tree.query_pairs(2.0 * hi, output_type="ndarray")
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        rel = (r[i] + r[j] - np.linalg.norm(x[i] - x[j], axis=1)) / np.minimum(r[i], r[j])
        over = rel > max_overlap
        if np.any(over):
            w = int(np.argmax(rel))
            raise ValueError(f"load_packing: {path}: {int(over.sum())} overlap(s) larger than "
                             f"{100 * max_overlap:g} % of the smaller radius, the largest {100 * rel[w]:.3g} % "
                             f"({pair(int(i[w]), int(j[w]))}); relax the packing or raise max_overlap")


def _as_packing(path: Path, x: np.ndarray, r: np.ndarray, fmt: str, units: str, max_overlap: float) -> Packing:
    centre = x.mean(axis=0)
    dm = 2.0 * float(np.max(np.linalg.norm(x - centre, axis=1) + r))
    vs = float(np.sum(4.0 / 3.0 * math.pi * r**3))
    porosity = 1.0 - vs / (math.pi * dm**3 / 6.0)
    d = 2.0 * r
    d_min, d_max = float(d.min()), float(d.max())
    params = PackingParams(shape=FILE_SHAPE, n_particles=int(r.shape[0]), mould_diameter=dm,
                           d_mean=min(max(float(d.mean()), d_min), d_max), d_sd=float(d.std()),
                           d_min=d_min, d_max=d_max)
    mx, mean, cnt = overlap_stats(x, r)
    return Packing(
        positions=x,
        radii=r,
        params=params,
        porosity=porosity,
        max_overlap=mx,
        mean_overlap=mean,
        method=f"read from {path} ({fmt}, {units})",
        mould_diameter=dm,
        n_overlapping=cnt,
        info={"source": str(path), "format": fmt, "units": units, "centre": centre.tolist(),
              "max_overlap_accepted": max_overlap},
        mould={"shape": FILE_SHAPE, "diameter": dm},
    )
