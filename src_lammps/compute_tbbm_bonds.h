// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: compute tbbm/bonds.  Global bond counts for thermo output.
------------------------------------------------------------------------- */

#ifndef TBBM_COMPUTE_TBBM_BONDS_H
#define TBBM_COMPUTE_TBBM_BONDS_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeTBBMBonds : public Compute {
 public:
  ComputeTBBMBonds(class LAMMPS *, int, char **);
  ~ComputeTBBMBonds() override;
  void init() override;
  void compute_vector() override;

 private:
  double near_fraction;
  class PairTBBM *pair;
};

}    // namespace LAMMPS_NS

#endif
