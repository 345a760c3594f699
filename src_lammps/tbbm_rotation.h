// SPDX-License-Identifier: GPL-2.0-only
// Finite rotations for the total-rotation bond law (docs/model.md section 2b):
// unit quaternions, the exponential and logarithm maps between rotation vectors
// and quaternions, and the transposed inverse left Jacobian of SO(3).  Pure
// functions on double arrays; no LAMMPS types.
//
// Each map has a polynomial form (no branch, no trigonometry: what the batched
// kernel vectorises) that is exact to round-off inside a stated range, and an
// exact form that uses it there and trigonometry outside.
#ifndef TBBM_ROTATION_H
#define TBBM_ROTATION_H

#include "tbbm_vec.h"

#include <cmath>

namespace tbbm {

// Ranges of the polynomial forms (round-off accurate inside, see the terms kept).
constexpr double ROT_SERIES_A2 = 0.0625;     // |theta|^2 for exp and the Jacobian (|theta| < 0.25 rad)
constexpr double ROT_SERIES_T2 = 0.0165;     // tan^2(|theta| / 2) for log (|theta| < 0.255 rad)
constexpr double ROT_TINY_A2 = 1e-4;         // |theta|^2 for the three-term exp (|theta| < 0.01 rad)
// The batched kernel's narrower range, |theta| < 0.1 rad (bonds of the paper's impact stay
// below 0.03 rad; beyond, the scalar path takes over), where fewer terms suffice
// (BATCH_TERMS_* below: each dropped term is below 0.2 units in the last place)
constexpr double BATCH_ROT_A2 = 0.01;        // |theta|^2 (|theta| < 0.1 rad)
constexpr double BATCH_ROT_T2 = 0.0025;      // tan^2(|theta| / 2) (|theta| < 0.09997 rad)
constexpr int BATCH_TERMS_EXP = 5, BATCH_TERMS_LOG = 6, BATCH_TERMS_JACOBIAN = 5;

// c[0] + c[1] x + ... + c[K-1] x^(K-1) by Horner's rule, the first K of the N coefficients.
// Coefficients are constants, so this is multiplications and additions only (written as
// divisions, x / 12.0 would stay a division without -ffast-math).
template <int K, int N> inline double poly(double x, const double (&c)[N])
{
  static_assert(K >= 1 && K <= N, "poly: 1 <= K <= N terms");
  double p = c[K - 1];
  for (int k = K - 2; k >= 0; k--) p = c[k] + x * p;
  return p;
}

// cos(a/2) and sin(a/2)/a as polynomials in a^2; truncation < 3e-17 for a^2 < ROT_SERIES_A2
// with all K = 6 terms, < 3e-20 for a^2 < BATCH_ROT_A2 with 5.
template <int K = 6> inline double half_cos_series(double a2)
{
  static constexpr double c[] = {1.0, -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0};
  return poly<K>(0.25 * a2, c);
}
template <int K = 6> inline double half_sinc_series(double a2)
{
  static constexpr double c[] = {0.5, -0.5 / 6.0, 0.5 / 120.0, -0.5 / 5040.0, 0.5 / 362880.0, -0.5 / 39916800.0};
  return poly<K>(0.25 * a2, c);
}

// atan(t)/t as a polynomial in t^2; truncation < 1e-17 for t^2 < ROT_SERIES_T2 with all K = 11
// terms, < 2e-17 for t^2 < BATCH_ROT_T2 with 6.
template <int K = 11> inline double atanc_series(double t2)
{
  static constexpr double c[] = {1.0,       -1.0 / 3.0,  1.0 / 5.0,  -1.0 / 7.0,  1.0 / 9.0,  -1.0 / 11.0,
                                 1.0 / 13.0, -1.0 / 15.0, 1.0 / 17.0, -1.0 / 19.0, 1.0 / 21.0};
  return poly<K>(t2, c);
}

// f(a) = (1 - (a/2) cot(a/2)) / a^2 = sum |B_2n| a^(2n-2) / (2n)!, as a polynomial in
// a^2; relative truncation < 1e-17 for a^2 < ROT_SERIES_A2 with all K = 6 terms, < 1e-18
// for a^2 < BATCH_ROT_A2 with 5.
template <int K = 6> inline double jacobian_f_series(double a2)
{
  static constexpr double c[] = {1.0 / 12.0, 1.0 / 720.0, 1.0 / 30240.0, 1.0 / 1209600.0, 1.0 / 47900160.0,
                                 691.0 / 1307674368000.0};
  return poly<K>(a2, c);
}

inline double jacobian_f(double a2)
{
  if (a2 < BATCH_ROT_A2) return jacobian_f_series<BATCH_TERMS_JACOBIAN>(a2);
  if (a2 < ROT_SERIES_A2) return jacobian_f_series(a2);
  const double a = std::sqrt(a2), h = 0.5 * a;
  return (1.0 - h * std::cos(h) / std::sin(h)) / a2;
}

// q = (w, x, y, z) of the rotation by the rotation vector t, by the polynomials:
// valid for |t|^2 < ROT_SERIES_A2 (K = 6 terms), < BATCH_ROT_A2 (K = BATCH_TERMS_EXP).
template <int K = 6> inline void quat_exp_series(const double *t, double *q)
{
  const double a2 = dot3(t, t);
  const double s = half_sinc_series<K>(a2);
  q[0] = half_cos_series<K>(a2);
  q[1] = s * t[0];
  q[2] = s * t[1];
  q[3] = s * t[2];
}

// The same for a small rotation, |t|^2 < ROT_TINY_A2 (a step's increment): the
// next terms are below 2.2e-17.
inline void quat_exp_tiny(const double *t, double *q)
{
  const double a2 = dot3(t, t);
  const double s = 0.5 + a2 * (-1.0 / 48.0 + a2 * (1.0 / 3840.0));
  q[0] = 1.0 + a2 * (-0.125 + a2 * (1.0 / 384.0));
  q[1] = s * t[0];
  q[2] = s * t[1];
  q[3] = s * t[2];
}

// q = (w, x, y, z) of the rotation by the rotation vector t.
inline void quat_exp(const double *t, double *q)
{
  const double a2 = dot3(t, t);
  // the fewest terms that are exact to round-off at this angle (a step's increment: three)
  if (a2 < ROT_TINY_A2) {
    quat_exp_tiny(t, q);
    return;
  }
  if (a2 < BATCH_ROT_A2) {
    quat_exp_series<BATCH_TERMS_EXP>(t, q);
    return;
  }
  if (a2 < ROT_SERIES_A2) {
    quat_exp_series(t, q);
    return;
  }
  const double a = std::sqrt(a2);
  const double s = std::sin(0.5 * a) / a;
  q[0] = std::cos(0.5 * a);
  q[1] = s * t[0];
  q[2] = s * t[1];
  q[3] = s * t[2];
}

// Rotation vector of q by the polynomial: valid for q[0] > 0 and
// (q[1]^2 + q[2]^2 + q[3]^2) < ROT_SERIES_T2 q[0]^2 (K = 11 terms), < BATCH_ROT_T2 q[0]^2
// (K = BATCH_TERMS_LOG).  Independent of |q|.
template <int K = 11> inline void quat_log_series(const double *q, double *t)
{
  const double inv_w = 1.0 / q[0];
  const double r0 = q[1] * inv_w, r1 = q[2] * inv_w, r2 = q[3] * inv_w;
  const double scale = 2.0 * atanc_series<K>(r0 * r0 + r1 * r1 + r2 * r2);
  t[0] = scale * r0;
  t[1] = scale * r1;
  t[2] = scale * r2;
}

// asin(s)/s as a polynomial in s^2; truncation < 5e-18 for s^2 < BATCH_ROT_T2 with 6 terms.
template <int K = 6> inline double asinc_series(double s2)
{
  static constexpr double c[] = {1.0, 1.0 / 6.0, 3.0 / 40.0, 5.0 / 112.0, 35.0 / 1152.0, 63.0 / 2816.0};
  return poly<K>(s2, c);
}

// Rotation vector of a unit quaternion q (unit to round-off: a product of unit quaternions)
// by theta = 2 asin(|v|) v/|v|, v = (q[1], q[2], q[3]): no division, unlike quat_log_series,
// but a norm |q| = 1 + e scales the result by about 1 + e.  Valid for q[0] > 0 and
// |v|^2 < BATCH_ROT_T2 (K = BATCH_TERMS_LOG terms).
template <int K = BATCH_TERMS_LOG> inline void quat_log_unit_series(const double *q, double *t)
{
  const double scale = 2.0 * asinc_series<K>(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  t[0] = scale * q[1];
  t[1] = scale * q[2];
  t[2] = scale * q[3];
}

// Rotation vector of the quaternion q (any norm > 0: the result does not depend
// on it), the shortest one (angle in [0, pi]).
inline void quat_log(const double *q, double *t)
{
  const double s2 = q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (q[0] > 0.0 && s2 < BATCH_ROT_T2 * q[0] * q[0]) {
    quat_log_series<BATCH_TERMS_LOG>(q, t);
    return;
  }
  if (q[0] > 0.0 && s2 < ROT_SERIES_T2 * q[0] * q[0]) {
    quat_log_series(q, t);
    return;
  }
  const double sign = q[0] < 0.0 ? -1.0 : 1.0;
  const double s = std::sqrt(s2);
  const double scale = s > 0.0 ? sign * 2.0 * std::atan2(s, sign * q[0]) / s : 0.0;
  t[0] = scale * q[1];
  t[1] = scale * q[2];
  t[2] = scale * q[3];
}

// Rotation vector of a unit quaternion q (unit to round-off: a product of unit quaternions):
// inside the batch's range by asin, with no division, else quat_log.
inline void quat_log_unit(const double *q, double *t)
{
  const double s2 = q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (q[0] > 0.0 && s2 < BATCH_ROT_T2 * q[0] * q[0])
    quat_log_unit_series(q, t);
  else
    quat_log(q, t);
}

// out = a (x) b (Hamilton product; out may alias neither input)
inline void quat_mul(const double *a, const double *b, double *out)
{
  out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

// The images R(q) e1 and R(q) e2 of the first two axes under the unit quaternion q
// (the first two columns of its rotation matrix).
inline void quat_axis_x(const double *q, double *v)
{
  v[0] = 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]);
  v[1] = 2.0 * (q[1] * q[2] + q[0] * q[3]);
  v[2] = 2.0 * (q[1] * q[3] - q[0] * q[2]);
}
inline void quat_axis_y(const double *q, double *v)
{
  v[0] = 2.0 * (q[1] * q[2] - q[0] * q[3]);
  v[1] = 1.0 - 2.0 * (q[1] * q[1] + q[3] * q[3]);
  v[2] = 2.0 * (q[2] * q[3] + q[0] * q[1]);
}

// m = J_l(theta)^-T g = g + (1/2) theta x g + f theta x (theta x g): the moment
// whose work on a left increment of the rotation equals the change of the
// energy whose gradient in theta is g.
inline void inv_left_jacobian_t(const double *theta, double f, const double *g, double *m)
{
  double tg[3], ttg[3];
  cross3(theta, g, tg);
  cross3(theta, tg, ttg);
  for (int c = 0; c < 3; c++) m[c] = g[c] + 0.5 * tg[c] + f * ttg[c];
}

}    // namespace tbbm

#endif
