// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: compute tbbm/energy

   compute ID all tbbm/energy
   vector (J): the terms of FixTBBMEnergy::Term, in that order
------------------------------------------------------------------------- */

#include "compute_tbbm_energy.h"

#include "error.h"
#include "fix_tbbm_energy.h"
#include "group.h"
#include "modify.h"
#include "update.h"

#include <cstring>

using namespace LAMMPS_NS;

ComputeTBBMEnergy::ComputeTBBMEnergy(LAMMPS *lmp, int narg, char **arg) : Compute(lmp, narg, arg)
{
  if (narg != 3) error->all(FLERR, "compute tbbm/energy takes no keywords (compute ID all tbbm/energy)");
  if (igroup != 0)
    error->all(FLERR, "compute tbbm/energy: the ledger covers the whole system; use group all, not {}",
               group->names[igroup]);
  vector_flag = 1;
  size_vector = FixTBBMEnergy::NTERM;
  extvector = 1;
  vector = new double[size_vector];
  // one ledger per system, shared by every compute tbbm/energy
  if (!modify->get_fix_by_id(FixTBBMEnergy::ID))
    modify->add_fix(fmt::format("{} all tbbm/energy", FixTBBMEnergy::ID));
  find_fix();
}

ComputeTBBMEnergy::~ComputeTBBMEnergy() { delete[] vector; }

void ComputeTBBMEnergy::find_fix()
{
  Fix *f = modify->get_fix_by_id(FixTBBMEnergy::ID);
  if (!f || strcmp(f->style, "tbbm/energy") != 0)
    error->all(FLERR, "compute tbbm/energy: its ledger fix {} is gone or is not a fix tbbm/energy (was it "
               "unfixed?); define the compute again", FixTBBMEnergy::ID);
  fix = static_cast<FixTBBMEnergy *>(f);
}

void ComputeTBBMEnergy::init() { find_fix(); }

void ComputeTBBMEnergy::compute_vector()
{
  find_fix();
  invoked_vector = update->ntimestep;
  fix->ledger(vector);
}
