// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: fix tbbm/addtorque

   fix ID group tbbm/addtorque tx ty tz      (N m, added to every atom)
------------------------------------------------------------------------- */

#include "fix_tbbm_addtorque.h"

#include "atom.h"
#include "error.h"
#include "utils.h"

using namespace LAMMPS_NS;
using namespace FixConst;

FixTBBMAddTorque::FixTBBMAddTorque(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  if (narg != 6) error->all(FLERR, "fix tbbm/addtorque: expected three torque components tx ty tz");
  for (int c = 0; c < 3; c++) t[c] = utils::numeric(FLERR, arg[3 + c], false, lmp);
}

int FixTBBMAddTorque::setmask() { return POST_FORCE; }

void FixTBBMAddTorque::init()
{
  if (!atom->torque_flag) error->all(FLERR, "fix tbbm/addtorque requires atoms with torque (atom_style sphere)");
}

void FixTBBMAddTorque::setup(int vflag) { post_force(vflag); }

void FixTBBMAddTorque::post_force(int)
{
  double **torque = atom->torque;
  int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit)
      for (int c = 0; c < 3; c++) torque[i][c] += t[c];
}
