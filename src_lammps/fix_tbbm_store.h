// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: fix tbbm/store, the internal store of the bond and contact state
   (created by pair_style tbbm with ID tbbm_store; not for input scripts).

   Each pair's state lives once, on its lower-tag atom (the keeper).  The
   records sit in pools, as many per atom as the atom keeps (no fixed slots):
   bonds in columns (one array per slot of the bond law, so that the batched
   kernel loads lanes with plain vector loads), contacts as (ID, xi[3]).
   An atom names its records by ranges into the pools; records move with
   their atom between ranks (exchange) and into restart files.  compact()
   rewrites the bond pool in atom order with every intact bond first, at
   each neighbor build: then the kernel walks bonds 0 .. intact_end() - 1.
------------------------------------------------------------------------- */

#ifndef TBBM_FIX_TBBM_STORE_H
#define TBBM_FIX_TBBM_STORE_H

#include "fix.h"

#include "tbbm_bond_law.h"

#include <vector>

namespace LAMMPS_NS {

class FixTBBMStore : public Fix {
 public:
  FixTBBMStore(class LAMMPS *, int, char **);
  ~FixTBBMStore() override;
  int setmask() override { return 0; }

  double memory_usage() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;

  // ---- bonds of local atom i: pool records fb0[i] .. fb0[i] + nb0[i] - 1, then fb1[i] .. (nb1[i]) ----
  int bond_count(int i) const { return nb0[i] + nb1[i]; }
  // pool index of atom i's k-th bond
  int bond_record(int i, int k) const { return k < nb0[i] ? fb0[i] + k : fb1[i] + (k - nb0[i]); }
  tagint partner(int r) const { return ptag[r]; }
  int state(int r) const { return pstate[r]; }
  const int *states() const { return pstate.data(); }
  void set_state(int r, int s) { pstate[r] = s; }
  double value(int r, int v) const { return col[v][r]; }
  void set_value(int r, int v, double x) { col[v][r] = x; }
  void get(int r, double *s) const
  {
    for (int v = 0; v < width; v++) s[v] = col[v][r];
  }
  void put(int r, const double *s)
  {
    for (int v = 0; v < width; v++) col[v][r] = s[v];
  }
  // the bond law whose records the store holds (fix tbbm/store ... law NAME), and their width
  const tbbm::BondLaw &bond_law() const { return *law; }
  // bond and contact records held on this rank
  bigint records() const { return (bigint) nrec + ncrec; }
  // append a bond to atom i's records (moves them to the pool's end unless already there)
  void add_bond(int i, tagint partner, int state, const double *s);
  // keep only atom i's bonds whose `keep` flag (in view order) is set
  void keep_bonds(int i, const std::vector<char> &keep);
  // forget every bond and contact of the local atoms
  void clear_all();
  // pool column v, for the batched kernel (valid until the pool changes)
  double *column(int v) { return col[v].data(); }

  // rewrite the bond pool: atom 0's intact bonds, atom 1's, ..., then the others; records
  // keep their order within an atom.  Returns the number of intact bonds.
  int compact(int nlocal);
  int intact_end() const { return nintact; }
  // counts changes of the layout (records added, moved or renumbered atoms): what a
  // caller derived from the layout is stale when this differs
  long layout() const { return layout_version; }

  // ---- contacts of local atom i: records fc[i] .. fc[i] + nc[i] - 1 ----
  int contact_count(int i) const { return nc[i]; }
  int contact_record(int i, int k) const { return fc[i] + k; }
  tagint contact_partner(int r) const { return ctag[r]; }
  double *contact_xi(int r) { return &cxi[3 * (size_t) r]; }
  // start a new set of contacts (the old ones stay readable through old_*): counts
  // per local atom, then add in any order; the new records of atom a are contiguous
  void begin_contacts(int nlocal, const std::vector<int> &count);
  double *add_contact(int a, tagint partner);    // returns its xi (zeroed)
  int old_contact_count(int a) const { return a < (int) old_nc.size() ? old_nc[a] : 0; }
  tagint old_contact_partner(int a, int k) const { return old_ctag[old_fc[a] + k]; }
  const double *old_contact_xi(int a, int k) const { return &old_cxi[3 * (size_t) (old_fc[a] + k)]; }
  void set_contacts(int i, const std::vector<tagint> &tags, const std::vector<double> &xi);

  // per atom: its ID when the state was last checked, and the bonds it was given
  tagint *selfid;
  int *nbond0;

 private:
  // per atom: bond ranges (first, count) x 2, contact range
  int *fb0, *nb0, *fb1, *nb1, *fc, *nc;
  // bond pool: size nrec + BATCH (padding the kernel may read past the last record)
  std::vector<tagint> ptag;
  std::vector<int> pstate;
  const tbbm::BondLaw *law;
  int width;
  std::vector<std::vector<double>> col;    // width columns
  int nrec = 0, nintact = 0;
  // contact pool and the previous one
  std::vector<tagint> ctag, old_ctag;
  std::vector<double> cxi, old_cxi;
  std::vector<int> old_fc, old_nc;
  int ncrec = 0;
  long layout_version = 0;
  int nmax_grown = 0;    // per-atom entries initialised so far

  int new_records(int n);    // n zeroed records at the pool's end; their first index
  void copy_record(int from, int to);
  int new_contacts(int i, int n);
  void clear_atom(int i);
  void resize_pool(int n);
  int record_size(int i) const;
  int record_doubles(int nbonds, int ncontacts) const;
};

// The bonds of one local atom, as every style reads them: count, partner ID,
// state (tbbm::BondState) and the values (the store's bond law's layout) of bond k = 0 .. count() - 1.
class BondSlots {
 public:
  BondSlots(FixTBBMStore *store, int i) : st_(store), i_(i) {}
  int count() const { return st_->bond_count(i_); }
  int record(int k) const { return st_->bond_record(i_, k); }
  tagint partner(int k) const { return st_->partner(record(k)); }
  int state(int k) const { return st_->state(record(k)); }
  void set_state(int k, int s) { st_->set_state(record(k), s); }
  double value(int k, int v) const { return st_->value(record(k), v); }
  void get(int k, double *s) const { st_->get(record(k), s); }
  void put(int k, const double *s) { st_->put(record(k), s); }
  // index k of the bond with `partner`, or -1
  int find(tagint partner) const
  {
    for (int k = 0, n = count(); k < n; k++)
      if (st_->partner(record(k)) == partner) return k;
    return -1;
  }

 private:
  FixTBBMStore *st_;
  int i_;
};

}    // namespace LAMMPS_NS

#endif
