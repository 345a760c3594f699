#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-only
"""Speed of the paper's agglomerate impact: LAMMPS' BPM peer vs. our tbbm styles.

Usage (from the repository root, with the project's venv active)::

    python bench/bench_impact.py                      # 2000 steps, 1 and 2 MPI ranks
    python bench/bench_impact.py --steps 20000 --ranks 2
    python bench/bench_impact.py --only bpm --repeat 3 --results bench/results/today.md

The engine is ``tbbm.peer`` (its notes say what runs and what is printed), which the
validation report runs too; here its packing, inputs and logs go to bench/cache/runs.
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "pylib"))    # this checkout's tbbm first (an installed copy may be older)
from tbbm.peer import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(default_workdir=HERE / "cache" / "runs"))
