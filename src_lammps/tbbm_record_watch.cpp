// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: what becomes of the bond and contact records between runs
   (tbbm_record_watch.h)
------------------------------------------------------------------------- */

#include "tbbm_record_watch.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_tbbm_store.h"

#include <algorithm>
#include <vector>

using namespace LAMMPS_NS;
using namespace tbbm;

namespace {
// the IDs of all ranks together, sorted
std::vector<tagint> all_sorted(MPI_Comm world, int nprocs, const std::vector<tagint> &mine)
{
  int n = (int) mine.size();
  std::vector<int> counts(nprocs), displs(nprocs);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  int total = 0;
  for (int p = 0; p < nprocs; p++) {
    displs[p] = total;
    total += counts[p];
  }
  std::vector<tagint> all(total);
  MPI_Allgatherv(mine.data(), n, MPI_LMP_TAGINT, all.data(), counts.data(), displs.data(), MPI_LMP_TAGINT, world);
  std::sort(all.begin(), all.end());
  return all;
}
}    // namespace

/* ---------------------------------------------------------------------- */

void TBBMRecordWatch::check_store_kept(const char *id)
{
  bigint all = 0;
  MPI_Allreduce(&lost, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (all > 0)
    error->all(FLERR,
               "pair_style tbbm: fix {} was deleted (unfix {}) and with it the state of {} bonds and contacts; "
               "do not unfix it. To keep a state apart, write_tbbm_bonds it before and read_tbbm_bonds it after; "
               "to start over, define pair_style tbbm again",
               id, id, all);
}

/* ----------------------------------------------------------------------
   the bonds each atom was given (either end, any state), counted
   from every rank's records, so that it does not depend on which partners are
   within ghost reach later (damage ratio of compute tbbm/atom).  Called when
   bonds are created, read or removed.
------------------------------------------------------------------------- */

void TBBMRecordWatch::recount_initial_bonds(FixTBBMStore &store)
{
  tagint *tag = atom->tag;
  int *n0 = store.nbond0;
  const int nlocal = atom->nlocal, nprocs = comm->nprocs;
  std::vector<tagint> mine;    // both ends of every bond kept here
  for (int i = 0; i < nlocal; i++) {
    const BondSlots b(&store, i);
    for (int k = 0, n = b.count(); k < n; k++) {
      mine.push_back(tag[i]);
      mine.push_back(b.partner(k));
    }
  }
  const std::vector<tagint> ends = all_sorted(world, nprocs, mine);
  for (int i = 0; i < nlocal; i++) {
    const auto range = std::equal_range(ends.begin(), ends.end(), tag[i]);
    n0[i] = (int) (range.second - range.first);
  }
}

/* ----------------------------------------------------------------------
   bonds and contacts name their partners by atom ID.  Renumbered atoms
   (delete_atoms compress yes, reset_atoms id) would silently join other
   atoms: stop.  Deleted partners (delete_atoms compress no): remove their
   bonds and contacts, as LAMMPS does with its own bonds, and say how many.
   Each atom remembers its ID in the store.
------------------------------------------------------------------------- */

void TBBMRecordWatch::check_atom_ids(FixTBBMStore &store)
{
  tagint *tag = atom->tag;
  tagint *selfid = store.selfid;
  const int nlocal = atom->nlocal;
  tagint local[3] = {0, 0, 0}, all[3];    // has state, an old ID, its new ID
  for (int i = 0; i < nlocal; i++) {
    if (BondSlots(&store, i).count() || store.contact_count(i)) local[0] = 1;
    if (selfid[i] && selfid[i] != tag[i] && !local[1]) {
      local[1] = selfid[i];
      local[2] = tag[i];
    }
  }
  MPI_Allreduce(local, all, 3, MPI_LMP_TAGINT, MPI_MAX, world);
  if (all[0] && all[1])
    error->all(FLERR,
               "pair_style tbbm: atom IDs changed since the bonds were made (atom {} is now {}: delete_atoms "
               "with compress yes, or reset_atoms id); bonds and contacts name their partners by ID and would "
               "join other atoms. Delete bonded atoms with 'delete_atoms ... compress no' and do not renumber "
               "atoms while tbbm bonds exist",
               all[1], all[2]);

  if (all[0] && atom->natoms < natoms) {
    // every ID that exists, on every rank (only after a deletion)
    const std::vector<tagint> ids = all_sorted(world, comm->nprocs, std::vector<tagint>(tag, tag + nlocal));
    auto exists = [&](tagint t) { return std::binary_search(ids.begin(), ids.end(), t); };
    bigint removed[3] = {0, 0, 0}, removed_all[3];    // intact bonds, broken bonds, contacts
    for (int i = 0; i < nlocal; i++) {
      const BondSlots b(&store, i);
      const int n = b.count();
      std::vector<char> keep(n);
      bool all_kept = true;
      for (int k = 0; k < n; k++) {
        keep[k] = exists(b.partner(k));
        if (!keep[k]) removed[b.state(k) == INTACT ? 0 : 1]++;
        all_kept = all_kept && keep[k];
      }
      if (!all_kept) store.keep_bonds(i, keep);
      std::vector<tagint> tags;
      std::vector<double> xi;
      for (int k = 0; k < store.contact_count(i); k++) {
        const int r = store.contact_record(i, k);
        if (!exists(store.contact_partner(r))) {
          removed[2]++;
          continue;
        }
        tags.push_back(store.contact_partner(r));
        xi.insert(xi.end(), store.contact_xi(r), store.contact_xi(r) + 3);
      }
      if ((int) tags.size() != store.contact_count(i)) store.set_contacts(i, tags, xi);
    }
    MPI_Allreduce(removed, removed_all, 3, MPI_LMP_BIGINT, MPI_SUM, world);
    recount_initial_bonds(store);
    if (comm->me == 0 && (removed_all[0] || removed_all[1] || removed_all[2]))
      utils::logmesg(lmp,
                     "pair tbbm: removed {} intact bonds, {} broken bonds and {} contacts whose partner atom was "
                     "deleted (those kept by the deleted atoms, the lower ID of each pair, went with them)\n",
                     removed_all[0], removed_all[1], removed_all[2]);
  }
  for (int i = 0; i < nlocal; i++) selfid[i] = tag[i];
  natoms = atom->natoms;
}
