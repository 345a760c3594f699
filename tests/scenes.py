# SPDX-License-Identifier: GPL-2.0-only
"""Small scene builders shared by the tests (SI units throughout).

Each function issues plain LAMMPS commands, so a failing test can be replayed
by hand from the same lines.
"""

from __future__ import annotations

import math
import os
import tempfile
from typing import Iterable, Sequence

import numpy as np
from tbbm.layout import BOND_COLUMNS, NVALUES, SLOT, TRUSS_NVALUES  # noqa: F401  (one definition, tests/test_layout.py)
from tbbm.lattice import fcc_ball  # noqa: F401  (the tests' regular packings)

HEADER = """
units si
atom_style sphere
atom_modify map array
comm_modify vel yes
newton on
"""

# the paper's materials (Table 3-5): glass particles, binder bonds
PAPER_COEFFS = (
    "G 26e9 nu 0.2 e 0.6 mu_s 0.1 mu_r 0.045 "
    "bond_E 3e9 bond_nu 0.4 lambda 0.45 sigma_c 300e6 sigma_t 23e6 sigma_s 10e6 cov 0"
)
STEEL_WALL = "G 81e9 nu 0.3 e 0.9 mu_s 0.5 mu_r 0.045"

# columns (0-based) of compute tbbm/bond/local rows, by the names the tests use
ROW = dict(ID_A=0, ID_B=1, L=2, N=3, SHEAR=4, TWIST=5, BEND=6, SIG_T=7, SIG_S=8, SIG_C=9,
           STATE=13, X=14, MA=17, MB=20, ENERGY=23)


def box(L, lo: float = -0.05, hi: float = 0.05, boundary: str = "f f f", ntypes: int = 1) -> None:
    L.commands_string(HEADER + f"""
boundary {boundary}
region box block {lo} {hi} {lo} {hi} {lo} {hi}
create_box {ntypes} box
""")


def spheres(L, centres: Iterable[Sequence[float]], diameter: float, density: float = 2650.0,
            atype: int = 1) -> None:
    """Create spheres one by one (ids in order) with the given diameter and density."""
    first = L.get_natoms() + 1
    for c in centres:
        L.command(f"create_atoms {atype} single {c[0]:.17g} {c[1]:.17g} {c[2]:.17g} units box")
    last = L.get_natoms()
    L.command(f"set atom {first}*{last} diameter {diameter:.17g} density {density:.17g}")


def chain(L, n_bonds: int, radius: float = 1e-3, density: float = 2650.0) -> None:
    """n_bonds + 1 touching spheres along x starting at the origin (ids 1 .. n_bonds+1)."""
    spheres(L, [(2 * radius * i, 0.0, 0.0) for i in range(n_bonds + 1)], 2 * radius, density)


def pair(L, options: str = "", coeffs: str = PAPER_COEFFS) -> None:
    L.command(f"pair_style tbbm {options}")
    L.command(f"pair_coeff * * {coeffs}")


def by_id(L, name: str) -> np.ndarray:
    """Per-atom array (float64 copy) of the local atoms ordered by atom id (single rank)."""
    n = L.extract_setting("nlocal")
    ids = np.array(L.numpy.extract_atom("id")[:n])
    vals = np.array(L.numpy.extract_atom(name)[:n], dtype=float)
    order = np.argsort(ids)
    return vals[order]


def stored_state(L) -> tuple[dict[tuple[int, int], np.ndarray], dict[tuple[int, int], np.ndarray]]:
    """The stored state as write_tbbm_bonds writes it (full precision, any rank count):
    bonds {(id_a, id_b): the slot values and the state flag}, contacts {(id_a, id_b): xi}."""
    if not L.has_id("fix", "tbbm_store"):    # the pair style has not made its store yet
        return {}, {}
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "state.bonds")
        L.command(f"write_tbbm_bonds {path}")
        return read_state_file(path)


def read_state_file(path) -> tuple[dict[tuple[int, int], np.ndarray], dict[tuple[int, int], np.ndarray]]:
    """Bonds and contacts of a write_tbbm_bonds file, keyed as in stored_state."""
    with open(path) as fh:
        lines = fh.read().splitlines()
    bonds, contacts, section = {}, {}, None
    width = NVALUES
    for line in lines:
        w = line.split()
        if not w or w[0].startswith("#") or w[0] == "version":
            continue
        if w[0] == "law":    # the truss's records: its own layout (TRUSS_NVALUES values)
            width = TRUSS_NVALUES if w[1] == "truss" else NVALUES
            continue
        if w[0] in ("bonds", "contacts", "wall"):
            section = w[0]
            continue
        if section == "wall":
            continue
        key = (int(w[0]), int(w[1]))
        if section == "bonds":
            assert len(w) == 3 + width
            bonds[key] = np.array([float(v) for v in w[3:]] + [float(w[2])])
        elif section == "contacts":
            contacts[key] = np.array([float(v) for v in w[2:5]])
    return bonds, contacts


def bond_state(L) -> dict[tuple[int, int], np.ndarray]:
    """Stored state of every bond, keyed by (id_a, id_b): the slot array and the state flag."""
    return stored_state(L)[0]


def beam_constants(E: float, nu: float, rb: float, l0: float, timoshenko: bool = True) -> dict:
    """Section 1 constants, for expected values."""
    A = math.pi * rb ** 2
    I = math.pi * rb ** 4 / 4
    phi = 20 * rb ** 2 * (1 + nu) / (3 * l0 ** 2) if timoshenko else 0.0
    G = E / (2 * (1 + nu))
    return dict(A=A, I=I, J=2 * I, phi=phi, EI=E * I, GJ=G * 2 * I, kGA=0.9 * G * A,
                ka=E * A / l0, kt=G * 2 * I / l0,
                k4=(4 + phi) * E * I / (l0 * (1 + phi)), k2=(2 - phi) * E * I / (l0 * (1 + phi)))


def bond_rows(L) -> dict[tuple[int, int], np.ndarray]:
    """compute tbbm/bond/local rows keyed by (id_a, id_b) (columns: ROW), for the state left
    by the last step: the loads are recomputed from the stored rotations by a `run 0`
    (which adds no increments)."""
    if not L.has_id("compute", "tbbm_rows"):
        L.command("compute tbbm_rows all tbbm/bond/local")
    L.command("run 0 post no")
    a = np.array(L.numpy.extract_compute("tbbm_rows", 2, 2), dtype=float).reshape(-1, 24)
    return {(int(r[0]), int(r[1])): r.copy() for r in a}


def timoshenko_element(ka: float, kt: float, k4: float, k2: float, l0: float) -> np.ndarray:
    """The 12x12 stiffness of one bond along x (docs/model.md §3), dofs (u_a, theta_a,
    u_b, theta_b), from the chord-form constants; k6 and k12 by the identities of section 1."""
    k6 = (k4 + k2) / l0                 # k4 + k2 = k6 L0
    k12 = 2.0 * k6 / l0                 # k12 L0 = 2 k6
    Kaa = np.array([[ka, 0, 0, 0, 0, 0], [0, k12, 0, 0, 0, k6], [0, 0, k12, 0, -k6, 0],
                    [0, 0, 0, kt, 0, 0], [0, 0, -k6, 0, k4, 0], [0, k6, 0, 0, 0, k4]])
    Kab = np.array([[-ka, 0, 0, 0, 0, 0], [0, -k12, 0, 0, 0, k6], [0, 0, -k12, 0, -k6, 0],
                    [0, 0, 0, -kt, 0, 0], [0, 0, k6, 0, k2, 0], [0, -k6, 0, 0, 0, k2]])
    Kbb = np.array([[ka, 0, 0, 0, 0, 0], [0, k12, 0, 0, 0, -k6], [0, 0, k12, 0, k6, 0],
                    [0, 0, 0, kt, 0, 0], [0, 0, k6, 0, k4, 0], [0, -k6, 0, 0, 0, k4]])
    return np.block([[Kaa, Kab], [Kab.T, Kbb]])


def write_spheres_data(path, centres, radii, half_box: float) -> None:
    """Spheres of type 1, density 2650, at rest, ids 1..N in order, in a cube of +-half_box."""
    with open(path, "w") as f:
        f.write(f"tbbm cluster\n\n{len(centres)} atoms\n1 atom types\n")
        for ax in "xyz":
            f.write(f"{-half_box} {half_box} {ax}lo {ax}hi\n")
        f.write("\nAtoms # sphere\n\n")
        for i, (p, r) in enumerate(zip(centres, radii)):
            f.write(f"{i + 1} 1 {2 * r:.17g} 2650 {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}\n")


def two_spheres(L, centres, diameter: float, options: str = "", coeffs: str = PAPER_COEFFS,
                lo: float = -0.05, hi: float = 0.05) -> None:
    """A box, two spheres at `centres` and pair_style tbbm with `options` and `coeffs`."""
    box(L, lo, hi)
    spheres(L, centres, diameter)
    pair(L, options, coeffs)


def max_rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max |a| (absolute where a is all zero; inf where either is not finite)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        return math.inf
    scale = np.abs(a).max() if a.size else 0.0
    diff = float(np.abs(a - b).max()) if a.size else 0.0
    return diff / scale if scale > 0 else diff