# SPDX-License-Identifier: GPL-2.0-only
"""Compile and run the C++ unit tests of the pure physics kernels (no LAMMPS)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from kernel_targets import X86, runnable_targets

ROOT = Path(__file__).resolve().parent.parent


def kernel_target_flags() -> list[str]:
    """The flags CMakeLists.txt gives src_lammps/tbbm_kernel_targets.cpp: the x86-64 baseline
    on x86 (each kernel function there raises its own target), the native target elsewhere."""
    return ["-march=x86-64", "-mtune=generic"] if X86 else ["-march=native"]


def build_and_run(tmp_path: Path, name: str, timeout: float | None = None, extra: tuple[str, ...] = ()) -> str:
    """Build tests/kernels/<name>.cpp with the plugin's flags (and the sources in extra, with
    kernel_target_flags), run it, assert it printed 0 failed and return what it printed."""
    cxx = shutil.which("c++") or shutil.which("g++")
    if cxx is None:
        pytest.fail("a C++ compiler (c++ or g++) is needed to build the kernel tests")
    exe = tmp_path / name
    common = ["-std=c++17", "-O3", "-fno-math-errno", "-Wall", "-Werror", f"-I{ROOT / 'src_lammps'}"]
    objects = []
    for k, src in enumerate(extra):
        obj = tmp_path / f"{name}_{k}.o"
        subprocess.run([cxx, *common, *kernel_target_flags(), "-c", str(ROOT / src), "-o", str(obj)], check=True)
        objects.append(str(obj))
    # the plugin's flags, so that the code under test is what the plugin runs
    subprocess.run([cxx, *common, "-march=native", str(ROOT / "tests" / "kernels" / f"{name}.cpp"), *objects,
                    "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=timeout)
    print(out.stdout)
    assert out.returncode == 0, out.stdout
    assert " 0 failed" in out.stdout
    return out.stdout


def test_kernels(tmp_path):
    """Every kernel, and the batched step of every compiled target this CPU runs against the
    scalar step (1e-13); the choice of target is the highest one the CPU runs."""
    out = build_and_run(tmp_path, "test_kernels", extra=("src_lammps/tbbm_kernel_targets.cpp",))
    ran = [line.split()[-1] for line in out.splitlines() if line.startswith("batch kernel ")]
    chosen = next(line.split()[2] for line in out.splitlines() if line.startswith("kernel chosen "))
    assert ran and ran[-1] == chosen, out
    expect = runnable_targets()
    assert ran == expect, f"kernels run {ran}, expected from /proc/cpuinfo {expect}"


def test_cells(tmp_path):
    """The hashed cell list of tbbm_cells.h against brute force (dense, sparse, lattice at the
    cutoff, negative and far coordinates, n = 0 and 1, duplicates, NaN); runs in well under a
    second, the timeout catches a probe loop that never ends."""
    build_and_run(tmp_path, "test_cells", timeout=120)


def test_fit_rotation(tmp_path):
    """A particle's rigid turn recovered from its bond directions (tbbm_fit_rotation.h) to
    1e-13 over 2000 random turns and bond sets; parallel directions are refused."""
    build_and_run(tmp_path, "test_fit_rotation", timeout=60)


def test_break_log(tmp_path):
    """The break log's bookkeeping (tbbm_break_log.h): counted without readers, kept until every
    reader passed, a deleted reader holds nothing back."""
    build_and_run(tmp_path, "test_break_log", timeout=60)
