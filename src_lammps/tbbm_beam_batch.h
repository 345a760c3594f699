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
namespace batch_detail {
  // per-lane results of the frame loops, read by the ones after them
  enum : int {
    Z = 0,          // frame axis z (3)
    INV_L = 3,      // 1 / L
    QF = 4,         // quaternion of the frame's turn, Rot(-spin'') Rot(-theta_c'') (4)
    WA = 8,         // end a's spin, then its rotation this step in new-frame components (3)
    WB = 11,        // end b's (3)
    INSIDE = 14,    // 1 while the lane stays in the small-rotation regime
    P = 15,         // mean spin times dt (3)
    R = 18,         // old x axis turned by the mean spin (3)
    Q = 21,         // old y axis turned by the mean spin (3)
    C = 24,         // chord rotation (3)
    NFRAME = 27
  };
}

// One step of the frame of each lane, its rotations by the mean spin and the chord, with
// the increments of both ends in the new frame (docs/model.md sections 2 and 2b.1).  Four loops, as one
// holds more instructions than the out-of-order core can overlap between lanes: its long
// dependency chain (square root, division, chord series, Gram-Schmidt) then sets the time.
inline void batch_frame(const BeamBatch &b, double dt, double (*out)[BATCH], double (*fr)[BATCH])
{
  using namespace batch_detail;
  double *const *col = b.col;
  // the bond axis and length, the ends' spins and their mean (the atoms' data gathered once)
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
      const double wa = b.omega[ia + c], wb = b.omega[ja + c];
      fr[WA + c][l] = wa;
      fr[WB + c][l] = wb;
      fr[P + c][l] = 0.5 * (wa + wb) * dt;
    }
    // written so that NaN (coincident centres) also goes to the scalar path
    fr[INSIDE][l] = L > 0.0 ? 1.0 : 0.0;
  }

  // the old frame turned by the mean spin, Rodrigues by series (valid for |spin| < 0.01)
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const double p0 = fr[P][l], p1 = fr[P + 1][l], p2 = fr[P + 2][l];
    const double a2 = p0 * p0 + p1 * p1 + p2 * p2;
    double s1, s2;
    rodrigues_series(a2, s1, s2);
    const double ox0 = col[slot::X][l], ox1 = col[slot::X + 1][l], ox2 = col[slot::X + 2][l];
    const double oy0 = col[slot::Y][l], oy1 = col[slot::Y + 1][l], oy2 = col[slot::Y + 2][l];
    // x1 = R(spin) xprev
    double tv0 = p1 * ox2 - p2 * ox1, tv1 = p2 * ox0 - p0 * ox2, tv2 = p0 * ox1 - p1 * ox0;
    double tt0 = p1 * tv2 - p2 * tv1, tt1 = p2 * tv0 - p0 * tv2, tt2 = p0 * tv1 - p1 * tv0;
    fr[R][l] = ox0 + s1 * tv0 + s2 * tt0;
    fr[R + 1][l] = ox1 + s1 * tv1 + s2 * tt1;
    fr[R + 2][l] = ox2 + s1 * tv2 + s2 * tt2;
    // y1 = R(spin) yprev
    tv0 = p1 * oy2 - p2 * oy1;
    tv1 = p2 * oy0 - p0 * oy2;
    tv2 = p0 * oy1 - p1 * oy0;
    tt0 = p1 * tv2 - p2 * tv1;
    tt1 = p2 * tv0 - p0 * tv2;
    tt2 = p0 * tv1 - p1 * tv0;
    fr[Q][l] = oy0 + s1 * tv0 + s2 * tt0;
    fr[Q + 1][l] = oy1 + s1 * tv1 + s2 * tt1;
    fr[Q + 2][l] = oy2 + s1 * tv2 + s2 * tt2;
    fr[INSIDE][l] = a2 < RODRIGUES_SERIES_A2 ? fr[INSIDE][l] : 0.0;
  }

  // the minimal rotation x1 -> x (series branch of the scalar code) and the new y and z
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const double x0 = out[slot::X][l], x1c = out[slot::X + 1][l], x2 = out[slot::X + 2][l];
    const double r0 = fr[R][l], r1 = fr[R + 1][l], r2 = fr[R + 2][l];
    const double q0 = fr[Q][l], q1 = fr[Q + 1][l], q2 = fr[Q + 2][l];
    const double k0 = r1 * x2 - r2 * x1c, k1 = r2 * x0 - r0 * x2, k2 = r0 * x1c - r1 * x0;
    const double cs = r0 * x0 + r1 * x1c + r2 * x2;
    const double sn2 = k0 * k0 + k1 * k1 + k2 * k2;
    double per_sine, inv_1pc;
    chord_series(sn2, cs, per_sine, inv_1pc);
    fr[C][l] = per_sine * k0;
    fr[C + 1][l] = per_sine * k1;
    fr[C + 2][l] = per_sine * k2;

    // y = R(theta_c) y1, Gram-Schmidt, Newton normalisation
    const double kq0 = k1 * q2 - k2 * q1, kq1 = k2 * q0 - k0 * q2, kq2 = k0 * q1 - k1 * q0;
    const double kdy = (k0 * q0 + k1 * q1 + k2 * q2) * inv_1pc;
    double y0 = cs * q0 + kq0 + kdy * k0, y1 = cs * q1 + kq1 + kdy * k1, y2 = cs * q2 + kq2 + kdy * k2;
    const double yx = y0 * x0 + y1 * x1c + y2 * x2;
    y0 -= yx * x0;
    y1 -= yx * x1c;
    y2 -= yx * x2;
    const double nrm = 1.5 - 0.5 * (y0 * y0 + y1 * y1 + y2 * y2);
    y0 *= nrm;
    y1 *= nrm;
    y2 *= nrm;
    out[slot::Y][l] = y0;
    out[slot::Y + 1][l] = y1;
    out[slot::Y + 2][l] = y2;
    fr[Z][l] = x1c * y2 - x2 * y1;
    fr[Z + 1][l] = x2 * y0 - x0 * y2;
    fr[Z + 2][l] = x0 * y1 - x1c * y0;
    const bool inside = (sn2 < CHORD_SERIES_T2 * cs * cs) & (cs > 0.5);
    fr[INSIDE][l] = inside ? fr[INSIDE][l] : 0.0;
  }

  // 2b.1: the frame's part of each end's update, Rot(-spin'') Rot(-theta_c''), '' =
  // new-frame components, and the ends' own increments w'' dt
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const double x[3] = {out[slot::X][l], out[slot::X + 1][l], out[slot::X + 2][l]};
    const double y[3] = {out[slot::Y][l], out[slot::Y + 1][l], out[slot::Y + 2][l]};
    const double z[3] = {fr[Z][l], fr[Z + 1][l], fr[Z + 2][l]};
    const double p[3] = {fr[P][l], fr[P + 1][l], fr[P + 2][l]};
    const double c[3] = {fr[C][l], fr[C + 1][l], fr[C + 2][l]};
    double v[3], qs[4], qc[4], qf[4];
    v[0] = -dot3(p, x);
    v[1] = -dot3(p, y);
    v[2] = -dot3(p, z);
    quat_exp_tiny(v, qs);
    v[0] = -dot3(c, x);
    v[1] = -dot3(c, y);
    v[2] = -dot3(c, z);
    quat_exp_tiny(v, qc);
    quat_mul(qs, qc, qf);
    for (int k = 0; k < 4; k++) fr[QF + k][l] = qf[k];
    bool inside = true;
    for (int w = WA; w <= WB; w += WB - WA) {
      const double om[3] = {fr[w][l], fr[w + 1][l], fr[w + 2][l]};
      v[0] = dot3(om, x) * dt;
      v[1] = dot3(om, y) * dt;
      v[2] = dot3(om, z) * dt;
      inside = inside & (dot3(v, v) < ROT_TINY_A2);
      for (int k = 0; k < 3; k++) fr[w + k][l] = v[k];
    }
    fr[INSIDE][l] = inside ? fr[INSIDE][l] : 0.0;
  }
}

// 2b.1 for both ends: D <- Rot(w'') Rot(-spin'') Rot(-theta_c'') D, as quaternion products,
// the old rotations from the slots TA and TB of col, the new ones into those of out (one loop:
// the two ends' chains are independent, so the core overlaps them).
inline void batch_ends(double *const *col, double (*out)[BATCH], double (*fr)[BATCH])
{
  using namespace batch_detail;
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const double qf[4] = {fr[QF][l], fr[QF + 1][l], fr[QF + 2][l], fr[QF + 3][l]};
    bool inside = true;
#pragma GCC unroll 2
    for (int e = 0; e < 2; e++) {
      const int o = e ? slot::TB : slot::TA, w = e ? WB : WA;
      const double t[3] = {col[o][l], col[o + 1][l], col[o + 2][l]};
      const double v[3] = {fr[w][l], fr[w + 1][l], fr[w + 2][l]};
      double qw[4], qd[4], q1[4], q2[4], th[3];
      quat_exp_tiny(v, qw);
      quat_exp_series<BATCH_TERMS_EXP>(t, qd);
      quat_mul(qf, qd, q1);
      quat_mul(qw, q1, q2);
      quat_log_unit_series(q2, th);    // q2: a product of unit quaternions
      const double s2 = q2[1] * q2[1] + q2[2] * q2[2] + q2[3] * q2[3];
      inside = inside & (dot3(t, t) < BATCH_ROT_A2) & (q2[0] > 0.0) & (s2 < BATCH_ROT_T2 * q2[0] * q2[0]) &
          (dot3(th, th) < BATCH_ROT_A2);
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
  batch_ends(col, out, fr);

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
