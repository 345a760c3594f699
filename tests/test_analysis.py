# SPDX-License-Identifier: GPL-2.0-only
"""tbbm.analysis on synthetic data with known answers and on a quick run."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from tbbm import analysis


def test_fragments_of_a_known_network():
    """Atoms 1-2-3 bonded, 4-5 bonded, 6 alone: three fragments of masses 3, 2, 1."""
    ids = np.array([6, 5, 4, 3, 2, 1])
    masses = np.ones(6)
    fr = analysis.fragments(ids, masses, np.array([1, 2, 4]), np.array([2, 3, 5]))
    assert fr.count == 3
    np.testing.assert_array_equal(fr.masses, [3, 2, 1])
    assert fr.largest_fraction == pytest.approx(0.5)
    assert fr.labels[ids.tolist().index(1)] == fr.labels[ids.tolist().index(3)]
    assert fr.labels[ids.tolist().index(4)] != fr.labels[ids.tolist().index(1)]
    # t10: fragments below 1/1000 of the total mass
    big = analysis.fragments(np.arange(1, 2002), np.ones(2001), np.arange(1, 2000), np.arange(2, 2001))
    assert big.count == 2 and big.t10() == pytest.approx(1 / 2001)


def test_local_dump_reader(tmp_path):
    p = tmp_path / "b.dump"
    p.write_text("ITEM: TIMESTEP\n10\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS mm mm mm\n0 1\n0 1\n0 1\n"
                 "ITEM: ENTRIES c[1] c[2]\n"
                 "ITEM: TIMESTEP\n20\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS mm mm mm\n0 1\n0 1\n0 1\n"
                 "ITEM: ENTRIES c[1] c[2]\n1 2\n3 4.5\n")
    snaps = analysis.read_local_dump(p)
    assert [s for s, _ in snaps] == [10, 20]
    assert snaps[0][1].shape[0] == 0
    np.testing.assert_array_equal(snaps[1][1], [[1, 2], [3, 4.5]])


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick") / "run"
    proc = subprocess.run([sys.executable, "-m", "tbbm.cli", "impact", "--quick", "--no-progress", "--no-report",
                           "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return analysis.Run.open(out)


def test_run_outputs_agree(quick_run):
    """Break records, thermo counts and the final bonds file tell the same story; the mean
    particle damage of the last dump equals broken/initial per particle from the bonds file."""
    r = quick_run
    b, th, fb = r.breaks(), r.thermo(), r.final_bonds()
    broken_thermo = th["c_bonds[2]"][-1] + th["c_bonds[3]"][-1] + th["c_bonds[4]"][-1]
    assert len(b) == broken_thermo == (~fb.intact).sum() > 0
    assert set(np.unique(b.mode)) <= {1, 2, 3}
    ids = np.unique(np.concatenate([fb.id_a, fb.id_b]))
    initial = np.zeros(ids.max() + 1)
    broken = np.zeros(ids.max() + 1)
    np.add.at(initial, fb.id_a, 1)
    np.add.at(initial, fb.id_b, 1)
    np.add.at(broken, fb.id_a[~fb.intact], 1)
    np.add.at(broken, fb.id_b[~fb.intact], 1)
    n_atoms = 400
    ratio = np.where(initial[1:n_atoms + 1] > 0, broken[1:n_atoms + 1] / np.maximum(initial[1:n_atoms + 1], 1), 0)
    t, d = r.damage()
    assert t[0] == pytest.approx(-r.t0)
    assert d[0] == 0 and d[-1] == pytest.approx(ratio.mean(), rel=1e-12)
    fr = r.fragments()
    assert fr.count >= 2 and 0 < fr.largest_fraction < 1


def test_open_refuses_unfinished_runs(tmp_path):
    (tmp_path / "status.json").write_text('{"finished": false}')
    with pytest.raises(ValueError, match="is not a finished run"):
        analysis.Run.open(tmp_path)


def test_report(quick_run):
    """`tbbm report` writes the table and the figures (PNG files that matplotlib made)."""
    proc = subprocess.run([sys.executable, "-m", "tbbm.cli", "report", str(quick_run.path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    rep = quick_run.path / "report" / "report.md"
    text = rep.read_text()
    b = quick_run.final_bonds()
    assert f"| bonds created | {len(b.id_a)} |" in text
    assert "| bond damage (broken / created bonds) |" in text
    assert "| mean particle damage ratio at the end (Fig 13a" in text
    for png in ("damage_energy.png", "bonds.png", "fields.png", "snapshots.png", "force_rose.png",
                "fragments.png", "bond_network.png"):
        data = (rep.parent / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000
    proc = subprocess.run([sys.executable, "-m", "tbbm.cli", "report", str(quick_run.path.parent / "nope")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "nope: no such folder" in proc.stderr


def test_vtk_files(quick_run):
    """particles.vtk holds every particle with radius and damage; bonds.vtk every bond with its state."""
    from tbbm.export import write_vtk

    p, q = write_vtk(quick_run, quick_run.path / "vtk")
    text = p.read_text().splitlines()
    assert text[4] == "POINTS 400 double" and "SCALARS damage double 1" in text
    b = quick_run.final_bonds()
    lines = q.read_text().splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith("LINES"))
    assert lines[k] == f"LINES {len(b.id_a)} {3 * len(b.id_a)}"
    states = np.array(lines[lines.index("LOOKUP_TABLE default") + 1:], dtype=int)
    np.testing.assert_array_equal(states, b.state)


def test_series(quick_run):
    """Fig 13/14 series: before contact every particle moves at -4 m/s (so the mean is -4 and the
    horizontal speed 0); the centre of mass only goes down in the first 0.2 ms."""
    s = quick_run.series()
    assert s["vz"][0] == pytest.approx(-4.0, rel=1e-6)
    assert s["vh"][0] == pytest.approx(0.0, abs=1e-9)
    assert s["displacement"][0] == 0 and np.all(np.diff(s["z_com"]) < 0)
    np.testing.assert_allclose(s["damage"], quick_run.damage()[1], rtol=1e-12)


def test_force_rose_of_known_bonds():
    """Two horizontal bonds in tension (2 N and 4 N, opposite axes: the same sector) and one
    vertical bond in compression (3 N): means 3 N tension in the sector centred on 0 degrees,
    3 N compression in the one centred on 90 degrees, nothing elsewhere."""
    n = np.array([[1.0, 0, 0], [-1.0, 0, 1e-9], [0, 0, 1.0]])
    f = np.array([2.0, 4.0, -3.0])
    centres, mt, mc = analysis.force_rose(n, f, bins=18)
    assert centres[0] == 0 and centres[9] == pytest.approx(np.pi / 2)
    assert mt[0] == pytest.approx(3.0) and mc[0] == 0
    assert mc[9] == pytest.approx(3.0) and mt[9] == 0
    assert mt.sum() == pytest.approx(3.0) and mc.sum() == pytest.approx(3.0)


def test_bond_snapshots(quick_run):
    snaps = quick_run.bond_snapshots()
    assert len(snaps) >= 2
    t, a = snaps[-1]
    assert a.shape[1] == len(analysis.BOND_COLUMNS)
    np.testing.assert_allclose(np.linalg.norm(a[:, 14:17], axis=1), 1.0, atol=1e-9)    # unit axes


def test_analyze_cli(quick_run):
    import json

    proc = subprocess.run([sys.executable, "-m", "tbbm.cli", "analyze", str(quick_run.path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = json.loads((quick_run.path / "analysis.json").read_text())
    assert out["bonds created"] == str(len(quick_run.final_bonds().id_a))
    assert "fragments (intact-bond clusters)" in proc.stdout


def test_frames_are_in_simulation_coordinates(quick_run):
    """MDAnalysis shifts dump positions by the (shrink-wrapped, moving) box origin; frames() puts
    them back: the first frame equals the data file's positions to float32 precision."""
    from tbbm import lammps_data

    data = lammps_data.read_data(quick_run.path / "agglomerate.data")
    _, x, _ = next(quick_run.frames(("damage",)))
    np.testing.assert_allclose(x, data.positions, rtol=0, atol=1e-8)


def test_fracture_zone_of_a_known_cone():
    """Damaged particles filling a cone of height 10 mm and base radius 5 mm on z = 0 (undamaged
    ones above it): the zone reports the damaged count and mean, the height and base radius as
    percentiles (98th of z: 1 - 0.02^(1/3) = 0.73 of the height for a cone's volume; 95th of the
    base radius: sqrt(0.95) of it, uniform in the disc), within the sampling error of 40,000
    points."""
    rng = np.random.default_rng(0)
    x = rng.uniform([-8e-3, -8e-3, 0], [8e-3, 8e-3, 16e-3], size=(40000, 3))
    r = np.hypot(x[:, 0], x[:, 1])
    inside = r <= 5e-3 * (1 - x[:, 2] / 10e-3)
    damage = np.where(inside, 0.6, 0.0)
    z = analysis.FractureZone.of(x, damage, layer=0.3e-3)
    assert z.count == inside.sum() and z.mean_damage == pytest.approx(0.6)
    assert z.height == pytest.approx((1 - 0.02 ** (1 / 3)) * 10e-3, rel=0.03)
    assert z.base_radius == pytest.approx(0.95 ** 0.5 * 5e-3, rel=0.03)
    assert z.half_angle == pytest.approx(np.degrees(np.arctan2(z.base_radius, z.height)))
    assert analysis.FractureZone.of(x, np.zeros(len(x))).count == 0


def test_elevation_rose_of_known_bonds():
    """The rose's angle is the elevation of the bond axis from the plane (Fig 19), in 3D: bonds
    along x and along -y are both horizontal (sector of 0-10 deg), one along z vertical (80-90),
    opposite axes at 45 deg the same sector (40-50)."""
    n = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0], [1, 0, 1], [-1, 0, -1], [0, 1, -1]]) * 1.0
    n[3:] /= np.sqrt(2)
    f = np.array([2.0, 4.0, -3.0, 1.0, 5.0, -2.0])
    centres, mt, mc = analysis.elevation_rose(n, f, bins=9)
    np.testing.assert_allclose(np.degrees(centres), np.arange(5, 90, 10))
    assert mt[0] == pytest.approx(3.0) and mc[0] == 0
    assert mc[8] == pytest.approx(3.0) and mt[8] == 0
    assert mt[4] == pytest.approx(3.0) and mc[4] == pytest.approx(2.0)
    assert mt.sum() == pytest.approx(6.0) and mc.sum() == pytest.approx(5.0)


def test_cone_in_initial_coordinates(quick_run):
    """The fracture zone is the last frame's damage on the first frame's positions, where it is a
    cone inside the agglomerate; on the flattened debris it is wider than the agglomerate."""
    frames = list(quick_run.frames(("damage",)))
    x0, x1, d = frames[0][1], frames[-1][1], frames[-1][2]["damage"]
    z = quick_run.fracture_zone()
    assert z == analysis.FractureZone.of(x0, d)
    radius = 0.5 * (x0[:, 0].max() - x0[:, 0].min())
    assert 0 < z.base_radius < radius and z.height < 2 * radius
    assert quick_run.fracture_zone(initial=False) == analysis.FractureZone.of(x1, d)


def test_report_items(quick_run, tmp_path):
    """The report names each damage measure, gives peaks with their times, writes the time series
    as CSV, and puts the force rose at the per-bond dump nearest the time asked for."""
    from tbbm.report import headline, rose_snapshots, write_report, write_series_csv

    r = quick_run
    th = r.thermo()
    t = th["Step"] * r.dt - r.t0
    rows = dict(headline(r))
    k = int(np.argmax(np.abs(th["f_wall[3]"])))
    assert rows["peak wall force (normal)"] == f"{th['f_wall[3]'][k]:.4g} N at t = {t[k] * 1e3:.4f} ms"
    k = int(np.argmax(th["c_rot"]))
    assert rows["peak rotational kinetic energy"].endswith(f"uJ at t = {t[k] * 1e3:.4f} ms")
    b = r.final_bonds()
    assert rows["bond damage (broken / created bonds)"] == f"{(~b.intact).sum() / len(b.id_a):.4f}"
    key = next(q for q in rows if q.startswith("mean particle damage ratio at the end (Fig 13a"))
    assert rows[key] == f"{r.damage()[1][-1]:.4f}"

    p1, p2 = write_series_csv(r, tmp_path)
    a = np.genfromtxt(p1, delimiter=",", names=True)
    np.testing.assert_allclose(a["time_s"], t, rtol=1e-9)
    np.testing.assert_allclose(a["rotational_ke_J"], th["c_rot"], rtol=1e-9)
    np.testing.assert_allclose(a["broken_tension"], th["c_bonds[2]"])
    f = np.genfromtxt(p2, delimiter=",", names=True)
    np.testing.assert_allclose(f["mean_particle_damage"], r.damage()[1], rtol=1e-9, atol=1e-12)

    snaps = r.bond_snapshots()
    assert len(snaps) >= 3
    want = 0.5 * (snaps[1][0] + snaps[2][0]) - 1e-9    # nearer the second snapshot
    assert [s[0] for s in rose_snapshots(r, want)] == [snaps[1][0]]
    assert len(rose_snapshots(r, None)) == len(snaps)


def test_report_reads_each_file_once(quick_run, monkeypatch):
    """A report reads the log, each dump, the bonds file and the data file once."""
    from tbbm import lammps_data
    from tbbm import report as rep

    calls = {}

    def counted(mod, name):
        real = getattr(mod, name)

        def wrapper(*a, **k):
            calls[name] = calls.get(name, 0) + 1
            return real(*a, **k)
        monkeypatch.setattr(mod, name, wrapper)

    for mod, name in ((analysis, "thermo"), (analysis, "read_local_dump"), (analysis, "read_bonds"),
                      (lammps_data, "read_data"), (analysis, "read_atom_dump")):
        counted(mod, name)
    r = analysis.Run.open(quick_run.path)    # a fresh Run: nothing read yet
    monkeypatch.setattr(analysis.Run, "open", classmethod(lambda cls, *a, **k: r))
    rep.write_report(r.path)
    assert calls == {"thermo": 1, "read_local_dump": 2, "read_bonds": 1, "read_data": 1, "read_atom_dump": 1}, calls    # read_local_dump: bonds.dump and breaks.dump


@pytest.mark.parametrize("name,keep", [("atoms.dump", 0.5), ("atoms.dump", 0.0), ("log.lammps", 0.0)])
def test_a_cut_file_of_a_finished_run_is_refused(quick_run, tmp_path, name, keep):
    """A finished run's status.json holds the sizes its dumps and log had: a file cut since
    (half the last frames gone, emptied) stops tbbm analyze with one line (read as it is, it
    would give a wrong 'damage at the end' or raise IndexError/ValueError)."""
    import shutil

    from cli_runner import one_line_error, run_cli

    folder = tmp_path / "cut"
    shutil.copytree(quick_run.path, folder)
    data = (folder / name).read_bytes()
    (folder / name).write_bytes(data[:int(keep * len(data))])
    err = one_line_error(run_cli("analyze", str(folder), cwd=tmp_path))
    assert f"{name} is shorter than the run left it" in err and "rerun it" in err, err
    assert run_cli("analyze", str(quick_run.path), cwd=tmp_path).returncode == 0


def test_a_killed_run_without_status_is_reported_as_partial(quick_run, tmp_path):
    """SIGKILL leaves no status.json; tbbm continue goes on from such a folder, and tbbm report
    reports its finished part too and says what it is."""
    import shutil

    from cli_runner import run_cli

    folder = tmp_path / "killed"
    shutil.copytree(quick_run.path, folder)
    (folder / "status.json").unlink()
    proc = run_cli("report", str(folder), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    text = (folder / "report" / "report.md").read_text()
    assert "partial: killed without a status.json (or still running)" in text
