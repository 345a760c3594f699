# SPDX-License-Identifier: GPL-2.0-only
"""The beam kernel targets the plugin compiles (src_lammps/tbbm_kernel_targets.cpp) and the
ones this CPU runs, read from /proc/cpuinfo independently of the plugin's own choice."""

from __future__ import annotations

import platform
from pathlib import Path

X86 = platform.machine() in ("x86_64", "AMD64")
#: instruction sets of each x86-64 level beyond the one below it (as /proc/cpuinfo names them)
X86_LEVELS = (("x86-64", set()), ("x86-64-v3", {"avx2", "fma", "bmi1", "bmi2"}),
              ("x86-64-v4", {"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"}))


def cpu_flags() -> set[str]:
    info = Path("/proc/cpuinfo")
    text = info.read_text() if info.exists() else ""
    return set(next((ln.split(":", 1)[1].split() for ln in text.splitlines() if ln.startswith("flags")), []))


def runnable_targets() -> list[str]:
    """The compiled targets this CPU runs, lowest first (on other architectures: generic)."""
    if not X86:
        return ["generic"]
    flags, names = cpu_flags(), []
    for name, needs in X86_LEVELS:
        if not needs <= flags:
            break
        names.append(name)
    return names
