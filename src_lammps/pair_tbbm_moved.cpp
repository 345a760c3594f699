// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: pair_style tbbm, bonds whose atoms were moved between runs (set,
   displace_atoms, a bond file read onto other positions).

   A bond alone cannot see a turn about its own axis, but a particle with two
   bonds that are not parallel can: at a run's setup, when some bond moved,
   each particle's turn is fitted to its bonds' directions before (the stored
   frame axis) and after (the positions) by tbbm_fit_rotation.h, and a moved
   bond's frame turns with the mean of its ends' turns, then follows its new
   chord by the minimal rotation (beam_follow_chord).  A rigid turn of a
   bonded body is then recovered exactly.  A particle whose bonds did not
   turn together (a deformation) has no turn; a bond neither of whose ends
   has one (chains, doublets, deformed spots) keeps the minimal rotation and
   is reported.
------------------------------------------------------------------------- */

#include "pair_tbbm.h"

#include "atom.h"
#include "comm.h"

#include "tbbm_fit_rotation.h"

#include <cmath>

using namespace LAMMPS_NS;
using namespace tbbm;

/* ----------------------------------------------------------------------
   a bond moved since its last step: its length or its direction changed
------------------------------------------------------------------------- */

bool PairTBBM::bond_moved(const double *s, const double *d)
{
  double cr[3];
  cross3(s + slot::X, d, cr);
  const double L = norm3(d);
  return std::fabs(L - s[slot::LPREV]) > 1e-12 * s[slot::L0] || norm3(cr) > 1e-12 * L || dot3(d, s + slot::X) < 0.0;
}

/* ----------------------------------------------------------------------
   end_turn: per local and ghost atom its fitted turn (q, 4 values) and
   whether it is known (1 or 0); empty when no bond moved anywhere
------------------------------------------------------------------------- */

void PairTBBM::fit_end_turns()
{
  end_turn.clear();
  const double *xf = atom->x[0];
  const int nb = store->intact_end();
  double s[slot::NVALUES], d[3];
  int any = 0;
  for (int r = 0; r < nb && !any; r++) {
    if (store->state(r) != INTACT) continue;
    for (int c = 0; c < 3; c++) d[c] = xf[3 * partners.j[r] + c] - xf[3 * partners.i[r] + c];
    store->get(r, s);
    any = bond_moved(s, d);
  }
  int any_all;
  MPI_Allreduce(&any, &any_all, 1, MPI_INT, MPI_MAX, world);
  if (!any_all) return;

  const int nall = atom->nlocal + atom->nghost;
  std::vector<double> sums((size_t) FIT_WIDTH * nall, 0.0);
  for (int r = 0; r < nb; r++) {
    if (store->state(r) != INTACT) continue;
    for (int c = 0; c < 3; c++) d[c] = xf[3 * partners.j[r] + c] - xf[3 * partners.i[r] + c];
    const double L = norm3(d);
    if (!(L > 0.0)) continue;
    scale3(1.0 / L, d, d);
    store->get(r, s);
    fit_add_bond(s + slot::X, d, &sums[(size_t) FIT_WIDTH * partners.i[r]]);
    fit_add_bond(s + slot::X, d, &sums[(size_t) FIT_WIDTH * partners.j[r]]);
  }
  double *saved = commbuf.vec;
  const int saved_width = commbuf.width;
  commbuf.vec = sums.data();
  commbuf.width = FIT_WIDTH;
  comm->reverse_comm(this);    // ghosts' bonds onto their owners

  end_turn.assign((size_t) 5 * nall, 0.0);
  for (int i = 0; i < atom->nlocal; i++) {
    double *t = &end_turn[(size_t) 5 * i];
    t[4] = fit_rotation(&sums[(size_t) FIT_WIDTH * i], t) == FIT_RIGID ? 1.0 : 0.0;
  }
  commbuf.vec = end_turn.data();
  commbuf.width = 5;
  comm->forward_comm(this);
  commbuf.vec = saved;
  commbuf.width = saved_width;
}

/* ----------------------------------------------------------------------
   at a run's setup, bond record s (partner vector d, ends i and j): turn
   its frame with its ends when they turned (fit_end_turns) and follow the
   chord when it moved.  moved[] collects what report_moved_bonds says.
   Returns false when the bond turned by 90 degrees or more (it breaks at
   the first step).
------------------------------------------------------------------------- */

bool PairTBBM::follow_moved_bond(double *s, const double *d, int i, int j, double *moved, bool &changed)
{
  const bool here = bond_moved(s, d);
  double q[4];
  const bool turned = !end_turn.empty() &&
      bond_turn(&end_turn[(size_t) 5 * i], end_turn[(size_t) 5 * i + 4] != 0.0, &end_turn[(size_t) 5 * j],
                end_turn[(size_t) 5 * j + 4] != 0.0, q) &&
      std::fabs(q[1]) + std::fabs(q[2]) + std::fabs(q[3]) > 1e-13;
  changed = here || turned;
  if (!changed) return true;
  double cr[3];
  cross3(s + slot::X, d, cr);
  const double L = norm3(d);
  moved[0] += 1.0;
  moved[1] = std::fmax(moved[1], std::fabs(L - s[slot::LPREV]) / s[slot::L0]);
  moved[2] = std::fmax(moved[2], std::atan2(norm3(cr), dot3(d, s + slot::X)));
  double keep[slot::NVALUES];
  for (int v = 0; v < slot::NVALUES; v++) keep[v] = s[v];
  if (turned) {
    double x[3], y[3];
    quat_rotate(q, s + slot::X, x);
    quat_rotate(q, s + slot::Y, y);
    copy3(x, s + slot::X);
    copy3(y, s + slot::Y);
  } else if (here) {
    // neither end fitted: the turn about the bond's own axis is unknown; what it can
    // misturn are the bending moments (normal to the axis)
    double ma[3], mb[3];
    beam_moments(s, opt.beam, ma, mb);
    moved[4] += 1.0;
    moved[5] = std::fmax(moved[5], std::fmax(std::hypot(ma[1], ma[2]), std::hypot(mb[1], mb[2])));
  }
  if (beam_follow_chord(s, d)) return true;
  for (int v = 0; v < slot::NVALUES; v++) s[v] = keep[v];    // flipped: left for the first step to break
  return false;
}
