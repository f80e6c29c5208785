/* check_rpy_slit.c -- the exact slit correction (lib/slit.h) against its oracles
 * (issue 16; doc/hydrodynamics.md 3.2-3.3):
 *   - the fixtures of scripts/derive/slit_reference.py (tests/data/
 *     slit_reference.txt: 59 self entries, 7 pair blocks; the script's second,
 *     mpmath formulation): the direct quadrature to 1e-12 mu0;
 *   - the table against the direct quadrature at random (rho, z, z0).
 * Units: a = 1/2, eta = 1/pi, mu0 = 1/3 (doc/model.md 1). */
#include <stdio.h>
#include <string.h>
#include "fibtest.h"
#include "fib_mobility.h"
#include "fib_status.h"
#include "slit.h"
#include "rpy_kernels.h"
#include "wall_kernels.h"

static const double a = 0.5;

/* ---- the fixtures ---- */
#define NSELF_MAX 80
#define NPAIR_MAX 16
static double selfs[NSELF_MAX][4], pairs[NPAIR_MAX][16];
static int nself, npair;

static void read_fixtures(void) {
  FILE *f = fopen("tests/data/slit_reference.txt", "r");
  ck_assert_msg(f != NULL, "tests/data/slit_reference.txt (run from the source tree)");
  char line[2048];
  nself = npair = 0;
  while (fgets(line, sizeof line, f)) {
    if (line[0] == '#' || line[0] == '\n' || strncmp(line, "lag", 3) == 0) continue;
    char *p = line;
    if (strncmp(line, "pair", 4) == 0) {
      ck_assert(npair < NPAIR_MAX);
      p += 4;
      for (int i = 0; i < 16; i++) pairs[npair][i] = strtod(p, &p);
      npair++;
    } else {
      ck_assert(nself < NSELF_MAX);
      for (int i = 0; i < 4; i++) selfs[nself][i] = strtod(p, &p);
      nself++;
    }
  }
  fclose(f);
  ck_assert_int_eq(nself, 59);
  ck_assert_int_eq(npair, 7);
}

/* The exact block / mu0 by the direct quadrature plus the real-space parts:
 * free RPY (or I) + bottom and top Blake images (lib/wall_kernels.h) + R. */
static void direct_block(double h, const double *rt, const double *rs, double M[9]) {
  double dx = rt[0] - rs[0], dy = rt[1] - rs[1], dz = rt[2] - rs[2], rho = hypot(dx, dy);
  double e[2] = {rho > 0 ? dx / rho : 0.0, rho > 0 ? dy / rho : 0.0}, S[5], R[9], Bm[9], Tm[9];
  ck_assert_int_eq(fib_slit_direct(h, a, rho, rt[2], rs[2], 16, 60.0, S), FIB_SUCCESS);
  fib_slit_block(S, e, R);
  fib_wall_uf(rt, rs, a, Bm);
  fib_wall_uf_top(rt, rs, a, h, Tm);
  double r = sqrt(rho * rho + dz * dz), d[3] = {dx, dy, dz}, f = 1.0, g = 0.0;
  if (r > 0) fib_rpy_tt(r, a, &f, &g);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++)
      M[3 * p + q] = (p == q ? f : 0.0) + (r > 0 ? g * d[p] * d[q] / (r * r) : 0.0) + Bm[3 * p + q] +
                     Tm[3 * p + q] + R[3 * p + q];
}

/* Oracle: slit_reference.py's fixtures (its mpmath formulation, the same
 * equations solved independently): the C quadrature of lib/slit.c, completed by
 * the single-wall images, to 1e-12 mu0 (measured 5.6e-16 self, 5.3e-15 pairs). */
START_TEST(test_direct_fixtures) {
  read_fixtures();
  double worst = 0.0;
  for (int k = 0; k < nself; k++) {
    double x[3] = {0.0, 0.0, selfs[k][1]}, M[9];
    direct_block(selfs[k][0], x, x, M);
    worst = fmax(worst, fmax(fabs(M[0] - selfs[k][2]), fabs(M[8] - selfs[k][3])));
    ck_assert_double_eq_tol(M[4], M[0], 1e-15);
  }
  ck_assert_msg(worst < 1e-12, "self: largest |diff| %.3g mu0", worst);
  worst = 0.0;
  for (int k = 0; k < npair; k++) {
    double M[9];
    direct_block(pairs[k][0], pairs[k] + 1, pairs[k] + 4, M);
    for (int p = 0; p < 9; p++) worst = fmax(worst, fabs(M[p] - pairs[k][7 + p]));
  }
  ck_assert_msg(worst < 1e-12, "pairs: largest |diff| %.3g mu0", worst);
}
END_TEST

/* Oracle: the table against the direct quadrature (more nodes, wider range: 24
 * a panel, 80/(2h - |z - z0|)) at 300 random (rho < 8h, z, z0) per width, all
 * five scalars, 1e-9 mu0 (measured <= 9e-11). */
START_TEST(test_table_vs_direct) {
  static const double hs[] = {2.1, 3.0, 10.0, 50.0};
  double *tab = malloc(FIB_SLIT_TABLE_DOUBLES * sizeof *tab);
  ck_assert_ptr_nonnull(tab);
  unsigned long long seed = 77;
  for (size_t ih = 0; ih < sizeof hs / sizeof hs[0]; ih++) {
    double h = hs[ih], worst = 0.0;
    ck_assert_int_eq(fib_slit_table_build(h, a, tab), FIB_SUCCESS);
    for (int it = 0; it < 300; it++) {
      double z = a + (h - 2 * a) * fib_test_uniform(&seed), z0 = a + (h - 2 * a) * fib_test_uniform(&seed);
      double u = fib_test_uniform(&seed), rho = it < 40 ? 0.0 : 8.0 * h * u * u;
      if (it % 7 == 0) z0 = z;
      double S[5], It[5], Ti[FIB_SLIT_NZ], Tj[FIB_SLIT_NZ];
      ck_assert_int_eq(fib_slit_direct(h, a, rho, z, z0, 24, 80.0, S), FIB_SUCCESS);
      fib_slit_cheb_z(tab, z, Ti);
      fib_slit_cheb_z(tab, z0, Tj);
      fib_slit_eval(tab, rho, Ti, Tj, It);
      for (int s = 0; s < 5; s++) worst = fmax(worst, fabs(It[s] - S[s]));
    }
    ck_assert_msg(worst < 1e-9, "h = %g: table vs direct %.3g mu0", h, worst);
  }
  free(tab);
  ck_assert_int_eq(fib_slit_table_build(1.0, a, NULL), FIB_EINVAL);
  double S[5];
  ck_assert_int_eq(fib_slit_direct(1.0, a, 0.0, 0.5, 0.5, 16, 60.0, S), FIB_EINVAL);
}
END_TEST


static Suite *rpy_slit_suite(void) {
  Suite *s = suite_create("rpy_slit");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, test_direct_fixtures);
  tcase_add_test(tc, test_table_vs_direct);
  suite_add_tcase(s, tc);
  return s;
}

FIB_CHECK_MAIN(rpy_slit_suite)
