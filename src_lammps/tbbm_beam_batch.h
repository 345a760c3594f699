// SPDX-License-Identifier: GPL-2.0-only
// Batched form of the beam step (tbbm_beam.h) for SIMD: BATCH bonds in
// structure-of-arrays form, one branch-free loop over lanes that compilers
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

// Lanes per call: two iterations of 16 lanes (see the flags below), so that the
// out-of-order core overlaps more of the kernel's long dependency chains (kernel
// bench: 32 lanes 0.73x the time of 8, at 8 lanes per iteration)
constexpr int BATCH = 32;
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
  // flag for lanes the scalar code must redo.  The int lanes make GCC vectorise the
  // loop 16 lanes at a time (16 ints fill a 512-bit vector; each double takes two):
  // two independent chains interleaved, which hides the kernel's latencies better
  // than 8 lanes of doubles (kernel bench: 0.85x the time)
  double fa[3][BATCH], ta[3][BATCH], tb[3][BATCH];
  int mode[BATCH];
  int redo[BATCH];
};

// One step, stress check and loads for all lanes of the batch.
inline void beam_step_batch(BeamBatch &b, double dt, const BeamOptions &opt, double shear_factor)
{
  const double twist_on = opt.twisting ? 1.0 : 0.0;
  const double bend_on = opt.bending ? 1.0 : 0.0;
  double *const *col = b.col;
  double out[slot::RB][BATCH];    // the new state (slots LPREV .. TB), blended in below
#if defined(__clang__)
#pragma clang loop vectorize(enable)
#elif defined(__GNUC__)
#pragma GCC ivdep
#endif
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
    // written so that NaN (coincident centres) also goes to the scalar path
    b.redo[l] = !(a2 < RODRIGUES_SERIES_A2) | !(sn2 < CHORD_SERIES_T2 * cs * cs) | !(cs > 0.5) | !(L > 0.0);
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

    // 2b.1: each end's total rotation D <- Rot(w'') Rot(-spin'') Rot(-theta_c'') D,
    // '' = new-frame components, as quaternion products
    double v[3], qs[4], qc[4], qf[4];
    v[0] = -(p0 * x0 + p1 * x1c + p2 * x2);
    v[1] = -(p0 * y0 + p1 * y1 + p2 * y2);
    v[2] = -(p0 * z0 + p1 * z1 + p2 * z2);
    quat_exp_tiny(v, qs);
    v[0] = -(c0 * x0 + c1 * x1c + c2 * x2);
    v[1] = -(c0 * y0 + c1 * y1 + c2 * y2);
    v[2] = -(c0 * z0 + c1 * z1 + c2 * z2);
    quat_exp_tiny(v, qc);
    quat_mul(qs, qc, qf);
    double th[2][3], m[2][3];
    int outside = 0;
#pragma GCC unroll 2
    for (int e = 0; e < 2; e++) {
      const double w0 = e ? wb0 : wa0, w1 = e ? wb1 : wa1, w2 = e ? wb2 : wa2;
      v[0] = (w0 * x0 + w1 * x1c + w2 * x2) * dt;
      v[1] = (w0 * y0 + w1 * y1 + w2 * y2) * dt;
      v[2] = (w0 * z0 + w1 * z1 + w2 * z2) * dt;
      const int o = e ? slot::TB : slot::TA;
      const double t_old[3] = {col[o][l], col[o + 1][l], col[o + 2][l]};
      double qw[4], qd[4], q1[4], q2[4];
      quat_exp_tiny(v, qw);
      quat_exp_series<BATCH_TERMS_EXP>(t_old, qd);
      quat_mul(qf, qd, q1);
      quat_mul(qw, q1, q2);
      quat_log_unit_series(q2, th[e]);    // q2: a product of unit quaternions
      const double s2 = q2[1] * q2[1] + q2[2] * q2[2] + q2[3] * q2[3];
      const double th2 = dot3(th[e], th[e]);
      outside |= !(dot3(v, v) < ROT_TINY_A2) | !(dot3(t_old, t_old) < BATCH_ROT_A2) | !(q2[0] > 0.0) |
          !(s2 < BATCH_ROT_T2 * q2[0] * q2[0]) | !(th2 < BATCH_ROT_A2);
    }
    b.redo[l] |= outside;

    // 2b.3-5: the moments from the rotations
    end_moments(th[0], th[1], twist_on * col[slot::KT][l], bend_on * col[slot::K4][l],
                bend_on * col[slot::K2][l], jacobian_f_series<BATCH_TERMS_JACOBIAN>(dot3(th[0], th[0])),
                jacobian_f_series<BATCH_TERMS_JACOBIAN>(dot3(th[1], th[1])), m[0], m[1]);
    const double max_ = m[0][0], may = m[0][1], maz = m[0][2];
    const double mbx = m[1][0], mby = m[1][1], mbz = m[1][2];
    const double n = col[slot::KA][l] * (L - col[slot::L0][l]);

    out[slot::LPREV][l] = L;
    out[slot::X][l] = x0;
    out[slot::X + 1][l] = x1c;
    out[slot::X + 2][l] = x2;
    out[slot::Y][l] = y0;
    out[slot::Y + 1][l] = y1;
    out[slot::Y + 2][l] = y2;
    out[slot::N][l] = n;
#pragma GCC unroll 3
    for (int c = 0; c < 3; c++) {
      out[slot::TA + c][l] = th[0][c];
      out[slot::TB + c][l] = th[1][c];
    }

    // stresses (section 5) and the failure decision (mode of the largest ratio)
    const double ma2 = may * may + maz * maz, mb2 = mby * mby + mbz * mbz;
    const double bend = col[slot::RB_I][l] * std::sqrt(ma2 > mb2 ? ma2 : mb2);
    const double axial = n * col[slot::INV_A][l];
    const double sy = may + mby, sz = maz + mbz;
    const double q = std::sqrt(sy * sy + sz * sz) * invL;
    const double tension = axial + bend > 0.0 ? axial + bend : 0.0;
    const double compression = bend - axial > 0.0 ? bend - axial : 0.0;
    const double shear = 0.5 * std::fabs(max_) * col[slot::RB_I][l] + shear_factor * q * col[slot::INV_A][l];
    b.mode[l] = failure_mode(tension, shear, compression, col[slot::STR_T][l], col[slot::STR_S][l],
                             col[slot::STR_C][l]);

    // loads on the particles (section 4)
    const double fay = (maz + mbz) * invL, faz = -(may + mby) * invL;
    b.fa[0][l] = n * x0 - fay * y0 - faz * z0;
    b.fa[1][l] = n * x1c - fay * y1 - faz * z1;
    b.fa[2][l] = n * x2 - fay * y2 - faz * z2;
    b.ta[0][l] = -(max_ * x0 + may * y0 + maz * z0);
    b.ta[1][l] = -(max_ * x1c + may * y1 + maz * z1);
    b.ta[2][l] = -(max_ * x2 + may * y2 + maz * z2);
    b.tb[0][l] = -(mbx * x0 + mby * y0 + mbz * z0);
    b.tb[1][l] = -(mbx * x1c + mby * y1 + mbz * z1);
    b.tb[2][l] = -(mbx * x2 + mby * y2 + mbz * z2);

  }

  // the new state in place, column by column, where the lane is done (a separate
  // loop: blending inside the one above makes GCC emit masked accesses it then
  // cannot vectorise)
  int keep[BATCH];
  for (int l = 0; l < BATCH; l++) keep[l] = b.skip[l] | b.redo[l];
  for (int v = slot::LPREV; v < slot::RB; v++)
    for (int l = 0; l < BATCH; l++) col[v][l] = keep[l] ? col[v][l] : out[v][l];
}

}    // namespace tbbm

#endif
