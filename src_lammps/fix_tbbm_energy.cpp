// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: fix tbbm/energy (see fix_tbbm_energy.h and docs/compute_tbbm_energy.md)
------------------------------------------------------------------------- */

#include "fix_tbbm_energy.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"

#include "pair_tbbm.h"
#include "tbbm_contact.h"

#include <algorithm>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace tbbm;

FixTBBMEnergy::FixTBBMEnergy(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  if (narg != 3) error->all(FLERR, "fix tbbm/energy takes no arguments (compute tbbm/energy creates it)");
  if (strcmp(id, ID) != 0)
    error->all(FLERR, "fix tbbm/energy is internal: define compute tbbm/energy, which creates it as {}", ID);
  if (igroup != 0) error->all(FLERR, "fix tbbm/energy: the ledger covers group all, not {}", group->names[igroup]);
  nevery = 1;
  restart_global = 1;
  comm_reverse = STRIDE;
  for (double &s : state) s = 0.0;
  for (double &e : event) e = 0.0;
  for (double &s : start_state) s = 0.0;
}

int FixTBBMEnergy::setmask() { return PRE_FORCE | POST_INTEGRATE | END_OF_STEP | POST_RUN; }

void FixTBBMEnergy::init()
{
  pair = PairTBBM::require(lmp, "compute tbbm/energy");
  // loads from other fixes (fix addforce, setforce, viscous, tbbm/addtorque, ...) are found as
  // the total force less the pair's and the walls' loads, which then must be kept apart
  other_loads = false;
  for (Fix *f : modify->get_fix_list()) {
    const bool known = strcmp(f->style, "gravity") == 0 || strcmp(f->style, "tbbm/wall") == 0 ||
        strcmp(f->style, "tbbm/energy") == 0 || strcmp(f->style, "tbbm/store") == 0;
    if (!known && (modify->get_fix_mask(f) & (PRE_FORCE | PRE_REVERSE | POST_FORCE))) other_loads = true;
    if (f->time_integrate && strcmp(f->style, "nve/sphere") != 0 && comm->me == 0)
      error->warning(FLERR,
                     "compute tbbm/energy: fix {} (style {}) integrates atoms; the ledger assumes the velocity "
                     "Verlet steps of fix nve/sphere, so what fix {} does to the energy shows in the residual",
                     f->id, f->style, f->id);
  }
  comm_reverse = STRIDE + (other_loads ? 6 : 0);
}

/* ----------------------------------------------------------------------
   a new step's arrays: the entries of the last step's atoms cleared (all of
   them after a neighbor build, which renumbers atoms)
------------------------------------------------------------------------- */

void FixTBBMEnergy::clear_step()
{
  const size_t nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const bool renumbered = neighbor->ago == 0 || update->setupflag || pp_marked.size() != nall ||
      wp_marked.size() != nlocal;
  if (renumbered) {
    pp.assign(STRIDE * nall, 0.0);
    wp.assign(STRIDE * nlocal, 0.0);
    pp_marked.assign(nall, 0);
    wp_marked.assign(nlocal, 0);
  } else {
    for (const int i : pp_atoms) {
      std::fill_n(&pp[STRIDE * (size_t) i], STRIDE, 0.0);
      pp_marked[i] = 0;
    }
    for (const int i : wp_atoms) {
      std::fill_n(&wp[STRIDE * (size_t) i], STRIDE, 0.0);
      wp_marked[i] = 0;
    }
  }
  pp_atoms.clear();
  wp_atoms.clear();
  if (other_loads) {
    pf.assign(3 * nall, 0.0);
    pt.assign(3 * nall, 0.0);
    wf.assign(3 * nlocal, 0.0);
    wt.assign(3 * nlocal, 0.0);
  }
  for (double &s : state) s = 0.0;
}

void FixTBBMEnergy::setup_pre_force(int)
{
  clear_step();
  segment_due = true;
}

// the pair's loads and parts are complete (the pair computed at setup); those on ghosts go home
void FixTBBMEnergy::setup(int) { gather_ghost_parts(); }

// the parts on ghosts to their owners; most steps no rank has any (few contacts cross the
// ranks' boundaries), and then one flag replaces the communication
void FixTBBMEnergy::gather_ghost_parts()
{
  int mine = other_loads ? 1 : 0, any = 0;
  for (size_t k = 0; k < pp_atoms.size() && !mine; k++) mine = pp_atoms[k] >= atom->nlocal;
  MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, world);
  if (any) comm->reverse_comm(this);
}

void FixTBBMEnergy::pre_force(int) { clear_step(); }

// the first step of a run: forces and half-step velocities give the full-step ones of its start
void FixTBBMEnergy::post_integrate()
{
  if (segment_due) open_segment(-0.5);
}

// the shadow term with the last step's forces: the next run's setup, if it has one, computes
// others (damping sees the full-step velocities there); a run with 'pre no' just goes on
void FixTBBMEnergy::post_run() { shadow_last = shadow_local(); }

void FixTBBMEnergy::end_of_step()
{
  if (summed_step == update->ntimestep) return;
  gather_ghost_parts();
  StepSums sums[NPART];
  step_sums(sums, 0.0);
  const double dt = update->dt;
  for (int k = 0; k < NPART; k++) work[k].step(sums[k], dt);
  summed_step = update->ntimestep;
}

/* ---------------------------------------------------------------------- */

void FixTBBMEnergy::add_contact(int a, int b, const ContactResult &r, const double *n)
{
  double ta[3], tb[3];
  double *pa = pair_parts(a), *pb = pair_parts(b);
  for (int c = 0; c < 3; c++) {
    pa[DAMP_N + c] += r.fdamp_n[c];
    pb[DAMP_N + c] -= r.fdamp_n[c];
    pa[DAMP_T_F + c] += r.fdamp_t[c];
    pb[DAMP_T_F + c] -= r.fdamp_t[c];
    pa[SPRING_T_F + c] += r.fspring_t[c];
    pb[SPRING_T_F + c] -= r.fspring_t[c];
  }
  cross3(n, r.fdamp_t, ta);
  scale3(r.arm_b, ta, tb);
  scale3(r.arm_a, ta, ta);
  add3(pa + DAMP_T_T, ta);
  add3(pb + DAMP_T_T, tb);
  cross3(n, r.fspring_t, ta);
  scale3(r.arm_b, ta, tb);
  scale3(r.arm_a, ta, ta);
  add3(pa + SPRING_T_T, ta);
  add3(pb + SPRING_T_T, tb);
  state[U_N_PP] += r.energy;
  state[U_T_PP] += r.energy_t;
}

void FixTBBMEnergy::add_wall_contact(int i, const ContactResult &r, const double *n, const double *roll)
{
  double *p = wall_parts(i), t[3];
  if (other_loads) {
    add3(&wf[3 * (size_t) i], r.fa);
    add3(&wt[3 * (size_t) i], r.ta);
    add3(&wt[3 * (size_t) i], roll);
  }
  add3(p + DAMP_N, r.fdamp_n);
  add3(p + DAMP_T_F, r.fdamp_t);
  add3(p + SPRING_T_F, r.fspring_t);
  cross3(n, r.fdamp_t, t);
  scale3(r.arm_a, t, t);
  add3(p + DAMP_T_T, t);
  cross3(n, r.fspring_t, t);
  scale3(r.arm_a, t, t);
  add3(p + SPRING_T_T, t);
  add3(p + ROLL, roll);
  state[U_N_W] += r.energy;
  state[U_T_W] += r.energy_t;
}

/* ----------------------------------------------------------------------
   one step's sums over the local atoms; dv_scale -0.5 turns the half-step
   velocities of post_integrate back into those at the step's start
------------------------------------------------------------------------- */

void FixTBBMEnergy::step_sums(StepSums *sums, double dv_scale)
{
  double **v = atom->v, **omega = atom->omega, **f = atom->f, **torque = atom->torque;
  double *rmass = atom->rmass, *radius = atom->radius;
  const int nlocal = atom->nlocal;
  const double dtf = dv_scale * update->dt * force->ftm2v;
  const double zero[3] = {0.0, 0.0, 0.0};
  // full-step velocities and inverse inertias of atom i
  auto velocities = [&](int i, double *vi, double *wi, double &inv_m, double &inv_I) {
    inv_m = 1.0 / rmass[i];
    inv_I = inv_m / (0.4 * radius[i] * radius[i]);
    for (int c = 0; c < 3; c++) {
      vi[c] = v[i][c] + dtf * inv_m * f[i][c];
      wi[c] = omega[i][c] + dtf * inv_I * torque[i][c];
    }
  };
  for (int side = 0; side < 2; side++) {
    const std::vector<int> &atoms = side ? wp_atoms : pp_atoms;
    const std::vector<double> &parts = side ? wp : pp;
    StepSums *s = side ? sums + W_DAMP_N : sums + PP_DAMP_N;    // the four parts of this side
    for (const int i : atoms) {
      if (i >= nlocal) continue;    // a ghost's parts went to its owner
      double vi[3], wi[3], inv_m, inv_I;
      velocities(i, vi, wi, inv_m, inv_I);
      const double *p = &parts[STRIDE * (size_t) i];
      s[0].add_force(p + DAMP_N, vi, f[i], inv_m);
      s[1].add_force(p + DAMP_T_F, vi, f[i], inv_m);
      s[1].add_force(p + DAMP_T_T, wi, torque[i], inv_I);
      s[2].add_force(p + SPRING_T_F, vi, f[i], inv_m);
      s[2].add_force(p + SPRING_T_T, wi, torque[i], inv_I);
      s[3].add_force(zero, vi, f[i], inv_m);
      s[3].add_force(p + ROLL, wi, torque[i], inv_I);
    }
  }
  if (!other_loads) return;
  for (int i = 0; i < nlocal; i++) {
    double vi[3], wi[3], inv_m, inv_I, fo[3], to[3];
    velocities(i, vi, wi, inv_m, inv_I);
    for (int c = 0; c < 3; c++) {
      fo[c] = f[i][c] - pf[3 * i + c] - wf[3 * i + c];
      to[c] = torque[i][c] - pt[3 * i + c] - wt[3 * i + c];
    }
    sums[OTHER].add_force(fo, vi, f[i], inv_m);
    sums[OTHER].add_force(to, wi, torque[i], inv_I);
  }
}

// this rank's part of velocity Verlet's shadow term, dt^2 |F|^2 / 8m and its rotational twin
double FixTBBMEnergy::shadow_local()
{
  double **f = atom->f, **torque = atom->torque;
  double *rmass = atom->rmass, *radius = atom->radius;
  const double dt = update->dt;
  double sh = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    const double inv_m = 1.0 / rmass[i], inv_I = inv_m / (0.4 * radius[i] * radius[i]);
    sh += 0.125 * dt * dt * (dot3(f[i], f[i]) * inv_m + dot3(torque[i], torque[i]) * inv_I);
  }
  return sh;
}

/* ----------------------------------------------------------------------
   a run's first step (or its setup, when the ledger is read there): a new
   segment of every work sum; the ledger's start values the first time
------------------------------------------------------------------------- */

void FixTBBMEnergy::open_segment(double dv_scale)
{
  segment_due = false;
  StepSums sums[NPART];
  step_sums(sums, dv_scale);
  const double dt = update->dt;
  for (int k = 0; k < NPART; k++) work[k].start(sums[k], dt);
  // the shadow term of the last run closes with its last step's forces (post_run)
  const double sh = shadow_local();
  if (segment_open) shadow_closed += shadow_last - shadow_start;
  shadow_start = sh;
  segment_open = true;
  if (begun) return;
  begun = true;
  double local[NSTATE + 1], all[NSTATE + 1];
  for (int s = 0; s < NSTATE; s++) local[s] = state[s];
  // kinetic energy at the step's start (the velocities as in step_sums)
  double rot = 0.0;
  const double ke = kinetic(&rot, dv_scale);
  local[NSTATE] = ke + rot + pair->bond_energy_local();
  MPI_Allreduce(local, all, NSTATE + 1, MPI_DOUBLE, MPI_SUM, world);
  for (int s = 0; s < NSTATE; s++) start_state[s] = all[s];
  start_state[NSTATE] = gravity_energy();
  start_state[NSTATE + 1] = all[NSTATE] + all[U_N_PP] + all[U_T_PP] + all[U_N_W] + all[U_T_W];
}

/* ---------------------------------------------------------------------- */

double FixTBBMEnergy::gravity_energy()
{
  double u = 0.0;
  for (Fix *f : modify->get_fix_by_style("^gravity")) u += f->compute_scalar();
  return u;
}

// translational (returned) and rotational kinetic energy of the local atoms, at the velocities
// v + dv_scale dt F / m (dv_scale as in step_sums; 0: as they are)
double FixTBBMEnergy::kinetic(double *rot, double dv_scale)
{
  double **v = atom->v, **omega = atom->omega, **f = atom->f, **torque = atom->torque;
  double *rmass = atom->rmass, *radius = atom->radius;
  const double dtf = dv_scale * update->dt * force->ftm2v;
  double ke = 0.0;
  *rot = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    const double m = rmass[i], I = 0.4 * m * radius[i] * radius[i];
    double vi[3], wi[3];
    for (int c = 0; c < 3; c++) {
      vi[c] = v[i][c] + dtf / m * f[i][c];
      wi[c] = omega[i][c] + dtf / I * torque[i][c];
    }
    ke += 0.5 * m * dot3(vi, vi);
    *rot += 0.5 * I * dot3(wi, wi);
  }
  return ke;
}

/* ----------------------------------------------------------------------
   the ledger (docs/compute_tbbm_energy.md): state terms now, sums since the start, and
   the residual of K + U + D + released - appeared - W_ext against the start
------------------------------------------------------------------------- */

void FixTBBMEnergy::ledger(double *values)
{
  if (!pair) pair = PairTBBM::require(lmp, "compute tbbm/energy");
  if (update->setupflag && segment_due) open_segment(0.0);
  // read at the end of a step before this fix added it (by a fix ahead of it): add it now
  if (!update->setupflag && !segment_due && begun && summed_step != update->ntimestep) end_of_step();

  enum { L_KE, L_ROT, L_BOND, L_SHADOW = L_BOND + 1 + NSTATE, L_WORK, L_EVENT = L_WORK + NPART, L_N = L_EVENT + NEVENT };
  double local[L_N], all[L_N];
  local[L_KE] = kinetic(&local[L_ROT], 0.0);
  local[L_BOND] = pair->bond_energy_local();
  for (int s = 0; s < NSTATE; s++) local[L_BOND + 1 + s] = state[s];
  local[L_SHADOW] = shadow_closed + (segment_open ? shadow_local() - shadow_start : 0.0);
  for (int k = 0; k < NPART; k++) local[L_WORK + k] = work[k].work();
  for (int e = 0; e < NEVENT; e++) local[L_EVENT + e] = event[e];
  MPI_Allreduce(local, all, L_N, MPI_DOUBLE, MPI_SUM, world);
  const double *u = all + L_BOND + 1, *w = all + L_WORK, *ev = all + L_EVENT;
  const double ugrav = gravity_energy();
  if (!begun) {    // read before any run: the start is now
    for (int s = 0; s < NSTATE; s++) start_state[s] = u[s];
    start_state[NSTATE] = ugrav;
    start_state[NSTATE + 1] = all[L_KE] + all[L_ROT] + all[L_BOND] + u[U_N_PP] + u[U_T_PP] + u[U_N_W] + u[U_T_W];
  }

  values[KE_TRANS] = all[L_KE];
  values[KE_ROT] = all[L_ROT];
  values[U_BOND] = all[L_BOND];
  values[U_CONTACT_N] = u[U_N_PP];
  values[U_CONTACT_T] = u[U_T_PP];
  values[U_WALL_N] = u[U_N_W];
  values[U_WALL_T] = u[U_T_W];
  // dissipation: minus the work of each part, relative to the wall for the walls; sliding
  // is what the tangential spring's work did not store
  values[D_DAMP_N] = -w[PP_DAMP_N];
  values[D_DAMP_T] = -w[PP_DAMP_T];
  values[D_SLIDE] = -w[PP_SPRING_T] - (u[U_T_PP] - start_state[U_T_PP]);
  values[D_ROLL] = -w[PP_ROLL];
  values[D_WALL_DAMP_N] = -(w[W_DAMP_N] - ev[WALL_SIDE_DAMP_N]);
  values[D_WALL_DAMP_T] = -(w[W_DAMP_T] - ev[WALL_SIDE_DAMP_T]);
  values[D_WALL_SLIDE] = -(w[W_SPRING_T] - ev[WALL_SIDE_SPRING_T]) - (u[U_T_W] - start_state[U_T_W]);
  values[D_WALL_ROLL] = -w[W_ROLL];
  values[E_RELEASED] = ev[RELEASED];
  values[E_HANDOVER] = ev[HANDOVER];
  values[W_GRAVITY] = -(ugrav - start_state[NSTATE]);
  values[W_WALLS] = ev[WALL_WORK];
  // other loads: without them, nothing; with them the sum includes gravity's work
  values[W_OTHER] = other_loads ? w[OTHER] - values[W_GRAVITY] : 0.0;
  values[E_START] = start_state[NSTATE + 1];
  double total = 0.0;
  for (int t = KE_TRANS; t <= E_RELEASED; t++) total += values[t];
  total -= values[E_HANDOVER] + values[W_GRAVITY] + values[W_WALLS] + values[W_OTHER];
  values[RESIDUAL] = total - all[L_SHADOW] - values[E_START];
}

/* ----------------------------------------------------------------------
   reverse comm: the contact parts on ghosts (and the pair's loads, with other
   loads), to their owners, which then have parts to sum
------------------------------------------------------------------------- */

int FixTBBMEnergy::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    for (int c = 0; c < STRIDE; c++) buf[m++] = pp[STRIDE * (size_t) i + c];
    if (!other_loads) continue;
    for (int c = 0; c < 3; c++) buf[m++] = pf[3 * i + c];
    for (int c = 0; c < 3; c++) buf[m++] = pt[3 * i + c];
  }
  return m;
}

void FixTBBMEnergy::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int i = list[k];
    bool any = false;
    for (int c = 0; c < STRIDE; c++) any = any || buf[m + c] != 0.0;
    if (any) {
      double *p = pair_parts(i);
      for (int c = 0; c < STRIDE; c++) p[c] += buf[m + c];
    }
    m += STRIDE;
    if (!other_loads) continue;
    for (int c = 0; c < 3; c++) pf[3 * i + c] += buf[m++];
    for (int c = 0; c < 3; c++) pt[3 * i + c] += buf[m++];
  }
}

/* ----------------------------------------------------------------------
   restart: the sums from all ranks, as closed numbers; rank 0 carries them on
------------------------------------------------------------------------- */

namespace {
constexpr int RESTART_SIZE = 2 + FixTBBMEnergy::NPART + FixTBBMEnergy::NEVENT + FixTBBMEnergy::NSTATE + 2 + 1;
}

void FixTBBMEnergy::write_restart(FILE *fp)
{
  double local[RESTART_SIZE], all[RESTART_SIZE];
  int m = 0;
  local[m++] = 0.0;    // format
  local[m++] = 0.0;    // begun (rank 0's)
  for (int k = 0; k < NPART; k++) local[m++] = work[k].work();
  for (int e = 0; e < NEVENT; e++) local[m++] = event[e];
  for (int s = 0; s < NSTATE + 2; s++) local[m++] = 0.0;    // start values: global already
  local[m++] = shadow_closed + (segment_open ? shadow_local() - shadow_start : 0.0);
  MPI_Allreduce(local, all, RESTART_SIZE, MPI_DOUBLE, MPI_SUM, world);
  all[0] = 1.0;
  all[1] = begun ? 1.0 : 0.0;
  for (int s = 0; s < NSTATE + 2; s++) all[2 + NPART + NEVENT + s] = start_state[s];
  if (comm->me == 0) {
    const int size = RESTART_SIZE * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(all, sizeof(double), RESTART_SIZE, fp);
  }
}

void FixTBBMEnergy::restart(char *buf)
{
  const auto *d = (const double *) buf;
  if (d[0] != 1.0)
    error->all(FLERR, "compute tbbm/energy: the restart file's energy ledger has format {}, this version reads 1; "
               "start a new ledger by running from the data file", d[0]);
  begun = d[1] != 0.0;
  const bool carrier = comm->me == 0;    // the sums are global: one rank holds them
  int m = 2;
  for (int k = 0; k < NPART; k++, m++) work[k].set_closed(carrier ? d[m] : 0.0);
  for (int e = 0; e < NEVENT; e++, m++) event[e] = carrier ? d[m] : 0.0;
  for (int s = 0; s < NSTATE + 2; s++) start_state[s] = d[m++];
  shadow_closed = carrier ? d[m] : 0.0;
  segment_open = false;
}

double FixTBBMEnergy::memory_usage()
{
  return (double) (pf.capacity() + pt.capacity() + pp.capacity() + wf.capacity() + wt.capacity() + wp.capacity()) *
      sizeof(double);
}
