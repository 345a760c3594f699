# SPDX-License-Identifier: GPL-2.0-only
"""The impact input keeps the ranks' work balanced (fix tbbm_balance): a lone sphere far out in
+x puts the shrink-wrapped box's middle, LAMMPS' first cut, beside the agglomerate, so one rank
starts with all its bonds; after the first rebalance both ranks hold a similar share."""

from __future__ import annotations

import re

import numpy as np

from mpi_runner import mpi_run, needs_mpi

from tbbm import lammps_data
from tbbm import packing as pk
from tbbm.scenarios import ImpactScenario


def nlocal_range(log: str) -> tuple[float, float]:
    """(max, min) atoms per rank at the end of the last run, from LAMMPS' summary."""
    m = re.findall(r"^Nlocal:\s+(\S+) ave\s+(\S+) max\s+(\S+) min", log, re.M)[-1]
    return float(m[1]), float(m[2])


@needs_mpi
def test_ranks_share_the_agglomerate_after_rebalancing(tmp_path):
    p = pk.pack(pk.PackingParams(n_particles=300, porosity=0.45, seed=3))
    s = ImpactScenario(dumps=False, velocity=1.0)
    dt = s.timestep(p)
    x = s.place(p)
    # the lone sphere: 30 agglomerate radii out in +x, at rest high above the plane
    far = x.mean(axis=0) + [30 * np.ptp(x[:, 0]), 0.0, 0.0]
    xs, radii = np.vstack([x, far]), np.append(p.radii, p.radii.min())
    lammps_data.write_data(tmp_path / "a.data", positions=xs, radii=radii, density=s.density, box_margin=1e-3)
    text = s.render(str(tmp_path / "a.data"), dt, steps=1001)    # the rebalance is at step 1000
    text = text.replace("velocity all set", f"group lump id 1:{len(x)}\nvelocity lump set")
    log = mpi_run(2, tmp_path / "np2", text, timeout=300)
    most, least = nlocal_range(log)
    # balanced by 1 + intact bonds per atom (and 5 % slack), so the atom counts differ a little;
    # without the rebalance they are 300 and 1
    assert most / least < 1.5, (most, least)
