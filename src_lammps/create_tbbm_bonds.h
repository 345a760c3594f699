// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: create_tbbm_bonds command.  Bonds every pair of a group whose
   contact radii overlap (or one given pair), once, where it stands in the
   input script.
------------------------------------------------------------------------- */

#ifndef TBBM_CREATE_TBBM_BONDS_H
#define TBBM_CREATE_TBBM_BONDS_H

#include "command.h"

namespace LAMMPS_NS {

class CreateTBBMBonds : public Command {
 public:
  CreateTBBMBonds(class LAMMPS *lmp) : Command(lmp) {}
  void command(int, char **) override;

 private:
  class PairTBBM *pair = nullptr;
  int seed = 0;
  bool shared = false;
  bool add_bond(int i, int j, double rb);
};

}    // namespace LAMMPS_NS

#endif
