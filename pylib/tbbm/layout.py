# SPDX-License-Identifier: GPL-2.0-only
"""The layouts shared with the C++ styles, in one place for Python: a bond's stored doubles
(``tbbm::slot`` in src_lammps/tbbm_beam.h; the values of a ``write_tbbm_bonds`` record) and the
columns of ``compute tbbm/bond/local`` and ``compute tbbm/breaks``.  tests/test_layout.py
checks SLOT against the header.
"""

from __future__ import annotations

#: index of each of a bond's doubles (TA, TB: the ends' total deformational rotations, rotation
#: vectors in bond-frame components; X, Y: frame axes; each a start of 3)
SLOT = dict(L0=0, LPREV=1, X=2, Y=5, N=8, TA=9, TB=12, RB=15, KA=16, KT=17, K4=18, K2=19,
            STR_C=20, STR_T=21, STR_S=22, INV_A=23, RB_I=24)
NVALUES = 25

#: columns of compute tbbm/bond/local (docs/compute_tbbm_bond_local.md), in order
BOND_COLUMNS = ("id_a", "id_b", "length", "N", "shear", "twist", "bend", "sigma_t", "sigma_s", "sigma_c",
                "str_t", "str_s", "str_c", "state", "nx", "ny", "nz",
                "ma_x", "ma_y", "ma_z", "mb_x", "mb_y", "mb_z", "energy")
#: columns of compute tbbm/breaks (docs/compute_tbbm_breaks.md), in order
BREAK_COLUMNS = ("step", "time", "id_a", "id_b", "x", "y", "z", "mode", "sigma_t", "sigma_s", "sigma_c")
