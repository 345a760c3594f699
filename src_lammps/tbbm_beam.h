// SPDX-License-Identifier: GPL-2.0-only
// Timoshenko beam bond kernel (docs/model.md sections 1-5 and 2b): stiffness,
// objective frame update ("Option B" frame), total deformational rotations of
// both ends, the hyperelastic end moments derived from them, loads on the
// particles, failure stresses and elastic energy.  Pure functions on a flat
// array of doubles per bond; no LAMMPS types.
//
// Conventions: a is the lower tag; d = r_b - r_a (minimum image); moments and the
// axial force are loads ON THE BEAM, in components of the co-rotating frame
// (x, y, z = x cross y); the particles receive the negatives.  The state holds
// each end's rotation relative to the frame as a rotation vector (frame
// components); the moments are a function of it, so the bond stores energy
// instead of pumping it (section 2b).
#ifndef TBBM_BEAM_H
#define TBBM_BEAM_H

// the bond law of this header: 2 = moments from total end rotations (section 2b)
#define TBBM_BOND_LAW 2

#include "tbbm_rotation.h"
#include "tbbm_vec.h"

#include <cmath>

namespace tbbm {

// Layout of one bond's doubles.
namespace slot {
  enum : int {
    L0 = 0,        // length at creation (stiffness frozen here, D2)
    LPREV = 1,     // length after the last update
    X = 2,         // frame axis x (3)
    Y = 5,         // frame axis y (3)
    N = 8,         // member (axial) force, tension positive
    TA = 9,        // total deformational rotation of end a, rotation vector, frame components (3)
    TB = 12,       // the same for end b (3)
    RB = 15,       // bond radius
    KA = 16,       // E A / L0
    KT = 17,       // G J / L0
    K4 = 18,       // (4+Phi) E I / (L0 (1+Phi))
    K2 = 19,       // (2-Phi) E I / (L0 (1+Phi))
    STR_C = 20,    // compressive strength
    STR_T = 21,    // tensile strength
    STR_S = 22,    // shear strength
    INV_A = 23,    // 1 / A  (A = pi R_B^2)
    RB_I = 24,     // R_B / I  (I = pi R_B^4 / 4)
    NVALUES = 25
  };
}

// Failure modes, also the stored bond state (0 = intact).
enum BondState : int { INTACT = 0, BROKEN_TENSION = 1, BROKEN_SHEAR = 2, BROKEN_COMPRESSION = 3, BROKEN_FLIP = 4 };

struct BeamStiffness {
  double ka, kt, k4, k2;
};

// Stiffness constants of section 1.  timoshenko = false gives Euler-Bernoulli (Phi = 0).
inline BeamStiffness beam_stiffness(double E, double nu, double RB, double L0, bool timoshenko)
{
  const double pi = 3.14159265358979323846;
  const double A = pi * RB * RB;
  const double I = 0.25 * pi * RB * RB * RB * RB;
  const double phi = timoshenko ? 20.0 * RB * RB * (1.0 + nu) / (3.0 * L0 * L0) : 0.0;
  const double EI = E * I;
  BeamStiffness k;
  k.ka = E * A / L0;
  k.kt = EI / ((1.0 + nu) * L0);
  k.k4 = (4.0 + phi) * EI / (L0 * (1.0 + phi));
  k.k2 = (2.0 - phi) * EI / (L0 * (1.0 + phi));
  return k;
}

// Deterministic initial y axis: the global axis least aligned with x, made orthogonal.
inline void beam_initial_y(const double *x, double *y)
{
  int best = 0;
  for (int c = 1; c < 3; c++)
    if (std::fabs(x[c]) < std::fabs(x[best])) best = c;
  double e[3] = {0.0, 0.0, 0.0};
  e[best] = 1.0;
  axpy3(-x[best], x, e);
  scale3(1.0 / norm3(e), e, y);
}

// Stress-free bond state from the current centre vector d (|d| must be > 0).
inline void beam_init(double *s, const double *d, double RB, const BeamStiffness &k, double str_c, double str_t,
                      double str_s)
{
  const double L = norm3(d);
  s[slot::L0] = L;
  s[slot::LPREV] = L;
  scale3(1.0 / L, d, s + slot::X);
  beam_initial_y(s + slot::X, s + slot::Y);
  s[slot::N] = 0.0;
  for (int c = 0; c < 3; c++) s[slot::TA + c] = s[slot::TB + c] = 0.0;
  s[slot::RB] = RB;
  s[slot::KA] = k.ka;
  s[slot::KT] = k.kt;
  s[slot::K4] = k.k4;
  s[slot::K2] = k.k2;
  s[slot::STR_C] = str_c;
  s[slot::STR_T] = str_t;
  s[slot::STR_S] = str_s;
  const double pi = 3.14159265358979323846;
  s[slot::INV_A] = 1.0 / (pi * RB * RB);
  s[slot::RB_I] = 4.0 / (pi * RB * RB * RB);
}

// Range of the batched kernel's minimal rotation: tan^2 of the chord rotation below 1e-4
// (0.01 rad per step).
constexpr double CHORD_SERIES_T2 = 1e-4;

// 1 / sqrt(2 (1 + cs)), the factor that makes (1 + cs, x1 x x) the unit quaternion of the
// minimal rotation taking x1 onto x (cs = x1.x), by its series in e = 1 - cs (no square root,
// no division): (1/2) (1 - e/2)^(-1/2) to e^3, exact to round-off for tan^2 < CHORD_SERIES_T2
// (e < 5e-5: the next term is below 1e-19).
inline double min_rotation_scale_series(double cs)
{
  const double e = 1.0 - cs;
  return 0.5 + e * (0.125 + e * (3.0 / 64.0 + e * (5.0 / 256.0)));
}

struct BeamOptions {
  bool bending = true;     // false: no bending moments, hence no shear force (truss)
  bool twisting = true;    // false: no twisting moment
};

// One step of the frame and of both ends' total rotations (sections 2 and 2b).
// d: current r_b - r_a; wa, wb: half-step angular velocities; dt: time step.
// Returns false when the axis turned by more than 90 degrees in one step
// (the bond flipped): the caller must break the bond.
//
// The frame's turn is worked in the old frame's components: the mean spin's rotation qs,
// then the minimal rotation qc taking the spun axis onto the new one, qR = qc qs, so that the
// new frame is F_old R(qR); an end's rotation D then becomes F_new^T Rot(w dt) F_old D =
// conj(qR) Rot(w' dt) D, w' = F_old^T w.  Exact for any rotation (the batched kernel,
// tbbm_beam_batch.h, is the same with polynomial maps for small ones).
inline bool beam_update(double *s, const double *d, const double *wa, const double *wb, double dt)
{
  const double L = std::sqrt(dot3(d, d));
  if (!(L > 0.0)) return false;    // coincident centres (or NaN): treated as a flip
  double x[3];
  scale3(1.0 / L, d, x);

  // the new axis and the ends' increments in old-frame components
  const double *ox = s + slot::X, *oy = s + slot::Y;
  double oz[3];
  cross3(ox, oy, oz);
  auto in_old = [&](const double *v, double sc, double *out) {
    out[0] = sc * dot3(ox, v);
    out[1] = sc * dot3(oy, v);
    out[2] = sc * dot3(oz, v);
  };
  double xo[3], va[3], vb[3];
  in_old(x, 1.0, xo);
  in_old(wa, dt, va);
  in_old(wb, dt, vb);

  // 2. the mean spin; 3. the minimal rotation x1 -> x, (1 + cos, x1 x x) / sqrt(2 (1 + cos))
  double spin[3], qs[4];
  for (int c = 0; c < 3; c++) spin[c] = 0.5 * (va[c] + vb[c]);
  quat_exp(spin, qs);
  double x1[3], k[3];
  quat_axis_x(qs, x1);
  const double cs = dot3(x1, xo);
  if (!(cs > 0.0)) return false;
  cross3(x1, xo, k);
  const double sn2 = dot3(k, k);
  const double r = sn2 < CHORD_SERIES_T2 * cs * cs ? min_rotation_scale_series(cs) : 1.0 / std::sqrt(2.0 * (1.0 + cs));
  const double qc[4] = {r * (1.0 + cs), r * k[0], r * k[1], r * k[2]};
  double qr[4];
  quat_mul(qc, qs, qr);

  // the new y = F_old R(qR) e2; Gram-Schmidt; |y| differs from 1 by round-off only, so one
  // Newton step from 1 replaces the square root and division
  double c2[3], y[3];
  quat_axis_y(qr, c2);
  for (int i = 0; i < 3; i++) y[i] = c2[0] * ox[i] + c2[1] * oy[i] + c2[2] * oz[i];
  axpy3(-dot3(y, x), x, y);
  scale3(1.5 - 0.5 * dot3(y, y), y, y);

  // 2b.1 D_e <- conj(qR) Rot(w_e' dt) D_e, composed exactly as quaternions
  const double qrc[4] = {qr[0], -qr[1], -qr[2], -qr[3]};
  const double *v_end[2] = {va, vb};
  for (int e = 0; e < 2; e++) {
    double *theta = s + (e ? slot::TB : slot::TA);
    double qw[4], qd[4], q1[4], q2[4];
    quat_exp(v_end[e], qw);
    quat_exp(theta, qd);
    quat_mul(qrc, qw, q1);
    quat_mul(q1, qd, q2);
    quat_log_unit(q2, theta);
  }

  s[slot::N] = s[slot::KA] * (L - s[slot::L0]);
  s[slot::LPREV] = L;
  copy3(x, s + slot::X);
  copy3(y, s + slot::Y);
  return true;
}

// Atoms moved between runs (set, displace_atoms, a bond file read onto other
// positions): the frame follows the new centre vector d by the minimal rotation
// and the ends' rotations keep their frame components, i.e. the particles turn
// with the chord (a rigid move of a bonded body leaves its bonds as they were; a
// turn about the bond axis cannot be seen from the positions).  Length and N
// follow d.  Returns false, changing nothing, when d is zero or turned by 90
// degrees or more (the first step then breaks the bond as flipped).
inline bool beam_follow_chord(double *s, const double *d)
{
  const double L = norm3(d);
  if (!(L > 0.0)) return false;
  double x[3];
  scale3(1.0 / L, d, x);
  const double *xp = s + slot::X;
  const double cs = dot3(xp, x);
  if (!(cs > 0.0)) return false;
  double k[3], ky[3], y[3];
  cross3(xp, x, k);
  const double *yp = s + slot::Y;
  cross3(k, yp, ky);
  const double kdy = dot3(k, yp) / (1.0 + cs);
  for (int c = 0; c < 3; c++) y[c] = cs * yp[c] + ky[c] + kdy * k[c];
  axpy3(-dot3(y, x), x, y);
  scale3(1.0 / norm3(y), y, y);
  s[slot::LPREV] = L;
  s[slot::N] = s[slot::KA] * (L - s[slot::L0]);
  copy3(x, s + slot::X);
  copy3(y, s + slot::Y);
  return true;
}

// Steps 3-5 of section 2b: g = K theta with the chord-form constants (kt, k4, k2; zero for a
// switched-off load), the moments through the transposed inverse left Jacobian (fa, fb =
// f(|theta|^2) of each end, by jacobian_f or its series), the axial mean removed so that the
// net torque vanishes.  One code for the scalar and the batched step.
inline void end_moments(const double *ta, const double *tb, double kt, double k4, double k2, double fa, double fb,
                        double *ma, double *mb)
{
  double ga[3], gb[3];
  ga[0] = kt * (ta[0] - tb[0]);
  gb[0] = -ga[0];
#pragma GCC unroll 2
  for (int c = 1; c < 3; c++) {
    ga[c] = k4 * ta[c] + k2 * tb[c];
    gb[c] = k2 * ta[c] + k4 * tb[c];
  }
  inv_left_jacobian_t(ta, fa, ga, ma);
  inv_left_jacobian_t(tb, fb, gb, mb);
  const double mean = 0.5 * (ma[0] + mb[0]);
  ma[0] -= mean;
  mb[0] -= mean;
}

// End moments on the beam, frame components, from the stored rotations.
inline void beam_moments(const double *s, const BeamOptions &opt, double *ma, double *mb)
{
  const double *ta = s + slot::TA, *tb = s + slot::TB;
  end_moments(ta, tb, opt.twisting ? s[slot::KT] : 0.0, opt.bending ? s[slot::K4] : 0.0,
              opt.bending ? s[slot::K2] : 0.0, jacobian_f(dot3(ta, ta)), jacobian_f(dot3(tb, tb)), ma, mb);
}

// Loads the bond applies to the particles, in global components (section 4, D3):
// f_a (f_b = -f_a), torques ta and tb.  Uses the frame and length left by
// beam_update and the end moments of beam_moments.
inline void beam_particle_loads(const double *s, const double *ma, const double *mb, double *fa, double *ta,
                                double *tb)
{
  const double *x = s + slot::X;
  const double *y = s + slot::Y;
  double z[3];
  cross3(x, y, z);
  const double invL = 1.0 / s[slot::LPREV];
  // load on the beam at a: F_a = -N x + (M_a + M_b) x x / L, local (-N, Sz/L, -Sy/L)
  const double fay = (ma[2] + mb[2]) * invL;
  const double faz = -(ma[1] + mb[1]) * invL;
  const double n = s[slot::N];
  for (int c = 0; c < 3; c++) {
    fa[c] = n * x[c] - fay * y[c] - faz * z[c];
    ta[c] = -(ma[0] * x[c] + ma[1] * y[c] + ma[2] * z[c]);
    tb[c] = -(mb[0] * x[c] + mb[1] * y[c] + mb[2] * z[c]);
  }
}

// Magnitude of the shear force |F_perp| from moment equilibrium at the current length.
inline double beam_shear_force(const double *s, const double *ma, const double *mb)
{
  const double sy = ma[1] + mb[1];
  const double sz = ma[2] + mb[2];
  return std::sqrt(sy * sy + sz * sz) / s[slot::LPREV];
}

// Larger bending moment magnitude of the two ends.
inline double beam_bending_moment(const double *ma, const double *mb)
{
  const double ma2 = ma[1] * ma[1] + ma[2] * ma[2];
  const double mb2 = mb[1] * mb[1] + mb[2] * mb[2];
  return std::sqrt(ma2 > mb2 ? ma2 : mb2);
}

struct BeamStress {
  double tension, compression, shear;
};

// Maximum stresses of section 5 (eqs 25-27 with the member force N; cs = shear factor).
inline BeamStress beam_stress(const double *s, const double *ma, const double *mb, double cs)
{
  const double bend = s[slot::RB_I] * beam_bending_moment(ma, mb);
  const double axial = s[slot::N] * s[slot::INV_A];
  BeamStress st;
  st.tension = axial + bend > 0.0 ? axial + bend : 0.0;
  st.compression = bend - axial > 0.0 ? bend - axial : 0.0;
  st.shear = 0.5 * std::fabs(ma[0]) * s[slot::RB_I] + cs * beam_shear_force(s, ma, mb) * s[slot::INV_A];
  return st;
}

// Failure decision from the three stresses and strengths (all strengths > 0):
// INTACT below all three, else the mode of the largest stress/strength ratio
// (ties: tension, then shear).  The ratios are compared cross-multiplied, with
// no division, and combined by selects, with no branch, so that the batched kernel
// computes the same decision in its vector loop (T = double there: see beam_step_batch).
template <class T = int>
inline T failure_mode(double tension, double shear, double compression, double str_t, double str_s, double str_c)
{
  const bool broken = (tension >= str_t) | (shear >= str_s) | (compression >= str_c);
  // bt >= bs and bt >= bc, bs >= bc (b = stress / strength)
  const bool tension_first = (tension * str_s >= shear * str_t) & (tension * str_c >= compression * str_t);
  const bool shear_over_c = shear * str_c >= compression * str_s;
  const T shear_or_c = shear_over_c ? T(BROKEN_SHEAR) : T(BROKEN_COMPRESSION);
  const T which = tension_first ? T(BROKEN_TENSION) : shear_or_c;
  return broken ? which : T(INTACT);
}

// Failure decision of the scalar path: failure_mode, and BROKEN_FLIP for NaN
// stresses (a degenerate bond).
inline int beam_failure(const double *s, const BeamStress &st)
{
  if (st.tension != st.tension || st.shear != st.shear) return BROKEN_FLIP;    // NaN: degenerate bond
  return failure_mode(st.tension, st.shear, st.compression, s[slot::STR_T], s[slot::STR_S], s[slot::STR_C]);
}

// Elastic energy stored in the bond, U = N^2 / 2 k_a + theta^T K theta / 2 (section 2b).
inline double beam_energy(const double *s, const BeamOptions &opt)
{
  double u = s[slot::KA] > 0.0 ? 0.5 * s[slot::N] * s[slot::N] / s[slot::KA] : 0.0;
  const double *ta = s + slot::TA, *tb = s + slot::TB;
  if (opt.twisting) {
    const double twist = ta[0] - tb[0];
    u += 0.5 * s[slot::KT] * twist * twist;
  }
  if (opt.bending)
    for (int c = 1; c < 3; c++)
      u += 0.5 * s[slot::K4] * (ta[c] * ta[c] + tb[c] * tb[c]) + s[slot::K2] * ta[c] * tb[c];
  return u;
}

}    // namespace tbbm

#endif
