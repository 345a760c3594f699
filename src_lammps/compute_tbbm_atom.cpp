// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: compute tbbm/atom

   compute ID group tbbm/atom
   columns: 1 damage ratio, 2 initial bonds, 3 intact bonds

   Each bond is kept by one atom; both ends are counted by tallying to the
   partner (often a ghost) and summing ghosts back by reverse comm.
------------------------------------------------------------------------- */

#include "compute_tbbm_atom.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "pair_tbbm.h"
#include "update.h"

using namespace LAMMPS_NS;

ComputeTBBMAtom::ComputeTBBMAtom(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), values(nullptr), pair(nullptr)
{
  if (narg != 3) error->all(FLERR, "compute tbbm/atom takes no arguments after the group");
  peratom_flag = 1;
  size_peratom_cols = 3;
  comm_reverse = 1;
}

ComputeTBBMAtom::~ComputeTBBMAtom() { memory->destroy(values); }

void ComputeTBBMAtom::init()
{
  pair = PairTBBM::require(lmp, "compute tbbm/atom");
  pair->ensure_storage();
}

void ComputeTBBMAtom::compute_peratom()
{
  init();    // also when read before any run (from Python, or after a new pair_style)
  invoked_peratom = update->ntimestep;
  if (atom->nmax > nmax) {
    memory->destroy(values);
    nmax = atom->nmax;
    memory->create(values, nmax, 3, "tbbm/atom:values");
    array_atom = values;
  }
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  for (int i = 0; i < nall; i++) values[i][0] = values[i][1] = values[i][2] = 0.0;

  // intact bonds: both ends (an intact bond's partner is always local or a ghost);
  // bonds given: the stored count, which does not depend on ghost reach
  for (int i = 0; i < nlocal; i++) {
    const BondSlots b = pair->bonds_of(i);
    for (int k = 0, n = b.count(); k < n; k++) {
      if (b.state(k) != tbbm::INTACT) continue;
      values[i][2] += 1.0;
      const int j = pair->find_atom(b.partner(k));
      if (j >= 0) values[j][2] += 1.0;
    }
  }
  comm->reverse_comm(this);
  const int *n0 = pair->initial_bonds();
  for (int i = 0; i < nlocal; i++) values[i][1] = n0[i];

  int *mask = atom->mask;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) {
      values[i][0] = values[i][1] = values[i][2] = 0.0;
      continue;
    }
    values[i][0] = values[i][1] > 0.0 ? (values[i][1] - values[i][2]) / values[i][1] : 0.0;
  }
}

int ComputeTBBMAtom::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = values[i][2];
  }
  return m;
}

void ComputeTBBMAtom::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    values[list[i]][2] += buf[m++];
  }
}

double ComputeTBBMAtom::memory_usage() { return (double) nmax * 3 * sizeof(double); }
