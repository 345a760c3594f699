// SPDX-License-Identifier: GPL-2.0-only
// Unit tests of the stability-limit kernels of tbbm_timestep.h (no LAMMPS): build with
//   c++ -std=c++17 -O2 -I src_lammps tests/kernels/test_timestep_kernels.cpp
// Prints one line per failed check and "N passed, N failed" at the end.
#include "tbbm_beam.h"
#include "tbbm_contact.h"
#include "tbbm_timestep.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "check.h"

using namespace tbbm;


typedef std::vector<std::vector<double>> Mat;

// the 12 x 12 element of docs/model.md section 3 in local components (bond along x)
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

// the largest eigenvalue of a symmetric matrix (cyclic Jacobi rotations)
static double top_eigenvalue(Mat A)
{
  const int n = (int) A.size();
  for (int sweep = 0; sweep < 100; sweep++) {
    double off = 0.0, diag = 0.0;
    for (int p = 0; p < n; p++) {
      diag += A[p][p] * A[p][p];
      for (int q = p + 1; q < n; q++) off += A[p][q] * A[p][q];
    }
    if (off <= 1e-30 * diag) break;
    for (int p = 0; p < n; p++)
      for (int q = p + 1; q < n; q++) {
        if (A[p][q] == 0.0) continue;
        const double theta = 0.5 * (A[q][q] - A[p][p]) / A[p][q];
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), sn = t * c;
        for (int k = 0; k < n; k++) {    // A <- A J, then J^T A
          const double akp = A[k][p], akq = A[k][q];
          A[k][p] = c * akp - sn * akq;
          A[k][q] = sn * akp + c * akq;
        }
        for (int k = 0; k < n; k++) {
          const double apk = A[p][k], aqk = A[q][k];
          A[p][k] = c * apk - sn * aqk;
          A[q][k] = sn * apk + c * aqk;
        }
      }
  }
  double top = A[0][0];
  for (int p = 1; p < n; p++) top = std::fmax(top, A[p][p]);
  return top;
}

// H K H with H = diag(h): the mass-scaled matrix
static Mat scaled(const Mat &K, const std::vector<double> &h)
{
  Mat A = K;
  for (size_t r = 0; r < K.size(); r++)
    for (size_t c = 0; c < K.size(); c++) A[r][c] = h[r] * K[r][c] * h[c];
  return A;
}

// M^-1/2 of two particles (m, I per particle; translations then rotations)
static std::vector<double> two_particles(double ma, double Ia, double mb, double Ib)
{
  std::vector<double> h;
  for (double v : {ma, ma, ma, Ia, Ia, Ia, mb, mb, mb, Ib, Ib, Ib}) h.push_back(1.0 / std::sqrt(v));
  return h;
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

  // --- the axial-only product (truss) is the bond element with k_t = k_4 = k_2 = 0 ---
  {
    const double x[3] = {0.48, -0.6, 0.64}, ka = 3.1e6, L0 = 1.4e-3;
    double worst = 0.0;
    for (int col = 0; col < 12; col++) {
      double v[12] = {0}, ya[6] = {0}, yb[6] = {0}, za[6] = {0}, zb[6] = {0};
      v[col] = 1.0 + 0.1 * col;
      bond_stiffness_apply(x, ka, 0.0, 0.0, 0.0, L0, v, v + 3, v + 6, v + 9, ya, yb);
      axial_stiffness_apply(x, ka, v, v + 6, za, zb);
      for (int r = 0; r < 6; r++) worst = std::fmax(worst, std::fmax(std::fabs(ya[r] - za[r]), std::fabs(yb[r] - zb[r])));
    }
    close(worst / ka, 0.0, 0.0, "axial-only product equals the bond element without bending and twisting", 1e-15);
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

  // --- the element tops: the largest eigenvalue of the mass-scaled 12 x 12 element ---
  {
    const double rho = 2650.0, Ra = 0.6e-3, Rb = 0.9e-3;
    const double ma = rho * 4.0 / 3.0 * PI * Ra * Ra * Ra, mb = rho * 4.0 / 3.0 * PI * Rb * Rb * Rb;
    const double Ia = 0.4 * ma * Ra * Ra, Ib = 0.4 * mb * Rb * Rb;
    const std::vector<double> h = two_particles(ma, Ia, mb, Ib);
    double x[3] = {-0.2, 0.7, 0.4};
    const double nx = norm3(x);
    for (double &c : x) c /= nx;
    for (bool timoshenko : {true, false}) {
      const double L0 = Ra + Rb;
      BeamStiffness k = beam_stiffness(3e9, 0.4, 0.45 * Ra, L0, timoshenko);
      // all terms (the axial one is the top here), without twisting, without bending (the pair
      // style's switches), and bending alone and twisting alone, so that each term is the top once
      const double kas[5] = {k.ka, k.ka, k.ka, 0.0, 0.0}, kts[5] = {k.kt, 0.0, k.kt, 0.0, k.kt};
      const double k4s[5] = {k.k4, k.k4, 0.0, k.k4, 0.0}, k2s[5] = {k.k2, k.k2, 0.0, k.k2, 0.0};
      for (int v = 0; v < 5; v++) {
        const double want = top_eigenvalue(scaled(applied_bond(x, kas[v], kts[v], k4s[v], k2s[v], L0), h));
        close(bond_element_top(kas[v], kts[v], k4s[v], k2s[v], L0, 1.0 / ma, 1.0 / Ia, 1.0 / mb, 1.0 / Ib), want,
              1e-10, timoshenko ? "bond_element_top (Timoshenko)" : "bond_element_top (Euler)");
      }
    }
    double n[3] = {0.48, 0.6, 0.64};
    const double Sn = 2.1e6, St = 1.8e6;
    const double want = top_eigenvalue(scaled(applied_contact(n, Ra, Rb, Sn, St), h));
    close(contact_element_top(Sn, St, 1.0 / ma + 1.0 / mb, Ra * Ra / Ia + Rb * Rb / Ib), want, 1e-10,
          "contact_element_top (two particles)");
    // a wall: side b fixed, the 6 x 6 block of a
    Mat K = applied_contact(n, Ra, 0.0, Sn, St), Ka(6, std::vector<double>(6));
    for (int r = 0; r < 6; r++)
      for (int c = 0; c < 6; c++) Ka[r][c] = K[r][c] / std::sqrt((r < 3 ? ma : Ia) * (c < 3 ? ma : Ia));
    close(contact_element_top(Sn, St, 1.0 / ma, Ra * Ra / Ia), top_eigenvalue(Ka), 1e-10, "contact_element_top (wall)");
    close(contact_element_top(Sn, St, 1.0 / ma, Ra * Ra / Ia), std::fmax(Sn, 3.5 * St) / ma, 1e-14,
          "contact_element_top (wall) = max(Sn, 3.5 St) / m");
  }

  // --- the bound: three particles in a bent chain, two bonds, a contact between the ends and a
  //     wall under the first; omega_max^2 is at most the largest sum of an atom's element tops ---
  {
    const double rho = 2650.0, R[3] = {0.7e-3, 0.5e-3, 0.6e-3};
    double m[3], I[3];
    for (int a = 0; a < 3; a++) {
      m[a] = rho * 4.0 / 3.0 * PI * R[a] * R[a] * R[a];
      I[a] = 0.4 * m[a] * R[a] * R[a];
    }
    Mat K(18, std::vector<double>(18, 0.0));
    double sums[3] = {0.0, 0.0, 0.0};
    auto add = [&](int a, int b, const Mat &Ke) {    // Ke on (a, b); b < 0: a wall, the a block only
      for (int r = 0; r < 12; r++)
        for (int c = 0; c < 12; c++) {
          if (b < 0 && (r >= 6 || c >= 6)) continue;
          const int gr = (r < 6 ? 6 * a : 6 * b) + r % 6, gc = (c < 6 ? 6 * a : 6 * b) + c % 6;
          K[gr][gc] += Ke[r][c];
        }
    };
    const double xs[2][3] = {{1.0, 0.0, 0.0}, {0.6, 0.8, 0.0}};
    for (int e = 0; e < 2; e++) {
      const int a = e, b = e + 1;
      const double L0 = R[a] + R[b];
      BeamStiffness k = beam_stiffness(3e9, 0.4, 0.45 * std::fmin(R[a], R[b]), L0, true);
      add(a, b, applied_bond(xs[e], k.ka, k.kt, k.k4, k.k2, L0));
      const double top = bond_element_top(k.ka, k.kt, k.k4, k.k2, L0, 1 / m[a], 1 / I[a], 1 / m[b], 1 / I[b]);
      sums[a] += top;
      sums[b] += top;
    }
    const double nc[3] = {0.0, 1.0, 0.0}, nw[3] = {0.0, 0.0, -1.0};
    ContactLaw lc, lw;
    lc.Estar = 3.2e10;
    lc.Gstar = 7.2e9;
    lw.Estar = 5.1e10;
    lw.Gstar = 1.1e10;
    const double rc = R[0] * R[2] / (R[0] + R[2]);
    const struct {
      double Sn, St;
    } hc{lc.normal_stiffness(rc, 2e-6), lc.tangential_stiffness(rc, 2e-6)},
        hw{lw.normal_stiffness(R[0], 3e-6), lw.tangential_stiffness(R[0], 3e-6)};
    add(0, 2, applied_contact(nc, R[0], R[2], hc.Sn, hc.St));
    add(0, -1, applied_contact(nw, R[0], 0.0, hw.Sn, hw.St));
    const double ct = contact_element_top(hc.Sn, hc.St, 1 / m[0] + 1 / m[2], R[0] * R[0] / I[0] + R[2] * R[2] / I[2]);
    sums[0] += ct + contact_element_top(hw.Sn, hw.St, 1 / m[0], R[0] * R[0] / I[0]);
    sums[2] += ct;
    std::vector<double> h;
    for (int a = 0; a < 3; a++)
      for (int c = 0; c < 6; c++) h.push_back(1.0 / std::sqrt(c < 3 ? m[a] : I[a]));
    const double top = top_eigenvalue(scaled(K, h)), bound = std::fmax(sums[0], std::fmax(sums[1], sums[2]));
    check(top <= bound * (1 + 1e-12), "the element bound is above omega_max^2", top, bound);
    check(top >= 0.5 * bound, "the element bound is within 2x here", top, bound);
  }

  // --- ContactLaw's stiffnesses: the derivatives of its normal force and tangential spring ---
  {
    const ContactLaw law = contact_law(62.4e9, 0.2, 210.6e9, 0.3, 1.0, 0.5, 0.0, false, false);
    const double n[3] = {0.0, 0.0, -1.0}, zero[3] = {0.0, 0.0, 0.0}, R = 0.75e-3, m = 4.7e-6, delta = 3e-6;
    auto normal_force = [&](double d) {
      double xi[3] = {0.0, 0.0, 0.0};
      ContactResult r;
      law.force(n, d, R, m, ContactBody{zero, zero, R, 0.4 * m * R * R}, ContactBody{zero, zero, 0.0, 0.0}, 1e-8,
                false, xi, r);
      return -dot3(r.fa, n);
    };
    const double eps = 1e-4 * delta;
    close(law.normal_stiffness(R, delta), (normal_force(delta + eps) - normal_force(delta - eps)) / (2 * eps), 1e-7,
          "ContactLaw normal_stiffness");
    double xi[3] = {1e-9, 0.0, 0.0};
    ContactResult r;
    law.force(n, delta, R, m, ContactBody{zero, zero, R, 0.4 * m * R * R}, ContactBody{zero, zero, 0.0, 0.0}, 1e-8,
              false, xi, r);
    close(-r.fa[0] / 1e-9, law.tangential_stiffness(R, delta), 1e-12, "ContactLaw tangential_stiffness");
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
