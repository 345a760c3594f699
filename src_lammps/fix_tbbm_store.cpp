// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: fix tbbm/store (see fix_tbbm_store.h)

   Per-atom record, for exchange and restart (doubles):
     nbonds ncontacts selfid nbond0
     nbonds x (partner state v_0 .. v_{width-1})      (width: the bond law's)
     ncontacts x (partner xi_x xi_y xi_z)
   A restart record is preceded by its length.
------------------------------------------------------------------------- */

#include "fix_tbbm_store.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "pair_tbbm.h"

#include "tbbm_beam_batch.h"

#include <algorithm>
#include <cstring>

using namespace LAMMPS_NS;
using namespace tbbm;

namespace {
constexpr int HEAD = 4;    // nbonds ncontacts selfid nbond0
constexpr int CONTACT_WIDTH = 4;
}    // namespace

// doubles of one atom's exchange record
int FixTBBMStore::record_doubles(int nbonds, int ncontacts) const
{
  return HEAD + nbonds * (2 + width) + ncontacts * CONTACT_WIDTH;
}

/* ---------------------------------------------------------------------- */

FixTBBMStore::FixTBBMStore(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), selfid(nullptr), nbond0(nullptr), fb0(nullptr), nb0(nullptr), fb1(nullptr), nb1(nullptr),
    fc(nullptr), nc(nullptr)
{
  if (narg != 5 || strcmp(arg[3], "law") != 0 || !bond_law_named(arg[4]))
    error->all(FLERR, "fix tbbm/store takes 'law beam' or 'law truss' after the group (pair_style tbbm creates it)");
  law = bond_law_named(arg[4]);
  width = law->width;
  col.resize(width);
  restart_peratom = 1;
  create_attribute = 1;    // atoms created later start without bonds
  maxexchange_dynamic = 1;    // records vary in length: Comm sizes its buffers by maxexchange
  maxexchange = HEAD;
  resize_pool(0);
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

FixTBBMStore::~FixTBBMStore()
{
  // unfix tbbm_store: the pair style must not go on as if its bonds were there (at LAMMPS'
  // end the pair style is gone first, and force with it)
  if (force) {
    auto *pair = dynamic_cast<PairTBBM *>(force->pair_match("tbbm", 1));
    if (pair) pair->store_deleted(this, (bigint) nrec + ncrec);
  }
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(fb0);
  memory->destroy(nb0);
  memory->destroy(fb1);
  memory->destroy(nb1);
  memory->destroy(fc);
  memory->destroy(nc);
  memory->destroy(selfid);
  memory->destroy(nbond0);
}

/* ---------------------------------------------------------------------- */

double FixTBBMStore::memory_usage()
{
  double bytes = (double) atom->nmax * (6 * sizeof(int) + sizeof(tagint) + sizeof(int));
  bytes += (double) ptag.capacity() * sizeof(tagint) + pstate.capacity() * sizeof(int);
  for (const auto &c : col) bytes += (double) c.capacity() * sizeof(double);
  bytes += (double) (ctag.capacity() + old_ctag.capacity()) * sizeof(tagint);
  bytes += (double) (cxi.capacity() + old_cxi.capacity()) * sizeof(double);
  return bytes;
}

void FixTBBMStore::grow_arrays(int nmax)
{
  memory->grow(fb0, nmax, "tbbm/store:fb0");
  memory->grow(nb0, nmax, "tbbm/store:nb0");
  memory->grow(fb1, nmax, "tbbm/store:fb1");
  memory->grow(nb1, nmax, "tbbm/store:nb1");
  memory->grow(fc, nmax, "tbbm/store:fc");
  memory->grow(nc, nmax, "tbbm/store:nc");
  memory->grow(selfid, nmax, "tbbm/store:selfid");
  memory->grow(nbond0, nmax, "tbbm/store:nbond0");
  // new slots hold no records until an atom is put there (whatever path creates it)
  for (int i = nmax_grown; i < nmax; i++) clear_atom(i);
  nmax_grown = MAX(nmax_grown, nmax);
}

// atom j takes atom i's place (sort, deletion): it takes i's records; j's become garbage
void FixTBBMStore::copy_arrays(int i, int j, int /*delflag*/)
{
  fb0[j] = fb0[i];
  nb0[j] = nb0[i];
  fb1[j] = fb1[i];
  nb1[j] = nb1[i];
  fc[j] = fc[i];
  nc[j] = nc[i];
  selfid[j] = selfid[i];
  nbond0[j] = nbond0[i];
  layout_version++;
}

void FixTBBMStore::set_arrays(int i)
{
  clear_atom(i);
  layout_version++;
}

void FixTBBMStore::clear_atom(int i)
{
  fb0[i] = nb0[i] = fb1[i] = nb1[i] = fc[i] = nc[i] = 0;
  selfid[i] = 0;
  nbond0[i] = 0;
}

/* ---------------------------------------------------------------------- */

int FixTBBMStore::record_size(int i) const
{
  return record_doubles(bond_count(i), nc[i]);
}

int FixTBBMStore::pack_exchange(int i, double *buf)
{
  int m = 0;
  const int n = bond_count(i);
  buf[m++] = n;
  buf[m++] = nc[i];
  buf[m++] = selfid[i];
  buf[m++] = nbond0[i];
  for (int k = 0; k < n; k++) {
    const int r = bond_record(i, k);
    buf[m++] = ptag[r];
    buf[m++] = pstate[r];
    for (int v = 0; v < width; v++) buf[m++] = col[v][r];
  }
  for (int k = 0; k < nc[i]; k++) {
    const int r = fc[i] + k;
    buf[m++] = ctag[r];
    for (int c = 0; c < 3; c++) buf[m++] = cxi[3 * (size_t) r + c];
  }
  return m;
}

int FixTBBMStore::unpack_exchange(int nlocal, double *buf)
{
  int m = 0;
  const int n = (int) buf[m++];
  const int ncon = (int) buf[m++];
  selfid[nlocal] = (tagint) buf[m++];
  nbond0[nlocal] = (int) buf[m++];
  const int first = new_records(n);
  for (int k = 0; k < n; k++) {
    const int r = first + k;
    ptag[r] = (tagint) buf[m++];
    pstate[r] = (int) buf[m++];
    for (int v = 0; v < width; v++) col[v][r] = buf[m++];
  }
  fb0[nlocal] = first;
  nb0[nlocal] = n;
  fb1[nlocal] = nb1[nlocal] = 0;
  const int cfirst = new_contacts(nlocal, ncon);
  for (int k = 0; k < ncon; k++) {
    const int r = cfirst + k;
    ctag[r] = (tagint) buf[m++];
    for (int c = 0; c < 3; c++) cxi[3 * (size_t) r + c] = buf[m++];
  }
  maxexchange = std::max(maxexchange, m);
  layout_version++;
  return m;
}

int FixTBBMStore::pack_restart(int i, double *buf)
{
  const int m = pack_exchange(i, buf + 1);
  buf[0] = m + 1;
  return m + 1;
}

void FixTBBMStore::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  unpack_exchange(nlocal, &extra[nlocal][m + 1]);
}

int FixTBBMStore::size_restart(int i) { return 1 + record_size(i); }

// collective (write_restart calls it on every rank): the largest record of any atom
int FixTBBMStore::maxsize_restart()
{
  int mine = 1 + HEAD, all;
  for (int i = 0; i < atom->nlocal; i++) mine = std::max(mine, size_restart(i));
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, world);
  return all;
}

/* ---------------------------------------------------------------------- */

void FixTBBMStore::resize_pool(int n)
{
  const size_t size = (size_t) n + BATCH;
  ptag.resize(size, 0);
  pstate.resize(size, INTACT);
  for (auto &c : col) c.resize(size, 0.0);
  nrec = n;
}

void FixTBBMStore::copy_record(int from, int to)
{
  ptag[to] = ptag[from];
  pstate[to] = pstate[from];
  for (auto &c : col) c[to] = c[from];
}

int FixTBBMStore::new_records(int n)
{
  const int first = nrec;
  if ((bigint) nrec + n > MAXSMALLINT)
    error->one(FLERR, "fix tbbm/store: more than {} bond records on one rank; use more ranks", MAXSMALLINT);
  resize_pool(nrec + n);
  layout_version++;
  return first;
}

void FixTBBMStore::add_bond(int i, tagint partner_id, int st, const double *s)
{
  const int n = bond_count(i);
  int first;
  if (nb1[i] == 0 && fb0[i] + nb0[i] == nrec && n > 0) {
    first = fb0[i];
    new_records(1);
  } else {    // move the atom's records to the end, then append
    first = new_records(n + 1);
    for (int k = 0; k < n; k++) copy_record(bond_record(i, k), first + k);
  }
  const int r = first + n;
  ptag[r] = partner_id;
  pstate[r] = st;
  put(r, s);
  fb0[i] = first;
  nb0[i] = n + 1;
  fb1[i] = nb1[i] = 0;
  maxexchange = std::max(maxexchange, record_size(i));
}

void FixTBBMStore::keep_bonds(int i, const std::vector<char> &keep)
{
  const int n = bond_count(i);
  std::vector<int> kept;
  for (int k = 0; k < n; k++)
    if (keep[k]) kept.push_back(bond_record(i, k));
  // the kept records, in order, to the pool's end (the old ones become garbage until compact)
  const int first = new_records((int) kept.size());
  for (size_t k = 0; k < kept.size(); k++) copy_record(kept[k], first + (int) k);
  fb0[i] = first;
  nb0[i] = (int) kept.size();
  fb1[i] = nb1[i] = 0;
}

void FixTBBMStore::clear_all()
{
  for (int i = 0; i < atom->nlocal; i++) fb0[i] = nb0[i] = fb1[i] = nb1[i] = fc[i] = nc[i] = 0;
  resize_pool(0);
  nintact = 0;
  ctag.clear();
  cxi.clear();
  ncrec = 0;
  layout_version++;
}

/* ---------------------------------------------------------------------- */

int FixTBBMStore::compact(int nlocal)
{
  // new order: per atom its intact bonds, all atoms; then per atom the others
  std::vector<int> order, range(4 * (size_t) nlocal);    // new first/count of both ranges
  order.reserve(nrec);
  for (int pass = 0; pass < 2; pass++) {
    for (int i = 0; i < nlocal; i++) {
      const int n = bond_count(i), start = (int) order.size();
      for (int k = 0; k < n; k++) {
        const int r = bond_record(i, k);
        if ((pstate[r] == INTACT) == (pass == 0)) order.push_back(r);
      }
      range[4 * (size_t) i + 2 * pass] = start;
      range[4 * (size_t) i + 2 * pass + 1] = (int) order.size() - start;
    }
    if (pass == 0) nintact = (int) order.size();
  }
  for (int i = 0; i < nlocal; i++) {
    fb0[i] = range[4 * (size_t) i];
    nb0[i] = range[4 * (size_t) i + 1];
    fb1[i] = range[4 * (size_t) i + 2];
    nb1[i] = range[4 * (size_t) i + 3];
  }
  const int n = (int) order.size();
  // permute one column at a time: the peak is the pool and one column
  {
    std::vector<tagint> t(n + BATCH, 0);
    for (int k = 0; k < n; k++) t[k] = ptag[order[k]];
    ptag.swap(t);
  }
  {
    std::vector<int> t(n + BATCH, INTACT);
    for (int k = 0; k < n; k++) t[k] = pstate[order[k]];
    pstate.swap(t);
  }
  std::vector<double> t;
  for (auto &c : col) {
    t.assign(n + BATCH, 0.0);
    for (int k = 0; k < n; k++) t[k] = c[order[k]];
    c.swap(t);
  }
  nrec = n;
  layout_version++;
  return nintact;
}

/* ---------------------------------------------------------------------- */

void FixTBBMStore::begin_contacts(int nlocal, const std::vector<int> &count)
{
  old_ctag.swap(ctag);
  old_cxi.swap(cxi);
  old_fc.assign(fc, fc + nlocal);
  old_nc.assign(nc, nc + nlocal);
  int total = 0;
  for (int i = 0; i < nlocal; i++) {
    fc[i] = total;
    nc[i] = 0;
    total += count[i];
    maxexchange = std::max(maxexchange, record_doubles(bond_count(i), count[i]));
  }
  ncrec = total;
  ctag.resize(total);
  cxi.resize(3 * (size_t) total);
}

double *FixTBBMStore::add_contact(int a, tagint partner_id)
{
  const int r = fc[a] + nc[a]++;
  ctag[r] = partner_id;
  double *xi = &cxi[3 * (size_t) r];
  xi[0] = xi[1] = xi[2] = 0.0;
  return xi;
}

void FixTBBMStore::set_contacts(int i, const std::vector<tagint> &tags, const std::vector<double> &xi)
{
  const int n = (int) tags.size(), first = new_contacts(i, n);
  for (int k = 0; k < n; k++) {
    ctag[first + k] = tags[k];
    for (int c = 0; c < 3; c++) cxi[3 * (size_t) (first + k) + c] = xi[3 * k + c];
  }
  maxexchange = std::max(maxexchange, record_size(i));
}

// n contact records at the contact pool's end become atom i's; their first index
int FixTBBMStore::new_contacts(int i, int n)
{
  fc[i] = ncrec;
  nc[i] = n;
  ncrec += n;
  ctag.resize(ncrec);
  cxi.resize(3 * (size_t) ncrec);
  return fc[i];
}
