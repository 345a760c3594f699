// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: compute tbbm/timestep.  The time-step limits found by pair_style
   tbbm at the setup of the last run, for thermo output and library callers.
------------------------------------------------------------------------- */

#ifndef TBBM_COMPUTE_TBBM_TIMESTEP_H
#define TBBM_COMPUTE_TBBM_TIMESTEP_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeTBBMTimestep : public Compute {
 public:
  ComputeTBBMTimestep(class LAMMPS *, int, char **);
  ~ComputeTBBMTimestep() override;
  void init() override;
  void compute_vector() override;

 private:
  class PairTBBM *pair;
};

}    // namespace LAMMPS_NS

#endif
