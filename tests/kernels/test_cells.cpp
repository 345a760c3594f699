// SPDX-License-Identifier: GPL-2.0-only
// Unit tests of the hashed cell list of tbbm_cells.h (no LAMMPS): build with
//   c++ -std=c++17 -O2 -I src_lammps tests/kernels/test_cells.cpp
// Every case compares the emitted pairs with a brute-force O(N^2) pass over the same test
// (c = (r_i + r_j) + skin > 0 and d^2 < c^2), as sorted sets, and checks that no pair comes
// twice, i < j, and the returned count.  Prints one line per failed check and
// "N passed, N failed" at the end.
#include "tbbm_cells.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <utility>
#include <vector>

#include "check.h"

using namespace tbbm;

// every allocation of the program is counted: a warmed-up build must make none
static long nalloc = 0;
void *operator new(std::size_t size)
{
  nalloc++;
  if (void *p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void *p) noexcept { std::free(p); }
void operator delete(void *p, std::size_t) noexcept { std::free(p); }

typedef std::vector<std::pair<int, int>> Pairs;

static Pairs brute(const std::vector<double> &x, const std::vector<double> &r, double skin)
{
  Pairs out;
  const int n = (int) r.size();
  for (int i = 0; i < n; i++)
    for (int j = i + 1; j < n; j++) {
      const double dx = x[3 * i] - x[3 * j], dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
      const double c = (r[i] + r[j]) + skin;
      if (c > 0.0 && dx * dx + dy * dy + dz * dz < c * c) out.emplace_back(i, j);
    }
  return out;
}

// the pairs of one build, in emission order
static Pairs cells(CellPairs &cp, const std::vector<double> &x, const std::vector<double> &r, double skin,
                   long *count = nullptr)
{
  Pairs out;
  const long m = cp.build((int) r.size(), x.data(), r.data(), skin, [&](int i, int j) { out.emplace_back(i, j); });
  if (count) *count = m;
  return out;
}

// the cell list against brute force; returns the number of pairs (for the callers'
// checks that a case is not empty)
static long compare(const char *what, const std::vector<double> &x, const std::vector<double> &r, double skin)
{
  static CellPairs cp;    // one object for all cases: the buffers are reused across sizes
  char msg[200];
  long count = -1;
  Pairs got = cells(cp, x, r, skin, &count);
  const Pairs want = brute(x, r, skin);
  std::snprintf(msg, sizeof msg, "%s: returned count = pairs emitted", what);
  check(count == (long) got.size(), msg, (double) count, (double) got.size());
  long bad = 0;
  for (const auto &p : got) bad += !(p.first < p.second && p.first >= 0 && p.second < (int) r.size());
  std::snprintf(msg, sizeof msg, "%s: every pair (i, j) has 0 <= i < j < n", what);
  check(bad == 0, msg, (double) bad, 0);
  std::sort(got.begin(), got.end());
  const long dup = (long) (got.end() - std::unique(got.begin(), got.end()));
  std::snprintf(msg, sizeof msg, "%s: no pair emitted twice", what);
  check(dup == 0, msg, (double) dup, 0);
  got.erase(std::unique(got.begin(), got.end()), got.end());
  Pairs missing, extra;
  std::set_difference(want.begin(), want.end(), got.begin(), got.end(), std::back_inserter(missing));
  std::set_difference(got.begin(), got.end(), want.begin(), want.end(), std::back_inserter(extra));
  std::snprintf(msg, sizeof msg, "%s: no brute-force pair missing", what);
  check(missing.empty(), msg, (double) missing.size(), 0);
  std::snprintf(msg, sizeof msg, "%s: no pair beyond the brute-force ones", what);
  check(extra.empty(), msg, (double) extra.size(), 0);
  return (long) want.size();
}

// n points uniform in [lo, hi)^3, radii uniform in [rlo, rhi)
static void random_points(int n, double lo, double hi, double rlo, double rhi, unsigned seed,
                          std::vector<double> &x, std::vector<double> &r)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(lo, hi), ur(rlo, rhi);
  x.resize(3 * (size_t) n);
  r.resize(n);
  for (int i = 0; i < n; i++) {
    for (int c = 0; c < 3; c++) x[3 * i + c] = ux(rng);
    r[i] = ur(rng);
  }
}

// a partner for every k-th point, at a random distance below its cutoff in a random
// direction: pairs across cell faces, edges and corners wherever the points are
static void add_partners(int every, double skin, unsigned seed, std::vector<double> &x, std::vector<double> &r)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), f(0.0, 0.999);
  const int n = (int) r.size();
  for (int i = 0; i < n; i += every) {
    double d[3], s;
    do {
      for (int c = 0; c < 3; c++) d[c] = u(rng);
      s = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    } while (s < 0.1 || s > 1.0);
    const double rj = r[i], len = f(rng) * (r[i] + rj + skin) / s;
    for (int c = 0; c < 3; c++) x.push_back(x[3 * i + c] + len * d[c]);
    r.push_back(rj);
  }
}

// FCC points of integer coordinates (i + j + k even) in [lo, lo + side)^3, times scale:
// nearest neighbours at d^2 = 2 scale^2, second neighbours at d^2 = 4 scale^2, exactly
static void fcc(int lo, int side, double scale, std::vector<double> &x)
{
  x.clear();
  for (int i = lo; i < lo + side; i++)
    for (int j = lo; j < lo + side; j++)
      for (int k = lo; k < lo + side; k++)
        if (((i + j + k) % 2 + 2) % 2 == 0) {
          x.push_back(i * scale);
          x.push_back(j * scale);
          x.push_back(k * scale);
        }
}

// emitted pairs at squared distance d2 (exactly)
static long pairs_at(const Pairs &p, const std::vector<double> &x, double d2)
{
  long m = 0;
  for (const auto &q : p) {
    const int i = q.first, j = q.second;
    const double dx = x[3 * i] - x[3 * j], dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
    m += dx * dx + dy * dy + dz * dz == d2;
  }
  return m;
}
static long lattice_pairs_at(const std::vector<double> &x, double d2)
{
  return pairs_at(brute(x, std::vector<double>(x.size() / 3, 1e300), 0.0), x, d2);
}

int main()
{
  std::vector<double> x, r;
  const double skin = 0.2;

  // --- random points in a cube, random radii ---
  random_points(3000, 0.0, 30.0, 0.5, 1.0, 1, x, r);
  const long dense = compare("random cube", x, r, skin);
  check(dense > 3000, "random cube: many pairs (the case tests something)", (double) dense, 3000);

  // --- the same set spread 1e6 times wider, with close partners for every 4th point ---
  for (double &v : x) v *= 1e6;
  add_partners(4, skin, 2, x, r);
  const long sparse = compare("sparse (1e6 wider) with partners", x, r, skin);
  check(sparse >= 750, "sparse: at least the partner pairs", (double) sparse, 750);

  // --- negative coordinates: the cube on the negative side and across zero ---
  random_points(2000, -30.0, 0.0, 0.5, 1.0, 3, x, r);
  add_partners(5, skin, 4, x, r);
  compare("negative cube", x, r, skin);
  random_points(2000, -12.0, 12.0, 0.5, 1.0, 5, x, r);
  add_partners(5, skin, 6, x, r);
  compare("cube across zero", x, r, skin);
  {
    // floor, not truncation: -0.25 and +0.25 of the edge are in two cells
    CellPairs cp;
    const std::vector<double> y = {-0.25, 0, 0, 0.25, 0, 0};
    const std::vector<double> q = {0.5, 0.5};
    const Pairs p = cells(cp, y, q, 0.0);
    check(p.size() == 1 && cp.cells() == 2, "points either side of 0 in cells -1 and 0, one pair", cp.cells(), 2);
    close(cp.edge(), 1.0 + 0x1p-20 + 0x1p-48 * 0.25, 1e-16, "cell edge (2 max r + skin)(1 + 2^-20 + 2^-48 max|x|/..)");
  }

  // --- dense FCC lattice: second neighbours exactly at the cutoff c = 2 ---
  {
    fcc(-7, 14, 1.0, x);
    const int n = (int) x.size() / 3;
    const long nn = lattice_pairs_at(x, 2.0), second = lattice_pairs_at(x, 4.0);
    check(nn > 7000 && second > 3000, "FCC: nearest and second neighbour pairs exist", (double) nn, 7000);
    r.assign(n, 0.75);
    compare("FCC, c = 2 exactly", x, r, 0.5);
    CellPairs cp;
    Pairs p = cells(cp, x, r, 0.5);
    check(pairs_at(p, x, 2.0) == nn, "FCC, c = 2: every nearest pair (d = sqrt 2)", (double) pairs_at(p, x, 2.0),
          (double) nn);
    check(pairs_at(p, x, 4.0) == 0, "FCC, c = 2: no pair at d = c (strict <)", (double) pairs_at(p, x, 4.0), 0);
    check((long) p.size() == nn, "FCC, c = 2: nearest pairs only", (double) p.size(), (double) nn);
    // one ulp of 2 more (0.5 + 2^-50 is exact, so c = 2 + 2^-50): the second neighbours come in
    const double skin_up = 0.5 + 0x1p-50;
    compare("FCC, c = 2 + 2^-50", x, r, skin_up);
    p = cells(cp, x, r, skin_up);
    check(pairs_at(p, x, 4.0) == second, "FCC, c = 2 + 2^-50: every pair at d = 2", (double) pairs_at(p, x, 4.0),
          (double) second);
    check((long) p.size() == nn + second, "FCC, c = 2 + 2^-50: first and second neighbours", (double) p.size(),
          (double) (nn + second));
    // the same, scaled by 2^-12 (exact) and mixed radii 0.25 / 0.75 x 2^-12 (c = 1, 1.5, 2 x 2^-12)
    fcc(-7, 14, 0x1p-12, x);
    for (int i = 0; i < n; i++) r[i] = (i % 3 ? 0.75 : 0.25) * 0x1p-12;
    compare("FCC x 2^-12, mixed radii", x, r, 0.5 * 0x1p-12);
    p = cells(cp, x, r, 0.5 * 0x1p-12);
    long at_cut = 0;
    for (const auto &q : p) at_cut += r[q.first] == r[q.second] && r[q.first] == 0.75 * 0x1p-12 &&
                                      pairs_at(Pairs(1, q), x, 4.0 * 0x1p-24) == 1;
    check(at_cut == 0, "FCC x 2^-12: no large-large pair at d = c", (double) at_cut, 0);
  }

  // --- n = 0, n = 1, two points ---
  {
    CellPairs cp;
    long m = cp.build(0, nullptr, nullptr, skin, [](int, int) {});
    check(m == 0, "n = 0: no pair", (double) m, 0);
    const double one[3] = {1, 2, 3}, rone[1] = {1};
    m = cp.build(1, one, rone, skin, [](int, int) {});
    check(m == 0, "n = 1: no pair", (double) m, 0);
    compare("n = 0", {}, {}, skin);
    compare("n = 1", {1, 2, 3}, {1}, skin);
    check(compare("n = 2 touching", {0, 0, 0, 2, 0, 0}, {1, 1}, 0.001) == 1, "n = 2 touching: one pair", 0, 1);
  }

  // --- duplicated points: every pair of the copies, none twice ---
  {
    x.clear();
    r.clear();
    const double a[3] = {-3.5, 1.25, 7.0}, b[3] = {-3.5, 1.25, 8.9}, far[3] = {100, 100, 100};
    for (int i = 0; i < 60; i++) {
      const double *p = i % 3 == 0 ? a : (i % 3 == 1 ? b : far);
      x.insert(x.end(), p, p + 3);
      r.push_back(1.0);
    }
    const long m = compare("duplicated points", x, r, skin);
    check(m == 40 * 39 / 2 + 20 * 19 / 2, "duplicated points: all pairs of the 40 near and the 20 far copies",
          (double) m, 40 * 39 / 2 + 20 * 19 / 2);
  }

  // --- radius 0, skin 0, negative radii, NaN and infinite coordinates ---
  {
    random_points(500, 0.0, 5.0, 0.0, 0.0, 7, x, r);
    check(compare("radius 0 and skin 0", x, r, 0.0) == 0, "radius 0 and skin 0: no pair", 0, 0);
    x.insert(x.end(), x.begin(), x.begin() + 30);    // ten points twice: d = 0, c = 0
    r.resize(x.size() / 3, 0.0);
    check(compare("radius 0, skin 0, duplicates", x, r, 0.0) == 0, "d = 0 with c = 0: no pair", 0, 0);
    check(compare("radius 0, skin 0.3", x, r, 0.3) > 10, "radius 0, skin 0.3: pairs within the skin", 0, 10);
    random_points(600, 0.0, 10.0, -1.0, 1.0, 8, x, r);
    compare("radii in [-1, 1) (c <= 0 never pairs)", x, r, 0.1);
    random_points(800, -10.0, 10.0, 0.5, 1.0, 9, x, r);
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 800; i += 7) x[3 * i + i % 3] = i % 2 ? nan : (i % 4 ? inf : -inf);
    for (int i = 3; i < 800; i += 50) r[i] = nan;
    compare("NaN and infinite coordinates, NaN radii", x, r, skin);
    std::vector<double> all_nan(300, nan);
    r.assign(100, 1.0);
    check(compare("all coordinates NaN", all_nan, r, skin) == 0, "all NaN: no pair", 0, 0);
    std::vector<double> unused;
    random_points(100, 0.0, 2.0, 0.0, 0.0, 10, x, unused);
    r.assign(100, nan);
    check(compare("all radii NaN", x, r, skin) == 0, "all radii NaN: no pair", 0, 0);
    r.assign(100, 1.0);
    compare("skin NaN", x, r, nan);
    r[17] = inf;
    check(compare("one infinite radius", x, r, skin) >= 99, "infinite radius: pairs with everyone", 0, 99);
  }

  // --- far cells: coordinates beyond 2^20 and 2^21 cells, up to 1e300 ---
  {
    // clusters at cells 0, 2^21, 2^42 along each axis (aliases of cell 0 with 21-bit packing)
    x.clear();
    r.clear();
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    const double h = 2 * 1.0 + skin;
    const double offs[] = {0.0, 0x1p21 * h, -0x1p21 * h, 0x1p42 * h, 0x1p20 * h + 0.5};
    for (double ox : offs)
      for (double oy : offs)
        for (int k = 0; k < 12; k++) {
          x.push_back(ox + u(rng));
          x.push_back(oy + u(rng));
          x.push_back(ox - oy + u(rng));
          r.push_back(1.0);
        }
    check(compare("clusters at 2^20, 2^21, 2^42 cells", x, r, skin) > 200, "far clusters: pairs in each", 0, 200);
    random_points(300, -1e300, 1e300, 0.5, 1.0, 12, x, r);
    add_partners(3, skin, 13, x, r);
    compare("points up to 1e300 (coarse cells)", x, r, skin);
    // pairs just inside the cutoff, along one axis, 2^36 .. 2^52 cell edges from 0, where
    // x / h is rounded to 2^-16 .. 1 cell and the positions to 2^-16 .. 1 of the cutoff
    x.clear();
    r.clear();
    for (int k = 0; k < 4000; k++) {
      const int axis = k % 3;
      const double base = std::ldexp(1.0 + u(rng) / 3, 36 + k % 17) * h * (k % 2 ? 1 : -1);
      double p[3] = {u(rng), u(rng), u(rng)};
      p[axis] = base;
      x.insert(x.end(), p, p + 3);
      p[axis] = base + (2.0 - 0x1p-4 * (k % 3));    // 2, 1.9375, 1.875: exact up to 2^52
      x.insert(x.end(), p, p + 3);
      r.push_back(1.0);
      r.push_back(1.0);
    }
    check(compare("pairs at the cutoff 2^36 .. 2^52 cells out", x, r, skin) >= 4000,
          "2^36 .. 2^52 cells out: every pair found", 0, 4000);
    // radii so small that 1 / edge overflows: c * c underflows to 0, no pair
    x.clear();
    r.clear();
    for (int k = 0; k < 60; k++) {
      const double p[3] = {(k % 7) * 1e-310, (k % 3) * 1e-310, -(k % 5) * 1e-310};
      x.insert(x.end(), p, p + 3);
      r.push_back(0.6e-310);
    }
    check(compare("edge below 1 / DBL_MAX", x, r, 0.0) == 0, "edge below 1 / DBL_MAX: no pair", 0, 0);
    random_points(1000, -1e15, 1e15, 0.5, 1.0, 14, x, r);
    add_partners(2, skin, 15, x, r);
    check(compare("points up to 1e15", x, r, skin) >= 450, "points up to 1e15: the partner pairs", 0, 450);
  }

  // --- deterministic order; no allocation once warmed up ---
  {
    CellPairs cp;
    std::vector<double> y, q;
    random_points(2000, -20.0, 20.0, 0.5, 1.0, 16, x, r);
    random_points(3000, 0.0, 1e6, 0.5, 1.0, 17, y, q);
    const Pairs first = cells(cp, x, r, skin);
    cells(cp, y, q, skin);    // the largest case: the buffers reach their size
    Pairs again;
    again.reserve(first.size());
    const long before = nalloc;
    cp.build((int) r.size(), x.data(), r.data(), skin, [&](int i, int j) { again.emplace_back(i, j); });
    check(nalloc == before, "a warmed-up build allocates nothing", (double) (nalloc - before), 0);
    check(again == first, "the same input gives the same pairs in the same order", (double) again.size(),
          (double) first.size());
    CellPairs other;
    check(cells(other, x, r, skin) == first, "a fresh object gives the same order", 0, 0);
  }

  std::printf("%d passed, %d failed\n", npass, nfail);
  return nfail ? 1 : 0;
}
