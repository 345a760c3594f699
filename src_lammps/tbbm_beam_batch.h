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

// The kernel runs as three loops over the lanes (the frame, the ends' rotations, the
// moments and loads) that pass their results through small arrays: each loop keeps few
// values live, so that it fits the 16 vector registers of AVX2 and SSE2 without spills.
// The loops compute doubles only: flags are doubles 0/1 set by selects (an int written
// from a double comparison leaves a loop scalar on x86-64, SSE2), and BeamBatch's ints
// are written by the short loop at the end.
namespace batch_detail {
  // per-lane results of the frame loop, read by the next two
  enum : int {
    Z = 0,          // frame axis z (3)
    INV_L = 3,      // 1 / L
    QF = 4,         // quaternion of the frame's turn, Rot(-spin'') Rot(-theta_c'') (4)
    WA = 8,         // end a's rotation this step, new-frame components (3)
    WB = 11,        // end b's (3)
    INSIDE = 14,    // 1 while the lane stays in the small-rotation regime
    NFRAME = 15
  };
}

// One step of the frame of each lane, its rotations by the mean spin and the chord, with
// the increments of both ends in the new frame (sections 2 and 2b.1).
inline void batch_frame(const BeamBatch &b, double dt, double (*out)[BATCH], double (*fr)[BATCH])
{
  using namespace batch_detail;
  double *const *col = b.col;
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const long ia = b.ia[l], ja = b.ja[l];
    const double dx = b.x[ja] - b.x[ia], dy = b.x[ja + 1] - b.x[ia + 1], dz = b.x[ja + 2] - b.x[ia + 2];
    const double wa0 = b.omega[ia], wa1 = b.omega[ia + 1], wa2 = b.omega[ia + 2];
    const double wb0 = b.omega[ja], wb1 = b.omega[ja + 1], wb2 = b.omega[ja + 2];
    const double L = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double invL = 1.0 / L;
    const double x0 = dx * invL, x1c = dy * invL, x2 = dz * invL;

    // mean spin, Rodrigues by series (valid for |spin| < 0.01)
    const double p0 = 0.5 * (wa0 + wb0) * dt;
    const double p1 = 0.5 * (wa1 + wb1) * dt;
    const double p2 = 0.5 * (wa2 + wb2) * dt;
    const double a2 = p0 * p0 + p1 * p1 + p2 * p2;
    double s1, s2;
    rodrigues_series(a2, s1, s2);

    const double ox0 = col[slot::X][l], ox1 = col[slot::X + 1][l], ox2 = col[slot::X + 2][l];
    const double oy0 = col[slot::Y][l], oy1 = col[slot::Y + 1][l], oy2 = col[slot::Y + 2][l];
    // x1 = R(spin) xprev
    double tv0 = p1 * ox2 - p2 * ox1, tv1 = p2 * ox0 - p0 * ox2, tv2 = p0 * ox1 - p1 * ox0;
    double tt0 = p1 * tv2 - p2 * tv1, tt1 = p2 * tv0 - p0 * tv2, tt2 = p0 * tv1 - p1 * tv0;
    const double r0 = ox0 + s1 * tv0 + s2 * tt0, r1 = ox1 + s1 * tv1 + s2 * tt1, r2 = ox2 + s1 * tv2 + s2 * tt2;
    // y1 = R(spin) yprev
    tv0 = p1 * oy2 - p2 * oy1;
    tv1 = p2 * oy0 - p0 * oy2;
    tv2 = p0 * oy1 - p1 * oy0;
    tt0 = p1 * tv2 - p2 * tv1;
    tt1 = p2 * tv0 - p0 * tv2;
    tt2 = p0 * tv1 - p1 * tv0;
    const double q0 = oy0 + s1 * tv0 + s2 * tt0, q1 = oy1 + s1 * tv1 + s2 * tt1, q2 = oy2 + s1 * tv2 + s2 * tt2;

    // minimal rotation x1 -> x, series branch of the scalar code
    const double k0 = r1 * x2 - r2 * x1c, k1 = r2 * x0 - r0 * x2, k2 = r0 * x1c - r1 * x0;
    const double cs = r0 * x0 + r1 * x1c + r2 * x2;
    const double sn2 = k0 * k0 + k1 * k1 + k2 * k2;
    double per_sine, inv_1pc;
    chord_series(sn2, cs, per_sine, inv_1pc);
    const double c0 = per_sine * k0, c1 = per_sine * k1, c2 = per_sine * k2;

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
    const double z0 = x1c * y2 - x2 * y1, z1 = x2 * y0 - x0 * y2, z2 = x0 * y1 - x1c * y0;

    // 2b.1: the frame's part of each end's update, Rot(-spin'') Rot(-theta_c''), '' =
    // new-frame components, and the ends' own increments w'' dt
    double v[3], qs[4], qc[4];
    v[0] = -(p0 * x0 + p1 * x1c + p2 * x2);
    v[1] = -(p0 * y0 + p1 * y1 + p2 * y2);
    v[2] = -(p0 * z0 + p1 * z1 + p2 * z2);
    quat_exp_tiny(v, qs);
    v[0] = -(c0 * x0 + c1 * x1c + c2 * x2);
    v[1] = -(c0 * y0 + c1 * y1 + c2 * y2);
    v[2] = -(c0 * z0 + c1 * z1 + c2 * z2);
    quat_exp_tiny(v, qc);
    double qf[4];
    quat_mul(qs, qc, qf);
    const double va0 = (wa0 * x0 + wa1 * x1c + wa2 * x2) * dt, va1 = (wa0 * y0 + wa1 * y1 + wa2 * y2) * dt,
                 va2 = (wa0 * z0 + wa1 * z1 + wa2 * z2) * dt;
    const double vb0 = (wb0 * x0 + wb1 * x1c + wb2 * x2) * dt, vb1 = (wb0 * y0 + wb1 * y1 + wb2 * y2) * dt,
                 vb2 = (wb0 * z0 + wb1 * z1 + wb2 * z2) * dt;

    // written so that NaN (coincident centres) also goes to the scalar path
    const bool inside = (a2 < RODRIGUES_SERIES_A2) & (sn2 < CHORD_SERIES_T2 * cs * cs) & (cs > 0.5) & (L > 0.0) &
        (va0 * va0 + va1 * va1 + va2 * va2 < ROT_TINY_A2) & (vb0 * vb0 + vb1 * vb1 + vb2 * vb2 < ROT_TINY_A2);
    fr[INSIDE][l] = inside ? 1.0 : 0.0;
    out[slot::LPREV][l] = L;
    out[slot::X][l] = x0;
    out[slot::X + 1][l] = x1c;
    out[slot::X + 2][l] = x2;
    out[slot::Y][l] = y0;
    out[slot::Y + 1][l] = y1;
    out[slot::Y + 2][l] = y2;
    fr[Z][l] = z0;
    fr[Z + 1][l] = z1;
    fr[Z + 2][l] = z2;
    fr[INV_L][l] = invL;
    for (int c = 0; c < 4; c++) fr[QF + c][l] = qf[c];
    fr[WA][l] = va0;
    fr[WA + 1][l] = va1;
    fr[WA + 2][l] = va2;
    fr[WB][l] = vb0;
    fr[WB + 1][l] = vb1;
    fr[WB + 2][l] = vb2;
  }
}

// 2b.1 for one end: D <- Rot(w'') Rot(-spin'') Rot(-theta_c'') D, as quaternion products;
// t_old, t_new: the end's slots TA or TB (old state, new state), w: its increment in fr.
inline void batch_end(const double *const *t_old, double (*t_new)[BATCH], double (*fr)[BATCH], int w)
{
  using namespace batch_detail;
  TBBM_LANE_LOOP
  for (int l = 0; l < BATCH; l++) {
    const double t[3] = {t_old[0][l], t_old[1][l], t_old[2][l]};
    const double v[3] = {fr[w][l], fr[w + 1][l], fr[w + 2][l]};
    const double qf[4] = {fr[QF][l], fr[QF + 1][l], fr[QF + 2][l], fr[QF + 3][l]};
    double qw[4], qd[4], q1[4], q2[4], th[3];
    quat_exp_tiny(v, qw);
    quat_exp_series<BATCH_TERMS_EXP>(t, qd);
    quat_mul(qf, qd, q1);
    quat_mul(qw, q1, q2);
    quat_log_unit_series(q2, th);    // q2: a product of unit quaternions
    const double s2 = q2[1] * q2[1] + q2[2] * q2[2] + q2[3] * q2[3];
    const bool inside = (dot3(t, t) < BATCH_ROT_A2) & (q2[0] > 0.0) & (s2 < BATCH_ROT_T2 * q2[0] * q2[0]) &
        (dot3(th, th) < BATCH_ROT_A2);
    fr[INSIDE][l] = inside ? fr[INSIDE][l] : 0.0;
    for (int c = 0; c < 3; c++) t_new[c][l] = th[c];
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
  batch_end(col + slot::TA, out + slot::TA, fr, WA);
  batch_end(col + slot::TB, out + slot::TB, fr, WB);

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
  for (int l = 0; l < BATCH; l++) {
    b.redo[l] = fr[INSIDE][l] == 0.0;
    b.mode[l] = (int) mode[l];
    keep[l] = b.skip[l] | b.redo[l] ? 1.0 : 0.0;
  }
  // the new state in place, column by column, where the lane is done (both values
  // loaded first: a load under a condition needs masked loads, which SSE2 lacks)
  for (int v = slot::LPREV; v < slot::RB; v++)
    for (int l = 0; l < BATCH; l++) {
      const double kept = col[v][l], fresh = out[v][l];
      col[v][l] = keep[l] != 0.0 ? kept : fresh;
    }
}

}    // namespace tbbm

#endif
