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
