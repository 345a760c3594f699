# SPDX-License-Identifier: GPL-2.0-only
"""Compile and run the C++ unit tests of the pure physics kernels (no LAMMPS)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def build_and_run(tmp_path: Path, name: str, timeout: float | None = None) -> None:
    """Build tests/kernels/<name>.cpp with the plugin's flags, run it, and assert it printed 0 failed."""
    cxx = shutil.which("c++") or shutil.which("g++")
    if cxx is None:
        pytest.fail("a C++ compiler (c++ or g++) is needed to build the kernel tests")
    exe = tmp_path / name
    # the plugin's flags, so that the vectorised batch kernel is what gets tested
    subprocess.run([cxx, "-std=c++17", "-O3", "-march=native", "-fno-math-errno", "-Wall", "-Werror",
                    f"-I{ROOT / 'src_lammps'}",
                    str(ROOT / "tests" / "kernels" / f"{name}.cpp"), "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=timeout)
    print(out.stdout)
    assert out.returncode == 0, out.stdout
    assert " 0 failed" in out.stdout


def test_kernels(tmp_path):
    build_and_run(tmp_path, "test_kernels")


def test_cells(tmp_path):
    """The hashed cell list of tbbm_cells.h against brute force (dense, sparse, lattice at the
    cutoff, negative and far coordinates, n = 0 and 1, duplicates, NaN); runs in well under a
    second, the timeout catches a probe loop that never ends."""
    build_and_run(tmp_path, "test_cells", timeout=120)
