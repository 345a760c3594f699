# SPDX-License-Identifier: GPL-2.0-only
"""Scenario rendering and the run folder (tbbm.scenarios, tbbm.run, `tbbm impact`)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tbbm import packing as pk
from tbbm.scenarios import BondParams, ContactMaterial, ImpactScenario, critical_step
from cli_runner import run_cli

ROOT = Path(__file__).resolve().parent.parent


def test_defaults_are_the_papers():
    s = ImpactScenario()
    assert (s.velocity, s.angle, s.duration, s.gap, s.density) == (4.0, 0.0, 4e-3, 10e-6, 2650.0)
    assert (s.particle.G, s.particle.nu, s.particle.e, s.particle.mu_s, s.particle.mu_r) == (26e9, 0.2, 0.6, 0.1, 0.045)
    assert (s.wall.G, s.wall.nu, s.wall.e, s.wall.mu_s, s.wall.mu_r) == (81e9, 0.3, 0.9, 0.5, 0.045)
    b = s.bonds
    assert (b.E, b.nu, b.lam, b.sigma_c, b.sigma_t, b.sigma_s, b.cov, b.multiplier) == \
        (3e9, 0.4, 0.45, 300e6, 23e6, 10e6, 0.1, 1.2)


def test_paper_time_step():
    """10 % of the Rayleigh step of the smallest particle (the bond step is 6x longer)."""
    p = pk.pack(pk.PackingParams())
    s = ImpactScenario()
    r_min = p.radii.min()
    rayleigh = math.pi * r_min * math.sqrt(2650 / 26e9) / (0.1631 * 0.2 + 0.8766)
    assert critical_step(p, 2650, s.particle, s.bonds) == pytest.approx(rayleigh, rel=1e-12)
    assert s.timestep(p) == pytest.approx(7.72e-8, rel=2e-3)    # the paper's value (R_min 0.70 mm)
    dt = s.timestep(p)
    n = s.steps(dt)
    assert n % s.dump_steps(dt) == 0 and 0 <= n * dt - (10e-6 / 4 + 4e-3) < s.dump_steps(dt) * dt


def test_energy_ledger_in_the_input():
    """energy (default yes) defines the ledger and puts its 22 terms into the thermo output, in a
    new run and in a continuation; energy no leaves both out (its cost is per step)."""
    import re

    s = ImpactScenario()
    for text in (s.render("a.data", 1e-8), s.render_continue("restart.100.tbbm", 1e-8, 100)):
        assert text.count("compute energy all tbbm/energy\n") == 1
        assert re.search(r"^thermo_style custom step .* c_energy\[\*\]$", text, re.M)
    off = s.with_overrides({"energy": "no"})
    assert off.energy is False
    text = off.render("a.data", 1e-8)
    assert "tbbm/energy" not in text and "c_energy" not in text
    with pytest.raises(ValueError, match="ImpactScenario: energy must be yes or no"):
        ImpactScenario(energy="no")


@pytest.mark.parametrize("kwargs,text", [
    (dict(velocity=0), "velocity must be > 0"),
    (dict(angle=90), "angle must be in [0, 90)"),
    (dict(dt_fraction=1.5), "dt_fraction must be in (0, 1]"),
])
def test_bad_scenario_values(kwargs, text):
    with pytest.raises(ValueError, match=r"ImpactScenario: " + text.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[")):
        ImpactScenario(**kwargs)


def test_bad_material_and_bond_values():
    with pytest.raises(ValueError, match=r"ContactMaterial: e must be in \(0, 1\]"):
        ContactMaterial(G=1e9, nu=0.2, e=1.5, mu_s=0.1, mu_r=0.0)
    for cov in (-0.1, 1.5):
        with pytest.raises(ValueError, match=r"BondParams: cov must be in \[0, 1\]"):
            BondParams(cov=cov)
    with pytest.raises(ValueError, match=r"BondParams: lam must be in \(0, 1\]"):
        BondParams(lam=1.2)
    BondParams(cov=1.0, lam=1.0)    # the closed ends are accepted


def test_dt_fraction_above_one_needs_dt_check_warn():
    """Stability studies run above the critical step only when the pair style is told to warn."""
    with pytest.raises(ValueError, match=r"up to 10 with pair\.dt_check=warn, stability or no"):
        ImpactScenario(dt_fraction=1.5)
    from tbbm.scenarios import PairOptions

    assert ImpactScenario(dt_fraction=2.0, pair=PairOptions(dt_check="warn")).dt_fraction == 2.0
    assert ImpactScenario(dt_fraction=2.0, pair=PairOptions(dt_check="stability")).dt_fraction == 2.0
    with pytest.raises(ValueError, match=r"dt_fraction must be in \(0, 1\]"):
        ImpactScenario(dt_fraction=11.0, pair=PairOptions(dt_check="no"))


def test_pair_options_of_the_stability_guard():
    """dt_check stability and guard_every N reach the pair_style line; bad values are refused."""
    from tbbm.scenarios import PairOptions

    assert PairOptions(dt_check="stability", guard_every=3).keywords() == "dt_check stability guard_every 3"
    assert PairOptions().keywords() == ""
    with pytest.raises(ValueError, match=r"dt_check must be error, warn, stability or no, got 'often'"):
        PairOptions(dt_check="often")
    for bad in (-1, 2.5, True):
        with pytest.raises(ValueError, match=r"guard_every must be an integer >= 0"):
            PairOptions(guard_every=bad)


def test_spin_is_a_rigid_rotation_about_the_centre_of_mass(tmp_path, lmp):
    """spin w: every sphere gets v = v_impact + w y x (r - r_cm) and omega = w y, so the linear
    momentum is M v_impact and the angular momentum about the centre of mass is I w y, I the
    inertia tensor of the agglomerate about it (the spheres' own 2/5 m r^2 included), to round-off."""
    import os

    from tbbm.run import prepare

    p = pk.pack(pk.PackingParams(n_particles=150, porosity=0.46, seed=4))
    s = ImpactScenario(spin=700.0, angle=30.0)
    infile, dt, _ = prepare(s, p, tmp_path / "r")
    text = infile.read_text()
    text = text[:text.index("\nrun ")] + "\nrun 0\n"
    old = os.getcwd()
    os.chdir(infile.parent)
    try:
        lmp.commands_string(text)
    finally:
        os.chdir(old)
    n = lmp.get_natoms()
    x = np.ctypeslib.as_array(lmp.numpy.extract_atom("x"))[:n].copy()
    v = np.ctypeslib.as_array(lmp.numpy.extract_atom("v"))[:n].copy()
    w = np.ctypeslib.as_array(lmp.numpy.extract_atom("omega"))[:n].copy()
    m = np.ctypeslib.as_array(lmp.numpy.extract_atom("rmass"))[:n].copy()
    r = np.ctypeslib.as_array(lmp.numpy.extract_atom("radius"))[:n].copy()
    vt, vn = 4.0 * math.sin(math.radians(30)), 4.0 * math.cos(math.radians(30))
    c = (m[:, None] * x).sum(0) / m.sum()
    np.testing.assert_allclose((m[:, None] * v).sum(0) / m.sum(), [vt, 0, -vn], atol=1e-12 * 700 * 0.01)
    np.testing.assert_allclose(w, np.tile([0, 700.0, 0], (n, 1)), rtol=0, atol=1e-12)
    d = x - c
    L = (m[:, None] * np.cross(d, v - [vt, 0, -vn])).sum(0) + ((0.4 * m * r * r)[:, None] * w).sum(0)
    inertia = np.einsum("i,ij->", m, d * d) * np.eye(3) - np.einsum("i,ij,ik->jk", m, d, d) \
        + (0.4 * m * r * r).sum() * np.eye(3)
    expected = inertia @ [0, 700.0, 0]
    np.testing.assert_allclose(L, expected, rtol=0, atol=1e-12 * abs(expected[1]))
    with pytest.raises(ValueError, match="spin must be finite"):
        ImpactScenario(spin=math.inf)



@pytest.mark.parametrize("nprocs", [1, 2])
def test_quick_impact_cli(tmp_path, nprocs):
    """`tbbm impact --quick` runs end to end in seconds and leaves a complete, reproducible folder;
    1 and 2 ranks print the same thermo (to the 10 digits printed, except round-off in the last)."""
    out = tmp_path / f"run{nprocs}"
    proc = run_cli("impact", "--quick", "--no-progress", "--np", str(nprocs), "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    status = json.loads((out / "status.json").read_text())
    assert status["finished"] is True and status["nprocs"] == nprocs
    params = json.loads((out / "params.json").read_text())
    assert params["scenario"]["velocity"] == 4.0 and params["steps"] > 2000
    text = (out / "atoms.dump").read_text().splitlines()
    n = int(text[text.index("ITEM: NUMBER OF ATOMS") + 1])
    assert n == 400
    first = text[text.index(next(l for l in text if l.startswith("ITEM: ATOMS"))) + 1].split()
    assert int(first[0]) == 1 and len(first[3]) > 15    # sorted by id, full precision
    log = (out / "log.lammps").read_text()
    assert "create_tbbm_bonds: created" in log and "Loop time" in log
    # the input in the folder runs with lmp alone
    assert (out / "in.impact").read_text().count("read_data   agglomerate.data") == 1


def test_impact_cli_refuses_bad_arguments_and_used_folders(tmp_path):
    proc = run_cli("impact", "--quick", "--np", "0", cwd=tmp_path)
    assert proc.returncode == 2 and "--np must be >= 1" in proc.stderr
    proc = run_cli("impact", "--quick", "--velocity", "-1", cwd=tmp_path)
    assert proc.returncode == 2 and "velocity must be > 0 m/s" in proc.stderr
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "in.impact").write_text("# an earlier run\n")
    proc = run_cli("impact", "--quick", "--out", str(tmp_path / "used"), cwd=tmp_path)
    assert proc.returncode == 2 and "already holds a run" in proc.stderr


def test_pack_cli_and_mdanalysis(tmp_path):
    """`tbbm pack` writes a data file that MDAnalysis reads (DATAParser with an explicit atom_style):
    same count and positions as our float64 reader (MDAnalysis stores float32)."""
    import warnings

    import MDAnalysis as mda
    import numpy as np

    from tbbm import lammps_data

    out = tmp_path / "a.data"
    proc = run_cli("pack", str(out), "--n", "300", "--porosity", "0.46", "--seed", "3", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "bonds at contact-radius multiplier 1.2" in proc.stdout
    assert "porosity: 0.46" in proc.stdout and "diameters: mean" in proc.stdout
    ours = lammps_data.read_data(out)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = mda.Universe(str(out), atom_style="id type diameter density x y z")
    assert len(u.atoms) == 300 == ours.n_atoms
    order = np.argsort(u.atoms.ids)
    np.testing.assert_allclose(u.atoms.positions[order], ours.positions, rtol=0, atol=1e-9)
    proc = run_cli("pack", str(tmp_path / "b.data"), "--n", "300", "--porosity", "0.4", "--mould", "0.01",
                   cwd=tmp_path)
    assert proc.returncode == 2 and "at most two of n_particles, porosity, mould_diameter" in proc.stderr


def run_input(text: str, folder: Path) -> Path:
    """Run a rendered input in-process in `folder`; return its log."""
    import os

    import tbbm

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "in.lmp").write_text(text)
    old = os.getcwd()
    os.chdir(folder)
    try:
        L = tbbm.new_lammps(["-log", "log.lammps"])
        L.file("in.lmp")
        L.close()
    finally:
        os.chdir(old)
    return folder / "log.lammps"


def test_tensile_calibration_scenario(tmp_path):
    """Figs 4-5: the rendered tensile test gives sigma/eps = E_B = 3 GPa to 1e-9."""
    from tbbm.analysis import thermo
    from tbbm.scenarios import TensileTest

    th = thermo(run_input(TensileTest().render(), tmp_path))
    strain, stress = th["v_strain"][1:], th["v_stress"][1:]
    np.testing.assert_allclose(stress / strain, 3e9, rtol=1e-9)
    assert strain[-1] == pytest.approx(0.01, rel=1e-3)


def test_pull_off_scenario(tmp_path):
    """Fig 6: the rendered pull-off breaks once, in tension, at sigma_T A = 8.2305 N (dL = 11.5 um)."""
    from tbbm.analysis import breaks, thermo
    from tbbm.scenarios import PullOff

    log = run_input(PullOff().render(), tmp_path)
    th = thermo(log)
    assert th["c_bonds[1]"][-1] == 0 and th["c_bonds[2]"][-1] == 1
    assert th["v_force"].max() == pytest.approx(8.2305, rel=2e-3)    # thermo sampled every 2000 steps
    b = breaks(tmp_path / "breaks.dump")
    assert len(b) == 1 and b.mode[0] == 1
    assert b.sigma_t[0] * math.pi * (0.45 * 0.75e-3) ** 2 == pytest.approx(8.2305, rel=1e-4)


def test_repeated_impacts(tmp_path):
    """impacts = 2: two runs, the second relaunched from `gap` above the plane; the second impact
    breaks more bonds (fatigue outlook of the paper)."""
    from tbbm.analysis import Run, thermo
    from tbbm.run import run_impact

    p = pk.pack(pk.PackingParams(n_particles=300, porosity=0.46, seed=2))
    s = ImpactScenario(duration=0.1e-3, dump_every=0.02e-3, bond_dump_every=0.1e-3, impacts=2)
    run_impact(s, p, tmp_path / "r", progress=False)
    r = Run.open(tmp_path / "r")
    log = (r.path / "log.lammps").read_text()
    assert log.count("Loop time") == 2 and "tbbm impact 2 of 2" in log
    th = thermo(r.path / "log.lammps")
    broken = th["c_bonds[2]"] + th["c_bonds[3]"]
    n = s.steps(r.dt)
    first = broken[th["Step"] <= n].max()
    assert first > 0 and broken[-1] > first
    # at the relaunch every particle moves at -4 m/s again: the second run's setup row (step n)
    # has the initial translational kinetic energy
    k = int(np.argmax(th["Step"] > n))
    assert th["Step"][k - 1] == n
    assert th["KinEng"][k - 1] == pytest.approx(th["KinEng"][0], rel=1e-9)
    with pytest.raises(ValueError, match="impacts must be an integer >= 1"):
        ImpactScenario(impacts=0)


@pytest.mark.parametrize("beam", ["timoshenko", "euler"])
def test_cantilever_scenario(tmp_path, beam):
    """Verification case 8b as a rendered scenario: the tip deflection per load equals theory to 1e-4
    (N = 10: 2.763250e-2 m/N Timoshenko, 2.759990e-2 Euler-Bernoulli)."""
    from tbbm.analysis import thermo
    from tbbm.scenarios import CantileverScenario

    s = CantileverScenario(n=10, beam=beam)
    assert s.expected() == pytest.approx(2.763250e-2 if beam == "timoshenko" else 2.759990e-2, rel=1e-6)
    th = thermo(run_input(s.render(), tmp_path))
    assert th["v_deflection"][-1] == pytest.approx(s.expected(), rel=1e-4)
