// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: compute tbbm/timestep

   compute ID group tbbm/timestep
   vector: 1 Rayleigh step (eq 19), 2 bond step 2 sqrt(m_min / K_b,max) (eq 20),
           3 critical step (eq 18, min of 1 and 2), 4 stability limit 2 / omega_max,
           5 timestep / critical, 6 timestep / stability limit,
           7 omega_max, 8 m_min, 9 K_b,max
   0 where a limit does not apply (no contacts, no bonds).  The limits are
   those of the last run setup (pair_style tbbm's time-step check); the
   ratios use the current timestep.  The group is ignored.
------------------------------------------------------------------------- */

#include "compute_tbbm_timestep.h"

#include "error.h"
#include "pair_tbbm.h"
#include "update.h"

using namespace LAMMPS_NS;

ComputeTBBMTimestep::ComputeTBBMTimestep(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), pair(nullptr)
{
  if (narg > 3) error->all(FLERR, "compute tbbm/timestep: takes no keywords, got {}", arg[3]);
  vector_flag = 1;
  size_vector = 9;
  extvector = 0;
  vector = new double[size_vector];
  for (int k = 0; k < size_vector; k++) vector[k] = 0.0;
}

ComputeTBBMTimestep::~ComputeTBBMTimestep() { delete[] vector; }

void ComputeTBBMTimestep::init() { pair = PairTBBM::require(lmp, "compute tbbm/timestep"); }

void ComputeTBBMTimestep::compute_vector()
{
  // also called by library callers before any run (no init yet)
  pair = PairTBBM::require(lmp, "compute tbbm/timestep");
  const PairTBBM::TimestepLimits &t = pair->timestep_limits();
  if (!t.valid)
    error->all(FLERR, "compute tbbm/timestep: no values yet: pair_style tbbm finds them at the setup of a run "
                      "(use run 0 first)");
  invoked_vector = update->ntimestep;
  const double dt = update->dt;
  vector[0] = t.rayleigh;
  vector[1] = t.bond;
  vector[2] = t.critical;
  vector[3] = t.stable;
  vector[4] = t.critical > 0.0 ? dt / t.critical : 0.0;
  vector[5] = t.stable > 0.0 ? dt / t.stable : 0.0;
  vector[6] = t.omega_max;
  vector[7] = t.m_min;
  vector[8] = t.kb_max;
}
