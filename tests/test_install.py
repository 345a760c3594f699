# SPDX-License-Identifier: GPL-2.0-only
"""Install plumbing: after `pip install .`, LAMMPS finds the tbbm plugin by itself.

Every check runs in a subprocess whose environment has no LD_LIBRARY_PATH,
LAMMPS_PLUGIN_PATH or TBBM_PLUGIN_DIR, so nothing is set up by hand: the
`lammps.plugins` entry point and `import tbbm` have to do it all.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from kernel_targets import runnable_targets

BIN = Path(sys.executable).parent
TIMEOUT = 180

# Uses pair_style tbbm with its defaults: only that the style exists and can
# be created is checked here, not its physics.
LMP_INPUT = """\
units           si
atom_style      sphere
atom_modify     map array
boundary        f f f
region          box block 0 0.01 0 0.01 0 0.01
create_box      1 box
pair_style      tbbm
plugin          list
print           "TBBM_INPUT_DONE"
"""


def _clean_env() -> dict:
    env = dict(os.environ)
    for key in ("LD_LIBRARY_PATH", "LAMMPS_PLUGIN_PATH", "TBBM_PLUGIN_DIR"):
        env.pop(key, None)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def _run(cmd: list, cwd: Path, **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=_clean_env(), capture_output=True,
        text=True, timeout=TIMEOUT, stdin=subprocess.DEVNULL, **kw,
    )
    print(proc.stdout[-4000:])
    print(proc.stderr[-4000:], file=sys.stderr)
    return proc


def _venv_tool(name: str) -> Path:
    path = BIN / name
    assert path.exists(), f"{name} not found next to {sys.executable}"
    return path


def _check_lmp_output(proc: subprocess.CompletedProcess) -> None:
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"LAMMPS failed (rc={proc.returncode}):\n{out[-3000:]}"
    assert "pair style plugin tbbm" in out, "plugin list does not show pair style tbbm"
    assert "TBBM_INPUT_DONE" in out
    assert "Ignoring load" not in out, "plugin folder listed twice on LAMMPS_PLUGIN_PATH"


def test_import_tbbm_then_lammps_without_ld_library_path(tmp_path: Path) -> None:
    code = (
        "import tbbm, lammps\n"
        "lmp = lammps.lammps(cmdargs=['-log', 'none', '-screen', 'none'])\n"
        "print('HAS_TBBM', lmp.has_style('pair', 'tbbm'))\n"
        "lmp.close()\n"
        "lmp = tbbm.new_lammps()\n"
        "lmp.close()\n"
        "print('OK')\n"
    )
    proc = _run([sys.executable, "-c", code], tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "HAS_TBBM True" in proc.stdout
    assert "OK" in proc.stdout


def test_plugin_dir_holds_the_plugin() -> None:
    import tbbm

    folder = Path(tbbm.plugin_dir())
    assert folder.is_absolute()
    assert sorted(p.name for p in folder.glob("*plugin.so")) == [tbbm.PLUGIN_FILE]
    assert Path(tbbm.plugin_path()).is_file()


def test_entry_point_is_registered() -> None:
    from importlib import metadata

    import tbbm

    eps = metadata.entry_points(group="lammps.plugins")
    ours = [ep for ep in eps if ep.name == "tbbm"]
    assert len(ours) == 1, f"lammps.plugins entry points: {list(eps)}"
    assert ours[0].load()() == tbbm.plugin_dir()


def test_lmp_runs_pair_style_tbbm(tmp_path: Path) -> None:
    (tmp_path / "in.plugin").write_text(LMP_INPUT)
    proc = _run([_venv_tool("lmp"), "-in", "in.plugin", "-log", "none"], tmp_path)
    _check_lmp_output(proc)


def test_mpirun_np2_lmp_runs_pair_style_tbbm(tmp_path: Path) -> None:
    (tmp_path / "in.plugin").write_text(LMP_INPUT)
    proc = _run(
        [_venv_tool("mpirun"), "-np", "2", _venv_tool("lmp"), "-in", "in.plugin", "-log", "none"],
        tmp_path,
    )
    _check_lmp_output(proc)
    assert "1 by 1 by 2 MPI processor grid" in proc.stdout


@pytest.mark.parametrize("first", ["tbbm", "lammps"])
def test_plugin_path_listed_once(tmp_path: Path, first: str) -> None:
    other = "lammps" if first == "tbbm" else "tbbm"
    code = (
        f"import {first}, {other}, os, tbbm\n"
        "parts = os.environ['LAMMPS_PLUGIN_PATH'].split(os.pathsep)\n"
        "assert parts.count(tbbm.plugin_dir()) == 1, parts\n"
        "print('OK')\n"
    )
    proc = _run([sys.executable, "-c", code], tmp_path)
    assert proc.returncode == 0 and "OK" in proc.stdout, proc.stderr[-3000:]


def test_cli_info(tmp_path: Path) -> None:
    """tbbm info says the plugin loads and names the beam kernel: the best target this CPU
    runs (tests/kernel_targets.py reads /proc/cpuinfo), or the one TBBM_KERNEL forces."""
    proc = _run([_venv_tool("tbbm"), "info"], tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "plugin loaded:      yes" in proc.stdout
    expect = os.environ.get("TBBM_KERNEL") or runnable_targets()[-1]
    assert f"beam kernel:        {expect} (" in proc.stdout, proc.stdout
