// SPDX-License-Identifier: GPL-2.0-only
// The rolling budget: per particle, the magnitude of rolling torque applied this step.  Every
// rolling torque on a particle opposes its spin, and together they may not exceed I |w| / dt
// (more would reverse the spin within the step).  The pair style opens the budget at each
// force call (it runs before the fixes) and spends on it for the particle contacts; each
// fix tbbm/wall then spends what is left, in fix order.  No LAMMPS types.
#ifndef TBBM_ROLLING_BUDGET_H
#define TBBM_ROLLING_BUDGET_H

#include <vector>

namespace tbbm {

class RollingBudget {
 public:
  // a new step for n local particles: nothing spent
  void open(int n) { used_.assign(n, 0.0); }
  // torque magnitude spent on particle i this step (0 for a particle the budget has not seen)
  double used(int i) const { return i < (int) used_.size() ? used_[i] : 0.0; }
  void spend(int i, double magnitude)
  {
    if (i >= (int) used_.size()) used_.resize(i + 1, 0.0);
    used_[i] += magnitude;
  }
  std::size_t bytes() const { return used_.capacity() * sizeof(double); }

 private:
  std::vector<double> used_;
};

}    // namespace tbbm

#endif
