# SPDX-License-Identifier: GPL-2.0-only
"""Compile and run the C++ unit tests of the pure physics kernels (no LAMMPS)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_kernels(tmp_path):
    cxx = shutil.which("c++") or shutil.which("g++")
    if cxx is None:
        pytest.fail("a C++ compiler (c++ or g++) is needed to build the kernel tests")
    exe = tmp_path / "test_kernels"
    # the plugin's flags, so that the vectorised batch kernel is what gets tested
    subprocess.run([cxx, "-std=c++17", "-O3", "-march=native", "-fno-math-errno", "-Wall", "-Werror",
                    f"-I{ROOT / 'src_lammps'}",
                    str(ROOT / "tests" / "kernels" / "test_kernels.cpp"), "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True)
    print(out.stdout)
    assert out.returncode == 0, out.stdout
    assert " 0 failed" in out.stdout
