// SPDX-License-Identifier: GPL-2.0-only
// Small 3-vector helpers for the TBBM kernels: plain double[3], no LAMMPS types.
#ifndef TBBM_VEC_H
#define TBBM_VEC_H

#include <cmath>

namespace tbbm {

constexpr double PI = 3.14159265358979323846;

inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

inline double norm3(const double *a) { return std::sqrt(dot3(a, a)); }

inline void cross3(const double *a, const double *b, double *c)
{
  const double c0 = a[1] * b[2] - a[2] * b[1];
  const double c1 = a[2] * b[0] - a[0] * b[2];
  const double c2 = a[0] * b[1] - a[1] * b[0];
  c[0] = c0;
  c[1] = c1;
  c[2] = c2;
}

inline void copy3(const double *a, double *b)
{
  b[0] = a[0];
  b[1] = a[1];
  b[2] = a[2];
}

inline void scale3(double s, const double *a, double *b)
{
  b[0] = s * a[0];
  b[1] = s * a[1];
  b[2] = s * a[2];
}

// b += s * a
inline void axpy3(double s, const double *a, double *b)
{
  b[0] += s * a[0];
  b[1] += s * a[1];
  b[2] += s * a[2];
}

// Range of the series of rodrigues_series: |t|^2 < 1e-4 (a step's spin below 0.01 rad)
constexpr double RODRIGUES_SERIES_A2 = 1e-4;

// s1 and s2 of rodrigues_coefficients below by their series in a2 = |t|^2, exact
// to round-off (relative 6e-17) for a2 < RODRIGUES_SERIES_A2; constants as products: a
// division by a literal stays a division without -ffast-math
inline void rodrigues_series(double a2, double &s1, double &s2)
{
  s1 = 1.0 - a2 * (1.0 / 6.0) * (1.0 - a2 * (1.0 / 20.0) * (1.0 - a2 * (1.0 / 42.0)));
  s2 = 0.5 - a2 * (1.0 / 24.0) * (1.0 - a2 * (1.0 / 30.0) * (1.0 - a2 * (1.0 / 56.0)));
}

// Coefficients of the exact Rodrigues rotation by the rotation vector t (angle |t|):
//   v' = v + s1 (t x v) + s2 t x (t x v),  s1 = sin(a)/a,  s2 = (1 - cos a)/a^2.
// The series branch (|t| < 0.01, the usual case: omega dt is tiny) is exact to
// round-off and needs no trigonometry.
inline void rodrigues_coefficients(const double *t, double &s1, double &s2)
{
  const double a2 = dot3(t, t);
  if (a2 < RODRIGUES_SERIES_A2) {
    rodrigues_series(a2, s1, s2);
  } else {
    const double a = std::sqrt(a2);
    s1 = std::sin(a) / a;
    s2 = (1.0 - std::cos(a)) / a2;
  }
}

inline void rotate3_with(const double *t, double s1, double s2, const double *v, double *out)
{
  double tv[3], ttv[3];
  cross3(t, v, tv);
  cross3(t, tv, ttv);
  out[0] = v[0] + s1 * tv[0] + s2 * ttv[0];
  out[1] = v[1] + s1 * tv[1] + s2 * ttv[1];
  out[2] = v[2] + s1 * tv[2] + s2 * ttv[2];
}

// Rotate v by the rotation vector t.
inline void rotate3(const double *t, const double *v, double *out)
{
  double s1, s2;
  rodrigues_coefficients(t, s1, s2);
  rotate3_with(t, s1, s2, v, out);
}

// atan2(s, c) / s for s >= 0, c > 0: the angle per unit sine, by series when
// the angle is small (no atan2), else exactly.
inline double angle_over_sine(double s, double c)
{
  if (s < 1e-3 * c) {
    const double t = s / c, t2 = t * t;
    return (1.0 - t2 * (1.0 / 3.0 - t2 * (0.2 - t2 / 7.0))) / c;
  }
  return std::atan2(s, c) / s;
}

}    // namespace tbbm

#endif
