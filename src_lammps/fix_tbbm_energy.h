// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: fix tbbm/energy, the energy ledger behind compute tbbm/energy
   (internal; the compute creates it with ID tbbm_energy).

   Each step, pair_style tbbm and fix tbbm/wall hand it the parts of their
   loads (damping, tangential spring, rolling, and their totals) and the
   elastic energies of their contacts; at the end of the step it adds each
   part's work by the trapezoidal rule of velocity Verlet (tbbm_ledger.h).
   Nothing is kept per atom between steps; the sums travel in restart files.
------------------------------------------------------------------------- */

#ifndef TBBM_FIX_TBBM_ENERGY_H
#define TBBM_FIX_TBBM_ENERGY_H

#include "fix.h"

#include "tbbm_ledger.h"

#include <vector>

namespace tbbm {
struct ContactResult;
}

namespace LAMMPS_NS {

class FixTBBMEnergy : public Fix {
 public:
  static constexpr const char *ID = "tbbm_energy";
  // parts whose work is summed: damping, tangential spring and rolling of the particle
  // contacts (PP_) and of the walls (W_, on the particle's side), and all other loads
  // (gravity, fix addforce, ...: the total force less pair tbbm and the walls)
  enum Part { PP_DAMP_N, PP_DAMP_T, PP_SPRING_T, PP_ROLL, W_DAMP_N, W_DAMP_T, W_SPRING_T, W_ROLL, OTHER, NPART };
  // elastic energies of this step's contacts, summed by the pair and the walls
  enum State { U_N_PP, U_T_PP, U_N_W, U_T_W, NSTATE };
  // sums over the run: elastic energy of failing bonds, energy appearing at hand-over,
  // and the work the walls' own motion does (in all, and of the wall's dissipative parts)
  enum Event { RELEASED, HANDOVER, WALL_WORK, WALL_SIDE_DAMP_N, WALL_SIDE_DAMP_T, WALL_SIDE_SPRING_T, NEVENT };
  // the ledger's terms, in the order of compute tbbm/energy's vector
  enum Term {
    KE_TRANS, KE_ROT, U_BOND, U_CONTACT_N, U_CONTACT_T, U_WALL_N, U_WALL_T, D_DAMP_N, D_DAMP_T, D_SLIDE,
    D_ROLL, D_WALL_DAMP_N, D_WALL_DAMP_T, D_WALL_SLIDE, D_WALL_ROLL, E_RELEASED, E_HANDOVER, W_GRAVITY, W_WALLS,
    W_OTHER, E_START, RESIDUAL, NTERM
  };

  FixTBBMEnergy(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void setup(int) override;
  void pre_force(int) override;
  void post_integrate() override;
  void end_of_step() override;
  void post_run() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  double memory_usage() override;

  // ---- for pair_style tbbm and fix tbbm/wall, during a step's force computation ----
  // with other loads than pair tbbm, its walls and gravity (fix addforce, ...), the ledger
  // needs the pair's loads apart: the pair puts them here (local and ghost atoms, 3 per atom)
  // and adds them to f itself; nullptr without such loads
  double *pair_force() { return other_loads ? pf.data() : nullptr; }
  double *pair_torque() { return other_loads ? pt.data() : nullptr; }
  // a particle contact's parts (a local, b local or ghost) and a wall contact's (i local);
  // the rolling torques separately, once each particle's is capped
  void add_contact(int a, int b, const tbbm::ContactResult &r, const double *n);
  void add_rolling(int i, const double *t) { add3(pair_parts(i) + ROLL, t); }
  void add_wall_contact(int i, const tbbm::ContactResult &r, const double *n, const double *roll);
  void add_state(State s, double e) { state[s] += e; }
  void add_event(Event e, double v) { event[e] += v; }

  // the ledger, from all ranks (collective); values[NTERM]
  void ledger(double *values);

 private:
  // per atom, for this step: the contact parts of the pair (pp, local and ghost atoms) and of
  // the walls (wp, local), STRIDE each: normal damping force, tangential damping force and
  // torque, spring force and torque, rolling torque; the atoms that have any are listed (most
  // have none), and only those entries are cleared and summed.  With other loads also the
  // pair's and the walls' loads of every atom (pf, pt; wf, wt).
  enum : int { DAMP_N = 0, DAMP_T_F = 3, DAMP_T_T = 6, SPRING_T_F = 9, SPRING_T_T = 12, ROLL = 15, STRIDE = 18 };
  std::vector<double> pp, wp, pf, pt, wf, wt;
  std::vector<int> pp_atoms, wp_atoms;    // local (and, for pp, ghost) atoms with parts
  std::vector<char> pp_marked, wp_marked;
  bool other_loads = false;    // fixes that add loads the ledger cannot name (init)
  tbbm::WorkSum work[NPART];
  double state[NSTATE], event[NEVENT];
  double start_state[NSTATE + 2];    // at the ledger's start: the contact states, gravity's, E_START
  // dt^2 |F|^2 / 8m summed: at the open run's start, at the end of the last run, of closed runs
  double shadow_start = 0.0, shadow_last = 0.0, shadow_closed = 0.0;
  bool begun = false;         // the ledger has its start values
  bool segment_due = false;   // a run set up: its first step opens a segment
  bool segment_open = false;  // a run's sums are open (closed by the next run's setup)
  bigint summed_step = -1;    // the step whose sums were added
  class PairTBBM *pair = nullptr;

  static void add3(double *to, const double *v)
  {
    to[0] += v[0];
    to[1] += v[1];
    to[2] += v[2];
  }
  double *pair_parts(int i)
  {
    if (!pp_marked[i]) {
      pp_marked[i] = 1;
      pp_atoms.push_back(i);
    }
    return &pp[STRIDE * (size_t) i];
  }
  double *wall_parts(int i)
  {
    if (!wp_marked[i]) {
      wp_marked[i] = 1;
      wp_atoms.push_back(i);
    }
    return &wp[STRIDE * (size_t) i];
  }
  void clear_step();
  void gather_ghost_parts();
  // the step sums of every part; velocities at full steps: v + dv_scale dt F / m gives them
  // from the half-step ones (post_integrate) or as they are (0)
  void step_sums(tbbm::StepSums *sums, double dv_scale);
  double shadow_local();
  void open_segment(double dv_scale);
  double gravity_energy();    // sum of the fix gravity potentials (collective)
  double kinetic(double *rot, double dv_scale);
};

}    // namespace LAMMPS_NS

#endif
