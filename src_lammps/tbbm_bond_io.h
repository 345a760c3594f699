// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: write_tbbm_bonds and read_tbbm_bonds commands.  The bond and
   contact state as a portable text file, the companion of write_data /
   read_data (whose per-atom lines cannot hold it: read_data reads at most
   255 characters per line).
------------------------------------------------------------------------- */

#ifndef TBBM_BOND_IO_H
#define TBBM_BOND_IO_H

#include "command.h"

namespace LAMMPS_NS {

class WriteTBBMBonds : public Command {
 public:
  WriteTBBMBonds(class LAMMPS *lmp) : Command(lmp) {}
  void command(int, char **) override;
};

class ReadTBBMBonds : public Command {
 public:
  ReadTBBMBonds(class LAMMPS *lmp) : Command(lmp) {}
  void command(int, char **) override;
};

}    // namespace LAMMPS_NS

#endif
