/* bench_velocity.c -- time per velocity evaluation U = M F + U_amb of every
 * rung for a straight fiber of N beads in the seed's channel (part of
 * `make bench`, not of `make check`: timings are measurements, not tests).
 *
 * Dense-solve rungs (lub) run up to N = 400 only.
 * Output: one CSV row per (rung, N): microseconds per evaluation, bead pairs
 * per second (N^2/2 pairs an evaluation), and the ratio to `free` at the same N,
 * all measured in this one run. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "fibflow.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv) {
  double min_s = argc > 1 ? atof(argv[1]) : 0.3; /* seconds per measurement */
  static const size_t Ns[] = {10, 20, 40, 100, 400, 2000};
  const size_t nN = sizeof Ns / sizeof Ns[0];
  const double h = 50.0, z0 = 15.0;
  fib_flow flow = {&fib_flow_poiseuille, 1.0, 0.0, h};
  printf("rung,N,us_per_eval,pairs_per_s,ratio_to_free\n");
  double *t_free = calloc(nN, sizeof *t_free);
  for (size_t k = 0; fib_mobility_registry[k]; k++) {
    const fib_mobility_type *T = fib_mobility_registry[k];
    long walls = (T->caps & FIB_MOB_WALL2) ? 2 : (T->caps & FIB_MOB_WALL1) ? 1 : 2;
    for (size_t c = 0; c < nN; c++) {
      size_t n = Ns[c];
      if (strcmp(T->name, "lub") == 0 && n > 400) continue; /* dense O(N^3) solve */
      double *r = malloc(3 * n * sizeof *r), *F = malloc(3 * n * sizeof *F), *U = malloc(3 * n * sizeof *U);
      fib_mobility *m = fib_mobility_alloc(T, n, walls, h, &flow);
      if (!r || !F || !U || !m) return 1;
      /* A gently bent fiber (so no pair geometry repeats exactly), arbitrary forces. */
      for (size_t i = 0; i < n; i++) {
        double s = ((double)i - 0.5 * (double)(n - 1)) * 1.05;
        r[3 * i] = s;
        r[3 * i + 1] = 0.0;
        r[3 * i + 2] = z0 + 0.5 * sin(0.01 * s);
        for (int p = 0; p < 3; p++) F[3 * i + p] = sin(1.0 + (double)(3 * i + (size_t)p));
      }
      unsigned long reps = 0;
      double t0 = now(), t1;
      do {
        /* A new configuration each call (bead 1 moves by 1e-9 d back and forth),
         * so that no rung can reuse work cached for the previous positions. */
        r[2] += (reps % 2) ? -1e-9 : 1e-9;
        fib_mobility_velocity(m, r, F, U);
        reps++;
        t1 = now();
      } while (t1 - t0 < min_s);
      double per = (t1 - t0) / (double)reps;
      if (k == 0) t_free[c] = per;
      printf("%s,%zu,%.4g,%.4g,%.3g\n", T->name, n, 1e6 * per, 0.5 * (double)n * (double)n / per,
             per / t_free[c]);
      fflush(stdout);
      fib_mobility_free(m);
      free(r);
      free(F);
      free(U);
    }
  }
  free(t_free);
  return 0;
}
