// SPDX-License-Identifier: GPL-2.0-only
// The counting checks of the kernel unit tests: each prints a line when it fails;
// main prints "N passed, N failed" (one definition per test program).
#ifndef TBBM_TEST_CHECK_H
#define TBBM_TEST_CHECK_H

#include <cmath>
#include <cstdio>

static int npass = 0, nfail = 0;

static void check(bool ok, const char *what, double got, double want)
{
  if (ok)
    npass++;
  else {
    nfail++;
    std::printf("FAIL %s: got %.12g, want %.12g\n", what, got, want);
  }
}

[[maybe_unused]] static void close(double got, double want, double rtol, const char *what, double atol = 0.0)
{
  check(std::fabs(got - want) <= rtol * std::fabs(want) + atol, what, got, want);
}


#endif
