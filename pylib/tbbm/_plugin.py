# SPDX-License-Identifier: GPL-2.0-only
"""Where the compiled LAMMPS plugin lives and how LAMMPS gets to load it.

This module must stay importable on its own and cheaply: the `lammps` package
imports it (through the ``lammps.plugins`` entry point, see pyproject.toml)
while `lammps` itself is still being imported. So nothing here imports
`lammps` at module level.

How the plugin is found
-----------------------
* ``import lammps`` and the wheel's ``lmp`` launcher call every
  ``lammps.plugins`` entry point and prepend the returned folders to
  ``LAMMPS_PLUGIN_PATH``.
* Each new LAMMPS instance loads every ``*plugin.so`` file in the folders on
  ``LAMMPS_PLUGIN_PATH``. A folder listed twice would load the plugin twice
  (LAMMPS then prints "Ignoring load ..."), so :func:`ensure_plugin_path` keeps
  the list free of duplicates.
* ``liblammps.so`` needs ``libmpi.so.12`` from the ``mpich`` wheel, which is not
  on the loader's search path. ``LD_LIBRARY_PATH`` set from Python comes too
  late for the running process, so :func:`preload_mpi` loads it with
  ``RTLD_GLOBAL`` before liblammps is opened.
"""

from __future__ import annotations

import ctypes
import os
import sys
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Optional, Sequence

if TYPE_CHECKING:  # pragma: no cover
    import lammps as _lammps

#: file name of the compiled plugin (LAMMPS auto-loads ``*plugin.so``)
PLUGIN_FILE = "tbbmplugin.so"
#: environment variable that points tbbm at another folder holding the plugin
#: (e.g. a CMake build folder during development)
PLUGIN_DIR_ENV = "TBBM_PLUGIN_DIR"
#: the LAMMPS wheel the plugin is built for (also pinned in pyproject.toml)
LAMMPS_WHEEL_VERSION = "2025.7.22.4.0"

_mpi_handle: Optional[ctypes.CDLL] = None


def plugin_dir() -> str:
    """Absolute folder containing ``tbbmplugin.so``.

    This is the ``lammps.plugins`` entry point. It returns
    ``$TBBM_PLUGIN_DIR`` if that is set, else the ``plugins`` folder inside the
    installed ``tbbm`` package.
    """
    override = os.environ.get(PLUGIN_DIR_ENV)
    folder = Path(override) if override else Path(__file__).resolve().parent / "plugins"
    return str(folder.resolve())


def plugin_path() -> str:
    """Absolute path of ``tbbmplugin.so`` (for ``plugin load <path>``)."""
    return os.path.join(plugin_dir(), PLUGIN_FILE)


def _clean_plugin_path(include_ours: bool) -> str:
    """Rewrite ``LAMMPS_PLUGIN_PATH`` without duplicates, with or without ours."""
    ours = plugin_dir()
    seen: set[str] = set() if include_ours else {os.path.realpath(ours)}
    entries = os.environ.get("LAMMPS_PLUGIN_PATH", "").split(os.pathsep)
    folders: list[str] = []
    for entry in ([ours] if include_ours else []) + entries:
        key = os.path.realpath(entry) if entry else ""
        if not entry or key in seen:
            continue
        seen.add(key)
        folders.append(entry)
    value = os.pathsep.join(folders)
    if value:
        os.environ["LAMMPS_PLUGIN_PATH"] = value
    else:
        os.environ.pop("LAMMPS_PLUGIN_PATH", None)
    return value


def ensure_plugin_path() -> str:
    """Make sure ``LAMMPS_PLUGIN_PATH`` lists :func:`plugin_dir` exactly once.

    Our folder goes first; other folders keep their order; duplicates of any
    folder are dropped. Returns the new value.
    """
    return _clean_plugin_path(include_ours=True)


def _mpich_libmpi() -> Optional[Path]:
    """Path of ``libmpi.so.12`` shipped by the ``mpich`` wheel, if installed."""
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        return None
    libs = [f for f in files if f.name.startswith("libmpi.so")]
    # prefer the real soname file over the libmpi.so symlink/linker script
    libs.sort(key=lambda f: (f.name != "libmpi.so.12", f.name))
    for f in libs:
        path = Path(str(f.locate())).resolve()
        if path.is_file():
            return path
    return None


def preload_mpi() -> Optional[str]:
    """Load the mpich wheel's ``libmpi.so.12`` with ``RTLD_GLOBAL``.

    After this, ``lammps.lammps()`` can open ``liblammps.so`` (which needs
    ``libmpi.so.12``) without ``LD_LIBRARY_PATH``. Returns the library path,
    or ``None`` where there is nothing to do (not Linux, no mpich wheel).
    Calling it again is harmless.
    """
    global _mpi_handle
    if not sys.platform.startswith("linux"):
        return None
    lib = _mpich_libmpi()
    if lib is None:
        return None
    if _mpi_handle is None:
        _mpi_handle = ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    return str(lib)


def _lammps_import_finished() -> bool:
    """True once ``import lammps`` has completed (not while it runs our hook)."""
    mod = sys.modules.get("lammps")
    return mod is not None and hasattr(mod, "__version__")


def new_lammps(args: Optional[Sequence[str]] = None, quiet: bool = True) -> "_lammps.lammps":
    """Create a ``lammps.lammps`` instance with the tbbm styles loaded.

    Parameters
    ----------
    args:
        extra LAMMPS command-line arguments (``cmdargs``).
    quiet:
        if true, add ``-log none -screen none`` (unless ``args`` already
        mention ``-log``/``-screen``).

    Raises
    ------
    RuntimeError
        if the plugin file is missing or LAMMPS does not know ``pair_style tbbm``
        after loading it.
    """
    preload_mpi()
    ensure_plugin_path()
    import lammps  # noqa: PLC0415

    cmdargs = list(args or [])
    if quiet:
        if not {"-log", "-l"} & set(cmdargs):
            cmdargs += ["-log", "none"]
        if not {"-screen", "-sc"} & set(cmdargs):
            cmdargs += ["-screen", "none"]
    lmp = lammps.lammps(cmdargs=cmdargs)
    if not lmp.has_style("pair", "tbbm"):
        lmp.close()
        where = plugin_path()
        hint = (
            "the file does not exist (was the package built? reinstall with `pip install .`)"
            if not os.path.isfile(where)
            else "the file exists but did not register its styles; check that it was built "
            f"for this LAMMPS ({lammps.__version__}, wheel {LAMMPS_WHEEL_VERSION}) "
            "and run `tbbm info`"
        )
        raise RuntimeError(
            f"LAMMPS does not know pair_style tbbm: plugin {where}: {hint}. "
            f"LAMMPS_PLUGIN_PATH={os.environ.get('LAMMPS_PLUGIN_PATH', '')}"
        )
    return lmp
