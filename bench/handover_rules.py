#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-only
"""The three hand-over rules of pair_style tbbm side by side on the paper's impact.

Usage (from the repository root, with the project's venv active)::

    python bench/handover_rules.py                       # 3 rules x 5 strength seeds, np 2
    python bench/handover_rules.py --seeds 2 --quick     # a first look in a minute
    python bench/handover_rules.py --out runs/handover --results bench/results/handover-rules.md

It runs (or resumes) ``tbbm sweep --vary pair.handover=paper,continuous,parallel`` (the paper's
case, the energy ledger on), then prints per rule, as mean and standard deviation over the
seeds: the energy that appeared at hand-over and the ledger's residual (% of the impact's
kinetic energy), bond and particle damage, fragments, the largest fragment, the failure modes,
the LAMMPS loop time, and for each of the paper's claims that one run decides
(``tbbm.claims.run_verdicts``) in how many seeds it is reproduced.  It prints figures; it never
passes or fails.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "pylib"))
from tbbm import claims  # noqa: E402
from tbbm.analysis import Run  # noqa: E402

RULES = ("paper", "continuous", "parallel")


def loop_seconds(folder: Path) -> float:
    m = re.findall(r"Loop time of ([0-9.eE+-]+) on", (folder / "log.lammps").read_text())
    return sum(float(x) for x in m)


def measure(folder: Path) -> dict:
    """The numbers of one run folder: ledger, damage, modes, verdicts."""
    run = Run.open(folder)
    nums = json.loads((folder / "analysis.json").read_text())["numbers"]
    th = run.thermo()
    t = th["Step"] * run.dt - run.t0
    (led,) = run.energy()
    k0 = led.initial_kinetic
    timing, loc, modes = claims.damage_timing(run), claims.localisation(run), claims.failure_modes(run)
    energy = claims.energy_history(t, th["KinEng"], th["c_rot"])
    verdicts = claims.run_verdicts(timing, loc, energy, modes)
    return {"handover": 100 * led["appeared_at_handover"][-1] / k0,
            "residual": 100 * abs(led.closure).max() * led["start_energy"][-1] / k0,
            "released": 100 * led["released_at_failure"][-1] / k0,
            "bond_damage": nums["bond_damage"], "particle_damage": nums["particle_damage"],
            "fragments": nums["fragments"], "largest_fraction": nums["largest_fraction"],
            "tension": modes["tension"], "shear": modes["shear"], "compression": modes["compression"],
            "loop_s": loop_seconds(folder), "verdicts": {v[0]: v[3] for v in verdicts}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "handover-rules", help="the sweep folder")
    ap.add_argument("--seeds", type=int, default=5, help="strength seeds per rule (default 5)")
    ap.add_argument("--np", type=int, default=2, help="MPI ranks per run (default 2)")
    ap.add_argument("--quick", action="store_true", help="the sweep's small agglomerate")
    ap.add_argument("--results", type=Path, help="also write the table to this markdown file")
    args = ap.parse_args(argv)

    cmd = [sys.executable, "-m", "tbbm.cli", "sweep", "--vary", "pair.handover=" + ",".join(RULES),
           "--seeds", str(args.seeds), "--np", str(args.np), "--out", str(args.out)] + (["--quick"] if args.quick else [])
    print("# " + " ".join(cmd[2:]), flush=True)
    if subprocess.run(cmd).returncode != 0:
        print("# the sweep did not finish; rerun to resume it")
        return 1
    manifest = json.loads((args.out / "sweep.json").read_text())
    by_rule: dict[str, list[dict]] = {r: [] for r in RULES}
    for p in manifest["points"]:
        by_rule[p["values"]["pair.handover"]].append(measure(args.out / "runs" / p["name"]))

    def stat(rows, key, fmt):
        v = np.array([r[key] for r in rows], dtype=float)
        return f"{fmt.format(v.mean())} ± {fmt.format(v.std(ddof=1) if len(v) > 1 else 0.0)}"

    cols = (("appeared at hand-over (% K0)", "handover", "{:.2f}"), ("released by bonds (% K0)", "released", "{:.2f}"),
            ("ledger residual, largest (% K0)", "residual", "{:.4f}"), ("bond damage", "bond_damage", "{:.4f}"),
            ("particle damage", "particle_damage", "{:.4f}"), ("fragments", "fragments", "{:.1f}"),
            ("largest fragment", "largest_fraction", "{:.3f}"), ("tension failures", "tension", "{:.0f}"),
            ("shear failures", "shear", "{:.1f}"), ("compression failures", "compression", "{:.1f}"),
            ("LAMMPS loop (s)", "loop_s", "{:.1f}"))
    lines = [f"The paper's impact ({'--quick' if args.quick else 'full case'}), {args.seeds} strength seeds per "
             f"rule, {args.np} ranks; mean ± standard deviation over the seeds.", "",
             "| | " + " | ".join(RULES) + " |", "|---|" + "---:|" * len(RULES)]
    for label, key, fmt in cols:
        lines.append(f"| {label} | " + " | ".join(stat(by_rule[r], key, fmt) for r in RULES) + " |")
    for fig in by_rule[RULES[0]][0]["verdicts"]:
        lines.append(f"| claim {fig}: reproduced in | " +
                     " | ".join(f"{sum(r['verdicts'][fig] for r in by_rule[x])} of {len(by_rule[x])}" for x in RULES)
                     + " |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.results:
        args.results.write_text("# Hand-over rules on the paper's impact\n\n`python bench/handover_rules.py`\n\n"
                                + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
