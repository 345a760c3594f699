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
// Cells: edge h = (2 max r + skin)(1 + m), the margin m = 2^-20 + 2^-48 max|x| / (2 max r
// + skin) absorbing the rounding of x / h, so two points that pass the test above are
// certain to sit in the same or adjacent cells (m stays ~2^-20 until the points spread
// over 2^28 cells; beyond, the cells grow so that |x / h| < 2^48).  Cell (X, Y, Z) =
// floor(x / h), negative ones included.  The cells are grouped in rows (X, Y), found by an
// open-addressing hash of (X, Y) that compares both exactly (64-bit integers: no
// wrap-around, no aliasing of far cells); a row's points are sorted by (Z, index).  Each
// cell meets its 13 forward neighbours through 5 rows: its own (Z + 1) and (X+1, Y-1),
// (X+1, Y), (X+1, Y+1), (X, Y+1) (Z - 1 .. Z + 1), so 4 hash look-ups per row.
//
// Order: deterministic for a given input.  Rows are numbered in the order their first
// point (lowest index) appears and visited in that order, each row's cells by increasing
// Z; in a cell A, for each point a of A by increasing index: its pairs with the later
// points of A, then with the points of A + (0,0,1), then of the rows (1,-1), (1,0), (1,1),
// (0,1), each with Z - 1, Z, Z + 1, every cell's points by increasing index.
//
// Odd input: a point with a NaN or infinite coordinate is left out (no pair can pass the
// test with it) and costs nothing else; a NaN radius fails the test for all its pairs
// and is ignored in max r; radius 0 is a point (pairs within the skin; none when
// skin = 0 too, as then c = 0).  When 2 max r + skin is not > 0 (or NaN) no pair can
// pass and none is looked for, nor when it is below 1 / DBL_MAX (c * c underflows to 0).
// An infinite radius puts every point in one cell (correct, O(N^2)).
// The test of std::isfinite needs IEEE arithmetic: do not build with -ffinite-math-only.
//
// The buffers are members kept between calls: once warmed up to the largest n, a build
// allocates nothing.  Not thread-safe per object.
class CellPairs {
 public:
  // Returns the number of pairs emitted.
  template <class Emit> long build(int n, const double *x, const double *r, double skin, Emit &&emit);

  int cells() const { return ncell; }       // occupied cells of the last build
  int rows() const { return nrow; }         // occupied rows (X, Y) of the last build
  double edge() const { return h; }         // the cell edge (0 when nothing to find)

 private:
  struct Key {
    std::int64_t z;
    int i;
    bool operator<(const Key &o) const { return z < o.z || (z == o.z && i < o.i); }
  };

  int ncell = 0, nrow = 0;
  double h = 0.0;
  std::vector<int> row_of;                  // per input point: its row, -1 if left out
  std::vector<std::int64_t> zc;             // per input point: its Z
  std::vector<int> first;                   // row k holds sorted points first[k] .. first[k+1]-1
  std::vector<std::int64_t> coord;          // (X, Y) of each row
  std::vector<int> table;                   // open addressing: row number or -1
  std::vector<Key> key;                     // the points sorted by row, then (Z, index)
  std::vector<double> xr;                   // sorted points: x, y, z, r
  std::vector<std::int64_t> sz;             // sorted points: Z
  std::vector<int> id;                      // sorted points: input index
  std::vector<double> gx, gy, gz, gr;       // the points of one cell's 13 neighbours
  std::vector<int> gid, hit;                // their input indices; the pairs of one point
  std::size_t tsize = 0;                    // table slots in use, 2^(64 - tshift)
  int tshift = 64;

  // row number of (a, b), or -1 (insert: a new number for a new row).  The slot is the
  // top bits of a multiplicative hash (each depends on every bit of a and b).
  int find(std::int64_t a, std::int64_t b, bool insert)
  {
    const std::uint64_t hash = ((std::uint64_t) a * 0x9E3779B97F4A7C15ULL + (std::uint64_t) b) * 0xC2B2AE3D27D4EB4FULL;
    const std::size_t mask = tsize - 1;
    for (std::size_t s = hash >> tshift;; s = (s + 1) & mask) {
      const int k = table[s];
      if (k < 0) {
        if (!insert) return -1;
        table[s] = nrow;
        coord[2 * (std::size_t) nrow] = a;
        coord[2 * (std::size_t) nrow + 1] = b;
        return nrow++;
      }
      if (coord[2 * (std::size_t) k] == a && coord[2 * (std::size_t) k + 1] == b) return k;
    }
  }
  template <class T> static void grow(std::vector<T> &v, std::size_t size)
  {
    if (v.size() < size) v.resize(size);
  }

  // the rows after (0, 0) that hold forward neighbours, with Z - 1 .. Z + 1
  static constexpr int NEXT_ROWS[4][2] = {{1, -1}, {1, 0}, {1, 1}, {0, 1}};
};

template <class Emit> long CellPairs::build(int n, const double *x, const double *r, double skin, Emit &&emit)
{
  ncell = nrow = 0;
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
    for (int d = 0; d < 3; d++) xmax = std::max(xmax, std::fabs(p[d]));
  }
  const double reach = (rmax + rmax) + skin;    // >= every c of the test
  if (nin < 2 || !(reach > 0.0)) return 0;
  h = reach * (1.0 + (0x1p-20 + 0x1p-48 * (xmax / reach)));
  const double inv = 1.0 / h;
  if (!(inv < INFINITY)) {    // h < 1 / DBL_MAX: every c * c underflows to 0, nothing passes
    h = 0.0;
    return 0;
  }

  // the rows, numbered as they first appear
  tsize = 16;
  tshift = 60;
  while (tsize < 2 * (std::size_t) nin) tsize *= 2, tshift--;
  grow(table, tsize);
  std::fill(table.begin(), table.begin() + tsize, -1);
  grow(coord, 2 * (std::size_t) nin);
  grow(row_of, (std::size_t) n);
  grow(zc, (std::size_t) n);
  grow(first, (std::size_t) nin + 1);
  std::fill(first.begin(), first.begin() + nin + 1, 0);
  // floor(x / h), finite (x and 1 / h are); the clamp is never reached (|x / h| < 2^48 by
  // the margin), a guard
  auto cell = [inv](double v) {
    const double u = std::floor(v * inv), lim = 0x1p62;
    return (std::int64_t) (u < -lim ? -lim : (u > lim ? lim : u));
  };
  for (int i = 0; i < n; i++) {
    const double *p = x + 3 * (std::size_t) i;
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) {
      row_of[i] = -1;
      continue;
    }
    const int k = find(cell(p[0]), cell(p[1]), true);
    row_of[i] = k;
    zc[i] = cell(p[2]);
    first[k + 1]++;
  }

  // points sorted by row (counting sort), then in each row by (Z, index)
  for (int k = 0; k < nrow; k++) first[k + 1] += first[k];
  grow(key, (std::size_t) nin);
  for (int i = 0; i < n; i++)
    if (row_of[i] >= 0) key[first[row_of[i]]++] = Key{zc[i], i};
  for (int k = nrow; k > 0; k--) first[k] = first[k - 1];
  first[0] = 0;
  for (int k = 0; k < nrow; k++)
    if (first[k + 1] - first[k] > 1) std::sort(key.begin() + first[k], key.begin() + first[k + 1]);
  grow(xr, 4 * (std::size_t) nin);
  grow(sz, (std::size_t) nin);
  grow(id, (std::size_t) nin);
  for (int s = 0; s < nin; s++) {
    const int i = key[s].i;
    double *q = &xr[4 * (std::size_t) s];
    q[0] = x[3 * (std::size_t) i];
    q[1] = x[3 * (std::size_t) i + 1];
    q[2] = x[3 * (std::size_t) i + 2];
    q[3] = r[i];
    sz[s] = key[s].z;
    id[s] = i;
  }
  grow(gx, (std::size_t) nin);
  grow(gy, (std::size_t) nin);
  grow(gz, (std::size_t) nin);
  grow(gr, (std::size_t) nin);
  grow(gid, (std::size_t) nin);
  grow(hit, (std::size_t) nin);

  // per cell: its neighbours' points gathered once, then for each of its points the
  // pairs, tested without branches into hit[], emitted after
  long npair = 0;
  auto gather = [&](int b, int &ng) {
    const double *p = &xr[4 * (std::size_t) b];
    gx[ng] = p[0];
    gy[ng] = p[1];
    gz[ng] = p[2];
    gr[ng] = p[3];
    gid[ng++] = id[b];
  };
  for (int k = 0; k < nrow; k++) {
    // the forward rows present: their ranges, and a cursor at the first point of Z >= Z_A - 1
    int nb = 0, cur[4], end[4];
    for (const auto &o : NEXT_ROWS) {
      const int m = find(coord[2 * (std::size_t) k] + o[0], coord[2 * (std::size_t) k + 1] + o[1], false);
      if (m < 0) continue;
      cur[nb] = first[m];
      end[nb++] = first[m + 1];
    }
    const int re = first[k + 1];
    for (int a0 = first[k], a1; a0 < re; a0 = a1) {
      const std::int64_t z = sz[a0];
      for (a1 = a0 + 1; a1 < re && sz[a1] == z; a1++) {
      }
      ncell++;
      int ng = 0;
      for (int b = a1; b < re && sz[b] == z + 1; b++) gather(b, ng);
      for (int t = 0; t < nb; t++) {
        while (cur[t] < end[t] && sz[cur[t]] < z - 1) cur[t]++;
        for (int b = cur[t]; b < end[t] && sz[b] <= z + 1; b++) gather(b, ng);
      }
      for (int a = a0; a < a1; a++) {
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
  }
  return npair;
}

}    // namespace tbbm

#endif
