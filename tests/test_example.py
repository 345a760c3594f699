# SPDX-License-Identifier: GPL-2.0-only
"""inputs/impact is the paper's case as `tbbm example` writes it from ImpactScenario (one impact
input for the driver, the example and the bench): regenerating it gives the committed files,
and it runs with lmp on 1 and 2 ranks to the same thermo output."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from cli_runner import run_cli
from mpi_runner import mpi_run, needs_mpi

from tbbm.analysis import thermo

EXAMPLE = Path(__file__).resolve().parent.parent / "inputs" / "impact"


def test_example_is_what_the_scenario_renders(tmp_path):
    proc = run_cli("example", str(tmp_path / "ex"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in ("in.impact", "agglomerate.data"):
        assert (tmp_path / "ex" / name).read_text() == (EXAMPLE / name).read_text(), \
            f"inputs/impact/{name} is out of date: regenerate it with `tbbm example inputs/impact`"


@needs_mpi
def test_example_runs_the_same_on_1_and_2_ranks(tmp_path):
    text = "variable steps index 300\n" + (EXAMPLE / "in.impact").read_text()
    tables = []
    for n in (1, 2):
        work = tmp_path / f"np{n}"
        work.mkdir()
        shutil.copyfile(EXAMPLE / "agglomerate.data", work / "agglomerate.data")
        mpi_run(n, work, text, timeout=300)
        tables.append(thermo(work / "log.lammps"))
    a, b = tables
    assert a["Step"][-1] == 300 and a["c_bonds[2]"][-1] > 0    # bonds broke: the impact happened
    for key in a:
        np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-12, err_msg=key)
