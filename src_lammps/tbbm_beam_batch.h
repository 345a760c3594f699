// SPDX-License-Identifier: GPL-2.0-only
// Batched form of the beam step (tbbm_beam.h) for SIMD: BATCH bonds in
// structure-of-arrays form, branch-free loops over the lanes that compilers
// vectorise.  It covers the small-rotation regime, where the scalar code takes
// its series branches: mean spin and chord rotation per step below 0.01 rad,
// each end's rotation per step below 0.01 rad, its total rotation below 0.1 rad
// (tbbm_rotation.h); a lane outside
// it, or a flipped bond, is flagged and the caller repeats it with the scalar
// beam_update.  Pure code; no LAMMPS types.
#ifndef TBBM_BEAM_BATCH_H
#define TBBM_BEAM_BATCH_H

#include "tbbm_beam.h"

#include <cmath>

namespace tbbm {

// Lanes per call: the out-of-order core overlaps several vector iterations of the
// kernel's long dependency chains
constexpr int BATCH = 32;
// Put before each loop over the lanes: its iterations are independent, vectorise it
// (tests/test_vectorisation.py checks from the compiler's report that each such loop is)
#if defined(__clang__)
#define TBBM_LANE_LOOP _Pragma("clang loop vectorize(enable)")
#elif defined(__GNUC__)
#define TBBM_LANE_LOOP _Pragma("GCC ivdep")
#else
#define TBBM_LANE_LOOP
#endif
// BeamBatch reads its state from columns (bench/kernel builds against older layouts too)
#define TBBM_BATCH_COLUMNS 1
// ... and updates them in place
#define TBBM_BATCH_IN_PLACE 1

struct BeamBatch {
  // inputs: positions and half-step angular velocities (3 per atom, contiguous)
  // and, per lane, the offsets 3 i and 3 j of the bond's two atoms
  const double *x, *omega;
  long ia[BATCH], ja[BATCH];
  // bond state: structure of arrays, col[v][l] is tbbm::slot v of lane l (the
  // caller points each column at the batch's first bond; lanes are contiguous, so
  // loads and stores are plain vector ones).  The step updates the slots LPREV ..
  // TB in place, except on the lanes it flags redo (they keep the old state for
  // the scalar path) and on the lanes the caller marks skip (not bonds, or broken)
  double *col[slot::NVALUES];
  int skip[BATCH];
  // outputs: loads on particle a (force, torque) and b (torque), failure mode,
  // flag for lanes the scalar code must redo
  double fa[3][BATCH], ta[3][BATCH], tb[3][BATCH];
  int mode[BATCH];
  int redo[BATCH];
};

// The kernel runs as six loops over the lanes (four for the frame, one for the ends'
// rotations, one for the moments and loads) that pass their results through small arrays:
// each loop keeps few values live, so that it fits the 16 vector registers of AVX2 and SSE2,
// and is short enough for the out-of-order core to overlap lanes.
// The loops compute doubles only: flags are doubles 0/1 set by selects (an int written
// from a double comparison leaves a loop scalar on x86-64, SSE2), and BeamBatch's ints
// are written by the short loop at the end.
//
// The frame's turn is worked in the old frame's components as in beam_update: qR = qc qs of
// the mean spin (qs) and of the chord's minimal rotation (qc), the new frame F_old R(qR), each
// end's rotation conj(qR) Rot(w' dt) D, w' = F_old^T w; here with the polynomial maps.
namespace batch_detail {
  // per-lane results of the frame loops, read by the ones after them
  enum : int {
    Z = 0,          // new frame axis z (3)
    INV_L = 3,      // 1 / L
    QR = 4,         // quaternion of the frame's turn, old-frame components (4)
    WA = 8,         // end a's spin: global, then in old-frame components (3)
    WB = 11,        // end b's (3)
    INSIDE = 14,    // 1 while the lane stays in the small-rotation regime
    XO = 15,        // the new x axis in old-frame components (3)
    ZO = 18,        // old frame axis z (3)
    NFRAME = 21
  };
}

// One step of the frame of each lane (docs/model.md sections 2 and 2b.1), as four loops: one
// holds more instructions than the out-of-order core can overlap between lanes.
inline void batch_frame(const BeamBatch &b, double dt, double (*out)[BATCH], double (*fr)[BATCH])
{
  using namespace batch_detail;
  double *const *col = b.col;
  // the bond axis and length and the ends' spins (the atoms' data gathered once)
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const long ia = b.ia[l], ja = b.ja[l];
    const double dx = b.x[ja] - b.x[ia], dy = b.x[ja + 1] - b.x[ia + 1], dz = b.x[ja + 2] - b.x[ia + 2];
    const double L = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double invL = 1.0 / L;
    out[slot::LPREV][l] = L;
    out[slot::X][l] = dx * invL;
    out[slot::X + 1][l] = dy * invL;
    out[slot::X + 2][l] = dz * invL;
    fr[INV_L][l] = invL;
    for (int c = 0; c < 3; c++) {
      fr[WA + c][l] = b.omega[ia + c];
      fr[WB + c][l] = b.omega[ja + c];
    }
    // written so that NaN (coincident centres) also goes to the scalar path
    fr[INSIDE][l] = L > 0.0 ? 1.0 : 0.0;
  }

  // the new axis and the spins in old-frame components
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const double ox[3] = {col[slot::X][l], col[slot::X + 1][l], col[slot::X + 2][l]};
    const double oy[3] = {col[slot::Y][l], col[slot::Y + 1][l], col[slot::Y + 2][l]};
    double oz[3];
    cross3(ox, oy, oz);
    for (int c = 0; c < 3; c++) fr[ZO + c][l] = oz[c];
    const double x[3] = {out[slot::X][l], out[slot::X + 1][l], out[slot::X + 2][l]};
    fr[XO][l] = dot3(ox, x);
    fr[XO + 1][l] = dot3(oy, x);
    fr[XO + 2][l] = dot3(oz, x);
    for (int w = WA; w <= WB; w += WB - WA) {
      const double om[3] = {fr[w][l], fr[w + 1][l], fr[w + 2][l]};
      fr[w][l] = dot3(ox, om);
      fr[w + 1][l] = dot3(oy, om);
      fr[w + 2][l] = dot3(oz, om);
    }
  }

  // the turn qR = qc qs: qs of the mean spin, qc the minimal rotation taking the spun old
  // axis x1 = R(qs) e1 onto the new one, (1 + cos, x1 x x) / sqrt(2 (1 + cos))
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    double p[3], qs[4];
    for (int c = 0; c < 3; c++) p[c] = 0.5 * dt * (fr[WA + c][l] + fr[WB + c][l]);
    quat_exp_tiny(p, qs);
    double x1[3];
    quat_axis_x(qs, x1);
    const double x[3] = {fr[XO][l], fr[XO + 1][l], fr[XO + 2][l]};
    double k[3];
    cross3(x1, x, k);
    const double cs = dot3(x1, x), sn2 = dot3(k, k);
    const double r = min_rotation_scale_series(cs);
    const double qc[4] = {r * (1.0 + cs), r * k[0], r * k[1], r * k[2]};
    double qr[4];
    quat_mul(qc, qs, qr);
    for (int c = 0; c < 4; c++) fr[QR + c][l] = qr[c];
    const bool inside = (dot3(p, p) < ROT_TINY_A2) & (sn2 < CHORD_SERIES_T2 * cs * cs) & (cs > 0.5);
    fr[INSIDE][l] = inside ? fr[INSIDE][l] : 0.0;
  }

  // the new y = F_old R(qR) e2, Gram-Schmidt against x, Newton normalisation, and z
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const double qr[4] = {fr[QR][l], fr[QR + 1][l], fr[QR + 2][l], fr[QR + 3][l]};
    double c2[3], y[3];
    quat_axis_y(qr, c2);
    const double x[3] = {out[slot::X][l], out[slot::X + 1][l], out[slot::X + 2][l]};
    for (int i = 0; i < 3; i++)
      y[i] = c2[0] * col[slot::X + i][l] + c2[1] * col[slot::Y + i][l] + c2[2] * fr[ZO + i][l];
    axpy3(-dot3(y, x), x, y);
    scale3(1.5 - 0.5 * dot3(y, y), y, y);
    double z[3];
    cross3(x, y, z);
    for (int i = 0; i < 3; i++) {
      out[slot::Y + i][l] = y[i];
      fr[Z + i][l] = z[i];
    }
  }
}

// 2b.1 for both ends: D <- conj(qR) Rot(w' dt) D, as quaternion products, the old rotations
// from the slots TA and TB of col, the new ones into those of out (one loop: the two ends'
// chains are independent, so the core overlaps them).
inline void batch_ends(double *const *col, double dt, double (*out)[BATCH], double (*fr)[BATCH])
{
  using namespace batch_detail;
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const double qrc[4] = {fr[QR][l], -fr[QR + 1][l], -fr[QR + 2][l], -fr[QR + 3][l]};
    bool inside = true;
#pragma GCC unroll 2
    for (int e = 0; e < 2; e++) {
      const int o = e ? slot::TB : slot::TA, w = e ? WB : WA;
      const double t[3] = {col[o][l], col[o + 1][l], col[o + 2][l]};
      const double v[3] = {fr[w][l] * dt, fr[w + 1][l] * dt, fr[w + 2][l] * dt};
      double qw[4], qd[4], q1[4], q2[4], th[3];
      quat_exp_tiny(v, qw);
      quat_exp_series<BATCH_TERMS_EXP>(t, qd);
      quat_mul(qrc, qw, q1);
      quat_mul(q1, qd, q2);
      quat_log_unit_series(q2, th);    // q2: a product of unit quaternions
      const double s2 = q2[1] * q2[1] + q2[2] * q2[2] + q2[3] * q2[3];
      // |th| < 0.1 follows from s2 < BATCH_ROT_T2 q2[0]^2 (to round-off; the next step checks it)
      inside = inside & (dot3(v, v) < ROT_TINY_A2) & (dot3(t, t) < BATCH_ROT_A2) & (q2[0] > 0.0) &
          (s2 < BATCH_ROT_T2 * q2[0] * q2[0]);
      for (int c = 0; c < 3; c++) out[o + c][l] = th[c];
    }
    fr[INSIDE][l] = inside ? fr[INSIDE][l] : 0.0;
  }
}

// One step, stress check and loads for all lanes of the batch.
inline void beam_step_batch(BeamBatch &b, double dt, const BeamOptions &opt, double shear_factor)
{
  using namespace batch_detail;
  const double twist_on = opt.twisting ? 1.0 : 0.0;
  const double bend_on = opt.bending ? 1.0 : 0.0;
  double *const *col = b.col;
  double out[slot::RB][BATCH];    // the new state (slots LPREV .. TB), blended in below
  double fr[NFRAME][BATCH];
  double mode[BATCH];
  batch_frame(b, dt, out, fr);
  batch_ends(col, dt, out, fr);

  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    // 2b.3-5: the moments from the rotations
    const double ta[3] = {out[slot::TA][l], out[slot::TA + 1][l], out[slot::TA + 2][l]};
    const double tb[3] = {out[slot::TB][l], out[slot::TB + 1][l], out[slot::TB + 2][l]};
    double ma[3], mb[3];
    end_moments(ta, tb, twist_on * col[slot::KT][l], bend_on * col[slot::K4][l], bend_on * col[slot::K2][l],
                jacobian_f_series<BATCH_TERMS_JACOBIAN>(dot3(ta, ta)),
                jacobian_f_series<BATCH_TERMS_JACOBIAN>(dot3(tb, tb)), ma, mb);
    const double L = out[slot::LPREV][l], invL = fr[INV_L][l];
    const double n = col[slot::KA][l] * (L - col[slot::L0][l]);
    out[slot::N][l] = n;

    // stresses (section 5) and the failure decision (mode of the largest ratio)
    const double ma2 = ma[1] * ma[1] + ma[2] * ma[2], mb2 = mb[1] * mb[1] + mb[2] * mb[2];
    const double bend = col[slot::RB_I][l] * std::sqrt(ma2 > mb2 ? ma2 : mb2);
    const double axial = n * col[slot::INV_A][l];
    const double sy = ma[1] + mb[1], sz = ma[2] + mb[2];
    const double q = std::sqrt(sy * sy + sz * sz) * invL;
    const double tension = axial + bend > 0.0 ? axial + bend : 0.0;
    const double compression = bend - axial > 0.0 ? bend - axial : 0.0;
    const double shear = 0.5 * std::fabs(ma[0]) * col[slot::RB_I][l] + shear_factor * q * col[slot::INV_A][l];
    mode[l] = failure_mode<double>(tension, shear, compression, col[slot::STR_T][l], col[slot::STR_S][l],
                                   col[slot::STR_C][l]);

    // loads on the particles (section 4)
    const double x[3] = {out[slot::X][l], out[slot::X + 1][l], out[slot::X + 2][l]};
    const double y[3] = {out[slot::Y][l], out[slot::Y + 1][l], out[slot::Y + 2][l]};
    const double z[3] = {fr[Z][l], fr[Z + 1][l], fr[Z + 2][l]};
    const double fay = sz * invL, faz = -sy * invL;
    for (int c = 0; c < 3; c++) {
      b.fa[c][l] = n * x[c] - fay * y[c] - faz * z[c];
      b.ta[c][l] = -(ma[0] * x[c] + ma[1] * y[c] + ma[2] * z[c]);
      b.tb[c][l] = -(mb[0] * x[c] + mb[1] * y[c] + mb[2] * z[c]);
    }
  }

  // the flags as ints, and which lanes keep their old state
  double keep[BATCH];
  int kept = 0;
  for (int l = 0; l < BATCH; l++) {
    b.redo[l] = fr[INSIDE][l] == 0.0;
    b.mode[l] = (int) mode[l];
    keep[l] = b.skip[l] | b.redo[l] ? 1.0 : 0.0;
    kept += b.skip[l] | b.redo[l];
  }
  // the new state in place, column by column: a plain copy where every lane is done (the
  // usual case), else a blend (both values loaded first: a load under a condition needs
  // masked loads, which SSE2 lacks)
  if (kept == 0) {
    for (int v = slot::LPREV; v < slot::RB; v++)
      for (int l = 0; l < BATCH; l++) col[v][l] = out[v][l];
    return;
  }
  for (int v = slot::LPREV; v < slot::RB; v++)
    for (int l = 0; l < BATCH; l++) {
      const double old = col[v][l], fresh = out[v][l];
      col[v][l] = keep[l] != 0.0 ? old : fresh;
    }
}

}    // namespace tbbm

#endif
