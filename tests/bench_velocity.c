/* bench_velocity.c -- time per velocity evaluation U = M F + U_amb of every
 * rung for a straight fiber of N beads in the seed's channel (part of
 * `make bench`, not of `make check`: timings are measurements, not tests).
 *
 * Dense-solve rungs (lub) run up to N = 400 only.
 * Output: one CSV row per (rung, N): microseconds per evaluation, bead pairs
 * per second (N^2/2 pairs an evaluation), and the ratio to `free` at the same N,
 * all measured in this one run.
 *
 *   bench_velocity [SECONDS]        the table, SECONDS of repetitions per row (0.3)
 *   bench_velocity --evals=RUNG:N:K set up RUNG at N beads and evaluate K times,
 *                                   nothing printed: what scripts/bench_flops.py
 *                                   runs under callgrind to count floating-point
 *                                   instructions per evaluation (K = 1 and 3). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "fibflow.h"
#include "bench_util.h"
#include "multipole.h"
#include "multipole_rung.h"

typedef struct bench_case {
  size_t n;
  double *r, *F, *U;
  fib_mobility *m;
} bench_case;

static void case_free(bench_case *c) {
  fib_mobility_free(c->m);
  free(c->r);
  free(c->F);
  free(c->U);
}

/* A gently bent fiber of n beads at z0 = 15 in the h = 50 channel (so no pair
 * geometry repeats exactly), arbitrary forces. */
static int case_alloc(bench_case *c, const fib_mobility_type *T, size_t n, const fib_flow *flow) {
  const double h = 50.0, z0 = 15.0;
  long walls = (T->caps & FIB_MOB_WALL2) ? 2 : (T->caps & FIB_MOB_WALL1) ? 1 : 2;
  c->n = n;
  c->r = malloc(3 * n * sizeof *c->r);
  c->F = malloc(3 * n * sizeof *c->F);
  c->U = malloc(3 * n * sizeof *c->U);
  c->m = fib_mobility_alloc(T, n, walls, h, flow);
  if (!c->r || !c->F || !c->U || !c->m) {
    case_free(c);
    return 1;
  }
  for (size_t i = 0; i < n; i++) {
    double s = ((double)i - 0.5 * (double)(n - 1)) * 1.05;
    c->r[3 * i] = s;
    c->r[3 * i + 1] = 0.0;
    c->r[3 * i + 2] = z0 + 0.5 * sin(0.01 * s);
    for (int p = 0; p < 3; p++) c->F[3 * i + p] = sin(1.0 + (double)(3 * i + (size_t)p));
  }
  return 0;
}

static const fib_mobility_type *rung_named(const char *name) {
  for (size_t k = 0; fib_mobility_registry[k]; k++)
    if (strcmp(fib_mobility_registry[k]->name, name) == 0) return fib_mobility_registry[k];
  return NULL;
}

int main(int argc, char **argv) {
  fib_flow flow = {&fib_flow_poiseuille, 1.0, 0.0, 50.0};
  if (argc > 1 && strncmp(argv[1], "--evals=", 8) == 0) {
    char name[64] = "";
    size_t n;
    unsigned long k;
    int order = 0; /* multipole-LK: the multipole rung at order K */
    if (sscanf(argv[1] + 8, "%63[^:]:%zu:%lu", name, &n, &k) == 3 && sscanf(name, "multipole-L%d", &order) == 1)
      name[strlen("multipole")] = 0;
    if (sscanf(argv[1] + 8, "%*[^:]:%zu:%lu", &n, &k) != 2 || !rung_named(name) || n < 2) {
      fprintf(stderr, "bench_velocity: --evals=RUNG:N:K with a registered rung (multipole-L1 .. -L4), N >= 2\n");
      return 2;
    }
    bench_case c;
    if (case_alloc(&c, rung_named(name), n, &flow)) return 1;
    if (order && fib_multipole_set(c.m, order, FIB_MP_LUB_CUTOFF, FIB_MP_LUB_TAPER)) return 2;
    for (unsigned long q = 0; q < k; q++) bench_evaluate(c.m, c.r, c.F, c.U, q);
    case_free(&c);
    return 0;
  }
  double min_s = argc > 1 ? atof(argv[1]) : 0.3; /* seconds per measurement */
  const char *only = argc > 2 ? argv[2] : NULL;  /* one rung (and free, the ratio's base) */
  static const size_t Ns[] = {10, 20, 40, 100, 400, 2000};
  const size_t nN = sizeof Ns / sizeof Ns[0];
  printf("rung,N,us_per_eval,pairs_per_s,ratio_to_free\n");
  double *t_free = calloc(nN, sizeof *t_free);
  if (!t_free) return 1;
  for (size_t k = 0; fib_mobility_registry[k]; k++) {
    const fib_mobility_type *T = fib_mobility_registry[k];
    if (only && k > 0 && strcmp(T->name, only) != 0) continue;
    for (size_t c = 0; c < nN; c++) {
      size_t n = Ns[c];
      if (strcmp(T->name, "lub") == 0 && n > 400) continue; /* dense O(N^3) solve */
      /* ~0.5 us a pair (40 ms an evaluation at 400, its table contractions for the
       * mobility and the stresslet): ~1 s an evaluation at 2000 */
      if (strcmp(T->name, "rpy-slit") == 0 && n > 400) continue;
      if (strcmp(T->name, "multipole") == 0) {
        /* dense solve of 3 L (L + 2) n unknowns: every order, up to N = 40 (0.3 s at L = 4) */
        if (n > 40) continue;
        for (int L = 1; L <= FIB_MP_LMAX; L++) {
          bench_case bc;
          if (case_alloc(&bc, T, n, &flow) || fib_multipole_set(bc.m, L, FIB_MP_LUB_CUTOFF, FIB_MP_LUB_TAPER))
            return 1;
          double per = bench_seconds_per_eval(bc.m, bc.r, bc.F, bc.U, min_s);
          printf("%s-L%d,%zu,%.4g,%.4g,%.3g\n", T->name, L, n, 1e6 * per, 0.5 * (double)n * (double)n / per,
                 per / t_free[c]);
          fflush(stdout);
          case_free(&bc);
        }
        continue;
      }
      bench_case bc;
      if (case_alloc(&bc, T, n, &flow)) return 1;
      double per = bench_seconds_per_eval(bc.m, bc.r, bc.F, bc.U, min_s);
      if (k == 0) t_free[c] = per;
      printf("%s,%zu,%.4g,%.4g,%.3g\n", T->name, n, 1e6 * per, 0.5 * (double)n * (double)n / per,
             per / t_free[c]);
      fflush(stdout);
      case_free(&bc);
    }
  }
  free(t_free);
  return 0;
}
