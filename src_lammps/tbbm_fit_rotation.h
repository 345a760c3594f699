// SPDX-License-Identifier: GPL-2.0-only
// A particle's rigid rotation from the directions of its bonds before and after
// the atoms were moved between runs (displace_atoms rotate, set): the rotation R
// that best takes each old bond direction u0 onto the new one u1, maximising
// sum u1 . (R u0), by Horn's closed form (J. Opt. Soc. Am. A 4 (1987) 629): the
// unit quaternion of R is the eigenvector of the largest eigenvalue of a
// symmetric 4x4 matrix built from S = sum u0 u1^T.  A turn about a single bond's
// axis cannot be seen from that bond; two bonds that are not parallel fix it.
// Pure functions on double arrays; no LAMMPS types.
#ifndef TBBM_FIT_ROTATION_H
#define TBBM_FIT_ROTATION_H

#include "tbbm_vec.h"

#include <cmath>

namespace tbbm {

// The sums one particle needs: S = sum u0 u1^T (row-major, S[3 r + c] = sum u0[r] u1[c])
// and M = sum u0 u0^T, the spread of its old directions.  Both ends of a bond add the
// same terms (the direction from the other end is -u0 -> -u1).
constexpr int FIT_WIDTH = 18;

inline void fit_add_bond(const double *u0, const double *u1, double *sums)
{
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) {
      sums[3 * r + c] += u0[r] * u1[c];
      sums[9 + 3 * r + c] += u0[r] * u0[c];
    }
}

// Eigenvalues (w, ascending) and eigenvectors (columns of v, v[N r + k] for the k-th) of
// the symmetric N x N matrix a (destroyed), by cyclic Jacobi rotations to round-off.
template <int N> inline void symmetric_eigen(double *a, double *w, double *v)
{
  for (int r = 0; r < N; r++)
    for (int c = 0; c < N; c++) v[N * r + c] = r == c ? 1.0 : 0.0;
  for (int sweep = 0; sweep < 50; sweep++) {
    double off = 0.0, diag = 0.0;
    for (int r = 0; r < N; r++) {
      diag += a[N * r + r] * a[N * r + r];
      for (int c = r + 1; c < N; c++) off += a[N * r + c] * a[N * r + c];
    }
    if (off <= 1e-32 * diag || off == 0.0) break;
    for (int p = 0; p < N; p++)
      for (int q = p + 1; q < N; q++) {
        const double apq = a[N * p + q];
        if (apq == 0.0) continue;
        const double theta = 0.5 * (a[N * q + q] - a[N * p + p]) / apq;
        const double t = (theta >= 0.0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < N; k++) {    // a <- a J (columns p, q)
          const double akp = a[N * k + p], akq = a[N * k + q];
          a[N * k + p] = c * akp - s * akq;
          a[N * k + q] = s * akp + c * akq;
        }
        for (int k = 0; k < N; k++) {    // a <- J^T a (rows p, q)
          const double apk = a[N * p + k], aqk = a[N * q + k];
          a[N * p + k] = c * apk - s * aqk;
          a[N * q + k] = s * apk + c * aqk;
        }
        for (int k = 0; k < N; k++) {
          const double vkp = v[N * k + p], vkq = v[N * k + q];
          v[N * k + p] = c * vkp - s * vkq;
          v[N * k + q] = s * vkp + c * vkq;
        }
      }
  }
  for (int k = 0; k < N; k++) w[k] = a[N * k + k];
  for (int i = 1; i < N; i++)    // insertion sort of the pairs, ascending
    for (int j = i; j > 0 && w[j] < w[j - 1]; j--) {
      const double t = w[j];
      w[j] = w[j - 1];
      w[j - 1] = t;
      for (int r = 0; r < N; r++) {
        const double x = v[N * r + j];
        v[N * r + j] = v[N * r + j - 1];
        v[N * r + j - 1] = x;
      }
    }
}

// Two bonds 10 degrees apart give a middle eigenvalue of M of (1 - cos 10) / (1 + cos 10)
// = 0.0077 of the largest: below that, the directions are taken as parallel.
constexpr double FIT_MIN_SPREAD = 0.0077;
// A turn is rigid when no direction is off the fitted turn by more than about 1e-6 rad:
// sum |u1 - R u0|^2 = 2 (n - lambda_max) <= n FIT_RIGID_TOL (lambda_max is known to
// about 1e-16 n, so this is 5000 times the round-off).
constexpr double FIT_RIGID_TOL = 1e-12;

enum FitResult : int {
  FIT_UNDETERMINED = 0,    // no two old directions 10 degrees apart: the turn about them is unknown
  FIT_DEFORMED = 1,        // the directions did not turn together: the neighbourhood deformed
  FIT_RIGID = 2            // q is the particle's turn
};

// The rotation (unit quaternion q = (w, x, y, z), w >= 0) that best takes the old
// directions onto the new ones, from the sums of fit_add_bond, and whether it is a rigid
// turn of them all.  q is the identity when the directions are undetermined.
inline FitResult fit_rotation(const double *sums, double *q)
{
  q[0] = 1.0;
  q[1] = q[2] = q[3] = 0.0;
  double m[9], mw[3], mv[9];
  for (int k = 0; k < 9; k++) m[k] = sums[9 + k];
  const double n_bonds = m[0] + m[4] + m[8];    // trace of sum u0 u0^T, |u0| = 1
  symmetric_eigen<3>(m, mw, mv);
  if (!(mw[2] > 0.0) || !(mw[1] >= FIT_MIN_SPREAD * mw[2])) return FIT_UNDETERMINED;
  const double *S = sums;
  const double xx = S[0], xy = S[1], xz = S[2], yx = S[3], yy = S[4], yz = S[5], zx = S[6], zy = S[7], zz = S[8];
  double n[16] = {xx + yy + zz, yz - zy,      zx - xz,       xy - yx,       //
                  yz - zy,      xx - yy - zz, xy + yx,       zx + xz,       //
                  zx - xz,      xy + yx,      -xx + yy - zz, yz + zy,       //
                  xy - yx,      zx + xz,      yz + zy,       -xx - yy + zz};
  double w[4], v[16];
  symmetric_eigen<4>(n, w, v);
  const double sign = v[4 * 0 + 3] >= 0.0 ? 1.0 : -1.0;
  double norm = 0.0;
  for (int r = 0; r < 4; r++) norm += v[4 * r + 3] * v[4 * r + 3];
  norm = sign / std::sqrt(norm);
  for (int r = 0; r < 4; r++) q[r] = v[4 * r + 3] * norm;
  return 2.0 * (n_bonds - w[3]) <= FIT_RIGID_TOL * n_bonds ? FIT_RIGID : FIT_DEFORMED;
}

// out = R(q) v for a unit quaternion q = (w, u): v + 2 w (u x v) + 2 u x (u x v).
inline void quat_rotate(const double *q, const double *v, double *out)
{
  const double *u = q + 1;
  double uv[3], uuv[3];
  cross3(u, v, uv);
  cross3(u, uv, uuv);
  for (int c = 0; c < 3; c++) out[c] = v[c] + 2.0 * (q[0] * uv[c] + uuv[c]);
}

// The turn of a bond whose ends turned by qa and qb (either may be unknown): their mean
// (the normalised sum, on the same hemisphere), the known one, or none (false).
inline bool bond_turn(const double *qa, bool a_known, const double *qb, bool b_known, double *q)
{
  if (!a_known && !b_known) return false;
  if (!(a_known && b_known)) {
    const double *k = a_known ? qa : qb;
    for (int c = 0; c < 4; c++) q[c] = k[c];
    return true;
  }
  const double sign = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3] >= 0.0 ? 1.0 : -1.0;
  double n = 0.0;
  for (int c = 0; c < 4; c++) {
    q[c] = qa[c] + sign * qb[c];
    n += q[c] * q[c];
  }
  n = 1.0 / std::sqrt(n);
  for (int c = 0; c < 4; c++) q[c] *= n;
  return true;
}

}    // namespace tbbm

#endif
