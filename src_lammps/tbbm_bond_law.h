// SPDX-License-Identifier: GPL-2.0-only
// Bond laws behind one interface.  Every style that reads or writes a bond record (the pair
// style's bond loop and time-step check, create_tbbm_bonds, the computes, the bond files, the
// store) goes through these functions, so that a law is one row of the table below, its state
// layout and its kernels; the store's width comes from the law.
//
//   beam  : the Timoshenko beam of tbbm_beam.h (axial, shear, twisting, bending; 25 doubles)
//   truss : axial force only, tbbm_truss.h (8 doubles)
//
// Pure functions on double arrays; no LAMMPS types.
#ifndef TBBM_BOND_LAW_H
#define TBBM_BOND_LAW_H

#include "tbbm_beam.h"
#include "tbbm_truss.h"

#include <cmath>
#include <cstring>

namespace tbbm {

enum BondLawId : int { LAW_BEAM = 0, LAW_TRUSS = 1 };

// A law's name, state width and the slots every law has (-1: the law has none).
struct BondLaw {
  int id;
  const char *name;
  int width;
  int l0, lprev, n, rb, ka, str_c, str_t, str_s, inv_a;
  const char *const *names;    // the name of each slot, for bond files and checks
};

constexpr int MAX_BOND_WIDTH = slot::NVALUES;

inline const char *const *beam_slot_names()
{
  static const char *const n[slot::NVALUES] = {"L0",   "L",    "x0",  "x1",   "x2",    "y0",    "y1",    "y2",   "N",
                                               "ta0",  "ta1",  "ta2", "tb0",  "tb1",   "tb2",   "RB",    "KA",   "KT",
                                               "K4",   "K2",   "STR_C", "STR_T", "STR_S", "INV_A", "RB_I"};
  return n;
}

inline const char *const *truss_slot_names()
{
  static const char *const n[truss_slot::NVALUES] = {"L0", "L", "N", "RB", "KA", "STR_C", "STR_T", "INV_A"};
  return n;
}

inline const BondLaw &bond_law(int id)
{
  static const BondLaw beam{LAW_BEAM,  "beam",      slot::NVALUES, slot::L0,    slot::LPREV,
                            slot::N,   slot::RB,    slot::KA,      slot::STR_C, slot::STR_T,
                            slot::STR_S, slot::INV_A, beam_slot_names()};
  static const BondLaw truss{LAW_TRUSS,        "truss",         truss_slot::NVALUES, truss_slot::L0,
                             truss_slot::LPREV, truss_slot::N,   truss_slot::RB,      truss_slot::KA,
                             truss_slot::STR_C, truss_slot::STR_T, -1,                 truss_slot::INV_A,
                             truss_slot_names()};
  return id == LAW_TRUSS ? truss : beam;
}

// The law of a name ("beam", "truss"), or nullptr.
inline const BondLaw *bond_law_named(const char *name)
{
  for (int id : {LAW_BEAM, LAW_TRUSS})
    if (std::strcmp(bond_law(id).name, name) == 0) return &bond_law(id);
  return nullptr;
}

// Stress-free state from the centre vector d (create_tbbm_bonds).
inline void law_init(const BondLaw &law, double *s, const double *d, double RB, const BeamStiffness &k,
                     double str_c, double str_t, double str_s)
{
  if (law.id == LAW_TRUSS)
    truss_init(s, d, RB, k.ka, str_c, str_t);
  else
    beam_init(s, d, RB, k, str_c, str_t, str_s);
}

// The end moments (frame components; zero for the truss) and the failure stresses.
inline BeamStress law_stress(const BondLaw &law, const double *s, const BeamOptions &opt, double shear_fac,
                             double *ma, double *mb)
{
  if (law.id == LAW_TRUSS) {
    for (int c = 0; c < 3; c++) ma[c] = mb[c] = 0.0;
    return truss_stress(s);
  }
  beam_moments(s, opt, ma, mb);
  return beam_stress(s, ma, mb, shear_fac);
}

inline int law_failure(const BondLaw &law, const double *s, const BeamStress &st)
{
  return law.id == LAW_TRUSS ? truss_failure(s, st) : beam_failure(s, st);
}

// Loads on the particles (global components) from the state, the moments of law_stress and
// the current centre vector d: f_a (f_b = -f_a), torques t_a, t_b.
inline void law_particle_loads(const BondLaw &law, const double *s, const double *d, const double *ma,
                               const double *mb, double *fa, double *ta, double *tb)
{
  if (law.id == LAW_TRUSS) {
    truss_particle_force(s, d, fa);
    for (int c = 0; c < 3; c++) ta[c] = tb[c] = 0.0;
  } else {
    beam_particle_loads(s, ma, mb, fa, ta, tb);
  }
}

inline double law_energy(const BondLaw &law, const double *s, const BeamOptions &opt)
{
  return law.id == LAW_TRUSS ? truss_energy(s) : beam_energy(s, opt);
}

// The bond's axis, unit, from a to b: the beam's frame axis, the truss's centre vector d.
inline void law_axis(const BondLaw &law, const double *s, const double *d, double *n)
{
  if (law.id == LAW_TRUSS)
    scale3(1.0 / norm3(d), d, n);
  else
    copy3(s + slot::X, n);
}

// Stiffness constants for the stability estimate (the beam element of tbbm_timestep.h with
// the truss's bending and twisting stiffness zero), from a record s, or (law_stiffness_by) from
// value(v), the bond's slot v wherever it is kept (the store's columns).
template <class Value> inline BeamStiffness law_stiffness_by(const BondLaw &law, Value value, const BeamOptions &opt)
{
  if (law.id == LAW_TRUSS) return {value(truss_slot::KA), 0.0, 0.0, 0.0};
  return {value(slot::KA), opt.twisting ? value(slot::KT) : 0.0, opt.bending ? value(slot::K4) : 0.0,
          opt.bending ? value(slot::K2) : 0.0};
}
inline BeamStiffness law_stiffness(const BondLaw &law, const double *s, const BeamOptions &opt)
{
  return law_stiffness_by(law, [s](int v) { return s[v]; }, opt);
}

// A strength the law has, or 0 (the truss has no shear strength).
inline double law_value(const BondLaw &law, const double *s, int slot_index)
{
  return slot_index >= 0 ? s[slot_index] : 0.0;
}

// What is wrong with a record read from a file (nullptr when nothing): the checks every law
// has (lengths, radius, stiffness, strengths, 1/A), then the beam's own (frame, rotations).
inline const char *law_check(const BondLaw &law, const double *s)
{
  const double pi = 3.14159265358979323846;
  const bool beam = law.id == LAW_BEAM;
  if (!(s[law.l0] > 0.0)) return "L0 must be > 0";
  if (!(s[law.lprev] > 0.0)) return "the length must be > 0";
  if (!(s[law.rb] > 0.0)) return "R_B must be > 0";
  if (!beam && !(s[law.ka] > 0.0)) return "the stiffness constant must have k_a > 0";
  if (beam && (!(s[slot::KA] > 0.0) || !(s[slot::KT] > 0.0) || !(s[slot::K4] > std::fabs(s[slot::K2]))))
    return "stiffness constants must have k_a > 0, k_t > 0, k_4 > |k_2|";
  if (!(s[law.str_c] > 0.0) || !(s[law.str_t] > 0.0) || (law.str_s >= 0 && !(s[law.str_s] > 0.0)))
    return "strengths must be > 0";
  if (!beam) return std::fabs(s[law.inv_a] * pi * s[law.rb] * s[law.rb] - 1.0) > 1e-9 ? "1/A does not match R_B" : nullptr;
  if (std::fabs(s[slot::INV_A] * pi * s[slot::RB] * s[slot::RB] - 1.0) > 1e-9 ||
      std::fabs(s[slot::RB_I] * pi * s[slot::RB] * s[slot::RB] * s[slot::RB] / 4.0 - 1.0) > 1e-9)
    return "1/A and R_B/I do not match R_B";
  if (std::fabs(norm3(s + slot::X) - 1.0) > 1e-9 || std::fabs(norm3(s + slot::Y) - 1.0) > 1e-9 ||
      std::fabs(dot3(s + slot::X, s + slot::Y)) > 1e-9)
    return "the frame x, y is not orthonormal";
  if (norm3(s + slot::TA) > pi + 1e-9 || norm3(s + slot::TB) > pi + 1e-9) return "an end rotation exceeds pi";
  return nullptr;
}

}    // namespace tbbm

#endif
