// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: the time-step check of pair_style tbbm and its stability guard
   (tbbm_stability.h).

   omega_max^2 is the largest eigenvalue of A = M^-1/2 K M^-1/2, K the tangent
   stiffness of the intact bonds (12 x 12 Timoshenko element, docs/model.md
   section 3) and of the Hertz-Mindlin contacts at their current overlap
   (docs/model.md section 6), those with the walls of fix tbbm/wall included, M the lumped
   masses (m for translations, 0.4 m R^2 for rotations).  velocity Verlet
   (nve/sphere) is stable for dt < 2 / omega_max.

   Before Lanczos, one pass over the elements gives an upper bound of
   omega_max^2 (bond_element_top, contact_element_top); the guard runs
   Lanczos only where that bound leaves its decision or its record open.

   A is never stored: Lanczos (no reorthogonalisation; only the largest
   eigenvalue is wanted) applies it element by element, like a force call,
   with a forward comm of the vector to the ghosts and a reverse comm of the
   ghosts' sums.  The start vector depends on the atom IDs only.  It stops
   when the residual of the top Ritz pair is below TOL of its value and
   reports theta + residual (an eigenvalue lies within the residual of theta).
------------------------------------------------------------------------- */

#include "tbbm_stability.h"

#include "pair_tbbm.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_tbbm_wall.h"
#include "modify.h"
#include "neighbor.h"
#include "timer.h"
#include "update.h"

#include "tbbm_timestep.h"

#include <cmath>
#include <cstring>
#include <limits>

using namespace LAMMPS_NS;
using namespace tbbm;

namespace {
constexpr int MAXIT = 300;       // Lanczos iterations at most
constexpr double TOL = 1e-6;     // relative residual of omega_max^2 at which it stops
constexpr double GUARD_SHARE = 0.8;    // the guard warns once the timestep passes this share of the limit
constexpr double GUARD_WATCH = 0.4;    // where the bound cannot show dt below this share: Lanczos at each check
constexpr int GUARD_RECORD = 10;       // elsewhere Lanczos at every 10th check at most, for the run's record

// One intact bond of the estimate: keeper, partner (local or ghost), store record.  12 bytes: a
// setup's peak memory holds this list, so the axis and stiffness are read again where Lanczos needs them.
struct BondElem {
  int i, j, r;
};
}    // namespace

/* ----------------------------------------------------------------------
   largest eigenvalue of M^-1/2 K M^-1/2 (0 if there are no bonds and no
   contacts); iterations: Lanczos steps taken.  First the cheap upper bound
   of it (the largest sum over an atom's elements of their own top
   eigenvalues) goes to wanted(); where that says no, Lanczos is left out
   and -1 returned.
------------------------------------------------------------------------- */

double TBBMStability::estimate_omega2(int &iterations, const std::function<bool(double)> &wanted)
{
  iterations = 0;
  double bound = 0.0;
  double **x = atom->x;
  double *radius = atom->radius, *rmass = atom->rmass;
  tagint *tag = atom->tag;
  int *type = atom->type;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  // per atom (local and ghost) 1/m and 1/I, I = 0.4 m R^2
  std::vector<double> inv_m((size_t) nall), inv_i((size_t) nall);
  for (int i = 0; i < nall; i++) {
    inv_m[i] = 1.0 / rmass[i];
    inv_i[i] = 2.5 * inv_m[i] / (radius[i] * radius[i]);
  }
  // the bound: each element's top eigenvalue added to its atoms (ghosts' sums to their owners)
  std::vector<double> sums((size_t) nall, 0.0);

  // the elements: intact bonds of local keepers, as compute_bonds takes them
  const BondLaw &law = *pair.opt.law;
  const double *l0 = pair.store->column(law.l0);
  auto stiffness = [&](int r) {
    return law_stiffness_by(law, [&](int v) { return pair.store->value(r, v); }, pair.opt.beam);
  };
  std::vector<BondElem> bonds;
  bonds.reserve(pair.store->intact_end());
  for (int i = 0; i < nlocal; i++) {
    const BondSlots b = pair.bonds_of(i);
    for (int k = 0, n = b.count(); k < n; k++) {
      if (b.state(k) != INTACT) continue;
      int j = pair.find_atom(b.partner(k));
      if (j < 0) continue;    // compute_bonds reports the missing partner
      if (periodic) j = domain->closest_image(i, j);
      const double d[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
      if (!(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 0.0) || !(b.value(k, pair.opt.law->l0) > 0.0))
        continue;    // degenerate: compute_bonds breaks it
      const int r = b.record(k);
      const BeamStiffness kb = stiffness(r);
      const double top =
          bond_element_top(kb.ka, kb.kt, kb.k4, kb.k2, l0[r], inv_m[i], inv_i[i], inv_m[j], inv_i[j]);
      sums[i] += top;
      sums[j] += top;
      bonds.push_back(BondElem{i, j, r});
    }
  }

  // unbonded overlapping pairs, as compute_contacts takes them (keeper = lower tag, local):
  // at a setup from the candidates rebuilt here, in a run from the candidates compute_contacts
  // found touching at this step
  std::vector<ContactElement> conts;
  auto add_contact = [&](int m) {
    const int a = pair.cand.a[m], b = pair.cand.b[m];
    const double d[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
    const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    const double Ra = radius[a], Rb = radius[b];
    if (!ContactLaw::touching(rsq, Ra, Rb)) return;
    const double r = std::sqrt(rsq);
    if (!(r > 0.0)) return;
    const ContactLaw &l = pair.coef.law[type[a] * (atom->ntypes + 1) + type[b]];
    const double Rstar = Ra * Rb / (Ra + Rb), delta = ContactLaw::overlap(r, Ra, Rb);
    conts.push_back(ContactElement{a, b, {d[0] / r, d[1] / r, d[2] / r}, Ra, Rb, l.normal_stiffness(Rstar, delta),
                                   l.tangential_stiffness(Rstar, delta)});
  };
  if (pair.opt.contacts && update->setupflag) {
    pair.build_candidates();
    for (int m = 0; m < (int) pair.cand.a.size(); m++) add_contact(m);
  } else if (pair.opt.contacts) {
    for (const int m : pair.cand.touching) add_contact(m);
  }
  // the walls' contacts (fix tbbm/wall acts with contacts no too): the wall is side b, fixed
  for (FixTBBMWall *wall : guard.walls) wall->stiffness_elements(conts);
  for (const ContactElement &e : conts) {
    const bool pair = e.j >= 0;
    const double sm = inv_m[e.i] + (pair ? inv_m[e.j] : 0.0);
    const double sr = e.Ra * e.Ra * inv_i[e.i] + (pair ? e.Rb * e.Rb * inv_i[e.j] : 0.0);
    const double top = contact_element_top(e.Sn, e.St, sm, sr);
    sums[e.i] += top;
    if (pair) sums[e.j] += top;
  }

  double nelem_local = (double) (bonds.size() + conts.size()), nelem;
  MPI_Allreduce(&nelem_local, &nelem, 1, MPI_DOUBLE, MPI_SUM, world);
  if (nelem == 0.0) {
    wanted(0.0);
    return 0.0;
  }
  pair.commbuf.vec = sums.data();
  pair.commbuf.width = 1;
  comm->reverse_comm(&pair);
  pair.commbuf.width = 6;
  pair.commbuf.vec = nullptr;
  double local_max = 0.0;
  for (int i = 0; i < nlocal; i++) local_max = std::fmax(local_max, sums[i]);
  MPI_Allreduce(&local_max, &bound, 1, MPI_DOUBLE, MPI_MAX, world);
  if (!wanted(bound)) return -1.0;

  // M^-1/2 of the local atoms: translation and rotation
  std::vector<double> hinv(2 * (size_t) nlocal);
  for (int i = 0; i < nlocal; i++) {
    const double m = rmass[i], I = 0.4 * m * radius[i] * radius[i];
    hinv[2 * i] = 1.0 / std::sqrt(m);
    hinv[2 * i + 1] = 1.0 / std::sqrt(I);
  }

  const size_t nl6 = 6 * (size_t) nlocal;
  // v: the Lanczos vector; vold: the one before it, overwritten by the next one (w) as it is made
  std::vector<double> v(nl6), vold(nl6, 0.0), z(6 * (size_t) nall), y(6 * (size_t) nall);
  auto dot = [&](const std::vector<double> &p, const std::vector<double> &q) {
    double local = 0.0, all;
    for (size_t k = 0; k < nl6; k++) local += p[k] * q[k];
    MPI_Allreduce(&local, &all, 1, MPI_DOUBLE, MPI_SUM, world);
    return all;
  };
  // bonds with an axial stiffness only (their k_t, k_4 and k_2 are zero): the short product
  const bool axial_only = pair.opt.law->id == LAW_TRUSS || (!pair.opt.beam.bending && !pair.opt.beam.twisting);
  const double still[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};    // a wall's motion and rotation
  double wall_load[6];                                         // what a wall takes (unused)
  // vold <- A v - beta vold
  auto apply = [&](double beta) {
    for (size_t k = 0; k < nl6; k++) z[k] = hinv[k / 3] * v[k];
    pair.commbuf.vec = z.data();
    comm->forward_comm(&pair);
    std::fill(y.begin(), y.end(), 0.0);
    for (const BondElem &e : bonds) {
      const double *za = &z[6 * (size_t) e.i], *zb = &z[6 * (size_t) e.j];
      double u[3] = {x[e.j][0] - x[e.i][0], x[e.j][1] - x[e.i][1], x[e.j][2] - x[e.i][2]};
      scale3(1.0 / norm3(u), u, u);
      if (axial_only) {
        axial_stiffness_apply(u, pair.store->value(e.r, law.ka), za, zb, &y[6 * (size_t) e.i],
                              &y[6 * (size_t) e.j]);
      } else {
        const BeamStiffness kb = stiffness(e.r);
        bond_stiffness_apply(u, kb.ka, kb.kt, kb.k4, kb.k2, l0[e.r], za, za + 3, zb, zb + 3, &y[6 * (size_t) e.i],
                             &y[6 * (size_t) e.j]);
      }
    }
    for (const ContactElement &e : conts) {
      const double *za = &z[6 * (size_t) e.i], *zb = e.j >= 0 ? &z[6 * (size_t) e.j] : still;
      double *yb = e.j >= 0 ? &y[6 * (size_t) e.j] : wall_load;
      contact_stiffness_apply(e.n, e.Ra, e.Rb, e.Sn, e.St, za, za + 3, zb, zb + 3, &y[6 * (size_t) e.i], yb);
    }
    pair.commbuf.vec = y.data();
    comm->reverse_comm(&pair);
    pair.commbuf.vec = nullptr;
    for (size_t k = 0; k < nl6; k++) vold[k] = hinv[k / 3] * y[k] - beta * vold[k];
  };

  for (int i = 0; i < nlocal; i++)
    for (int c = 0; c < 6; c++) v[6 * i + c] = hash_uniform((std::uint64_t) tag[i], (std::uint64_t) c);
  const double vnorm = std::sqrt(dot(v, v));
  for (double &e : v) e /= vnorm;

  std::vector<double> alpha, beta;
  double beta_prev = 0.0, estimate = 0.0;
  for (int it = 0; it < MAXIT; it++) {
    apply(beta_prev);
    std::vector<double> &w = vold;
    const double a = dot(w, v);
    for (size_t k = 0; k < nl6; k++) w[k] -= a * v[k];
    const double b = std::sqrt(dot(w, w));
    alpha.push_back(a);
    iterations = it + 1;
    const TridiagTop top = tridiag_top(alpha, beta, iterations);
    const double residual = b * std::fabs(top.last);
    estimate = top.theta + residual;
    // converged, or the Krylov space is invariant (small systems: exact)
    if (residual <= TOL * top.theta || b <= 1e-13 * top.theta) break;
    beta.push_back(b);
    v.swap(vold);    // vold: this v; v: the next, w / b
    for (size_t k = 0; k < nl6; k++) v[k] /= b;
    beta_prev = b;
  }
  return estimate;
}

/* ---------------------------------------------------------------------- */

void TBBMStability::check_at_setup()
{
  double *radius = atom->radius, *rmass = atom->rmass;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  // eqs 18-21: Rayleigh step of the smallest particle; 2 sqrt(m_min / K_b,max) with m_min the
  // lightest bonded particle and K_b,max the largest k_a of the intact bonds
  const double none = std::numeric_limits<double>::infinity();
  double local_min[2] = {none, none}, local_kmax = 0.0;    // Rayleigh, m_min; K_b,max
  for (int i = 0; i < nlocal; i++) {
    const double R = radius[i];
    if (!(R > 0.0) || !(rmass[i] > 0.0))
      error->one(FLERR, "pair_style tbbm: atom {} has radius {} and mass {}; both must be > 0", atom->tag[i], R,
                 rmass[i]);
    if (!pair.opt.contacts) continue;    // the Rayleigh step governs contacts only
    const double rho = rmass[i] / (4.0 / 3.0 * PI * R * R * R);
    const double E = pair.coef.material[type[i]].E, nu = pair.coef.material[type[i]].nu;
    local_min[0] = MIN(local_min[0], rayleigh_step(R, rho, E / (2.0 * (1.0 + nu)), nu));
  }
  for (int i = 0; i < nlocal; i++) {
    const BondSlots b = pair.bonds_of(i);
    for (int k = 0, n = b.count(); k < n; k++) {
      if (b.state(k) != INTACT) continue;
      const int j = pair.find_atom(b.partner(k));
      const double mj = j >= 0 ? rmass[j] : rmass[i];
      local_min[1] = MIN(local_min[1], MIN(rmass[i], mj));
      local_kmax = MAX(local_kmax, b.value(k, pair.opt.law->ka));
    }
  }
  double all_min[2], kmax;
  MPI_Allreduce(local_min, all_min, 2, MPI_DOUBLE, MPI_MIN, world);
  MPI_Allreduce(&local_kmax, &kmax, 1, MPI_DOUBLE, MPI_MAX, world);
  const double rayleigh = all_min[0] < none ? all_min[0] : 0.0;
  const double bond = kmax > 0.0 ? spring_step(all_min[1], kmax) : 0.0;
  double crit = rayleigh > 0.0 ? rayleigh : bond;
  if (bond > 0.0) crit = MIN(crit, bond);

  // the real limit of velocity Verlet: 2 / omega_max of the bonds and contacts
  int iterations = 0;
  double bound = 0.0;
  const double omega2 = estimate_omega2(iterations, [&bound](double b) {
    bound = b;
    return true;
  });
  const double omega = std::sqrt(omega2);
  const double stable = omega > 0.0 ? 2.0 / omega : 0.0;

  dtlim.rayleigh = rayleigh;
  dtlim.bond = bond;
  dtlim.critical = crit;
  dtlim.stable = stable;
  dtlim.omega_max = omega;
  dtlim.m_min = kmax > 0.0 ? all_min[1] : 0.0;
  dtlim.kb_max = kmax;
  dtlim.iterations = iterations;
  dtlim.valid = true;

  // the stability guard's record of this run starts here; it re-estimates from the next
  // neighbor build on (contacts that form later may well be stiffer than those of now)
  guard.built_at = neighbor->lastcall;
  guard.checked_at = update->ntimestep;
  guard.limit = stable;
  guard.omega = omega;
  guard.open = false;
  if (pair.opt.dt_check) {
    open_run();
    guard.at_setup = true;
    guard.estimates = iterations > 0;
    guard.floor = bound > 0.0 ? 2.0 / std::sqrt(bound) : 0.0;
  }

  const double dt = update->dt;
  if (crit == 0.0 && stable == 0.0) {
    if (comm->me == 0)
      utils::logmesg(lmp, "pair tbbm time step check: no contacts and no bonds, nothing to check\n");
    return;
  }
  if (comm->me == 0) {
    auto show = [](double v) { return v > 0.0 ? fmt::format("{:#.7g} s", v) : std::string("none"); };
    auto pct = [dt](double v) { return v > 0.0 ? fmt::format("{:.3g}%", 100.0 * dt / v) : std::string("none"); };
    std::string bondinfo;
    if (bond > 0.0) bondinfo = fmt::format(" (m_min {:#.7g} kg, K_b,max {:#.7g} N/m)", all_min[1], kmax);
    utils::logmesg(lmp,
                   "pair tbbm time step check: Rayleigh {}, bond {}{}; critical {} (eqs 18-21); "
                   "stability limit {} (2/omega_max of the bonds and contacts, {} Lanczos steps); "
                   "timestep {:.7g} s = {} of critical, {} of the stability limit\n",
                   show(rayleigh), show(bond), bondinfo, show(crit), show(stable), iterations, dt, pct(crit),
                   pct(stable));
  }
  if (pair.opt.dt_check == 0) return;
  record(stable, omega, true);    // its first entry, and the warning above GUARD_SHARE of the limit
  if (crit > 0.0 && dt > crit) {
    if (pair.opt.dt_check == 2)    // dt_check stability: eqs 18-21 only warn
      error->all(FLERR,
                 "pair_style tbbm: timestep {:.7g} s exceeds the critical step {:#.7g} s (use a timestep <= "
                 "{:#.7g} s, 10% of critical, or pair_style tbbm dt_check warn)",
                 dt, crit, 0.1 * crit);
    error->warning(FLERR, "pair_style tbbm: timestep {:.7g} s exceeds the critical step {:#.7g} s", dt, crit);
  } else if (crit > 0.0 && dt > 0.1 * crit) {
    error->warning(FLERR, "pair_style tbbm: timestep {:.7g} s is above 10% of the critical step {:#.7g} s", dt,
                   crit);
  }
  if (stable > 0.0 && dt > stable) {
    if (pair.opt.dt_check >= 2)
      error->all(FLERR,
                 "pair_style tbbm: timestep {:.7g} s is above the stability limit {:#.7g} s of the bonded system "
                 "(2/omega_max, omega_max = {:#.7g} rad/s from the stiffness of the bonds and contacts): the run "
                 "would diverge; use a timestep below {:#.7g} s, or pair_style tbbm dt_check warn",
                 dt, stable, omega, stable);
    error->warning(FLERR,
                   "pair_style tbbm: timestep {:.7g} s is above the stability limit {:#.7g} s of the bonded system "
                   "(2/omega_max): the run will diverge",
                   dt, stable);
  }
}

/* ----------------------------------------------------------------------
   the stability guard.  A run's record starts at its setup (check_at_setup)
   or, with run N pre no, at its first force call, from the latest estimate.
------------------------------------------------------------------------- */

void TBBMStability::find_walls()
{
  guard.walls.clear();
  for (Fix *fix : modify->get_fix_by_style("^tbbm/wall$")) guard.walls.push_back(static_cast<FixTBBMWall *>(fix));
}

// a run continued with pre no has had no setup check, so its record starts from the latest
// estimate; then a check at each neighbor build (and every guard_every steps)
void TBBMStability::at_force_call(bigint step)
{
  if (!guard.open) {
    open_run();
    record(guard.limit, guard.omega, false);
  }
  if (!update->setupflag && (neighbor->lastcall != guard.built_at ||
                             (pair.opt.guard_every > 0 && step - guard.checked_at >= pair.opt.guard_every)))
    check();
}

void TBBMStability::open_run()
{
  guard.open = true;
  guard.least_step = -1;
  guard.warned_share = guard.warned_over = false;
  guard.at_setup = false;
  guard.checks = guard.builds = guard.estimates = guard.since = 0;
  guard.seconds = guard.floor = 0.0;
}

// a check in a run, at a neighbor build (the contact candidates were rebuilt with the neighbor
// lists in compute_contacts) or after guard_every steps: the bonds and contacts of now.  The
// element bound, a lower bound of the limit, at every check; Lanczos where the bound leaves a
// decision open (the warning share, then the limit itself), where it cannot show dt below
// GUARD_WATCH of the limit and a new smallest margin is possible, and else, if a new smallest
// margin is possible, at every GUARD_RECORD-th check.
void TBBMStability::check()
{
  if (neighbor->lastcall != guard.built_at) guard.builds++;
  guard.built_at = neighbor->lastcall;
  guard.checked_at = update->ntimestep;
  guard.checks++;
  guard.since++;
  const double start = MPI_Wtime(), dt = update->dt;
  auto wanted = [&](double bound) {
    if (!(bound > 0.0)) return false;    // nothing to bound
    const double floor = 2.0 / std::sqrt(bound);
    guard.floor = guard.floor > 0.0 ? std::fmin(guard.floor, floor) : floor;
    const bool decides = !guard.warned_over && floor * (guard.warned_share ? 1.0 : GUARD_SHARE) < dt;
    const bool lower = guard.least_step < 0 || floor < guard.least_limit;
    return decides || (lower && (floor * GUARD_WATCH < dt || guard.since >= GUARD_RECORD));
  };
  int iterations = 0;
  const double omega2 = estimate_omega2(iterations, wanted);
  guard.seconds += MPI_Wtime() - start;
  if (omega2 < 0.0) return;    // the bound settled it
  if (omega2 > 0.0) {
    guard.since = 0;
    guard.estimates++;
  }
  const double omega = std::sqrt(omega2);
  record(omega > 0.0 ? 2.0 / omega : 0.0, omega, false);
}

// the latest limit (0 = nothing to bound): the run's smallest margin, the warning at
// GUARD_SHARE of it, and above it the error (dt_check error) or one warning (warn).  At a
// setup, check_at_setup has already said whether dt is above the limit.
void TBBMStability::record(double limit, double omega, bool at_setup)
{
  guard.limit = limit;
  guard.omega = omega;
  if (!(limit > 0.0)) return;
  const double dt = update->dt, margin = limit / dt;
  const bigint step = update->ntimestep;
  if (guard.least_step < 0 || margin < guard.least) {
    guard.least = margin;
    guard.least_limit = limit;
    guard.least_step = step;
    guard.least_time = update->atime + (step - update->atimestep) * dt;
  }
  if (dt > limit) {
    if (at_setup) {
      guard.warned_over = true;
      return;
    }
    if (pair.opt.dt_check >= 2)
      error->all(FLERR,
                 "pair_style tbbm: stability guard at step {}: timestep {:.7g} s is above the stability limit "
                 "{:#.7g} s of the bonds and contacts now (2/omega_max, omega_max = {:#.7g} rad/s, walls included; "
                 "contacts stiffen as they compress, and the run starts to diverge). Reduce the timestep below "
                 "{:#.7g} s, or use pair_style tbbm dt_check warn to go on",
                 step, dt, limit, omega, limit);
    if (!guard.warned_over && comm->me == 0)
      error->warning(FLERR,
                     "pair_style tbbm: stability guard at step {}: timestep {:.7g} s is above the stability limit "
                     "{:#.7g} s of the bonds and contacts now (2/omega_max, omega_max = {:#.7g} rad/s): the run "
                     "will diverge (dt_check warn: going on; once per run)",
                     step, dt, limit, omega);
    guard.warned_over = true;
  } else if (dt > GUARD_SHARE * limit && !guard.warned_share) {
    if (comm->me == 0)
      error->warning(FLERR,
                     "pair_style tbbm: stability guard at step {}: timestep {:.7g} s is above {:.0f}% of the "
                     "stability limit {:#.7g} s of the bonds and contacts now (2/omega_max, omega_max = {:#.7g} "
                     "rad/s); if contacts stiffen further the run will diverge: reduce the timestep (once per "
                     "run)",
                     step, dt, 100.0 * GUARD_SHARE, limit, omega);
    guard.warned_share = true;
  }
}

// end of a run: the smallest margin seen, the bound's floor, and what the guard cost
void TBBMStability::report_run()
{
  if (!guard.open) return;
  guard.open = false;
  if (update->nsteps == 0) return;    // run 0: nothing ran
  double secs[2] = {guard.seconds, timer->get_wall(Timer::TOTAL)}, all[2];
  MPI_Allreduce(secs, all, 2, MPI_DOUBLE, MPI_MAX, world);
  if (comm->me != 0) return;
  const double dt = update->dt;
  std::string text = "pair tbbm stability guard: ";
  if (guard.least_step < 0)
    text += "no bonds or contacts bounded the timestep in this run";
  else
    text += fmt::format("smallest margin {:.4g}x (limit {:#.7g} s, timestep {:.7g} s) at step {} (time {:.7g} s)",
                        guard.least, guard.least_limit, dt, guard.least_step, guard.least_time);
  std::string where = fmt::format("{} neighbor builds", guard.builds);
  if (pair.opt.guard_every > 0)
    where += fmt::format(" and {} more steps (guard_every {})", guard.checks - guard.builds, pair.opt.guard_every);
  text += fmt::format("; checked at {}{}: Lanczos at {}", guard.at_setup ? "the setup and " : "", where,
                      guard.estimates);
  if (guard.floor > 0.0) text += fmt::format(", the element bound at least {:.4g}x at all", guard.floor / dt);
  text += fmt::format("; {:.3g} s", all[0]);
  if (all[1] > 0.0) text += fmt::format(" ({:.2g}% of the loop)", 100.0 * all[0] / all[1]);
  utils::logmesg(lmp, text + "\n");
}

