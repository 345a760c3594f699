// SPDX-License-Identifier: GPL-2.0-only
// Contact candidates from a hashed cell list: every pair of points closer than
// r_i + r_j + skin, found in O(N) time and memory whatever the volume the points
// span.  Only occupied cells exist (a hash of the integer cell coordinates), so a
// cloud of debris flying apart costs the same per point as the compact agglomerate,
// where LAMMPS' bins cover the whole shrink-wrapped box.  No LAMMPS types.
#ifndef TBBM_CELLS_H
#define TBBM_CELLS_H

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tbbm {

// Pairs (i, j) of n points, x 3 contiguous doubles per point, r one radius per point,
// emitted as emit(i, j) with i < j, each unordered pair exactly once, when
//     c = (r[i] + r[j]) + skin > 0   and   dx*dx + dy*dy + dz*dz < c*c
// (strict; LAMMPS' size lists keep rsq <= cutsq, which differs only for pairs exactly at
// the cutoff), dx = x[3i] - x[3j] and so on, in double.
//
// Order: deterministic for a given input.  Cells are numbered in the order their first
// point (lowest index) appears and visited in that order; in each cell A, for each point
// a of A by increasing index: its pairs with the later points of A, then with the points
// of the 13 neighbour cells B = A + o present, o in (1,-1,-1) (1,-1,0) ... (1,1,1)
// (0,1,-1) (0,1,0) (0,1,1) (0,0,1) (HALF below), each cell's points by increasing index.
//
// Cells: edge h = (2 max r + skin)(1 + m), the margin m = 2^-20 + 2^-48 max|x| / (2 max r
// + skin) absorbing the rounding of x / h, so two points that pass the test above are
// certain to sit in the same or adjacent cells (m stays ~2^-20 until the points spread
// over 2^28 cells; beyond, the cells grow so that |x / h| < 2^48).
// Cell coordinates floor(x / h) (negative ones included) are compared exactly, three
// 64-bit integers, after the hash: no wrap-around, no aliasing of far cells.
//
// Odd input: a point with a NaN or infinite coordinate is left out (no pair can pass the
// test with it) and costs nothing else; a NaN radius fails the test for all its pairs
// and is ignored in max r; radius 0 is a point (pairs within the skin; none when
// skin = 0 too, as then c = 0).  When 2 max r + skin is not > 0 (or NaN) no pair can
// pass and none is looked for.  An infinite radius puts every point in one cell
// (correct, O(N^2)).
// The test of std::isfinite needs IEEE arithmetic: do not build with -ffinite-math-only.
//
// The buffers are members kept between calls: once warmed up to the largest n, a build
// allocates nothing.  Not thread-safe per object.
class CellPairs {
 public:
  // Returns the number of pairs emitted.
  template <class Emit> long build(int n, const double *x, const double *r, double skin, Emit &&emit);

  int cells() const { return ncell; }       // occupied cells of the last build
  double edge() const { return h; }         // their edge (0 when nothing to find)

 private:
  int ncell = 0;
  double h = 0.0;
  std::vector<int> cell_of;                 // per input point: its cell, -1 if left out
  std::vector<int> first;                   // cell k holds sorted points first[k] .. first[k+1]-1
  std::vector<std::int64_t> coord;          // 3 per cell
  std::vector<int> table;                   // open addressing: cell number or -1
  std::vector<double> xr;                   // sorted points: x, y, z, r
  std::vector<int> id;                      // sorted points: input index
  std::vector<double> gx, gy, gz, gr;       // the points of one cell's 13 neighbours
  std::vector<int> gid, hit;                // their input indices; the pairs of one point

  // cell number of (a, b, c), or -1 (insert: a new number for a new cell).  The slot is the
  // top bits of a multiplicative hash (each depends on every bit of a, b, c).
  int find(std::int64_t a, std::int64_t b, std::int64_t c, bool insert)
  {
    const std::uint64_t key =
        (((std::uint64_t) a * 0x9E3779B97F4A7C15ULL + (std::uint64_t) b) * 0xC2B2AE3D27D4EB4FULL + (std::uint64_t) c) *
        0x165667B19E3779F9ULL;
    const std::size_t mask = tsize - 1;
    for (std::size_t s = key >> tshift;; s = (s + 1) & mask) {
      const int k = table[s];
      if (k < 0) {
        if (!insert) return -1;
        table[s] = ncell;
        coord[3 * (std::size_t) ncell] = a;
        coord[3 * (std::size_t) ncell + 1] = b;
        coord[3 * (std::size_t) ncell + 2] = c;
        return ncell++;
      }
      const std::int64_t *q = &coord[3 * (std::size_t) k];
      if (q[0] == a && q[1] == b && q[2] == c) return k;
    }
  }
  template <class T> static void grow(std::vector<T> &v, std::size_t size)
  {
    if (v.size() < size) v.resize(size);
  }
  std::size_t tsize = 0;                    // table slots in use, 2^(64 - tshift)
  int tshift = 64;

  // the half stencil: the neighbour offsets after (0, 0, 0) in lexicographic order
  static constexpr int HALF[13][3] = {{1, -1, -1}, {1, -1, 0}, {1, -1, 1}, {1, 0, -1}, {1, 0, 0},
                                      {1, 0, 1},   {1, 1, -1}, {1, 1, 0},  {1, 1, 1},  {0, 1, -1},
                                      {0, 1, 0},   {0, 1, 1},  {0, 0, 1}};
};

template <class Emit> long CellPairs::build(int n, const double *x, const double *r, double skin, Emit &&emit)
{
  ncell = 0;
  h = 0.0;
  if (n < 2) return 0;

  // the largest radius and coordinate over the points that can pair
  double rmax = -INFINITY, xmax = 0.0;
  int nin = 0;
  for (int i = 0; i < n; i++) {
    const double *p = x + 3 * (std::size_t) i;
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) continue;
    nin++;
    if (r[i] > rmax) rmax = r[i];
    xmax = std::fmax(xmax, std::fmax(std::fabs(p[0]), std::fmax(std::fabs(p[1]), std::fabs(p[2]))));
  }
  const double reach = (rmax + rmax) + skin;    // >= every c of the test
  if (nin < 2 || !(reach > 0.0)) return 0;
  h = reach * (1.0 + (0x1p-20 + 0x1p-48 * (xmax / reach)));
  const double inv = 1.0 / h;

  // the cells, numbered as they first appear
  tsize = 16;
  tshift = 60;
  while (tsize < 2 * (std::size_t) nin) tsize *= 2, tshift--;
  grow(table, tsize);
  std::fill(table.begin(), table.begin() + tsize, -1);
  grow(coord, 3 * (std::size_t) nin);
  grow(cell_of, (std::size_t) n);
  grow(first, (std::size_t) nin + 1);
  std::fill(first.begin(), first.begin() + nin + 1, 0);
  const double lim = 0x1p62;    // never reached (|x / h| < 2^48 by the margin): a guard
  for (int i = 0; i < n; i++) {
    const double *p = x + 3 * (std::size_t) i;
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) {
      cell_of[i] = -1;
      continue;
    }
    std::int64_t c[3];
    for (int d = 0; d < 3; d++) c[d] = (std::int64_t) std::fmin(lim, std::fmax(-lim, std::floor(p[d] * inv)));
    const int k = find(c[0], c[1], c[2], true);
    cell_of[i] = k;
    first[k + 1]++;
  }

  // points sorted by cell (counting sort, by index within a cell), with their radius
  for (int k = 0; k < ncell; k++) first[k + 1] += first[k];
  grow(xr, 4 * (std::size_t) nin);
  grow(id, (std::size_t) nin);
  for (int i = 0; i < n; i++) {
    const int k = cell_of[i];
    if (k < 0) continue;
    const int s = first[k]++;
    double *q = &xr[4 * (std::size_t) s];
    q[0] = x[3 * (std::size_t) i];
    q[1] = x[3 * (std::size_t) i + 1];
    q[2] = x[3 * (std::size_t) i + 2];
    q[3] = r[i];
    id[s] = i;
  }
  for (int k = ncell; k > 0; k--) first[k] = first[k - 1];
  first[0] = 0;

  grow(gx, (std::size_t) nin);
  grow(gy, (std::size_t) nin);
  grow(gz, (std::size_t) nin);
  grow(gr, (std::size_t) nin);
  grow(gid, (std::size_t) nin);
  grow(hit, (std::size_t) nin);

  // per cell: its neighbours' points gathered once, then for each of its points the
  // pairs, tested without branches into hit[], emitted after
  long npair = 0;
  for (int k = 0; k < ncell; k++) {
    const std::int64_t *q = &coord[3 * (std::size_t) k];
    int ng = 0;
    for (int o = 0; o < 13; o++) {
      const int m = find(q[0] + HALF[o][0], q[1] + HALF[o][1], q[2] + HALF[o][2], false);
      if (m < 0) continue;
      for (int b = first[m]; b < first[m + 1]; b++, ng++) {
        const double *p = &xr[4 * (std::size_t) b];
        gx[ng] = p[0];
        gy[ng] = p[1];
        gz[ng] = p[2];
        gr[ng] = p[3];
        gid[ng] = id[b];
      }
    }
    const int a1 = first[k + 1];
    for (int a = first[k]; a < a1; a++) {
      const double *p = &xr[4 * (std::size_t) a];
      const double xa = p[0], ya = p[1], za = p[2], ra = p[3];
      int nh = 0;
      for (int b = a + 1; b < a1; b++) {
        const double *t = &xr[4 * (std::size_t) b];
        const double dx = xa - t[0], dy = ya - t[1], dz = za - t[2], c = (ra + t[3]) + skin;
        hit[nh] = id[b];
        nh += (c > 0.0) & (dx * dx + dy * dy + dz * dz < c * c);
      }
      for (int g = 0; g < ng; g++) {
        const double dx = xa - gx[g], dy = ya - gy[g], dz = za - gz[g], c = (ra + gr[g]) + skin;
        hit[nh] = gid[g];
        nh += (c > 0.0) & (dx * dx + dy * dy + dz * dz < c * c);
      }
      const int i = id[a];
      for (int e = 0; e < nh; e++) {
        const int j = hit[e];
        if (i < j)
          emit(i, j);
        else
          emit(j, i);
      }
      npair += nh;
    }
  }
  return npair;
}

}    // namespace tbbm

#endif
