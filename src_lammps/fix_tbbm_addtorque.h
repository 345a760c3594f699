// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: fix tbbm/addtorque.  Adds a torque to each atom of a group
   (fix addtorque turns a group torque into forces; beam tests need a
   couple on one sphere).
------------------------------------------------------------------------- */

#ifndef TBBM_FIX_TBBM_ADDTORQUE_H
#define TBBM_FIX_TBBM_ADDTORQUE_H

#include "fix.h"

namespace LAMMPS_NS {

class FixTBBMAddTorque : public Fix {
 public:
  FixTBBMAddTorque(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;

 private:
  double t[3];
};

}    // namespace LAMMPS_NS

#endif
