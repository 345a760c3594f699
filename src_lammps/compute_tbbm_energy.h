// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: compute tbbm/energy.  The energy ledger as a global vector
   (docs/compute_tbbm_energy.md); fix tbbm/energy does the sums.
------------------------------------------------------------------------- */

#ifndef TBBM_COMPUTE_TBBM_ENERGY_H
#define TBBM_COMPUTE_TBBM_ENERGY_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeTBBMEnergy : public Compute {
 public:
  ComputeTBBMEnergy(class LAMMPS *, int, char **);
  ~ComputeTBBMEnergy() override;
  void init() override;
  void compute_vector() override;

 private:
  class FixTBBMEnergy *fix = nullptr;
  void find_fix();
};

}    // namespace LAMMPS_NS

#endif
