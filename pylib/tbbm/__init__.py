# SPDX-License-Identifier: GPL-2.0-only
"""tbbm: Timoshenko beam bond model for bonded-particle DEM in LAMMPS.

Importing this package

* preloads the ``mpich`` wheel's ``libmpi.so.12`` (``RTLD_GLOBAL``), so that
  ``lammps.lammps()`` works without ``LD_LIBRARY_PATH``;
* makes sure ``LAMMPS_PLUGIN_PATH`` lists :func:`plugin_dir` once, so every new
  LAMMPS instance auto-loads ``tbbmplugin.so``.

Use :func:`new_lammps` to get an instance whose tbbm styles are checked.
"""

from __future__ import annotations

import sys
from importlib import metadata

from ._plugin import (
    LAMMPS_WHEEL_VERSION,
    _clean_plugin_path,
    _lammps_import_finished,
    PLUGIN_FILE,
    ensure_plugin_path,
    new_lammps,
    plugin_dir,
    plugin_path,
    preload_mpi,
)

try:
    __version__: str = metadata.version("tbbm")
except metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

__all__ = [
    "LAMMPS_WHEEL_VERSION",
    "PLUGIN_FILE",
    "__version__",
    "ensure_plugin_path",
    "new_lammps",
    "plugin_dir",
    "plugin_path",
    "preload_mpi",
]

preload_mpi()

if "lammps" not in sys.modules:
    # Import lammps now: its entry-point hook adds plugin_dir() to
    # LAMMPS_PLUGIN_PATH; then drop any duplicate it made.
    import lammps as _lammps  # noqa: F401

    ensure_plugin_path()
elif _lammps_import_finished():
    # lammps was imported before us (e.g. entry points not installed)
    ensure_plugin_path()
else:
    # `import lammps` is running its entry-point hook, which imported us; it
    # prepends plugin_dir() to the variable right after, so take ours out now
    # (it may already be there) or the plugin would be listed, and loaded, twice.
    _clean_plugin_path(include_ours=False)
