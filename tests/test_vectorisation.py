# SPDX-License-Identifier: GPL-2.0-only
"""The batched beam kernel's loops are vectorised for every target the plugin carries, read
from the compiler's own report (-fopt-info-vec-optimized), which no timing noise can fool.

src_lammps/tbbm_kernel_targets.cpp is compiled as CMakeLists.txt compiles it (the x86-64
baseline; each kernel function raises its own target), and each vector loop of
tbbm_beam_batch.h (a loop marked TBBM_LANE_LOOP, plus the write-back loop) must be reported
vectorised once per target at that target's width: 16 bytes (SSE2), 32 (AVX2), 64 (AVX-512).
On aarch64 (NEON, 16 bytes) it is compiled with Debian's cross compiler
g++-aarch64-linux-gnu; .ci/run installs it and sets TBBM_REQUIRE_CROSS=1, without which a
machine lacking it skips that case.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src_lammps"
BATCH_HEADER = SRC / "tbbm_beam_batch.h"
FLAGS = ["-std=c++17", "-O3", "-fno-math-errno", f"-I{SRC}", "-fopt-info-vec-optimized", "-c",
         str(SRC / "tbbm_kernel_targets.cpp"), "-o", os.devnull]


def vector_loops() -> dict[int, int]:
    """Line of each loop of the kernel that must vectorise -> how many times it is inlined
    into one target's function (batch_end runs once per bond end)."""
    lines = BATCH_HEADER.read_text().splitlines()
    loops = {}
    for k, text in enumerate(lines):
        if text.strip() == "TBBM_LANE_LOOP":
            n = next(m for m in range(k + 1, len(lines)) if lines[m].lstrip().startswith("for ("))
            loops[n + 1] = 1
        if text.strip().startswith("const double kept = col[v][l]"):
            loops[k] = 1    # the write-back loop: its `for (int l ...` is the line above
    # the loop of batch_end (the first after its definition) is inlined once per call
    start = next(k for k, text in enumerate(lines) if text.startswith("inline void batch_end("))
    loops[min(n for n in loops if n > start)] = sum(text.strip().startswith("batch_end(") for text in lines)
    assert len(loops) == 4, f"expected the frame, end, load and write-back loops, found lines {sorted(loops)}"
    return loops


def vectorised(cxx: list[str]) -> Counter:
    """(line, bytes) of each loop of tbbm_beam_batch.h the compiler reports vectorised."""
    out = subprocess.run([*cxx, *FLAGS], capture_output=True, text=True, check=True).stderr
    found = Counter()
    for m in re.finditer(r"tbbm_beam_batch\.h:(\d+):\d+: optimized: loop vectorized using (\d+) byte vectors", out):
        found[(int(m.group(1)), int(m.group(2)))] += 1
    return found


def compiler() -> str:
    cxx = shutil.which("g++") or shutil.which("c++")
    if cxx is None:
        pytest.fail("a C++ compiler (g++ or c++) is needed")
    return cxx


@pytest.mark.skipif(os.uname().machine != "x86_64", reason="x86-64 targets need an x86-64 compiler")
def test_every_x86_target_vectorises_the_kernel():
    found = vectorised([compiler(), "-march=x86-64", "-mtune=generic"])
    missing = [f"line {line}, {width}-byte vectors ({name})" for line, times in vector_loops().items()
               for width, name in ((16, "x86-64"), (32, "x86-64-v3"), (64, "x86-64-v4"))
               if found[(line, width)] < times]
    assert not missing, "not vectorised: " + "; ".join(missing) + f"\nreport: {dict(found)}"


def test_aarch64_neon_vectorises_the_kernel():
    cross = shutil.which("aarch64-linux-gnu-g++")
    if cross is None:
        if os.environ.get("TBBM_REQUIRE_CROSS") == "1":
            pytest.fail("TBBM_REQUIRE_CROSS=1 but aarch64-linux-gnu-g++ is missing (apt-get install g++-aarch64-linux-gnu)")
        pytest.skip("no aarch64-linux-gnu-g++ (Debian: apt-get install g++-aarch64-linux-gnu)")
    found = vectorised([cross])
    missing = [f"line {line}" for line, times in vector_loops().items() if found[(line, 16)] < times]
    assert not missing, "not vectorised for NEON: " + "; ".join(missing) + f"\nreport: {dict(found)}"
