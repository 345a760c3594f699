# SPDX-License-Identifier: GPL-2.0-only
"""Running an input under `mpirun -np N lmp` from the tests (one copy for all test files)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import tbbm

BIN = Path(sys.executable).parent
MPIRUN = BIN / "mpirun" if (BIN / "mpirun").exists() else shutil.which("mpirun")
LMP = BIN / "lmp" if (BIN / "lmp").exists() else shutil.which("lmp")
needs_mpi = pytest.mark.skipif(not (MPIRUN and LMP), reason="needs mpirun and the lmp launcher next to python")


def plugin_guard() -> str:
    """Input line that loads the plugin if the launcher did not (entry points missing)."""
    return f'if "$(is_available(pair,tbbm)) == 0" then "plugin load {tbbm.plugin_path()}"\n'


def mpi_run(nproc: int, workdir: Path, script: str, timeout: float = 120.0) -> str:
    """Run `script` with mpirun -np nproc lmp in workdir; return the log text."""
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.lmp").write_text(plugin_guard() + script)
    env = dict(os.environ, TBBM_PLUGIN_DIR=tbbm.plugin_dir(), OMP_NUM_THREADS="1")
    # own session, so that a hung run can be killed with all its ranks (mpirun
    # killed alone would leave them spinning)
    proc = subprocess.Popen([str(MPIRUN), "-np", str(nproc), str(LMP), "-in", "in.lmp", "-log", "log.lammps",
                             "-screen", "none"], cwd=workdir, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    log = (workdir / "log.lammps").read_text() if (workdir / "log.lammps").exists() else ""
    assert proc.returncode == 0, f"mpirun -np {nproc} failed ({proc.returncode}):\n{log[-3000:]}\n{err[-2000:]}"
    return log
