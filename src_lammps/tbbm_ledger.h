// SPDX-License-Identifier: GPL-2.0-only
// Work of one force part over a run, by the trapezoidal rule of velocity Verlet
// (docs/compute_tbbm_energy.md): W = sum over steps of (P^n + P^n+1)/2 . dx, dx = dt v^n+1/2.
// With v^n+1/2 = v^n + dt F^n / 2m = v^n+1 - dt F^n+1 / 2m (F the total force) the sum
// regroups into terms of one step each:
//   W(N) = dt sum_n=0..N P^n.v^n - [dt P^0.v^0 / 2 - dt^2 P^0.F^0 / 4m]
//                                - [dt P^N.v^N / 2 + dt^2 P^N.F^N / 4m],
// so that a step needs only its own forces and full-step velocities (no state kept per
// atom).  For the total force the sum is the kinetic energy's change less the shadow
// term dt^2 |F|^2 / 8m of velocity Verlet, exactly.  Rotations alike with torques,
// angular velocities and moments of inertia.  Pure code; no LAMMPS types.
#ifndef TBBM_LEDGER_H
#define TBBM_LEDGER_H

namespace tbbm {

// The two sums of one step over the particles, for one part P: pv = sum P.v (power at
// full-step velocities) and pf = sum P.F / m (with F the total force).
struct StepSums {
  double pv = 0.0, pf = 0.0;
  void add_force(const double *p, const double *v, const double *f, double inv_m)
  {
    pv += p[0] * v[0] + p[1] * v[1] + p[2] * v[2];
    pf += (p[0] * f[0] + p[1] * f[1] + p[2] * f[2]) * inv_m;
  }
};

// The work of one part, segment by segment (a run is a segment; restarts and later
// runs start new ones, whose joins cancel exactly when the state is unchanged)
class WorkSum {
 public:
  // a segment starts at the step with sums s and time step dt (closes the previous one)
  void start(const StepSums &s, double dt)
  {
    closed = work();
    sum = dt * s.pv;
    first = 0.5 * dt * s.pv - 0.25 * dt * dt * s.pf;
    last = 0.5 * dt * s.pv + 0.25 * dt * dt * s.pf;
  }
  // one more step of the segment
  void step(const StepSums &s, double dt)
  {
    sum += dt * s.pv;
    last = 0.5 * dt * s.pv + 0.25 * dt * dt * s.pf;
  }
  double work() const { return closed + sum - first - last; }
  // the whole work as one closed number (restart files), and back
  void set_closed(double w)
  {
    closed = w;
    sum = first = last = 0.0;
  }

 private:
  double closed = 0.0, sum = 0.0, first = 0.0, last = 0.0;
};

}    // namespace tbbm

#endif
