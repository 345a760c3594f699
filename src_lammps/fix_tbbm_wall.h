// SPDX-License-Identifier: GPL-2.0-only
/* -*- c++ -*- ----------------------------------------------------------
   tbbm: fix tbbm/wall.  A plane wall, fixed or moving at a constant
   velocity, with the Hertz-Mindlin + rolling law of pair_style tbbm.
------------------------------------------------------------------------- */

#ifndef TBBM_FIX_TBBM_WALL_H
#define TBBM_FIX_TBBM_WALL_H

#include "fix.h"

#include "tbbm_coeffs.h"
#include "tbbm_contact.h"
#include "tbbm_timestep.h"

#include <vector>

namespace LAMMPS_NS {

class FixTBBMWall : public Fix {
 public:
  FixTBBMWall(class LAMMPS *, int, char **);
  ~FixTBBMWall() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  double memory_usage() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;

  // tangential spring of each local atom against this wall (write/read_tbbm_bonds)
  double **tangential_history() { return history; }
  // the tangent stiffness of this wall's contacts now (pair_style tbbm's stability estimate),
  // appended to out: the group's local atoms that overlap the wall where its last force call
  // put it (a moving wall is one step behind)
  void stiffness_elements(std::vector<tbbm::ContactElement> &out) const;

 private:
  double point[3], normal[3], vwall[3];
  double point0[3], segment_dt;    // a moving wall is at point0 + vwall * segment_steps * dt
  bigint segment_steps;
  tbbm::Material wall_material;
  tbbm::PairCoeffs wall_coeffs;    // its contact coefficients (e, mu_s, mu_r)
  std::vector<tbbm::ContactLaw> law;    // per particle type
  double **history;                     // tangential spring per atom
  double wall_local[5], wall_all[5];    // force on the wall (3), normal force, contacts
  bool reduced, in_setup;
  bool overlap_checked;
  bigint last_step;
  void warn_initial_overlap();
  class PairTBBM *pair = nullptr;
  class FixTBBMEnergy *ledger = nullptr;    // the energy ledger, if any
  double side_prev[4][3];                   // the last step's sums of the force on the particles (ledger)
  bool side_valid = false;
};

}    // namespace LAMMPS_NS

#endif
