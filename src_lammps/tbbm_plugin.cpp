// SPDX-License-Identifier: GPL-2.0-only
// Registers the tbbm styles with LAMMPS.  The plugin ABI is declared here, as
// documented for LAMMPS plugins, since the PyPI wheel ships no lammpsplugin.h.

#include "lammps.h"

#include "compute_tbbm_atom.h"
#include "compute_tbbm_bond_local.h"
#include "compute_tbbm_bonds.h"
#include "compute_tbbm_breaks.h"
#include "compute_tbbm_energy.h"
#include "compute_tbbm_timestep.h"
#include "create_tbbm_bonds.h"
#include "fix_tbbm_energy.h"
#include "fix_tbbm_addtorque.h"
#include "fix_tbbm_store.h"
#include "fix_tbbm_wall.h"
#include "pair_tbbm.h"
#include "tbbm_bond_io.h"

using namespace LAMMPS_NS;

#ifndef TBBM_LAMMPS_VERSION
#error "TBBM_LAMMPS_VERSION must name the LAMMPS version (e.g. \"22 Jul 2025\")"
#endif

extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

namespace {
Pair *pair_tbbm_creator(LAMMPS *lmp) { return new PairTBBM(lmp); }
Command *create_bonds_creator(LAMMPS *lmp) { return new CreateTBBMBonds(lmp); }
Command *write_bonds_creator(LAMMPS *lmp) { return new WriteTBBMBonds(lmp); }
Command *read_bonds_creator(LAMMPS *lmp) { return new ReadTBBMBonds(lmp); }
template <class T> T *make(LAMMPS *lmp, int narg, char **arg) { return new T(lmp, narg, arg); }

void add(lammpsplugin_regfunc reg, void *lmp, void *handle, const char *style, const char *name, const char *info,
         lammpsplugin_factory1 *v1, lammpsplugin_factory2 *v2)
{
  lammpsplugin_t plugin;
  plugin.version = TBBM_LAMMPS_VERSION;
  plugin.style = style;
  plugin.name = name;
  plugin.info = info;
  plugin.author = "tbbm developers";
  if (v1)
    plugin.creator.v1 = v1;
  else
    plugin.creator.v2 = v2;
  plugin.handle = handle;
  (*reg)(&plugin, lmp);
}
}    // namespace

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto reg = (lammpsplugin_regfunc) regfunc;
  add(reg, lmp, handle, "pair", "tbbm", "Timoshenko beam bonds + Hertz-Mindlin contacts",
      (lammpsplugin_factory1 *) &pair_tbbm_creator, nullptr);
  add(reg, lmp, handle, "command", "create_tbbm_bonds", "bond pairs of a group by contact radius",
      (lammpsplugin_factory1 *) &create_bonds_creator, nullptr);
  add(reg, lmp, handle, "command", "write_tbbm_bonds", "write the bond and contact state to a text file",
      (lammpsplugin_factory1 *) &write_bonds_creator, nullptr);
  add(reg, lmp, handle, "command", "read_tbbm_bonds", "read the bond and contact state from a text file",
      (lammpsplugin_factory1 *) &read_bonds_creator, nullptr);
  add(reg, lmp, handle, "fix", "tbbm/wall", "plane wall with the tbbm contact law", nullptr,
      (lammpsplugin_factory2 *) &make<FixTBBMWall>);
  add(reg, lmp, handle, "fix", "tbbm/store", "bond and contact state of pair_style tbbm (internal)", nullptr,
      (lammpsplugin_factory2 *) &make<FixTBBMStore>);
  add(reg, lmp, handle, "fix", "tbbm/energy", "energy ledger behind compute tbbm/energy (internal)", nullptr,
      (lammpsplugin_factory2 *) &make<FixTBBMEnergy>);
  add(reg, lmp, handle, "fix", "tbbm/addtorque", "add a torque to each atom of a group", nullptr,
      (lammpsplugin_factory2 *) &make<FixTBBMAddTorque>);
  add(reg, lmp, handle, "compute", "tbbm/atom", "per-atom damage ratio and bond counts", nullptr,
      (lammpsplugin_factory2 *) &make<ComputeTBBMAtom>);
  add(reg, lmp, handle, "compute", "tbbm/bonds", "global bond counts by state", nullptr,
      (lammpsplugin_factory2 *) &make<ComputeTBBMBonds>);
  add(reg, lmp, handle, "compute", "tbbm/bond/local", "per-bond loads, stresses and strengths", nullptr,
      (lammpsplugin_factory2 *) &make<ComputeTBBMBondLocal>);
  add(reg, lmp, handle, "compute", "tbbm/breaks", "bond failures since the last call", nullptr,
      (lammpsplugin_factory2 *) &make<ComputeTBBMBreaks>);
  add(reg, lmp, handle, "compute", "tbbm/energy", "energy ledger: kinetic, elastic, dissipated, external work",
      nullptr, (lammpsplugin_factory2 *) &make<ComputeTBBMEnergy>);
  add(reg, lmp, handle, "compute", "tbbm/timestep", "critical step (eqs 18-21) and stability limit", nullptr,
      (lammpsplugin_factory2 *) &make<ComputeTBBMTimestep>);
}
