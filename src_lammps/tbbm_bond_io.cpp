/* ----------------------------------------------------------------------
   tbbm: write_tbbm_bonds file / read_tbbm_bonds file

   File format (text, one record per line, numbers at full precision):
     # comment lines
     version 2                                   (the bond-state layout)
     bonds NB
     id_a id_b state  v_0 ... v_{NVALUES-1}     (tbbm::slot layout)
     contacts NC
     id_a id_b xi_x xi_y xi_z
   Records are sorted by (id_a, id_b), so the file does not depend on the
   number of ranks.  read_tbbm_bonds replaces the whole bond and contact
   state of the atoms in the file's records.
------------------------------------------------------------------------- */

#include "tbbm_bond_io.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "pair_tbbm.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace LAMMPS_NS;
using namespace tbbm;

namespace {

// layout of the bond records: 2 = end rotations (section 2b); files without a
// version line hold the end moments of the incremental law
constexpr int BOND_FILE_VERSION = 2;

// gather variable-length records of doubles on rank 0
std::vector<double> gather(LAMMPS *lmp, const std::vector<double> &mine)
{
  MPI_Comm world = lmp->world;
  int nprocs = lmp->comm->nprocs, me = lmp->comm->me;
  int n = (int) mine.size();
  std::vector<int> counts(nprocs), displs(nprocs);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, world);
  std::vector<double> all;
  if (me == 0) {
    int total = 0;
    for (int p = 0; p < nprocs; p++) {
      displs[p] = total;
      total += counts[p];
    }
    all.resize(total);
  }
  MPI_Gatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, 0, world);
  return all;
}

// sort records of width w by their first two entries
void sort_records(std::vector<double> &v, int w)
{
  const size_t n = v.size() / w;
  std::vector<size_t> idx(n);
  for (size_t i = 0; i < n; i++) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
    if (v[a * w] != v[b * w]) return v[a * w] < v[b * w];
    return v[a * w + 1] < v[b * w + 1];
  });
  std::vector<double> out(v.size());
  for (size_t i = 0; i < n; i++) std::copy(v.begin() + idx[i] * w, v.begin() + (idx[i] + 1) * w, out.begin() + i * w);
  v.swap(out);
}

}    // namespace

/* ---------------------------------------------------------------------- */

void WriteTBBMBonds::command(int narg, char **arg)
{
  if (narg != 1) error->all(FLERR, "write_tbbm_bonds: expected one file name");
  PairTBBM *pair = PairTBBM::require(lmp, "write_tbbm_bonds");
  lmp->init();
  int **ib, **ic = atom->iarray[pair->contact_tag_index()];
  double **db, **dc = atom->darray[pair->contact_xi_index()];
  pair->bond_arrays(ib, db);
  const int maxbond = pair->max_bonds(), maxcontact = pair->max_contacts();
  const int wb = 3 + slot::NVALUES, wc = 5;
  tagint *tag = atom->tag;

  std::vector<double> bonds, contacts;
  for (int i = 0; i < atom->nlocal; i++) {
    for (int k = 0; k < maxbond && ib[i][2 * k]; k++) {
      bonds.push_back(tag[i]);
      bonds.push_back(ib[i][2 * k]);
      bonds.push_back(ib[i][2 * k + 1]);
      for (int m = 0; m < slot::NVALUES; m++) bonds.push_back(db[i][k * slot::NVALUES + m]);
    }
    for (int k = 0; k < maxcontact && ic[i][k]; k++) {
      contacts.push_back(tag[i]);
      contacts.push_back(ic[i][k]);
      for (int c = 0; c < 3; c++) contacts.push_back(dc[i][3 * k + c]);
    }
  }
  std::vector<double> ball = gather(lmp, bonds), call = gather(lmp, contacts);

  int ok = 1;
  if (comm->me == 0) {
    FILE *fp = fopen(arg[0], "w");
    if (!fp) ok = 0;
    else {
      sort_records(ball, wb);
      sort_records(call, wc);
      fmt::print(fp, "# tbbm bond state written by write_tbbm_bonds at timestep {}\n", update->ntimestep);
      fmt::print(fp, "# per bond: id_a id_b state(0 intact,1 tension,2 shear,3 compression,4 flip) L0 Lprev "
                     "x[3] y[3] N theta_a[3] theta_b[3] RB ka kt k4 k2 str_c str_t str_s inv_A RB_over_I\n");
      fmt::print(fp, "# per contact: id_a id_b xi[3]\n");
      fmt::print(fp, "version {}\n", BOND_FILE_VERSION);
      fmt::print(fp, "bonds {}\n", ball.size() / wb);
      for (size_t r = 0; r < ball.size() / wb; r++) {
        const double *v = &ball[r * wb];
        fmt::print(fp, "{} {} {}", (tagint) v[0], (tagint) v[1], (int) v[2]);
        for (int m = 3; m < wb; m++) fmt::print(fp, " {:.17g}", v[m]);
        fmt::print(fp, "\n");
      }
      fmt::print(fp, "contacts {}\n", call.size() / wc);
      for (size_t r = 0; r < call.size() / wc; r++) {
        const double *v = &call[r * wc];
        fmt::print(fp, "{} {} {:.17g} {:.17g} {:.17g}\n", (tagint) v[0], (tagint) v[1], v[2], v[3], v[4]);
      }
      fclose(fp);
      utils::logmesg(lmp, "write_tbbm_bonds: wrote {} bonds and {} contacts to {}\n", ball.size() / wb,
                     call.size() / wc, arg[0]);
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, world);
  if (!ok) error->all(FLERR, "write_tbbm_bonds: cannot open file {} for writing", arg[0]);
}

/* ---------------------------------------------------------------------- */

void ReadTBBMBonds::command(int narg, char **arg)
{
  if (narg != 1) error->all(FLERR, "read_tbbm_bonds: expected one file name");
  PairTBBM *pair = PairTBBM::require(lmp, "read_tbbm_bonds");
  lmp->init();
  const int wb = 3 + slot::NVALUES, wc = 5;

  // rank 0 parses, everyone gets the records
  std::vector<double> bonds, contacts;
  std::string problem;
  if (comm->me == 0) {
    FILE *fp = fopen(arg[0], "r");
    if (!fp) problem = fmt::format("cannot open file {}", arg[0]);
    else {
      char line[8192];
      std::vector<double> *dst = nullptr;
      int width = 0;
      long lineno = 0, expect = -1, got = 0;
      int version = -1;
      while (problem.empty() && fgets(line, sizeof(line), fp)) {
        lineno++;
        std::string text = utils::trim(line);
        if (text.empty() || text[0] == '#') continue;
        auto words = utils::split_words(text);
        if (words[0] == "version") {
          version = words.size() == 2 && utils::is_integer(words[1]) ? std::stoi(words[1]) : -1;
          if (version != BOND_FILE_VERSION)
            problem = fmt::format("line {}: version {} is not the bond-state layout {} of this tbbm", lineno,
                                  words.size() == 2 ? words[1] : std::string("?"), BOND_FILE_VERSION);
          continue;
        }
        if ((words[0] == "bonds" || words[0] == "contacts") && version < 0) {
          problem = fmt::format("line {}: no 'version' line before the records: the file was written by tbbm "
                                "0.1 before the energy-consistent bond law (it stores end moments where this "
                                "version stores end rotations); regenerate it with write_tbbm_bonds of this "
                                "version, e.g. by rerunning the input that created it",
                                lineno);
          continue;
        }
        if (words[0] == "bonds" || words[0] == "contacts") {
          if (dst && got != expect) problem = fmt::format("line {}: section has {} records, header said {}", lineno, got, expect);
          dst = words[0] == "bonds" ? &bonds : &contacts;
          width = words[0] == "bonds" ? wb : wc;
          expect = words.size() == 2 ? std::stol(words[1]) : -1;
          got = 0;
          continue;
        }
        if (!dst) problem = fmt::format("line {}: record before a 'bonds' or 'contacts' header", lineno);
        else if ((int) words.size() != width)
          problem = fmt::format("line {}: expected {} numbers, found {}", lineno, width, words.size());
        else {
          for (auto &w : words) {
            if (!utils::is_double(w) && !utils::is_integer(w)) {
              problem = fmt::format("line {}: '{}' is not a number", lineno, w);
              break;
            }
            dst->push_back(std::stod(w));
          }
          got++;
        }
      }
      if (problem.empty() && dst && got != expect)
        problem = fmt::format("last section has {} records, header said {}", got, expect);
      fclose(fp);
    }
  }
  int len = (int) problem.size();
  MPI_Bcast(&len, 1, MPI_INT, 0, world);
  if (len) {
    problem.resize(len);
    MPI_Bcast(&problem[0], len, MPI_CHAR, 0, world);
    error->all(FLERR, "read_tbbm_bonds: {}: {}", arg[0], problem);
  }
  long sizes[2] = {(long) bonds.size(), (long) contacts.size()};
  MPI_Bcast(sizes, 2, MPI_LONG, 0, world);
  bonds.resize(sizes[0]);
  contacts.resize(sizes[1]);
  MPI_Bcast(bonds.data(), (int) sizes[0], MPI_DOUBLE, 0, world);
  MPI_Bcast(contacts.data(), (int) sizes[1], MPI_DOUBLE, 0, world);

  int **ib, **ic = atom->iarray[pair->contact_tag_index()];
  double **db, **dc = atom->darray[pair->contact_xi_index()];
  pair->bond_arrays(ib, db);
  const int maxbond = pair->max_bonds(), maxcontact = pair->max_contacts();
  const int nlocal = atom->nlocal;

  // records name atoms by id: every id must exist somewhere
  std::vector<int> fill(nlocal, 0), cfill(nlocal, 0);
  bigint missing_local = 0, missing = 0;
  tagint first_missing = 0;
  auto local_keeper = [&](double id) {
    const int i = pair->find_atom((tagint) id);
    return (i >= 0 && i < nlocal) ? i : -1;
  };
  for (int i = 0; i < nlocal; i++) {
    for (int k = 0; k < maxbond; k++) ib[i][2 * k] = ib[i][2 * k + 1] = 0;
    for (int k = 0; k < maxcontact; k++) ic[i][k] = 0;
  }
  for (size_t r = 0; r < bonds.size() / wb; r++) {
    const double *v = &bonds[r * wb];
    const int i = local_keeper(v[0]);
    if (i < 0) continue;
    if (!(v[1] > v[0])) error->one(FLERR, "read_tbbm_bonds: bond {} {} must list the lower id first", v[0], v[1]);
    if (fill[i] == maxbond)
      error->one(FLERR, "read_tbbm_bonds: atom {} keeps more than max_bonds = {} bonds", (tagint) v[0], maxbond);
    if (pair->find_atom((tagint) v[1]) < 0 && !missing_local) {
      missing_local = 1;
      first_missing = (tagint) v[1];
    }
    const int k = fill[i]++;
    ib[i][2 * k] = (int) v[1];
    ib[i][2 * k + 1] = (int) v[2];
    for (int m = 0; m < slot::NVALUES; m++) db[i][k * slot::NVALUES + m] = v[3 + m];
  }
  for (size_t r = 0; r < contacts.size() / wc; r++) {
    const double *v = &contacts[r * wc];
    const int i = local_keeper(v[0]);
    if (i < 0) continue;
    if (cfill[i] == maxcontact)
      error->one(FLERR, "read_tbbm_bonds: atom {} has more than max_contacts = {} contacts", (tagint) v[0],
                 maxcontact);
    const int k = cfill[i]++;
    ic[i][k] = (int) v[1];
    for (int c = 0; c < 3; c++) dc[i][3 * k + c] = v[2 + c];
  }
  // keepers must exist: count the records some rank took
  bigint took_local = 0, took = 0;
  for (int i = 0; i < nlocal; i++) took_local += fill[i];
  MPI_Allreduce(&took_local, &took, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  MPI_Allreduce(&missing_local, &missing, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (took != (bigint) (bonds.size() / wb))
    error->all(FLERR, "read_tbbm_bonds: {} of {} bonds name a first atom id that does not exist",
               (bigint) (bonds.size() / wb) - took, (bigint) (bonds.size() / wb));
  if (missing) error->warning(FLERR, "read_tbbm_bonds: bond partner {} is not within reach now (it is checked "
                                     "again when the run starts)", first_missing);
  if (comm->me == 0)
    utils::logmesg(lmp, "read_tbbm_bonds: read {} bonds and {} contacts from {}\n", took, contacts.size() / wc,
                   arg[0]);
}
