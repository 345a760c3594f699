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

#include "fix_tbbm_store.h"
#include "tbbm_bond_law.h"
#include "tbbm_break_log.h"
#include "tbbm_rolling_budget.h"
#include "tbbm_coeffs.h"
#include "tbbm_contact.h"
#include "tbbm_record_watch.h"
#include "tbbm_stability.h"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace tbbm {
class CellPairs;       // tbbm_cells.h, the contact candidates' cell list
struct KernelTarget;   // tbbm_kernel_targets.h, the batched beam kernel
}    // namespace tbbm

namespace LAMMPS_NS {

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
  double shear_factor() const { return opt.shear_factor; }
  const tbbm::BeamOptions &beam_options() const { return opt.beam; }
  // the bond law (pair_style tbbm law beam|truss), whose records the store holds
  const tbbm::BondLaw &bond_law() const { return *opt.law; }
  // the bonds of local atom i (valid until the store changes: bonds added, atoms moved)
  BondSlots bonds_of(int i) const { return BondSlots(store, i); }
  // the bond and contact state (fix tbbm/store, ID tbbm_store), created if missing
  FixTBBMStore *ensure_storage();
  FixTBBMStore *bond_store() const { return store; }    // set by init (ensure_storage)
  // the store fix is being deleted (unfix) with this many records on this rank
  void store_deleted(FixTBBMStore *fix, bigint n)
  {
    if (fix != store) return;
    store = nullptr;
    records.store_deleted(n);
  }
  // per-atom count of the bonds each atom was given, from all ranks
  void recount_initial_bonds() { records.recount_initial_bonds(*store); }
  const int *initial_bonds() const { return store->nbond0; }
  // local index of an atom id (-1 if absent); safe for ids above the map's range
  int find_atom(tagint id) const { return (id > 0 && id <= atom->map_tag_max) ? atom->map(id) : -1; }
  bool timoshenko() const { return opt.timoshenko; }
  // per-type material for walls and checks
  const tbbm::Material &type_material(int itype) const { return coef.material[itype]; }
  // the coefficients of a type pair (either order)
  const tbbm::PairCoeffs &pair_coeffs(int itype, int jtype) const
  {
    return coef.pairs[MIN(itype, jtype) * (atom->ntypes + 1) + MAX(itype, jtype)];
  }
  bool rolling_enabled() const { return opt.rolling; }
  // what happens to a bonded pair's contact (pair_style tbbm handover): PAPER, contacts between
  // unbonded pairs only, a broken bond's pair starts at its overlap; PARALLEL, contacts beside
  // the bonds whenever the spheres overlap; CONTINUOUS, a broken bond's pair starts from the
  // overlap it had at failure
  enum Handover { HANDOVER_PAPER, HANDOVER_PARALLEL, HANDOVER_CONTINUOUS };
  int handover_rule() const { return opt.handover; }
  bool clamp_enabled() const { return opt.clamp; }
  // the rolling budget of this step (tbbm_rolling_budget.h): opened and spent on by the
  // contacts in compute(), then spent on by each fix tbbm/wall
  tbbm::RollingBudget &rolling_budget() { return roll.budget; }
  // the break log (tbbm_break_log.h): this rank's failures that some compute tbbm/breaks has
  // not read yet, numbered from 0 since the pair style was defined
  bigint breaks_end() const { return (bigint) breaks.log.end(); }
  const TBBMBreak &break_number(bigint n) const { return breaks.log.number(n); }
  void set_break_reader(const std::string &id, bigint cursor) { breaks.log.set_reader(id, cursor); }

  // time-step limits found by the check at the last run setup (tbbm_stability.h)
  using TimestepLimits = TBBMStability::Limits;
  const TimestepLimits &timestep_limits() const { return stability.limits(); }
  // elastic energy of the intact bonds this rank keeps (energy ledger)
  double bond_energy_local();
  // the stability guard's latest 2/omega_max (setup or the last re-estimate in the run; 0 = none)
  double current_stable_step() const { return stability.current_limit(); }
  // a limit for messages: "1.234e-07 s", or "none" where 0
  static std::string limit_text(double limit)
  {
    return limit > 0.0 ? fmt::format("{:.4g} s", limit) : std::string("none");
  }

 protected:
  // the keywords of pair_style tbbm (settings(), restart files)
  struct Settings {
    const tbbm::BondLaw *law = &tbbm::bond_law(tbbm::LAW_BEAM);
    bool timoshenko = true;    // beam: timoshenko or euler
    tbbm::BeamOptions beam;    // bending, twisting
    bool rolling = true, contacts = true, clamp = false;
    int handover = HANDOVER_CONTINUOUS;
    double shear_factor = 4.0 / 3.0;
    int dt_check = 2;       // 0 off, 1 warn, 2 error, 3 error at the stability limit only (eqs 18-21 warn)
    int guard_every = 0;    // the stability guard also checks every N steps (0: at neighbor builds only)
  } opt;
  const tbbm::KernelTarget *kernel;    // the batched beam kernel's target (choose_beam_kernel)

  // where this step's loads go (with the energy ledger, compute tbbm/energy, to its arrays first:
  // f, t, 3 per local and ghost atom; from there into f and torque), the bonds broken this
  // step (keeper, partner), and the step of the last state increment
  struct StepLoads {
    class FixTBBMEnergy *ledger = nullptr;
    double *f = nullptr, *t = nullptr;
    std::vector<std::pair<int, tagint>> broke_now;
    bigint last_step = -1;
  } loads;

  // per type (material), per type pair i * (ntypes + 1) + j with i <= j (contact and bond
  // coefficients, tbbm_coeffs.h; pair_coeffs() orders the types), the contact law derived
  // from them in init_one (both orders), and the largest radius per type (the cutoff)
  struct Coefficients {
    std::vector<tbbm::Material> material;
    std::vector<tbbm::PairCoeffs> pairs;
    std::vector<tbbm::ContactLaw> law;
    double *maxrad = nullptr;
  } coef;
  FixTBBMStore *store = nullptr;
  // what becomes of the store's records between runs (renumbered or deleted atoms, unfix)
  TBBMRecordWatch records;
  // per intact bond record r (store->compact at neighbor builds and setups): its keeper i
  // and its partner's local or ghost index j, padded by BATCH entries for the kernel; valid
  // for the neighbor build, atom count and store layout they were made at
  struct BondPartners {
    std::vector<int> i, j;
    bigint built_at = -1;
    int nlocal = -1;
    long layout = -1;
  } partners;
  // contact candidates: local keeper a, partner b (unbonded neighbor pairs, and bonds broken
  // since the last neighbor build), rebuilt with the neighbor list by the cell list; in
  // compute_contacts, those touching this step and the contacts per keeper
  struct ContactCandidates {
    std::vector<int> a, b;
    bigint built_at = -1;
    int nlocal = -1;
    std::unique_ptr<tbbm::CellPairs> cells;    // finds them at a cost independent of the box volume
    std::vector<int> touching, touch_count;
  } cand;
  void build_candidates();

  void allocate();
  void bond_partners();
  void compute_bonds(bool increment);
  void compute_axial_bonds(bool increment);
  void compute_contacts(bool increment);
  void choose_beam_kernel();
  void warn_translation_only_integrators();
  bool intact_bond(int a, tagint tb) const;
  void apply_rolling();
  void report_moved_bonds(const double *moved);
  // bonds whose atoms were moved between runs (pair_tbbm_moved.cpp)
  static bool bond_moved(const double *s, const double *d);
  void fit_end_turns();
  bool follow_moved_bond(double *s, const double *d, int i, int j, double *moved, bool &changed);
  std::vector<double> end_turn;    // per local and ghost atom: fitted turn (4) and whether known

  // the forward and reverse comm of the pair: width values per atom of vec
  struct CommBuffer {
    double *vec = nullptr;
    int width = 6;
  } commbuf;
  // contacts' rolling resistance: per atom the sum of mu_r F_el over its contacts (local and
  // ghost, summed on the owner), and the budget of the capped torque (tbbm_rolling_budget.h)
  struct Rolling {
    std::vector<double> sum;
    tbbm::RollingBudget budget;
  } roll;
  double handover_gain[3] = {0.0, 0.0, 0.0};    // this run: bonds broken under overlap, energy gained, largest
  // the time-step check at each run's setup and the stability guard during runs
  // (tbbm_stability.h; it reads the bonds, contacts and settings of this pair style)
  friend class TBBMStability;
  TBBMStability stability;
  void record_break(int i, int j, const double *s, int mode);
  // the break log (tbbm_break_log.h), and the breaks it kept at the last extract("break_log")
  struct Breaks {
    tbbm::BreakLog<TBBMBreak> log;
    double kept = 0.0;
  } breaks;
  void prune_break_readers();
};

}    // namespace LAMMPS_NS

#endif
