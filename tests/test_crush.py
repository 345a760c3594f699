# SPDX-License-Identifier: GPL-2.0-only
"""tbbm crush: the platens' scene against theory and itself.

- A bonded doublet and a 2 x 2 x 3 bonded lattice crushed elastically: the force-displacement
  curve is that of the Hertz contacts at the two platens in series with the bonds (two per
  column) and the columns in parallel, from theory (1 %).
- The two platens' forces agree (force balance) while the agglomerate is loaded.
- The quick crush stops on its own once the force fell by half after its peak, and breaks the
  same bonds on 1 and 2 ranks.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tbbm.analysis import Run
from tbbm.crush import CrushScenario, curve
from tbbm.packing_io import load_packing
from tbbm.run import run_scene
from tbbm.scenarios import BondParams, glass, steel

from cli_runner import run_cli
from mpi_runner import needs_mpi

R = 1e-3


def packing_of(tmp_path, centres, name="p.txt"):
    path = tmp_path / name
    path.write_text("x y z r\n" + "\n".join(f"{x:.17g} {y:.17g} {z:.17g} {R}" for x, y, z in centres) + "\n")
    return load_packing(path)


def e_star() -> float:
    """Hertz modulus of a glass sphere on a steel platen (fix tbbm/wall's E*)."""
    gl, st = glass(), steel()
    e_gl, e_st = 2 * gl.G * (1 + gl.nu), 2 * st.G * (1 + st.nu)
    return 1.0 / ((1 - gl.nu**2) / e_gl + (1 - st.nu**2) / e_st)


def theory_force(delta: float, bonds_in_series: int, columns: int, bonds: BondParams) -> float:
    """Force of `columns` columns in parallel, each two Hertz contacts (R* = R) in series with
    `bonds_in_series` bonds of stiffness E pi (lam R)^2 / 2R, at platen displacement delta."""
    ka = bonds.E * math.pi * (bonds.lam * R) ** 2 / (2 * R)
    es = e_star()

    def gap(f):
        hertz = (3 * f / (4 * es * math.sqrt(R))) ** (2.0 / 3.0)
        return 2 * hertz + bonds_in_series * f / ka - delta

    return columns * brentq(gap, 0.0, 1e4)


def crush(tmp_path, centres, strain: float, name: str):
    packing = packing_of(tmp_path, centres)
    # unbreakable, uniform bonds: the elastic curve; slow: 1.3 ms of loading, ~50 periods of the
    # stiffest mode, so that the inertia is far below the tolerance
    bonds = BondParams(sigma_c=1e12, sigma_t=1e12, sigma_s=1e12, cov=0.0)
    scene = CrushScenario(speed=0.01, max_strain=strain, check_every=strain / 4, bonds=bonds, energy=False,
                          thermo_every=50, dump_every=0.2e-3, bond_dump_every=0.2e-3, packing=packing.params)
    run_scene(scene, packing, tmp_path / name, progress=False)
    return Run.open(tmp_path / name), bonds


@pytest.mark.parametrize("case", ["doublet", "lattice"])
def test_elastic_crush_against_theory(tmp_path, case):
    if case == "doublet":
        centres = [(0, 0, R), (0, 0, 3 * R)]
        series, columns, height = 1, 1, 4 * R
    else:
        centres = [(x, y, z) for x in (0, 2 * R) for y in (0, 2 * R) for z in (R, 3 * R, 5 * R)]
        series, columns, height = 2, 4, 6 * R
    strain = 20e-6 / height
    run, bonds = crush(tmp_path, centres, strain, case)
    c = curve(run)
    assert json.loads((run.path / "status.json").read_text())["finished"]
    assert c.displacement[-1] == pytest.approx(20e-6, rel=0.02)
    want = np.array([theory_force(d, series, columns, bonds) for d in c.displacement])
    late = c.displacement > 5e-6    # past the first contact's transient
    # 1 %: the contacts' damping (e = 0.9 at the platens) and the slow loading's inertia
    assert np.abs(c.force_top[late] - want[late]).max() < 0.01 * want[late].max()
    # force balance: the bottom platen carries what the top one pushes
    assert np.abs(c.force_top[late] - c.force_bottom[late]).max() < 0.01 * want[late].max()
    # the secant stiffness of the curve, against the theory's between the same forces
    assert c.stiffness == pytest.approx(_theory_secant(c, series, columns, bonds), rel=0.02)


def _theory_secant(c, series, columns, bonds) -> float:
    d = np.linspace(0, c.displacement[-1], 2001)
    f = np.array([theory_force(x, series, columns, bonds) for x in d])
    peak = c.peak_force
    d10, d40 = np.interp(0.1 * peak, f, d), np.interp(0.4 * peak, f, d)
    return 0.3 * peak / (d40 - d10)


def test_quick_crush_stops_after_the_peak_and_reports(tmp_path):
    """tbbm crush --quick: stops once the force averaged over a check interval fell below half
    its peak (before max_strain), and its report leads with the peak force and the figure."""
    proc = run_cli("crush", "--quick", "--out", "q", "--no-progress", cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    log = (tmp_path / "q" / "log.lammps").read_text()
    assert "tbbm crush: stopped at step" in log
    run = Run.open(tmp_path / "q")
    c = curve(run)
    scene = run.scene
    assert c.displacement[-1] < scene.max_displacement()
    chunk = scene.check_steps(run.dt)
    th = run.thermo()
    step = th["Step"]
    last = (step > step[-1] - chunk) & (step <= step[-1])
    assert c.force_top[-int(last.sum()):].mean() < 0.55 * c.peak_force    # the stop's criterion, mean over rows
    assert c.first_failure_force < c.peak_force and c.work_to_fracture > 0
    text = (tmp_path / "q" / "report" / "report.md").read_text()
    results = text.index("## Results")
    assert text.index("peak (fracture) force") > results and text.index("![force_displacement]") < \
        text.index("## Parameters")
    assert "| speed | 0.2 | m/s |" in text


@needs_mpi
def test_crush_breaks_the_same_bonds_on_one_and_two_ranks(tmp_path):
    broken = {}
    for n in (1, 2):
        proc = run_cli("crush", "--quick", "--out", f"np{n}", "--np", str(n), "--no-progress", "--no-report",
                       cwd=tmp_path, timeout=300)
        assert proc.returncode == 0, proc.stderr
        b = Run.open(tmp_path / f"np{n}").final_bonds()
        broken[n] = {(int(a), int(c), int(s)) for a, c, s in zip(b.id_a, b.id_b, b.state) if s != 0}
    assert broken[1] and broken[1] == broken[2]


def test_a_sweep_of_crushes_compares_the_crush_numbers(tmp_path):
    """tbbm sweep --scene crush runs tbbm crush per point and compares the crush's own numbers
    (the peak force of each run's analysis.json)."""
    proc = run_cli("sweep", "--scene", "crush", "--quick", "--vary", "speed=0.2", "--out", "sw", cwd=tmp_path,
                   timeout=300)
    assert proc.returncode == 0, proc.stderr
    text = (tmp_path / "sw" / "comparison.md").read_text()
    assert text.startswith("# tbbm sweep of crush: comparison") and "peak (fracture) force (N)" in text
    (run,) = (tmp_path / "sw" / "runs").iterdir()
    peak = json.loads((run / "analysis.json").read_text())["numbers"]["peak_force_N"]
    assert f"| 0.2 | 1 | {peak:.4g} ± 0 |" in text
    assert json.loads((run / "params.json").read_text())["scene"] == "crush"


def test_a_crush_over_the_step_budget_names_its_own_flags(tmp_path):
    from cli_runner import one_line_error  # noqa: PLC0415

    err = one_line_error(run_cli("crush", "--speed", "0.001", "--out", "slow", cwd=tmp_path))
    assert "over the budget of 5000000 steps (--max-steps); check --speed and --max-strain" in err
    assert not (tmp_path / "slow").exists()
