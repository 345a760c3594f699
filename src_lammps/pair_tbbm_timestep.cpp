// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: pair_style tbbm, the stability part of the time-step check.

   omega_max^2 is the largest eigenvalue of A = M^-1/2 K M^-1/2, K the tangent
   stiffness of the intact bonds (12 x 12 Timoshenko element, tbbm-model.md
   section 3) and of the Hertz-Mindlin contacts at their current overlap
   (section 6), M the lumped masses (m for translations, 0.4 m R^2 for
   rotations).  velocity Verlet (nve/sphere) is stable for dt < 2 / omega_max.

   A is never stored: Lanczos (no reorthogonalisation; only the largest
   eigenvalue is wanted) applies it element by element, like a force call,
   with a forward comm of the vector to the ghosts and a reverse comm of the
   ghosts' sums.  The start vector depends on the atom IDs only.  It stops
   when the residual of the top Ritz pair is below TOL of its value and
   reports theta + residual (an eigenvalue lies within the residual of theta).
------------------------------------------------------------------------- */

#include "pair_tbbm.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"

#include "tbbm_timestep.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace tbbm;

namespace {
constexpr int MAXIT = 300;       // Lanczos iterations at most
constexpr double TOL = 1e-6;     // relative residual of omega_max^2 at which it stops

struct BondElem {    // the constants are read from the store, the axis from the positions
  int i, j, r;         // keeper, partner (local or ghost), store record
};
struct ContactElem {
  int i, j;
  double n[3], Ra, Rb, Sn, St;
};
}    // namespace

/* ----------------------------------------------------------------------
   largest eigenvalue of M^-1/2 K M^-1/2 (0 if there are no bonds and no
   contacts); iterations: Lanczos steps taken
------------------------------------------------------------------------- */

double PairTBBM::stability_omega2(int &iterations)
{
  iterations = 0;
  double **x = atom->x;
  double *radius = atom->radius, *rmass = atom->rmass;
  tagint *tag = atom->tag;
  int *type = atom->type;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  // the elements: intact bonds of local keepers, as compute_bonds takes them
  std::vector<BondElem> bonds;
  for (int i = 0; i < nlocal; i++) {
    const BondSlots b = bonds_of(i);
    for (int k = 0, n = b.count(); k < n; k++) {
      if (b.state(k) != INTACT) continue;
      int j = find_atom(b.partner(k));
      if (j < 0) continue;    // compute_bonds reports the missing partner
      if (periodic) j = domain->closest_image(i, j);
      double d[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
      const double L = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (!(L > 0.0) || !(b.value(k, slot::L0) > 0.0)) continue;    // degenerate: compute_bonds breaks it
      BondElem e{i, j, b.record(k)};
      bonds.push_back(e);
    }
  }

  // unbonded overlapping pairs, as compute_contacts takes them (keeper = lower tag, local)
  std::vector<ContactElem> conts;
  if (contacts) {
    const int ntp = atom->ntypes + 1;
    build_candidates();
    for (size_t m = 0; m < cand_a.size(); m++) {
      const int a = cand_a[m], b = cand_b[m];
      double d[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
      const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      const double radsum = radius[a] + radius[b];
      if (rsq >= radsum * radsum) continue;
      const double r = std::sqrt(rsq);
      if (!(r > 0.0)) continue;
      const ContactLaw &l = law[type[a] * ntp + type[b]];
      const double Ra = radius[a], Rb = radius[b];
      const double root = std::sqrt(Ra * Rb / radsum * (radsum - r));
      ContactElem e;
      e.i = a;
      e.j = b;
      for (int c = 0; c < 3; c++) e.n[c] = d[c] / r;
      e.Ra = Ra;
      e.Rb = Rb;
      e.Sn = 2.0 * l.Estar * root;
      e.St = 8.0 * l.Gstar * root;
      conts.push_back(e);
    }
  }

  double nelem_local = (double) (bonds.size() + conts.size()), nelem;
  MPI_Allreduce(&nelem_local, &nelem, 1, MPI_DOUBLE, MPI_SUM, world);
  if (nelem == 0.0) return 0.0;

  // M^-1/2 of the local atoms: translation and rotation
  std::vector<double> hinv(2 * (size_t) nlocal);
  for (int i = 0; i < nlocal; i++) {
    const double m = rmass[i], I = 0.4 * m * radius[i] * radius[i];
    hinv[2 * i] = 1.0 / std::sqrt(m);
    hinv[2 * i + 1] = 1.0 / std::sqrt(I);
  }

  const size_t nl6 = 6 * (size_t) nlocal;
  std::vector<double> v(nl6), vold(nl6, 0.0), w(nl6), z(6 * (size_t) nall), y(6 * (size_t) nall);
  auto dot = [&](const std::vector<double> &p, const std::vector<double> &q) {
    double local = 0.0, all;
    for (size_t k = 0; k < nl6; k++) local += p[k] * q[k];
    MPI_Allreduce(&local, &all, 1, MPI_DOUBLE, MPI_SUM, world);
    return all;
  };
  // w = A v
  auto apply = [&]() {
    for (size_t k = 0; k < nl6; k++) z[k] = hinv[k / 3] * v[k];
    comm_vec = z.data();
    comm->forward_comm(this);
    std::fill(y.begin(), y.end(), 0.0);
    for (const BondElem &e : bonds) {
      const double *za = &z[6 * (size_t) e.i], *zb = &z[6 * (size_t) e.j];
      double ex[3] = {x[e.j][0] - x[e.i][0], x[e.j][1] - x[e.i][1], x[e.j][2] - x[e.i][2]};
      const double L = std::sqrt(ex[0] * ex[0] + ex[1] * ex[1] + ex[2] * ex[2]);
      for (double &c : ex) c /= L;
      const double kt = beam_opt.twisting ? store->value(e.r, slot::KT) : 0.0;
      const double k4 = beam_opt.bending ? store->value(e.r, slot::K4) : 0.0;
      const double k2 = beam_opt.bending ? store->value(e.r, slot::K2) : 0.0;
      bond_stiffness_apply(ex, store->value(e.r, slot::KA), kt, k4, k2, store->value(e.r, slot::L0), za, za + 3, zb,
                           zb + 3, &y[6 * (size_t) e.i], &y[6 * (size_t) e.j]);
    }
    for (const ContactElem &e : conts) {
      const double *za = &z[6 * (size_t) e.i], *zb = &z[6 * (size_t) e.j];
      contact_stiffness_apply(e.n, e.Ra, e.Rb, e.Sn, e.St, za, za + 3, zb, zb + 3, &y[6 * (size_t) e.i],
                              &y[6 * (size_t) e.j]);
    }
    comm_vec = y.data();
    comm->reverse_comm(this);
    comm_vec = nullptr;
    for (size_t k = 0; k < nl6; k++) w[k] = hinv[k / 3] * y[k];
  };

  for (int i = 0; i < nlocal; i++)
    for (int c = 0; c < 6; c++) v[6 * i + c] = hash_uniform((std::uint64_t) tag[i], (std::uint64_t) c);
  const double vnorm = std::sqrt(dot(v, v));
  for (double &e : v) e /= vnorm;

  std::vector<double> alpha, beta;
  double beta_prev = 0.0, estimate = 0.0;
  for (int it = 0; it < MAXIT; it++) {
    apply();
    for (size_t k = 0; k < nl6; k++) w[k] -= beta_prev * vold[k];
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
    for (size_t k = 0; k < nl6; k++) {
      vold[k] = v[k];
      v[k] = w[k] / b;
    }
    beta_prev = b;
  }
  return estimate;
}

/* ----------------------------------------------------------------------
   communication of comm_vec, comm_width values per atom: the Lanczos vector
   (6) and the contacts' rolling sums (1, compute_contacts)
------------------------------------------------------------------------- */

int PairTBBM::pack_forward_comm(int n, int *list_, double *buf, int, int *)
{
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int c = 0; c < comm_width; c++) buf[m++] = comm_vec[comm_width * (size_t) list_[k] + c];
  return m;
}

void PairTBBM::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 0; c < comm_width; c++) comm_vec[comm_width * (size_t) i + c] = buf[m++];
}

int PairTBBM::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 0; c < comm_width; c++) buf[m++] = comm_vec[comm_width * (size_t) i + c];
  return m;
}

void PairTBBM::unpack_reverse_comm(int n, int *list_, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int c = 0; c < comm_width; c++) comm_vec[comm_width * (size_t) list_[k] + c] += buf[m++];
}

/* ----------------------------------------------------------------------
   the limits of the last check, for library callers (0 before the first run
   and where a limit does not apply)
------------------------------------------------------------------------- */

void *PairTBBM::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "dt_rayleigh") == 0) return (void *) &dtlim.rayleigh;
  if (strcmp(str, "dt_bond") == 0) return (void *) &dtlim.bond;
  if (strcmp(str, "dt_critical") == 0) return (void *) &dtlim.critical;
  if (strcmp(str, "dt_stable") == 0) return (void *) &dtlim.stable;
  if (strcmp(str, "omega_max") == 0) return (void *) &dtlim.omega_max;
  if (strcmp(str, "break_log") == 0) {    // breaks kept for readers
    break_log_size = (double) breaks.size();
    return (void *) &break_log_size;
  }
  return nullptr;
}
