# SPDX-License-Identifier: GPL-2.0-only
"""Stored regression references for the engine (pair tbbm + fix tbbm/wall), in the
style of LAMMPS' unittest/force-styles YAML tests.

One small preloaded scene (``scene_input()``, the only definition of it) is run
in process; the per-atom forces, torques and virials, the energies, the global
pressure tensor, the wall force and the bond counts at ``run 0`` right after the
preparation ("init") and after 10 more steps ("run") are compared with
``tests/data/regression_scene.yaml``.

Regenerate the references after an intended change of the engine (or of the
scene) with

    python tests/regression.py --regenerate

and commit the new YAML file; ``git diff`` shows what moved.  Check without
pytest with ``python tests/regression.py``.

Tolerance: a quantity passes when max |new - ref| <= EPSILON * max |ref| over
all its entries (all atoms and components of one quantity; the value itself
for a scalar).  LAMMPS' EXPECT_FP_LE_WITH_EPS divides each element by its own
magnitude instead; here forces and torques are sums of terms of very different
sizes (a contact next to a bond), and a component that cancels to 1e-6 of the
largest would make an element-wise 1e-12 test fail on a mere change of the
summation order.  Integer data (counts) must be identical.
"""

from __future__ import annotations

import datetime
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data" / "regression_scene.yaml"
REGENERATE = "python tests/regression.py --regenerate"
EPSILON = 1e-12
#: The references are made with a plugin that contracts a*b+c into FMA instructions everywhere
#: (a native build on any x86-64-v3/v4 or ARM CPU, its kernel an FMA target).  Without FMA (the
#: x86-64 baseline kernel, forced by TBBM_KERNEL, or a plugin built with -DTBBM_NATIVE=OFF) each
#: operation's round-off differs by up to an ulp and the scene's 100 preparation steps amplify
#: that to 1.5e-12 (baseline kernel) and 3.2e-12 (portable build), measured; such a run, which
#: the log says has no FMA, is compared at this tolerance, still 7000 times below what a 1e-6
#: change of one coefficient moves (test_detects_a_change: 7e-8).
EPSILON_NO_FMA = 1e-11


def fma_everywhere(log: str) -> bool:
    """Whether the pair style's log line says both its kernel and the rest use FMA."""
    line = next((ln for ln in log.splitlines() if "pair_style tbbm: beam kernel" in ln), "")
    assert line, "the log does not name the beam kernel"
    return "FMA in the kernel: yes, in the rest: yes" in line

sys.path.insert(0, str(HERE))
from scenes import HEADER, PAPER_COEFFS, SLOT, STEEL_WALL  # noqa: E402,F401

DT = 5e-8            # 6.9 % of the critical (Rayleigh) step, 7.28e-7 s
N_PREP = 100         # preparation steps that build up the preload
N_RUN = 10           # steps between the "init" and the "run" state
RHO = 2650.0
GAP = 0.1e-6            # initial gap of a free sphere to its block neighbour
WALL_OVERLAP = 0.05e-6  # initial overlap of the spheres on the wall
BROKEN_OVERLAP = 0.3e-6  # of the type-2 sphere with the one below it
SPIN_FAST = 6000.0      # rad/s, the tumbling doublet

# bonds between type 1 and type 2 are weak: they fail within the first steps
WEAK = "sigma_c 1e5 sigma_t 1e4 sigma_s 1e4"
DESCRIPTION = """\
32 glass spheres, R = 0.66-0.80 mm, SI units, the paper's coefficients
(tests/scenes.py PAPER_COEFFS) and a steel fix tbbm/wall plane z = 0
(STEEL_WALL).  A jittered 4x3x2 block of 24 spheres bonded by create_tbbm_bonds
(multiplier 1.2); one of them is of type 2 (E = 72 GPa, weak 1-2 bonds, other
e and mu_s for 1-2 pairs) and sits 0.3 um into the sphere below it.  6 free
spheres 0.1 um off the block faces move into it (3 of them on the wall).  A
bonded doublet tumbles at 6000 rad/s (3e-4 rad per step, a fast-turning frame).
Every sphere gets a deterministic velocity and spin, all move down onto the
wall; 100 steps of nve/sphere at 5e-8 s build the preload: bonds stretched,
compressed, bent and twisted, the 5 weak bonds broken (one pair becomes a
contact, by the default hand-over rule, continuous), sliding and rolling contacts and
wall contacts with tangential history.  init = run 0 after that; run = 10 more steps."""


# --------------------------------------------------------------------------- scene

def _unit(seed: int, i: int, k: int) -> float:
    """Deterministic number in [-1, 1) from (seed, i, k): splitmix64 in exact integer
    arithmetic, so the scene does not depend on numpy's generators or versions."""
    z = (seed * 0x9E3779B97F4A7C15 + i * 0xBF58476D1CE4E5B9 + k * 0x94D049BB133111EB) & (2 ** 64 - 1)
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & (2 ** 64 - 1)
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & (2 ** 64 - 1)
    z ^= z >> 31
    return (z >> 11) / 2.0 ** 52 - 1.0


def scene_atoms() -> list[dict]:
    """The 32 spheres: id, type, group, radius, position, velocity, spin."""
    atoms = []
    spacing = 1.63e-3    # > the largest R_a + R_b (1.6 mm), < 1.2 x the smallest (1.68 mm)
    # bonded block: 4 x 3 x 2, the bottom layer touching the wall
    for k in range(2):
        for j in range(3):
            for i in range(4):
                n = len(atoms) + 1
                r = 0.75e-3 + 0.05e-3 * _unit(1, n, 0)
                p = [spacing * i + 0.01e-3 * _unit(2, n, 0), spacing * j + 0.01e-3 * _unit(2, n, 1),
                     spacing * k + 0.01e-3 * _unit(2, n, 2)]
                atoms.append(dict(id=n, type=1, group="block", r=r, x=p))
    for a in atoms[:12]:       # bottom layer on the wall, top layer one spacing above it
        a["x"][2] = a["r"] - WALL_OVERLAP
        atoms[a["id"] + 11]["x"][2] += a["x"][2]
    # a sphere of the top layer, of another material, whose weak bonds fail; it overlaps
    # the sphere below it, so that pair turns from a bond into a contact
    a18, a6 = atoms[17], atoms[5]
    a18["type"] = 2
    a18["x"] = [a6["x"][0], a6["x"][1], a6["x"][2] + a6["r"] + a18["r"] - BROKEN_OVERLAP]
    # free spheres next to a block sphere (gap GAP), moving into it
    free = [  # (block neighbour id, direction from it, radius)
        (4, (1, 0, 0), 0.70e-3),     # +x face, bottom layer: also on the wall
        (5, (-1, 0, 0), 0.78e-3),    # -x face, bottom layer: also on the wall
        (11, (0, 1, 0), 0.72e-3),    # +y face, bottom layer: also on the wall
        (14, (0, -1, 0), 0.68e-3),   # -y face, top layer
        (18, (0, 0, 1), 0.66e-3),    # on top of the type-2 sphere
        (23, (0, 0.6, 0.8), 0.76e-3),   # on top of the last row, off-centre
    ]
    for nb, d, r in free:
        b = atoms[nb - 1]
        dist = b["r"] + r + GAP
        if d[2] == 0:      # bottom-layer neighbour: both on the wall
            z = r - WALL_OVERLAP if b["id"] <= 12 else b["x"][2]
            h = math.sqrt(dist ** 2 - (z - b["x"][2]) ** 2)
            x = [b["x"][0] + h * d[0], b["x"][1] + h * d[1], z]
        else:
            x = [b["x"][c] + dist * d[c] for c in range(3)]
        atoms.append(dict(id=len(atoms) + 1, type=1, group="free", r=r, x=x, dir=d))
    # a bonded doublet tumbling at SPIN_FAST, away from the rest: its mean spin turns the
    # bond frame by 3e-4 rad per step (inside the batched kernel's 0.01 rad: no bond of the
    # scene takes the scalar path, which test_kernels checks against the batched one instead)
    centre, axis = np.array([-3.5e-3, 2.0e-3, 3.5e-3]), np.array([1.0, 0.3, 0.2]) / math.sqrt(1.13)
    spin = SPIN_FAST * np.array([0.2, -0.5, 1.0]) / math.sqrt(1.29)
    ra, rb = 0.72e-3, 0.77e-3
    for sign, r in ((-1, ra), (1, rb)):
        x = centre + sign * 0.5 * (ra + rb + 20 * GAP) * axis
        atoms.append(dict(id=len(atoms) + 1, type=1, group="doublet", r=r, x=list(x),
                          rigid=(list(np.cross(spin, x - centre)), list(spin))))
    for a in atoms:
        n = a["id"]
        v = [0.05 * _unit(3, n, c) for c in range(3)]
        v[2] -= 0.05                                  # everything moves down onto the wall
        if "dir" in a:
            v = [v[c] - 0.1 * a["dir"][c] for c in range(3)]
        a["v"] = v
        a["omega"] = [200.0 * _unit(4, n, c) for c in range(3)]
        if "rigid" in a:       # rigid rotation plus the small random part (no downward drift)
            v[2] += 0.05
            a["v"] = [float(v[c] + a["rigid"][0][c]) for c in range(3)]
            a["omega"] = [float(a["omega"][c] + a["rigid"][1][c]) for c in range(3)]
    return atoms


def scene_input(processors: str | None = None) -> str:
    """LAMMPS commands that build the scene and run the preparation (the only place
    the scene is defined; regenerate = run this again).  `processors`: a processors
    command's arguments, for runs under MPI."""
    atoms = scene_atoms()
    lines = [HEADER.strip()] + ([f"processors {processors}"] if processors else []) + ["boundary f f f",
             "region box block -0.006 0.010 -0.006 0.008 -0.001 0.008 units box",
             "create_box 2 box"]
    for a in atoms:
        x = a["x"]
        lines.append(f"create_atoms {a['type']} single {x[0]:.17g} {x[1]:.17g} {x[2]:.17g} units box")
    for a in atoms:
        n = a["id"]
        v, w = a["v"], a["omega"]
        lines.append(f"set atom {n} diameter {2 * a['r']:.17g} density {RHO:.17g}")
        lines.append(f"set atom {n} vx {v[0]:.17g} vy {v[1]:.17g} vz {v[2]:.17g} "
                     f"omega {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}")
    block = " ".join(str(a["id"]) for a in atoms if a["group"] == "block")
    lines += [
        f"group block id {block}",
        "pair_style tbbm",
        f"pair_coeff * * {PAPER_COEFFS}",
        "pair_coeff 2 2 E 72e9 nu 0.22",
        f"pair_coeff 1 2 e 0.5 mu_s 0.3 {WEAK}",
        "create_tbbm_bonds block multiplier 1.2 seed 4711",
        f"create_tbbm_bonds single {len(atoms) - 1} {len(atoms)}",
        f"fix wall all tbbm/wall plane 0 0 0 0 0 1 {STEEL_WALL}",
        "fix integ all nve/sphere",
        f"timestep {DT:.17g}",
        "compute bonds all tbbm/bonds",
        "compute vatom all stress/atom NULL pair",
        "compute vir all pressure NULL pair",
        "compute pep all pe pair",
        f"run {N_PREP}",
    ]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- measurement

def _by_id(L, name: str) -> np.ndarray:
    n = L.extract_setting("nlocal")
    ids = np.array(L.numpy.extract_atom("id")[:n])
    return np.array(L.numpy.extract_atom(name)[:n], dtype=float)[np.argsort(ids)]


def _peratom_compute(L, cid: str, ncol: int) -> np.ndarray:
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY  # noqa: PLC0415
    n = L.extract_setting("nlocal")
    ids = np.array(L.numpy.extract_atom("id")[:n])
    a = np.array(L.numpy.extract_compute(cid, LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:n, :ncol], dtype=float)
    return a[np.argsort(ids)]


def measure(L) -> dict:
    """The stored quantities of the current state (single rank)."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR, LMP_TYPE_VECTOR  # noqa: PLC0415
    n = L.extract_setting("nlocal")
    ids = np.sort(np.array(L.numpy.extract_atom("id")[:n]))
    assert np.array_equal(ids, np.arange(1, L.get_natoms() + 1)), "atom ids must be 1..N"
    from scenes import stored_state  # noqa: PLC0415
    n_contacts = len(stored_state(L)[1])
    bonds = L.numpy.extract_compute("bonds", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
    return {
        "forces": _by_id(L, "f"),
        "torques": _by_id(L, "torque"),
        "atom_virial": _peratom_compute(L, "vatom", 6),
        "pe": float(L.get_thermo("pe")),
        "evdwl": float(L.extract_compute("pep", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)),
        "stress": np.array([L.extract_compute("vir", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)[c]
                            for c in range(6)], dtype=float),
        "wall": np.array([L.extract_fix("wall", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, c) for c in range(4)]),
        "counts": {
            "bonds_intact": int(bonds[0]), "bonds_broken": int(bonds[1] + bonds[2] + bonds[3] + bonds[7]),
            "bonds_created": int(bonds[6]), "contacts": n_contacts,
            "wall_contacts": int(L.extract_fix("wall", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 4)),
        },
    }


def compute_states(scene: str | None = None) -> dict:
    """Build the scene (default: scene_input()), prepare it, and measure the init
    (run 0) and run (+10 steps) states, in process on one rank."""
    import tbbm  # noqa: PLC0415
    from scenes import bond_state  # noqa: PLC0415
    scene = scene_input() if scene is None else scene
    log = Path(tempfile.mkdtemp()) / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        L.commands_string(scene)
        L.command("run 0")
        init = measure(L)
        init["bond_state"] = bond_state(L)     # not stored: for the coverage test
        L.command(f"run {N_RUN}")
        run = measure(L)
        version = L.version()
        lo, hi = L.extract_box()[:2]
    finally:
        L.close()
    fma = fma_everywhere(log.read_text())
    shutil.rmtree(log.parent)
    return {"init": init, "run": run, "lammps_version": version, "scene": scene, "fma": fma,
            "volume": float(np.prod(np.array(hi) - np.array(lo)))}


MPI_MEASURE = f"""
thermo_style custom step pe c_pep c_vir[*] f_wall[1] f_wall[2] f_wall[3] f_wall[4] f_wall[5] c_bonds[*]
thermo_modify format float %.17g
dump atoms all custom {N_RUN} atoms.dump id fx fy fz tqx tqy tqz c_vatom[*]
dump_modify atoms sort id format float %.17g
run 0
run {N_RUN}
"""


def mpi_input(nx: int) -> str:
    """The same scene and measurement as an input for `mpirun -np nx lmp` (box split in x)."""
    assert N_PREP % N_RUN == 0, "the dump catches both states only if N_RUN divides N_PREP"
    return scene_input(f"{nx} 1 1") + MPI_MEASURE


def read_mpi_run(workdir: Path) -> dict:
    """States of a run of mpi_input(): per-atom data from atoms.dump, globals from the log."""
    frames, lines = {}, (workdir / "atoms.dump").read_text().splitlines()
    for i, line in enumerate(lines):
        if line.startswith("ITEM: TIMESTEP"):
            step, n = int(lines[i + 1]), int(lines[i + 3])
            frames.setdefault(step, np.array([l.split() for l in lines[i + 9:i + 9 + n]], dtype=float))
    rows, log = {}, (workdir / "log.lammps").read_text().splitlines()
    for i, line in enumerate(log):
        if line.split()[:3] == ["Step", "PotEng", "c_pep"]:
            for row in log[i + 1:]:
                if row.startswith("Loop time"):
                    break
                v = [float(x) for x in row.split()]
                rows.setdefault(int(v[0]), v[1:])
    states = {"fma": fma_everywhere("\n".join(log))}
    for st, step in (("init", N_PREP), ("run", N_PREP + N_RUN)):
        a, g = frames[step], rows[step]
        assert np.array_equal(a[:, 0], np.arange(1, len(a) + 1))
        b = g[13:21]
        states[st] = {"forces": a[:, 1:4], "torques": a[:, 4:7], "atom_virial": a[:, 7:13],
                      "pe": g[0], "evdwl": g[1], "stress": np.array(g[2:8]), "wall": np.array(g[8:12]),
                      "counts": {"bonds_intact": int(b[0]), "bonds_broken": int(b[1] + b[2] + b[3] + b[7]),
                                 "bonds_created": int(b[6]), "wall_contacts": int(g[12])}}
    return states


# --------------------------------------------------------------------------- reference file

ARRAYS = {  # per-atom quantities (rows by atom id) and their column names
    "forces": ("fx", "fy", "fz"),
    "torques": ("tqx", "tqy", "tqz"),
    "atom_virial": ("xx", "yy", "zz", "xy", "xz", "yz"),
}
VECTORS = {  # global vectors
    "stress": ("pxx", "pyy", "pzz", "pxy", "pxz", "pyz"),
    "wall": ("fx", "fy", "fz", "fn"),
}
SCALARS = ("pe", "evdwl")
COUNTS = ("bonds_intact", "bonds_broken", "bonds_created", "contacts", "wall_contacts")
STATES = ("init", "run")


def _fmt(v: float) -> str:
    return f"{v:.16e}"      # 17 significant digits: the double round-trips exactly


def _block(lines: list[str]) -> str:
    return "|\n" + "".join(f"  {line}\n" for line in lines)


def _tbbm_commit() -> str:
    try:
        root = HERE.parent
        rev = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no",
                                "--", "src_lammps", "pylib", "CMakeLists.txt", "cmake"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return rev + (" (with uncommitted changes to the engine)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def write_reference(states: dict, path: Path = DATA) -> None:
    """Write the states as LAMMPS-style YAML (one line per atom, 17 digits)."""
    from importlib import metadata  # noqa: PLC0415
    natoms = len(states["init"]["forces"])
    out = ["---",
           "description: " + _block(DESCRIPTION.splitlines()).rstrip("\n"),
           f"lammps_version: {states['lammps_version']} (wheel lammps=={metadata.version('lammps')})",
           f"tbbm_commit: {_tbbm_commit()}",
           f"date_generated: {datetime.date.today().isoformat()}",
           f"regenerate: {REGENERATE}",
           f"epsilon: {EPSILON:g}",
           f"natoms: {natoms}",
           f"volume: {_fmt(states['volume'])}",
           "scene: " + _block(scene_input().splitlines()).rstrip("\n")]
    for st in STATES:
        m = states[st]
        for k in COUNTS:
            out.append(f"{st}_{k}: {m['counts'][k]}")
        for k in SCALARS:
            out.append(f"{st}_{k}: {_fmt(m[k])}")
        for k in VECTORS:
            out.append(f"{st}_{k}: " + " ".join(_fmt(v) for v in m[k]))
        for k in ARRAYS:
            rows = [f"{i + 1:<3d}" + "".join(f"{v:25.16e}" for v in row) for i, row in enumerate(m[k])]
            out.append(f"{st}_{k}: " + _block(rows).rstrip("\n"))
    out.append("...")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(out) + "\n")


def read_reference(path: Path = DATA) -> dict:
    try:
        import yaml  # noqa: PLC0415
    except ImportError as e:   # pragma: no cover
        raise ImportError("reading the regression references needs PyYAML (pip install pyyaml; "
                          "it is in the [test] extra)") from e
    raw = yaml.safe_load(path.read_text())
    ref = {k: raw[k] for k in ("lammps_version", "tbbm_commit", "date_generated", "epsilon", "natoms")}
    ref["volume"] = float(raw["volume"])
    ref["scene"] = raw["scene"]
    for st in STATES:
        m = {"counts": {k: int(raw[f"{st}_{k}"]) for k in COUNTS}}
        for k in SCALARS:
            m[k] = float(raw[f"{st}_{k}"])
        for k in VECTORS:
            m[k] = np.array(str(raw[f"{st}_{k}"]).split(), dtype=float)
        for k in ARRAYS:
            rows = np.array([line.split() for line in raw[f"{st}_{k}"].splitlines()], dtype=float)
            assert np.array_equal(rows[:, 0], np.arange(1, len(rows) + 1)), f"{st}_{k}: rows not by id"
            m[k] = rows[:, 1:]
        ref[st] = m
    return ref


# --------------------------------------------------------------------------- comparison

def worst_rel(new: np.ndarray, ref: np.ndarray) -> tuple[float, tuple]:
    """max |new - ref| / max |ref| (absolute where ref is all zero) and the index of the worst entry."""
    diff = np.abs(np.asarray(new, float) - np.asarray(ref, float))
    scale = float(np.abs(ref).max()) if np.size(ref) else 0.0
    idx = np.unravel_index(int(np.argmax(diff)), diff.shape) if diff.size else ()
    worst = float(diff.max()) if diff.size else 0.0
    if not np.isfinite(np.asarray(new, float)).all():
        return math.inf, idx
    return (worst / scale if scale > 0 else worst), idx


def compare(new: dict, ref: dict, eps: float | None = None) -> list[str]:
    """Every quantity of `new` that differs from `ref` by more than eps (default: the
    reference file's epsilon, as in LAMMPS' YAML files, or EPSILON_NO_FMA for a run whose
    log says it had no FMA), one message each."""
    if eps is None:
        eps = float(ref["epsilon"]) if new.get("fma", True) else EPSILON_NO_FMA
    bad = []
    if new.get("scene") is not None and new["scene"].strip() != ref["scene"].strip():
        a, b = new["scene"].strip().splitlines(), ref["scene"].strip().splitlines()
        line = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
        bad.append(f"scene: scene_input() differs from the scene of the references, first at line {line + 1}:\n"
                   f"    now: {a[line] if line < len(a) else '(end)'}\n"
                   f"    ref: {b[line] if line < len(b) else '(end)'}")
    for st in STATES:
        n, r = new[st], ref[st]
        for k in COUNTS:
            if k in n["counts"] and n["counts"][k] != r["counts"][k]:
                bad.append(f"{st}_{k}: {n['counts'][k]}, reference {r['counts'][k]} (must be equal)")
        for k in SCALARS:
            err, _ = worst_rel(n[k], r[k])
            if not err <= eps:
                bad.append(f"{st}_{k}: {float(n[k])!r}, reference {float(r[k])!r}: relative difference "
                           f"{err:.3e} > {eps:g}")
        for k, names in {**VECTORS, **ARRAYS}.items():
            if np.shape(n[k]) != np.shape(r[k]):
                bad.append(f"{st}_{k}: shape {np.shape(n[k])}, reference {np.shape(r[k])}")
                continue
            err, idx = worst_rel(n[k], r[k])
            if not err <= eps:
                where = (f"atom {idx[0] + 1} {names[idx[1]]}" if k in ARRAYS else names[idx[0]])
                bad.append(f"{st}_{k}: max relative difference {err:.3e} > {eps:g} (relative to "
                           f"max |ref| = {np.abs(r[k]).max():.6e}), worst at {where}: "
                           f"{float(n[k][idx])!r}, reference {float(r[k][idx])!r}")
    return bad


def report(bad: list[str], what: str = "one rank, in process") -> str:
    return (f"{len(bad)} quantities of the regression scene differ from {DATA.relative_to(HERE.parent)} "
            f"({what}):\n  " + "\n  ".join(bad) +
            f"\nIf the change is intended, regenerate the references with\n    {REGENERATE}\n"
            "and commit the new file (see tests/README.md).")


# --------------------------------------------------------------------------- command line

def main(argv: list[str] | None = None) -> int:
    import argparse  # noqa: PLC0415
    ap = argparse.ArgumentParser(description="Regression references of the tbbm engine (tests/data/"
                                 "regression_scene.yaml): check, or regenerate after an intended change.")
    ap.add_argument("--regenerate", action="store_true", help="rewrite the reference file from the current build")
    args = ap.parse_args(argv)
    states = compute_states()
    if args.regenerate:
        if not states["fma"]:
            sys.exit("regression.py: this run has no FMA (see EPSILON_NO_FMA); regenerate the references with a "
                     "native build on an x86-64-v3/v4 or ARM CPU and TBBM_KERNEL unset")
        write_reference(states)
        c = states["init"]["counts"]
        print(f"wrote {DATA}: {len(states['init']['forces'])} atoms; init: {c['bonds_intact']} intact and "
              f"{c['bonds_broken']} broken bonds, {c['contacts']} contacts, {c['wall_contacts']} wall contacts")
        return 0
    bad = compare(states, read_reference())
    if bad:
        print(report(bad))
        return 1
    print(f"regression scene matches {DATA} to {float(read_reference()['epsilon']):g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
