// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: what becomes of the bond and contact records (fix tbbm/store)
   between runs.  They name their partners by atom ID: renumbered atoms
   would join other atoms (stop), deleted partners take their records
   with them (removed, and said); a deleted store loses them all (stop at
   the next run).  Also the per-atom count of the bonds each atom was
   given, which computes read for the damage ratio.
------------------------------------------------------------------------- */

#ifndef TBBM_RECORD_WATCH_H
#define TBBM_RECORD_WATCH_H

#include "pointers.h"

namespace LAMMPS_NS {

class FixTBBMStore;

class TBBMRecordWatch : protected Pointers {
 public:
  explicit TBBMRecordWatch(LAMMPS *lmp) : Pointers(lmp) {}

  // the store was deleted (unfix) holding this many records on this rank
  void store_deleted(bigint records) { lost += records; }
  // at a run's init: stop if a store was deleted with records (names the fix `id`)
  void check_store_kept(const char *id);
  // at a run's init: stop on renumbered atoms, remove the records of deleted partners
  void check_atom_ids(FixTBBMStore &store);
  // per-atom count of the bonds each atom was given (either end, any state), from all ranks
  void recount_initial_bonds(FixTBBMStore &store);

 private:
  bigint lost = 0;      // records of a deleted store
  bigint natoms = 0;    // the atoms at the last ID check (a drop means deletions)
};

}    // namespace LAMMPS_NS

#endif
