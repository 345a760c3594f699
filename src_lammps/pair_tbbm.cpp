// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: Timoshenko beam bond model for LAMMPS (plugin).
   pair_style tbbm: bonded pairs follow the Timoshenko beam law with
   failure; unbonded pairs follow Hertz-Mindlin with rolling friction.

   Every pair's state lives once, on its lower-tag atom ("keeper"), in
   fix tbbm/store (which moves it with the atom and into restart files),
   and is computed on the keeper's rank only, so results do not depend on
   the number of ranks.  Forces on ghost partners return by reverse comm.
------------------------------------------------------------------------- */

#include "pair_tbbm.h"

#include "atom.h"
#include "comm.h"
#include "compute.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "fix_tbbm_wall.h"
#include "force.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include "fix_tbbm_energy.h"
#include "tbbm_beam_batch.h"
#include "tbbm_cells.h"
#include "tbbm_fit_rotation.h"
#include "tbbm_kernel_targets.h"
#include "tbbm_strength.h"
#include "tbbm_timestep.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

using namespace LAMMPS_NS;
using namespace tbbm;

namespace {
// first value of the pair's restart section: identifies the bond-state layout
// (end rotations, docs/model.md section 2b, in fix tbbm/store); files of the incremental law
// start with 0 or 1, those of the fixed slots in fix property/atom with ..02,
// those from before the keywords handover and guard_every with ..03 (read: paper, 0)
constexpr int RESTART_MAGIC = 0x7bb20005;
constexpr int RESTART_MAGIC_BEFORE_LAW = 0x7bb20004;    // (files without the bond law: beam)
constexpr int RESTART_MAGIC_BEFORE_0_4 = 0x7bb20003;
constexpr int RESTART_MAGIC_SLOTS = 0x7bb20002;

// The keeper whose side of its bonds' loads is being summed (its bonds are consecutive in
// the store, so the sum is added once, with no load waiting on the previous bond's store)
struct KeeperSum {
  int atom = -1;
  double f[3] = {0.0, 0.0, 0.0}, t[3] = {0.0, 0.0, 0.0};
  void flush(double *ff, double *tf)
  {
    if (atom < 0) return;
    for (int c = 0; c < 3; c++) {
      ff[3 * atom + c] += f[c];
      tf[3 * atom + c] += t[c];
      f[c] = t[c] = 0.0;
    }
  }
};

// Adds the loads of the first n lanes of a stepped batch that the kernel finished (not
// skipped, not flagged for the scalar path, still intact) to the forces ff and torques tf;
// marks them in done[] and returns how many lanes it left to the caller.  A small function
// of its own, with unaliased pointers, so the sums stay in registers.
int add_batch_loads(const BeamBatch &b, int n, const int *keepers, const int *others, double *__restrict ff,
                    double *__restrict tf, KeeperSum &keeper, bool *done)
{
  int left = 0;
  KeeperSum k = keeper;
  for (int l = 0; l < n; l++) {
    done[l] = !b.skip[l] && !b.redo[l] && b.mode[l] == INTACT;
    if (!done[l]) {
      left++;
      continue;
    }
    const int i = keepers[l], j = others[l];
    if (i != k.atom) {
      k.flush(ff, tf);
      k.atom = i;
    }
    for (int c = 0; c < 3; c++) {
      k.f[c] += b.fa[c][l];
      k.t[c] += b.ta[c][l];
      ff[3 * j + c] -= b.fa[c][l];
      tf[3 * j + c] += b.tb[c][l];
    }
  }
  keeper = k;
  return left;
}
}    // namespace

/* ---------------------------------------------------------------------- */

PairTBBM::PairTBBM(LAMMPS *lmp) :
    Pair(lmp), records(lmp), stability(lmp, *this)
{
  single_enable = 0;
  restartinfo = 1;
  no_virial_fdotr_compute = 1;
  finitecutflag = 1;

  comm_forward = 6;                  // the stability estimate's vector (tbbm_stability.cpp)
  comm_reverse = tbbm::FIT_WIDTH;    // and the moved bonds' fit (pair_tbbm_moved.cpp)

  kernel = nullptr;
  cand.cells = std::make_unique<CellPairs>();
}

/* ---------------------------------------------------------------------- */

PairTBBM::~PairTBBM()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(coef.maxrad);
  }
}

/* ----------------------------------------------------------------------
   per-type and per-type-pair arrays; setflag is set for every pair so that
   our own checks (which name the missing keyword) report missing coefficients
------------------------------------------------------------------------- */

void PairTBBM::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(coef.maxrad, n, "pair:maxrad_type");
  for (int i = 0; i < n; i++) {
    coef.maxrad[i] = 0.0;
    for (int j = 0; j < n; j++) setflag[i][j] = 1;
  }
  coef.material.assign(n, Material());
  coef.pairs.assign(n * n, PairCoeffs());
  coef.law.assign(n * n, ContactLaw());
}

/* ----------------------------------------------------------------------
   pair_style tbbm keyword value ...
------------------------------------------------------------------------- */

void PairTBBM::settings(int narg, char **arg)
{
  auto yesno = [&](const std::string &key, const char *val) {
    if (strcmp(val, "yes") == 0) return true;
    if (strcmp(val, "no") == 0) return false;
    error->all(FLERR, "pair_style tbbm: keyword {} must be yes or no, got {}", key, val);
    return false;
  };
  // a repeated pair_style line starts again from the defaults
  opt = Settings();    // (handover continuous: bench/results/handover-rules.md)
  const BondLaw *asked = &tbbm::bond_law(LAW_BEAM);

  static const char *const known[] = {"law", "beam", "bending", "twisting", "rolling", "contacts", "clamp",
                                      "handover", "shear_factor", "dt_check", "guard_every"};
  int iarg = 0;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "max_bonds" || key == "max_contacts")
      error->all(FLERR,
                 "pair_style tbbm: keyword {} is gone: each atom now stores as many bonds and contacts as it "
                 "has (remove the keyword)",
                 key);
    bool is_known = false;
    for (const char *k : known) is_known = is_known || key == k;
    if (!is_known)
      error->all(FLERR,
                 "pair_style tbbm: unknown keyword {} (allowed: law, beam, bending, twisting, rolling, contacts, "
                 "clamp, handover, shear_factor, dt_check, guard_every)",
                 key);
    if (iarg + 2 > narg) error->all(FLERR, "pair_style tbbm: keyword {} needs a value", key);
    const char *val = arg[iarg + 1];
    if (key == "law") {
      asked = bond_law_named(val);
      if (!asked) error->all(FLERR, "pair_style tbbm: keyword law must be beam or truss, got {}", val);
    } else if (key == "beam") {
      if (strcmp(val, "timoshenko") == 0)
        opt.timoshenko = true;
      else if (strcmp(val, "euler") == 0)
        opt.timoshenko = false;
      else
        error->all(FLERR, "pair_style tbbm: keyword beam must be timoshenko or euler, got {}", val);
    } else if (key == "bending") {
      opt.beam.bending = yesno(key, val);
    } else if (key == "twisting") {
      opt.beam.twisting = yesno(key, val);
    } else if (key == "rolling") {
      opt.rolling = yesno(key, val);
    } else if (key == "contacts") {
      opt.contacts = yesno(key, val);
    } else if (key == "clamp") {
      opt.clamp = yesno(key, val);
    } else if (key == "handover") {
      if (strcmp(val, "paper") == 0)
        opt.handover = HANDOVER_PAPER;
      else if (strcmp(val, "parallel") == 0)
        opt.handover = HANDOVER_PARALLEL;
      else if (strcmp(val, "continuous") == 0)
        opt.handover = HANDOVER_CONTINUOUS;
      else
        error->all(FLERR, "pair_style tbbm: keyword handover must be paper, parallel or continuous, got {}", val);
    } else if (key == "shear_factor") {
      opt.shear_factor = utils::numeric(FLERR, val, false, lmp);
      if (!(opt.shear_factor > 0.0)) error->all(FLERR, "pair_style tbbm: keyword shear_factor must be > 0, got {}", val);
    } else if (key == "dt_check") {
      if (strcmp(val, "error") == 0)
        opt.dt_check = 2;
      else if (strcmp(val, "warn") == 0)
        opt.dt_check = 1;
      else if (strcmp(val, "no") == 0)
        opt.dt_check = 0;
      else if (strcmp(val, "stability") == 0)
        opt.dt_check = 3;
      else
        error->all(FLERR, "pair_style tbbm: keyword dt_check must be error, warn, stability or no, got {}", val);
    } else if (key == "guard_every") {
      if (!utils::is_integer(val) || utils::inumeric(FLERR, val, false, lmp) < 0)
        error->all(FLERR,
                   "pair_style tbbm: keyword guard_every must be an integer >= 0 (steps between the stability "
                   "guard's checks besides those at neighbor builds; 0: at neighbor builds only), got {}",
                   val);
      opt.guard_every = utils::inumeric(FLERR, val, false, lmp);
    } else {
      error->all(FLERR,
                 "pair_style tbbm: unknown keyword {} (allowed: law, beam, bending, twisting, rolling, contacts, "
                 "clamp, handover, shear_factor, dt_check, guard_every)",
                 key);
    }
    iarg += 2;
  }
  // the store holds records of one law: another law needs a store without bonds
  if (store && store->bond_law().id != asked->id) {
    bigint n = store->records(), total = 0;
    MPI_Allreduce(&n, &total, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    if (total > 0)
      error->all(FLERR, "pair_style tbbm: law {} asked for, but the store holds {} bonds and contacts of law {}; "
                 "choose the law before creating bonds", asked->name, total, store->bond_law().name);
  }
  opt.law = asked;
  if (asked->id == LAW_TRUSS && (!opt.beam.bending || !opt.beam.twisting || !opt.timoshenko))
    error->all(FLERR, "pair_style tbbm: keywords beam, bending and twisting are for law beam; a truss has no bending "
               "or twisting");
  // per-type arrays need the number of atom types, known once the box exists
  if (!allocated && domain->box_exist) allocate();
}

/* ----------------------------------------------------------------------
   pair_coeff I J keyword value ...  (keywords accumulate over lines)
------------------------------------------------------------------------- */

void PairTBBM::coeff(int narg, char **arg)
{
  if (narg < 2) error->all(FLERR, "pair_coeff (tbbm): expected I J keyword value ...");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  if ((narg - 2) % 2) error->all(FLERR, "pair_coeff (tbbm): every keyword needs a value");

  auto value = [&](const std::string &key, const char *v, Range range) {
    const double x = utils::numeric(FLERR, v, false, lmp);
    const std::string bad = out_of_range(range, x);
    if (!bad.empty()) error->all(FLERR, "pair_coeff (tbbm): {} {}, got {}", key, bad, v);
    return x;
  };

  // material (per type): only on lines whose two type ranges coincide
  double mE = 0.0, mG = 0.0, mnu = 0.0;
  bool hasE = false, hasG = false, hasnu = false;
  PairCoeffs line;    // what this line gives
  for (int iarg = 2; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    const char *v = arg[iarg + 1];
    if (key == "E") {
      mE = value(key, v, Range::positive);
      hasE = true;
    } else if (key == "G") {
      mG = value(key, v, Range::positive);
      hasG = true;
    } else if (key == "nu") {
      mnu = value(key, v, Range::poisson);
      hasnu = true;
    } else if (const CoeffKey *k = find_coeff(key)) {
      line.set(*k, value(key, v, k->range));
    } else {
      error->all(FLERR, "pair_coeff (tbbm): unknown keyword {} (allowed: {})", key,
                 coeff_names(CONTACT | BOND | SCATTER));
    }
  }

  if (hasE && hasG) error->all(FLERR, "pair_coeff (tbbm): give either E or G for a material, not both");
  if ((hasE || hasG) != hasnu)
    error->all(FLERR, "pair_coeff (tbbm): a material needs nu together with E or G");
  if (hasnu) {
    if (ilo != jlo || ihi != jhi)
      error->all(FLERR,
                 "pair_coeff (tbbm): material keywords E/G/nu set a type's own material; use them on "
                 "pair_coeff I I (or * *), not on {} {}",
                 arg[0], arg[1]);
    for (int i = ilo; i <= ihi; i++) coef.material[i] = Material{hasE ? mE : 2.0 * mG * (1.0 + mnu), mnu, true};
  }

  const int ntp = atom->ntypes + 1;
  for (int i = ilo; i <= ihi; i++)
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      PairCoeffs &pc = coef.pairs[i * ntp + j];
      for (int c = 0; c < NCOEFF; c++)
        if (line.has(c)) pc.v[c] = line.v[c];
      pc.given |= line.given;
    }
}

/* ---------------------------------------------------------------------- */

FixTBBMStore *PairTBBM::ensure_storage()
{
  records.check_store_kept(STORE_ID);
  Fix *fix = modify->get_fix_by_id(STORE_ID);
  if (fix && strcmp(fix->style, "tbbm/store") != 0)
    error->all(FLERR, "pair_style tbbm: fix {} is a fix {}, not the bond store fix tbbm/store; use another ID for "
               "that fix", STORE_ID, fix->style);
  if (fix && static_cast<FixTBBMStore *>(fix)->bond_law().id != opt.law->id) {
    // an empty store of another law (pair_style tbbm law ... before any bond): made anew
    modify->delete_fix(STORE_ID);
    fix = nullptr;
    store = nullptr;
  }
  if (!fix) fix = modify->add_fix(fmt::format("{} all tbbm/store law {}", STORE_ID, opt.law->name));
  store = static_cast<FixTBBMStore *>(fix);
  return store;
}

/* ---------------------------------------------------------------------- */

PairTBBM *PairTBBM::require(LAMMPS *lmp, const char *who)
{
  auto pair = dynamic_cast<PairTBBM *>(lmp->force->pair_match("tbbm", 1));
  if (!pair) lmp->error->all(FLERR, "{} requires pair_style tbbm", who);
  return pair;
}

/* ---------------------------------------------------------------------- */

void PairTBBM::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "pair_style tbbm requires atom attributes radius, rmass, omega and torque "
                      "(use atom_style sphere)");
  if (!comm->ghost_velocity)
    error->all(FLERR, "pair_style tbbm requires ghost velocities: add 'comm_modify vel yes'");
  if (force->newton_pair == 0)
    error->all(FLERR, "pair_style tbbm requires 'newton on' (each pair is computed once, by the rank "
                      "owning its lower-tag atom; forces reach ghosts by reverse communication)");
  if (atom->map_style == Atom::MAP_NONE)
    error->all(FLERR, "pair_style tbbm requires an atom map: add 'atom_modify map array' before the box "
                      "is created (read_data, create_box)");
  if (domain->triclinic) error->all(FLERR, "pair_style tbbm does not support triclinic boxes");
  // the contact law's damping and the time-step check take forces, masses and velocities in one
  // consistent set of units (mv^2 = energy, F t / m = velocity): units with conversion factors
  // (metal, real, electron) would give other physics without a word
  if (force->ftm2v != 1.0 || force->mvv2e != 1.0)
    error->all(FLERR, "pair_style tbbm does not support units {} (its force-time-mass and energy conversion "
                      "factors are not 1); use units si (as the examples), cgs, micro, nano or lj",
               update->unit_style);
  // contact candidates come from the style's own cell list, which does not see exclusions
  if (neighbor->nex_type || neighbor->nex_group || neighbor->nex_mol)    // (exclude itself is set later, in its init)
    error->all(FLERR, "pair_style tbbm does not honour neigh_modify exclude (its contacts come from its own "
                      "cell list), so excluded pairs would still touch: remove the exclusion (pair_style tbbm contacts "
                      "no switches contacts off for every pair)");
  if (update->whichflag == 2) error->all(FLERR, "pair_style tbbm cannot be used with minimize");
  // the bond moments come from each end's total rotation, integrated step by step from the
  // spins: a dump holds positions, not those rotations, so a rerun would give bending 0
  if (input->command && strcmp(input->command, "rerun") == 0)
    error->all(FLERR, "pair_style tbbm cannot be used with rerun: the bond moments come from each particle's total "
                      "rotation since the bond was made, which a dump does not hold (a rerun would give bending and "
                      "twisting moments 0); to recompute outputs, rerun the input itself, or read the state back with "
                      "read_restart or read_tbbm_bonds");

  choose_beam_kernel();
  ensure_storage();
  loads.ledger = dynamic_cast<FixTBBMEnergy *>(modify->get_fix_by_id(FixTBBMEnergy::ID));
  stability.find_walls();
  records.check_atom_ids(*store);
  warn_translation_only_integrators();
  // no neighbor list: the contact candidates come from our own cell list (build_candidates),
  // so LAMMPS does not bin the box at its builds

  // largest radius per type sets the contact cutoff
  const int ntypes = atom->ntypes;
  std::vector<double> local(ntypes + 1, 0.0);
  for (int i = 0; i < atom->nlocal; i++)
    local[atom->type[i]] = MAX(local[atom->type[i]], atom->radius[i]);
  MPI_Allreduce(local.data(), coef.maxrad, ntypes + 1, MPI_DOUBLE, MPI_MAX, world);

  // ghosts must reach every bond partner
  double maxlen = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    const BondSlots b = bonds_of(i);
    for (int k = 0, n = b.count(); k < n; k++)
      if (b.state(k) == INTACT) maxlen = MAX(maxlen, b.value(k, opt.law->lprev));
  }
  double allmax;
  MPI_Allreduce(&maxlen, &allmax, 1, MPI_DOUBLE, MPI_MAX, world);
  const double need = 1.2 * allmax + neighbor->skin;
  if (allmax > 0.0 && comm->cutghostuser < need) comm->cutghostuser = need;
}

/* ----------------------------------------------------------------------
   bonds and contacts act through torques: an integrator that moves atoms but
   leaves omega alone (fix nve, nvt, ...) silently drops them
------------------------------------------------------------------------- */

/* ----------------------------------------------------------------------
   the batched beam kernel: the best compiled target this CPU runs, or the one
   TBBM_KERNEL names; said in the log when it is first chosen or changes
------------------------------------------------------------------------- */

void PairTBBM::choose_beam_kernel()
{
  const char *forced = std::getenv("TBBM_KERNEL");
  std::string why;
  const tbbm::KernelTarget *chosen = tbbm::choose_kernel(forced, why);
  if (!chosen) error->all(FLERR, "pair_style tbbm: environment variable TBBM_KERNEL={}: {}", forced, why);
  if (chosen != kernel && comm->me == 0)
    utils::logmesg(lmp, "pair_style tbbm: beam kernel {} ({}), {}; FMA in the kernel: {}, in the rest: {}\n",
                   chosen->name, chosen->isa,
                   forced && *forced ? "forced by TBBM_KERNEL"
                                     : "the best this CPU runs of " + tbbm::kernel_target_names(),
                   chosen->fma ? "yes" : "no", TBBM_BUILT_WITH_FMA ? "yes" : "no");
  kernel = chosen;
}

/* ---------------------------------------------------------------------- */

void PairTBBM::warn_translation_only_integrators()
{
  if (comm->me != 0) return;
  for (Fix *fix : modify->get_fix_list()) {
    if (!fix->time_integrate) continue;
    const std::string style = fix->style;
    const bool rotates = style.find("sphere") != std::string::npos || utils::strmatch(style, "^rigid") ||
        style == "move" || style.find("bpm") != std::string::npos;
    if (!rotates)
      error->warning(FLERR,
                     "pair_style tbbm: fix {} ({}) integrates positions but not angular velocities, so the "
                     "bond moments and contact torques do nothing (bonds bend without resisting, energy is "
                     "not conserved); use fix nve/sphere or another sphere or rigid integrator",
                     fix->id, style);
  }
}

/* ---------------------------------------------------------------------- */

double PairTBBM::init_one(int i, int j)
{
  const int ntp = atom->ntypes + 1;
  const PairCoeffs &pc = coef.pairs[i * ntp + j];
  if (opt.contacts && !pc.complete(CONTACT))
    error->all(FLERR, "pair_style tbbm: pair_coeff {} {} is missing contact coefficient(s):{}", i, j,
               pc.missing(CONTACT));
  if (pc.any(BOND) && !pc.complete(BOND))
    error->all(FLERR, "pair_style tbbm: pair_coeff {} {} has an incomplete bond definition, missing:{}", i, j,
               pc.missing(BOND));
  for (int t : {i, j})
    if (!coef.material[t].set)
      error->all(FLERR, "pair_style tbbm: no material for atom type {}: give E (or G) and nu on pair_coeff {} {}",
                 t, t, t);

  const double e = pc.v[C_RESTITUTION];
  const ContactLaw l = contact_law(coef.material[i].E, coef.material[i].nu, coef.material[j].E, coef.material[j].nu, e > 0.0 ? e : 1.0,
                                   pc.v[C_MU_S], pc.v[C_MU_R], opt.rolling, opt.clamp);
  coef.law[i * ntp + j] = l;
  coef.law[j * ntp + i] = l;

  return coef.maxrad[i] + coef.maxrad[j];
}

/* ----------------------------------------------------------------------
   run setup: the force call that follows repeats the last step's state,
   so it must not add increments (docs/model.md hard case 6); check the time step
------------------------------------------------------------------------- */

void PairTBBM::setup()
{
  stability.check_at_setup();
}

/* ---------------------------------------------------------------------- */

void PairTBBM::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  const bigint step = update->ntimestep;
  // advance the bond state once per time step, never in a run's setup (whether
  // the run starts with pre yes or no, after reset_timestep or not)
  const bool increment = !update->setupflag && step != loads.last_step;
  loads.last_step = step;

  loads.broke_now.clear();
  // with other loads than ours the ledger keeps the pair's apart (fix tbbm/energy)
  double *lf = loads.ledger ? loads.ledger->pair_force() : nullptr;
  loads.f = lf ? lf : atom->f[0];
  loads.t = lf ? loads.ledger->pair_torque() : atom->torque[0];
  compute_bonds(increment);
  if (opt.contacts)
    compute_contacts(increment);
  else
    roll.budget.open(atom->nlocal);

  // the stability guard (tbbm_stability.h)
  if (opt.dt_check) stability.at_force_call(step);

  if (lf) {
    double *f = atom->f[0], *t = atom->torque[0];
    for (int k = 0, n = 3 * (atom->nlocal + atom->nghost); k < n; k++) {
      f[k] += loads.f[k];
      t[k] += loads.t[k];
    }
  }
}

/* ----------------------------------------------------------------------
   the intact bonds of local keepers with their partners' local or ghost
   indices (found by tag), for either law's loop
------------------------------------------------------------------------- */

void PairTBBM::bond_partners()
{
  tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;

  // the store keeps the intact bonds first, in keeper order (compact); the partners'
  // local or ghost indices stay valid until the next neighbor build (atoms migrate,
  // sort, ghosts renumber), a setup, or records added; in between only breaks change
  // the intact set, and those records are skipped by their state
  const bool stale = update->setupflag || neighbor->lastcall != partners.built_at || nlocal != partners.nlocal ||
      store->layout() != partners.layout;
  if (stale) {
    const int nint = store->compact(nlocal);
    partners.i.assign(nint + BATCH, 0);
    partners.j.assign(nint + BATCH, 0);
    for (int i = 0; i < nlocal; i++) {
      const BondSlots b = bonds_of(i);
      for (int k = 0, n = b.count(); k < n; k++) {
        if (b.state(k) != INTACT) continue;
        int j = find_atom(b.partner(k));
        if (j < 0)
          error->one(FLERR,
                     "pair_style tbbm: bond partner {} of atom {} is not on this rank or its ghosts: either it was "
                     "lost or deleted during the run (thermo_modify lost ignore, fix evaporate, ...: a bond cannot "
                     "follow a partner that is gone; delete bonded atoms between runs with delete_atoms ... compress "
                     "no, which removes their bonds), or the bond, {:.4g} m long now, outgrew the ghost cutoff "
                     "(raise comm_modify cutoff above it)",
                     b.partner(k), tag[i], b.value(k, opt.law->lprev));
        if (periodic) j = domain->closest_image(i, j);
        partners.i[b.record(k)] = i;
        partners.j[b.record(k)] = j;
      }
    }
    partners.built_at = neighbor->lastcall;
    partners.nlocal = nlocal;
    partners.layout = store->layout();
  }
}

/* ----------------------------------------------------------------------
   bonds that carry an axial force only: the truss law (tbbm_truss.h), and
   beam records with bending and twisting off, which need nothing else of
   the beam (their frame axis follows the chord, kept orthonormal, and their
   end rotations rest: no moment reads them).  At a run's setup, bonds whose
   atoms moved take their new length.
------------------------------------------------------------------------- */

void PairTBBM::compute_axial_bonds(bool increment)
{
  bond_partners();
  const double *xf = atom->x[0];
  const int nlocal = atom->nlocal;
  double *ff = loads.f;
  const int nb = store->intact_end();
  const BondLaw &bl = *opt.law;
  // the columns an axial step reads and writes (the rest of the record is read at a break)
  const double *l0 = store->column(bl.l0), *ka = store->column(bl.ka), *inv_a = store->column(bl.inv_a),
               *str_t = store->column(bl.str_t), *str_c = store->column(bl.str_c);
  double *lprev = store->column(bl.lprev), *axial = store->column(bl.n);
  const bool frame = bl.id == LAW_BEAM;
  double *xc[3] = {nullptr, nullptr, nullptr}, *yc[3] = {nullptr, nullptr, nullptr};
  if (frame)
    for (int c = 0; c < 3; c++) {
      xc[c] = store->column(slot::X + c);
      yc[c] = store->column(slot::Y + c);
    }
  double s[MAX_BOND_WIDTH], ma[3], mb[3];
  double moved[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  // LANES bonds at a time in two passes: the first, vectorised, takes each bond's length and
  // force (a square root and a division per bond, which bound a scalar loop on the divider) and
  // flags the bonds that need more than their force added (breaking, of no length, all at a
  // setup; beam records, whose frame follows the chord, always take the full path); the second
  // adds the forces to the atoms and handles the flagged bonds, one after the other.  Only with
  // vector gathers (AVX2 and up): on SSE2 and NEON loading the positions lane by lane costs more
  // than the divider saves, and the first pass takes one bond
#if defined(__AVX2__)
  constexpr int LANES = BATCH;
#else
  constexpr int LANES = 1;
#endif
  double dv[3][LANES], len[LANES], axial_n[LANES], n_per_l[LANES], usual[LANES];
  const int *pi = partners.i.data(), *pj = partners.j.data();
  const int *state = store->states();
  const double stepping = increment ? 1.0 : 0.0;
  for (int r0 = 0; r0 < nb; r0 += LANES) {
    const int m = std::min(LANES, nb - r0);
    TBBM_LANE_LOOP
    for (int l = 0; l < m; l++) {
      const int r = r0 + l;
      const long i3 = 3L * pi[r], j3 = 3L * pj[r];
      const double dx = xf[j3] - xf[i3], dy = xf[j3 + 1] - xf[i3 + 1], dz = xf[j3 + 2] - xf[i3 + 2];
      const double L = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double n = ka[r] * (L - l0[r]);
      const double stress = n * inv_a[r];
      dv[0][l] = dx;
      dv[1][l] = dy;
      dv[2][l] = dz;
      len[l] = L;
      axial_n[l] = n;
      n_per_l[l] = n / L;
      // written so that NaN lengths are flagged too
      const bool fine = (L > 0.0) & (stress < str_t[r]) & (-stress < str_c[r]);
      usual[l] = fine ? stepping : 0.0;
    }
    for (int l = 0; l < m; l++) {
      const int r = r0 + l;
      if (state[r] != INTACT) continue;    // broke since the last compact
      const int i = pi[r], j = pj[r];
      const double d[3] = {dv[0][l], dv[1][l], dv[2][l]}, L = len[l], n = axial_n[l];
      if (usual[l] == 0.0 || frame) {
        // coincident centres, or (beam records) an axis turned by 90 degrees or more in one step
        // (the beam kernel compares with the axis carried by the mean spin; here, without moments,
        // the last axis)
        const bool flipped =
            !(L > 0.0) || (frame && increment && xc[0][r] * d[0] + xc[1][r] * d[1] + xc[2][r] * d[2] <= 0.0);
        if (flipped) {
          store->get(r, s);
          store->set_state(r, BROKEN_FLIP);
          record_break(i, j, s, BROKEN_FLIP);
          continue;
        }
        if (!increment && std::fabs(L - lprev[r]) > 1e-12 * l0[r]) {    // atoms moved between runs
          moved[0] += 1.0;
          moved[1] = std::fmax(moved[1], std::fabs(L - lprev[r]) / l0[r]);
        }
        if (frame) {
          double x[3], y[3];
          for (int c = 0; c < 3; c++) {
            x[c] = d[c] / L;
            y[c] = yc[c][r];
          }
          axpy3(-dot3(y, x), x, y);
          scale3(1.0 / norm3(y), y, y);
          for (int c = 0; c < 3; c++) {
            xc[c][r] = x[c];
            yc[c][r] = y[c];
          }
        }
        const double stress = n * inv_a[r];
        if (stress >= str_t[r] || -stress >= str_c[r]) {
          if (increment) {
            lprev[r] = L;
            axial[r] = n;
            store->get(r, s);
            const int mode = law_failure(bl, s, law_stress(bl, s, opt.beam, opt.shear_factor, ma, mb));
            store->set_state(r, mode);
            record_break(i, j, s, mode);
            continue;
          }
          moved[3] += 1.0;    // moved so far that it breaks at the first step
        }
      }
      lprev[r] = L;
      axial[r] = n;
      const double f = n_per_l[l];
      for (int c = 0; c < 3; c++) {
        ff[3 * i + c] += f * d[c];
        ff[3 * j + c] -= f * d[c];
      }
      if (evflag)
        ev_tally_xyz(i, j, nlocal, 1, eflag_either ? 0.5 * n * n / ka[r] : 0.0, 0.0, f * d[0], f * d[1], f * d[2],
                     -d[0], -d[1], -d[2]);
    }
  }
  if (!increment) report_moved_bonds(moved);
}

/* ----------------------------------------------------------------------
   the beam law: the bonds' loads (and, with increment, their state advanced
   one step): the partner lists (bond_partners), then the batched kernel
   BATCH bonds at a time; lanes outside its small-rotation regime are redone
   by the scalar kernel
------------------------------------------------------------------------- */

void PairTBBM::compute_bonds(bool increment)
{
  // what carries only an axial force needs only the axial step
  if (opt.law->id == LAW_TRUSS || (!opt.beam.bending && !opt.beam.twisting)) return compute_axial_bonds(increment);
  bond_partners();
  double **x = atom->x, **omega = atom->omega;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;

  // flat views of the contiguous per-atom arrays (one load less per access)
  const double *xf = x[0], *wf = omega[0];
  double *ff = loads.f, *tf = loads.t;
  const int nb = store->intact_end();
  double *col[slot::NVALUES];
  for (int v = 0; v < slot::NVALUES; v++) col[v] = store->column(v);
  BeamBatch batch;
  batch.x = xf;
  batch.omega = wf;
  double fa[3], ta[3], tb[3], d[3], s[slot::NVALUES];
  double moved[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};    // see report_moved_bonds
  if (!increment) fit_end_turns();
  KeeperSum keeper;
  bool done[BATCH];
  for (int l = 0; l < BATCH; l++) done[l] = false;
  const int *state = store->states();
  for (int start = 0; start < nb; start += BATCH) {
    const int n = MIN(BATCH, nb - start);
    if (increment) {
      // lanes past the last bond read the padding (list entries 0, pool padding); unused
      for (int l = 0; l < BATCH; l++) {
        batch.ia[l] = 3L * partners.i[start + l];
        batch.ja[l] = 3L * partners.j[start + l];
      }
      // lanes past the end and bonds broken since the last compact keep their state
      for (int l = 0; l < BATCH; l++) batch.skip[l] = l >= n || state[start + l] != INTACT;
      for (int v = 0; v < slot::NVALUES; v++) batch.col[v] = col[v] + start;
      kernel->step(batch, dt, opt.beam, opt.shear_factor);
      // without energy and virial, the finished lanes' loads at once; the rest below
      if (!evflag && add_batch_loads(batch, n, &partners.i[start], &partners.j[start], ff, tf, keeper, done) == 0) continue;
    }

    for (int l = 0; l < n; l++) {
      const int r = start + l;
      if (store->state(r) != INTACT) continue;    // broke since the last compact
      if (increment && !evflag && done[l]) continue;    // loads added by add_batch_loads
      const int i = partners.i[r], j = partners.j[r];
      const bool scalar = !increment || batch.redo[l];
      if (scalar || evflag) {
        for (int c = 0; c < 3; c++) d[c] = xf[3 * j + c] - xf[3 * i + c];
        store->get(r, s);
      }
      if (increment) {
        int mode;
        if (batch.redo[l]) {
          if (!beam_update(s, d, omega[i], omega[j], dt))
            mode = BROKEN_FLIP;
          else {
            double ma[3], mb[3];
            beam_moments(s, opt.beam, ma, mb);
            mode = beam_failure(s, beam_stress(s, ma, mb, opt.shear_factor));
            if (mode == INTACT) beam_particle_loads(s, ma, mb, fa, ta, tb);
          }
          store->put(r, s);
        } else {
          mode = batch.mode[l];
          for (int c = 0; c < 3; c++) {
            fa[c] = batch.fa[c][l];
            ta[c] = batch.ta[c][l];
            tb[c] = batch.tb[c][l];
          }
        }
        if (mode != INTACT) {
          if (!scalar) store->get(r, s);
          store->set_state(r, mode);
          record_break(i, j, s, mode);
          continue;
        }
      } else {
        // run setup: no increment; atoms moved since the last step (set,
        // displace_atoms, read_tbbm_bonds) carry the frame with them (pair_tbbm_moved.cpp)
        bool moved_here;
        const bool breaks_at_once = !follow_moved_bond(s, d, i, j, moved, moved_here);
        if (moved_here) store->put(r, s);
        double ma[3], mb[3];
        beam_moments(s, opt.beam, ma, mb);
        if (moved_here && (breaks_at_once || beam_failure(s, beam_stress(s, ma, mb, opt.shear_factor)) != INTACT))
          moved[3] += 1.0;
        beam_particle_loads(s, ma, mb, fa, ta, tb);
      }

      for (int c = 0; c < 3; c++) {
        ff[3 * i + c] += fa[c];
        ff[3 * j + c] -= fa[c];
        tf[3 * i + c] += ta[c];
        tf[3 * j + c] += tb[c];
      }
      if (evflag)
        ev_tally_xyz(i, j, nlocal, 1, eflag_either ? beam_energy(s, opt.beam) : 0.0, 0.0, fa[0], fa[1], fa[2], -d[0],
                     -d[1], -d[2]);
    }
  }
  keeper.flush(ff, tf);
  if (!increment) report_moved_bonds(moved);
}

/* ----------------------------------------------------------------------
   at a run's setup: say so when atoms were moved between runs (moved[]:
   bonds, largest length change / L0, largest turn of the axis, bonds that now
   exceed a strength or flipped, bonds with no fitted end, their largest
   bending moment)
------------------------------------------------------------------------- */

void PairTBBM::report_moved_bonds(const double *moved)
{
  double sums[3] = {moved[0], moved[3], moved[4]}, maxs[3] = {moved[1], moved[2], moved[5]}, all_sums[3],
         all_maxs[3];
  MPI_Allreduce(sums, all_sums, 3, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(maxs, all_maxs, 3, MPI_DOUBLE, MPI_MAX, world);
  if (all_sums[0] == 0.0 || comm->me != 0) return;
  utils::logmesg(lmp,
                 "pair tbbm: {} bonds were moved since their last step (largest length change {:.3g} of L0, "
                 "largest turn of an axis {:.3g} deg): their frames turn with their particles, fitted to each "
                 "particle's bond directions\n",
                 (bigint) all_sums[0], all_maxs[0], all_maxs[1] * 180.0 / PI);
  if (all_sums[2] > 0.0 && all_maxs[2] > 0.0)
    error->warning(FLERR,
                   "pair_style tbbm: {} moved bonds have no end whose bonds turned together, with two of them at least "
                   "10 degrees apart (chains, doublets, deformed spots), so their turn about their own axis cannot "
                   "be seen and is taken as zero: their "
                   "bending moments (largest |M| = {:.4g}) may now point the wrong way; move such bodies only by "
                   "translations or turns about their bond axes",
                   (bigint) all_sums[2], all_maxs[2]);
  if (all_sums[1] > 0.0)
    error->warning(FLERR,
                   "pair_style tbbm: {} bonds moved between runs now exceed a strength or turned by 90 degrees "
                   "or more, and break at the first step; were the atoms moved (set, displace_atoms) or a bond "
                   "file read onto other positions by mistake?",
                   (bigint) all_sums[1]);
}

/* ---------------------------------------------------------------------- */

double PairTBBM::bond_energy_local()
{
  double u = 0.0, s[MAX_BOND_WIDTH];
  for (int i = 0; i < atom->nlocal; i++) {
    const BondSlots b = bonds_of(i);
    for (int k = 0, n = b.count(); k < n; k++) {
      if (b.state(k) != INTACT) continue;
      b.get(k, s);
      u += law_energy(*opt.law, s, opt.beam);
    }
  }
  return u;
}

/* ----------------------------------------------------------------------
   true if local keeper a holds an intact bond with the atom of ID tb (such a
   pair is a bond, not a contact)
------------------------------------------------------------------------- */

bool PairTBBM::intact_bond(int a, tagint tb) const
{
  const BondSlots b = bonds_of(a);
  const int k = b.find(tb);
  return k >= 0 && b.state(k) == INTACT;
}

/* ----------------------------------------------------------------------
   forget the break log's readers whose compute was deleted (uncompute)
------------------------------------------------------------------------- */

void PairTBBM::prune_break_readers()
{
  breaks.log.prune([this](const std::string &id) {
    Compute *c = modify->get_compute_by_id(id);
    return c && strcmp(c->style, "tbbm/breaks") == 0;
  });
}

/* ---------------------------------------------------------------------- */

void PairTBBM::record_break(int i, int j, const double *s, int mode)
{
  double ma[3], mb[3];
  const BeamStress st = law_stress(*opt.law, s, opt.beam, opt.shear_factor, ma, mb);    // the stresses the bond broke at
  TBBMBreak b;
  b.step = update->ntimestep;
  b.time = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  b.tag_a = atom->tag[i];
  b.tag_b = atom->tag[j];
  for (int c = 0; c < 3; c++) b.x[c] = 0.5 * (atom->x[i][c] + atom->x[j][c]);
  b.mode = mode;
  b.tension = st.tension;
  b.compression = st.compression;
  b.shear = st.shear;
  prune_break_readers();
  breaks.log.record(b);    // (only counted when nobody reads it)
  // the pair is a contact candidate from now on (compute_contacts); with contacts beside the
  // bonds it is one already, if it can touch before the next neighbor build
  if (opt.contacts && opt.handover != HANDOVER_PARALLEL) {
    cand.a.push_back(i);
    cand.b.push_back(j);
  }
  if (loads.ledger) {
    // the energy the bond held, and half the work its loads would have done over this step,
    // which the trapezoidal sum of the ledger counts for the step and the bond no longer does
    double fa[3], ta[3], tb[3], d[3];
    for (int c = 0; c < 3; c++) d[c] = atom->x[j][c] - atom->x[i][c];
    law_particle_loads(*opt.law, s, d, ma, mb, fa, ta, tb);
    double **v = atom->v, **w = atom->omega;
    const double dt = update->dt;
    double half_work = 0.0;
    for (int c = 0; c < 3; c++)
      half_work += fa[c] * (v[i][c] - v[j][c]) + ta[c] * w[i][c] + tb[c] * w[j][c];
    loads.ledger->add_event(FixTBBMEnergy::RELEASED, law_energy(*opt.law, s, opt.beam) + 0.5 * dt * half_work);
  }
  loads.broke_now.emplace_back(i, atom->tag[j]);

  // a bond that breaks while its particles overlap hands over to Hertz, whose elastic
  // energy at that overlap can be far above what the bond held: count what appears
  const double Ra = atom->radius[i], Rb = atom->radius[j], delta = Ra + Rb - s[opt.law->lprev];
  if (opt.contacts && delta > 0.0 && opt.handover == HANDOVER_PAPER) {
    const ContactLaw &l = coef.law[atom->type[i] * (atom->ntypes + 1) + atom->type[j]];
    const double hertz = l.normal_energy(Ra * Rb / (Ra + Rb), delta);
    const double gain = hertz - law_energy(*opt.law, s, opt.beam);
    if (gain > 0.0) {
      handover_gain[0] += 1.0;
      handover_gain[1] += gain;
      handover_gain[2] = MAX(handover_gain[2], gain);
    }
  }
}

/* ----------------------------------------------------------------------
   end of a run: report the energy that bonds breaking under overlap handed
   to their Hertz contacts (the paper's model; large at large overlaps)
------------------------------------------------------------------------- */

void PairTBBM::finish()
{
  stability.report_run();
  double sums[2] = {handover_gain[0], handover_gain[1]}, all_sums[2], largest;
  MPI_Allreduce(sums, all_sums, 2, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&handover_gain[2], &largest, 1, MPI_DOUBLE, MPI_MAX, world);
  handover_gain[0] = handover_gain[1] = handover_gain[2] = 0.0;
  if (all_sums[0] == 0.0 || comm->me != 0) return;
  error->warning(FLERR,
                 "pair_style tbbm: {} bonds broke while their particles overlapped; the Hertz contacts that "
                 "took over held {:.6g} J more elastic energy than the bonds (largest {:.6g} J). This is the "
                 "paper's hand-over (bond to Hertz contact), not an error; it is large when bonds fail in "
                 "compression at large overlaps. pair_style tbbm handover continuous (or parallel) hands over "
                 "without it",
                 (bigint) all_sums[0], all_sums[1], largest);
}

/* ----------------------------------------------------------------------
   contact candidates: the pairs of local and ghost atoms closer than
   R_a + R_b + skin (our own cell list, tbbm_cells.h: LAMMPS' bins span the
   whole box, which grows with flying debris), whose keeper (the lower-tag
   atom, which takes the pair) is local and which are not bonded.  A pair
   with a ghost is seen on both ranks; only the keeper's rank keeps it.
------------------------------------------------------------------------- */

void PairTBBM::build_candidates()
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  tagint *tag = atom->tag;
  cand.a.clear();
  cand.b.clear();
  cand.cells->build(nall, nall ? atom->x[0] : nullptr, atom->radius, neighbor->skin, [&](int i, int j) {
    const int a = tag[i] < tag[j] ? i : j, b = a == i ? j : i;
    // with contacts beside the bonds, bonded pairs are candidates too
    if (a >= nlocal || tag[a] == tag[b] || (opt.handover != HANDOVER_PARALLEL && intact_bond(a, tag[b]))) return;
    cand.a.push_back(a);
    cand.b.push_back(b);
  });
  cand.built_at = neighbor->lastcall;
  cand.nlocal = nlocal;
}

/* ----------------------------------------------------------------------
   contacts: the candidates that touch; the keeper keeps the tangential
   history keyed by the partner's tag
------------------------------------------------------------------------- */

void PairTBBM::compute_contacts(bool increment)
{
  double **v = atom->v, **omega = atom->omega;
  double *radius = atom->radius, *rmass = atom->rmass;
  tagint *tag = atom->tag;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int ntp = atom->ntypes + 1;
  const double dt = update->dt;
  const double *xf = atom->x[0];

  roll.sum.assign(nlocal + atom->nghost, 0.0);
  roll.budget.open(nlocal);

  // the candidate pairs, kept until the next neighbor build, with the pairs of bonds that
  // broke since appended (record_break)
  if (update->setupflag || neighbor->lastcall != cand.built_at || nlocal != cand.nlocal) build_candidates();

  // the candidates that touch, and how many per keeper: the store gives each keeper's
  // new contacts one range, and keeps the old ones readable for their history
  const int ncand = (int) cand.a.size();
  cand.touching.clear();
  cand.touch_count.assign(nlocal, 0);
  for (int m = 0; m < ncand; m++) {
    const int a = cand.a[m], b = cand.b[m];
    const double *xa = xf + 3 * a, *xb = xf + 3 * b;
    const double rsq = (xb[0] - xa[0]) * (xb[0] - xa[0]) + (xb[1] - xa[1]) * (xb[1] - xa[1]) +
        (xb[2] - xa[2]) * (xb[2] - xa[2]);
    if (!ContactLaw::touching(rsq, radius[a], radius[b])) continue;
    cand.touching.push_back(m);
    cand.touch_count[a]++;
  }
  store->begin_contacts(nlocal, cand.touch_count);

  for (const int m : cand.touching) {
    const int a = cand.a[m], b = cand.b[m];
    const double radsum = radius[a] + radius[b];
    double d[3] = {xf[3 * b] - xf[3 * a], xf[3 * b + 1] - xf[3 * a + 1], xf[3 * b + 2] - xf[3 * a + 2]};
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (r <= 0.0) error->one(FLERR, "pair_style tbbm: atoms {} and {} are at the same position", tag[a], tag[b]);
    if (radsum - r > OVERLAP_LIMIT * MIN(radius[a], radius[b]))
      error->one(FLERR,
                 "pair_style tbbm: atoms {} and {} overlap by {:.3g} of the smaller radius at step {}: the run is "
                 "blowing up (the time step {:.4g} s is too large for the stiffness the contact reached; the "
                 "stability limit was {} at setup and {} at the stability guard's last estimate, and contacts "
                 "stiffen as they compress) or the particles were placed inside each other. Reduce the time step",
                 tag[a], tag[b], (radsum - r) / MIN(radius[a], radius[b]), update->ntimestep, dt,
                 limit_text(stability.limits().stable), limit_text(stability.current_limit()));
    double n[3];
    scale3(1.0 / r, d, n);

    double *hist = store->add_contact(a, tag[b]);
    bool continued = false;
    for (int h = 0, nold = store->old_contact_count(a); h < nold && !continued; h++)
      if (store->old_contact_partner(a, h) == tag[b]) {
        const double *old = store->old_contact_xi(a, h);
        for (int c = 0; c < 3; c++) hist[c] = old[c];
        continued = true;
      }

    const double Ra = radius[a], Rb = radius[b];
    const double ma = rmass[a], mb = rmass[b];
    ContactBody ba{v[a], omega[a], Ra, 0.4 * ma * Ra * Ra};
    ContactBody bb{v[b], omega[b], Rb, 0.4 * mb * Rb * Rb};
    ContactResult res;
    const ContactLaw &l = coef.law[type[a] * ntp + type[b]];
    double delta = ContactLaw::overlap(r, Ra, Rb);
    const double Rstar = Ra * Rb / radsum;
    // a new contact whose pair's bond broke this step (breaks are few: a short search)
    const bool broke = !continued && !loads.broke_now.empty() &&
        std::find(loads.broke_now.begin(), loads.broke_now.end(), std::make_pair(a, tag[b])) != loads.broke_now.end();
    if (opt.handover == HANDOVER_CONTINUOUS) {
      // a pair whose bond broke: its contact starts from the overlap at failure.  The broken
      // bond's Lprev is the contact's reference length: the length at failure, growing as the
      // pair opens (up to Ra + Rb, plain Hertz); the contact acts beyond it
      const BondSlots bs = bonds_of(a);
      const int k = bs.find(tag[b]);
      if (k >= 0 && bs.state(k) != INTACT) {
        // a contact that did not touch last step starts at plain Hertz unless its bond broke now
        const double lref = continued || broke ? MIN(MAX(bs.value(k, opt.law->lprev), r), radsum) : radsum;
        store->set_value(bs.record(k), opt.law->lprev, lref);
        delta = lref - r;
        if (delta <= CONTINUOUS_ROUNDOFF * radsum) {    // at or off its reference: no force until pressed beyond
          hist[0] = hist[1] = hist[2] = 0.0;
          continue;
        }
      }
    }
    l.force(n, delta, Rstar, ma * mb / (ma + mb), ba, bb, dt, increment, hist, res);
    for (int c = 0; c < 3; c++) {
      loads.f[3 * a + c] += res.fa[c];
      loads.f[3 * b + c] -= res.fa[c];
      loads.t[3 * a + c] += res.ta[c];
      loads.t[3 * b + c] += res.tb[c];
    }
    if (loads.ledger) {
      loads.ledger->add_contact(a, b, res, n);
      // a contact that takes over from a bond broken this step starts at its overlap: its
      // elastic energy appears, with half the work of its elastic force over the step (as
      // for a failing bond)
      if (broke) {
        const double fel = l.normal_force(Rstar, delta);
        double dv[3] = {v[a][0] - v[b][0], v[a][1] - v[b][1], v[a][2] - v[b][2]};
        loads.ledger->add_event(FixTBBMEnergy::HANDOVER, l.normal_energy(Rstar, delta) - 0.5 * dt * fel * dot3(n, dv));
      }
    }
    roll.sum[a] += res.roll;
    roll.sum[b] += res.roll;
    if (evflag)
      ev_tally_xyz(a, b, nlocal, 1, res.energy, 0.0, res.fa[0], res.fa[1], res.fa[2], -d[0], -d[1], -d[2]);
  }
  if (opt.rolling) apply_rolling();
}

/* ----------------------------------------------------------------------
   rolling resistance (eq 8): every contact's rolling torque on a particle is
   along the particle's own spin, so they add to -sum(mu_r F_el) R w_hat; the
   sums of ghost partners go to their owners, then each particle's total is
   capped at I |w| / dt (several contacts, each capped alone, could reverse
   the spin)
------------------------------------------------------------------------- */

void PairTBBM::apply_rolling()
{
  double *saved = commbuf.vec;
  commbuf.vec = roll.sum.data();
  commbuf.width = 1;
  comm->reverse_comm(this);
  commbuf.vec = saved;
  commbuf.width = 6;
  double **omega = atom->omega;
  double *radius = atom->radius, *rmass = atom->rmass;
  for (int i = 0; i < atom->nlocal; i++) {
    const double R = radius[i];
    double t[3] = {0.0, 0.0, 0.0};
    const double spent = rolling_torque(roll.sum[i], R, 0.4 * rmass[i] * R * R, omega[i], update->dt, 0.0, t);
    if (spent == 0.0) continue;    // no contact, or no spin: most atoms
    roll.budget.spend(i, spent);
    for (int c = 0; c < 3; c++) loads.t[3 * i + c] += t[c];
    if (loads.ledger) loads.ledger->add_rolling(i, t);
  }
}

/* ----------------------------------------------------------------------
   restart: settings and coefficients (per-atom state is in fix tbbm/store)
------------------------------------------------------------------------- */

void PairTBBM::write_restart(FILE *fp)
{
  fwrite(&RESTART_MAGIC, sizeof(int), 1, fp);
  int iset[7] = {opt.timoshenko, opt.beam.bending, opt.beam.twisting, opt.rolling, opt.contacts, opt.clamp, opt.handover};
  fwrite(iset, sizeof(int), 7, fp);
  fwrite(&opt.dt_check, sizeof(int), 1, fp);
  fwrite(&opt.guard_every, sizeof(int), 1, fp);
  fwrite(&opt.shear_factor, sizeof(double), 1, fp);
  fwrite(&opt.law->id, sizeof(int), 1, fp);
  const int n = atom->ntypes;
  for (int i = 1; i <= n; i++) {
    const int set = coef.material[i].set;
    fwrite(&set, sizeof(int), 1, fp);
    fwrite(&coef.material[i].E, sizeof(double), 1, fp);
    fwrite(&coef.material[i].nu, sizeof(double), 1, fp);
  }
  // per type pair: the given bits and the NCOEFF values in tbbm::Coeff order
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) {
      const PairCoeffs &pc = coef.pairs[i * (n + 1) + j];
      const int given = (int) pc.given;
      fwrite(&given, sizeof(int), 1, fp);
      fwrite(pc.v, sizeof(double), NCOEFF, fp);
    }
}

void PairTBBM::read_restart(FILE *fp)
{
  if (!allocated) allocate();
  const int me = comm->me;
  int iset[7] = {0, 0, 0, 0, 0, 0, HANDOVER_PAPER}, magic = 0, law_id = LAW_BEAM;
  if (me == 0) utils::sfread(FLERR, &magic, sizeof(int), 1, fp, nullptr, error);
  MPI_Bcast(&magic, 1, MPI_INT, 0, world);
  if (magic == RESTART_MAGIC_SLOTS)
    error->all(FLERR, "pair_style tbbm: this restart file was written by tbbm 0.2, whose bond state sat in fixed "
                      "per-atom slots (fix property/atom); this version stores it in fix tbbm/store and cannot read "
                      "it. Carry the state over with write_tbbm_bonds (in the old version) and read_tbbm_bonds "
                      "(in this one), whose file format is unchanged, or rerun the input that wrote the restart");
  const int nset = magic == RESTART_MAGIC_BEFORE_0_4 ? 6 : 7;
  if (magic != RESTART_MAGIC && magic != RESTART_MAGIC_BEFORE_LAW && magic != RESTART_MAGIC_BEFORE_0_4)
    error->all(FLERR, "pair_style tbbm: this restart file was written by tbbm 0.1, before the energy-consistent "
                      "bond law; its per-bond state (end moments) cannot be read as end rotations. Regenerate "
                      "it by rerunning the input that wrote it with this version (or start from the data file "
                      "and create_tbbm_bonds)");
  if (me == 0) {
    utils::sfread(FLERR, iset, sizeof(int), nset, fp, nullptr, error);
    utils::sfread(FLERR, &opt.dt_check, sizeof(int), 1, fp, nullptr, error);
    opt.guard_every = 0;    // files from before guard_every: the guard checked at neighbor builds only
    if (magic != RESTART_MAGIC_BEFORE_0_4) utils::sfread(FLERR, &opt.guard_every, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &opt.shear_factor, sizeof(double), 1, fp, nullptr, error);
    if (magic == RESTART_MAGIC) utils::sfread(FLERR, &law_id, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&law_id, 1, MPI_INT, 0, world);
  opt.law = &tbbm::bond_law(law_id);
  MPI_Bcast(iset, 7, MPI_INT, 0, world);
  MPI_Bcast(&opt.dt_check, 1, MPI_INT, 0, world);
  MPI_Bcast(&opt.guard_every, 1, MPI_INT, 0, world);
  MPI_Bcast(&opt.shear_factor, 1, MPI_DOUBLE, 0, world);
  opt.timoshenko = iset[0];
  opt.beam.bending = iset[1];
  opt.beam.twisting = iset[2];
  opt.rolling = iset[3];
  opt.contacts = iset[4];
  opt.clamp = iset[5];
  opt.handover = iset[6];
  const int n = atom->ntypes;
  for (int i = 1; i <= n; i++) {
    int set = 0;
    double mat[2] = {0.0, 0.0};
    if (me == 0) {
      utils::sfread(FLERR, &set, sizeof(int), 1, fp, nullptr, error);
      utils::sfread(FLERR, mat, sizeof(double), 2, fp, nullptr, error);
    }
    MPI_Bcast(&set, 1, MPI_INT, 0, world);
    MPI_Bcast(mat, 2, MPI_DOUBLE, 0, world);
    coef.material[i] = Material{mat[0], mat[1], set != 0};
  }
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) {
      PairCoeffs &pc = coef.pairs[i * (n + 1) + j];
      int given = 0;
      if (me == 0) {
        utils::sfread(FLERR, &given, sizeof(int), 1, fp, nullptr, error);
        utils::sfread(FLERR, pc.v, sizeof(double), NCOEFF, fp, nullptr, error);
      }
      MPI_Bcast(&given, 1, MPI_INT, 0, world);
      MPI_Bcast(pc.v, NCOEFF, MPI_DOUBLE, 0, world);
      pc.given = (unsigned) given;
    }
}

/* ---------------------------------------------------------------------- */

double PairTBBM::memory_usage()
{
  double bytes = Pair::memory_usage() + breaks.log.bytes();
  bytes += (double) (partners.i.capacity() + partners.j.capacity() + cand.a.capacity() + cand.b.capacity() +
                     cand.touching.capacity() + cand.touch_count.capacity()) * sizeof(int);
  bytes += (double) roll.sum.capacity() * sizeof(double) + roll.budget.bytes();
  return bytes;
}

/* ----------------------------------------------------------------------
   communication of comm_vec, comm_width values per atom: the Lanczos vector
   (6) and the contacts' rolling sums (1, compute_contacts)
------------------------------------------------------------------------- */

int PairTBBM::pack_forward_comm(int n, int *list_, double *buf, int, int *)
{
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int c = 0; c < commbuf.width; c++) buf[m++] = commbuf.vec[commbuf.width * (size_t) list_[k] + c];
  return m;
}

void PairTBBM::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 0; c < commbuf.width; c++) commbuf.vec[commbuf.width * (size_t) i + c] = buf[m++];
}

int PairTBBM::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 0; c < commbuf.width; c++) buf[m++] = commbuf.vec[commbuf.width * (size_t) i + c];
  return m;
}

void PairTBBM::unpack_reverse_comm(int n, int *list_, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int c = 0; c < commbuf.width; c++) commbuf.vec[commbuf.width * (size_t) list_[k] + c] += buf[m++];
}

/* ----------------------------------------------------------------------
   the limits of the last check, for library callers (0 before the first run
   and where a limit does not apply)
------------------------------------------------------------------------- */

void *PairTBBM::extract(const char *str, int &dim)
{
  dim = 0;
  const TimestepLimits &dtlim = stability.limits();
  if (strcmp(str, "dt_rayleigh") == 0) return (void *) &dtlim.rayleigh;
  if (strcmp(str, "dt_bond") == 0) return (void *) &dtlim.bond;
  if (strcmp(str, "dt_critical") == 0) return (void *) &dtlim.critical;
  if (strcmp(str, "dt_stable") == 0) return (void *) &dtlim.stable;
  if (strcmp(str, "omega_max") == 0) return (void *) &dtlim.omega_max;
  if (strcmp(str, "break_log") == 0) {    // breaks kept for readers
    breaks.kept = (double) breaks.log.kept();
    return (void *) &breaks.kept;
  }
  return nullptr;
}
