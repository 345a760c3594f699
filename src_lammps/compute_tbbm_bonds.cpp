// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: compute tbbm/bonds

   compute ID group tbbm/bonds [near 0.8]
   vector: 1 intact, 2 broken in tension, 3 in shear, 4 in compression,
           5 intact bonds at or above near x tensile strength,
           6 intact bonds at or above near x shear strength,
           7 bonds created, 8 broken by flipping within one step
   A bond counts when its keeper (lower-tag atom) is in the group.
------------------------------------------------------------------------- */

#include "compute_tbbm_bonds.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "pair_tbbm.h"
#include "update.h"
#include "utils.h"

#include <cstring>

using namespace LAMMPS_NS;
using namespace tbbm;

ComputeTBBMBonds::ComputeTBBMBonds(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), near_fraction(0.8), pair(nullptr)
{
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "near") == 0 && iarg + 1 < narg) {
      near_fraction = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(near_fraction > 0.0 && near_fraction <= 1.0))
        error->all(FLERR, "compute tbbm/bonds: keyword near must be in (0, 1], got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "near") == 0) {
      error->all(FLERR, "compute tbbm/bonds: keyword near needs a value in (0, 1]");
    } else
      error->all(FLERR, "compute tbbm/bonds: unknown keyword {} (allowed: near)", arg[iarg]);
  }
  vector_flag = 1;
  size_vector = 8;
  extvector = 0;
  vector = new double[size_vector];
}

ComputeTBBMBonds::~ComputeTBBMBonds() { delete[] vector; }

void ComputeTBBMBonds::init()
{
  pair = PairTBBM::require(lmp, "compute tbbm/bonds");
  pair->ensure_storage();
}

void ComputeTBBMBonds::compute_vector()
{
  init();    // also when read before any run (from Python, or after a new pair_style)
  invoked_vector = update->ntimestep;
  const double cs = pair->shear_factor();
  int *mask = atom->mask;
  double local[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const BondSlots b = pair->bonds_of(i);
    for (int k = 0, n = b.count(); k < n; k++) {
      local[6] += 1.0;
      const int state = b.state(k);
      if (state == INTACT) {
        const BondLaw &law = pair->bond_law();
        double s[MAX_BOND_WIDTH];
        b.get(k, s);
        double ma[3], mb[3];
        const BeamStress st = law_stress(law, s, pair->beam_options(), cs, ma, mb);
        local[0] += 1.0;
        if (st.tension >= near_fraction * s[law.str_t]) local[4] += 1.0;
        if (law.str_s >= 0 && st.shear >= near_fraction * s[law.str_s]) local[5] += 1.0;
      } else if (state == BROKEN_TENSION)
        local[1] += 1.0;
      else if (state == BROKEN_SHEAR)
        local[2] += 1.0;
      else if (state == BROKEN_COMPRESSION)
        local[3] += 1.0;
      else
        local[7] += 1.0;
    }
  }
  MPI_Allreduce(local, vector, 8, MPI_DOUBLE, MPI_SUM, world);
}
