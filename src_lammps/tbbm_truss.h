// SPDX-License-Identifier: GPL-2.0-only
// The truss bond law: a bond that carries an axial force only, N = k_a (L - L0) with
// k_a = E A / L0 (the beam's axial stiffness), no moments, no shear force.  It fails in
// tension at N / A >= sigma_T and in compression at -N / A >= sigma_C.  Its state is 8
// doubles (the beam's: 25): no frame and no end rotations, since nothing it computes
// depends on them.  Pure functions on double arrays; no LAMMPS types.  The step itself
// (PairTBBM::compute_axial_bonds) works on the store's columns, not on records.
#ifndef TBBM_TRUSS_H
#define TBBM_TRUSS_H

#include "tbbm_beam.h"
#include "tbbm_vec.h"

#include <cmath>

namespace tbbm {

namespace truss_slot {
  enum : int {
    L0 = 0,       // length at creation
    LPREV = 1,    // length after the last update
    N = 2,        // axial force, tension positive
    RB = 3,       // bond radius
    KA = 4,       // E A / L0
    STR_C = 5,    // compressive strength
    STR_T = 6,    // tensile strength
    INV_A = 7,    // 1 / A
    NVALUES = 8
  };
}

inline void truss_init(double *s, const double *d, double RB, double ka, double str_c, double str_t)
{
  const double L = norm3(d);
  const double pi = 3.14159265358979323846;
  s[truss_slot::L0] = s[truss_slot::LPREV] = L;
  s[truss_slot::N] = 0.0;
  s[truss_slot::RB] = RB;
  s[truss_slot::KA] = ka;
  s[truss_slot::STR_C] = str_c;
  s[truss_slot::STR_T] = str_t;
  s[truss_slot::INV_A] = 1.0 / (pi * RB * RB);
}

inline BeamStress truss_stress(const double *s)
{
  const double axial = s[truss_slot::N] * s[truss_slot::INV_A];
  BeamStress st;
  st.tension = axial > 0.0 ? axial : 0.0;
  st.compression = axial < 0.0 ? -axial : 0.0;
  st.shear = 0.0;
  return st;
}

inline int truss_failure(const double *s, const BeamStress &st)
{
  if (st.tension != st.tension) return BROKEN_FLIP;    // NaN: degenerate bond
  // no shear stress: any positive shear strength leaves shear out of the decision
  return failure_mode(st.tension, 0.0, st.compression, s[truss_slot::STR_T], 1.0, s[truss_slot::STR_C]);
}

// The force on particle a (b gets -fa; no torques): N along the unit vector from a to b.
inline void truss_particle_force(const double *s, const double *d, double *fa)
{
  scale3(s[truss_slot::N] / s[truss_slot::LPREV], d, fa);
}

inline double truss_energy(const double *s)
{
  return s[truss_slot::KA] > 0.0 ? 0.5 * s[truss_slot::N] * s[truss_slot::N] / s[truss_slot::KA] : 0.0;
}

}    // namespace tbbm

#endif
