# SPDX-License-Identifier: GPL-2.0-only
"""The scene protocol (tbbm.scene): a new scene is one class.

A scene written here, in the test, and registered: a bonded agglomerate at rest on a plane under
gravity.  Without any other change to tbbm it runs through tbbm.run, reopens as a Run, is
analysed and reported, is a command of the CLI (with --quick, --set, --list-params and
--packing), and is known again from its run folder.  Its outcome is checked against statics: the
plane carries the weight m g.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from tbbm import cli
from tbbm.analysis import Run
from tbbm.packing import PackingParams
from tbbm.packing_io import load_packing
from tbbm.report import write_report
from tbbm.run import run_scene
from tbbm.scenarios import HEADER, BondParams, ContactMaterial, PairOptions, glass, steel
from tbbm.scene import SCENES, Scene, register, scene_from_params, thermo_keywords


@dataclass
class RestScenario(Scene):
    """An agglomerate set down on a plane, left to settle under gravity for `duration`."""

    duration: float = 2e-3
    gravity: float = 9.81
    density: float = 2650.0
    particle: ContactMaterial = field(default_factory=glass)
    plane: ContactMaterial = field(default_factory=steel)
    bonds: BondParams = field(default_factory=BondParams)
    dt_fraction: float = 0.2
    dump_every: float = 0.5e-3
    restart_every: float = 0.0
    thermo_every: int = 100
    dumps: bool = True
    energy: bool = False
    pair: PairOptions = field(default_factory=PairOptions)
    packing: PackingParams = field(default_factory=PackingParams)

    name: ClassVar[str] = "rest"
    title: ClassVar[str] = "agglomerate at rest on a plane"
    summary: ClassVar[str] = "settle an agglomerate on a plane under gravity"
    input_file: ClassVar[str] = "in.rest"
    QUICK: ClassVar[dict] = {"duration": 1e-3}
    flags: ClassVar[tuple] = (("--duration", "duration", float, "settling time, s"),)
    THERMO: ClassVar[dict] = {"time": "v_t", "kinetic": "KinEng", "plane_force": "f_plane[4]", "intact": "c_bonds[1]"}
    main_force: ClassVar[tuple] = ("plane_force", "plane force (N)")

    def time_origin(self) -> float:
        return 0.0

    def simulated_time(self) -> float:
        return self.duration

    def steps(self, dt: float) -> int:
        k = self.dump_steps(dt)
        return int(np.ceil(self.duration / dt / k)) * k

    def place(self, packing):
        x = packing.positions - packing.positions.mean(axis=0)
        x[:, 2] -= (x[:, 2] - packing.radii).min()
        return x

    def render(self, data_file, dt, steps=None, **placed):
        n = self.steps(dt) if steps is None else steps
        k = self.dump_steps(dt)
        return f"""{HEADER}boundary m m m
read_data {data_file}
pair_style tbbm {self.pair.keywords()}
pair_coeff * * {self.particle.keywords()} {self.bonds.keywords()}
create_tbbm_bonds all multiplier {self.bonds.multiplier} seed {self.bonds.seed}
fix plane all tbbm/wall plane 0 0 0 0 0 1 {self.plane.keywords()}
fix grav all gravity {self.gravity} vector 0 0 -1
fix integ all nve/sphere
compute bonds all tbbm/bonds
compute dmg all tbbm/atom
compute breaks all tbbm/breaks
variable t equal time
timestep {dt:.17g}
thermo_style custom step {thermo_keywords(self.THERMO.values())}
thermo {self.thermo_every}
dump atoms all custom {k} atoms.dump id type radius x y z vx vy vz c_dmg[1] c_dmg[2] c_dmg[3]
dump_modify atoms sort id format float %.17g colname c_dmg[1] damage colname c_dmg[2] bonds0 colname c_dmg[3] bonds
dump brk all local {k} breaks.dump c_breaks[*]
run {n}
write_tbbm_bonds final.bonds
"""

    def headline(self, run):
        f = run.column("plane_force")
        return [("plane force at the end", f"{f[-1]:.6g} N"), ("weight", f"{weight(run):.6g} N")]

    def numbers(self, run):
        return {"plane_force_N": float(run.column("plane_force")[-1]), "weight_N": weight(run)}

    def figures(self, run, outdir, options):
        from tbbm.report import _plt  # noqa: PLC0415

        plt = _plt()
        outdir.mkdir(parents=True, exist_ok=True)
        fig, ax = plt.subplots()
        ax.plot(run.time() * 1e3, run.column("plane_force"))
        path = outdir / "plane_force.png"
        fig.savefig(path)
        plt.close(fig)
        return {"plane_force": path}


def weight(run) -> float:
    return run.data().total_mass * run.scene.gravity


@pytest.fixture(scope="module", autouse=True)
def registered():
    register(RestScenario)
    yield
    del SCENES["rest"]


def triplet(tmp_path: Path) -> Path:
    r = 0.75e-3
    path = tmp_path / "triplet.txt"
    path.write_text("x y z r\n" + "\n".join(f"{x} {y} {z} {r}" for x, y, z in
                                          ((0, 0, r), (2 * r, 0, r), (r, 1.7320508075688772 * r, r))) + "\n")
    return path


def test_a_scene_of_ten_methods_runs_reopens_and_reports(tmp_path):
    packing = load_packing(triplet(tmp_path))
    scene = RestScenario(packing=packing.params)
    run_scene(scene, packing, tmp_path / "run", progress=False)
    params = json.loads((tmp_path / "run" / "params.json").read_text())
    assert params["scene"] == "rest" and isinstance(scene_from_params(params), RestScenario)
    run = Run.open(tmp_path / "run")
    assert isinstance(run.scene, RestScenario) and run.t0 == 0.0
    # statics: at rest, the plane carries the weight (the settling's vibration is damped by the
    # contacts' e = 0.9 over ~50 contact periods: 1e-3 of the weight is left)
    assert run.column("plane_force")[-1] == pytest.approx(weight(run), rel=1e-3)
    report = write_report(tmp_path / "run").read_text()
    assert report.index("plane force at the end") < report.index("![plane_force]") < report.index("## Parameters")
    assert "| duration | 0.002 | s |" in report


def test_a_registered_scene_is_a_cli_command(tmp_path, capsys):
    path = triplet(tmp_path)
    assert cli.main(["rest", "--list-params"]) == 0
    assert "duration" in capsys.readouterr().out
    rc = cli.main(["rest", "--quick", "--duration", "2e-3", "--set", "gravity=19.62", "--packing", str(path),
                   "--out", str(tmp_path / "cli"), "--no-progress"])
    assert rc == 0
    run = Run.open(tmp_path / "cli")
    assert run.scene.duration == 2e-3 and run.scene.gravity == 19.62    # the flag over --quick
    assert (tmp_path / "cli" / "report" / "plane_force.png").exists()
    assert cli.main(["analyze", str(tmp_path / "cli")]) == 0
    numbers = json.loads((tmp_path / "cli" / "analysis.json").read_text())["numbers"]
    assert numbers["plane_force_N"] == pytest.approx(numbers["weight_N"], rel=1e-3)
    with pytest.raises(SystemExit):    # another scene's flag is not this one's
        cli.main(["rest", "--velocity", "3"])
