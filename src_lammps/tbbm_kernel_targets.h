// SPDX-License-Identifier: GPL-2.0-only
// The batched beam kernel (tbbm_beam_batch.h) compiled for several instruction sets
// in one plugin, and the choice among them when the plugin runs: the best one the
// CPU supports, or the one named by the environment variable TBBM_KERNEL (for
// tests and comparisons).  Pure code; no LAMMPS types.
#ifndef TBBM_KERNEL_TARGETS_H
#define TBBM_KERNEL_TARGETS_H

#include "tbbm_beam_batch.h"

#include <string>

// Whether the file including this is compiled for a target with fused multiply-add, which
// the compiler contracts a*b+c into (aarch64 always has it)
#if defined(__FMA__) || defined(__aarch64__) || defined(__ARM_FEATURE_FMA)
#define TBBM_BUILT_WITH_FMA true
#else
#define TBBM_BUILT_WITH_FMA false
#endif

namespace tbbm {

using BatchStep = void (*)(BeamBatch &, double dt, const BeamOptions &, double shear_factor);

struct KernelTarget {
  const char *name;           // the compiler's name of the target, e.g. "x86-64-v3"
  const char *isa;            // what it adds, in words, e.g. "AVX2 + FMA"
  bool fma;                   // whether it contracts a*b+c into one rounding (results differ by round-off)
  BatchStep step;             // beam_step_batch compiled for it
  bool (*supported)();        // whether this CPU (and its OS) can run it
};

// Every compiled target, from the lowest (which every CPU of the architecture runs) up.
const KernelTarget *kernel_targets(int &count);

// The kernel to run: the highest target the CPU supports or, if `forced` is not empty,
// the target of that name.  Returns nullptr, with the reason in `why`, for a name not
// compiled in or a target the CPU cannot run.
const KernelTarget *choose_kernel(const char *forced, std::string &why);

// The names of the compiled targets, "a, b, c", lowest first.
std::string kernel_target_names();

}    // namespace tbbm

#endif
