// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: fix tbbm/wall

   fix ID group tbbm/wall plane px py pz nx ny nz keyword value ...
   keywords: E or G, nu, e, mu_s, mu_r (all required), velocity vx vy vz

   Particles live on the side the normal points to.  The wall's material
   mixes with each particle type's material from pair_style tbbm.
------------------------------------------------------------------------- */

#include "fix_tbbm_wall.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_tbbm_energy.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "pair_tbbm.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace tbbm;

/* ---------------------------------------------------------------------- */

FixTBBMWall::FixTBBMWall(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), history(nullptr), reduced(false), in_setup(false), overlap_checked(false), segment_dt(-1.0), segment_steps(0), last_step(-1)
{
  bool plane_ok = narg >= 10 && strcmp(arg[3], "plane") == 0;
  for (int m = 4; plane_ok && m < 10; m++) plane_ok = utils::is_double(arg[m]);
  if (!plane_ok) error->all(FLERR, "fix tbbm/wall: expected 'plane px py pz nx ny nz' followed by keywords");
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "fix tbbm/wall requires atom attributes radius, rmass, omega and torque (atom_style sphere)");
  for (int c = 0; c < 3; c++) {
    point[c] = point0[c] = utils::numeric(FLERR, arg[4 + c], false, lmp);
    normal[c] = utils::numeric(FLERR, arg[7 + c], false, lmp);
    vwall[c] = 0.0;
  }
  const double nlen = norm3(normal);
  if (!(nlen > 0.0)) error->all(FLERR, "fix tbbm/wall: the plane normal must be non-zero");
  scale3(1.0 / nlen, normal, normal);

  // the wall's material and contact coefficients: the keys and ranges of pair_coeff (tbbm_coeffs.h)
  bool hasE = false, hasG = false, hasnu = false;
  double G = 0.0;
  int iarg = 10;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "velocity") {
      if (iarg + 4 > narg) error->all(FLERR, "fix tbbm/wall: keyword velocity needs three values");
      for (int c = 0; c < 3; c++) vwall[c] = utils::numeric(FLERR, arg[iarg + 1 + c], false, lmp);
      iarg += 4;
      continue;
    }
    const CoeffKey *k = find_coeff(key);
    if (!(key == "E" || key == "G" || key == "nu" || (k && k->group == CONTACT)))
      error->all(FLERR, "fix tbbm/wall: unknown keyword {} (allowed: {}, velocity)", key, coeff_names(CONTACT));
    if (iarg + 2 > narg) error->all(FLERR, "fix tbbm/wall: keyword {} needs a value", key);
    const double v = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    const std::string bad = out_of_range(k ? k->range : key == "nu" ? Range::poisson : Range::positive, v);
    if (!bad.empty()) error->all(FLERR, "fix tbbm/wall: {} {}, got {}", key, bad, arg[iarg + 1]);
    if (key == "E") {
      wall_material.E = v;
      hasE = true;
    } else if (key == "G") {
      G = v;
      hasG = true;
    } else if (key == "nu") {
      wall_material.nu = v;
      hasnu = true;
    } else {
      wall_coeffs.set(*k, v);
    }
    iarg += 2;
  }
  if (hasE == hasG) error->all(FLERR, "fix tbbm/wall: give exactly one of E or G for the wall material");
  if (!hasnu || !wall_coeffs.complete(CONTACT))
    error->all(FLERR, "fix tbbm/wall: keywords nu, e, mu_s and mu_r are all required");
  if (hasG) wall_material.E = 2.0 * G * (1.0 + wall_material.nu);
  wall_material.set = true;

  vector_flag = 1;
  size_vector = 8;
  global_freq = 1;
  extvector = -1;    // forces and counts extensive, the wall point intensive
  extlist = new int[8]{1, 1, 1, 1, 1, 0, 0, 0};
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;    // atoms created later start without wall history

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) history[i][0] = history[i][1] = history[i][2] = 0.0;
  for (int m = 0; m < 5; m++) wall_local[m] = wall_all[m] = 0.0;
}

/* ---------------------------------------------------------------------- */

FixTBBMWall::~FixTBBMWall()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(history);
  delete[] extlist;
}

int FixTBBMWall::setmask() { return POST_FORCE; }

/* ---------------------------------------------------------------------- */

void FixTBBMWall::init()
{
  pair = PairTBBM::require(lmp, "fix tbbm/wall");
  ledger = dynamic_cast<FixTBBMEnergy *>(modify->get_fix_by_id(FixTBBMEnergy::ID));
  const int n = atom->ntypes;
  law.assign(n + 1, ContactLaw());
  for (int t = 1; t <= n; t++) {
    const Material &m = pair->type_material(t);
    if (!m.set) error->all(FLERR, "fix tbbm/wall: atom type {} has no material in pair_style tbbm", t);
    const double *c = wall_coeffs.v;
    law[t] = contact_law(m.E, m.nu, wall_material.E, wall_material.nu, c[C_RESTITUTION], c[C_MU_S], c[C_MU_R],
                         pair->rolling_enabled(), pair->clamp_enabled());
  }
}

void FixTBBMWall::setup(int vflag)
{
  if (!overlap_checked) warn_initial_overlap();
  overlap_checked = true;
  in_setup = true;
  post_force(vflag);
  in_setup = false;
}

/* ----------------------------------------------------------------------
   at the first run with this wall: particles deep inside it (more than 1 % of
   their radius, above the elastic overlap of a 4 m/s impact) are most likely a
   misplaced wall; the Hertz force would throw them out at the first step
------------------------------------------------------------------------- */

void FixTBBMWall::warn_initial_overlap()
{
  double **x = atom->x;
  double *radius = atom->radius;
  int *mask = atom->mask;
  double count = 0.0, worst[2] = {0.0, 0.0}, all_count, all_worst[2];    // largest overlap, largest / R
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double dx[3] = {x[i][0] - point[0], x[i][1] - point[1], x[i][2] - point[2]};
    const double delta = ContactLaw::wall_overlap(radius[i], dot3(dx, normal));
    if (delta > 0.01 * radius[i]) {
      count += 1.0;
      worst[0] = MAX(worst[0], delta);
      worst[1] = MAX(worst[1], delta / radius[i]);
    }
  }
  MPI_Allreduce(&count, &all_count, 1, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(worst, all_worst, 2, MPI_DOUBLE, MPI_MAX, world);
  if (all_count > 0.0 && comm->me == 0)
    error->warning(FLERR, "fix tbbm/wall: {} particles start inside the wall by more than 1% of their radius "
                   "(largest overlap {:.4g} m, up to {:.3g}% of a radius); the wall pushes them out at the "
                   "first step. Move the wall (plane point) or the particles if this is not intended",
                   (bigint) all_count, all_worst[0], 100.0 * all_worst[1]);
}

/* ---------------------------------------------------------------------- */

void FixTBBMWall::post_force(int /*vflag*/)
{
  const bigint step = update->ntimestep;
  const bool increment = step != last_step && !in_setup;
  last_step = step;
  const double dt = update->dt;
  if (increment) {
    // exact position of a moving wall: point0 + v n dt (accumulating v dt each step
    // would add one rounding per step); a new time step starts a new segment
    if (dt != segment_dt) {
      copy3(point, point0);
      segment_dt = dt;
      segment_steps = 0;
    }
    segment_steps++;
    for (int c = 0; c < 3; c++) point[c] = point0[c] + vwall[c] * ((double) segment_steps * dt);
  }

  double **x = atom->x, **v = atom->v, **f = atom->f, **omega = atom->omega, **torque = atom->torque;
  double *radius = atom->radius, *rmass = atom->rmass;
  int *mask = atom->mask, *type = atom->type;
  const int nlocal = atom->nlocal;
  const double zero[3] = {0.0, 0.0, 0.0};
  double n[3];
  scale3(-1.0, normal, n);    // from the particle towards the wall
  for (int m = 0; m < 5; m++) wall_local[m] = 0.0;
  reduced = false;
  double side[4][3] = {};    // this rank's sums of the force on the particles: all, its dissipative parts

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double dx[3] = {x[i][0] - point[0], x[i][1] - point[1], x[i][2] - point[2]};
    const double delta = ContactLaw::wall_overlap(radius[i], dot3(dx, normal));
    if (delta <= 0.0) {
      history[i][0] = history[i][1] = history[i][2] = 0.0;
      continue;
    }
    const double R = radius[i], m = rmass[i];
    if (delta > OVERLAP_LIMIT * R)
      error->one(FLERR,
                 "fix tbbm/wall: atom {} is {:.3g} of its radius inside the wall at step {}: the run is blowing up "
                 "(the time step {:.4g} s is too large for the stiffness the contact reached; the stability limit "
                 "of pair_style tbbm was {} at setup and {} at its stability guard's last estimate) or the atom "
                 "was placed inside the wall. Reduce the time step",
                 atom->tag[i], delta / R, update->ntimestep, dt, PairTBBM::limit_text(pair->timestep_limits().stable),
                 PairTBBM::limit_text(pair->current_stable_step()));
    ContactBody a{v[i], omega[i], R, 0.4 * m * R * R};
    ContactBody b{vwall, zero, 0.0, 0.0};
    ContactResult res;
    law[type[i]].force(n, delta, R, m, a, b, dt, increment, history[i], res);
    // rolling: what the particle contacts (and walls before this one) left of the cap I |w| / dt
    double roll[3] = {0.0, 0.0, 0.0};
    RollingBudget &budget = pair->rolling_budget();
    budget.spend(i, rolling_torque(res.roll, R, 0.4 * m * R * R, omega[i], dt, budget.used(i), roll));
    for (int c = 0; c < 3; c++) {
      f[i][c] += res.fa[c];
      torque[i][c] += res.ta[c] + roll[c];
      wall_local[c] -= res.fa[c];
      side[0][c] += res.fa[c];
      side[1][c] += res.fdamp_n[c];
      side[2][c] += res.fdamp_t[c];
      side[3][c] += res.fspring_t[c];
    }
    wall_local[3] += dot3(res.fa, normal);
    wall_local[4] += 1.0;
    if (ledger) ledger->add_wall_contact(i, res, n, roll);
  }

  // the work the wall's own motion does on the particles, by the trapezoidal rule over the
  // step (its force is uniform in time within a segment of the ledger: a run)
  if (ledger) {
    static constexpr FixTBBMEnergy::Event which[4] = {FixTBBMEnergy::WALL_WORK, FixTBBMEnergy::WALL_SIDE_DAMP_N,
                                                      FixTBBMEnergy::WALL_SIDE_DAMP_T, FixTBBMEnergy::WALL_SIDE_SPRING_T};
    for (int k = 0; k < 4; k++) {
      if (increment && side_valid)
        ledger->add_event(which[k], 0.5 * dt * (dot3(side_prev[k], vwall) + dot3(side[k], vwall)));
      copy3(side[k], side_prev[k]);
    }
    side_valid = true;
  }
}

/* ---------------------------------------------------------------------- */

void FixTBBMWall::stiffness_elements(std::vector<ContactElement> &out) const
{
  double **x = atom->x;
  double *radius = atom->radius;
  int *mask = atom->mask, *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double dx[3] = {x[i][0] - point[0], x[i][1] - point[1], x[i][2] - point[2]};
    const double delta = ContactLaw::wall_overlap(radius[i], dot3(dx, normal));
    if (delta <= 0.0) continue;
    // the particle is side a, R* = R (as in post_force); the normal points into the wall
    const ContactLaw &l = law[type[i]];
    out.push_back(ContactElement{i, -1, {-normal[0], -normal[1], -normal[2]}, radius[i], 0.0,
                                 l.normal_stiffness(radius[i], delta), l.tangential_stiffness(radius[i], delta)});
  }
}

/* ---------------------------------------------------------------------- */

double FixTBBMWall::compute_vector(int n)
{
  if (n >= 5) return point[n - 5];    // the wall's current point
  if (!reduced) {
    MPI_Allreduce(wall_local, wall_all, 5, MPI_DOUBLE, MPI_SUM, world);
    reduced = true;
  }
  return wall_all[n];
}

/* ---------------------------------------------------------------------- */

void FixTBBMWall::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    int size = 3 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(point, sizeof(double), 3, fp);
  }
}

void FixTBBMWall::restart(char *buf)
{
  auto p = (double *) buf;
  for (int c = 0; c < 3; c++) point[c] = p[c];
  segment_dt = -1.0;    // the next step starts a segment from here
}

/* ---------------------------------------------------------------------- */

double FixTBBMWall::memory_usage() { return (double) atom->nmax * 3 * sizeof(double); }

void FixTBBMWall::grow_arrays(int nmax) { memory->grow(history, nmax, 3, "tbbm/wall:history"); }

void FixTBBMWall::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int c = 0; c < 3; c++) history[j][c] = history[i][c];
}

void FixTBBMWall::set_arrays(int i) { history[i][0] = history[i][1] = history[i][2] = 0.0; }

int FixTBBMWall::pack_exchange(int i, double *buf)
{
  for (int c = 0; c < 3; c++) buf[c] = history[i][c];
  return 3;
}

int FixTBBMWall::unpack_exchange(int nlocal, double *buf)
{
  for (int c = 0; c < 3; c++) history[nlocal][c] = buf[c];
  return 3;
}

int FixTBBMWall::pack_restart(int i, double *buf)
{
  buf[0] = 4;
  for (int c = 0; c < 3; c++) buf[1 + c] = history[i][c];
  return 4;
}

void FixTBBMWall::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int c = 0; c < 3; c++) history[nlocal][c] = extra[nlocal][m++];
}

int FixTBBMWall::size_restart(int /*nlocal*/) { return 4; }

int FixTBBMWall::maxsize_restart() { return 4; }
