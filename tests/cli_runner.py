# SPDX-License-Identifier: GPL-2.0-only
"""Running the `tbbm` command line from the tests (one copy for all test files)."""

from __future__ import annotations

import subprocess
import sys


def run_cli(*args, cwd, timeout=300):
    return subprocess.run([sys.executable, "-m", "tbbm.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)


def one_line_error(proc) -> str:
    """The refusal of a user error: exit 2, one line on stderr, no traceback; returns the line."""
    err = proc.stderr.strip()
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr and "\n" not in err, proc.stderr
    return err
