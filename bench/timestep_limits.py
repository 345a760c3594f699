#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-only
"""Time-step stability of bonded tbbm systems: measured limits against bounds.

Usage (repository root, venv active)::

    python bench/timestep_limits.py            # pair, FCC ball, 150-sphere agglomerate
    python bench/timestep_limits.py --scene fcc --steps 4000

For each scene it

1. builds the scene in LAMMPS (pair_style tbbm contacts no, undamped, small random motion),
2. assembles the 6N x 6N stiffness of the intact bonds (the 12 x 12 Timoshenko element of
   docs/model.md §3, in global components) and the lumped mass (m; 0.4 m R^2),
3. prints omega_max from numpy eigvalsh, the Gershgorin bound on M^-1/2 K M^-1/2 and the
   pair style's own estimate (compute tbbm/timestep),
4. measures the step at which nve/sphere diverges (bisection on the energy after `--steps`).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import scenes  # noqa: E402
import tbbm  # noqa: E402
from scenes import SLOT, PAPER_COEFFS  # noqa: E402

STRONG = PAPER_COEFFS.replace("sigma_c 300e6 sigma_t 23e6 sigma_s 10e6", "sigma_c 300e12 sigma_t 23e12 sigma_s 10e12")
R_PAIR = 0.75e-3


def agglomerate_subset(n: int = 150):
    """The n spheres of the committed packing nearest its centroid (positions, radii)."""
    from tbbm import lammps_data
    d = lammps_data.read_data(ROOT / "inputs" / "impact" / "agglomerate.data")
    c = d.positions.mean(axis=0)
    order = np.argsort(np.linalg.norm(d.positions - c, axis=1), kind="stable")[:n]
    order.sort()
    return d.positions[order] - c, d.radii[order]


def build(L, scene: str, dt: float, options: str = "contacts no dt_check no") -> None:
    if scene == "pair":
        scenes.box(L, -0.02, 0.02, boundary="f f f")
        scenes.spheres(L, [(0.0, 0.0, 0.0), (2 * R_PAIR, 0.0, 0.0)], 2 * R_PAIR)
    elif scene == "fcc":
        scenes.box(L, -0.03, 0.03, boundary="f f f")
        scenes.spheres(L, scenes.fcc_ball(1.56e-3, 3.0 * 1.56e-3, 0.01e-3, 3), 2 * R_PAIR)
    elif scene == "agg":
        x, r = agglomerate_subset()
        scenes.box(L, -0.03, 0.03, boundary="f f f")
        for i, (p, ri) in enumerate(zip(x, r)):
            L.command(f"create_atoms 1 single {p[0]:.17g} {p[1]:.17g} {p[2]:.17g} units box")
            L.command(f"set atom {i + 1} diameter {2 * ri:.17g} density 2650")
    else:
        raise ValueError(scene)
    scenes.pair(L, options, STRONG)
    L.commands_string(f"""create_tbbm_bonds all multiplier 1.2
velocity all create 1e11 4928 mom yes rot yes dist gaussian
timestep {dt:.17g}
fix integ all nve/sphere
""")
    # small random spins too
    n = L.get_natoms()
    rng = np.random.default_rng(7)
    for i in range(1, n + 1):
        w = rng.normal(0.0, 5.0, 3)
        L.command(f"set atom {i} omega {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}")


def assemble(L):
    """K (6N x 6N, global components, DOF order per atom: u, theta) and the lumped mass diagonal."""
    ids = scenes.by_id(L, "id").astype(int)
    x = scenes.by_id(L, "x")
    m = scenes.by_id(L, "rmass")
    r = scenes.by_id(L, "radius")
    index = {int(t): k for k, t in enumerate(ids)}
    n = len(ids)
    K = np.zeros((6 * n, 6 * n))
    for (a, b), s in scenes.bond_state(L).items():
        if s[-1] != 0:
            continue
        ia, ib = index[a], index[b]
        d = x[ib] - x[ia]
        xh = d / np.linalg.norm(d)
        ka, kt, k4, k2, l0 = s[SLOT["KA"]], s[SLOT["KT"]], s[SLOT["K4"]], s[SLOT["K2"]], s[SLOT["L0"]]
        k6 = (k4 + k2) / l0
        k12 = 2 * k6 / l0
        P = np.outer(xh, xh)
        Q = np.eye(3) - P
        X = np.array([[0, -xh[2], xh[1]], [xh[2], 0, -xh[0]], [-xh[1], xh[0], 0]])
        uu = ka * P + k12 * Q
        blocks = {
            ("ua", "ua"): uu, ("ua", "ta"): -k6 * X, ("ta", "ta"): kt * P + k4 * Q,
            ("ua", "ub"): -uu, ("ua", "tb"): -k6 * X, ("ta", "ub"): -k6 * X, ("ta", "tb"): -kt * P + k2 * Q,
            ("ub", "ub"): uu, ("ub", "tb"): k6 * X, ("tb", "tb"): kt * P + k4 * Q,
        }
        off = {"ua": 6 * ia, "ta": 6 * ia + 3, "ub": 6 * ib, "tb": 6 * ib + 3}
        for (p, q), B in blocks.items():
            K[off[p]:off[p] + 3, off[q]:off[q] + 3] += B
            if p != q:
                K[off[q]:off[q] + 3, off[p]:off[p] + 3] += B.T
    I = 0.4 * m * r * r
    M = np.column_stack([m, m, m, I, I, I]).ravel()
    return K, M


def bounds(K, M):
    h = 1.0 / np.sqrt(M)
    A = h[:, None] * K * h[None, :]
    assert np.allclose(A, A.T, rtol=0, atol=1e-9 * np.abs(A).max())
    w2 = np.linalg.eigvalsh(A)
    gersh = np.abs(A).sum(1).max()
    return math.sqrt(w2.max()), math.sqrt(gersh)


def energy_after(scene: str, dt: float, steps: int, growth: float = 1e3) -> float:
    L = tbbm.new_lammps()
    try:
        build(L, scene, dt)
        L.commands_string("""compute ke all ke
compute erot all erotate/sphere
compute pe all pe
variable E equal c_ke+c_erot+c_pe
thermo_style custom step v_E
thermo_modify lost ignore
run 0
""")
        e0 = L.extract_variable("E")
        natoms = L.get_natoms()
        done, e1 = 0, e0
        while done < steps and np.isfinite(e1) and e1 < growth * e0:
            n = min(500, steps - done)
            try:
                L.command(f"run {n} pre no post no")
            except Exception:    # lost atoms took bond partners with them: diverged
                return float("inf")
            done += n
            e1 = L.extract_variable("E")
            if L.get_natoms() < natoms:
                e1 = float("inf")
    finally:
        L.close()
    return e1 / e0 if e0 > 0 else float("inf")


def measure(scene: str, dt_lo: float, dt_hi: float, steps: int, growth: float = 1e3, tol: float = 0.001):
    """Bisection: largest dt whose energy grows less than `growth` over `steps` steps."""
    while dt_hi / dt_lo - 1 > tol:
        mid = math.sqrt(dt_lo * dt_hi)
        g = energy_after(scene, mid, steps, growth)
        if np.isfinite(g) and g < growth:
            dt_lo = mid
        else:
            dt_hi = mid
    return dt_lo, dt_hi


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", choices=["pair", "fcc", "agg"], action="append")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--no-measure", action="store_true")
    args = ap.parse_args()
    for scene in args.scene or ["pair", "fcc", "agg"]:
        L = tbbm.new_lammps()
        try:
            build(L, scene, 1e-9)
            L.command("run 0")
            K, M = assemble(L)
            pair_stable, pair_bond = L.extract_pair("dt_stable"), L.extract_pair("dt_bond")
            nb = len(scenes.bond_state(L))
            n = L.get_natoms()
        finally:
            L.close()
        wmax, wg = bounds(K, M)
        print(f"{scene}: {n} atoms, {nb} bonds; 2/omega_max (eigvalsh) {2 / wmax:.6e} s, "
              f"Gershgorin {2 / wg:.6e} s ({wmax / wg:.3f} of it); pair style: stability limit "
              f"{pair_stable:.6e} s, eqs 18-21 bond step {pair_bond:.6e} s", flush=True)
        if not args.no_measure:
            lo, hi = measure(scene, 0.8 * 2 / wmax, 1.2 * 2 / wmax, args.steps)
            print(f"  measured limit ({args.steps} steps): {lo:.5e} .. {hi:.5e} s = "
                  f"{lo * wmax / 2:.4f} .. {hi * wmax / 2:.4f} of 2/omega_max", flush=True)


if __name__ == "__main__":
    main()
