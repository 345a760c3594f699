# SPDX-License-Identifier: GPL-2.0-only
"""LAMMPS data files for packed agglomerates: a writer and a small reader.

:func:`write_data` writes a :class:`tbbm.packing.Packing` (or plain arrays)
as a LAMMPS data file for

* ``atom_style sphere`` -- ``Atoms # sphere``: ``id type diameter density x y z``
  (what ``pair_style tbbm`` uses), or
* ``atom_style bpm/sphere`` -- ``Atoms # bpm/sphere``:
  ``id molecule-ID type diameter density x y z`` (LAMMPS' BPM peer), with
  an optional ``Bonds`` section and the header counts that
  ``create_bonds``/``read_data`` need (bond types, extra bonds/specials per atom).

Numbers are written with ``%.17g``, so a float64 survives the round trip
bit for bit.  The box encloses every sphere (centre +/- radius) plus a margin,
unless explicit bounds are given.

:func:`read_data` reads such a file back into numpy arrays; it also reads the
files LAMMPS' own ``write_data`` makes for these two styles (image flags,
``Velocities``, ``Bonds``; other sections are skipped).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

__all__ = ["write_data", "read_data", "DataFile", "ATOM_COLUMNS"]

#: Columns of the Atoms section, per supported atom style.
ATOM_COLUMNS = {
    "sphere": ("id", "type", "diameter", "density", "x", "y", "z"),
    "bpm/sphere": ("id", "molecule", "type", "diameter", "density", "x", "y", "z"),
}


def _g(v: float) -> str:
    return "%.17g" % v


def _box_from_margin(lo: np.ndarray, hi: np.ndarray, margin) -> np.ndarray:
    m = np.asarray(margin, dtype=float).ravel()
    if m.size == 1:
        mlo = mhi = np.full(3, m[0])
    elif m.size == 3:
        mlo = mhi = m
    elif m.size == 6:  # (xlo, xhi, ylo, yhi, zlo, zhi) margins
        mlo, mhi = m[0::2], m[1::2]
    else:
        raise ValueError(
            f"write_data: box_margin must be a number, 3 numbers or 6 numbers, got {margin!r}"
        )
    if np.any(mlo < 0) or np.any(mhi < 0):
        raise ValueError(f"write_data: box_margin must be >= 0, got {margin!r}")
    return np.column_stack([lo - mlo, hi + mhi])


def write_data(
    path: str | Path,
    packing=None,
    density: float | Sequence[float] = 2650.0,
    box_margin=None,
    box=None,
    atom_style: str = "sphere",
    *,
    positions=None,
    radii=None,
    atom_types=1,
    n_atom_types: int | None = None,
    molecule=1,
    bonds=None,
    bond_types: int | None = None,
    extra_bond_per_atom: int | None = None,
    extra_special_per_atom: int | None = None,
    title: str | None = None,
) -> dict:
    """Write a LAMMPS data file.

    ``packing`` is a :class:`~tbbm.packing.Packing`, or pass ``positions``
    (N, 3) and ``radii`` (N,) in metres.  ``density`` (kg/m^3) is one value
    or one per particle.

    Box: ``box`` = ((xlo, xhi), (ylo, yhi), (zlo, zhi)) explicitly, or the
    spheres' bounding box plus ``box_margin`` (one number, one per axis, or
    six: xlo, xhi, ylo, yhi, zlo, zhi margins; default: 2 x the largest
    diameter on every side).  An explicit box must contain every sphere.

    ``atom_style`` = ``"sphere"`` or ``"bpm/sphere"``.  For bpm/sphere,
    ``molecule`` (one ID or one per atom) fills the molecule column;
    ``bonds`` (M, 2) 0-based index pairs (optionally a third column of bond
    types) writes a Bonds section; ``bond_types``, ``extra_bond_per_atom``
    and ``extra_special_per_atom`` go into the header (bond types default
    to 1 for bpm/sphere so that ``create_bonds`` can be used).

    Returns a dict with the box (3, 2), the number of atoms and the total
    mass (kg).
    """
    if atom_style not in ATOM_COLUMNS:
        raise ValueError(
            f"write_data: atom_style must be one of {sorted(ATOM_COLUMNS)}, got {atom_style!r}"
        )
    if packing is not None:
        if positions is not None or radii is not None:
            raise ValueError("write_data: give a packing or positions/radii, not both")
        positions, radii = packing.positions, packing.radii
    if positions is None or radii is None:
        raise ValueError("write_data: need a packing or positions and radii")
    x = np.ascontiguousarray(positions, dtype=np.float64)
    r = np.ascontiguousarray(radii, dtype=np.float64)
    n = r.shape[0]
    if x.shape != (n, 3):
        raise ValueError(f"write_data: positions must be ({n}, 3), got {x.shape}")
    if n == 0:
        raise ValueError("write_data: no particles")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(r)) and np.all(r > 0)):
        raise ValueError("write_data: positions must be finite and radii finite and > 0")
    rho = np.broadcast_to(np.asarray(density, dtype=np.float64), (n,))
    if not np.all(rho > 0):
        raise ValueError("write_data: density must be > 0")
    types = np.broadcast_to(np.asarray(atom_types, dtype=np.int64), (n,))
    if np.any(types < 1):
        raise ValueError("write_data: atom types must be >= 1")
    ntypes = int(n_atom_types if n_atom_types is not None else types.max())
    if ntypes < types.max():
        raise ValueError(f"write_data: n_atom_types = {ntypes} < largest atom type {types.max()}")

    lo = np.min(x - r[:, None], axis=0)
    hi = np.max(x + r[:, None], axis=0)
    if box is not None:
        b = np.asarray(box, dtype=np.float64).reshape(3, 2)
        if np.any(b[:, 0] > lo) or np.any(b[:, 1] < hi):
            raise ValueError(
                "write_data: the box does not contain every sphere: box "
                f"{b.tolist()}, spheres span {np.column_stack([lo, hi]).tolist()}"
            )
    else:
        margin = 2.0 * 2.0 * float(r.max()) if box_margin is None else box_margin
        b = _box_from_margin(lo, hi, margin)

    bpm = atom_style == "bpm/sphere"
    if bonds is not None and not bpm:
        raise ValueError("write_data: a Bonds section needs atom_style bpm/sphere")
    if bpm:
        mol = np.broadcast_to(np.asarray(molecule, dtype=np.int64), (n,))
        if bond_types is None:
            bond_types = 1
    bond_arr = None
    if bonds is not None:
        bond_arr = np.asarray(bonds, dtype=np.int64)
        if bond_arr.ndim != 2 or bond_arr.shape[1] not in (2, 3):
            raise ValueError("write_data: bonds must be (M, 2) or (M, 3) (i, j[, type])")
        if bond_arr.size and (bond_arr[:, :2].min() < 0 or bond_arr[:, :2].max() >= n):
            raise ValueError("write_data: bond indices out of range (they are 0-based)")
        if bond_arr.shape[1] == 2:
            bond_arr = np.column_stack([bond_arr, np.ones(len(bond_arr), dtype=np.int64)])
        if bond_arr.size and bond_arr[:, 2].max() > bond_types:
            raise ValueError("write_data: a bond type exceeds bond_types")

    mass = float(np.sum(rho * 4.0 / 3.0 * math.pi * r**3))
    lines = []
    head = title or "LAMMPS data file written by tbbm.lammps_data"
    lines.append(head.replace("\n", " ") + f" (atom_style {atom_style}, SI units)")
    lines.append("")
    lines.append(f"{n} atoms")
    lines.append(f"{ntypes} atom types")
    if bpm:
        lines.append(f"{0 if bond_arr is None else len(bond_arr)} bonds")
        lines.append(f"{bond_types} bond types")
        if extra_bond_per_atom is not None:
            lines.append(f"{int(extra_bond_per_atom)} extra bond per atom")
        if extra_special_per_atom is not None:
            lines.append(f"{int(extra_special_per_atom)} extra special per atom")
    lines.append("")
    for k, ax in enumerate("xyz"):
        lines.append(f"{_g(b[k, 0])} {_g(b[k, 1])} {ax}lo {ax}hi")
    lines.append("")
    lines.append(f"Atoms # {atom_style}")
    lines.append("")
    ids = np.arange(1, n + 1)
    if bpm:
        body = [
            f"{i} {m} {t} {_g(2.0 * ri)} {_g(d)} {_g(p[0])} {_g(p[1])} {_g(p[2])}"
            for i, m, t, ri, d, p in zip(ids, mol, types, r, rho, x)
        ]
    else:
        body = [
            f"{i} {t} {_g(2.0 * ri)} {_g(d)} {_g(p[0])} {_g(p[1])} {_g(p[2])}"
            for i, t, ri, d, p in zip(ids, types, r, rho, x)
        ]
    lines.extend(body)
    if bond_arr is not None and len(bond_arr):
        lines.append("")
        lines.append("Bonds")
        lines.append("")
        lines.extend(
            f"{k} {t} {i + 1} {j + 1}"
            for k, (i, j, t) in enumerate(bond_arr.tolist(), start=1)
        )
    Path(path).write_text("\n".join(lines) + "\n")
    return {"box": b, "n_atoms": n, "mass": mass}


@dataclass
class DataFile:
    """What :func:`read_data` returns.  Arrays are ordered by atom ID;
    ``bonds`` holds 0-based indices into them."""

    atom_style: str
    ids: np.ndarray
    types: np.ndarray
    diameters: np.ndarray
    densities: np.ndarray
    positions: np.ndarray
    box: np.ndarray
    molecules: np.ndarray | None = None
    images: np.ndarray | None = None
    velocities: np.ndarray | None = None
    bonds: np.ndarray | None = None  # (M, 3): i, j (0-based), type
    header: dict = field(default_factory=dict)

    @property
    def radii(self) -> np.ndarray:
        return 0.5 * self.diameters

    @property
    def n_atoms(self) -> int:
        return int(self.ids.shape[0])

    @property
    def masses(self) -> np.ndarray:
        """Per-atom mass, as LAMMPS computes it for finite-size spheres."""
        return self.densities * (math.pi / 6.0) * self.diameters**3

    @property
    def total_mass(self) -> float:
        return float(np.sum(self.masses))


_HEADER_KEYS = [
    ("extra bond per atom", "extra_bond_per_atom"),
    ("extra special per atom", "extra_special_per_atom"),
    ("atom types", "atom_types"),
    ("bond types", "bond_types"),
    ("atoms", "atoms"),
    ("bonds", "bonds"),
]

_SECTIONS = {
    "Atoms", "Velocities", "Bonds", "Masses", "Ellipsoids", "Lines", "Triangles", "Bodies",
    "Angles", "Dihedrals", "Impropers", "Pair Coeffs", "PairIJ Coeffs", "Bond Coeffs",
    "Angle Coeffs", "Dihedral Coeffs", "Improper Coeffs", "BondBond Coeffs",
    "BondAngle Coeffs", "MiddleBondTorsion Coeffs", "EndBondTorsion Coeffs",
    "AngleTorsion Coeffs", "AngleAngleTorsion Coeffs", "BondBond13 Coeffs",
    "AngleAngle Coeffs", "Atom Type Labels", "Bond Type Labels", "Angle Type Labels",
    "Dihedral Type Labels", "Improper Type Labels",
}


def read_data(path: str | Path, atom_style: str | None = None) -> DataFile:
    """Read a LAMMPS data file of atom_style sphere or bpm/sphere.

    The style comes from the ``Atoms # style`` comment, or ``atom_style``
    when the file has none.  Raises ValueError on anything it cannot parse."""
    text = Path(path).read_text().splitlines()
    header: dict = {}
    box = np.zeros((3, 2))
    i = 1  # the first line is a title
    nlines = len(text)
    # header
    while i < nlines:
        raw = text[i]
        line = raw.split("#", 1)[0].strip()
        if line in _SECTIONS or line.split("#")[0].strip() in _SECTIONS:
            break
        if not line:
            i += 1
            continue
        if line.startswith(("Atoms", "Velocities", "Bonds")):
            break
        words = line.split()
        done = False
        for ax_k, ax in enumerate("xyz"):
            if line.endswith(f"{ax}lo {ax}hi"):
                box[ax_k] = [float(words[0]), float(words[1])]
                done = True
        if line.endswith("xy xz yz"):
            raise ValueError(f"read_data: {path}: triclinic boxes are not supported")
        if not done:
            for key, name in _HEADER_KEYS:
                if line.endswith(key):
                    header[name] = int(words[0])
                    done = True
                    break
        # other header lines (angles, ellipsoids, ...) are ignored
        i += 1
    if "atoms" not in header:
        raise ValueError(f"read_data: {path}: no 'atoms' line in the header")
    natoms = header["atoms"]
    style = atom_style
    atoms_rows = vel_rows = bond_rows = None
    while i < nlines:
        raw = text[i]
        name = raw.split("#", 1)[0].strip()
        if not name:
            i += 1
            continue
        if name not in _SECTIONS:
            raise ValueError(f"read_data: {path}:{i + 1}: unexpected line {raw!r}")
        count = {"Atoms": natoms, "Velocities": natoms, "Bonds": header.get("bonds", 0)}.get(name)
        if name == "Atoms" and "#" in raw and style is None:
            style = raw.split("#", 1)[1].strip()
        # a section: a blank line, then its rows; unknown sections run to the next name
        i += 1
        rows = []
        while i < nlines and not text[i].strip():
            i += 1
        while i < nlines:
            s = text[i].split("#", 1)[0].strip()
            if count is not None and len(rows) == count:
                break
            if count is None and s in _SECTIONS:
                break
            if s:
                rows.append(s.split())
            elif count is None:
                pass
            i += 1
        if count is not None and len(rows) != count:
            raise ValueError(
                f"read_data: {path}: section {name} has {len(rows)} rows, expected {count}"
            )
        if name == "Atoms":
            atoms_rows = rows
        elif name == "Velocities":
            vel_rows = rows
        elif name == "Bonds":
            bond_rows = rows
    if style is None:
        raise ValueError(f"read_data: {path}: atom style unknown: no 'Atoms # style' comment")
    if style not in ATOM_COLUMNS:
        raise ValueError(
            f"read_data: {path}: atom style {style!r} not supported (only {sorted(ATOM_COLUMNS)})"
        )
    if atoms_rows is None:
        raise ValueError(f"read_data: {path}: no Atoms section")
    cols = ATOM_COLUMNS[style]
    nc = len(cols)
    widths = {len(r) for r in atoms_rows}
    if widths - {nc, nc + 3}:
        raise ValueError(
            f"read_data: {path}: Atoms rows have {sorted(widths)} columns, expected {nc} "
            f"(or {nc + 3} with image flags) for atom_style {style}"
        )
    # split numeric columns; ids and ints as int64, the rest float64
    arr = [r[:nc] for r in atoms_rows]
    data = {c: [row[k] for row in arr] for k, c in enumerate(cols)}
    ids = np.array(data["id"], dtype=np.int64)
    order = np.argsort(ids, kind="stable")
    ids = ids[order]
    if np.unique(ids).size != ids.size:
        raise ValueError(f"read_data: {path}: duplicate atom IDs")
    f = lambda c: np.array(data[c], dtype=np.float64)[order]  # noqa: E731
    pos = np.column_stack([f("x"), f("y"), f("z")])
    images = None
    if nc + 3 in widths:
        img = np.array(
            [r[nc:] if len(r) == nc + 3 else ["0", "0", "0"] for r in atoms_rows], dtype=np.int64
        )[order]
        images = img
    mol = np.array(data["molecule"], dtype=np.int64)[order] if "molecule" in data else None
    vel = None
    if vel_rows is not None:
        vid = np.array([r[0] for r in vel_rows], dtype=np.int64)
        v = np.array([r[1:4] for r in vel_rows], dtype=np.float64)
        index = {int(a): k for k, a in enumerate(ids)}
        vel = np.zeros((natoms, 3))
        for a, row in zip(vid, v):
            vel[index[int(a)]] = row
    bonds = None
    if bond_rows:
        b = np.array([r[:4] for r in bond_rows], dtype=np.int64)
        index = np.full(int(ids.max()) + 1, -1, dtype=np.int64)
        index[ids] = np.arange(ids.size)
        bonds = np.column_stack([index[b[:, 2]], index[b[:, 3]], b[:, 1]])
    return DataFile(
        atom_style=style,
        ids=ids,
        types=np.array(data["type"], dtype=np.int64)[order],
        diameters=f("diameter"),
        densities=f("density"),
        positions=pos,
        box=box,
        molecules=mol,
        images=images,
        velocities=vel,
        bonds=bonds,
        header=header,
    )
