// SPDX-License-Identifier: GPL-2.0-only
// Random bond strengths (eqs 22-24): sigma = S (1 + cov * Z), Z standard normal,
// truncated to [0, 2 S] by redrawing.  The stream is seeded from (seed, tag_a,
// tag_b) so the draw does not depend on rank count or atom order.  Pure code.
#ifndef TBBM_STRENGTH_H
#define TBBM_STRENGTH_H

#include "tbbm_hash.h"

#include <cmath>
#include <cstdint>

namespace tbbm {

// splitmix64: small, fast, well-mixed; ample for strength scatter.
class PairRandom {
 public:
  PairRandom(std::uint64_t seed, std::uint64_t tag_a, std::uint64_t tag_b)
  {
    state = seed;
    state = next() ^ (tag_a * 0xD1B54A32D192ED03ULL);
    state = next() ^ (tag_b * 0x8CB92BA72F3D8DD7ULL);
    next();
  }
  std::uint64_t next() { return mix64(state += 0x9E3779B97F4A7C15ULL); }
  // uniform in (0, 1)
  double uniform() { return ((next() >> 11) + 0.5) * (1.0 / 9007199254740992.0); }
  // standard normal (Box-Muller, one value per call)
  double normal()
  {
    const double pi = 3.14159265358979323846;
    return std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * pi * uniform());
  }
  // Z with |Z| <= 1/cov, redrawn until it is (cov = 0 gives 0)
  double truncated_normal(double cov)
  {
    if (cov <= 0.0) return 0.0;
    const double lim = 1.0 / cov;
    double z;
    do { z = normal(); } while (std::fabs(z) > lim);
    return z;
  }

 private:
  std::uint64_t state;
};

struct Strengths {
  double c, t, s;
};

// Draw the three strengths of one bond.  shared = true uses one Z for all three
// (truncated at the smallest 1/cov).
inline Strengths draw_strengths(PairRandom &rng, double Sc, double St, double Ss, double cov_c, double cov_t,
                                double cov_s, bool shared)
{
  Strengths out;
  if (shared) {
    double cmax = cov_c > cov_t ? cov_c : cov_t;
    if (cov_s > cmax) cmax = cov_s;
    const double z = rng.truncated_normal(cmax);
    out.c = Sc * (1.0 + cov_c * z);
    out.t = St * (1.0 + cov_t * z);
    out.s = Ss * (1.0 + cov_s * z);
  } else {
    out.c = Sc * (1.0 + cov_c * rng.truncated_normal(cov_c));
    out.t = St * (1.0 + cov_t * rng.truncated_normal(cov_t));
    out.s = Ss * (1.0 + cov_s * rng.truncated_normal(cov_s));
  }
  return out;
}

}    // namespace tbbm

#endif
