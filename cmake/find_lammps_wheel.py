# SPDX-License-Identifier: GPL-2.0-only
"""Locate the LAMMPS PyPI wheel for CMakeLists.txt (prints key=value lines).

Keys: pkg (the lammps package folder), include (<pkg>/include/lammps),
version (lammps.__version__, e.g. 20250722), dist_version (the wheel's own
version, e.g. 2025.7.22.4.0) and mpi_include (folder holding mpi.h, empty if
none was found).

The lammps package is located without importing it: importing it would run
its `lammps.plugins` entry-point hook (and with it an installed tbbm).
"""

from __future__ import annotations

import importlib.util
import os
import re
import sys
import sysconfig
from importlib import metadata


def _mpi_include_candidates(pkg: str) -> list[str]:
    cands: list[str] = []
    # 1. the mpich wheel's own file list (works in pip's isolated build envs)
    try:
        for f in metadata.files("mpich") or []:
            if f.name == "mpi.h":
                cands.append(os.path.dirname(os.path.abspath(str(f.locate()))))
    except metadata.PackageNotFoundError:
        pass
    # 2. <prefix>/include of the environment the lammps package sits in:
    #    <prefix>/lib/pythonX.Y/site-packages/lammps -> <prefix>/include
    cands.append(os.path.abspath(os.path.join(pkg, "..", "..", "..", "..", "include")))
    # 3. the interpreter's prefixes
    for prefix in (sys.prefix, sys.exec_prefix, sysconfig.get_config_var("prefix") or ""):
        if prefix:
            cands.append(os.path.join(prefix, "include"))
    return cands


def main() -> int:
    spec = importlib.util.find_spec("lammps")
    if spec is None or not spec.origin:
        print("the Python package 'lammps' is not installed", file=sys.stderr)
        return 1
    pkg = os.path.dirname(os.path.abspath(spec.origin))
    with open(spec.origin, encoding="utf-8") as fh:
        m = re.search(r"^__version__\s*=\s*(\d{8})\s*$", fh.read(), re.MULTILINE)
    if m is None:
        print(f"no __version__ = YYYYMMDD line in {spec.origin}", file=sys.stderr)
        return 1
    version = m.group(1)
    try:
        dist_version = metadata.version("lammps")
    except metadata.PackageNotFoundError:
        dist_version = "unknown"
    mpi_include = next(
        (d for d in _mpi_include_candidates(pkg) if os.path.isfile(os.path.join(d, "mpi.h"))), ""
    )
    print(f"pkg={pkg}")
    print(f"include={os.path.join(pkg, 'include', 'lammps')}")
    print(f"version={version}")
    print(f"dist_version={dist_version}")
    print(f"mpi_include={mpi_include}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
