// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: Timoshenko beam bond model for LAMMPS (plugin).
   pair_style tbbm: every pair of particles is either bonded (Timoshenko
   beam with failure) or not (Hertz-Mindlin with rolling friction).
------------------------------------------------------------------------- */

#ifndef TBBM_PAIR_TBBM_H
#define TBBM_PAIR_TBBM_H

#include "atom.h"
#include "pair.h"

#include "tbbm_beam.h"
#include "tbbm_coeffs.h"
#include "tbbm_contact.h"

#include <map>
#include <string>
#include <vector>

namespace LAMMPS_NS {

// One atom's bond slots in the store fix (i2_tbbm_bondtag, d2_tbbm_bond): slot k holds the
// partner's ID (0: empty; slots fill from 0 without gaps), the bond's state (tbbm::BondState)
// and its tbbm::slot::NVALUES doubles.  Every style reads and writes bonds through this view.
class BondSlots {
 public:
  // fix property/atom has integer arrays only: the IDs are stored as int, so tagint must be
  // int (LAMMPS built with -DLAMMPS_SMALLBIG or SMALLSMALL, as the PyPI wheel is)
  static_assert(sizeof(tagint) == sizeof(int), "tbbm stores atom IDs in int arrays: needs 32-bit tagint");
  BondSlots(int *ib, double *db, int capacity) : ib_(ib), db_(db), cap_(capacity) {}
  int capacity() const { return cap_; }
  int count() const
  {
    int k = 0;
    while (k < cap_ && ib_[2 * k]) k++;
    return k;
  }
  tagint partner(int k) const { return ib_[2 * k]; }
  int state(int k) const { return ib_[2 * k + 1]; }
  int *state_ptr(int k) { return &ib_[2 * k + 1]; }
  double *values(int k) const { return db_ + k * tbbm::slot::NVALUES; }
  void set(int k, tagint partner, int state)
  {
    ib_[2 * k] = partner;
    ib_[2 * k + 1] = state;
  }
  void clear(int k) { ib_[2 * k] = ib_[2 * k + 1] = 0; }
  // slot of the bond with `partner`, or -1
  int find(tagint partner) const
  {
    for (int k = 0; k < cap_ && ib_[2 * k]; k++)
      if (ib_[2 * k] == partner) return k;
    return -1;
  }

 private:
  int *ib_;
  double *db_;
  int cap_;
};

// One bond failure, kept on the rank of the bond's lower-tag atom.
struct TBBMBreak {
  bigint step;
  double time;
  tagint tag_a, tag_b;
  double x[3];         // bond midpoint
  int mode;            // tbbm::BondState
  double tension, compression, shear;    // stresses at the break
};

class PairTBBM : public Pair {
 public:
  PairTBBM(class LAMMPS *);
  ~PairTBBM() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void setup() override;
  void finish() override;
  void *extract(const char *, int &) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  double memory_usage() override;

  // ---- interface for the other tbbm styles ----
  // the active pair style tbbm; an error naming `who` if there is none
  static PairTBBM *require(class LAMMPS *lmp, const char *who);
  static constexpr const char *STORE_ID = "tbbm_store";
  int max_bonds() const { return maxbond; }
  int max_contacts() const { return maxcontact; }
  double shear_factor() const { return shear_fac; }
  const tbbm::BeamOptions &beam_options() const { return beam_opt; }
  // the bond slots of local atom i (valid until atoms grow)
  BondSlots bonds_of(int i) const
  {
    return BondSlots(atom->iarray[idx_ibond][i], atom->darray[idx_dbond][i], maxbond);
  }
  // the whole store (the batched kernel addresses all bonds from one base)
  void bond_arrays(int **&ibond, double **&dbond);
  int contact_tag_index() const { return idx_icontact; }
  int contact_xi_index() const { return idx_dcontact; }
  void ensure_storage();
  // per-atom count of the bonds each atom was given (i_tbbm_nbond0), from all ranks
  void recount_initial_bonds();
  const int *initial_bonds() const { return atom->ivector[idx_nbond0]; }
  // local index of an atom id (-1 if absent); safe for ids above the map's range
  int find_atom(tagint id) const { return (id > 0 && id <= atom->map_tag_max) ? atom->map(id) : -1; }
  bool timoshenko() const { return beam_timoshenko; }
  // per-type material for walls and checks
  const tbbm::Material &type_material(int itype) const { return material[itype]; }
  // the coefficients of a type pair (either order)
  const tbbm::PairCoeffs &pair_coeffs(int itype, int jtype) const
  {
    return coeffs[MIN(itype, jtype) * (atom->ntypes + 1) + MAX(itype, jtype)];
  }
  bool rolling_enabled() const { return rolling; }
  bool clamp_enabled() const { return clamp; }
  // rolling torque the contacts already applied to local atom i (fix tbbm/wall adds at most
  // the rest of the cap I |omega| / dt)
  double rolling_applied(int i) const { return i < (int) roll_applied.size() ? roll_applied[i] : 0.0; }
  // a wall adds what it applied, so that the next wall sees the whole
  void add_rolling_applied(int i, double mag)
  {
    if (roll_applied.size() < (size_t) atom->nlocal) roll_applied.resize(atom->nlocal, 0.0);
    roll_applied[i] += mag;
  }
  // the break log: this rank's failures that some compute tbbm/breaks has not read yet.
  // Breaks are numbered from 0 since the pair style was defined; each reader (by compute ID)
  // has a cursor, and what every reader has passed is dropped (nothing is kept without one).
  bigint breaks_end() const { return breaks_first + (bigint) breaks.size(); }
  const TBBMBreak &break_number(bigint n) const { return breaks[n - breaks_first]; }
  void set_break_reader(const std::string &id, bigint cursor);

  // time-step limits found by the check at the last run setup (0 = none); valid once a run was set up
  struct TimestepLimits {
    double rayleigh = 0.0;     // eq 19, smallest particle (contacts yes only)
    double bond = 0.0;         // eq 20, 2 sqrt(m_min / K_b,max)
    double critical = 0.0;     // eq 18, min of the two
    double stable = 0.0;       // linear stability limit 2 / omega_max of bonds and contacts
    double omega_max = 0.0;    // rad/s
    double m_min = 0.0;        // lightest bonded particle
    double kb_max = 0.0;       // largest k_a of the intact bonds
    int iterations = 0;        // Lanczos iterations behind omega_max
    bool valid = false;
  };
  const TimestepLimits &timestep_limits() const { return dtlim; }

 protected:
  // settings
  bool beam_timoshenko, rolling, contacts, clamp;
  tbbm::BeamOptions beam_opt;
  double shear_fac;
  int maxbond, maxcontact;
  int dt_check;    // 0 off, 1 warn, 2 error
  int restart_slots[2];    // max_bonds, max_contacts of a restart file read (-1: none)

  // per type (material), per type pair i * (ntypes + 1) + j with i <= j (contact and bond
  // coefficients, tbbm_coeffs.h; pair_coeffs() orders the types), and the contact law
  // derived from them in init_one (both orders)
  std::vector<tbbm::Material> material;
  std::vector<tbbm::PairCoeffs> coeffs;
  std::vector<tbbm::ContactLaw> law;

  double *maxrad_type;    // largest radius per type, for the cutoff
  int idx_ibond, idx_dbond, idx_icontact, idx_dcontact, idx_selfid, idx_nbond0;
  bigint natoms_seen;    // atoms at the last ID check (a drop means deletions)
  bigint last_step;    // step of the last state increment
  // compute_contacts' copy of the previous contact lists, per local atom
  std::vector<int> old_count, new_count;
  std::vector<tagint> old_tag;
  std::vector<double> old_xi;

  // the intact bonds kept by local atoms, rebuilt at neighbor builds and setups
  std::vector<int> list_i, list_j;
  std::vector<double *> list_s;
  std::vector<int *> list_state;
  bigint bonds_built_at = -1;
  int bonds_nlocal = -1;
  const double *bonds_db0 = nullptr;
  const int *bonds_ib0 = nullptr;
  // contact candidates: local keeper a, partner b (unbonded neighbor pairs, and bonds broken
  // since the last neighbor build), rebuilt with the neighbor list
  std::vector<int> cand_a, cand_b;
  bigint contacts_built_at = -1;
  int contacts_nlocal = -1;

  void allocate();
  void compute_bonds(bool increment);
  void compute_contacts(bool increment);
  void check_timestep();
  void warn_translation_only_integrators();
  void check_atom_ids();
  bool intact_bond(int a, tagint tb) const;
  void apply_rolling();
  void report_moved_bonds(const double *moved);

  // stability estimate (pair_tbbm_timestep.cpp): omega_max^2 of M^-1/2 K M^-1/2 by Lanczos
  TimestepLimits dtlim;
  double *comm_vec;    // comm_width values per atom, moved by the forward/reverse comm above
  int comm_width = 6;
  // contacts' rolling resistance: per atom the sum of mu_r F_el over its contacts (local and
  // ghost, summed on the owner), and the magnitude of the capped torque applied
  std::vector<double> roll_sum, roll_applied;
  double handover[3] = {0.0, 0.0, 0.0};    // this run: bonds broken under overlap, energy gained, largest
  double stability_omega2(int &iterations);
  void record_break(int i, int j, const double *s, int mode);
  std::vector<TBBMBreak> breaks;    // breaks numbered breaks_first, breaks_first + 1, ...
  bigint breaks_first = 0;
  std::map<std::string, bigint> break_readers;
  void prune_break_readers();
  void trim_break_log();
  double break_log_size = 0.0;    // breaks.size() at the last extract("break_log")
  std::string store_command() const;
};

}    // namespace LAMMPS_NS

#endif
