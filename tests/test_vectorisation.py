# SPDX-License-Identifier: GPL-2.0-only
"""The batched beam kernel's loops are vectorised for every target the plugin carries, read
from the compiler's own report (-fopt-info-vec-optimized), which no timing noise can fool.

src_lammps/tbbm_kernel_targets.cpp is compiled as CMakeLists.txt compiles it (the x86-64
baseline; each kernel function raises its own target), and each vector loop of
tbbm_beam_batch.h (a loop marked TBBM_LANE_LOOP, plus the write-back loop) must be reported
vectorised for each target at that target's width: 16 bytes (SSE2), 32 (AVX2), 64 (AVX-512).
On aarch64 (NEON, 16 bytes; the loop that gathers the atoms' data may stay scalar there, by
the cost model, as NEON has no gathers) it is compiled with Debian's cross compiler
g++-aarch64-linux-gnu; .ci/run installs it and sets TBBM_REQUIRE_CROSS=1, without which a
machine lacking it skips that case.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src_lammps"
BATCH_HEADER = SRC / "tbbm_beam_batch.h"
FLAGS = ["-std=c++17", "-O3", "-fno-math-errno", f"-I{SRC}", "-fopt-info-vec-optimized", "-c",
         str(SRC / "tbbm_kernel_targets.cpp"), "-o", os.devnull]


def marked_loops(path: Path) -> list[int]:
    """Line (1-based) of each loop of a source file marked TBBM_LANE_LOOP."""
    lines = path.read_text().splitlines()
    return [next(m for m in range(k + 1, len(lines)) if lines[m].lstrip().startswith("for (")) + 1
            for k, text in enumerate(lines) if text.strip() == "TBBM_LANE_LOOP"]


def vector_loops() -> list[int]:
    """Line of each loop of the kernel that must vectorise: those marked TBBM_LANE_LOOP and
    the write-back blend."""
    lines = BATCH_HEADER.read_text().splitlines()
    # the write-back blend: its `for (int l ...` is the line above this one
    blend = [k for k, text in enumerate(lines) if text.strip().startswith("const double old = col[v][l]")]
    loops = sorted(marked_loops(BATCH_HEADER) + blend)
    assert len(loops) >= 4, f"expected the kernel's loops, found lines {loops}"
    return loops


def vectorised(cxx: list[str]) -> tuple[Counter, set[int]]:
    """(line, bytes) of each loop of tbbm_beam_batch.h the compiler reports vectorised, and
    the lines it left scalar only because its cost model found vectors not worthwhile."""
    out = subprocess.run([*cxx, *FLAGS, "-fopt-info-vec-missed"], capture_output=True, text=True, check=True).stderr
    found = Counter()
    for m in re.finditer(r"tbbm_beam_batch\.h:(\d+):\d+: optimized: loop vectorized using (\d+) byte vectors", out):
        found[(int(m.group(1)), int(m.group(2)))] += 1
    costly = {int(m.group(1)) for m in
              re.finditer(r"tbbm_beam_batch\.h:(\d+):\d+: missed: Loop costings may not be worthwhile", out)}
    return found, costly


def compiler() -> str:
    cxx = shutil.which("g++") or shutil.which("c++")
    if cxx is None:
        pytest.fail("a C++ compiler (g++ or c++) is needed")
    return cxx


@pytest.mark.skipif(os.uname().machine != "x86_64", reason="x86-64 targets need an x86-64 compiler")
def test_every_x86_target_vectorises_the_kernel():
    found, _ = vectorised([compiler(), "-march=x86-64", "-mtune=generic"])
    missing = [f"line {line}, {width}-byte vectors ({name})" for line in vector_loops()
               for width, name in ((16, "x86-64"), (32, "x86-64-v3"), (64, "x86-64-v4"))
               if found[(line, width)] < 1]
    assert not missing, "not vectorised: " + "; ".join(missing) + f"\nreport: {dict(found)}"


def test_aarch64_neon_vectorises_the_kernel():
    cross = shutil.which("aarch64-linux-gnu-g++")
    if cross is None:
        if os.environ.get("TBBM_REQUIRE_CROSS") == "1":
            pytest.fail("TBBM_REQUIRE_CROSS=1 but aarch64-linux-gnu-g++ is missing (apt-get install g++-aarch64-linux-gnu)")
        pytest.skip("no aarch64-linux-gnu-g++ (Debian: apt-get install g++-aarch64-linux-gnu)")
    found, costly = vectorised([cross])
    # NEON has no gather instruction: the first loop, which gathers the atoms' positions and
    # spins, may stay scalar by GCC's cost model (not by control flow, which would fail here)
    gather_loop = vector_loops()[0]
    missing = [f"line {line}" for line in vector_loops()
               if found[(line, 16)] < 1 and not (line == gather_loop and line in costly)]
    assert not missing, "not vectorised for NEON: " + "; ".join(missing) + f"\nreport: {dict(found)}"


def wheel_includes() -> list[str]:
    """-isystem flags for the LAMMPS wheel's headers and its mpi.h, as CMakeLists.txt finds them."""
    out = subprocess.run([sys.executable, str(ROOT / "cmake" / "find_lammps_wheel.py")], capture_output=True,
                         text=True, check=True).stdout
    found = dict(line.split("=", 1) for line in out.splitlines() if "=" in line)
    return ["-isystem", found["include"], "-isystem", found["mpi_include"]]


@pytest.mark.skipif(os.uname().machine != "x86_64", reason="x86-64 targets need an x86-64 compiler")
def test_the_axial_step_vectorises_its_first_pass():
    """The axial step (law truss, and the beam with bending and twisting off) takes each bond's
    square root and division in a vector loop where the CPU has vector gathers: compiled for
    x86-64-v3 (AVX2: 32-byte vectors), pair_tbbm.cpp's loop marked TBBM_LANE_LOOP must be
    reported vectorised.  (Without gathers, on SSE2 and NEON, the first pass takes one bond:
    loading the positions lane by lane cost more there than the divider saved.)"""
    src = SRC / "pair_tbbm.cpp"
    loops = marked_loops(src)
    assert loops, "pair_tbbm.cpp has no loop marked TBBM_LANE_LOOP"
    out = subprocess.run([compiler(), "-std=c++17", "-O3", "-fno-math-errno", "-march=x86-64-v3", "-mtune=generic",
                          f"-I{SRC}", *wheel_includes(), "-DLAMMPS_SMALLBIG", "-fopt-info-vec-optimized", "-c",
                          str(src), "-o", os.devnull], capture_output=True, text=True, check=True).stderr
    done = {int(m.group(1)) for m in
            re.finditer(r"pair_tbbm\.cpp:(\d+):\d+: optimized: loop vectorized using 32 byte vectors", out)}
    assert set(loops) <= done, f"not vectorised: lines {sorted(set(loops) - done)} of pair_tbbm.cpp"
