// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: create_tbbm_bonds command.

   create_tbbm_bonds group-ID keyword value ...
   create_tbbm_bonds single ID1 ID2 keyword value ...

   The lower-tag atom of each pair keeps the bond (its rank creates it), so
   the set of bonds and their random strengths do not depend on rank count.
------------------------------------------------------------------------- */

#include "create_tbbm_bonds.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "neighbor.h"
#include "pair_tbbm.h"
#include "utils.h"

#include "tbbm_strength.h"

#include <cmath>
#include <cstring>
#include <vector>

using namespace LAMMPS_NS;
using namespace tbbm;

/* ---------------------------------------------------------------------- */

void CreateTBBMBonds::command(int narg, char **arg)
{
  if (narg < 1) error->all(FLERR, "create_tbbm_bonds: expected group-ID or 'single ID1 ID2', then keywords");
  if (domain->box_exist == 0) error->all(FLERR, "create_tbbm_bonds: the simulation box is not defined yet");
  pair = PairTBBM::require(lmp, "create_tbbm_bonds");

  const bool single = strcmp(arg[0], "single") == 0;
  int iarg = 1;
  tagint id1 = 0, id2 = 0;
  int igroup = -1;
  if (single) {
    if (narg < 3) error->all(FLERR, "create_tbbm_bonds single: expected two atom IDs");
    id1 = utils::tnumeric(FLERR, arg[1], false, lmp);
    id2 = utils::tnumeric(FLERR, arg[2], false, lmp);
    if (id1 <= 0 || id2 <= 0 || id1 == id2)
      error->all(FLERR, "create_tbbm_bonds single: atom IDs must be two different positive IDs, got {} {}", arg[1],
                 arg[2]);
    iarg = 3;
  } else {
    igroup = group->find(arg[0]);
    if (igroup < 0) error->all(FLERR, "create_tbbm_bonds: group {} does not exist", arg[0]);
  }

  double multiplier = 1.2;
  bool contact_radius = false;
  double rb_given = -1.0;
  seed = 12345;
  shared = false;
  while (iarg < narg) {
    if (iarg + 2 > narg) error->all(FLERR, "create_tbbm_bonds: keyword {} needs a value", arg[iarg]);
    const std::string key = arg[iarg];
    const char *val = arg[iarg + 1];
    if (key == "multiplier") {
      multiplier = utils::numeric(FLERR, val, false, lmp);
      if (!(multiplier >= 1.0 && multiplier <= 3.0))
        error->all(FLERR, "create_tbbm_bonds: keyword multiplier must be in [1, 3], got {}", val);
    } else if (key == "radius") {
      if (strcmp(val, "physical") == 0)
        contact_radius = false;
      else if (strcmp(val, "contact") == 0)
        contact_radius = true;
      else
        error->all(FLERR, "create_tbbm_bonds: keyword radius must be physical or contact, got {}", val);
    } else if (key == "seed") {
      seed = utils::inumeric(FLERR, val, false, lmp);
      if (seed <= 0) error->all(FLERR, "create_tbbm_bonds: keyword seed must be a positive integer, got {}", val);
    } else if (key == "strengths") {
      if (strcmp(val, "independent") == 0)
        shared = false;
      else if (strcmp(val, "shared") == 0)
        shared = true;
      else
        error->all(FLERR, "create_tbbm_bonds: keyword strengths must be independent or shared, got {}", val);
    } else if (key == "bond_radius" && single) {
      rb_given = utils::numeric(FLERR, val, false, lmp);
      if (!(rb_given > 0.0)) error->all(FLERR, "create_tbbm_bonds: keyword bond_radius must be > 0, got {}", val);
    } else {
      error->all(FLERR,
                 "create_tbbm_bonds: unknown keyword {} (allowed: multiplier, radius, seed, strengths{})", key,
                 single ? ", bond_radius" : "");
    }
    iarg += 2;
  }

  // init (creates the pair's storage), then make ghosts reach the bonding range
  lmp->init();
  double rmax_local = 0.0, rmax;
  for (int i = 0; i < atom->nlocal; i++) rmax_local = MAX(rmax_local, atom->radius[i]);
  MPI_Allreduce(&rmax_local, &rmax, 1, MPI_DOUBLE, MPI_MAX, world);
  double reach = multiplier * 2.0 * rmax;
  if (single) {
    // the explicit pair may be farther apart than touching: reach its distance
    double p[6] = {0, 0, 0, 0, 0, 0}, all[6];
    for (int m = 0; m < 2; m++) {
      const int i = pair->find_atom(m ? id2 : id1);
      if (i >= 0 && i < atom->nlocal)
        for (int c = 0; c < 3; c++) p[3 * m + c] = atom->x[i][c];
    }
    MPI_Allreduce(p, all, 6, MPI_DOUBLE, MPI_SUM, world);
    double d[3] = {all[3] - all[0], all[4] - all[1], all[5] - all[2]};
    domain->minimum_image(FLERR, d);
    reach = MAX(reach, norm3(d));
  }
  if (comm->cutghostuser < 1.01 * reach) comm->cutghostuser = 1.01 * reach;
  domain->pbc();
  domain->reset_box();
  comm->setup();
  if (neighbor->style) neighbor->setup_bins();
  comm->exchange();
  comm->borders();

  double **x = atom->x;
  double *radius = atom->radius;
  tagint *tag = atom->tag;
  const int nlocal = atom->nlocal, nall = atom->nlocal + atom->nghost;

  bigint created = 0;
  if (single) {
    const tagint ta = MIN(id1, id2), tb = MAX(id1, id2);
    for (tagint id : {ta, tb}) {
      const int m = pair->find_atom(id);
      bigint own = (m >= 0 && m < nlocal) ? 1 : 0, exist;
      MPI_Allreduce(&own, &exist, 1, MPI_LMP_BIGINT, MPI_SUM, world);
      if (exist == 0) error->all(FLERR, "create_tbbm_bonds single: atom ID {} does not exist", id);
    }
    const int i = pair->find_atom(ta);
    if (i >= 0 && i < nlocal) {
      int j = pair->find_atom(tb);
      if (j < 0)
        error->one(FLERR, "create_tbbm_bonds single: atom {} is not within the ghost cutoff of atom {}", tb, ta);
      j = domain->closest_image(i, j);
      const double rb = rb_given > 0.0 ? rb_given : (contact_radius ? -multiplier : -1.0);
      if (add_bond(i, j, rb)) created++;
    }
  } else {
    const int groupbit = group->bitmask[igroup];
    int *mask = atom->mask;
    // cell list of local and ghost atoms of the group, cells of size reach
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (int i = 0; i < nall; i++)
      for (int c = 0; c < 3; c++) {
        lo[c] = MIN(lo[c], x[i][c]);
        hi[c] = MAX(hi[c], x[i][c]);
      }
    int nc[3];
    const double cell = MAX(reach, 1e-300);
    bigint ncell = 1;
    for (int c = 0; c < 3; c++) {
      nc[c] = nall ? MAX(1, (int) std::floor((hi[c] - lo[c]) / cell)) : 1;
      nc[c] = MIN(nc[c], 1024);
      ncell *= nc[c];
    }
    while (ncell > 8 * (bigint) nall + 64) {
      for (int c = 0; c < 3; c++) nc[c] = MAX(1, nc[c] / 2);
      ncell = (bigint) nc[0] * nc[1] * nc[2];
    }
    auto cell_of = [&](const double *p, int *ic) {
      for (int c = 0; c < 3; c++) {
        int k = (int) ((p[c] - lo[c]) / (hi[c] - lo[c] + 1e-300) * nc[c]);
        ic[c] = MAX(0, MIN(nc[c] - 1, k));
      }
    };
    std::vector<int> head(ncell, -1), next(nall, -1);
    for (int i = 0; i < nall; i++) {
      if (!(mask[i] & groupbit)) continue;
      int ic[3];
      cell_of(x[i], ic);
      const bigint m = ((bigint) ic[2] * nc[1] + ic[1]) * nc[0] + ic[0];
      next[i] = head[m];
      head[m] = i;
    }
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      int ic[3];
      cell_of(x[i], ic);
      for (int dz = -1; dz <= 1; dz++)
        for (int dy = -1; dy <= 1; dy++)
          for (int dx = -1; dx <= 1; dx++) {
            const int cx = ic[0] + dx, cy = ic[1] + dy, cz = ic[2] + dz;
            if (cx < 0 || cy < 0 || cz < 0 || cx >= nc[0] || cy >= nc[1] || cz >= nc[2]) continue;
            for (int j = head[((bigint) cz * nc[1] + cy) * nc[0] + cx]; j >= 0; j = next[j]) {
              if (tag[j] <= tag[i]) continue;
              double d[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
              const double lim = multiplier * (radius[i] + radius[j]);
              if (dot3(d, d) > lim * lim) continue;
              if (domain->closest_image(i, j) != j) continue;
              if (add_bond(i, j, contact_radius ? -multiplier : -1.0)) created++;
            }
          }
    }
  }

  bigint total;
  MPI_Allreduce(&created, &total, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  pair->recount_initial_bonds();
  const bigint ngroup = single ? 2 : group->count(igroup);    // collective: outside the rank-0 block
  if (comm->me == 0) {
    if (single)
      utils::logmesg(lmp, "create_tbbm_bonds: created {} bond between atoms {} and {}\n", total, id1, id2);
    else {
      utils::logmesg(lmp,
                     "create_tbbm_bonds: created {} bonds in group {} ({} atoms): {:.3f} bonds per particle "
                     "(contact radius multiplier {}, bond radius from {} radii, seed {})\n",
                     total, arg[0], ngroup, ngroup ? 2.0 * total / ngroup : 0.0, multiplier,
                     contact_radius ? "contact" : "physical", seed);
    }
  }
}

/* ----------------------------------------------------------------------
   add a stress-free bond kept by local atom i (lower tag) with atom j;
   rb > 0: that bond radius; rb < 0: bond radius lambda * |rb| * min(Ri, Rj)
   (|rb| = 1: physical radii; the contact multiplier: contact radii).
   Returns false if the pair already has (or had) a bond.
------------------------------------------------------------------------- */

bool CreateTBBMBonds::add_bond(int i, int j, double rb)
{
  tagint *tag = atom->tag;
  int *type = atom->type;
  if (pair->bonds_of(i).find(tag[j]) >= 0) return false;

  // the bond's material and strengths: the type pair's coefficients (pair_coeff), the
  // strengths drawn from the pair's own stream (seed and the two IDs: independent of the
  // rank count and of the order bonds are made in)
  const PairCoeffs &pc = pair->pair_coeffs(type[i], type[j]);
  if (!pc.complete(BOND))
    error->one(FLERR,
               "create_tbbm_bonds: no bond coefficients for atom types {} {} (give bond_E, bond_nu, lambda, "
               "sigma_c, sigma_t, sigma_s in pair_coeff)",
               type[i], type[j]);
  const double *v = pc.v;
  const double factor = -rb, rmin = MIN(atom->radius[i], atom->radius[j]);
  if (rb < 0.0) rb = factor * v[C_LAMBDA] * rmin;
  // lambda <= 1 keeps a bond within its particles only for physical radii: contact radii or a
  // given bond_radius can make it wider, which the beam and its stresses do not describe
  if (rb > rmin)
    error->one(FLERR,
               "create_tbbm_bonds: the bond of atoms {} and {} would have radius {:.4g} m, more than the smaller "
               "particle's radius {:.4g} m ({}); lower lambda or the multiplier, or use radius physical",
               tag[i], tag[j], rb, rmin,
               factor > 0.0 ? fmt::format("lambda {} x contact multiplier {}", v[C_LAMBDA], factor)
                            : std::string("bond_radius"));
  double d[3];
  for (int c = 0; c < 3; c++) d[c] = atom->x[j][c] - atom->x[i][c];
  const double L0 = norm3(d);
  if (!(L0 > 0.0))
    error->one(FLERR, "create_tbbm_bonds: atoms {} and {} are at the same position (zero-length bond)", tag[i],
               tag[j]);
  if (!(rb > 0.0)) error->one(FLERR, "create_tbbm_bonds: bond radius of atoms {} {} is not > 0", tag[i], tag[j]);

  PairRandom rng((std::uint64_t) seed, (std::uint64_t) MIN(tag[i], tag[j]), (std::uint64_t) MAX(tag[i], tag[j]));
  const Strengths str = draw_strengths(rng, v[C_SIGMA_C], v[C_SIGMA_T], v[C_SIGMA_S], v[C_COV_C], v[C_COV_T],
                                       v[C_COV_S], shared);
  const BeamStiffness kb = beam_stiffness(v[C_BOND_E], v[C_BOND_NU], rb, L0, pair->timoshenko());
  double s[MAX_BOND_WIDTH];
  law_init(pair->bond_law(), s, d, rb, kb, str.c, str.t, str.s);
  pair->bond_store()->add_bond(i, tag[j], INTACT, s);
  return true;
}
