// Timoshenko beam bond kernel (tbbm-model.md sections 1-5): stiffness, objective
// frame update ("Option B"), incremental end moments in chord form, loads on the
// particles, failure stresses and elastic energy.  Pure functions on a flat
// array of doubles per bond; no LAMMPS types.
//
// Conventions: a is the lower tag; d = r_b - r_a (minimum image); moments and the
// axial force are loads ON THE BEAM, stored as components in the co-rotating
// frame (x, y, z = x cross y); the particles receive the negatives.
#ifndef TBBM_BEAM_H
#define TBBM_BEAM_H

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
    MA = 9,        // moment on the beam at end a, local components (3)
    MB = 12,       // moment on the beam at end b, local components (3)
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
  for (int c = 0; c < 3; c++) s[slot::MA + c] = s[slot::MB + c] = 0.0;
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

struct BeamOptions {
  bool bending = true;     // false: no bending moments, hence no shear force (truss)
  bool twisting = true;    // false: no twisting moment
};

// One incremental step (section 2 and the chord form of section 3).
// d: current r_b - r_a; wa, wb: half-step angular velocities; dt: time step.
// Returns false when the axis turned by more than 90 degrees in one step
// (the bond flipped): the caller must break the bond.
// Written for speed: in the usual small-rotation regime it needs two square
// roots and one division, no trigonometry.
inline bool beam_update(double *s, const double *d, const double *wa, const double *wb, double dt,
                        const BeamOptions &opt)
{
  const double L = std::sqrt(dot3(d, d));
  if (!(L > 0.0)) return false;    // coincident centres (or NaN): treated as a flip
  const double invL = 1.0 / L;
  double x[3];
  scale3(invL, d, x);

  // 2. carry the old frame with the mean spin
  double spin[3];
  for (int c = 0; c < 3; c++) spin[c] = 0.5 * (wa[c] + wb[c]) * dt;
  double s1, s2;
  rodrigues_coefficients(spin, s1, s2);
  double x1[3], y1[3];
  rotate3_with(spin, s1, s2, s + slot::X, x1);
  rotate3_with(spin, s1, s2, s + slot::Y, y1);

  // 3. minimal rotation taking x1 onto x: axis k = x1 x x, |k| = sin, x1.x = cos;
  //    applied to y1 without trigonometry: R v = c v + k x v + k (k.v) / (1 + c)
  double k[3];
  cross3(x1, x, k);
  const double cs = dot3(x1, x);
  if (!(cs > 0.0)) return false;
  const double sn2 = dot3(k, k);
  double per_sine, inv_1pc;
  if (sn2 < 1e-8 * cs * cs) {
    // series in t = tan(angle), exact to round-off for angles below 1e-4
    const double t2 = sn2 / (cs * cs), e = 1.0 - cs;
    const double inv_c = 1.0 + e + e * e;
    per_sine = (1.0 - t2 * (1.0 / 3.0 - 0.2 * t2)) * inv_c;
    inv_1pc = 0.5 * (1.0 + 0.5 * e + 0.25 * e * e);
  } else {
    const double sn = std::sqrt(sn2);
    per_sine = std::atan2(sn, cs) / sn;
    inv_1pc = 1.0 / (1.0 + cs);
  }
  double tc[3];
  scale3(per_sine, k, tc);
  double y[3], ky[3];
  cross3(k, y1, ky);
  const double kdy = dot3(k, y1) * inv_1pc;
  for (int c = 0; c < 3; c++) y[c] = cs * y1[c] + ky[c] + kdy * k[c];
  // Gram-Schmidt; |y| differs from 1 by round-off only, so one Newton step from 1
  // replaces the square root and division
  axpy3(-dot3(y, x), x, y);
  scale3(1.5 - 0.5 * dot3(y, y), y, y);
  double z[3];
  cross3(x, y, z);

  // 4. deformational rotations of both ends, resolved in the new frame (Option B;
  //    resolving them in the mid-step frame was tried: it helps fast-tumbling
  //    clusters but makes the energy of a vibrating pair grow faster)
  double pa[3], pb[3];
  for (int c = 0; c < 3; c++) {
    const double h = 0.5 * (wa[c] - wb[c]) * dt;
    pa[c] = h - tc[c];
    pb[c] = -h - tc[c];
  }

  s[slot::N] = s[slot::KA] * (L - s[slot::L0]);
  if (opt.twisting) {
    const double dmt = s[slot::KT] * (dot3(pa, x) - dot3(pb, x));
    s[slot::MA] += dmt;
    s[slot::MB] -= dmt;
  }
  if (opt.bending) {
    const double pa_y = dot3(pa, y), pa_z = dot3(pa, z);
    const double pb_y = dot3(pb, y), pb_z = dot3(pb, z);
    const double k4 = s[slot::K4], k2 = s[slot::K2];
    s[slot::MA + 1] += k4 * pa_y + k2 * pb_y;
    s[slot::MA + 2] += k4 * pa_z + k2 * pb_z;
    s[slot::MB + 1] += k2 * pa_y + k4 * pb_y;
    s[slot::MB + 2] += k2 * pa_z + k4 * pb_z;
  }
  s[slot::LPREV] = L;
  copy3(x, s + slot::X);
  copy3(y, s + slot::Y);
  return true;
}

// Loads the bond applies to the particles, in global components (section 4, D3):
// f_a (f_b = -f_a), torques ta and tb.  Uses the state left by beam_update.
inline void beam_particle_loads(const double *s, double *fa, double *ta, double *tb)
{
  const double *x = s + slot::X;
  const double *y = s + slot::Y;
  double z[3];
  cross3(x, y, z);
  const double *ma = s + slot::MA;
  const double *mb = s + slot::MB;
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
inline double beam_shear_force(const double *s)
{
  const double sy = s[slot::MA + 1] + s[slot::MB + 1];
  const double sz = s[slot::MA + 2] + s[slot::MB + 2];
  return std::sqrt(sy * sy + sz * sz) / s[slot::LPREV];
}

// Larger bending moment magnitude of the two ends.
inline double beam_bending_moment(const double *s)
{
  const double ma2 = s[slot::MA + 1] * s[slot::MA + 1] + s[slot::MA + 2] * s[slot::MA + 2];
  const double mb2 = s[slot::MB + 1] * s[slot::MB + 1] + s[slot::MB + 2] * s[slot::MB + 2];
  return std::sqrt(ma2 > mb2 ? ma2 : mb2);
}

struct BeamStress {
  double tension, compression, shear;
};

// Maximum stresses of section 5 (eqs 25-27 with the member force N; cs = shear factor).
inline BeamStress beam_stress(const double *s, double cs)
{
  const double bend = s[slot::RB_I] * beam_bending_moment(s);
  const double axial = s[slot::N] * s[slot::INV_A];
  BeamStress st;
  st.tension = axial + bend > 0.0 ? axial + bend : 0.0;
  st.compression = bend - axial > 0.0 ? bend - axial : 0.0;
  st.shear = 0.5 * std::fabs(s[slot::MA]) * s[slot::RB_I] + cs * beam_shear_force(s) * s[slot::INV_A];
  return st;
}

// Failure decision: the mode of the largest stress/strength ratio if it reaches 1.
inline int beam_failure(const double *s, const BeamStress &st)
{
  if (st.tension < s[slot::STR_T] && st.shear < s[slot::STR_S] && st.compression < s[slot::STR_C])
    return INTACT;
  if (st.tension != st.tension || st.shear != st.shear) return BROKEN_FLIP;    // NaN: degenerate bond
  const double bt = st.tension / s[slot::STR_T];
  const double bs = st.shear / s[slot::STR_S];
  const double bc = st.compression / s[slot::STR_C];
  if (bt >= bs && bt >= bc) return BROKEN_TENSION;
  if (bs >= bc) return BROKEN_SHEAR;
  return BROKEN_COMPRESSION;
}

// Elastic energy stored in the bond (section 8g), from the stored loads.
inline double beam_energy(const double *s)
{
  double u = 0.0;
  if (s[slot::KA] > 0.0) u += 0.5 * s[slot::N] * s[slot::N] / s[slot::KA];
  if (s[slot::KT] > 0.0) u += 0.5 * s[slot::MA] * s[slot::MA] / s[slot::KT];
  const double k4 = s[slot::K4], k2 = s[slot::K2];
  const double det = k4 * k4 - k2 * k2;
  if (det > 0.0) {
    for (int c = 1; c < 3; c++) {
      const double a = s[slot::MA + c], b = s[slot::MB + c];
      u += (k4 * (a * a + b * b) - 2.0 * k2 * a * b) / (2.0 * det);
    }
  }
  return u;
}

}    // namespace tbbm

#endif
