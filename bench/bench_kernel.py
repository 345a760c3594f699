#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-only
"""Cost of the beam kernel alone (no LAMMPS), this checkout against an older revision.

Usage (from the repository root)::

    python bench/bench_kernel.py                       # against the incremental law (3ceb1b2)
    python bench/bench_kernel.py --before v0.1 --bonds 100000 --repeat 40

Builds ``bench/kernel/kernel_bench.cpp`` for each target (``--targets``: the x86-64
levels the plugin carries, x86-64 = SSE2, x86-64-v3 = AVX2 + FMA, x86-64-v4 = AVX-512, and
native; vector gathers where CMakeLists.txt allows them) against this checkout's
``src_lammps/`` and against the ``src_lammps/`` of ``--before`` (taken with ``git
archive``), runs each ``--repeat`` times alternately and prints, with the CPU's model, the
fastest ns per bond update of the batched (SIMD) step, the path of bonds in the
small-rotation regime, and of the scalar step, the path of the rest.  Targets this CPU
cannot run are left out.  The bonds are independent pairs with the
spins of an impact (|omega| up to 1e3 rad/s at dt = 7.72e-8 s).  It prints
figures; it never passes or fails.
"""

from __future__ import annotations

import argparse
import platform
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "pylib"))    # this checkout's tbbm first
from tbbm.machine import cpu_model  # noqa: E402
DRIVER = ROOT / "bench" / "kernel" / "kernel_bench.cpp"
# the last revision with the incremental (Option B) moment law
INCREMENTAL_LAW = "3ceb1b2"


def gather_flags(cxx: str) -> list[str]:
    """-mtune-ctrl=use_gather where CMakeLists.txt adds it: GCC, on a CPU Linux reports as not
    affected by Downfall (gather data sampling)."""
    gds = Path("/sys/devices/system/cpu/vulnerabilities/gather_data_sampling")
    version = subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout
    if "clang" in version.lower() or not gds.exists() or not gds.read_text().startswith("Not affected"):
        return []
    return ["-mtune-ctrl=use_gather"]


def build(src: Path, exe: Path, target: str) -> None:
    cxx = shutil.which("c++") or shutil.which("g++")
    if cxx is None:
        sys.exit("bench_kernel: needs a C++ compiler (c++ or g++)")
    subprocess.run([cxx, "-std=c++17", "-O3", f"-march={target}", *gather_flags(cxx), "-fno-math-errno", f"-I{src}",
                    str(DRIVER), "-o", str(exe)], check=True)


def runnable(target: str) -> bool:
    """Whether this CPU runs code built for target (the x86-64 levels by their instruction sets)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from kernel_targets import X86_LEVELS, cpu_flags  # noqa: PLC0415

    levels = dict(X86_LEVELS)
    if target not in levels:
        return True
    names = [n for n, _ in X86_LEVELS]
    return all(levels[n] <= cpu_flags() for n in names[:names.index(target) + 1])


def run(exe: Path, bonds: int, reps: int) -> tuple[float, float]:
    out = subprocess.run([str(exe), str(bonds), str(reps)], check=True, capture_output=True, text=True).stdout
    words = out.split()
    return float(words[words.index("batch_ns") + 1]), float(words[words.index("scalar_ns") + 1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", default=INCREMENTAL_LAW, help=f"git revision to compare with ({INCREMENTAL_LAW})")
    ap.add_argument("--bonds", type=int, default=18000, help="bonds (18000: the paper's agglomerate)")
    # many short runs, alternating: on a shared virtual machine the slow spells last seconds, and
    # the fastest of 25 runs of 0.01-0.1 s each dodges them where the fastest of 5 long ones does not
    ap.add_argument("--reps", type=int, default=20, help="passes over the bonds per run (20)")
    ap.add_argument("--repeat", type=int, default=25, help="runs per build; the fastest counts (25)")
    ap.add_argument("--targets", default="x86-64,x86-64-v3,x86-64-v4,native",
                    help="-march targets, comma separated (x86-64,x86-64-v3,x86-64-v4,native)")
    args = ap.parse_args()
    targets = [t for t in args.targets.split(",") if runnable(t)]

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        old_src = tmp / "before"
        old_src.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.before, "src_lammps"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(old_src)], input=archive, check=True)
        exes = {}
        for t in targets:
            exes[("this checkout", t)] = tmp / f"now_{t}"
            exes[(args.before, t)] = tmp / f"before_{t}"
            build(ROOT / "src_lammps", exes[("this checkout", t)], t)
            build(old_src / "src_lammps", exes[(args.before, t)], t)
        best = {k: [float("inf"), float("inf")] for k in exes}
        for _ in range(args.repeat):
            for k, exe in exes.items():
                b, s = run(exe, args.bonds, args.reps)
                best[k] = [min(best[k][0], b), min(best[k][1], s)]

    print(f"## Beam kernel cost ({args.bonds} bonds, {args.reps} passes, fastest of {args.repeat})\n")
    print(f"CPU: {cpu_model()}; {platform.machine()}\n")
    print(f"| target | batched, this checkout | batched, {args.before} | ratio | scalar, this checkout | "
          f"scalar, {args.before} | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for t in targets:
        (nb, ns), (ob, os_) = best[("this checkout", t)], best[(args.before, t)]
        print(f"| {t} | {nb:.1f} | {ob:.1f} | {nb / ob:.2f} | {ns:.1f} | {os_:.1f} | {ns / os_:.2f} |")
    if "x86-64-v3" in targets and "x86-64-v4" in targets:
        v3, v4 = best[("this checkout", "x86-64-v3")][0], best[("this checkout", "x86-64-v4")][0]
        print(f"\nbatched step, AVX2 / AVX-512 (this checkout): {v3 / v4:.2f}")
    print("\nns per bond update; ratio: this checkout / the other revision, same target")


if __name__ == "__main__":
    main()
