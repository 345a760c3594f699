// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: compute tbbm/atom.  Per-atom damage ratio (broken / initial
   bonds), initial and intact bond counts.
------------------------------------------------------------------------- */

#ifndef TBBM_COMPUTE_TBBM_ATOM_H
#define TBBM_COMPUTE_TBBM_ATOM_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeTBBMAtom : public Compute {
 public:
  ComputeTBBMAtom(class LAMMPS *, int, char **);
  ~ComputeTBBMAtom() override;
  void init() override;
  void compute_peratom() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

 private:
  int nmax;
  double **values;
  class PairTBBM *pair;
};

}    // namespace LAMMPS_NS

#endif
