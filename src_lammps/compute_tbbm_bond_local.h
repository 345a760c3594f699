// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: compute tbbm/bond/local.  Per-bond state for dump local.
------------------------------------------------------------------------- */

#ifndef TBBM_COMPUTE_TBBM_BOND_LOCAL_H
#define TBBM_COMPUTE_TBBM_BOND_LOCAL_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeTBBMBondLocal : public Compute {
 public:
  static constexpr int NCOLS = 24;
  ComputeTBBMBondLocal(class LAMMPS *, int, char **);
  ~ComputeTBBMBondLocal() override;
  void init() override;
  void compute_local() override;
  double memory_usage() override;

 private:
  int nmax;
  double **rows;
  class PairTBBM *pair;
};

}    // namespace LAMMPS_NS

#endif
