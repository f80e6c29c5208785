/* bench_util.h -- what the two benchmark programs (bench_velocity.c,
 * bench_trade.c) time the same way.  Header-only: each program is one file. */
#ifndef FIB_BENCH_UTIL_H
#define FIB_BENCH_UTIL_H
#include <time.h>
#include "fibflow.h"

/* Monotonic wall clock, s. */
static inline double bench_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One velocity evaluation U[3n] = M(r) F + U_amb(r) at a new configuration:
 * bead 0's z moves by 1e-9 d back and forth with rep, so that no rung can
 * reuse work cached for the previous positions (r[3n] is modified). */
static inline void bench_evaluate(fib_mobility *m, double *r, const double *F, double *U, unsigned long rep) {
  r[2] += (rep % 2) ? -1e-9 : 1e-9;
  fib_mobility_velocity(m, r, F, U);
}

/* Seconds per bench_evaluate, repeated for at least min_s seconds. */
static inline double bench_seconds_per_eval(fib_mobility *m, double *r, const double *F, double *U, double min_s) {
  unsigned long reps = 0;
  double t0 = bench_now(), t1;
  do {
    bench_evaluate(m, r, F, U, reps);
    reps++;
    t1 = bench_now();
  } while (t1 - t0 < min_s);
  return (t1 - t0) / (double)reps;
}
#endif
