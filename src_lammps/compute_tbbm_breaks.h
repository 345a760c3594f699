// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: compute tbbm/breaks.  The bond failures since its last call.
------------------------------------------------------------------------- */

#ifndef TBBM_COMPUTE_TBBM_BREAKS_H
#define TBBM_COMPUTE_TBBM_BREAKS_H

#include "compute.h"

#include <cstddef>

namespace LAMMPS_NS {

class ComputeTBBMBreaks : public Compute {
 public:
  static constexpr int NCOLS = 11;
  ComputeTBBMBreaks(class LAMMPS *, int, char **);
  ~ComputeTBBMBreaks() override;
  void init() override;
  void compute_local() override;

 private:
  bigint cursor;    // number of the first break not yet reported (PairTBBM::break_number)
  int nmax;
  double **rows;
  class PairTBBM *pair;
  // steps of the last two calls outside a run's setup: calls at changing intervals mean
  // consumers at different intervals, which share the breaks between them (warned once)
  bigint last_call = -1, last_gap = -1;
  bool warned = false;
  void check_interval();
};

}    // namespace LAMMPS_NS

#endif
