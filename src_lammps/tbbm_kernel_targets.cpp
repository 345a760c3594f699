// SPDX-License-Identifier: GPL-2.0-only
// beam_step_batch for each target of tbbm_kernel_targets.h.  This file is compiled for
// the architecture's baseline (CMakeLists.txt overrides -march=native here): each
// function below raises its own target and has the whole kernel inlined into it
// (flatten), so no instruction beyond the baseline runs unless that target is chosen.
#include "tbbm_kernel_targets.h"

#include <cstring>

namespace tbbm {
namespace {

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))

__attribute__((flatten)) void step_x86_64(BeamBatch &b, double dt, const BeamOptions &opt, double sf)
{
  beam_step_batch(b, dt, opt, sf);
}
__attribute__((target("arch=x86-64-v3"), flatten)) void step_x86_64_v3(BeamBatch &b, double dt,
                                                                        const BeamOptions &opt, double sf)
{
  beam_step_batch(b, dt, opt, sf);
}
__attribute__((target("arch=x86-64-v4"), flatten)) void step_x86_64_v4(BeamBatch &b, double dt,
                                                                        const BeamOptions &opt, double sf)
{
  beam_step_batch(b, dt, opt, sf);
}

bool always() { return true; }
// GCC 12 and later test a micro-architecture level as a whole (its instruction sets and that
// the OS saves the registers); otherwise the sets the compiler's code for the level relies on
#if defined(__clang__) || __GNUC__ < 12
bool has_v3()
{
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") &&
      __builtin_cpu_supports("bmi2");
}
bool has_v4()
{
  return has_v3() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
      __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
}
#else
bool has_v3()
{
  __builtin_cpu_init();
  return __builtin_cpu_supports("x86-64-v3");
}
bool has_v4()
{
  __builtin_cpu_init();
  return __builtin_cpu_supports("x86-64-v4");
}
#endif

const KernelTarget TARGETS[] = {
    {"x86-64", "SSE2", false, step_x86_64, always},
    {"x86-64-v3", "AVX2 + FMA", true, step_x86_64_v3, has_v3},
    {"x86-64-v4", "AVX-512", true, step_x86_64_v4, has_v4},
};

#else

// other architectures: the kernel for the compiler's target (NEON on aarch64)
void step_generic(BeamBatch &b, double dt, const BeamOptions &opt, double sf)
{
  beam_step_batch(b, dt, opt, sf);
}
bool always() { return true; }
const KernelTarget TARGETS[] = {{"generic", "the compiler's default target", TBBM_BUILT_WITH_FMA, step_generic, always}};

#endif

constexpr int NTARGETS = sizeof(TARGETS) / sizeof(TARGETS[0]);

}    // namespace

const KernelTarget *kernel_targets(int &count)
{
  count = NTARGETS;
  return TARGETS;
}

std::string kernel_target_names()
{
  std::string names;
  for (int t = 0; t < NTARGETS; t++) names += std::string(t ? ", " : "") + TARGETS[t].name;
  return names;
}

const KernelTarget *choose_kernel(const char *forced, std::string &why)
{
  if (forced && *forced) {
    for (int t = 0; t < NTARGETS; t++) {
      if (std::strcmp(forced, TARGETS[t].name) != 0) continue;
      if (TARGETS[t].supported()) return &TARGETS[t];
      why = std::string("this CPU cannot run ") + TARGETS[t].name + " (" + TARGETS[t].isa + "); it runs:";
      for (int u = 0; u < NTARGETS; u++)
        if (TARGETS[u].supported()) why += std::string(" ") + TARGETS[u].name;
      return nullptr;
    }
    why = std::string("unknown kernel target '") + forced + "'; compiled in: " + kernel_target_names();
    return nullptr;
  }
  for (int t = NTARGETS - 1; t >= 0; t--)
    if (TARGETS[t].supported()) return &TARGETS[t];
  return &TARGETS[0];
}

}    // namespace tbbm
