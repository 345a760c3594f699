// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: the time-step check of pair_style tbbm at each run's setup (the
   critical steps of eqs 18-21 and the stability limit 2/omega_max of the
   bonds and contacts, by Lanczos) and the stability guard that repeats the
   estimate during a run, at neighbor builds (and every guard_every steps),
   with its record of the run's smallest margin.
------------------------------------------------------------------------- */

#ifndef TBBM_STABILITY_H
#define TBBM_STABILITY_H

#include "pointers.h"

#include <functional>
#include <vector>

namespace LAMMPS_NS {

class PairTBBM;
class FixTBBMWall;

class TBBMStability : protected Pointers {
 public:
  TBBMStability(LAMMPS *lmp, PairTBBM &pair) : Pointers(lmp), pair(pair) {}

  // time-step limits found by the check at the last run setup (0 = none); valid once a run was set up
  struct Limits {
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
  const Limits &limits() const { return dtlim; }
  // the guard's latest 2/omega_max (setup or the last re-estimate in the run; 0 = none)
  double current_limit() const { return guard.limit; }

  // at init: the walls (fix tbbm/wall), whose contacts enter the estimates
  void find_walls();
  // at a run's setup: the limits, said in the log; an error or a warning as dt_check says
  void check_at_setup();
  // at each force call with dt_check on: open the run's record (a run with pre no had no
  // setup), then check at neighbor builds and every guard_every steps
  void at_force_call(bigint step);
  // at a run's end: the smallest margin seen and what the guard cost, in the log
  void report_run();

 private:
  PairTBBM &pair;
  Limits dtlim;
  // the guard's state: the latest estimate and, per run, the smallest margin limit / dt
  struct Guard {
    double limit = 0.0, omega = 0.0;    // the latest estimate (0 = nothing to bound)
    bigint built_at = -1;               // neighbor->lastcall of the last check
    bigint checked_at = -1;             // step of the last check
    bool open = false;                  // a run's record is being kept
    double least = 0.0, least_limit = 0.0, least_time = 0.0;    // smallest limit / dt, its limit, time
    bigint least_step = -1;    // -1: no limit seen yet in this run
    bool warned_share = false, warned_over = false;
    bool at_setup = false;                        // the record starts with the setup's estimate
    int checks = 0, builds = 0, estimates = 0;    // checks in the run, those at neighbor builds, by Lanczos
    int since = 0;                                // checks since the last Lanczos
    double floor = 0.0;               // smallest limit by the element bound (0 = none yet)
    double seconds = 0.0;
    std::vector<FixTBBMWall *> walls;
  } guard;

  // omega_max^2 of M^-1/2 K M^-1/2 by Lanczos, after the element bound went to wanted()
  // (-1 where wanted() says no); iterations: Lanczos steps taken
  double estimate_omega2(int &iterations, const std::function<bool(double)> &wanted);
  void open_run();
  void check();
  void record(double limit, double omega, bool at_setup);
};

}    // namespace LAMMPS_NS

#endif
