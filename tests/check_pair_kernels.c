/* check_pair_kernels.c -- the fused pair passes (lib/pair_kernels.h) and their
 * instruction-set variants (include/fib_isa.h).
 *
 * Oracles:
 *   - a second formulation: the mobility product rebuilt pair by pair from the
 *     free RPY coefficients of lib/rpy_kernels.h and the sympy-generated wall
 *     blocks of lib/wall_kernels.h (e-q-s polynomials from Blake's tensor, not
 *     the F1..F5 form the fused pass uses), mirrored for the top wall, with the
 *     overlap damping of Balboa Usabiaga et al. 2017; and the ambient velocity
 *     rebuilt from Faxen's law, the free stresslet kernel and the general
 *     five-component image kernel (fib_wall_stresslet, not the unit-Exz one);
 *   - the same products whatever the thread count (only the summation order
 *     differs: 1e-13);
 *   - the dense assembly against the second formulation's product column by
 *     column;
 *   - every vector variant the CPU supports against the scalar reference at
 *     1e-13 of the largest component (they differ only in summation order and
 *     FMA rounding); variants the CPU lacks are skipped with a message.
 * Clouds: random beads with some overlapping pairs (r < 2a), some centres below
 * a (damped) and odd counts (vector remainders). */
#include <stdio.h>
#include <string.h>
#include "fibtest.h"
#include "fib_isa.h"
#include "fib_mobility.h"
#include "fib_status.h"
#include "mobility_internal.h"
#include "rpy_kernels.h"
#include "wall_kernels.h"

#define NMAX 67
static const double A = 0.5, H = 9.0;
static const size_t counts[] = {1, 2, 3, 8, 17, NMAX};
#define NCOUNTS (sizeof counts / sizeof counts[0])
static const char *const rungs[] = {"rpy", "rpy-wall1", "rpy-wall2"};

/* n beads in a 6 x 6 x H box, every 5th one pulled to within a of a wall,
 * every 7th placed 0.6 d from its predecessor (overlap); forces in [-1, 1]. */
static void cloud(size_t n, unsigned long long seed, double *r, double *F) {
  unsigned long long s = seed;
  for (size_t i = 0; i < n; i++) {
    r[3 * i] = 6.0 * fib_test_uniform(&s);
    r[3 * i + 1] = 6.0 * fib_test_uniform(&s);
    r[3 * i + 2] = A + (H - 2.0 * A) * fib_test_uniform(&s);
    if (i % 5 == 4) r[3 * i + 2] = (i % 10 == 4) ? 0.05 + 0.4 * fib_test_uniform(&s) : H - 0.3;
    if (i % 7 == 6) {
      r[3 * i] = r[3 * i - 3] + 0.6;
      r[3 * i + 1] = r[3 * i - 2];
      r[3 * i + 2] = r[3 * i - 1];
    }
    for (int p = 0; p < 3; p++) F[3 * i + (size_t)p] = 2.0 * fib_test_uniform(&s) - 1.0;
  }
}

static double damping(double z, long walls) {
  double d = walls == 2 && H - z < z ? H - z : z, b = d / A;
  return b < 0.0 ? 0.0 : (b > 1.0 ? 1.0 : b);
}

static void clamp(const double *ri, long walls, double x[3]) {
  x[0] = ri[0];
  x[1] = ri[1];
  x[2] = ri[2] < A ? A : ri[2];
  if (walls == 2 && x[2] > H - A) x[2] = H - A;
}

/* U = M F pair by pair (second formulation, see the header). */
static void reference_mf(long walls, size_t n, const double *r, const double *F, double *U) {
  const double mu = 1.0 / (6.0 * A);
  for (size_t i = 0; i < n; i++) {
    double xi[3], bi = walls ? damping(r[3 * i + 2], walls) : 1.0, u[3] = {0, 0, 0};
    if (walls) clamp(r + 3 * i, walls, xi);
    else memcpy(xi, r + 3 * i, sizeof xi);
    for (size_t j = 0; j < n; j++) {
      double xj[3], bj = walls ? damping(r[3 * j + 2], walls) : 1.0, M[9] = {0};
      if (walls) clamp(r + 3 * j, walls, xj);
      else memcpy(xj, r + 3 * j, sizeof xj);
      if (i == j) {
        M[0] = M[4] = M[8] = 1.0;
      } else {
        double d[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
        double rr = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), f, g;
        fib_rpy_tt(rr, A, &f, &g);
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) M[3 * p + q] = (p == q ? f : 0.0) + g * d[p] * d[q] / (rr * rr);
      }
      if (walls >= 1) {
        double W[9];
        fib_wall_uf(xi, xj, A, W);
        for (int k = 0; k < 9; k++) M[k] += W[k];
      }
      if (walls == 2) {
        double W[9];
        fib_wall_uf_top(xi, xj, A, H, W);
        for (int k = 0; k < 9; k++) M[k] += W[k];
      }
      for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++) u[p] += M[3 * p + q] * bj * F[3 * j + (size_t)q];
    }
    for (int p = 0; p < 3; p++) U[3 * i + (size_t)p] = mu * bi * u[p];
  }
}

/* U_amb in the Poiseuille flow of the mobility m, term by term. */
static void reference_ambient(const fib_mobility *m, long walls, size_t n, const double *r, double *U) {
  fib_mobility_faxen(m, r, U);
  for (size_t i = 0; i < n; i++) {
    double xi[3], bi = walls ? damping(r[3 * i + 2], walls) : 1.0;
    if (walls) clamp(r + 3 * i, walls, xi);
    else memcpy(xi, r + 3 * i, sizeof xi);
    for (size_t j = 0; j < n; j++) {
      double xj[3], bj = walls ? damping(r[3 * j + 2], walls) : 1.0, E[9], dU[3];
      if (walls) clamp(r + 3 * j, walls, xj);
      else memcpy(xj, r + 3 * j, sizeof xj);
      fib_flow_strain(&m->flow, r + 3 * j, E);
      if (i != j) {
        double d[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
        double rr = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), al, be, e[3];
        for (int p = 0; p < 3; p++) e[p] = d[p] / rr;
        fib_rpy_stresslet(rr, A, &al, &be);
        fib_rpy_stresslet_apply(al, be, e, E, dU);
        for (int p = 0; p < 3; p++) U[3 * i + (size_t)p] += bi * bj * dU[p];
      }
      if (walls >= 1) {
        fib_wall_stresslet(xi, xj, E, A, dU);
        for (int p = 0; p < 3; p++) U[3 * i + (size_t)p] += bi * bj * dU[p];
      }
      if (walls == 2) {
        fib_wall_stresslet_top(xi, xj, E, A, H, dU);
        for (int p = 0; p < 3; p++) U[3 * i + (size_t)p] += bi * bj * dU[p];
      }
    }
  }
}

static double max_abs(size_t d, const double *x) {
  double m = 0.0;
  for (size_t k = 0; k < d; k++) m = fmax(m, fabs(x[k]));
  return m;
}

/* max |a - b| / max |b| */
static double rel_diff(size_t d, const double *a, const double *b) {
  double m = 0.0;
  for (size_t k = 0; k < d; k++) m = fmax(m, fabs(a[k] - b[k]));
  return m / max_abs(d, b);
}

static fib_mobility *rung(size_t k, size_t n) {
  fib_flow flow = {&fib_flow_poiseuille, 1.3, 0.0, H};
  return fib_mobility_alloc(fib_mobility_lookup(rungs[k]), n, (long)k, H, &flow);
}

/* Loop index: rung * NCOUNTS + count. */
START_TEST(test_fused_equals_second_formulation) {
  size_t k = (size_t)_i / NCOUNTS, n = counts[(size_t)_i % NCOUNTS];
  double r[3 * NMAX], F[3 * NMAX], U[3 * NMAX], R[3 * NMAX];
  ck_assert_int_eq(fib_isa_select("scalar", NULL, 0), FIB_SUCCESS);
  fib_mobility *m = rung(k, n);
  ck_assert_ptr_nonnull(m);
  for (unsigned long long seed = 1; seed <= 3; seed++) {
    cloud(n, seed * 7919ULL + n, r, F);
    ck_assert_int_eq(fib_mobility_apply(m, r, F, U), FIB_SUCCESS);
    reference_mf((long)k, n, r, F, R);
    double e = rel_diff(3 * n, U, R);
    ck_assert_msg(e < 1e-13, "%s n=%zu M.F: fused vs pair-by-pair %.3g", rungs[k], n, e);
    ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
    reference_ambient(m, (long)k, n, r, R);
    e = rel_diff(3 * n, U, R);
    ck_assert_msg(e < 1e-13, "%s n=%zu U_amb: fused vs term by term %.3g", rungs[k], n, e);
  }
  fib_mobility_free(m);
  fib_isa_select("auto", NULL, 0);
}
END_TEST

START_TEST(test_variants_equal_scalar) {
  static const char *const variants[] = {"avx2", "avx512"};
  size_t k = (size_t)_i / NCOUNTS, n = counts[(size_t)_i % NCOUNTS];
  double r[3 * NMAX], F[3 * NMAX], S[3 * NMAX], Sa[3 * NMAX], V[3 * NMAX], Va[3 * NMAX];
  fib_mobility *m = rung(k, n);
  ck_assert_ptr_nonnull(m);
  cloud(n, 104729ULL + n, r, F);
  ck_assert_int_eq(fib_isa_select("scalar", NULL, 0), FIB_SUCCESS);
  ck_assert_str_eq(fib_isa_name(), "scalar");
  fib_mobility_apply(m, r, F, S);
  fib_mobility_ambient(m, r, Sa);
  int ran = 0;
  for (size_t v = 0; v < 2; v++) {
    if (!fib_isa_supported(variants[v])) {
      if (_i == 0) fprintf(stderr, "check_pair_kernels: skipping %s (not supported by this CPU)\n", variants[v]);
      continue;
    }
    ck_assert_int_eq(fib_isa_select(variants[v], NULL, 0), FIB_SUCCESS);
    ck_assert_str_eq(fib_isa_name(), variants[v]);
    fib_mobility_apply(m, r, F, V);
    fib_mobility_ambient(m, r, Va);
    double e = rel_diff(3 * n, V, S), ea = rel_diff(3 * n, Va, Sa);
    ck_assert_msg(e < 1e-13, "%s %s n=%zu M.F vs scalar %.3g", rungs[k], variants[v], n, e);
    ck_assert_msg(ea < 1e-13, "%s %s n=%zu U_amb vs scalar %.3g", rungs[k], variants[v], n, ea);
    ran++;
  }
  (void)ran;
  fib_mobility_free(m);
  fib_isa_select("auto", NULL, 0);
}
END_TEST

/* Threads: the same products for 2, 3 and 7 threads as for one (1e-13: only
 * the summation order differs), the automatic count, refused counts. */
START_TEST(test_threads) {
  size_t k = (size_t)_i, n = NMAX;
  double r[3 * NMAX], F[3 * NMAX], S[3 * NMAX], Sa[3 * NMAX], V[3 * NMAX], Va[3 * NMAX];
  fib_mobility *m = rung(k, n);
  ck_assert_ptr_nonnull(m);
  cloud(n, 7ULL, r, F);
  ck_assert_int_eq(fib_mobility_threads(m), 1);
  fib_mobility_apply(m, r, F, S);
  fib_mobility_ambient(m, r, Sa);
  static const int counts_t[] = {2, 3, 7};
  for (size_t c = 0; c < 3; c++) {
    ck_assert_int_eq(fib_mobility_set_threads(m, counts_t[c]), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_threads(m), counts_t[c]);
    ck_assert_uint_eq(m->split[0], 0);
    ck_assert_uint_eq(m->split[counts_t[c]], n);
    for (int t = 0; t < counts_t[c]; t++) ck_assert_uint_le(m->split[t], m->split[t + 1]);
    fib_mobility_apply(m, r, F, V);
    fib_mobility_ambient(m, r, Va);
    double e = rel_diff(3 * n, V, S), ea = rel_diff(3 * n, Va, Sa);
    ck_assert_msg(e < 1e-13 && ea < 1e-13, "%s %d threads: M.F %.3g, U_amb %.3g", rungs[k], counts_t[c], e, ea);
  }
  ck_assert_int_eq(fib_mobility_set_threads(m, 0), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_threads(m), 1); /* NMAX < FIB_THREADS_AUTO_MIN_BEADS */
  ck_assert_int_eq(fib_mobility_set_threads(m, -1), FIB_ERANGE);
  ck_assert_int_eq(fib_mobility_threads(m), 1);
  ck_assert_int_eq(fib_mobility_set_threads(NULL, 1), FIB_EINVAL);
  fib_mobility_free(m);
}
END_TEST

/* The fused dense assembly (the Jacobian's mobility): against the second
 * formulation's product column by column (1e-13), then every supported variant
 * and 2 and 3 threads against the scalar one-thread matrix (1e-13).  Loop
 * index: rung * NCOUNTS + count. */
START_TEST(test_dense) {
  static const char *const variants[] = {"avx2", "avx512"};
  size_t k = (size_t)_i / NCOUNTS, n = counts[(size_t)_i % NCOUNTS], d = 3 * n;
  static double M[9 * NMAX * NMAX], R[9 * NMAX * NMAX], V[9 * NMAX * NMAX];
  double r[3 * NMAX], F[3 * NMAX], e1[3 * NMAX], col[3 * NMAX];
  fib_mobility *m = rung(k, n);
  ck_assert_ptr_nonnull(m);
  cloud(n, 15485863ULL + n, r, F);
  ck_assert_int_eq(fib_isa_select("scalar", NULL, 0), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
  for (size_t c = 0; c < d; c++) {
    memset(e1, 0, d * sizeof *e1);
    e1[c] = 1.0;
    reference_mf((long)k, n, r, e1, col);
    for (size_t rr = 0; rr < d; rr++) R[rr * d + c] = col[rr];
  }
  double e = rel_diff(d * d, M, R);
  ck_assert_msg(e < 1e-13, "%s n=%zu dense: fused vs pair-by-pair %.3g", rungs[k], n, e);
  for (size_t v = 0; v < 2; v++) {
    if (!fib_isa_supported(variants[v])) continue; /* test_variants_equal_scalar says so */
    ck_assert_int_eq(fib_isa_select(variants[v], NULL, 0), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, r, V), FIB_SUCCESS);
    e = rel_diff(d * d, V, M);
    ck_assert_msg(e < 1e-13, "%s %s n=%zu dense vs scalar %.3g", rungs[k], variants[v], n, e);
  }
  ck_assert_int_eq(fib_isa_select("scalar", NULL, 0), FIB_SUCCESS);
  for (int t = 2; t <= 3; t++) {
    ck_assert_int_eq(fib_mobility_set_threads(m, t), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, r, V), FIB_SUCCESS);
    e = rel_diff(d * d, V, M);
    ck_assert_msg(e < 1e-13, "%s n=%zu dense with %d threads %.3g", rungs[k], n, t, e);
  }
  fib_mobility_free(m);
  fib_isa_select("auto", NULL, 0);
}
END_TEST

START_TEST(test_select) {
  char msg[256] = "";
  ck_assert_int_eq(fib_isa_select("sse9", msg, sizeof msg), FIB_EVALUE);
  ck_assert_msg(strstr(msg, "sse9") && strstr(msg, "scalar"), "message names value and choices: %s", msg);
  ck_assert_int_eq(fib_isa_select(NULL, msg, sizeof msg), FIB_EINVAL);
  ck_assert_int_eq(fib_isa_supported("scalar"), 1);
  ck_assert_int_eq(fib_isa_supported("sse9"), 0);
  ck_assert_int_eq(fib_isa_select("auto", msg, sizeof msg), FIB_SUCCESS);
  /* auto = the widest supported variant */
  const char *want = fib_isa_supported("avx512") ? "avx512" : fib_isa_supported("avx2") ? "avx2" : "scalar";
  ck_assert_str_eq(fib_isa_name(), want);
  setenv("FIBFLOW_ISA", "scalar", 1);
  ck_assert_int_eq(fib_isa_from_env(msg, sizeof msg), FIB_SUCCESS);
  ck_assert_str_eq(fib_isa_name(), "scalar");
  setenv("FIBFLOW_ISA", "avx", 1);
  ck_assert_int_eq(fib_isa_from_env(msg, sizeof msg), FIB_EVALUE);
  ck_assert_msg(strstr(msg, "FIBFLOW_ISA") && strstr(msg, "\"avx\""), "message names the variable: %s", msg);
  ck_assert_str_eq(fib_isa_name(), "scalar"); /* unchanged by the refused value */
  unsetenv("FIBFLOW_ISA");
  ck_assert_int_eq(fib_isa_from_env(msg, sizeof msg), FIB_SUCCESS);
  ck_assert_str_eq(fib_isa_name(), want);
}
END_TEST

static Suite *pair_kernels_suite(void) {
  Suite *s = suite_create("pair_kernels");
  TCase *tc = tcase_create("core");
  tcase_add_loop_test(tc, test_fused_equals_second_formulation, 0, (int)(3 * NCOUNTS));
  tcase_add_loop_test(tc, test_variants_equal_scalar, 0, (int)(3 * NCOUNTS));
  tcase_add_loop_test(tc, test_threads, 0, 3);
  tcase_add_loop_test(tc, test_dense, 0, (int)(3 * NCOUNTS));
  tcase_add_test(tc, test_select);
  suite_add_tcase(s, tc);
  return s;
}

FIB_CHECK_MAIN(pair_kernels_suite)
