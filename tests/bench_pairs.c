/* bench_pairs.c -- seconds per M.F product and per full velocity evaluation of
 * the pair rungs on random non-overlapping bead clouds (part of `make bench`;
 * scripts/bench_pairs.py runs it interleaved with other builds and variants).
 *
 * The cloud: n beads of radius a = 1/2, centres uniform in a square column with
 * z in [1, 25] at number density 0.05 (the configuration of issue 13's peer
 * comparison), no two centres closer than 2a, drawn by rejection from a fixed
 * linear congruential sequence (the same cloud in every build); forces uniform
 * in [-1, 1].  rpy-wall2 gets h = 26.  Only API calls that every fibflow
 * version since 0.1.0 has, so that an older build can run this same file
 * (builds with threads use BENCH_THREADS threads, default 1).
 *
 *   bench_pairs [SECONDS] [RUNG:N ...]   CSV rung,N,op,seconds_per_op,reps with op
 *                                       mf, velocity and (N <= 400) assemble, the
 *                                       dense matrix of the implicit steppers' Jacobian
 * default rungs rpy, rpy-wall1, rpy-wall2 at N = 20, 100, 400, 2000;
 *   bench_pairs --dump RUNG:N           the cloud and U = M F, one bead a line
 *                                       "x y z Fx Fy Fz Ux Uy Uz" (%.17g), for
 *                                       checking another code on the same input. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fibflow.h"
#include "bench_util.h"

#define ASSEMBLE_N_MAX 400

static unsigned long long lcg_state = 12345;
static double uniform01(void) {
  lcg_state = lcg_state * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(lcg_state >> 11) * (1.0 / 9007199254740992.0);
}

static void cloud(size_t n, double *r, double *F) {
  double side = sqrt((double)n / 0.05 / 24.0);
  lcg_state = 12345;
  for (size_t i = 0; i < n; i++) {
    for (;;) {
      double x = side * uniform01(), y = side * uniform01(), z = 1.0 + 24.0 * uniform01();
      size_t j;
      for (j = 0; j < i; j++) {
        double dx = x - r[3 * j], dy = y - r[3 * j + 1], dz = z - r[3 * j + 2];
        if (dx * dx + dy * dy + dz * dz < 1.0) break;
      }
      if (j == i) {
        r[3 * i] = x;
        r[3 * i + 1] = y;
        r[3 * i + 2] = z;
        break;
      }
    }
    for (int p = 0; p < 3; p++) F[3 * i + (size_t)p] = 2.0 * uniform01() - 1.0;
  }
}

static int one(const char *rung, size_t n, double min_s) {
  const fib_mobility_type *T = fib_mobility_lookup(rung);
  if (!T) {
    fprintf(stderr, "bench_pairs: no rung %s\n", rung);
    return 1;
  }
  long walls = (T->caps & FIB_MOB_WALL2) ? 2 : (T->caps & FIB_MOB_WALL1) ? 1 : 0;
  fib_flow flow = {&fib_flow_poiseuille, 1.0, 0.0, 26.0};
  double *r = malloc(3 * n * sizeof *r), *F = malloc(3 * n * sizeof *F), *U = malloc(3 * n * sizeof *U);
  fib_mobility *m = fib_mobility_alloc(T, n, walls, 26.0, &flow);
  if (!r || !F || !U || !m) return 1;
#ifdef FIB_THREADS_MAX
  /* builds with threads: BENCH_THREADS (default 1) */
  const char *nt = getenv("BENCH_THREADS");
  if (fib_mobility_set_threads(m, nt ? atoi(nt) : 1)) return 1;
#endif
  cloud(n, r, F);
  /* The dense assembly only up to ASSEMBLE_N_MAX beads: beyond, the explicit
   * steppers that need no matrix are the cheaper ones (doc/performance.md). */
  double *M = n <= ASSEMBLE_N_MAX ? malloc(9 * n * n * sizeof *M) : NULL;
  static const char *const ops[] = {"mf", "velocity", "assemble"};
  for (int op = 0; op < 3; op++) {
    if (op == 2 && !M) break;
    unsigned long reps = 0;
    double t0 = bench_now(), t1;
    do {
      if (op == 0) fib_mobility_apply(m, r, F, U);
      else if (op == 1) fib_mobility_velocity(m, r, F, U);
      else fib_mobility_assemble(m, r, M);
      reps++;
      t1 = bench_now();
    } while (t1 - t0 < min_s || reps < 3);
    printf("%s,%zu,%s,%.6g,%lu\n", rung, n, ops[op], (t1 - t0) / (double)reps, reps);
    fflush(stdout);
  }
  free(M);
  fib_mobility_free(m);
  free(r);
  free(F);
  free(U);
  return 0;
}

static int dump(const char *arg) {
  char name[64];
  size_t n;
  if (sscanf(arg, "%63[^:]:%zu", name, &n) != 2 || n < 2 || !fib_mobility_lookup(name)) {
    fprintf(stderr, "bench_pairs: --dump RUNG:N with a registered rung, N >= 2\n");
    return 2;
  }
  const fib_mobility_type *T = fib_mobility_lookup(name);
  long walls = (T->caps & FIB_MOB_WALL2) ? 2 : (T->caps & FIB_MOB_WALL1) ? 1 : 0;
  double *r = malloc(3 * n * sizeof *r), *F = malloc(3 * n * sizeof *F), *U = malloc(3 * n * sizeof *U);
  fib_mobility *m = fib_mobility_alloc(T, n, walls, 26.0, NULL);
  if (!r || !F || !U || !m) return 1;
  cloud(n, r, F);
  fib_mobility_apply(m, r, F, U);
  for (size_t i = 0; i < n; i++) {
    for (int p = 0; p < 3; p++) printf("%.17g ", r[3 * i + (size_t)p]);
    for (int p = 0; p < 3; p++) printf("%.17g ", F[3 * i + (size_t)p]);
    printf("%.17g %.17g %.17g\n", U[3 * i], U[3 * i + 1], U[3 * i + 2]);
  }
  fib_mobility_free(m);
  free(r);
  free(F);
  free(U);
  return 0;
}

int main(int argc, char **argv) {
  double min_s = 0.2;
  if (argc == 3 && strcmp(argv[1], "--dump") == 0) return dump(argv[2]);
  int k = 1;
  if (argc > 1 && strchr(argv[1], ':') == NULL) min_s = atof(argv[k++]);
  printf("rung,N,op,seconds,reps\n");
  if (k < argc) {
    for (; k < argc; k++) {
      char name[64];
      size_t n;
      if (sscanf(argv[k], "%63[^:]:%zu", name, &n) != 2 || n < 2) {
        fprintf(stderr, "bench_pairs: expected RUNG:N, got %s\n", argv[k]);
        return 2;
      }
      if (one(name, n, min_s)) return 1;
    }
    return 0;
  }
  static const char *const rungs[] = {"rpy", "rpy-wall1", "rpy-wall2"};
  static const size_t Ns[] = {20, 100, 400, 2000};
  for (size_t q = 0; q < 3; q++)
    for (size_t c = 0; c < 4; c++)
      if (one(rungs[q], Ns[c], min_s)) return 1;
  return 0;
}
