// SPDX-License-Identifier: GPL-2.0-only
// Micro-benchmark of the hashed cell list alone (tbbm_cells.h, no LAMMPS): ns per point
// of one CellPairs::build for the agglomerate's 4,104 particles in a compact ball, and
// for the same particles with half of them flung far away (1e3 and 1e6 radii), as in a
// shattering run.  The cost per point should not depend on how far they fly; a grid
// covering the bounding box (LAMMPS' bins) would grow with its volume, printed for scale.
// Prints figures; it never passes or fails.  Build and run from the repository root:
//   c++ -std=c++17 -O3 -march=native -fno-math-errno -I src_lammps bench/kernel/bench_cells.cpp -o bench_cells
//   ./bench_cells [points (4104)] [builds per timing (2000)] [timings, the fastest counts (7)]
#include "tbbm_cells.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace tbbm;

int main(int argc, char **argv)
{
  const int n = argc > 1 ? std::atoi(argv[1]) : 4104;    // the paper's agglomerate
  const int reps = argc > 2 ? std::atoi(argv[2]) : 2000;
  const int rounds = argc > 3 ? std::atoi(argv[3]) : 7;
  const double R = 0.75e-3, skin = 0.2e-3;    // mean radius, bench_impact's skin

  // compact ball: the n FCC sites nearest the centre, nearest-neighbour distance 1.6 mm
  // (solid fraction ~0.57, the packing's 0.43 porosity), jittered by 0.05 mm, radii +-10 %
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double a = 1.6e-3 * std::sqrt(2.0);    // cubic cell edge
  std::vector<double> site;
  const int m = (int) std::ceil(std::cbrt(n / 4.0)) + 2;
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = -m; i <= m; i++)
    for (int j = -m; j <= m; j++)
      for (int k = -m; k <= m; k++)
        for (const auto &b : basis) {
          site.push_back((i + b[0]) * a);
          site.push_back((j + b[1]) * a);
          site.push_back((k + b[2]) * a);
        }
  std::vector<int> order(site.size() / 3);
  for (size_t s = 0; s < order.size(); s++) order[s] = (int) s;
  auto r2 = [&](int s) { return site[3 * s] * site[3 * s] + site[3 * s + 1] * site[3 * s + 1] + site[3 * s + 2] * site[3 * s + 2]; };
  std::stable_sort(order.begin(), order.end(), [&](int p, int q) { return r2(p) < r2(q); });
  if ((int) order.size() < n) {
    std::fprintf(stderr, "bench_cells: too few sites\n");
    return 1;
  }
  // in random order, as LAMMPS' atoms after sorting and exchanges would not be by radius
  std::shuffle(order.begin(), order.begin() + n, rng);
  std::vector<double> ball(3 * (size_t) n), rad(n);
  for (int p = 0; p < n; p++) {
    for (int c = 0; c < 3; c++) ball[3 * p + c] = site[3 * order[p] + c] + 0.05e-3 * u(rng);
    rad[p] = R * (1.0 + 0.1 * u(rng));
  }

  // every other particle flung `far` radii away along a random direction
  auto flung = [&](double far) {
    std::vector<double> x = ball;
    std::mt19937_64 g(2);
    for (int p = 0; p < n; p += 2) {
      double d[3], s;
      do {
        for (int c = 0; c < 3; c++) d[c] = u(g);
        s = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      } while (s < 0.1 || s > 1.0);
      for (int c = 0; c < 3; c++) x[3 * p + c] += far * R * d[c] / s;
    }
    return x;
  };

  struct Case {
    const char *name;
    std::vector<double> x;
  };
  const Case cases[] = {{"compact ball", ball}, {"half flung 1e3 R", flung(1e3)}, {"half flung 1e6 R", flung(1e6)}};

  std::printf("bench_cells: %d points, R = %.3g m +- 10 %%, skin %.3g m, %d builds per timing, fastest of %d\n", n, R,
              skin, reps, rounds);
  std::printf("%-18s %9s %7s %7s %7s %14s\n", "case", "ns/point", "pairs", "cells", "rows", "box/edge^3");
  double first_ns = 0.0;
  long sink = 0;
  CellPairs cp;
  for (const Case &cs : cases) {
    long pairs = 0;
    double best = 1e300;
    for (int t = 0; t < rounds; t++) {
      auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < reps; k++)
        pairs = cp.build(n, cs.x.data(), rad.data(), skin, [&](int i, int j) { sink += i ^ j; });
      auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / ((double) reps * n));
    }
    // the cells a grid over the bounding box would have (what a binned neighbour list allocates)
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (int p = 0; p < n; p++)
      for (int c = 0; c < 3; c++) {
        lo[c] = std::min(lo[c], cs.x[3 * p + c]);
        hi[c] = std::max(hi[c], cs.x[3 * p + c]);
      }
    double grid = 1.0;
    for (int c = 0; c < 3; c++) grid *= std::ceil((hi[c] - lo[c]) / cp.edge());
    if (first_ns == 0.0) first_ns = best;
    std::printf("%-18s %9.1f %7ld %7d %7d %14.3g   (x %.2f the compact ball)\n", cs.name, best, pairs, cp.cells(),
                cp.rows(), grid, best / first_ns);
  }
  std::printf("(checksum %ld)\n", sink);
  return 0;
}
