// SPDX-License-Identifier: GPL-2.0-only
// Unit tests of the stability-limit kernels of tbbm_timestep.h (no LAMMPS): build with
//   c++ -std=c++17 -O2 -I src_lammps tests/kernels/test_timestep_kernels.cpp
// Prints one line per failed check and "N passed, N failed" at the end.
#include "tbbm_beam.h"
#include "tbbm_timestep.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "check.h"

using namespace tbbm;


typedef std::vector<std::vector<double>> Mat;

// the 12 x 12 element of tbbm-model.md section 3 in local components (bond along x)
static Mat local_element(double ka, double kt, double k4, double k2, double L0)
{
  const double k6 = (k4 + k2) / L0, k12 = 2 * k6 / L0;
  const double Kaa[6][6] = {{ka, 0, 0, 0, 0, 0}, {0, k12, 0, 0, 0, k6}, {0, 0, k12, 0, -k6, 0},
                            {0, 0, 0, kt, 0, 0}, {0, 0, -k6, 0, k4, 0}, {0, k6, 0, 0, 0, k4}};
  const double Kab[6][6] = {{-ka, 0, 0, 0, 0, 0}, {0, -k12, 0, 0, 0, k6}, {0, 0, -k12, 0, -k6, 0},
                            {0, 0, 0, -kt, 0, 0}, {0, 0, k6, 0, k2, 0}, {0, -k6, 0, 0, 0, k2}};
  const double Kbb[6][6] = {{ka, 0, 0, 0, 0, 0}, {0, k12, 0, 0, 0, -k6}, {0, 0, k12, 0, k6, 0},
                            {0, 0, 0, kt, 0, 0}, {0, 0, k6, 0, k4, 0}, {0, -k6, 0, 0, 0, k4}};
  Mat K(12, std::vector<double>(12, 0.0));
  for (int r = 0; r < 6; r++)
    for (int c = 0; c < 6; c++) {
      K[r][c] = Kaa[r][c];
      K[r][6 + c] = Kab[r][c];
      K[6 + r][c] = Kab[c][r];
      K[6 + r][6 + c] = Kbb[r][c];
    }
  return K;
}

// the 12 x 12 matrix of bond_stiffness_apply (columns = responses to unit vectors)
static Mat applied_bond(const double *x, double ka, double kt, double k4, double k2, double L0)
{
  Mat K(12, std::vector<double>(12, 0.0));
  for (int col = 0; col < 12; col++) {
    double v[12] = {0}, ya[6] = {0}, yb[6] = {0};
    v[col] = 1.0;
    bond_stiffness_apply(x, ka, kt, k4, k2, L0, v, v + 3, v + 6, v + 9, ya, yb);
    for (int r = 0; r < 6; r++) {
      K[r][col] = ya[r];
      K[6 + r][col] = yb[r];
    }
  }
  return K;
}

static Mat applied_contact(const double *n, double Ra, double Rb, double Sn, double St)
{
  Mat K(12, std::vector<double>(12, 0.0));
  for (int col = 0; col < 12; col++) {
    double v[12] = {0}, ya[6] = {0}, yb[6] = {0};
    v[col] = 1.0;
    contact_stiffness_apply(n, Ra, Rb, Sn, St, v, v + 3, v + 6, v + 9, ya, yb);
    for (int r = 0; r < 6; r++) {
      K[r][col] = ya[r];
      K[6 + r][col] = yb[r];
    }
  }
  return K;
}

static double max_abs(const Mat &K)
{
  double m = 0.0;
  for (auto &row : K)
    for (double v : row) m = std::fmax(m, std::fabs(v));
  return m;
}

int main()
{
  // --- the bond element in global components equals T^T K_local T (any frame about x) ---
  {
    const double rb = 0.3375e-3, L0 = 1.5e-3;
    BeamStiffness k = beam_stiffness(3e9, 0.4, rb, L0, true);
    double x[3] = {0.3, -0.5, 0.81};
    const double nx = norm3(x);
    for (double &c : x) c /= nx;
    double y[3], z[3];
    beam_initial_y(x, y);
    cross3(x, y, z);
    const double R[3][3] = {{x[0], x[1], x[2]}, {y[0], y[1], y[2]}, {z[0], z[1], z[2]}};    // local = R global
    Mat Kl = local_element(k.ka, k.kt, k.k4, k.k2, L0);
    Mat Kg = applied_bond(x, k.ka, k.kt, k.k4, k.k2, L0);
    // T = blockdiag(R, R, R, R); Kg should be T^T Kl T
    double err = 0.0;
    for (int r = 0; r < 12; r++)
      for (int c = 0; c < 12; c++) {
        double sum = 0.0;
        for (int p = 0; p < 12; p++)
          for (int q = 0; q < 12; q++) {
            if (p / 3 != r / 3 || q / 3 != c / 3) continue;
            sum += R[p % 3][r % 3] * Kl[p][q] * R[q % 3][c % 3];
          }
        err = std::fmax(err, std::fabs(sum - Kg[r][c]));
      }
    close(err / max_abs(Kl), 0.0, 0.0, "bond element: global = T^T K_local T", 1e-14);
    double asym = 0.0;
    for (int r = 0; r < 12; r++)
      for (int c = 0; c < 12; c++) asym = std::fmax(asym, std::fabs(Kg[r][c] - Kg[c][r]));
    close(asym / max_abs(Kg), 0.0, 0.0, "bond element symmetric", 1e-15);

    // six rigid modes: translations and rotations about the centre of a
    for (int c = 0; c < 3; c++) {
      double v[12] = {0}, ya[6] = {0}, yb[6] = {0};
      v[c] = v[6 + c] = 1e-6;
      bond_stiffness_apply(x, k.ka, k.kt, k.k4, k.k2, L0, v, v + 3, v + 6, v + 9, ya, yb);
      double m = 0.0;
      for (int r = 0; r < 6; r++) m = std::fmax(m, std::fmax(std::fabs(ya[r]), std::fabs(yb[r])));
      close(m, 0.0, 0.0, "rigid translation gives no load", 1e-20 * k.ka);
    }
    for (int c = 0; c < 3; c++) {
      double alpha[3] = {0, 0, 0};
      alpha[c] = 1e-6;
      double v[12] = {0}, ya[6] = {0}, yb[6] = {0}, arm[3] = {L0 * x[0], L0 * x[1], L0 * x[2]}, ub[3];
      cross3(alpha, arm, ub);
      for (int d = 0; d < 3; d++) {
        v[3 + d] = v[9 + d] = alpha[d];
        v[6 + d] = ub[d];
      }
      bond_stiffness_apply(x, k.ka, k.kt, k.k4, k.k2, L0, v, v + 3, v + 6, v + 9, ya, yb);
      double fmax = 0.0, mmax = 0.0;
      for (int r = 0; r < 3; r++) {
        fmax = std::fmax(fmax, std::fmax(std::fabs(ya[r]), std::fabs(yb[r])));
        mmax = std::fmax(mmax, std::fmax(std::fabs(ya[3 + r]), std::fabs(yb[3 + r])));
      }
      close(fmax, 0.0, 0.0, "rigid rotation gives no force", 1e-12 * k.ka * 1e-6 * L0);
      close(mmax, 0.0, 0.0, "rigid rotation gives no moment", 1e-12 * k.k4 * 1e-6);
    }
  }

  // --- the contact element: symmetric, positive semi-definite, normal stiffness Sn ---
  {
    double n[3] = {0.6, 0.0, -0.8};
    const double Ra = 0.7e-3, Rb = 0.8e-3, Sn = 2.1e6, St = 1.8e6;
    Mat K = applied_contact(n, Ra, Rb, Sn, St);
    double asym = 0.0;
    for (int r = 0; r < 12; r++)
      for (int c = 0; c < 12; c++) asym = std::fmax(asym, std::fabs(K[r][c] - K[c][r]));
    close(asym / max_abs(K), 0.0, 0.0, "contact element symmetric", 1e-15);
    // v^T K v = Sn dn^2 + St |t|^2 for a random v
    double v[12];
    for (int k = 0; k < 12; k++) v[k] = hash_uniform(7, k) * (k % 6 < 3 ? 1e-6 : 1e-3);
    double ya[6] = {0}, yb[6] = {0};
    contact_stiffness_apply(n, Ra, Rb, Sn, St, v, v + 3, v + 6, v + 9, ya, yb);
    double quad = 0.0;
    for (int r = 0; r < 6; r++) quad += v[r] * ya[r] + v[6 + r] * yb[r];
    double du[3], w[3], t[3], wn[3];
    for (int c = 0; c < 3; c++) {
      du[c] = v[c] - v[6 + c];
      w[c] = Ra * v[3 + c] + Rb * v[9 + c];
    }
    cross3(w, n, wn);
    const double dn = dot3(du, n);
    for (int c = 0; c < 3; c++) t[c] = du[c] - dn * n[c] + wn[c];
    close(quad, Sn * dn * dn + St * dot3(t, t), 1e-13, "contact energy Sn dn^2 + St |t|^2");
    // a normal approach of a alone: force -Sn along n on ... y_a = Sn n
    double u[12] = {0}, za[6] = {0}, zb[6] = {0};
    for (int c = 0; c < 3; c++) u[c] = n[c];
    contact_stiffness_apply(n, Ra, Rb, Sn, St, u, u + 3, u + 6, u + 9, za, zb);
    close(dot3(za, n), Sn, 1e-14, "contact normal stiffness Sn");
    close(std::sqrt(dot3(za, za)), Sn, 1e-14, "no tangential load from a normal approach");
    // a wall (Rb = 0, side b fixed): spinning a about n gives no load
    double s[12] = {0}, sa[6] = {0}, sb[6] = {0};
    for (int c = 0; c < 3; c++) s[3 + c] = n[c];
    contact_stiffness_apply(n, Ra, 0.0, Sn, St, s, s + 3, s + 6, s + 9, sa, sb);
    double m = 0.0;
    for (int r = 0; r < 6; r++) m = std::fmax(m, std::fabs(sa[r]));
    close(m, 0.0, 0.0, "spin about the normal is free", 1e-9);
  }

  // --- tridiag_top: the (-1, 2, -1) matrix, eigenvalues 2 - 2 cos(k pi / (m + 1)) ---
  for (int m : {1, 2, 7, 50, 200, 300}) {
    std::vector<double> a(m, 2.0), b(m > 1 ? m - 1 : 0, -1.0);
    TridiagTop t = tridiag_top(a, b, m);
    const double h = PI / (m + 1);
    close(t.theta, 2.0 + 2.0 * std::cos(h), 1e-13, "tridiag_top eigenvalue");
    // eigenvector of the top eigenvalue: s_j ~ (-1)^j sin(j h), j = 1..m; |s_m| = sin(m h) / norm
    double norm = 0.0;
    for (int j = 1; j <= m; j++) norm += std::sin(j * h) * std::sin(j * h);
    close(std::fabs(t.last), std::sin(m * h) / std::sqrt(norm), 1e-3, "tridiag_top last component");
  }
  {
    // a diagonal matrix with a zero coupling: the largest diagonal value
    std::vector<double> a = {1.0, 5.0, 3.0}, b = {0.0, 0.0};
    TridiagTop t = tridiag_top(a, b, 3);
    close(t.theta, 5.0, 1e-14, "tridiag_top uncoupled");
    close(std::fabs(t.last), 0.0, 0.0, "tridiag_top uncoupled last component", 1e-6);
  }

  // --- hash_uniform: in [-1, 1), mean about 0, deterministic ---
  {
    double lo = 1.0, hi = -1.0, sum = 0.0;
    const int n = 100000;
    for (int i = 0; i < n; i++) {
      const double u = hash_uniform(i / 6 + 1, i % 6);
      lo = std::fmin(lo, u);
      hi = std::fmax(hi, u);
      sum += u;
    }
    check(lo >= -1.0 && hi < 1.0, "hash_uniform range", lo, hi);
    close(sum / n, 0.0, 0.0, "hash_uniform mean", 0.01);
    close(hash_uniform(42, 3), hash_uniform(42, 3), 0.0, "hash_uniform deterministic");
  }

  std::printf("%d passed, %d failed\n", npass, nfail);
  return nfail ? 1 : 0;
}
