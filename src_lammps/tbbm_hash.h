// SPDX-License-Identifier: GPL-2.0-only
// The splitmix64 finaliser: a well-mixed 64-bit value from any 64-bit input.  The strength
// stream (tbbm_strength.h) and the Lanczos start vector (tbbm_timestep.h) both use it.
#ifndef TBBM_HASH_H
#define TBBM_HASH_H

#include <cstdint>

namespace tbbm {

inline std::uint64_t mix64(std::uint64_t z)
{
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}    // namespace tbbm

#endif
