// SPDX-License-Identifier: GPL-2.0-only
/* ----------------------------------------------------------------------
   tbbm: compute tbbm/breaks

   compute ID all tbbm/breaks
   one row per bond failure since the previous invocation of this compute,
   so a dump local of it lists every break exactly once (two consumers at
   different intervals share them: warned once, at the first change of the
   interval between calls):
     1 step  2 time  3 id_a  4 id_b  5-7 midpoint x y z
     8 mode (1 tension, 2 shear, 3 compression, 4 flipped)
     9 tensile stress  10 shear stress  11 compressive stress (at the break)
------------------------------------------------------------------------- */

#include "compute_tbbm_breaks.h"

#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "pair_tbbm.h"
#include "update.h"

using namespace LAMMPS_NS;

ComputeTBBMBreaks::ComputeTBBMBreaks(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), cursor(0), nmax(0), rows(nullptr), pair(nullptr)
{
  if (narg != 3) error->all(FLERR, "compute tbbm/breaks takes no arguments after the group");
  local_flag = 1;
  size_local_cols = NCOLS;
  size_local_rows = 0;
}

// (the pair forgets a reader whose compute is gone: PairTBBM::prune_break_readers)
ComputeTBBMBreaks::~ComputeTBBMBreaks() { memory->destroy(rows); }

void ComputeTBBMBreaks::init()
{
  PairTBBM *p = PairTBBM::require(lmp, "compute tbbm/breaks");
  if (p != pair) {    // report failures from now on
    cursor = p->breaks_end();
    p->set_break_reader(id, cursor);
  }
  pair = p;
}

void ComputeTBBMBreaks::compute_local()
{
  init();    // also when read before any run (from Python, or after a new pair_style)
  invoked_local = update->ntimestep;
  check_interval();
  const int count = (int) (pair->breaks_end() - cursor);
  if (count > nmax) {
    memory->destroy(rows);
    nmax = count;
    memory->create(rows, nmax, NCOLS, "tbbm/breaks:rows");
  }
  array_local = rows;
  size_local_rows = count;
  for (int m = 0; m < count; m++) {
    const TBBMBreak &b = pair->break_number(cursor + m);
    double *r = rows[m];
    r[0] = (double) b.step;
    r[1] = b.time;
    r[2] = b.tag_a;
    r[3] = b.tag_b;
    for (int c = 0; c < 3; c++) r[4 + c] = b.x[c];
    r[7] = b.mode;
    r[8] = b.tension;
    r[9] = b.shear;
    r[10] = b.compression;
  }
  cursor = pair->breaks_end();
  pair->set_break_reader(id, cursor);    // what every reader has read is dropped
}

/* ----------------------------------------------------------------------
   calls at a run's setup are left out: a dump writes there whatever its
   interval (dump_modify first yes), and those calls lose nothing
------------------------------------------------------------------------- */

void ComputeTBBMBreaks::check_interval()
{
  if (update->setupflag) return;
  const bigint now = update->ntimestep;
  if (last_call >= 0 && now > last_call) {
    const bigint gap = now - last_call;
    if (last_gap > 0 && gap != last_gap && !warned && comm->me == 0) {
      error->warning(FLERR,
                     "compute tbbm/breaks {}: called at steps {}, {} and {} (intervals {} and {}): each call lists "
                     "the breaks since the previous one, so consumers that read it at different intervals (two "
                     "dumps every 3 and every 5 steps) each see only part of the breaks; give each consumer a "
                     "compute tbbm/breaks of its own (ignore this if one consumer reads it at a variable interval)",
                     id, last_call - last_gap, last_call, now, last_gap, gap);
      warned = true;
    }
    last_gap = gap;
  }
  last_call = now;
}
