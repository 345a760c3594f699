// SPDX-License-Identifier: GPL-2.0-only
// Unit tests of tbbm_fit_rotation.h (no LAMMPS): the rotation fitted to a particle's bond
// directions before and after a rigid turn is that turn, for random turns and bond sets;
// parallel directions are refused; the Jacobi eigensolver against a known spectrum.
#include "tbbm_fit_rotation.h"
#include "tbbm_rotation.h"

#include <random>

#include "check.h"

using namespace tbbm;

static void random_unit(std::mt19937_64 &rng, double *u)
{
  std::normal_distribution<double> g;
  for (int c = 0; c < 3; c++) u[c] = g(rng);
  scale3(1.0 / norm3(u), u, u);
}

int main()
{
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(0.0, PI);
  // random turns up to 180 degrees, of 2 to 12 bonds: the fit gives the turn to round-off
  double worst = 0.0;
  for (int trial = 0; trial < 2000; trial++) {
    double axis[3], t[3];
    random_unit(rng, axis);
    scale3(angle(rng), axis, t);
    const int nb = 2 + trial % 11;
    double sums[FIT_WIDTH] = {0.0}, u0[12][3];
    for (int b = 0; b < nb; b++) {
      double u1[3];
      // (the first two at least 15 degrees apart, so that they determine the turn)
      do random_unit(rng, u0[b]);
      while (b == 1 && std::fabs(dot3(u0[0], u0[1])) > std::cos(15.0 * PI / 180.0));
      rotate3(t, u0[b], u1);
      fit_add_bond(u0[b], u1, sums);
    }
    double q[4], tq[3];
    const FitResult ok = fit_rotation(sums, q);
    check(ok == FIT_RIGID, "two random directions determine the turn", ok, FIT_RIGID);
    quat_log(q, tq);
    for (int b = 0; b < nb; b++) {
      double want[3], got[3];
      rotate3(t, u0[b], want);
      rotate3(tq, u0[b], got);
      for (int c = 0; c < 3; c++) worst = std::fmax(worst, std::fabs(got[c] - want[c]));
    }
    // the turn about the first bond: rotate a vector normal to it as well
    double n[3], want[3], got[3];
    cross3(u0[0], u0[1], n);
    scale3(1.0 / norm3(n), n, n);
    rotate3(t, n, want);
    rotate3(tq, n, got);
    for (int c = 0; c < 3; c++) worst = std::fmax(worst, std::fabs(got[c] - want[c]));
  }
  close(worst, 0.0, 0.0, "largest error of the fitted turn over 2000 trials", 1e-13);
  std::printf("fitted turn: largest error %.3g\n", worst);

  // the identity for directions that did not move
  {
    double sums[FIT_WIDTH] = {0.0}, u[3][3] = {{1, 0, 0}, {0, 1, 0}, {0.6, 0.8, 0}}, q[4];
    for (auto &d : u) fit_add_bond(d, d, sums);
    fit_rotation(sums, q);
    close(q[0], 1.0, 0.0, "unmoved: w", 1e-15);
    close(std::fabs(q[1]) + std::fabs(q[2]) + std::fabs(q[3]), 0.0, 0.0, "unmoved: x, y, z", 1e-15);
  }
  // one bond, two parallel (antiparallel) bonds, bonds 5 degrees apart: undetermined
  {
    const double a = 5.0 * PI / 180.0;
    double u[3][3] = {{1, 0, 0}, {-1, 0, 0}, {std::cos(a), std::sin(a), 0}}, q[4];
    double one[FIT_WIDTH] = {0.0}, two[FIT_WIDTH] = {0.0}, five[FIT_WIDTH] = {0.0}, none[FIT_WIDTH] = {0.0};
    fit_add_bond(u[0], u[0], one);
    fit_add_bond(u[0], u[0], two);
    fit_add_bond(u[1], u[1], two);
    fit_add_bond(u[0], u[0], five);
    fit_add_bond(u[2], u[2], five);
    check(fit_rotation(one, q) == FIT_UNDETERMINED, "one bond: undetermined", 1, 0);
    check(fit_rotation(two, q) == FIT_UNDETERMINED, "two antiparallel bonds: undetermined", 1, 0);
    check(fit_rotation(five, q) == FIT_UNDETERMINED, "two bonds 5 degrees apart: undetermined", 1, 0);
    check(fit_rotation(none, q) == FIT_UNDETERMINED, "no bond: undetermined", 1, 0);
    check(q[0] == 1.0 && q[1] == 0.0, "undetermined: identity", q[0], 1.0);
    const double b = 15.0 * PI / 180.0;
    double v[3] = {std::cos(b), std::sin(b), 0}, fifteen[FIT_WIDTH] = {0.0};
    fit_add_bond(u[0], u[0], fifteen);
    fit_add_bond(v, v, fifteen);
    check(fit_rotation(fifteen, q) == FIT_RIGID, "two bonds 15 degrees apart: determined", 0, 1);
    // one of three bonds turned 1e-5 rad more than the others: deformed; 1e-8: rigid
    for (double extra : {1e-5, 1e-8}) {
      double t[3] = {0.1, -0.3, 0.2}, sums[FIT_WIDTH] = {0.0}, w[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0.6, 0.8}};
      for (int b = 0; b < 3; b++) {
        double u1[3], tb[3] = {t[0], t[1], t[2] + (b == 2 ? extra : 0.0)};
        rotate3(tb, w[b], u1);
        fit_add_bond(w[b], u1, sums);
      }
      const FitResult got = fit_rotation(sums, q);
      check(got == (extra > 1e-6 ? FIT_DEFORMED : FIT_RIGID), "deformed or rigid by the residual", got, extra);
    }
  }
  // the eigensolver: Q diag(1, 2, 3, 4) Q^T
  {
    double qv[4] = {0.5, -0.5, 0.5, 0.5}, a[16], w[4], v[16];
    const double lam[4] = {3.0, -1.0, 4.0, 2.0};
    // a Householder reflection H = I - 2 h h^T (orthogonal, symmetric) as Q
    double h[16];
    for (int r = 0; r < 4; r++)
      for (int c = 0; c < 4; c++) h[4 * r + c] = (r == c) - 2.0 * qv[r] * qv[c];
    for (int r = 0; r < 4; r++)
      for (int c = 0; c < 4; c++) {
        a[4 * r + c] = 0.0;
        for (int k = 0; k < 4; k++) a[4 * r + c] += h[4 * r + k] * lam[k] * h[4 * c + k];
      }
    symmetric_eigen<4>(a, w, v);
    const double sorted[4] = {-1.0, 2.0, 3.0, 4.0};
    for (int k = 0; k < 4; k++) close(w[k], sorted[k], 1e-14, "eigenvalue", 1e-14);
    // eigenvector of 4 is column 2 of h (up to sign)
    double dot = 0.0;
    for (int r = 0; r < 4; r++) dot += v[4 * r + 3] * h[4 * r + 2];
    close(std::fabs(dot), 1.0, 1e-14, "eigenvector of the largest eigenvalue");
  }
  std::printf("%d passed, %d failed\n", npass, nfail);
  return nfail ? 1 : 0;
}
