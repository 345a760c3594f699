#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-only
"""The performance targets of the tbbm styles, measured and printed in one table.

Usage (from the repository root, with the project's venv active)::

    python bench/targets.py                       # everything, about 10 minutes on 2 cores
    python bench/targets.py --only step --only scaling --results bench/results/targets.md

Parts (``--only``, repeatable):

- ``step``: the paper's agglomerate, ``--steps`` steps, tbbm and LAMMPS' BPM peer in the same
  invocation (``bench/bench_impact.py``) on 1 and 2 ranks, the fastest of ``--repeat`` runs
  each: core-ns per bond update over the whole loop, the tbbm/BPM ratio per core, and 1 -> 2
  ranks on Loop;
- ``paper``: ``tbbm impact --np 2`` on the paper's full case: the LAMMPS loop and what dumps
  and output took inside it (the report is not run);
- ``large``: a 100,000-particle agglomerate (the driver's packing), ``--large-steps`` steps on 1
  rank, the fastest of ``--repeat`` runs: core-ns per bond update against the 4,104-particle
  figure of ``step``;
- ``memory``: a 50,000-particle agglomerate, 100 steps: the peak resident memory above the same
  input stopped after ``read_data``, per bond;
- ``shatter``: the paper's agglomerate spun at 1e4 rad/s (it flies apart) against 1e3 rad/s
  (intact), the same simulated time: the cost per step of each.

Each row gives the target, the measured figure and whether it is met.  It prints figures; it
never passes or fails (timings on a shared machine are noisy: the CPU use LAMMPS reports is
printed beside them).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "pylib"))

import numpy as np  # noqa: E402

from tbbm.packing import PackingParams, bond_pairs, pack  # noqa: E402
from tbbm.run import write_agglomerate  # noqa: E402
from tbbm.scenarios import BondParams, ImpactScenario  # noqa: E402


import tbbm.peer as BI  # noqa: E402  (what bench/bench_impact.py runs)
from tbbm.machine import describe  # noqa: E402


def loop_of(log_text: str) -> dict:
    info = BI.parse_log(log_text)
    th = info["thermo"]
    return {"loop_s": info["loop_s"], "steps": info["steps"], "ranks": info["procs"], "cpu_pct": info["cpu_pct"],
            "bonds": th[0].get("c_bonds[1]", th[0].get("v_intact", float("nan"))) if th else float("nan"),
            "sections": info["sections"]}


def ns_per_bond(r: dict) -> float:
    return 1e9 * r["loop_s"] * r["ranks"] / (r["bonds"] * r["steps"])


def run_tbbm(work: Path, name: str, scenario: ImpactScenario, packing, steps: int, ranks: int = 1,
             stop_after_read: bool = False, timed: bool = False) -> dict:
    """Run `scenario` (no dumps) on `packing` for `steps`; the loop figures, and with `timed`
    the peak resident memory (KiB) of the LAMMPS process."""
    work.mkdir(parents=True, exist_ok=True)
    write_agglomerate(scenario, packing, work / "agglomerate.data")
    dt = scenario.timestep(packing)
    text = scenario.render("agglomerate.data", dt, steps=steps)
    if stop_after_read:    # the baseline: the same atoms read, nothing else
        text = text[:text.index("\npair_style")] + "\nrun 0\n"
    (work / f"in.{name}").write_text(text)
    cmd = [BI.venv_tool("mpirun"), "-np", str(ranks), BI.venv_tool("lmp"), "-in", f"in.{name}", "-log",
           f"log.{name}", "-screen", "none"]
    if timed:
        cmd = ["/usr/bin/time", "-f", "%M"] + cmd
    p = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{name}: LAMMPS failed: {(p.stderr or p.stdout)[-600:]}")
    out = {} if stop_after_read else loop_of((work / f"log.{name}").read_text())
    if timed:
        out["max_rss_kib"] = int(p.stderr.strip().splitlines()[-1])
    return out


def part_step(args, work: Path, rows: list, figures: dict) -> None:
    wd = work / "step"
    BI.main(["--steps", str(args.steps), "--ranks", "1,2", "--workdir", str(wd), "--bpm-bonds", "list",
             "--repeat", str(args.repeat)])
    res = {}
    for engine in ("tbbm", "bpm"):
        for r in (1, 2):
            # the fastest of the repeats (bench_impact names them .r0, .r1, ... when there are several)
            names = [f"log.{engine}.np{r}"] if args.repeat == 1 else [f"log.{engine}.np{r}.r{k}"
                                                                      for k in range(args.repeat)]
            runs = [loop_of((wd / n).read_text()) for n in names if (wd / n).exists()]
            if runs:
                res[(engine, r)] = min(runs, key=lambda x: x["loop_s"])
    t1, t2, b1, b2 = (res.get(k) for k in (("tbbm", 1), ("tbbm", 2), ("bpm", 1), ("bpm", 2)))
    figures["step"] = {f"{e}.np{r}": v for (e, r), v in res.items()}
    if t1:
        figures["ns_per_bond_4k"] = ns_per_bond(t1)
        rows.append(("whole step per bond update, 1 rank (paper's case)", "<= 40 ns", f"{ns_per_bond(t1):.1f} ns",
                     ns_per_bond(t1) <= 40, t1["cpu_pct"]))
    for r, (t, b) in ((1, (t1, b1)), (2, (t2, b2))):
        if t and b:
            ratio = ns_per_bond(b) / ns_per_bond(t)
            rows.append((f"tbbm vs BPM per core, {r} rank(s), same invocation", ">= 5x", f"{ratio:.2f}x", ratio >= 5,
                         t["cpu_pct"]))
    if t1 and t2:
        s = t1["loop_s"] / t2["loop_s"]
        rows.append(("1 -> 2 ranks on Loop (paper's case)", ">= 1.9x", f"{s:.2f}x", s >= 1.9, t2["cpu_pct"]))
        # what LAMMPS' own communication costs on 2 ranks: the same atoms and ghost cutoff with
        # pair_style zero (forward x, v, omega and reverse f, torque each step, nothing else)
        comm = comm_floor(wd, t2["steps"])
        figures["comm_floor"] = comm
        share = comm["comm_s"] / t2["loop_s"]
        rows.append(("(information) LAMMPS communication alone on 2 ranks, pair_style zero on the same atoms",
                     "", f"{1e6 * comm['comm_s'] / comm['steps']:.0f} us per step, {100 * share:.0f} % of the tbbm "
                     "2-rank loop", None, comm["cpu_pct"]))


def comm_floor(wd: Path, steps: int) -> dict:
    """Comm time of the paper's atoms on 2 ranks with no pair work (pair_style zero), with the
    ghost cutoff pair_style tbbm sets (init_style: 1.2 x the longest bond + skin): the floor of
    tbbm's 2-rank step."""
    pk = pack(PackingParams())    # the paper's agglomerate, the one bench_impact runs
    pairs = bond_pairs(pk, BondParams().multiplier)
    x = pk.positions
    longest = float(np.linalg.norm(x[pairs[:, 1]] - x[pairs[:, 0]], axis=1).max())
    ghost = 1.2 * longest + BI.SKIN
    text = (f"units si\natom_style sphere\natom_modify map array\ncomm_modify vel yes cutoff {ghost}\n"
            f"newton on\nboundary m m m\nneighbor {BI.SKIN} bin\nread_data {(wd / 'agglomerate.data').resolve()}\n"
            f"pair_style zero {2 * float(pk.radii.max())} nocoeff\npair_coeff * *\nfix integ all nve/sphere\n"
            f"timestep {BI.DT}\nvelocity all set 0 0 {BI.VZ}\nrun {steps}\n")
    info = BI.parse_log(BI.run_lammps(wd, "comm_floor", text, 2, 600))
    return {"comm_s": info["sections"]["Comm"]["avg"], "loop_s": info["loop_s"], "steps": info["steps"],
            "cpu_pct": info["cpu_pct"], "ghost_cutoff_m": ghost}


def part_paper(args, work: Path, rows: list, figures: dict) -> None:
    wd = work / "paper"
    subprocess.run(["rm", "-rf", str(wd)])
    t = time.time()
    p = subprocess.run([sys.executable, "-m", "tbbm.cli", "impact", "--np", "2", "--out", str(wd), "--no-report",
                        "--no-progress"], capture_output=True, text=True)
    wall = time.time() - t
    if p.returncode != 0:
        rows.append(("paper's full case, tbbm impact --np 2", "<= 30 s", "FAILED: " + p.stderr[-200:], False, 0))
        return
    r = loop_of((wd / "log.lammps").read_text())
    out_s = r["sections"].get("Output", {}).get("avg", 0.0)
    figures["paper"] = {"wall_s": wall, **r}
    rows.append(("paper's full case, tbbm impact --np 2: LAMMPS loop without dump output", "<= 30 s",
                 f"{r['loop_s'] - out_s:.1f} s ({r['steps']} steps; dumps {out_s:.1f} s; whole command {wall:.0f} s "
                 "with packing and setup)", r["loop_s"] - out_s <= 30, r["cpu_pct"]))


def part_large(args, work: Path, rows: list, figures: dict) -> None:
    t = time.time()
    pk = pack(PackingParams(n_particles=100_000))
    t_pack = time.time() - t
    # the fastest of --repeat runs, as for the 4,104-particle figure it is compared with
    r = min((run_tbbm(work / "large", "large", ImpactScenario(dumps=False, energy=False, thermo_every=args.large_steps), pk,
                      args.large_steps) for _ in range(args.repeat)), key=lambda x: x["loop_s"])
    figures["large"] = {"pack_s": t_pack, **r}
    base = figures.get("ns_per_bond_4k")
    ns = ns_per_bond(r)
    ratio = ns / base if base else float("nan")
    rows.append(("100,000 particles: per-bond cost / 4,104-particle cost (1 rank)", "<= 1.3x",
                 f"{ratio:.2f}x ({ns:.1f} ns; packed in {t_pack:.0f} s)" if base else f"{ns:.1f} ns (no 4k figure)",
                 ratio <= 1.3, r["cpu_pct"]))


def part_memory(args, work: Path, rows: list, figures: dict) -> None:
    pk = pack(PackingParams(n_particles=50_000))
    sc = ImpactScenario(dumps=False, energy=False, thermo_every=100)
    full = run_tbbm(work / "memory", "full", sc, pk, 100, timed=True)
    base = run_tbbm(work / "memory", "base", sc, pk, 100, stop_after_read=True, timed=True)
    per_bond = (full["max_rss_kib"] - base["max_rss_kib"]) * 1024 / full["bonds"]
    figures["memory"] = {"full_kib": full["max_rss_kib"], "read_data_kib": base["max_rss_kib"], "bonds": full["bonds"],
                         "bytes_per_bond": per_bond}
    rows.append(("peak resident memory per bond above read_data (50,000 particles, 100 steps)", "<= 400 B",
                 f"{per_bond:.0f} B ({full['bonds']:.0f} bonds)", per_bond <= 400, full.get("cpu_pct", 0)))


def part_shatter(args, work: Path, rows: list, figures: dict) -> None:
    pk = pack(PackingParams())
    res = {}
    for spin in (1e3, 1e4):
        sc = ImpactScenario(dumps=False, energy=False, spin=spin, duration=args.shatter_time, thermo_every=1000)
        dt = sc.timestep(pk)
        res[spin] = run_tbbm(work / "shatter", f"spin{spin:g}", sc, pk, sc.steps(dt))
    per = {s: r["loop_s"] / r["steps"] for s, r in res.items()}
    ratio = per[1e4] / per[1e3]
    figures["shatter"] = {f"{s:g}": r for s, r in res.items()}
    rows.append((f"cost per step, spun at 1e4 rad/s (flies apart) / 1e3 (intact), {args.shatter_time * 1e3:g} ms",
                 "<= 3x", f"{ratio:.2f}x ({per[1e4] * 1e3:.2f} / {per[1e3] * 1e3:.2f} ms per step)", ratio <= 3,
                 res[1e4]["cpu_pct"]))


PARTS = {"step": part_step, "paper": part_paper, "large": part_large, "memory": part_memory,
         "shatter": part_shatter}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", action="append", choices=list(PARTS), default=[])
    ap.add_argument("--steps", type=int, default=2000, help="steps of the 'step' part (2000)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of the 'step' part per case and of the 'large' one; the fastest counts (3)")
    ap.add_argument("--large-steps", type=int, default=200, help="steps of the 100k run (200)")
    ap.add_argument("--shatter-time", type=float, default=2.5e-3,
                    help="simulated seconds of the spun runs (2.5e-3: the debris has spread by then)")
    ap.add_argument("--workdir", type=Path, default=HERE / "cache" / "targets")
    ap.add_argument("--results", type=Path, help="also write the table (markdown) here")
    args = ap.parse_args(argv)
    rows: list = []
    figures: dict = {}
    for name in args.only or list(PARTS):
        print(f"# {name} ...", flush=True)
        PARTS[name](args, args.workdir, rows, figures)
    lines = ["| target | goal | measured | met | CPU use % |", "|---|---|---|---|---:|"]
    lines += [f"| {t} | {g} | {m} | {'-' if ok is None else 'yes' if ok else 'no'} | {cpu:.0f} |"
              for t, g, m, ok, cpu in rows]
    md = describe() + "\n\n" + "\n".join(lines) + "\n"
    print()
    print(md)
    if args.results:
        args.results.parent.mkdir(parents=True, exist_ok=True)
        args.results.write_text(md)
        args.results.with_suffix(".json").write_text(json.dumps(figures, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
