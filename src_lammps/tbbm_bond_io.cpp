// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: write_tbbm_bonds file / read_tbbm_bonds file

   File format (text, one record per line, numbers at full precision):
     # comment lines
     version 2                                   (the bond-state layout)
     law beam|truss                              (the bond law; absent: beam)
     bonds NB
     id_a id_b state  v_0 ... v_{width-1}       (the law's layout, tbbm_bond_law.h)
     contacts NC
     id_a id_b xi_x xi_y xi_z
     wall FIX-ID NW                              (one section per fix tbbm/wall)
     id xi_x xi_y xi_z
   Records are sorted by (id_a, id_b), so the file does not depend on the
   number of ranks.  read_tbbm_bonds replaces the whole bond and contact
   state of the atoms in the file's records.
------------------------------------------------------------------------- */

#include "tbbm_bond_io.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_tbbm_wall.h"
#include "modify.h"
#include "force.h"
#include "pair_tbbm.h"
#include "update.h"
#include "utils.h"

#include "tbbm_bond_law.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace LAMMPS_NS;
using namespace tbbm;

namespace {

// layout of the bond records: 2 = end rotations (docs/model.md section 2b); files without a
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

// the order of records of width w sorted by their first two entries
std::vector<size_t> sorted_order(const std::vector<double> &v, int w)
{
  const size_t n = v.size() / w;
  std::vector<size_t> idx(n);
  for (size_t i = 0; i < n; i++) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
    if (v[a * w] != v[b * w]) return v[a * w] < v[b * w];
    return v[a * w + 1] < v[b * w + 1];
  });
  return idx;
}


// Read a bond file: records of each section with their line numbers.  Returns the
// problem ("" if none).
std::string parse(const char *path, const BondLaw &law, std::vector<double> &bonds, std::vector<long> &bond_line,
                  std::vector<double> &contacts, std::vector<long> &contact_line, std::vector<std::string> &walls,
                  std::vector<double> &wall_rec, std::vector<long> &wall_line)
{
  const int wb = 3 + law.width, wc = 5;
  const BondLaw *file_law = &bond_law(LAW_BEAM);
  FILE *fp = fopen(path, "r");
  if (!fp) return fmt::format("cannot open file {}", path);
  std::string problem;
  char line[8192];
  std::vector<double> *dst = nullptr;
  std::vector<long> *dst_line = nullptr;
  int width = 0;
  long lineno = 0, expect = -1, got = 0;
  int version = -1;
  bool seen[2] = {false, false};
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
    if (words[0] == "law") {
      file_law = words.size() == 2 ? bond_law_named(words[1].c_str()) : nullptr;
      if (!file_law)
        problem = fmt::format("line {}: expected 'law beam' or 'law truss'", lineno);
      else if (file_law->id != law.id)
        problem = fmt::format("line {}: the file holds bonds of law {}, the pair style's law is {} "
                              "(pair_style tbbm law {})", lineno, file_law->name, law.name, file_law->name);
      continue;
    }
    if (words[0] == "bonds" && file_law->id != law.id && problem.empty()) {
      problem = fmt::format("line {}: the file holds bonds of law beam (no 'law' line), the pair style's law is {}",
                            lineno, law.name);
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
    if (words[0] == "wall") {
      if (dst && got != expect)
        problem = fmt::format("line {}: section has {} records, header said {}", lineno, got, expect);
      else if (words.size() != 3 || !utils::is_integer(words[2]) || std::stol(words[2]) < 0)
        problem = fmt::format("line {}: expected 'wall FIX-ID COUNT'", lineno);
      else if (std::find(walls.begin(), walls.end(), words[1]) != walls.end())
        problem = fmt::format("line {}: a second section for wall {}", lineno, words[1]);
      if (problem.empty()) walls.push_back(words[1]);
      dst = &wall_rec;
      dst_line = &wall_line;
      width = 4;
      expect = problem.empty() ? std::stol(words[2]) : -1;
      got = 0;
      continue;
    }
    if (words[0] == "bonds" || words[0] == "contacts") {
      const int which = words[0] == "bonds" ? 0 : 1;
      if (dst && got != expect)
        problem = fmt::format("line {}: section has {} records, header said {}", lineno, got, expect);
      else if (words.size() != 2 || !utils::is_integer(words[1]) || std::stol(words[1]) < 0)
        problem = fmt::format("line {}: expected '{} COUNT'", lineno, words[0]);
      else if (seen[which])
        problem = fmt::format("line {}: a second '{}' section", lineno, words[0]);
      seen[which] = true;
      dst = which ? &contacts : &bonds;
      dst_line = which ? &contact_line : &bond_line;
      width = which ? wc : wb;
      expect = problem.empty() ? std::stol(words[1]) : -1;
      got = 0;
      continue;
    }
    if (!dst) problem = fmt::format("line {}: record before a 'bonds' or 'contacts' header", lineno);
    else if ((int) words.size() != width)
      problem = fmt::format("line {}: expected {} numbers, found {}", lineno, width, words.size());
    else {
      if (dst == &wall_rec) dst->push_back((double) (walls.size() - 1));
      for (auto &w : words) {
        if (!utils::is_double(w) && !utils::is_integer(w)) {
          problem = fmt::format("line {}: '{}' is not a number", lineno, w);
          break;
        }
        dst->push_back(std::stod(w));
      }
      dst_line->push_back(lineno);
      got++;
    }
  }
  fclose(fp);
  if (!problem.empty()) return problem;
  if (dst && got != expect) return fmt::format("last section has {} records, header said {}", got, expect);
  if (version < 0) return "no 'version' line: not a write_tbbm_bonds file (an empty file is not an empty state)";
  if (!seen[0] || !seen[1])
    return fmt::format("no '{}' section (a state without any writes 'bonds 0' and 'contacts 0')",
                       seen[0] ? "contacts" : "bonds");
  return "";
}

// Every record must be a state the pair style can have produced.
std::string check_records(const BondLaw &law, const std::vector<double> &bonds, const std::vector<long> &bond_line,
                          const std::vector<double> &contacts, const std::vector<long> &contact_line,
                          const std::vector<double> &wall_rec, const std::vector<long> &wall_line)
{
  std::set<std::pair<double, double>> on_wall;
  for (size_t r = 0; r < wall_rec.size() / 5; r++) {
    const double *v = &wall_rec[r * 5];
    for (int m = 1; m < 5; m++)
      if (!std::isfinite(v[m])) return fmt::format("line {}: value {} is not finite", wall_line[r], m);
    if (!(v[1] >= 1.0 && v[1] == std::floor(v[1])))
      return fmt::format("line {}: atom id {} must be a positive integer", wall_line[r], v[1]);
    if (!on_wall.insert({v[0], v[1]}).second)
      return fmt::format("line {}: atom {} is listed twice for this wall", wall_line[r], (long) v[1]);
  }
  const int wb = 3 + law.width, wc = 5;
  auto is_id = [](double v) { return v >= 1.0 && v == std::floor(v) && v < 9.0e15; };
  std::set<std::pair<double, double>> bonded, intact, touching;
  for (size_t r = 0; r < bonds.size() / wb; r++) {
    const double *v = &bonds[r * wb];
    const double *s = v + 3;
    const long line = bond_line[r];
    for (int m = 0; m < wb; m++)
      if (!std::isfinite(v[m])) return fmt::format("line {}: value {} is not finite", line, m + 1);
    if (!is_id(v[0]) || !is_id(v[1]) || !(v[0] < v[1]))
      return fmt::format("line {}: atom ids {} {} must be positive integers, the lower first", line, v[0], v[1]);
    if (!(v[2] >= INTACT && v[2] <= BROKEN_FLIP && v[2] == std::floor(v[2])))
      return fmt::format("line {}: state {} is not 0 (intact) .. 4 (flipped)", line, v[2]);
    if (!bonded.insert({v[0], v[1]}).second)
      return fmt::format("line {}: bond {} {} is listed twice", line, (long) v[0], (long) v[1]);
    if (v[2] == INTACT) intact.insert({v[0], v[1]});
    const char *bad = law_check(law, s);
    if (bad) return fmt::format("line {}: bond {} {}: {}", line, (long) v[0], (long) v[1], bad);
  }
  for (size_t r = 0; r < contacts.size() / wc; r++) {
    const double *v = &contacts[r * wc];
    const long line = contact_line[r];
    for (int m = 0; m < wc; m++)
      if (!std::isfinite(v[m])) return fmt::format("line {}: value {} is not finite", line, m + 1);
    if (!is_id(v[0]) || !is_id(v[1]) || !(v[0] < v[1]))
      return fmt::format("line {}: atom ids {} {} must be positive integers, the lower first", line, v[0], v[1]);
    if (!touching.insert({v[0], v[1]}).second)
      return fmt::format("line {}: contact {} {} is listed twice", line, (long) v[0], (long) v[1]);
    if (intact.count({v[0], v[1]}))
      return fmt::format("line {}: contact {} {} is also an intact bond", line, (long) v[0], (long) v[1]);
  }
  return "";
}

}    // namespace

/* ---------------------------------------------------------------------- */

void WriteTBBMBonds::command(int narg, char **arg)
{
  if (narg != 1) error->all(FLERR, "write_tbbm_bonds: expected one file name");
  PairTBBM *pair = PairTBBM::require(lmp, "write_tbbm_bonds");
  lmp->init();
  FixTBBMStore *store = pair->bond_store();
  const BondLaw &law = pair->bond_law();
  const int wb = 3 + law.width, wc = 5;
  tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;

  // the records go to rank 0 in chunks of keeper IDs, so that no rank holds the whole state
  // a second time: local atoms by ID, and the section sizes first (the headers need them)
  std::vector<std::pair<tagint, int>> by_id(nlocal);
  bigint counts[2] = {0, 0}, totals[2];
  tagint maxtag_local = 0, maxtag;
  for (int i = 0; i < nlocal; i++) {
    by_id[i] = {tag[i], i};
    counts[0] += store->bond_count(i);
    counts[1] += store->contact_count(i);
    maxtag_local = MAX(maxtag_local, tag[i]);
  }
  std::sort(by_id.begin(), by_id.end());
  MPI_Allreduce(counts, totals, 2, MPI_LMP_BIGINT, MPI_SUM, world);
  MPI_Allreduce(&maxtag_local, &maxtag, 1, MPI_LMP_TAGINT, MPI_MAX, world);

  int ok = 1;
  FILE *fp = nullptr;
  if (comm->me == 0) {
    fp = fopen(arg[0], "w");
    if (!fp) ok = 0;
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, world);
  if (!ok) error->all(FLERR, "write_tbbm_bonds: cannot open file {} for writing", arg[0]);
  if (fp) {
    fmt::print(fp, "# tbbm bond state written by write_tbbm_bonds at timestep {}\n", update->ntimestep);
    fmt::print(fp, "# per bond: id_a id_b state(0 intact,1 tension,2 shear,3 compression,4 flip)");
    for (int m = 0; m < law.width; m++) fmt::print(fp, " {}", law.names[m]);
    fmt::print(fp, "\n# per contact: id_a id_b xi[3]; per wall contact (fix tbbm/wall ID): id xi[3]\n");
    fmt::print(fp, "version {}\n", BOND_FILE_VERSION);
    if (law.id != LAW_BEAM) fmt::print(fp, "law {}\n", law.name);
  }
  constexpr tagint CHUNK = 2048;    // keeper IDs per round (some 2 MB of records)
  for (int section = 0; section < 2; section++) {
    if (fp) fmt::print(fp, "{} {}\n", section ? "contacts" : "bonds", totals[section]);
    size_t next = 0;
    for (tagint lo = 1; lo <= maxtag; lo += CHUNK) {
      std::vector<double> mine;
      for (; next < by_id.size() && by_id[next].first < lo + CHUNK; next++) {
        const int i = by_id[next].second;
        if (section == 0) {
          const BondSlots b = pair->bonds_of(i);
          for (int k = 0, n = b.count(); k < n; k++) {
            mine.push_back(tag[i]);
            mine.push_back(b.partner(k));
            mine.push_back(b.state(k));
            for (int m = 0; m < law.width; m++) mine.push_back(b.value(k, m));
          }
        } else {
          for (int k = 0; k < store->contact_count(i); k++) {
            const int r = store->contact_record(i, k);
            mine.push_back(tag[i]);
            mine.push_back(store->contact_partner(r));
            for (int c = 0; c < 3; c++) mine.push_back(store->contact_xi(r)[c]);
          }
        }
      }
      std::vector<double> all = gather(lmp, mine);
      if (!fp) continue;
      const int w = section ? wc : wb;
      for (const size_t r : sorted_order(all, w)) {
        const double *v = &all[r * w];
        if (section == 0) {
          fmt::print(fp, "{} {} {}", (tagint) v[0], (tagint) v[1], (int) v[2]);
          for (int m = 3; m < wb; m++) fmt::print(fp, " {:.17g}", v[m]);
          fmt::print(fp, "\n");
        } else
          fmt::print(fp, "{} {} {:.17g} {:.17g} {:.17g}\n", (tagint) v[0], (tagint) v[1], v[2], v[3], v[4]);
      }
    }
  }

  // every fix tbbm/wall: the tangential spring of the atoms touching it
  size_t nwall = 0, nwalls = 0;
  for (Fix *fix : modify->get_fix_by_style("^tbbm/wall$")) {
    double **h = static_cast<FixTBBMWall *>(fix)->tangential_history();
    std::vector<double> mine;
    for (int i = 0; i < nlocal; i++)
      if (h[i][0] != 0.0 || h[i][1] != 0.0 || h[i][2] != 0.0) {
        mine.push_back(tag[i]);
        mine.push_back(0.0);    // second sort key
        for (int c = 0; c < 3; c++) mine.push_back(h[i][c]);
      }
    std::vector<double> rec = gather(lmp, mine);
    nwalls++;
    if (!fp) continue;
    fmt::print(fp, "wall {} {}\n", fix->id, rec.size() / 5);
    for (const size_t r : sorted_order(rec, 5))
      fmt::print(fp, "{} {:.17g} {:.17g} {:.17g}\n", (tagint) rec[5 * r], rec[5 * r + 2], rec[5 * r + 3],
                 rec[5 * r + 4]);
    nwall += rec.size() / 5;
  }
  if (fp) {
    fclose(fp);
    utils::logmesg(lmp, "write_tbbm_bonds: wrote {} bonds, {} contacts and {} wall contacts ({} walls) to {}\n",
                   totals[0], totals[1], nwall, nwalls, arg[0]);
  }
}

/* ---------------------------------------------------------------------- */

void ReadTBBMBonds::command(int narg, char **arg)
{
  if (narg != 1) error->all(FLERR, "read_tbbm_bonds: expected one file name");
  PairTBBM *pair = PairTBBM::require(lmp, "read_tbbm_bonds");
  lmp->init();
  const BondLaw &law = pair->bond_law();
  const int wb = 3 + law.width, wc = 5;

  // rank 0 parses and checks every record; everyone gets the records.  Nothing
  // is changed until the whole file has passed.
  std::vector<double> bonds, contacts, wall_rec;
  std::vector<std::string> walls;
  std::string problem;
  if (comm->me == 0) {
    std::vector<long> bond_line, contact_line, wall_line;
    problem = parse(arg[0], law, bonds, bond_line, contacts, contact_line, walls, wall_rec, wall_line);
    if (problem.empty())
      problem = check_records(law, bonds, bond_line, contacts, contact_line, wall_rec, wall_line);
    for (size_t w = 0; problem.empty() && w < walls.size(); w++) {
      Fix *fix = modify->get_fix_by_id(walls[w]);
      if (!fix || strcmp(fix->style, "tbbm/wall") != 0)
        problem = fmt::format("the file has wall contacts of fix {}, which is not a fix tbbm/wall here; define "
                              "that wall (same ID) before read_tbbm_bonds",
                              walls[w]);
    }
  }
  int len = (int) problem.size();
  MPI_Bcast(&len, 1, MPI_INT, 0, world);
  if (len) {
    problem.resize(len);
    MPI_Bcast(&problem[0], len, MPI_CHAR, 0, world);
    error->all(FLERR, "read_tbbm_bonds: {}: {}", arg[0], problem);
  }
  std::string wall_names = utils::join_words(walls, " ");
  long sizes[4] = {(long) bonds.size(), (long) contacts.size(), (long) wall_rec.size(), (long) wall_names.size()};
  MPI_Bcast(sizes, 4, MPI_LONG, 0, world);
  bonds.resize(sizes[0]);
  contacts.resize(sizes[1]);
  wall_rec.resize(sizes[2]);
  wall_names.resize(sizes[3]);
  MPI_Bcast(bonds.data(), (int) sizes[0], MPI_DOUBLE, 0, world);
  MPI_Bcast(contacts.data(), (int) sizes[1], MPI_DOUBLE, 0, world);
  MPI_Bcast(wall_rec.data(), (int) sizes[2], MPI_DOUBLE, 0, world);
  if (sizes[3]) MPI_Bcast(&wall_names[0], (int) sizes[3], MPI_CHAR, 0, world);
  walls = utils::split_words(wall_names);
  const size_t nb = bonds.size() / wb, nc = contacts.size() / wc;

  FixTBBMStore *store = pair->bond_store();
  const int nlocal = atom->nlocal;
  auto owned = [&](double id) {
    const int i = pair->find_atom((tagint) id);
    return (i >= 0 && i < nlocal) ? i : -1;
  };

  // every id of every record must exist (summed over the owners)
  std::vector<int> found(2 * (nb + nc), 0), all_found(2 * (nb + nc), 0);
  for (size_t r = 0; r < nb; r++)
    for (int e = 0; e < 2; e++) found[2 * r + e] = owned(bonds[r * wb + e]) >= 0;
  for (size_t r = 0; r < nc; r++)
    for (int e = 0; e < 2; e++) found[2 * (nb + r) + e] = owned(contacts[r * wc + e]) >= 0;
  MPI_Allreduce(found.data(), all_found.data(), (int) found.size(), MPI_INT, MPI_SUM, world);
  bigint found_wall_local = 0, found_wall = 0;
  for (size_t r = 0; r < wall_rec.size() / 5; r++)
    if (owned(wall_rec[5 * r + 1]) >= 0) found_wall_local++;
  MPI_Allreduce(&found_wall_local, &found_wall, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (found_wall != (bigint) (wall_rec.size() / 5))
    error->all(FLERR, "read_tbbm_bonds: {}: {} wall contacts name atoms that do not exist", arg[0],
               (bigint) (wall_rec.size() / 5) - found_wall);
  for (size_t r = 0; r < nb + nc; r++)
    for (int e = 0; e < 2; e++)
      if (all_found[2 * r + e] != 1) {
        const double *v = r < nb ? &bonds[r * wb] : &contacts[(r - nb) * wc];
        error->all(FLERR, "read_tbbm_bonds: {}: {} {} {}: atom {} does not exist", arg[0],
                   r < nb ? "bond" : "contact", (tagint) v[0], (tagint) v[1], (tagint) v[e]);
      }

  // replace the whole state: the bonds in file order, the contacts grouped by keeper
  store->clear_all();
  for (size_t r = 0; r < nb; r++) {
    const double *v = &bonds[r * wb];
    const int i = owned(v[0]);
    if (i >= 0) store->add_bond(i, (tagint) v[1], (int) v[2], v + 3);
  }
  std::vector<std::pair<int, size_t>> mine;    // (keeper, record)
  for (size_t r = 0; r < nc; r++) {
    const int i = owned(contacts[r * wc]);
    if (i >= 0) mine.emplace_back(i, r);
  }
  std::stable_sort(mine.begin(), mine.end(),
                   [](const std::pair<int, size_t> &p, const std::pair<int, size_t> &q) { return p.first < q.first; });
  for (size_t m = 0; m < mine.size();) {
    const int i = mine[m].first;
    std::vector<tagint> tags;
    std::vector<double> xi;
    for (; m < mine.size() && mine[m].first == i; m++) {
      const double *v = &contacts[mine[m].second * wc];
      tags.push_back((tagint) v[1]);
      xi.insert(xi.end(), v + 2, v + 5);
    }
    store->set_contacts(i, tags, xi);
  }
  // the walls named in the file get their tangential springs back (others keep theirs)
  for (size_t w = 0; w < walls.size(); w++) {
    double **h = static_cast<FixTBBMWall *>(modify->get_fix_by_id(walls[w]))->tangential_history();
    for (int i = 0; i < nlocal; i++) h[i][0] = h[i][1] = h[i][2] = 0.0;
    for (size_t r = 0; r < wall_rec.size() / 5; r++) {
      const double *v = &wall_rec[5 * r];
      const int i = owned(v[1]);
      if ((size_t) v[0] != w || i < 0) continue;
      for (int c = 0; c < 3; c++) h[i][c] = v[2 + c];
    }
  }
  pair->recount_initial_bonds();
  if (comm->me == 0)
    utils::logmesg(lmp, "read_tbbm_bonds: read {} bonds, {} contacts and {} wall contacts ({} walls) from {}\n",
                   nb, nc, wall_rec.size() / 5, walls.size(), arg[0]);
}
