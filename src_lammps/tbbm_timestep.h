// SPDX-License-Identifier: GPL-2.0-only
// Time-step limits (docs/model.md section 7).  Pure functions, no LAMMPS types.
//
// * eqs 18-21: the Rayleigh step of the smallest particle and the single-mass bond
//   step 2 sqrt(m_min / K_b,max), the paper's rule;
// * the linear stability limit 2 / omega_max of velocity Verlet, omega_max^2 the
//   largest eigenvalue of M^-1/2 K M^-1/2 with K assembled from the intact bonds'
//   12 x 12 Timoshenko element (section 3) and the contacts' Hertz-Mindlin tangent
//   stiffness, M the lumped masses (m; 0.4 m R^2).  The products K v are applied
//   element by element (bond_stiffness_apply, contact_stiffness_apply, the contacts'
//   stiffness from ContactLaw, tbbm_contact.h) and the largest eigenvalue is found by Lanczos
//   (tridiagonal helpers below).
#ifndef TBBM_TIMESTEP_H
#define TBBM_TIMESTEP_H

#include "tbbm_hash.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace tbbm {

// Rayleigh wave step of a sphere of radius R, density rho, shear modulus G, Poisson nu (eq 19).
inline double rayleigh_step(double R, double rho, double G, double nu)
{
  const double pi = 3.14159265358979323846;
  return pi * R * std::sqrt(rho / G) / (0.1631 * nu + 0.8766);
}

// Bond step 2 sqrt(m / k) of a mass on a grounded spring of stiffness k (eq 20, with the
// lambda^2 correction implicit in k = E pi R_B^2 / L0).
inline double spring_step(double m, double k) { return 2.0 * std::sqrt(m / k); }

// y += K_e v for one bond, in global components.  x: unit axis from a to b; ka, kt, k4, k2:
// the stored stiffness constants; L0: length at creation (k6 = (k4 + k2) / L0,
// k12 = 2 k6 / L0).  v = (ua, ta, ub, tb): displacements and rotations of the two ends;
// ya, yb: 6 values each (force, then moment) to add to.  With P = x x^T, Q = I - P and
// X v = x cross v this is the element of section 3:
//   y_ua = (ka P + k12 Q)(ua - ub) - k6 X (ta + tb),     y_ub = -y_ua,
//   y_ta = k6 X (ua - ub) + kt P (ta - tb) + Q (k4 ta + k2 tb),
//   y_tb = k6 X (ua - ub) - kt P (ta - tb) + Q (k2 ta + k4 tb).
inline void bond_stiffness_apply(const double *x, double ka, double kt, double k4, double k2, double L0,
                                 const double *ua, const double *ta, const double *ub, const double *tb,
                                 double *ya, double *yb)
{
  const double k6 = (k4 + k2) / L0, k12 = 2.0 * k6 / L0;
  double du[3], st[3], dt[3], qa[3], qb[3];
  for (int c = 0; c < 3; c++) {
    du[c] = ua[c] - ub[c];
    st[c] = ta[c] + tb[c];
    dt[c] = ta[c] - tb[c];
  }
  const double pdu = x[0] * du[0] + x[1] * du[1] + x[2] * du[2];
  const double pdt = x[0] * dt[0] + x[1] * dt[1] + x[2] * dt[2];
  const double pta = x[0] * ta[0] + x[1] * ta[1] + x[2] * ta[2];
  const double ptb = x[0] * tb[0] + x[1] * tb[1] + x[2] * tb[2];
  for (int c = 0; c < 3; c++) {
    qa[c] = ta[c] - pta * x[c];
    qb[c] = tb[c] - ptb * x[c];
  }
  const double xdu[3] = {x[1] * du[2] - x[2] * du[1], x[2] * du[0] - x[0] * du[2], x[0] * du[1] - x[1] * du[0]};
  const double xst[3] = {x[1] * st[2] - x[2] * st[1], x[2] * st[0] - x[0] * st[2], x[0] * st[1] - x[1] * st[0]};
  for (int c = 0; c < 3; c++) {
    const double fu = ka * pdu * x[c] + k12 * (du[c] - pdu * x[c]) - k6 * xst[c];
    ya[c] += fu;
    yb[c] -= fu;
    ya[3 + c] += k6 * xdu[c] + kt * pdt * x[c] + k4 * qa[c] + k2 * qb[c];
    yb[3 + c] += k6 * xdu[c] - kt * pdt * x[c] + k2 * qa[c] + k4 * qb[c];
  }
}

// The same for a bond with an axial stiffness only (law truss; the beam with bending and
// twisting off): y_ua = ka P (ua - ub), y_ub = -y_ua, the rotations untouched.
inline void axial_stiffness_apply(const double *x, double ka, const double *ua, const double *ub, double *ya,
                                  double *yb)
{
  const double f = ka * (x[0] * (ua[0] - ub[0]) + x[1] * (ua[1] - ub[1]) + x[2] * (ua[2] - ub[2]));
  for (int c = 0; c < 3; c++) {
    ya[c] += f * x[c];
    yb[c] -= f * x[c];
  }
}

// y += K_c v for one Hertz-Mindlin contact (section 6): normal tangent stiffness Sn =
// 2 E* sqrt(R* delta) along n (unit, a to b), tangential spring St = 8 G* sqrt(R* delta)
// at the contact point, whose displacement relative to b is
//   t = Q (ua - ub) + (Ra ta + Rb tb) x n;
// the energy is Sn (n.(ua - ub))^2 / 2 + St |t|^2 / 2.  Rb = 0 with ub = tb = 0 is a wall.
inline void contact_stiffness_apply(const double *n, double Ra, double Rb, double Sn, double St,
                                    const double *ua, const double *ta, const double *ub, const double *tb,
                                    double *ya, double *yb)
{
  double du[3], w[3];
  for (int c = 0; c < 3; c++) {
    du[c] = ua[c] - ub[c];
    w[c] = Ra * ta[c] + Rb * tb[c];
  }
  const double dn = n[0] * du[0] + n[1] * du[1] + n[2] * du[2];
  const double wn[3] = {w[1] * n[2] - w[2] * n[1], w[2] * n[0] - w[0] * n[2], w[0] * n[1] - w[1] * n[0]};
  double t[3];
  for (int c = 0; c < 3; c++) t[c] = du[c] - dn * n[c] + wn[c];
  const double nt[3] = {n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]};
  for (int c = 0; c < 3; c++) {
    const double fu = Sn * dn * n[c] + St * t[c];
    ya[c] += fu;
    yb[c] -= fu;
    ya[3 + c] += St * Ra * nt[c];
    yb[3 + c] += St * Rb * nt[c];
  }
}

// One contact of the estimate: local atom i is side a; j is the partner's local or ghost index,
// or -1 for a wall (Rb = 0, ub = tb = 0); n the unit normal from a to b.
struct ContactElement {
  int i, j;
  double n[3], Ra, Rb, Sn, St;
};

// The largest eigenvalue of one element's mass-scaled stiffness M_e^-1/2 K_e M_e^-1/2, which does
// not depend on the element's direction.  An atom's elements' values summed bound omega_max^2
// from above (v^T A v = sum_e v_e^T A_e v_e <= sum_e lambda_e |v_e|^2, and each atom's part of v
// is in all its elements): the guard's cheap screen.
// Bond (a, b; inverse masses im and inertias ii): axial ka (im_a + im_b), torsion kt (ii_a + ii_b),
// and per bending plane, on (u_a, t_a, u_b, t_b), the rank-2 block (k4 + k2)/2 g g^T +
// (k4 - k2)/2 h h^T with g = (2/L0, 1, -2/L0, 1), h = (0, 1, 0, -1) (k6 = (k4 + k2) / L0,
// k12 = 2 k6 / L0), whose top eigenvalue is that of its 2 x 2 Gram form.
inline double bond_element_top(double ka, double kt, double k4, double k2, double L0, double im_a, double ii_a,
                               double im_b, double ii_b)
{
  const double sm = im_a + im_b, si = ii_a + ii_b, di = ii_a - ii_b;
  const double al = 0.5 * (k4 + k2), be = 0.5 * (k4 - k2);
  const double a = al * (4.0 / (L0 * L0) * sm + si), c = be * si, bb = al * be * di * di;
  const double bend = 0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + bb);
  return std::fmax(std::fmax(ka * sm, kt * si), bend);
}

// Contact (contact_stiffness_apply): the normal row and the two tangential rows are orthogonal,
// with |.|^2 = sm = 1/ma + 1/mb and sm + sr, sr = Ra^2/Ia + Rb^2/Ib (a wall adds 0 to both).
inline double contact_element_top(double Sn, double St, double sm, double sr)
{
  return std::fmax(Sn * sm, St * (sm + sr));
}

// A deterministic number in [-1, 1) from (id, k): the Lanczos start vector depends on the
// atom IDs only, so the estimate does not depend on the number of ranks.
inline double hash_uniform(std::uint64_t id, std::uint64_t k)
{
  const std::uint64_t z = mix64(id * 0x9E3779B97F4A7C15ULL + (k + 1) * 0xBF58476D1CE4E5B9ULL);
  return (double) (z >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

// Largest eigenvalue of the symmetric tridiagonal matrix with diagonal a[0..m-1] and
// off-diagonal b[0..m-2] (Sturm bisection, to round-off), and the last component of its
// unit eigenvector (inverse iteration with a shift just above it, where sigma I - T is
// positive definite and the plain tridiagonal solve is stable).
struct TridiagTop {
  double theta, last;
};

inline TridiagTop tridiag_top(const std::vector<double> &a, const std::vector<double> &b, int m)
{
  double lo = a[0], hi = a[0];
  for (int i = 0; i < m; i++) {
    const double r = (i > 0 ? std::fabs(b[i - 1]) : 0.0) + (i < m - 1 ? std::fabs(b[i]) : 0.0);
    lo = std::fmin(lo, a[i] - r);
    hi = std::fmax(hi, a[i] + r);
  }
  const double scale = std::fmax(std::fabs(lo), std::fabs(hi));
  if (!(scale > 0.0)) return {0.0, 1.0};
  // number of eigenvalues > s: the count of negative pivots of LDL^T of (s I - T)
  auto above = [&](double s) {
    int count = 0;
    double d = 1.0;
    for (int i = 0; i < m; i++) {
      const double bb = i > 0 ? b[i - 1] * b[i - 1] : 0.0;
      d = (s - a[i]) - (i > 0 ? bb / d : 0.0);
      if (d == 0.0) d = -1e-300 * scale;
      if (d < 0.0) count++;
    }
    return count;
  };
  for (int it = 0; it < 200 && hi - lo > 1e-15 * scale; it++) {
    const double mid = 0.5 * (lo + hi);
    if (above(mid) >= 1)
      lo = mid;
    else
      hi = mid;
  }
  const double theta = hi;
  // inverse iteration: (sigma I - T) s = s_old, sigma slightly above theta
  const double sigma = theta + 1e-10 * scale;
  std::vector<double> s(m, 1.0), c(m), d(m);
  for (int pass = 0; pass < 3; pass++) {
    // Thomas algorithm on (sigma I - T): diagonal sigma - a, off-diagonal -b
    d[0] = sigma - a[0];
    c[0] = s[0];
    for (int i = 1; i < m; i++) {
      const double l = -b[i - 1] / d[i - 1];
      d[i] = sigma - a[i] + l * b[i - 1];
      c[i] = s[i] - l * c[i - 1];
    }
    s[m - 1] = c[m - 1] / d[m - 1];
    for (int i = m - 2; i >= 0; i--) s[i] = (c[i] + b[i] * s[i + 1]) / d[i];
    double norm = 0.0;
    for (int i = 0; i < m; i++) norm = std::fmax(norm, std::fabs(s[i]));
    for (int i = 0; i < m; i++) s[i] /= norm;
  }
  double n2 = 0.0;
  for (int i = 0; i < m; i++) n2 += s[i] * s[i];
  return {theta, s[m - 1] / std::sqrt(n2)};
}

}    // namespace tbbm

#endif
