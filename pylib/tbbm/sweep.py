# SPDX-License-Identifier: GPL-2.0-only
"""Parameter studies: ``tbbm sweep``.

A sweep is a grid of parameter values (``--vary KEY=V1,V2,...``, repeatable: the grid is their
product) times N strength seeds (``--seeds``) and optionally M packing seeds
(``--packing-seeds``), on top of a base scenario (the options of ``tbbm impact``).  Each point is
one ``tbbm impact`` run in ``<sweep>/runs/<name>``, run one after another or ``--jobs J`` at once
(each with its own ``--np`` ranks), then ``tbbm analyze``-d (``analysis.json``).

``<sweep>/sweep.json`` holds the plan.  Running the same command again resumes: finished runs
(status.json ``finished``) are kept, unfinished ones (cut off, failed) are continued from their
last restart file (``tbbm continue``) where they have one, else started again from scratch; a
different plan for the same folder is refused.  At the end the comparison is written:
``comparison.csv`` and ``comparison.md`` (mean and spread over the seeds of the outcome numbers,
``tbbm.report.NUMBERS``, and where the runs have an energy ledger of the energy partition at the
end, ``tbbm.report.ENERGY_NUMBERS``, for each grid point), ``outcome.png`` (outcomes against the
first varied parameter) and ``series.png`` (the time series of every run overlaid).
"""

from __future__ import annotations

import itertools
import json
import math
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .errors import UserError


@dataclass
class Point:
    """One run of a sweep."""

    name: str
    values: Dict[str, str]       # the varied keys, as given
    strength_seed: int
    packing_seed: int

    @property
    def overrides(self) -> Dict[str, object]:
        return {**self.values, "strength_seed": self.strength_seed, "packing_seed": self.packing_seed}


def parse_vary(items: Sequence[str]) -> List[Tuple[str, List[str]]]:
    """``KEY=V1,V2,...`` strings -> [(KEY, [V1, V2, ...])]."""
    out = []
    for item in items:
        key, eq, values = item.partition("=")
        vals = [v.strip() for v in values.split(",") if v.strip()]
        if not eq or not key.strip() or not vals:
            raise UserError(f"--vary: expected KEY=V1,V2,..., got {item!r}")
        if key.strip() in [k for k, _ in out]:
            raise UserError(f"--vary: {key.strip()} is given twice")
        seen: Dict[object, str] = {}
        for v in vals:    # one run folder per value: a value twice would be counted as two runs
            try:
                same = float(v)
            except ValueError:
                same = v
            if same in seen:
                raise UserError(f"--vary: {key.strip()} lists the value {v} twice ({seen[same]} and {v}); "
                                "give each value once (use --seeds for repeats)")
            seen[same] = v
        out.append((key.strip(), vals))
    return out


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._=+-]", "-", text)


def plan(vary: List[Tuple[str, List[str]]], strength_seeds: List[int], packing_seeds: List[int]) -> List[Point]:
    points = []
    for combo in itertools.product(*[vals for _, vals in vary]):
        values = {k: v for (k, _), v in zip(vary, combo)}
        for ps in packing_seeds:
            for ss in strength_seeds:
                stem = "_".join(f"{k}={v}" for k, v in values.items()) or "base"
                points.append(Point(_safe(f"{stem}_ss{ss}_ps{ps}"), values, ss, ps))
    return points


def _set_args(overrides: Dict[str, object]) -> List[str]:
    out = []
    for k, v in overrides.items():
        out += ["--set", f"{k}={'none' if v is None else v!r}" if not isinstance(v, str) else f"{k}={v}"]
    return out


def status_of(folder: Path) -> str:
    """'finished', 'analysed' (finished with analysis.json numbers), or 'missing'/'unfinished'."""
    try:
        status = json.loads((folder / "status.json").read_text())
    except (FileNotFoundError, ValueError):
        return "unfinished" if folder.exists() else "missing"
    if not status.get("finished"):
        return "unfinished"
    from .cli import params_digest  # noqa: PLC0415

    try:
        analysis = json.loads((folder / "analysis.json").read_text())
        # numbers of this very run (an analysis.json copied from another run is analysed again)
        if "numbers" in analysis and analysis.get("params_sha256") == params_digest(folder):
            return "analysed"
    except (FileNotFoundError, ValueError):
        pass
    return "finished"


def _cli(args: List[str], log: Path) -> int:
    with open(log, "a") as fh:
        fh.write(f"$ tbbm {' '.join(args)}\n")
        fh.flush()
        return subprocess.run([sys.executable, "-m", "tbbm.cli", *args], stdout=fh, stderr=subprocess.STDOUT).returncode


def run_point(sweep_dir: Path, point: Point, base_args: List[str], scene: str = "impact") -> Tuple[str, int]:
    """Run (or finish) one point of a sweep of `scene`; returns (name, exit status)."""
    folder = sweep_dir / "runs" / point.name
    log = sweep_dir / "logs" / f"{point.name}.log"
    state = status_of(folder)
    if state == "analysed":
        return point.name, 0
    if state == "unfinished":
        from .run import restart_files  # noqa: PLC0415

        # cut off: go on from its last restart file if it has one, else start it again
        if restart_files(folder) and _cli(["continue", str(folder), "--no-progress", "--no-report", "--np",
                                           base_args[base_args.index("--np") + 1]], log) == 0:
            state = "finished"
        else:
            shutil.rmtree(folder)
    if state in ("missing", "unfinished"):
        rc = _cli([scene, "--out", str(folder), "--no-progress", "--no-report", *base_args,
                   *_set_args(point.overrides)], log)
        if rc != 0:
            return point.name, rc
    return point.name, _cli(["analyze", str(folder)], log)


def run_sweep(sweep_dir: Path, points: List[Point], base_args: List[str], jobs: int,
              manifest: dict) -> List[Tuple[str, int]]:
    """Run every point not finished yet, `jobs` at once; write the comparison."""
    sweep_dir.mkdir(parents=True, exist_ok=True)
    (sweep_dir / "runs").mkdir(exist_ok=True)
    (sweep_dir / "logs").mkdir(exist_ok=True)
    mf = sweep_dir / "sweep.json"
    if mf.exists():
        try:
            old = json.loads(mf.read_text())
        except (ValueError, UnicodeDecodeError):
            raise UserError(f"{mf} is empty or not a sweep's plan (JSON); it cannot be resumed: delete the folder "
                            "or choose another --out") from None
        if not isinstance(old, dict) or old.get("plan") != manifest["plan"]:
            raise UserError(f"{sweep_dir} holds another sweep (its sweep.json has another plan); choose another "
                            "--out, or repeat that sweep's options to resume it")
    else:
        mf.write_text(json.dumps(manifest, indent=2))
    todo = [p for p in points if status_of(sweep_dir / "runs" / p.name) != "analysed"]
    print(f"tbbm sweep: {len(points)} runs, {len(points) - len(todo)} done already, {len(todo)} to run "
          f"({jobs} at once)", flush=True)
    results: List[Tuple[str, int]] = []
    t0 = time.time()
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        scene = manifest["plan"].get("scene", "impact")
        for k, (name, rc) in enumerate(pool.map(lambda p: run_point(sweep_dir, p, base_args, scene), todo), 1):
            results.append((name, rc))
            print(f"tbbm sweep: [{k}/{len(todo)}] {name}: " + ("done" if rc == 0 else f"FAILED (exit {rc}; see "
                  f"{sweep_dir / 'logs' / (name + '.log')})") + f" ({time.time() - t0:.0f} s)", flush=True)
    return results


# --------------------------------------------------------------------------------
# the comparison
# --------------------------------------------------------------------------------
def _num(v: str):
    try:
        return float(v)
    except ValueError:
        return v


def _plan(sweep_dir: Path) -> dict:
    """The plan of sweep.json ({} when it cannot be read: an impact sweep)."""
    try:
        return json.loads((sweep_dir / "sweep.json").read_text()).get("plan", {})
    except (OSError, ValueError, AttributeError):
        return {}


def collect(sweep_dir: Path) -> Tuple[List[str], List[dict]]:
    """(varied keys, one row per analysed run: {"values", "strength_seed", "packing_seed", "numbers"})."""
    manifest = json.loads((sweep_dir / "sweep.json").read_text())
    keys = [k for k, _ in manifest["plan"]["vary"]]
    rows = []
    for p in manifest["points"]:
        folder = sweep_dir / "runs" / p["name"]
        if status_of(folder) != "analysed":
            continue
        rows.append({**p, "numbers": json.loads((folder / "analysis.json").read_text())["numbers"]})
    return keys, rows


def comparison(sweep_dir: Path) -> Dict[str, Path]:
    """comparison.csv, comparison.md, outcome.png and series.png of the analysed runs."""
    from .report import ENERGY_NUMBERS  # noqa: PLC0415
    from .scene import scene_class  # noqa: PLC0415

    scene = scene_class(_plan(sweep_dir).get("scene", "impact"))
    NUMBERS, shown = scene.NUMBERS, list(scene.SHOWN)
    keys, rows = collect(sweep_dir)
    groups: Dict[Tuple[str, ...], List[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r["values"][k] for k in keys), []).append(r)
    order = sorted(groups, key=lambda g: [(_num(v) if isinstance(_num(v), float) else math.inf, v) for v in g])
    # the energy partition of the runs that have a ledger (runs made without one count as missing)
    energy = [n for n in ENERGY_NUMBERS if any(n in r["numbers"] for r in rows)]
    names = list(NUMBERS) + energy
    stats: Dict[Tuple[str, ...], Dict[str, Tuple[float, float]]] = {}
    for g in order:
        stats[g] = {}
        for n in names:
            a = np.array([r["numbers"].get(n, math.nan) for r in groups[g]], dtype=float)
            a = a[np.isfinite(a)]
            mean = float(a.mean()) if len(a) else float("nan")
            std = float(a.std(ddof=1)) if len(a) > 1 else 0.0 if len(a) else float("nan")
            stats[g][n] = (mean, std)
    out: Dict[str, Path] = {}
    csv = sweep_dir / "comparison.csv"
    head = keys + ["runs"] + [f"{n}_{s}" for n in names for s in ("mean", "std")]
    lines = [",".join(head)]
    for g in order:
        lines.append(",".join(list(g) + [str(len(groups[g]))]
                              + [f"{v:.6g}" for n in names for v in stats[g][n]]))
    csv.write_text("\n".join(lines) + "\n")
    out["csv"] = csv
    md = sweep_dir / "comparison.md"
    text = [f"# tbbm sweep of {scene.name}: comparison", "",
            "Mean and standard deviation (over seeds: strength draw, and packing where varied) of each outcome.", ""]
    text += ["| " + " | ".join(keys + ["runs"] + [NUMBERS[n] for n in shown]) + " |",
             "|" + "---|" * (len(keys) + 1 + len(shown))]
    for g in order:
        text.append("| " + " | ".join(list(g) + [str(len(groups[g]))]
                                      + [f"{stats[g][n][0]:.4g} ± {stats[g][n][1]:.2g}" for n in shown]) + " |")
    if energy:
        text += ["", "Energy at the end (the ledger of compute tbbm/energy), % of the initial kinetic energy:", "",
                 "| " + " | ".join(keys + ["runs"] + [ENERGY_NUMBERS[n] for n in energy]) + " |",
                 "|" + "---|" * (len(keys) + 1 + len(energy))]
        for g in order:
            text.append("| " + " | ".join(list(g) + [str(len(groups[g]))]
                                          + [f"{stats[g][n][0]:.4g} ± {stats[g][n][1]:.2g}" for n in energy]) + " |")
    text += ["", "All numbers: `comparison.csv`. ![outcome](outcome.png) ![series](series.png)", ""]
    md.write_text("\n".join(text))
    out["md"] = md
    if rows:
        out["outcome"] = _outcome_figure(sweep_dir / "outcome.png", keys, order, stats, shown, NUMBERS)
        out["series"] = _series_figure(sweep_dir / "series.png", sweep_dir, keys, order, groups)
    return out


def _outcome_figure(path: Path, keys, order, stats, shown, NUMBERS) -> Path:
    from .report import _plt  # noqa: PLC0415

    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.4))
    x_key = keys[0] if keys else None
    lines: Dict[Tuple[str, ...], List[Tuple[str, ...]]] = {}
    for g in order:
        lines.setdefault(g[1:], []).append(g)
    for ax, n in zip(axes.flat, shown):
        for rest, gs in lines.items():
            xs = [_num(g[0]) if x_key else 0.0 for g in gs]
            if not all(isinstance(x, float) for x in xs):
                xs = list(range(len(gs)))
            m = [stats[g][n][0] for g in gs]
            e = [stats[g][n][1] for g in gs]
            label = ", ".join(f"{k}={v}" for k, v in zip(keys[1:], rest)) or None
            ax.errorbar(xs, m, yerr=e, marker="o", capsize=3, label=label)
        ax.set(xlabel=x_key or "", ylabel=NUMBERS[n])
        ax.yaxis.label.set_size(8)
    if len(lines) > 1:
        axes.flat[0].legend(fontsize=7)
    fig.suptitle("outcome against the parameter: mean and standard deviation over seeds", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _series_figure(path: Path, sweep_dir: Path, keys, order, groups) -> Path:
    from .analysis import Run  # noqa: PLC0415
    from .report import _plt  # noqa: PLC0415

    plt = _plt()
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, g in enumerate(order):
        c = colours[k % len(colours)]
        for j, r in enumerate(groups[g]):
            run = Run.open(sweep_dir / "runs" / r["name"])
            th = run.thermo()
            t = run.time() * 1e3
            broken = sum(run.column(k) for k in ("broken_tension", "broken_shear", "broken_compression"))
            created = broken[0] + run.column("intact")[0]
            label = (", ".join(f"{kk}={v}" for kk, v in zip(keys, g)) or "base") if j == 0 else None
            ax[0].plot(t, broken / max(created, 1), color=c, alpha=0.6, lw=1, label=label)
            ax[1].plot(t, run.column("kinetic") * 1e3, color=c, alpha=0.6, lw=1)
            force, force_label = run.scene.main_force
            ax[2].plot(t, run.column(force), color=c, alpha=0.6, lw=1)
    ax[0].set(xlabel="time after first contact (ms)", ylabel="broken / created bonds", title="bond damage")
    ax[1].set(xlabel="time after first contact (ms)", ylabel="translational kinetic energy (mJ)")
    ax[2].set(xlabel="time after first contact (ms)", ylabel=force_label)
    ax[0].legend(fontsize=7)
    fig.suptitle("every run overlaid (one colour per grid point, one line per seed)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
