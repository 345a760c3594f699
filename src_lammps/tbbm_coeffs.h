// SPDX-License-Identifier: GPL-2.0-only
// The coefficients of pair_coeff (tbbm) and fix tbbm/wall as one table: each keyword's
// name, the values it sets, its allowed range (with the reason where there is one) and its
// group (contact, bond, optional scatter).  Parsing, range checks, the messages for missing
// keywords and the restart layout all come from the table, so a new coefficient is one row.
// No LAMMPS types: the styles turn the messages into errors.
#ifndef TBBM_COEFFS_H
#define TBBM_COEFFS_H

#include <cmath>
#include <string>

namespace tbbm {

// the values of one type pair
enum Coeff : int {
  C_RESTITUTION,
  C_MU_S,
  C_MU_R,
  C_BOND_E,
  C_BOND_NU,
  C_LAMBDA,
  C_SIGMA_C,
  C_SIGMA_T,
  C_SIGMA_S,
  C_COV_C,
  C_COV_T,
  C_COV_S,
  NCOEFF
};

enum class Range { positive, nonnegative, poisson, restitution, lambda, variation };

// contact keys are required for contacts, bond keys all or none, scatter keys optional (0)
enum CoeffGroup : int { CONTACT = 1, BOND = 2, SCATTER = 4 };

struct CoeffKey {
  const char *name;
  Range range;
  CoeffGroup group;
  int first, last;    // the values it sets
};

inline constexpr CoeffKey COEFF_KEYS[] = {
    {"e", Range::restitution, CONTACT, C_RESTITUTION, C_RESTITUTION},
    {"mu_s", Range::nonnegative, CONTACT, C_MU_S, C_MU_S},
    {"mu_r", Range::nonnegative, CONTACT, C_MU_R, C_MU_R},
    {"bond_E", Range::positive, BOND, C_BOND_E, C_BOND_E},
    {"bond_nu", Range::poisson, BOND, C_BOND_NU, C_BOND_NU},
    {"lambda", Range::lambda, BOND, C_LAMBDA, C_LAMBDA},
    {"sigma_c", Range::positive, BOND, C_SIGMA_C, C_SIGMA_C},
    {"sigma_t", Range::positive, BOND, C_SIGMA_T, C_SIGMA_T},
    {"sigma_s", Range::positive, BOND, C_SIGMA_S, C_SIGMA_S},
    {"cov", Range::variation, SCATTER, C_COV_C, C_COV_S},
    {"cov_c", Range::variation, SCATTER, C_COV_C, C_COV_C},
    {"cov_t", Range::variation, SCATTER, C_COV_T, C_COV_T},
    {"cov_s", Range::variation, SCATTER, C_COV_S, C_COV_S},
};

// the keyword of a name, or nullptr
inline const CoeffKey *find_coeff(const std::string &name)
{
  for (const CoeffKey &k : COEFF_KEYS)
    if (name == k.name) return &k;
  return nullptr;
}

// "" if x is in the range, else what is wrong ("must be > 0", ...)
inline std::string out_of_range(Range r, double x)
{
  const bool finite = std::isfinite(x);
  switch (r) {
    case Range::positive:
      return finite && x > 0.0 ? "" : "must be > 0";
    case Range::nonnegative:
      return finite && x >= 0.0 ? "" : "must be >= 0";
    case Range::poisson:
      return x > -1.0 && x < 0.5 ? "" : "must be in (-1, 0.5)";
    case Range::restitution:
      return x > 0.0 && x <= 1.0 ? "" : "must be in (0, 1]";
    case Range::lambda:
      if (!(finite && x > 0.0)) return "must be > 0";
      return x <= 1.0 ? "" : "must be <= 1 (the bond radius lambda min(R_a, R_b) cannot exceed the smaller particle)";
    case Range::variation:
      if (!(finite && x >= 0.0)) return "must be >= 0";
      // with truncation by redraw to [0, 2 S] the effective CoV stays below 0.58 whatever the
      // input, and above 1 most draws would be redrawn
      return x <= 1.0 ? "" : "must be <= 1 (strengths are truncated to [0, 2 S] by redrawing; above 1 most draws are redrawn)";
  }
  return "";
}

// "E, G, nu, e, mu_s, ...": the material keys and those of `groups`
inline std::string coeff_names(int groups)
{
  std::string out = "E, G, nu";
  for (const CoeffKey &k : COEFF_KEYS)
    if (k.group & groups) out += std::string(", ") + k.name;
  return out;
}

// the coefficients of one type pair, and which were given (bit k: value k)
struct PairCoeffs {
  double v[NCOEFF] = {};
  unsigned given = 0;

  void set(const CoeffKey &k, double x)
  {
    for (int c = k.first; c <= k.last; c++) {
      v[c] = x;
      given |= 1u << c;
    }
  }
  bool has(int c) const { return given & (1u << c); }
  // the names of the keys of `group` not given (" e mu_s"), "" if none
  std::string missing(CoeffGroup group) const
  {
    std::string out;
    for (const CoeffKey &k : COEFF_KEYS)
      if (k.group == group && !has(k.first)) out += std::string(" ") + k.name;
    return out;
  }
  bool complete(CoeffGroup group) const { return missing(group).empty(); }
  bool any(CoeffGroup group) const
  {
    for (const CoeffKey &k : COEFF_KEYS)
      if (k.group == group && has(k.first)) return true;
    return false;
  }
};

// one type's (or a wall's) elastic material
struct Material {
  double E = 0.0, nu = 0.0;
  bool set = false;
};

}    // namespace tbbm

#endif
