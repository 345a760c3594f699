# SPDX-License-Identifier: GPL-2.0-only
"""Speed of the paper's agglomerate impact: LAMMPS' BPM peer vs. our tbbm styles.

Usage (from the repository root, with the project's venv active)::

    python bench/bench_impact.py                      # 2000 steps, 1 and 2 MPI ranks
    python bench/bench_impact.py --steps 20000 --ranks 2
    python bench/bench_impact.py --only bpm --repeat 3 --results bench/results/today.md

What it does:

1. Packs (or reuses, cached in ``bench/cache/``) the paper's agglomerate:
   N = 4104 spheres, porosity 0.43, seed 12345 (``tbbm.packing``), and counts
   its bonds at the contact-radius multiplier 1.2 (~18,000).
2. Runs LAMMPS' BPM peer on it (``atom_style bpm/sphere``,
   ``bond_style bpm/rotational smooth no break yes``, ``pair_style granular``,
   ``fix wall/gran granular``, ``fix nve/bpm/sphere``), parameters mapped as
   in ``docs/bpm_peer.md``: bonds by ``create_bonds many`` within
   multiplier x mean diameter (``--bpm-bonds list`` instead gives BPM exactly
   the pairs |xi - xj| <= 1.2 (Ri + Rj) through the data file), bond
   constants the means over those bonds.
3. Runs the same impact with ``pair_style tbbm``: the input ``tbbm impact`` renders
   (``tbbm.scenarios.ImpactScenario``, without dumps and energy ledger), if LAMMPS knows that style;
   otherwise says so and skips it.
4. Both: the agglomerate 10 um above the plane wall z = 0, all
   particles at -4 m/s, gravity 9.81 m/s^2, time step 7.72e-8 s (10 % of
   the critical step), a fixed number of steps, on 1 and 2 MPI ranks
   (``mpirun -np R lmp``).  Each run's LAMMPS log gives the loop time and
   the "Bond" (BPM) or "Pair" (tbbm: bonds and contacts are in the pair
   style) row of the MPI task timing breakdown.

It prints, per engine and rank count: particle-steps/s, bond-updates/s,
core-ns per bond update (time in the bond section x ranks / (bonds x
steps), and the same for the whole loop), % of the time in the bond
section, and broken bonds at the end (a sanity figure); then tbbm/BPM
ratios per core and 1-to-2-rank speedups, as a markdown table on stdout
(and in ``--results FILE`` if given).  It prints figures; it never passes
or fails.  Timings on a shared machine are noisy: use ``--repeat`` (the
fastest run counts).

Needs: the ``lammps[mpi]`` wheel (``lmp``, ``mpirun`` next to this Python),
numpy, scipy; the packing code comes from this checkout's ``pylib/``; the
tbbm styles from the installed plugin (``pip install .``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scipy.spatial import cKDTree

from . import packing as packing_module
from .packing import Packing, PackingParams, bond_pairs, coordination, pack
from .machine import describe, tool
from .run import write_agglomerate
from .scenarios import BondParams, ImpactScenario, PairOptions

TEMPLATES = Path(__file__).resolve().parent / "templates"

# ---------------------------------------------------------------------------------
# the paper's parameters (Tables 3 and 5) and the BPM mapping (docs/bpm_peer.md)
# ---------------------------------------------------------------------------------
DENSITY = 2650.0
G_P, NU_P, E_REST_P, MU_S_P, MU_R = 26e9, 0.2, 0.6, 0.1, 0.045
G_W, NU_W_STEEL, E_REST_W, MU_S_W = 81e9, 0.3, 0.9, 0.5
BOND_E, BOND_NU, LAMBDA = 3e9, 0.4, 0.45
SIGMA_T, SIGMA_S = 23e6, 10e6
DT = 7.72e-8
VZ = -4.0
GAP = 10e-6
GRAVITY = 9.81
SKIN = 2e-4          # neighbour skin (m), the same for both engines
COMM_CUTOFF = 3e-3   # ghost cutoff (m): covers the longest bond plus stretch
KROLL = 1e7          # stiff SDS rolling spring approximating a constant torque


def tbbm_scenario(args, thermo: int, switch: str = "") -> ImpactScenario:
    """The tbbm side: the driver's impact scenario (the paper's parameters, the input `tbbm
    impact` runs) without dumps and the energy ledger (both cost time), with the bench's thermo
    interval, contact-radius multiplier and a pair_style switch ("rolling no", ...)."""
    words = switch.split()
    options = {k: (v == "yes" if v in ("yes", "no") else v) for k, v in zip(words[::2], words[1::2])}
    return ImpactScenario(dumps=False, energy=False, thermo_every=thermo, velocity=-VZ, gap=GAP, gravity=GRAVITY,
                          bonds=BondParams(multiplier=args.multiplier), pair=PairOptions(**options))


def effective_moduli(g1, nu1, g2, nu2):
    """(E*, G*) of two materials: 1/E* = sum (1-nu^2)/E, 1/G* = sum (2-nu)/G."""
    e1, e2 = 2 * g1 * (1 + nu1), 2 * g2 * (1 + nu2)
    es = 1.0 / ((1 - nu1**2) / e1 + (1 - nu2**2) / e2)
    gs = 1.0 / ((2 - nu1) / g1 + (2 - nu2) / g2)
    return es, gs


def same_material_equivalent(es, gs):
    """(E, nu) of one material that, paired with itself, has these E*, G*:
    what fix wall/gran needs, since it treats the wall as the particle's material."""
    r = gs / es
    nu = (1 - 4 * r) / (1 - 2 * r)
    e = 2 * es * (1 - nu**2)
    return e, nu


def bpm_constants(packing: Packing, pairs: np.ndarray) -> dict:
    """bpm/rotational bond_coeff values: means over the given bonds of the
    Timoshenko-beam constants (docs/bpm_peer.md, paper eqs 9-15)."""
    x, r = packing.positions, packing.radii
    i, j = pairs[:, 0], pairs[:, 1]
    L = np.linalg.norm(x[i] - x[j], axis=1)
    rb = LAMBDA * np.minimum(r[i], r[j])
    A = math.pi * rb**2
    I = math.pi * rb**4 / 4
    J = 2 * I
    phi = 20 * rb**2 * (1 + BOND_NU) / (3 * L**2)
    gb = BOND_E / (2 * (1 + BOND_NU))
    per = {
        "KR": BOND_E * A / L,
        "KS": 12 * BOND_E * I / (L**3 * (1 + phi)),
        "KT": gb * J / L,
        "KB": BOND_E * I / L,
        "FRC": SIGMA_T * A,
        "FSC": 0.75 * SIGMA_S * A,
        "TTC": SIGMA_S * J / rb,
        "TBC": SIGMA_T * I / rb,
    }
    return {k: float(np.mean(v)) for k, v in per.items()}


# ---------------------------------------------------------------------------------
# templates and LAMMPS runs
# ---------------------------------------------------------------------------------
def render(template: Path, values: dict) -> str:
    text = template.read_text()

    def sub(m):
        key = m.group(1)
        if key not in values:
            raise KeyError(f"{template.name}: no value for {{{{{key}}}}}")
        v = values[key]
        return "%.17g" % v if isinstance(v, float) else str(v)

    out = re.sub(r"\{\{([A-Z0-9_]+)\}\}", sub, text)
    return out


def venv_tool(name: str) -> str:
    found = tool(name)
    if not Path(found).exists() and not shutil.which(found):
        raise SystemExit(f"bench_impact: cannot find '{name}' (install lammps[mpi] in this venv)")
    return found


@dataclass
class RunResult:
    engine: str
    ranks: int
    steps: int
    atoms: int
    loop_s: float
    bond_s: float          # avg time per rank in the bond section
    bond_pct: float
    pair_s: float
    n_bonds: int           # intact bonds at step 0
    broken: int            # broken at the end
    cpu_pct: float = float("nan")  # LAMMPS' "% CPU use": < 100 means the machine was busy
    thermo: list = field(default_factory=list)
    log: str = ""

    @property
    def particle_steps_per_s(self):
        return self.atoms * self.steps / self.loop_s

    @property
    def bond_updates_per_s(self):
        return self.n_bonds * self.steps / self.loop_s

    @property
    def core_ns_per_bond_section(self):
        return 1e9 * self.bond_s * self.ranks / (self.n_bonds * self.steps)

    @property
    def core_ns_per_bond_loop(self):
        return 1e9 * self.loop_s * self.ranks / (self.n_bonds * self.steps)


def parse_log(text: str) -> dict:
    """Loop time, the timing breakdown rows and the last thermo table of a LAMMPS log."""
    m = None
    for m in re.finditer(
        r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text
    ):
        pass
    if m is None:
        raise RuntimeError("no 'Loop time' line in the LAMMPS log")
    out = {
        "loop_s": float(m.group(1)),
        "procs": int(m.group(2)),
        "steps": int(m.group(3)),
        "atoms": int(m.group(4)),
        "sections": {},
    }
    cpu = re.search(r"([0-9.]+)% CPU use with", text[m.end():])
    out["cpu_pct"] = float(cpu.group(1)) if cpu else float("nan")
    tail = text[m.end():]
    for row in re.finditer(
        r"^(\w+)\s*\|\s*([0-9.eE+-]+)\s*\|\s*([0-9.eE+-]+)\s*\|\s*([0-9.eE+-]+)\s*\|\s*"
        r"([0-9.eE+-]+)\s*\|\s*([0-9.eE+-]+)\s*$",
        tail,
        re.M,
    ):
        out["sections"][row.group(1)] = {"avg": float(row.group(3)), "pct": float(row.group(6))}
    # the thermo table just before the loop line
    head = text[: m.start()]
    k = head.rfind("\n   Step ")
    if k < 0:
        k = head.rfind("\nStep ")
    rows = []
    if k >= 0:
        lines = head[k + 1:].splitlines()
        cols = lines[0].split()
        for ln in lines[1:]:
            w = ln.split()
            if len(w) != len(cols):
                break
            try:
                rows.append(dict(zip(cols, map(float, w))))
            except ValueError:
                break
    out["thermo"] = rows
    return out


def run_lammps(workdir: Path, name: str, script: str, ranks: int, timeout: float) -> str:
    inp = workdir / f"in.{name}"
    log = workdir / f"log.{name}"
    inp.write_text(script)
    cmd = [venv_tool("mpirun"), "-np", str(ranks), venv_tool("lmp"), "-in", inp.name,
           "-log", log.name, "-screen", "none"]
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    p = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True,
                       timeout=timeout)
    text = log.read_text() if log.exists() else ""
    if p.returncode != 0 or "Loop time" not in text:
        err = [ln for ln in (text + p.stdout + p.stderr).splitlines() if "ERROR" in ln]
        raise RuntimeError(
            f"{name}: LAMMPS failed (rc {p.returncode}): "
            + ("; ".join(err[:3]) if err else (p.stderr or p.stdout)[-800:])
        )
    return text


def tbbm_available(workdir: Path) -> tuple[bool, str]:
    """Does this LAMMPS know pair_style tbbm (built in or auto-loaded plugin)?"""
    probe = (
        "units si\natom_style sphere\nregion b block 0 1 0 1 0 1\n"
        "create_box 1 b\npair_style tbbm\n"
    )
    inp = workdir / "in.probe_tbbm"
    inp.write_text(probe)
    p = subprocess.run([venv_tool("lmp"), "-in", inp.name, "-log", "none", "-screen", "none"],
                       cwd=workdir, capture_output=True, text=True, timeout=120)
    out = p.stdout + p.stderr
    if p.returncode == 0:
        return True, ""
    m = re.search(r"ERROR.*", out)
    return False, (m.group(0) if m else f"probe failed (rc {p.returncode})")


# ---------------------------------------------------------------------------------
# the benchmark
# ---------------------------------------------------------------------------------
def get_packing(args) -> tuple[Packing, bool, float]:
    params = PackingParams(n_particles=args.n, porosity=args.porosity, seed=args.seed)
    # the key covers the parameters and the packer's source, so a changed packer repacks
    src = Path(packing_module.__file__).read_bytes()
    key = hashlib.sha1(json.dumps(params.to_dict(), sort_keys=True).encode() + src).hexdigest()[:10]
    cache = args.workdir
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"packing_{args.n}_{args.porosity}_{args.seed}_{key}.npz"
    if path.exists() and not args.repack:
        return Packing.load(path), True, Packing.load(path).elapsed_s
    t0 = time.perf_counter()
    pk = pack(params)
    dt = time.perf_counter() - t0
    pk.save(path)
    return pk, False, dt


def main(argv=None, default_workdir: Path = Path("runs") / "peer") -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=2000, help="time steps per run (2000)")
    ap.add_argument("--ranks", default="1,2", help="MPI rank counts, comma separated (1,2)")
    ap.add_argument("--only", choices=["bpm", "tbbm"], help="run one engine only")
    ap.add_argument("--repeat", type=int, default=1, help="runs per case; the fastest counts")
    ap.add_argument("--n", type=int, default=4104, help="particles (4104)")
    ap.add_argument("--porosity", type=float, default=0.43, help="porosity (0.43)")
    ap.add_argument("--seed", type=int, default=12345, help="packing seed (12345)")
    ap.add_argument("--multiplier", type=float, default=1.2, help="contact radius multiplier")
    ap.add_argument("--bpm-bonds", choices=["many", "list"], default="many",
                    help="BPM bonds: create_bonds many within multiplier x mean diameter "
                         "(default), or exactly our pair list through the data file")
    ap.add_argument("--thermo", type=int, default=0, help="thermo interval (default steps/4)")
    ap.add_argument("--repack", action="store_true", help="ignore the cached packing")
    ap.add_argument("--timeout", type=float, default=900, help="seconds per LAMMPS run (900)")
    ap.add_argument("--results", type=Path, help="also write the markdown table here")
    ap.add_argument("--switches", action="store_true",
                    help="also run tbbm (on the first rank count) with each pair_style switch: "
                         "step cost and outcome against the default")
    ap.add_argument("--workdir", type=Path, default=default_workdir,
                    help=f"where the packing, inputs, data files and logs go ({default_workdir})")
    args = ap.parse_args(argv)
    ranks = [int(r) for r in args.ranks.split(",") if r.strip()]
    thermo = args.thermo or max(1, args.steps // 4)
    work = args.workdir
    work.mkdir(parents=True, exist_ok=True)

    # 1. packing ----------------------------------------------------------------
    pk, cached, t_pack = get_packing(args)
    nb, bpp = coordination(pk, args.multiplier)
    print(f"# packing: {pk.summary()}")
    print(f"#   {'cached; ' if cached else ''}packing time {t_pack:.2f} s "
          f"(CPU {pk.info.get('cpu_s', float('nan')):.2f} s); "
          f"bonds at multiplier {args.multiplier}: {nb} ({bpp:.2f} per particle); "
          f"mass {pk.mass(DENSITY) * 1e3:.2f} g")
    # both engines: the agglomerate as the driver places it, GAP above the plane z = 0
    scenario = tbbm_scenario(args, thermo)
    zwall = 0.0
    sphere_data = work / "agglomerate.data"
    write_agglomerate(scenario, pk, sphere_data)

    pairs = bond_pairs(pk, args.multiplier)
    d_mean = float(np.mean(2 * pk.radii))
    bpm_data = work / "agglomerate_bpm.data"
    if args.bpm_bonds == "list":
        bpm_pairs = pairs
        bond_create = "# bonds: read from the data file (pairs |xi-xj| <= m (Ri+Rj))"
        write_agglomerate(scenario, pk, bpm_data, atom_style="bpm/sphere", bonds=pairs)
    else:
        rc = args.multiplier * d_mean
        bpm_pairs = np.asarray(cKDTree(pk.positions).query_pairs(rc, output_type="ndarray"))
        bond_create = (
            f"neighbor        {rc:.17g} bin\n"
            f"create_bonds    many all all 1 0.0 {rc:.17g}"
        )
        write_agglomerate(scenario, pk, bpm_data, atom_style="bpm/sphere")
    maxb = int(np.bincount(bpm_pairs.ravel(), minlength=pk.n).max())
    kc = bpm_constants(pk, bpm_pairs)

    es_p, gs_p = effective_moduli(G_P, NU_P, G_P, NU_P)
    es_w, gs_w = effective_moduli(G_P, NU_P, G_W, NU_W_STEEL)
    e_w, nu_w = same_material_equivalent(es_w, gs_w)
    common = {
        "COMM_CUTOFF": COMM_CUTOFF, "SKIN": SKIN, "ZWALL": zwall, "NSTEPS": args.steps,
        "DT": DT, "VZ": VZ, "GRAVITY": GRAVITY, "THERMO": thermo,
        "MULTIPLIER": args.multiplier,
    }
    bpm_values = dict(
        common,
        DATA=bpm_data.name, EXTRA_BONDS=maxb + 4, EXTRA_SPECIAL=maxb + 8,
        E_P=2 * G_P * (1 + NU_P), NU_P=NU_P, E_REST_P=E_REST_P,
        XGT_P=math.sqrt(4 * gs_p / es_p), MU_S_P=MU_S_P, KROLL=KROLL, MU_R_PP=2 * MU_R,
        E_W=e_w, NU_W=nu_w, E_REST_W=E_REST_W, XGT_W=math.sqrt(4 * gs_w / es_w),
        MU_S_W=MU_S_W, MU_R_W=MU_R, BOND_CREATE=bond_create, **kc,
    )
    tbbm_script = scenario.render(sphere_data.name, DT, steps=args.steps)
    print(f"# BPM: {len(bpm_pairs)} bonds ({args.bpm_bonds}); bond_coeff means: "
          + ", ".join(f"{k} {v:.4g}" for k, v in kc.items()))
    print(f"# wall at z = {zwall * 1e3:.4f} mm (gap {GAP * 1e6:.0f} um), {args.steps} steps of "
          f"{DT:g} s, v = {VZ} m/s, g = {GRAVITY}; wall/gran material E = {e_w:.4g} Pa, "
          f"nu = {nu_w:.4f}")
    sys.stdout.flush()

    # 2. runs -------------------------------------------------------------------
    engines = []
    if args.only in (None, "bpm"):
        engines.append(("bpm", render(TEMPLATES / "bpm_impact.in", bpm_values), "Bond"))
    if args.only in (None, "tbbm"):
        ok, why = tbbm_available(work)
        if ok:
            engines.append(("tbbm", tbbm_script, "Pair"))
        else:
            print(f"# tbbm: skipped: this LAMMPS does not know pair_style tbbm ({why}). "
                  "Install the plugin (pip install .) or set LAMMPS_PLUGIN_PATH.")
    results: list[RunResult] = []
    for engine, script, section in engines:
        timeout = args.timeout
        for nr in ranks:
            best = None
            for rep in range(args.repeat):
                name = f"{engine}.np{nr}" + (f".r{rep}" if args.repeat > 1 else "")
                try:
                    text = run_lammps(work, name, script, nr, timeout)
                except subprocess.TimeoutExpired:
                    print(f"# {engine} on {nr} rank(s): FAILED: no result after {timeout:.0f} s "
                          f"(a hang? see {work / ('log.' + name)})")
                    break
                except RuntimeError as e:
                    print(f"# {engine} on {nr} rank(s): FAILED: {e}")
                    break
                info = parse_log(text)
                th = info["thermo"]
                if engine == "bpm":
                    n0 = int(round(th[0]["v_intact"]))
                    broken = n0 - int(round(th[-1]["v_intact"]))
                else:
                    n0 = int(round(th[0]["c_bonds[1]"]))    # all intact at step 0
                    broken = n0 - int(round(th[-1]["c_bonds[1]"]))
                sec = info["sections"]
                rr = RunResult(
                    engine=engine, ranks=nr, steps=info["steps"], atoms=info["atoms"],
                    loop_s=info["loop_s"], bond_s=sec.get(section, {}).get("avg", float("nan")),
                    bond_pct=sec.get(section, {}).get("pct", float("nan")),
                    pair_s=sec.get("Pair", {}).get("avg", float("nan")),
                    n_bonds=n0, broken=broken, cpu_pct=info["cpu_pct"], thermo=th, log=str(work / f"log.{name}"),
                )
                print(f"# {engine} np {nr}: loop {rr.loop_s:.3f} s, {section} {rr.bond_pct:.1f} %, "
                      f"{rr.core_ns_per_bond_section:.1f} core-ns/bond update, "
                      f"broken {broken}/{n0}, CPU use {rr.cpu_pct:.0f} %")
                sys.stdout.flush()
                if best is None or rr.loop_s < best.loop_s:
                    best = rr
                # later runs of this engine get a timeout scaled to this one, so a hang
                # costs minutes, not the whole --timeout
                timeout = min(args.timeout, 120 + 10 * rr.loop_s * rr.ranks)
            if best is not None:
                results.append(best)

    # 3. table ------------------------------------------------------------------
    md = report(args, pk, nb, bpp, t_pack, cached, results, ranks)
    if args.switches and any(e[0] == "tbbm" for e in engines):
        md += "\n" + switches_table(args, work, ranks[0])
    print()
    print(md)
    if args.results:
        args.results.parent.mkdir(parents=True, exist_ok=True)
        args.results.write_text(md + "\n")
    return 0


SWITCHES = ("", "rolling no", "beam euler", "twisting no", "bending no", "bending no twisting no", "law truss",
            "contacts no")


def bytes_per_bond(options: str) -> int:
    """Memory of one intact bond: its state (the law's doubles), partner ID (8) and state flag
    (4) in fix tbbm/store, and its two entries of the pair style's partner lists (2 x 4)."""
    from tbbm.layout import NVALUES, TRUSS_NVALUES  # noqa: PLC0415

    width = TRUSS_NVALUES if "law truss" in options else NVALUES
    return 8 * width + 8 + 4 + 2 * 4


def switches_table(args, work: Path, nr: int) -> str:
    """What each pair_style switch (and the truss law) saves in step cost and memory and changes
    in the outcome (broken bonds after the same steps), fastest of --repeat runs each, the
    settings alternating."""
    scripts = {options: tbbm_scenario(args, max(1, args.steps // 4), options).render("agglomerate.data", DT,
                                                                                     steps=args.steps)
               for options in SWITCHES}
    best: dict[str, tuple] = {}
    # the settings in turn within each repetition, so that a slow spell of a shared machine
    # (they last seconds to minutes) does not fall on all the runs of one setting
    for rep in range(args.repeat):
        for options in SWITCHES:
            name = f"tbbm.switch-{options.replace(' ', '-') or 'default'}.np{nr}.r{rep}"
            info = parse_log(run_lammps(work, name, scripts[options], nr, args.timeout))
            th = info["thermo"]
            broken = int(round(th[0]["c_bonds[1]"])) - int(round(th[-1]["c_bonds[1]"]))
            pair_s = info["sections"].get("Pair", {}).get("avg", float("nan"))
            if options not in best or info["loop_s"] < best[options][0]:
                best[options] = (info["loop_s"], pair_s, broken, info["cpu_pct"])
    rows = []
    for options in SWITCHES:
        b = best[options]
        rows.append((options or "(default)", *b, bytes_per_bond(options)))
        print(f"# tbbm {options or '(default)'}: loop {b[0]:.3f} s, Pair {b[1]:.3f} s, broken {b[2]}")
    base_s, base_pair, base_broken, base_bytes = rows[0][1], rows[0][2], rows[0][3], rows[0][5]
    lines = [f"### pair_style tbbm switches and bond laws ({nr} rank(s), {args.steps} steps)", "",
             "Step cost: the whole loop and the Pair section (bonds and contacts) against the default (the "
             "beam law with every switch on); bytes per bond: the bond's state, partner and flag in the store "
             "and its partner-list entries.", "",
             "| switch | loop (s) | step cost vs default | Pair (s) | Pair vs default | bytes per bond | vs default "
             "| broken bonds | vs default | CPU use % |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, loop_s, pair_s, broken, cpu, nbytes in rows:
        lines.append(f"| {name} | {loop_s:.3f} | {loop_s / base_s:.3f} | {pair_s:.3f} | {pair_s / base_pair:.3f} | "
                     f"{nbytes} | {nbytes / base_bytes:.2f} | {broken} | "
                     f"{(broken - base_broken) / max(base_broken, 1):+.1%} | {cpu:.0f} |")
    return "\n".join(lines) + "\n"


def report(args, pk, nb, bpp, t_pack, cached, results, ranks) -> str:
    import platform

    lines = []
    lines.append(f"## Agglomerate impact benchmark ({args.steps} steps, dt {DT:g} s)")
    lines.append("")
    lines.append(
        f"Packing: N = {pk.n}, porosity {pk.porosity:.4f}, mould {pk.mould_diameter * 1e3:.2f} mm, "
        f"seed {args.seed}, packed in {t_pack:.2f} s wall / {pk.info.get('cpu_s', float('nan')):.2f} s CPU"
        f"{' (cached)' if cached else ''}; "
        f"{nb} bonds at multiplier {args.multiplier} ({bpp:.2f} per particle). "
        f"{describe()}; Python {platform.python_version()}."
    )
    lines.append("")
    lines.append(
        "| engine | ranks | bonds | loop (s) | particle-steps/s | bond-updates/s "
        "| core-ns/bond update (bond section) | core-ns/bond update (whole loop) "
        "| % time in bond section | broken bonds | CPU use % |"
    )
    lines.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        sec = "Bond" if r.engine == "bpm" else "Pair"
        lines.append(
            f"| {r.engine} | {r.ranks} | {r.n_bonds} | {r.loop_s:.3f} | "
            f"{r.particle_steps_per_s:.4g} | {r.bond_updates_per_s:.4g} | "
            f"{r.core_ns_per_bond_section:.1f} | {r.core_ns_per_bond_loop:.1f} | "
            f"{r.bond_pct:.1f} ({sec}) | {r.broken} | {r.cpu_pct:.0f} |"
        )
    by = {(r.engine, r.ranks): r for r in results}
    extra = []
    for nr in ranks:
        a, b = by.get(("tbbm", nr)), by.get(("bpm", nr))
        if a and b:
            extra.append(
                f"- {nr} rank(s): tbbm/BPM core-ns per bond update (whole loop) = "
                f"{a.core_ns_per_bond_loop / b.core_ns_per_bond_loop:.3f}; "
                f"particle-steps/s per core ratio tbbm/BPM = "
                f"{a.particle_steps_per_s / b.particle_steps_per_s:.3f}"
            )
    for eng in ("bpm", "tbbm"):
        one = by.get((eng, 1))
        for nr in ranks:
            if nr != 1 and one and (eng, nr) in by:
                s = one.loop_s / by[(eng, nr)].loop_s
                extra.append(f"- {eng}: speedup 1 -> {nr} ranks = {s:.2f} "
                             f"(parallel efficiency {s / nr * 100:.0f} %)")
    if "tbbm" not in {r.engine for r in results}:
        extra.append("- tbbm: not run (pair_style tbbm unknown to this LAMMPS, or --only bpm)")
    if extra:
        lines.append("")
        lines.extend(extra)
    lines.append("")
    lines.append(
        "core-ns per bond update = (section or loop time) x ranks / (bonds x steps). "
        "For BPM the bond section is LAMMPS' Bond row; for tbbm it is the Pair row, which "
        "also holds the non-bonded contacts. Bonds = intact bonds at step 0. "
        "CPU use is LAMMPS' own figure (CPU time / wall time per rank): well below 100 % "
        "means other processes shared the cores and the times are inflated."
    )
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
