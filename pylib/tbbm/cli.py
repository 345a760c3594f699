"""Command-line interface: ``tbbm <subcommand>``.

Subcommands register themselves in :data:`SUBCOMMANDS` through
:func:`subcommand`; each gets an ``argparse`` sub-parser and returns an exit
code.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Callable, Dict, List, Optional, Sequence, Tuple

Handler = Callable[[argparse.Namespace], int]
Configure = Callable[[argparse.ArgumentParser], None]

#: name -> (help text, configure-parser function, handler)
SUBCOMMANDS: Dict[str, Tuple[str, Configure, Handler]] = {}


def subcommand(name: str, help_text: str, configure: Optional[Configure] = None):
    """Decorator registering ``handler(args) -> int`` as ``tbbm <name>``."""

    def wrap(handler: Handler) -> Handler:
        SUBCOMMANDS[name] = (help_text, configure or (lambda p: None), handler)
        return handler

    return wrap


@subcommand("info", "print version, plugin location and whether LAMMPS loads the plugin")
def _info(args: argparse.Namespace) -> int:
    import tbbm  # noqa: PLC0415

    print(f"tbbm version:       {tbbm.__version__}")
    print(f"plugin file:        {tbbm.plugin_path()}"
          + ("" if os.path.isfile(tbbm.plugin_path()) else "  (MISSING)"))
    print(f"LAMMPS_PLUGIN_PATH: {os.environ.get('LAMMPS_PLUGIN_PATH', '')}")
    try:
        import lammps  # noqa: PLC0415

        lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none"])
    except Exception as exc:  # report, do not crash
        print(f"LAMMPS:             cannot start ({exc})")
        return 1
    try:
        print(f"LAMMPS version:     {lmp.version()} (wheel pinned: {tbbm.LAMMPS_WHEEL_VERSION})")
        loaded: List[List[str]] = lmp.available_plugins()
        ok = lmp.has_style("pair", "tbbm")
    finally:
        lmp.close()
    print(f"plugin loaded:      {'yes' if ok else 'NO (pair_style tbbm unknown)'}")
    print(f"plugin styles:      {len(loaded)}")
    for style, name in loaded:
        print(f"  {style:8s} {name}")
    return 0 if ok else 1


def _pack_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("out", help="LAMMPS data file to write (atom_style sphere)")
    p.add_argument("--n", type=int, default=None, help="particle count (paper: 4104)")
    p.add_argument("--porosity", type=float, default=None, help="target porosity in (0, 1) (paper: 0.43)")
    p.add_argument("--mould", type=float, default=None, help="mould diameter, m (give at most two of n/porosity/mould)")
    p.add_argument("--seed", type=int, default=12345, help="random seed")
    p.add_argument("--density", type=float, default=2650.0, help="particle density, kg/m^3")
    p.add_argument("--multiplier", type=float, default=1.2, help="contact-radius multiplier for the bond count")


@subcommand("pack", "pack a spherical agglomerate and write it as a LAMMPS data file", _pack_args)
def _pack(args: argparse.Namespace) -> int:
    import time as _time  # noqa: PLC0415

    from . import lammps_data  # noqa: PLC0415
    from . import packing as pk  # noqa: PLC0415

    try:
        params = pk.PackingParams(n_particles=args.n, porosity=args.porosity, mould_diameter=args.mould,
                                  seed=args.seed)
    except ValueError as exc:
        print(f"tbbm pack: {exc}", file=sys.stderr)
        return 2
    if not args.density > 0:
        print(f"tbbm pack: --density must be > 0 kg/m^3, got {args.density}", file=sys.stderr)
        return 2
    t0 = _time.time()
    try:
        packing = pk.pack(params, progress=True)
    except (ValueError, RuntimeError) as exc:
        print(f"tbbm pack: {exc}", file=sys.stderr)
        return 1
    lammps_data.write_data(args.out, packing, density=args.density, box_margin=1e-3)
    print(pk.report(packing, args.multiplier))
    print(f"written to {args.out} ({_time.time() - t0:.1f} s in all)")
    return 0


def _impact_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default=None, help="run folder (default runs/impact-<date-time>); must not hold a run")
    p.add_argument("--quick", action="store_true",
                   help="a small agglomerate (400 particles, porosity 0.45) for 0.2 ms: a first look in seconds")
    p.add_argument("--np", type=int, default=1, dest="nprocs", help="MPI ranks (1: in-process; N > 1: mpirun)")
    p.add_argument("--velocity", type=float, default=4.0, help="impact speed, m/s (> 0; default 4)")
    p.add_argument("--angle", type=float, default=0.0, help="angle from the plane's normal, degrees [0, 90)")
    p.add_argument("--duration", type=float, default=None, help="simulated time after first contact, s")
    p.add_argument("--seed", type=int, default=12345, help="packing and bond-strength seed (> 0)")
    p.add_argument("--impacts", type=int, default=1, help="repeated impacts, each relaunched from the gap (>= 1)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-report", action="store_true", help="skip the report (figures and table)")


@subcommand("impact", "run an agglomerate impact on a steel plane (the paper's case by default)", _impact_args)
def _impact(args: argparse.Namespace) -> int:
    import time as _time  # noqa: PLC0415

    from . import packing as pk  # noqa: PLC0415
    from .run import run_impact  # noqa: PLC0415
    from .scenarios import BondParams, ImpactScenario  # noqa: PLC0415

    if args.nprocs < 1:
        print(f"tbbm impact: --np must be >= 1, got {args.nprocs}", file=sys.stderr)
        return 2
    if args.seed <= 0:
        print(f"tbbm impact: --seed must be a positive integer, got {args.seed}", file=sys.stderr)
        return 2
    try:
        params = (pk.PackingParams(n_particles=400, porosity=0.45, seed=args.seed) if args.quick
                  else pk.PackingParams(seed=args.seed))
        duration = args.duration if args.duration is not None else (0.2e-3 if args.quick else 4e-3)
        scenario = ImpactScenario(velocity=args.velocity, angle=args.angle, duration=duration,
                                  bonds=BondParams(seed=args.seed), impacts=args.impacts,
                                  dump_every=0.02e-3 if args.quick else 0.1e-3,
                                  bond_dump_every=0.06e-3 if args.quick else 0.5e-3)
    except ValueError as exc:
        print(f"tbbm impact: {exc}", file=sys.stderr)
        return 2
    out = args.out or os.path.join("runs", _time.strftime("impact-%Y%m%d-%H%M%S"))
    if os.path.exists(os.path.join(out, "in.impact")):
        print(f"tbbm impact: {out} already holds a run; choose another --out folder", file=sys.stderr)
        return 1
    print(f"tbbm impact: packing {params.n_particles or pk.DEFAULT_N} particles ...", flush=True)
    packing = pk.pack(params)
    print(f"  {packing.summary()}")
    try:
        folder = run_impact(scenario, packing, out, nprocs=args.nprocs, progress=not args.no_progress)
    except (FileExistsError, RuntimeError) as exc:
        print(f"tbbm impact: {exc}", file=sys.stderr)
        return 1
    print(f"tbbm impact: done; input, parameters, log and dumps in {folder}")
    if not args.no_report:
        from .report import write_report  # noqa: PLC0415

        print(f"tbbm impact: report {write_report(folder)}")
    return 0


def _analyze_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", help="a finished run folder (from tbbm impact)")


@subcommand("analyze", "print the headline numbers of a finished run (and write RUN_DIR/analysis.json)",
            _analyze_args)
def _analyze(args: argparse.Namespace) -> int:
    import json  # noqa: PLC0415

    from .analysis import Run  # noqa: PLC0415
    from .report import headline  # noqa: PLC0415

    try:
        run = Run.open(args.run_dir)
        rows = headline(run)
    except (ValueError, FileNotFoundError) as exc:
        print(f"tbbm analyze: {exc}", file=sys.stderr)
        return 1
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
    (run.path / "analysis.json").write_text(json.dumps(dict(rows), indent=2))
    return 0


def _report_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", help="a finished run folder (from tbbm impact)")


@subcommand("report", "write RUN_DIR/report/report.md with figures and the headline numbers", _report_args)
def _report(args: argparse.Namespace) -> int:
    from .report import write_report  # noqa: PLC0415

    try:
        path = write_report(args.run_dir)
    except (ValueError, FileNotFoundError) as exc:
        print(f"tbbm report: {exc}", file=sys.stderr)
        return 1
    print(f"tbbm report: {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tbbm", description="Timoshenko beam bond model for LAMMPS: helper commands"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (help_text, configure, handler) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        configure(p)
        p.set_defaults(_handler=handler)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args._handler(args))


if __name__ == "__main__":
    sys.exit(main())
