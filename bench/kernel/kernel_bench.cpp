// SPDX-License-Identifier: GPL-2.0-only
// Micro-benchmark of the beam kernels alone (no LAMMPS): ns per bond update of
// the batched (SIMD) step that the pair style runs for bonds in the small-rotation
// regime, and of the scalar step that handles the rest.  Built by
// bench/bench_kernel.py against this checkout's src_lammps/ or an older one's,
// so the same driver measures the kernel before and after a change.
#include "tbbm_beam_batch.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace tbbm;

int main(int argc, char **argv)
{
  const int nbond = argc > 1 ? std::atoi(argv[1]) : 18000;    // the paper's agglomerate: 18,003
  const int reps = argc > 2 ? std::atoi(argv[2]) : 200;
  const double dt = 7.72e-8, R = 0.75e-3, L0 = 2 * R;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // bond k joins atoms 2k and 2k+1; positions and spins of an impact (|omega| ~ 1e3 rad/s)
  std::vector<double> x(6L * nbond), w(6L * nbond), state((size_t) nbond * slot::NVALUES);
  for (int k = 0; k < nbond; k++) {
    double d[3] = {L0 + 1e-6 * u(rng), 1e-6 * u(rng), 1e-6 * u(rng)};
    for (int c = 0; c < 3; c++) {
      x[6L * k + c] = 0.01 * u(rng);
      x[6L * k + 3 + c] = x[6L * k + c] + d[c];
      w[6L * k + c] = 1e3 * u(rng);
      w[6L * k + 3 + c] = 1e3 * u(rng);
    }
    double *s = state.data() + (size_t) k * slot::NVALUES;
    const double rb = 0.45 * R;
    beam_init(s, d, rb, beam_stiffness(3e9, 0.4, rb, L0, true), 1e12, 1e12, 1e12);
  }
  BeamBatch b;
#ifdef TBBM_BATCH_COLUMNS
  // the pair style keeps its bonds in columns: slot v of bond k at cols[v * nbond + k]
  std::vector<double> cols((size_t) nbond * slot::NVALUES);
  for (int k = 0; k < nbond; k++)
    for (int v = 0; v < slot::NVALUES; v++) cols[(size_t) v * nbond + k] = state[(size_t) k * slot::NVALUES + v];
#else
  b.base = state.data();
#endif
  b.x = x.data();
  b.omega = w.data();
  double sink = 0.0;
  long redone = 0;
  auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; r++)
    for (int start = 0; start + BATCH <= nbond; start += BATCH) {
      for (int l = 0; l < BATCH; l++) {
        const int k = start + l;
        b.ia[l] = 6L * k;
        b.ja[l] = 6L * k + 3;
#ifndef TBBM_BATCH_COLUMNS
        b.off[l] = (long) k * slot::NVALUES;
#endif
#ifdef TBBM_BATCH_IN_PLACE
        b.skip[l] = 0;
#endif
      }
#ifdef TBBM_BATCH_COLUMNS
      for (int v = 0; v < slot::NVALUES; v++) b.col[v] = cols.data() + (size_t) v * nbond + start;
#endif
      beam_step_batch(b, dt, BeamOptions(), 4.0 / 3.0);
      for (int l = 0; l < BATCH; l++) {
#if defined(TBBM_BATCH_IN_PLACE)
        // the kernel wrote the state into the columns
#elif defined(TBBM_BATCH_COLUMNS)
        for (int v = slot::LPREV; v < slot::RB; v++) cols[(size_t) v * nbond + start + l] = b.s[v][l];
#else
        double *s = state.data() + (size_t) (start + l) * slot::NVALUES;
        for (int v = slot::LPREV; v < slot::RB; v++) s[v] = b.s[v][l];
#endif
        sink += b.fa[0][l] + b.ta[1][l] + b.tb[2][l];
        redone += b.redo[l];
      }
    }
  auto t1 = std::chrono::steady_clock::now();
  const double batch_ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / ((double) reps * nbond);

  // scalar step (the path of large rotations), same bonds
  const int sreps = reps / 4 > 0 ? reps / 4 : 1;
  t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < sreps; r++)
    for (int k = 0; k < nbond; k++) {
      double *s = state.data() + (size_t) k * slot::NVALUES;
      double d[3];
      for (int c = 0; c < 3; c++) d[c] = x[6L * k + 3 + c] - x[6L * k + c];
      double fa[3], ta[3], tb[3];
#if defined(TBBM_BOND_LAW) && TBBM_BOND_LAW >= 2
      beam_update(s, d, &w[6L * k], &w[6L * k + 3], dt);
      double ma[3], mb[3];
      beam_moments(s, BeamOptions(), ma, mb);
      sink += beam_failure(s, beam_stress(s, ma, mb, 4.0 / 3.0));
      beam_particle_loads(s, ma, mb, fa, ta, tb);
#else
      beam_update(s, d, &w[6L * k], &w[6L * k + 3], dt, BeamOptions());
      sink += beam_failure(s, beam_stress(s, 4.0 / 3.0));
      beam_particle_loads(s, fa, ta, tb);
#endif
      sink += fa[0] + ta[1] + tb[2];
    }
  t1 = std::chrono::steady_clock::now();
  const double scalar_ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / ((double) sreps * nbond);
  std::printf("bonds %d reps %d batch_ns %.2f scalar_ns %.2f redone %ld sink %.3g\n", nbond, reps, batch_ns,
              scalar_ns, redone, sink);
  return 0;
}
