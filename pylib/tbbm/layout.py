# SPDX-License-Identifier: GPL-2.0-only
"""The layouts shared with the C++ styles, in one place for Python: a bond's stored doubles
(``tbbm::slot`` in src_lammps/tbbm_beam.h; the values of a ``write_tbbm_bonds`` record), the
columns of ``compute tbbm/bond/local`` and ``compute tbbm/breaks``, and the terms of
``compute tbbm/energy``.  tests/test_layout.py checks SLOT and ENERGY_TERMS against the headers.
"""

from __future__ import annotations

#: index of each of a bond's doubles (TA, TB: the ends' total deformational rotations, rotation
#: vectors in bond-frame components; X, Y: frame axes; each a start of 3)
SLOT = dict(L0=0, LPREV=1, X=2, Y=5, N=8, TA=9, TB=12, RB=15, KA=16, KT=17, K4=18, K2=19,
            STR_C=20, STR_T=21, STR_S=22, INV_A=23, RB_I=24)
NVALUES = 25
#: the same for the truss law (``tbbm::truss_slot`` in src_lammps/tbbm_truss.h): axial force only
TRUSS_SLOT = dict(L0=0, LPREV=1, N=2, RB=3, KA=4, STR_C=5, STR_T=6, INV_A=7)
TRUSS_NVALUES = 8

#: columns of compute tbbm/bond/local (docs/compute_tbbm_bond_local.md), in order
BOND_COLUMNS = ("id_a", "id_b", "length", "N", "shear", "twist", "bend", "sigma_t", "sigma_s", "sigma_c",
                "str_t", "str_s", "str_c", "state", "nx", "ny", "nz",
                "ma_x", "ma_y", "ma_z", "mb_x", "mb_y", "mb_z", "energy")
#: columns of compute tbbm/breaks (docs/compute_tbbm_breaks.md), in order
BREAK_COLUMNS = ("step", "time", "id_a", "id_b", "x", "y", "z", "mode", "sigma_t", "sigma_s", "sigma_c")
#: the terms of compute tbbm/energy (docs/compute_tbbm_energy.md), in order, each with its name in
#: the ``FixTBBMEnergy::Term`` enum of src_lammps/fix_tbbm_energy.h
ENERGY_TERMS = {"ke_trans": "KE_TRANS", "ke_rot": "KE_ROT", "bond_elastic": "U_BOND",
                "contact_normal_elastic": "U_CONTACT_N", "contact_tangential_elastic": "U_CONTACT_T",
                "wall_normal_elastic": "U_WALL_N", "wall_tangential_elastic": "U_WALL_T",
                "damping_normal": "D_DAMP_N", "damping_tangential": "D_DAMP_T", "sliding": "D_SLIDE",
                "rolling": "D_ROLL", "wall_damping_normal": "D_WALL_DAMP_N",
                "wall_damping_tangential": "D_WALL_DAMP_T", "wall_sliding": "D_WALL_SLIDE",
                "wall_rolling": "D_WALL_ROLL", "released_at_failure": "E_RELEASED",
                "appeared_at_handover": "E_HANDOVER", "work_gravity": "W_GRAVITY", "work_walls": "W_WALLS",
                "work_other": "W_OTHER", "start_energy": "E_START", "residual": "RESIDUAL"}
