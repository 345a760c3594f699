#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-only
"""Work-precision: error against wall time as the time step goes from 3 % of the
stability limit to the limit itself.

Usage (from the repository root, with the project's venv active)::

    python bench/work_precision.py                 # all three, about 2 minutes
    python bench/work_precision.py --only chain --results bench/results/work-precision.md

The measures are ``tbbm.work_precision`` (its notes say what each compares against), which
the validation report runs too; here their runs go to bench/cache/work-precision.
"""

import sys
from pathlib import Path

from tbbm.work_precision import main    # the installed package: it runs LAMMPS with its plugin in-process

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    sys.exit(main(default_workdir=HERE / "cache" / "work-precision"))
