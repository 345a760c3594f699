// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: compute tbbm/bond/local

   compute ID group tbbm/bond/local
   one row per bond kept by an atom of the group (broken bonds keep the
   loads they had when they broke):
     1 id_a  2 id_b  3 length  4 N (tension > 0)  5 shear force
     6 twisting moment  7 bending moment (larger end)
     8 tensile stress  9 shear stress  10 compressive stress
     11 tensile strength  12 shear strength  13 compressive strength
     14 state (0 intact, 1 tension, 2 shear, 3 compression, 4 flipped)
     15-17 bond axis x (unit vector from a to b, global components)
     18-20 moment on the beam at end a, bond-frame components (x, y, z)
     21-23 the same at end b
     24 elastic energy of the bond
------------------------------------------------------------------------- */

#include "compute_tbbm_bond_local.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "pair_tbbm.h"
#include "update.h"

#include <cmath>

using namespace LAMMPS_NS;
using namespace tbbm;

ComputeTBBMBondLocal::ComputeTBBMBondLocal(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), rows(nullptr), pair(nullptr)
{
  if (narg != 3) error->all(FLERR, "compute tbbm/bond/local takes no arguments after the group");
  local_flag = 1;
  size_local_cols = NCOLS;
  size_local_rows = 0;
}

ComputeTBBMBondLocal::~ComputeTBBMBondLocal() { memory->destroy(rows); }

void ComputeTBBMBondLocal::init()
{
  pair = PairTBBM::require(lmp, "compute tbbm/bond/local");
  pair->ensure_storage();
}

void ComputeTBBMBondLocal::compute_local()
{
  init();    // also when read before any run (from Python, or after a new pair_style)
  invoked_local = update->ntimestep;
  const double cs = pair->shear_factor();
  const BeamOptions &opt = pair->beam_options();
  const BondLaw &law = pair->bond_law();
  int *mask = atom->mask;
  tagint *tag = atom->tag;

  int count = 0;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit)
      count += pair->bonds_of(i).count();
  if (count > nmax) {
    memory->destroy(rows);
    nmax = count;
    memory->create(rows, nmax, NCOLS, "tbbm/bond/local:rows");
  }
  array_local = rows;
  size_local_rows = count;

  int m = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const BondSlots b = pair->bonds_of(i);
    for (int k = 0, n = b.count(); k < n; k++) {
      double s[MAX_BOND_WIDTH];
      b.get(k, s);
      double ma[3], mb[3], axis[3] = {0.0, 0.0, 0.0};
      const BeamStress st = law_stress(law, s, opt, cs, ma, mb);
      // the truss's axis from the positions (a partner out of reach: 0)
      const int j = law.id == LAW_TRUSS ? pair->find_atom(b.partner(k)) : -1;
      if (law.id != LAW_TRUSS || j >= 0) {
        double d[3];
        for (int c = 0; c < 3; c++) d[c] = j >= 0 ? atom->x[j][c] - atom->x[i][c] : 0.0;
        law_axis(law, s, d, axis);
      }
      double *r = rows[m++];
      r[0] = tag[i];
      r[1] = b.partner(k);
      r[2] = s[law.lprev];
      r[3] = s[law.n];
      r[4] = law.id == LAW_TRUSS ? 0.0 : beam_shear_force(s, ma, mb);
      r[5] = std::fabs(ma[0]);
      r[6] = beam_bending_moment(ma, mb);
      r[7] = st.tension;
      r[8] = st.shear;
      r[9] = st.compression;
      r[10] = s[law.str_t];
      r[11] = law_value(law, s, law.str_s);
      r[12] = s[law.str_c];
      r[13] = b.state(k);
      for (int c = 0; c < 3; c++) {
        r[14 + c] = axis[c];
        r[17 + c] = ma[c];
        r[20 + c] = mb[c];
      }
      r[23] = law_energy(law, s, opt);
    }
  }
}

double ComputeTBBMBondLocal::memory_usage() { return (double) nmax * NCOLS * sizeof(double); }
