# SPDX-License-Identifier: GPL-2.0-only
"""Work-precision: error against wall time as the time step goes from 3 % of the
stability limit to the limit itself.

Usage (from the repository root, with the project's venv active)::

    python bench/work_precision.py                 # all three, about 2 minutes
    python bench/work_precision.py --only chain --results bench/results/work-precision.md

Three measures, each against a reference that does not come from this code's own
time stepping:

- ``chain``: first natural frequency of the simply supported chain of case 8c
  (N = 10, R = 1 mm, touching, lambda 0.45) against the discrete eigenvalue of
  its lumped-mass Timoshenko system (scipy), over 4 periods;
- ``cluster``: energy drift (mean of the last tenth minus the first, over E0) of
  an undamped 177-sphere bonded FCC ball with random velocities and spins, over
  the same simulated time at every step size; the exact answer is zero;
- ``impact``: damage ratio (broken / created bonds) of the quick impact (400
  spheres, 4 m/s) against the same impact at 1 % of the eqs 18-21 step.

Time steps are fractions of the stability limit 2/omega_max that the pair
style reports (compute tbbm/timestep) for the chain and the cluster, and of the
eqs 18-21 critical step (the driver's dt_fraction) for the impact, whose
Rayleigh step governs.  It prints a table per measure and, with --plot, writes a
PNG next to --results; it never passes or fails.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg

from . import new_lammps as tbbm_lammps
from .lattice import fcc_ball
from .machine import describe

FRACTIONS = (0.03, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 0.99)
HEADER = """units si
atom_style sphere
atom_modify map array
comm_modify vel yes
newton on
boundary f f f
region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
create_box 1 box
"""
COEFFS = ("G 26e9 nu 0.2 e 0.6 mu_s 0.1 mu_r 0.045 bond_E 3e9 bond_nu 0.4 lambda 0.45 "
          "sigma_c 300e12 sigma_t 23e12 sigma_s 10e12 cov 0")    # strengths raised: nothing breaks


def new_lammps():
    return tbbm_lammps(["-log", "none"])


def stability_limit(L) -> float:
    L.command("compute dtlim all tbbm/timestep")
    L.command("run 0 post no")
    return float(L.numpy.extract_compute("dtlim", 0, 1)[3])


def spheres(L, centres, diameter: float) -> None:
    for c in centres:
        L.command(f"create_atoms 1 single {c[0]:.17g} {c[1]:.17g} {c[2]:.17g} units box")
    L.command(f"set type 1 diameter {diameter:.17g} density 2650")


# ------------------------------------------------------------------ chain (case 8c)

def chain_reference(n: int = 10, R: float = 1e-3) -> tuple[float, np.ndarray, np.ndarray]:
    """Lowest mode of the pinned discrete chain (lumped masses and rotary inertia)."""
    E, nu, rb, L0 = 3e9, 0.4, 0.45 * R, 2 * R
    I = math.pi * rb ** 4 / 4
    phi = 20 * rb ** 2 * (1 + nu) / (3 * L0 ** 2)
    k4 = (4 + phi) * E * I / (L0 * (1 + phi))
    k2 = (2 - phi) * E * I / (L0 * (1 + phi))
    k6 = (k4 + k2) / L0
    k12 = 2 * k6 / L0
    ke = np.array([[k12, k6, -k12, k6], [k6, k4, -k6, k2], [-k12, -k6, k12, -k6], [k6, k2, -k6, k4]])
    nd = 2 * (n + 1)
    K = np.zeros((nd, nd))
    for e in range(n):
        K[2 * e:2 * e + 4, 2 * e:2 * e + 4] += ke
    m = 2650 * 4 / 3 * math.pi * R ** 3
    M = np.diag([m, 0.4 * m * R * R] * (n + 1))
    keep = [d for d in range(nd) if d not in (0, 2 * n)]
    w2, vec = scipy.linalg.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)])
    full = np.zeros(nd)
    full[keep] = vec[:, 0]
    return math.sqrt(w2[0]) / (2 * math.pi), full[0::2], full[1::2]


def chain_run(fraction: float, n: int = 10, R: float = 1e-3) -> tuple[float, float, float]:
    f1, v_shape, w_shape = chain_reference(n, R)
    L = new_lammps()
    try:
        L.commands_string(HEADER)
        spheres(L, [(2 * R * i, 0, 0) for i in range(n + 1)], 2 * R)
        L.command("pair_style tbbm contacts no dt_check no")
        L.command(f"pair_coeff * * {COEFFS}")
        L.command("create_tbbm_bonds all multiplier 1.2")
        L.commands_string(f"group ends id 1 {n + 1}\nfix integ all nve/sphere\nfix pin ends setforce 0 0 0\n")
        dt = fraction * stability_limit(L)
        scale = 1e-3 / np.max(np.abs(v_shape))
        for i in range(n + 1):
            L.command(f"set atom {i + 1} vy {scale * v_shape[i]:.17g} omega 0 0 {scale * w_shape[i]:.17g}")
        mid = n // 2 + 1
        nsteps = int(4 / (f1 * dt)) + 10
        L.commands_string(f"variable ymid equal y[{mid}]\nfix probe all vector 1 v_ymid\ntimestep {dt:.17g}\n")
        t0 = time.perf_counter()
        L.command(f"run {nsteps}")
        wall = time.perf_counter() - t0
        y = np.array([L.extract_fix("probe", 0, 1, i) for i in range(nsteps)])
    finally:
        L.close()
    t = (np.arange(nsteps) + 1) * dt
    s = np.sign(y)
    idx = np.nonzero(s[1:] * s[:-1] < 0)[0]
    if len(idx) < 4 or not np.isfinite(y).all():
        return dt, float("nan"), wall
    tz = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    f_meas = 1 / (2 * np.diff(tz).mean())
    return dt, abs(f_meas / f1 - 1), wall


# ------------------------------------------------------------------ bonded cluster

def cluster_run(fraction: float, sim_time: float | None, dt_ref: list) -> tuple[float, float, float]:
    L = new_lammps()
    try:
        L.commands_string(HEADER)
        spheres(L, fcc_ball(1.56e-3, 3 * 1.56e-3, 0.0, 0), 1.5e-3)
        L.command("pair_style tbbm contacts no dt_check no")
        L.command(f"pair_coeff * * {COEFFS}")
        L.command("create_tbbm_bonds all multiplier 1.2")
        rng = np.random.default_rng(7)
        natoms = L.get_natoms()
        for i in range(natoms):
            v, w = rng.normal(0, 0.02, 3), rng.normal(0, 100.0, 3)
            L.command(f"set atom {i + 1} vx {v[0]:.17g} vy {v[1]:.17g} vz {v[2]:.17g} "
                      f"omega {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}")
        L.command("fix integ all nve/sphere")
        limit = stability_limit(L)
        dt = fraction * limit
        if not dt_ref:
            dt_ref.append(0.1 * limit * 20000)    # the simulated time: 2e4 steps at 0.1
        nsteps = int(round(dt_ref[0] / dt))
        every = max(1, nsteps // 4000)
        L.commands_string(f"""compute ke all ke
compute erot all erotate/sphere
compute pe all pe
variable E equal c_ke+c_erot+c_pe
fix probe all vector {every} v_E
timestep {dt:.17g}
""")
        t0 = time.perf_counter()
        L.command(f"run {nsteps}")
        wall = time.perf_counter() - t0
        e = np.array([L.extract_fix("probe", 0, 1, i) for i in range(nsteps // every + 1)])
    finally:
        L.close()
    if not np.isfinite(e).all():
        return dt, float("nan"), wall
    tenth = max(1, len(e) // 10)
    return dt, abs(e[-tenth:].mean() - e[:tenth].mean()) / e[0], wall


# ------------------------------------------------------------------ quick impact

def impact_run(fraction: float, workdir: Path) -> tuple[float, float, float]:
    import shutil
    from tbbm import packing as pk
    from tbbm.analysis import Run
    from tbbm.run import run_impact
    from tbbm.scenarios import ImpactScenario
    # the quick impact of `tbbm impact --quick`, one packing for every time step
    packing = pk.pack(pk.PackingParams(n_particles=400, porosity=0.45, seed=12345))
    scenario = ImpactScenario(duration=0.2e-3, dt_fraction=fraction, dump_every=0.2e-3, bond_dump_every=0.2e-3,
                              energy=False)
    out = workdir / f"impact-{fraction:g}"
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    run_impact(scenario, packing, out, progress=False)
    wall = time.perf_counter() - t0
    run = Run.open(out)
    table = run.final_bonds()
    damage = float((table.state != 0).sum() / len(table.state))
    return run.dt, damage, wall


def table(title: str, rows: list[tuple[float, float, float, float]], what: str) -> str:
    lines = [f"### {title}", "", f"| fraction | dt (s) | {what} | wall (s) |", "|---:|---:|---:|---:|"]
    for f, dt, err, wall in rows:
        lines.append(f"| {f:g} | {dt:.4g} | {'unstable' if not np.isfinite(err) else f'{err:.3g}'} | {wall:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None, default_workdir: Path = Path("runs") / "work-precision") -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", choices=["chain", "cluster", "impact"], action="append")
    ap.add_argument("--results", type=Path, help="also write the tables (markdown) here")
    ap.add_argument("--plot", action="store_true", help="write a PNG beside --results (or here)")
    ap.add_argument("--workdir", type=Path, default=default_workdir)
    args = ap.parse_args(argv)
    which = args.only or ["chain", "cluster", "impact"]
    out, curves = [], {}
    if "chain" in which:
        rows = [(f, *chain_run(f)) for f in FRACTIONS]
        curves["chain: |f/f1 - 1|"] = rows
        out.append(table("Simply supported chain (8c, N = 10): first frequency against the discrete eigenvalue",
                         rows, "relative error"))
    if "cluster" in which:
        ref: list = []
        rows = [(f, *cluster_run(f, None, ref)) for f in FRACTIONS]
        curves["cluster: energy drift"] = rows
        out.append(table("Undamped 177-sphere bonded FCC ball: energy drift over the same simulated time",
                         rows, "drift / E0"))
    if "impact" in which:
        args.workdir.mkdir(parents=True, exist_ok=True)
        ref_dt, ref_damage, ref_wall = impact_run(0.01, args.workdir)
        rows = []
        for f in (0.03, 0.06, 0.1, 0.2, 0.3, 0.5):
            dt, damage, wall = impact_run(f, args.workdir)
            rows.append((f, dt, abs(damage - ref_damage) / ref_damage, wall))
        curves["impact: damage vs 1 %"] = rows
        out.append(table(f"Quick impact: damage ratio against the same impact at 1 % of the critical step "
                         f"({ref_damage:.4f}, {ref_wall:.1f} s)", rows, "relative difference"))
    text = f"## Work-precision\n\n{describe()}\n\n" + "\n".join(out)
    print(text)
    if args.results:
        args.results.write_text(text)
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for name, rows in curves.items():
            r = [(w, e) for _, _, e, w in rows if np.isfinite(e) and e > 0]
            if r:
                ax.loglog(*zip(*r), "o-", label=name)
        ax.set(xlabel="wall time (s)", ylabel="error", title="work-precision (time step 3 % ... 99 % of the limit)")
        ax.legend()
        png = (args.results.with_suffix(".png") if args.results else Path("work-precision.png"))
        fig.savefig(png, dpi=120, bbox_inches="tight")
        print(f"figure: {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
