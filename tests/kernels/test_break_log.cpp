// SPDX-License-Identifier: GPL-2.0-only
// Unit tests of tbbm_break_log.h (no LAMMPS): breaks without readers are counted, not kept;
// each reader sees every break once; what all readers passed is dropped; a deleted reader
// holds nothing back.
#include "tbbm_break_log.h"

#include "check.h"

using namespace tbbm;

int main()
{
  BreakLog<int> log;
  log.record(10);    // nobody reads: counted only
  check(log.end() == 1 && log.kept() == 0, "no reader: counted, not kept", (double) log.kept(), 0);
  log.set_reader("a", log.end());
  log.set_reader("b", log.end());
  for (int k = 0; k < 5; k++) log.record(100 + k);    // breaks 1 .. 5
  check(log.kept() == 5 && log.first() == 1, "two readers: all kept", (double) log.kept(), 5);
  check(log.number(3) == 102, "break number 3", log.number(3), 102);
  log.set_reader("a", 4);    // a read 1 .. 3
  check(log.first() == 1 && log.kept() == 5, "b holds them back", (double) log.first(), 1);
  log.set_reader("b", 6);    // b read everything
  check(log.first() == 4 && log.kept() == 2, "what both passed is dropped", (double) log.first(), 4);
  check(log.number(4) == 103 && log.number(5) == 104, "the rest keep their numbers", log.number(5), 104);
  log.prune([](const std::string &id) { return id != "a"; });    // reader a deleted
  check(log.kept() == 0 && log.first() == 6, "a deleted reader holds nothing back", (double) log.kept(), 0);
  log.record(200);
  check(log.kept() == 1 && log.number(6) == 200, "b still reads", (double) log.kept(), 1);
  log.prune([](const std::string &) { return false; });
  log.record(201);
  check(!log.has_readers() && log.kept() == 0 && log.end() == 8, "no readers left: counted only",
        (double) log.end(), 8);
  std::printf("%d passed, %d failed\n", npass, nfail);
  return nfail ? 1 : 0;
}
