# SPDX-License-Identifier: GPL-2.0-only
"""Parameters from the driver: `--set KEY=VALUE`, TOML scenario files, ImpactScenario.with_overrides,
one-line errors, every value in params.json and the report header, separate seeds."""

from __future__ import annotations

import dataclasses
import json

import pytest

from tbbm import packing as pk
from tbbm.errors import UserError
from tbbm.overrides import flat_values
from tbbm.scenarios import ImpactScenario
from cli_runner import one_line_error, run_cli






def test_flat_dotted_and_alias_keys():
    s = ImpactScenario().with_overrides({"sigma_s": "20e6", "cov": 0.3, "dt_fraction": "0.05", "bond.sigma_t": "30e6",
                                         "wall.e": "0.8", "particle.G": 20e9, "beam": "euler", "rolling": "no",
                                         "porosity": "0.4", "n_particles": "500", "thermo_every": "100"})
    assert (s.bonds.sigma_s, s.bonds.cov, s.dt_fraction, s.bonds.sigma_t) == (20e6, 0.3, 0.05, 30e6)
    assert (s.wall.e, s.particle.e, s.particle.G) == (0.8, 0.6, 20e9)
    assert (s.pair.beam, s.pair.rolling, s.packing.porosity, s.packing.n_particles) == ("euler", False, 0.4, 500)
    assert isinstance(s.packing.n_particles, int) and s.thermo_every == 100
    # the original is untouched, and the defaults render no pair switch
    assert ImpactScenario().bonds.sigma_s == 10e6
    assert "pair_style  tbbm\n" in ImpactScenario().render("a.data", 1e-8)
    text = s.render("a.data", 1e-8)
    assert "pair_style  tbbm beam euler rolling no\n" in text
    assert "sigma_s 20000000 " in text and "cov 0.29999999999999999" in text


def test_separate_seeds():
    s = ImpactScenario().with_overrides({"strength_seed": 7})
    assert (s.packing_seed, s.strength_seed) == (12345, 7)
    assert "create_tbbm_bonds all multiplier 1.2 seed 7\n" in s.render("a.data", 1e-8)
    s = ImpactScenario().with_overrides({"packing_seed": "9"})
    assert (s.packing.seed, s.bonds.seed) == (9, 12345)
    s = ImpactScenario().with_overrides({"seed": 5})    # the shorthand sets both
    assert (s.packing.seed, s.bonds.seed) == (5, 5)


@pytest.mark.parametrize("overrides,text", [
    ({"sigma": 1}, "unknown parameter 'sigma'; closest: sigma_t, sigma_s, sigma_c"),
    ({"bonds.sigmas": 1}, "unknown parameter 'bonds.sigmas'; closest: bonds.sigma_s"),
    ({"dt_fractoin": 0.1}, "closest: dt_fraction"),
    ({"nu": 0.3}, "nu is in several sections; say which: particle.nu, wall.nu, bonds.nu"),
    ({"cov": "2"}, "BondParams: cov must be in [0, 1]"),
    ({"dt_fraction": "0"}, "ImpactScenario: dt_fraction must be in (0, 1]"),
    ({"velocity": "fast"}, "velocity must be a number, got 'fast'"),
    ({"thermo_every": "1.5"}, "thermo_every must be an integer, got '1.5'"),
    ({"thermo_every": "0"}, "thermo_every must be an integer >= 1"),
    ({"rolling": "maybe"}, "rolling must be yes or no"),
    ({"beam": "bernoulli"}, "beam must be timoshenko or euler"),
    ({"max_bonds": 16}, "unknown"),
    ({"wall.e": 1.5}, "ContactMaterial: e must be in (0, 1]"),
    ({"strength_seed": 0}, "seed must be an integer in [1, 2147483647]"),
])
def test_bad_overrides_are_one_line_user_errors(overrides, text):
    with pytest.raises(UserError) as info:
        ImpactScenario().with_overrides(overrides)
    msg = str(info.value)
    assert text in msg and "\n" not in msg and msg.startswith("--set: "), msg


def test_toml_scenario_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('velocity = 10\nangle = 30\ndt_fraction = 0.05\n[bonds]\nsigma_s = 20e6\ncov = 0.3\n'
                 '[pair]\nrolling = false\n[packing]\nn_particles = 500\n')
    s = ImpactScenario.from_toml(f)
    same = ImpactScenario().with_overrides({"velocity": "10", "angle": "30", "dt_fraction": "0.05",
                                            "sigma_s": "20e6", "cov": "0.3", "rolling": "no",
                                            "n_particles": "500"})
    assert s == same and s.velocity == 10.0 and isinstance(s.velocity, float)
    f.write_text("[bonds]\nsigma_z = 1\n")
    with pytest.raises(UserError, match=r"s\.toml: unknown parameter 'bonds\.sigma_z'; closest: bonds\.sigma_"):
        ImpactScenario.from_toml(f)
    f.write_text("velocity = = 3\n")
    with pytest.raises(UserError, match=r"not valid TOML"):
        ImpactScenario.from_toml(f)


def test_params_json_and_report_header_list_every_value(tmp_path):
    """prepare() writes every value (flat by dotted key, seeds, what was set); the report's
    header table lists them all."""
    from tbbm.analysis import Run
    from tbbm.report import parameter_lines
    from tbbm.run import prepare

    s = ImpactScenario(duration=0.02e-3, dump_every=0.01e-3).with_overrides({"sigma_s": 20e6, "strength_seed": 3})
    p = pk.pack(pk.PackingParams(n_particles=40, porosity=0.5, seed=4))
    prepare(s, p, tmp_path, overrides={"sigma_s": "20e6", "strength_seed": "3"})
    params = json.loads((tmp_path / "params.json").read_text())
    values = flat_values(dataclasses.replace(s, packing=p.params))
    assert params["values"] == json.loads(json.dumps(values))
    # every leaf field of every section is there
    n_fields = sum(len(dataclasses.fields(getattr(s, f.name))) if dataclasses.is_dataclass(getattr(s, f.name))
                   else 1 for f in dataclasses.fields(s))
    assert len(values) == n_fields and "pair.shear_factor" in values and "packing.d_mean" in values
    assert params["strength_seed"] == 3 and params["packing_seed"] == 4
    assert params["values"]["packing.n_particles"] == 40    # the packing used, not the scenario's default
    assert params["overrides"] == {"sigma_s": "20e6", "strength_seed": "3"}
    lines = parameter_lines(Run(tmp_path, params))
    table = {l.strip("| ").split(" | ")[0]: l.strip("| ").split(" | ")[1] for l in lines if l.startswith("| ") and "---" not in l}
    assert set(values) <= set(table) and table["bonds.sigma_s"] == "20000000.0"
    assert "strength seed 3" in "\n".join(lines) and "`sigma_s=20e6`" in "\n".join(lines)


def test_cli_set_errors_before_packing(tmp_path):
    err = one_line_error(run_cli("impact", "--quick", "--set", "sigma=1", "--out", "r", cwd=tmp_path))
    assert err.startswith("tbbm impact: --set: unknown parameter 'sigma'; closest: sigma_t"), err
    err = one_line_error(run_cli("impact", "--quick", "--set", "cov", "--out", "r", cwd=tmp_path))
    assert "expected KEY=VALUE, got 'cov'" in err
    err = one_line_error(run_cli("impact", "--quick", "--scenario", "none.toml", "--out", "r", cwd=tmp_path))
    assert "--scenario none.toml: no such file" in err
    (tmp_path / "bad.toml").write_text("[bonds]\ncov = 3\n")
    err = one_line_error(run_cli("impact", "--scenario", "bad.toml", "--out", "r", cwd=tmp_path))
    assert "tbbm impact: --scenario bad.toml: BondParams: cov must be in [0, 1]" in err
    assert not (tmp_path / "r").exists()
    proc = run_cli("impact", "--list-params", cwd=tmp_path)
    assert proc.returncode == 0 and "bonds.sigma_s" in proc.stdout and "(sigma_s)" in proc.stdout
    assert "pair.rolling" in proc.stdout and "packing.porosity" in proc.stdout


def test_cli_layers_in_order(tmp_path):
    """--quick, then --scenario, then the flags, then --set, each over the one before."""
    from tbbm.cli import build_parser, scenario_of

    (tmp_path / "s.toml").write_text("velocity = 6\nangle = 10\nduration = 1e-3\n[bonds]\ncov = 0.2\n")
    args = build_parser().parse_args(["impact", "--quick", "--scenario", str(tmp_path / "s.toml"), "--velocity", "7",
                                      "--set", "angle=20", "--seed", "3", "--strength-seed", "8"])
    s = scenario_of(args)
    assert (s.velocity, s.angle, s.duration, s.bonds.cov) == (7.0, 20.0, 1e-3, 0.2)
    assert s.packing.n_particles == 400 and s.dump_every == 0.02e-3     # --quick still holds where not overridden
    assert (s.packing.seed, s.bonds.seed) == (3, 8)


@pytest.mark.parametrize("first,last", [("porosity", "packing.porosity"), ("packing.porosity", "porosity"),
                                        ("n_particles", "packing.n_particles")])
def test_the_last_spelling_of_a_key_wins(first, last):
    """--quick sets packing.porosity and packing.n_particles; a later --set of the same
    parameter wins in either spelling, in the order given (each layer's keys move to the end, so
    a dotted key does not keep the place --quick gave it, where the flat one would win whatever
    the order)."""
    from tbbm.cli import build_parser, scenario_of

    values = (0.55, 0.6) if "porosity" in first else (500, 600)
    args = build_parser().parse_args(["impact", "--quick", "--set", f"{first}={values[0]}",
                                      "--set", f"{last}={values[1]}"])
    s = scenario_of(args)
    got = s.packing.porosity if "porosity" in first else s.packing.n_particles
    assert got == values[1]


def test_pair_switches_reach_lammps(tmp_path):
    """The pair switches set by name are in the input LAMMPS runs (it accepts them and runs)."""
    from tbbm.run import run_impact

    s = ImpactScenario().with_overrides({"beam": "euler", "rolling": "no", "shear_factor": 1,
                                         "duration": 2e-5, "dump_every": 2e-5, "n_particles": 60,
                                         "porosity": 0.5, "packing_seed": 4})
    run_impact(s, pk.pack(s.packing), tmp_path / "r", progress=False)
    log = (tmp_path / "r" / "log.lammps").read_text()
    assert "pair_style  tbbm beam euler rolling no shear_factor 1" in log and "Loop time" in log
    assert json.loads((tmp_path / "r" / "status.json").read_text())["finished"] is True


def test_more_user_errors_are_one_line(tmp_path):
    """Each is one line, not a traceback: a density of 0 (else ZeroDivisionError in the step
    count), a binary TOML file (UnicodeDecodeError), an empty sweep.json on resume
    (JSONDecodeError), and a gravity of nan, refused before packing."""
    err = one_line_error(run_cli("impact", "--quick", "--set", "density=0", "--out", "r", cwd=tmp_path))
    assert "density must be finite and > 0 kg/m^3, got 0" in err, err
    err = one_line_error(run_cli("impact", "--quick", "--set", "gravity=nan", "--out", "r", cwd=tmp_path))
    assert "gravity must be finite" in err, err
    (tmp_path / "bin.toml").write_bytes(b"\x00\x01\xff\xfe")
    err = one_line_error(run_cli("impact", "--quick", "--scenario", "bin.toml", "--out", "r", cwd=tmp_path))
    assert "--scenario bin.toml: not a text file" in err, err
    (tmp_path / "sw").mkdir()
    (tmp_path / "sw" / "sweep.json").write_text("")
    err = one_line_error(run_cli("sweep", "--quick", "--vary", "sigma_s=1e6", "--out", "sw", cwd=tmp_path))
    assert "sweep.json is empty or not a sweep's plan" in err, err


def test_example_that_cannot_be_packed_says_why_in_one_line(tmp_path):
    proc = run_cli("example", "x", "--quick", "--set", "porosity=0.3", cwd=tmp_path)
    err = proc.stderr.strip()
    assert proc.returncode == 1 and "Traceback" not in proc.stderr and "\n" not in err, proc.stderr
    assert err.startswith("tbbm example: pack: could not relax the overlaps") and "raise the porosity" in err


@pytest.mark.parametrize("key,value,text", [("sigma_t", "inf", "BondParams: sigma_t must be finite and > 0, got inf"),
                                            ("bonds.E", "nan", "BondParams: E must be finite and > 0, got nan"),
                                            ("particle.G", "inf", "ContactMaterial: G must be finite and > 0 Pa"),
                                            ("wall.mu_s", "nan", "ContactMaterial: mu_s and mu_r must be finite")])
def test_non_finite_values_are_refused_before_packing(tmp_path, key, value, text):
    """inf strengths and nan coefficients passed the driver and stopped LAMMPS after packing."""
    err = one_line_error(run_cli("impact", "--quick", "--set", f"{key}={value}", "--out", "r", cwd=tmp_path))
    assert text in err, err
    assert not (tmp_path / "r").exists()


def test_packing_too_large_for_memory_says_how_much_it_needs(tmp_path):
    """tbbm pack estimates the memory before anything is drawn and refuses a packing too large
    for it, in one line (--n 100000000 would run out of memory in scipy with a traceback;
    10^11 particles here, so that no machine has it)."""
    err = one_line_error(run_cli("pack", "sub/p.data", "--n", "100000000000", cwd=tmp_path))
    assert err.startswith("tbbm pack: pack: 100,000,000,000 particles need about 111758.7 GiB of memory"), err
    assert not (tmp_path / "sub").exists()
    # 10^8 particles against a machine with 21 GiB free
    with pytest.raises(MemoryError, match=r"100,000,000 particles need about 111.8 GiB .* 21.0 GiB is available"):
        pk.check_memory(pk.PackingParams(n_particles=100_000_000), available=21 * 2**30)
    # mould and porosity given: the count is estimated from d_mean (a 3 m mould of 1.5 mm spheres)
    with pytest.raises(MemoryError, match=r"4,000,000,000 particles"):
        pk.check_memory(pk.PackingParams(mould_diameter=3.0, porosity=0.5), available=2**30)
    pk.check_memory(pk.PackingParams(), available=2**30)   # the paper's 4104 particles: 4.7 MiB
