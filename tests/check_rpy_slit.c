/* check_rpy_slit.c -- the exact slit correction (lib/slit.h) and the rpy-slit
 * rung against their oracles (issue 16; doc/hydrodynamics.md 3.2-3.3).
 *   - the fixtures of scripts/derive/slit_reference.py (tests/data/
 *     slit_reference.txt: 59 self entries, 7 pair blocks; the script's second,
 *     mpmath formulation): the direct quadrature to 1e-12 mu0, the rung's table
 *     to 1e-9 mu0;
 *   - issue 16's table of mu_par, mu_perp at h = 3, 6, 10 d (6 decimals);
 *   - the table against the direct quadrature at random (rho, z, z0), and the
 *     rung's pass against the plain table evaluation;
 *   - reciprocity M = M^T and the mirror z -> h - z (P M P);
 *   - the receding walls: on the midplane h R_xx -> a (2 (9/16) 2 - 2 1.00412) / 2
 *     (two single-wall leading terms minus Faxen's RPY-level midplane coefficient,
 *     doc/hydrodynamics.md 3.2), and R -> 0 like 1/h;
 *   - Hele-Shaw's far field at rho = 6h, and continuity where the rung switches
 *     from the table to Hele-Shaw (rho = 8h);
 *   - positive definiteness (Cholesky) where rpy-wall2 loses it: rows of beads
 *     along both walls and straight midplane fibers (doc/accuracy.md, narrow
 *     channels);
 *   - the stresslet coupling (the ambient term): the one-wall route against the
 *     closed-form Blake stresslet image, the fixtures' 59 shear lags, the rung's
 *     pass against the direct quadrature, Hele-Shaw's far field;
 *   - what the rung accepts.
 * Units: a = 1/2, eta = 1/pi, mu0 = 1/3 (doc/model.md 1). */
#include <lapacke.h>
#include <stdio.h>
#include <string.h>
#include "fibtest.h"
#include "fib_mobility.h"
#include "fib_status.h"
#include "slit.h"
#include "rpy_kernels.h"
#include "wall_kernels.h"

static const double a = 0.5;
#define MU0 (1.0 / 3.0)

static fib_mobility *rung(const char *name, size_t n, double h) {
  fib_flow none = {&fib_flow_none, 0, 0, h};
  fib_mobility *m = fib_mobility_alloc(fib_mobility_lookup(name), n, 2, h, &none);
  ck_assert_ptr_nonnull(m);
  return m;
}

/* Dense M / mu0 of n beads (M[9 n^2]). */
static void dense(fib_mobility *m, const double *r, size_t n, double *M) {
  ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
  for (size_t k = 0; k < 9 * n * n; k++) M[k] /= MU0;
}

/* ---- the fixtures ---- */
#define NSELF_MAX 80
#define NPAIR_MAX 16
static double selfs[NSELF_MAX][4], pairs[NPAIR_MAX][16], lags[NSELF_MAX][3];
static int nself, npair, nlag;

static void read_fixtures(void) {
  FILE *f = fopen("tests/data/slit_reference.txt", "r");
  ck_assert_msg(f != NULL, "tests/data/slit_reference.txt (run from the source tree)");
  char line[2048];
  nself = npair = nlag = 0;
  while (fgets(line, sizeof line, f)) {
    if (line[0] == '#' || line[0] == '\n') continue;
    char *p = line;
    if (strncmp(line, "lag", 3) == 0) {
      ck_assert(nlag < NSELF_MAX);
      p += 3;
      for (int i = 0; i < 3; i++) lags[nlag][i] = strtod(p, &p);
      nlag++;
      continue;
    }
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
  ck_assert_int_eq(nlag, 59);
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

/* Oracle: the same fixtures through the rung (table, fused passes, damping off
 * since every bead is at least a from the walls): self blocks and two-bead
 * dense matrices to 1e-9 mu0. */
START_TEST(test_rung_fixtures) {
  read_fixtures();
  double worst = 0.0;
  fib_mobility *m = NULL;
  double hm = -1.0;
  for (int k = 0; k < nself; k++) {
    if (selfs[k][0] != hm) {
      fib_mobility_free(m);
      hm = selfs[k][0];
      m = rung("rpy-slit", 1, hm);
    }
    double r[3] = {1.7, -0.4, selfs[k][1]}, M[9];
    dense(m, r, 1, M);
    worst = fmax(worst, fmax(fabs(M[0] - selfs[k][2]), fabs(M[8] - selfs[k][3])));
    ck_assert_double_eq_tol(M[4], M[0], 1e-14);
    ck_assert_double_eq_tol(M[1], 0.0, 1e-14);
    ck_assert_double_eq_tol(M[2], 0.0, 1e-14);
  }
  fib_mobility_free(m);
  ck_assert_msg(worst < 1e-9, "self: largest |diff| %.3g mu0", worst);
  worst = 0.0;
  for (int k = 0; k < npair; k++) {
    m = rung("rpy-slit", 2, pairs[k][0]);
    double r[6], M[36];
    memcpy(r, pairs[k] + 1, 6 * sizeof *r);
    dense(m, r, 2, M);
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) {
        worst = fmax(worst, fabs(M[6 * p + 3 + q] - pairs[k][7 + 3 * p + q]));  /* target 0, source 1 */
        worst = fmax(worst, fabs(M[6 * (3 + q) + p] - pairs[k][7 + 3 * p + q])); /* its transpose */
      }
    fib_mobility_free(m);
  }
  ck_assert_msg(worst < 1e-9, "pairs: largest |diff| %.3g mu0", worst);
}
END_TEST

/* Oracle: issue 16's table (mu_par/mu0, mu_perp/mu0 at z = a, 2a, H/4, H/2),
 * to its 6 decimals. */
START_TEST(test_issue_table) {
  static const double H[3] = {3.0, 6.0, 10.0};
  static const double tab[3][4][2] = {
      {{0.472314, 0.246762}, {0.651269, 0.469548}, {0.600136, 0.370993}, {0.680077, 0.544522}},
      {{0.495307, 0.249856}, {0.716719, 0.494795}, {0.787656, 0.637869}, {0.834560, 0.761704}},
      {{0.498850, 0.249987}, {0.728316, 0.495971}, {0.870634, 0.775905}, {0.900004, 0.855632}}};
  for (int i = 0; i < 3; i++) {
    fib_mobility *m = rung("rpy-slit", 1, H[i]);
    double zs[4] = {a, 2 * a, H[i] / 4, H[i] / 2};
    for (int k = 0; k < 4; k++) {
      double r[3] = {0.0, 0.0, zs[k]}, M[9];
      dense(m, r, 1, M);
      ck_assert_msg(fabs(M[0] - tab[i][k][0]) <= 5e-7 && fabs(M[8] - tab[i][k][1]) <= 5e-7,
                    "h = %g z = %g: %.7f %.7f, issue 16 %.6f %.6f", H[i], zs[k], M[0], M[8], tab[i][k][0],
                    tab[i][k][1]);
    }
    fib_mobility_free(m);
  }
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
    double h = hs[ih], worst = 0.0, worst_s = 0.0;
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
      double P[3], Pt[3];
      ck_assert_int_eq(fib_slit_direct_stresslet(h, a, rho, z, z0, 24, 80.0, 0, P), FIB_SUCCESS);
      fib_slit_eval_stresslet(tab, rho, Ti, Tj, Pt);
      for (int s = 0; s < 3; s++) worst_s = fmax(worst_s, fabs(Pt[s] - P[s]));
    }
    ck_assert_msg(worst_s < 1e-9, "h = %g: stresslet table vs direct %.3g", h, worst_s);
    ck_assert_msg(worst < 1e-9, "h = %g: table vs direct %.3g mu0", h, worst);
  }
  free(tab);
  ck_assert_int_eq(fib_slit_table_build(1.0, a, NULL), FIB_EINVAL);
  double S[5];
  ck_assert_int_eq(fib_slit_direct(1.0, a, 0.0, 0.5, 0.5, 16, 60.0, S), FIB_EINVAL);
}
END_TEST

/* Oracle: the rung's pass (source contractions per panel, lib/slit.h) against
 * the plain table evaluation fib_slit_eval, through the rung: M(rpy-slit) -
 * M(rpy-wall2) = R block by block, 1e-14 mu0, for 25 beads spread over every
 * table panel at h = 4. */
START_TEST(test_pass_vs_eval) {
  enum { N = 25 };
  const double h = 4.0;
  double r[3 * N], *Ms = malloc(81 * N * N * sizeof *Ms), *Mw = malloc(81 * N * N * sizeof *Mw);
  double *tab = malloc(FIB_SLIT_TABLE_DOUBLES * sizeof *tab);
  ck_assert(Ms && Mw && tab);
  unsigned long long seed = 11;
  for (int i = 0; i < N; i++) {
    r[3 * i] = 1.3 * i;
    r[3 * i + 1] = 9.0 * fib_test_uniform(&seed);
    r[3 * i + 2] = a + (h - 2 * a) * fib_test_uniform(&seed);
  }
  fib_mobility *s = rung("rpy-slit", N, h), *w = rung("rpy-wall2", N, h);
  dense(s, r, N, Ms);
  dense(w, r, N, Mw);
  fib_mobility_free(s);
  fib_mobility_free(w);
  ck_assert_int_eq(fib_slit_table_build(h, a, tab), FIB_SUCCESS);
  double worst = 0.0;
  for (int i = 0; i < N; i++)
    for (int j = 0; j < N; j++) {
      double dx = r[3 * i] - r[3 * j], dy = r[3 * i + 1] - r[3 * j + 1], rho = hypot(dx, dy);
      if (rho >= FIB_SLIT_RHO_MAX * h) continue;
      double e[2] = {rho > 0 ? dx / rho : 0, rho > 0 ? dy / rho : 0}, Ti[FIB_SLIT_NZ], Tj[FIB_SLIT_NZ], S[5], R[9];
      fib_slit_cheb_z(tab, r[3 * i + 2], Ti);
      fib_slit_cheb_z(tab, r[3 * j + 2], Tj);
      fib_slit_eval(tab, rho, Ti, Tj, S);
      fib_slit_block(S, e, R);
      for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++) {
          size_t k = (size_t)(3 * i + p) * 3 * N + (size_t)(3 * j + q);
          worst = fmax(worst, fabs(Ms[k] - Mw[k] - R[3 * p + q]));
        }
    }
  ck_assert_msg(worst < 1e-14, "pass vs fib_slit_eval: %.3g mu0", worst);
  free(Ms);
  free(Mw);
  free(tab);
}
END_TEST

/* The reference for test_pass_vs_reference: the correction pass written pair
 * by pair with the plain table evaluation fib_slit_eval / fib_slit_eval_stresslet
 * (4 NR NZ^2 per scalar and pair, no contraction) and, beyond rho = 8h,
 * Hele-Shaw minus the superposed kernels, as lib/mobility_rpy_slit.c states
 * them; centres clamped to [a, h - a], damping b = min(1, distance/a). */
typedef struct ref_bead { double x[3], b, T[FIB_SLIT_NZ]; } ref_bead;

static void ref_beads(const double *tab, double h, const double *r, size_t n, ref_bead *B) {
  for (size_t i = 0; i < n; i++) {
    double z = r[3 * i + 2], d = fmin(z, h - z) / a;
    B[i].x[0] = r[3 * i];
    B[i].x[1] = r[3 * i + 1];
    B[i].x[2] = fmin(fmax(z, a), h - a);
    B[i].b = fmin(fmax(d, 0.0), 1.0);
    fib_slit_cheb_z(tab, B[i].x[2], B[i].T);
  }
}

/* R (3 x 3, units of mu0, undamped) of target i, source j. */
static void ref_block(const double *tab, double h, const ref_bead *bi, const ref_bead *bj, double R[9]) {
  double dx = bi->x[0] - bj->x[0], dy = bi->x[1] - bj->x[1], rho = hypot(dx, dy);
  double e[2] = {rho > 0 ? dx / rho : 0, rho > 0 ? dy / rho : 0}, S[5];
  if (rho < FIB_SLIT_RHO_MAX * h) {
    fib_slit_eval(tab, rho, bi->T, bj->T, S);
    fib_slit_block(S, e, R);
    return;
  }
  double Bm[9], Tm[9], d[3] = {dx, dy, bi->x[2] - bj->x[2]}, rr = sqrt(rho * rho + d[2] * d[2]), f, g;
  fib_rpy_tt(rr, a, &f, &g);
  fib_wall_uf(bi->x, bj->x, a, Bm);
  fib_wall_uf_top(bi->x, bj->x, a, h, Tm);
  double wi = bi->x[2] * (h - bi->x[2]) - a * a / 3, wj = bj->x[2] * (h - bj->x[2]) - a * a / 3;
  double hs = 9 * a * wi * wj / (h * h * h * rho * rho);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) {
      double H = (p < 2 && q < 2) ? hs * (2 * e[p] * e[q] - (p == q)) : 0.0;
      R[3 * p + q] = H - ((p == q ? f : 0.0) + g * d[p] * d[q] / (rr * rr)) - Bm[3 * p + q] - Tm[3 * p + q];
    }
}

/* dU[3] of target i per unit Exz of source j. */
static void ref_stresslet(const double *tab, double h, const ref_bead *bi, const ref_bead *bj, double dU[3]) {
  double dx = bi->x[0] - bj->x[0], dy = bi->x[1] - bj->x[1], rho = hypot(dx, dy);
  double e[2] = {rho > 0 ? dx / rho : 0, rho > 0 ? dy / rho : 0}, P[3];
  if (rho < FIB_SLIT_RHO_MAX * h) {
    fib_slit_eval_stresslet(tab, rho, bi->T, bj->T, P);
    dU[0] = P[0] - P[1] * (e[0] * e[0] - 0.5);
    dU[1] = -P[1] * e[0] * e[1];
    dU[2] = P[2] * e[0];
    return;
  }
  double E[9] = {0, 0, 1, 0, 0, 0, 1, 0, 0}, Ub[3], Ut[3], Uf[3], d[3] = {dx, dy, bi->x[2] - bj->x[2]};
  double rr = sqrt(rho * rho + d[2] * d[2]), nn[3] = {d[0] / rr, d[1] / rr, d[2] / rr}, al, be;
  fib_rpy_stresslet(rr, a, &al, &be);
  fib_rpy_stresslet_apply(al, be, nn, E, Uf);
  fib_wall_stresslet(bi->x, bj->x, E, a, Ub);
  fib_wall_stresslet_top(bi->x, bj->x, E, a, h, Ut);
  double wi = bi->x[2] * (h - bi->x[2]) - a * a / 3;
  double c = -(20.0 / 3.0) * a * a * a * 3 * wi * (h - 2 * bj->x[2]) / (2 * h * h * h * rho * rho);
  double hs[3] = {c * (2 * e[0] * e[0] - 1), c * 2 * e[1] * e[0], 0.0};
  for (int p = 0; p < 3; p++) dU[p] = hs[p] - Uf[p] - Ub[p] - Ut[p];
}

static double max_abs(const double *v, size_t n) {
  double m = 0.0;
  for (size_t k = 0; k < n; k++) m = fmax(m, fabs(v[k]));
  return m;
}

/* Oracle: the row-contracted pass (lib/slit_kernels.c) against the pair-by-pair
 * reference above, through the rung: M F, the ambient term (Poiseuille, every
 * bead its own Exz) and the dense assembly equal rpy-wall2's plus the
 * reference correction to 1e-13 of their largest entry, for N = 1, 2, 3, 17,
 * 67 beads at h = 4 over every table panel and beyond rho = 8h, some closer
 * than a to a wall (damped) or outside the channel (b = 0), on 1, 2 and 3
 * threads. */
START_TEST(test_pass_vs_reference) {
  static const size_t Ns[] = {1, 2, 3, 17, 67};
  const double h = 4.0;
  double *tab = malloc(FIB_SLIT_TABLE_DOUBLES * sizeof *tab);
  ck_assert_ptr_nonnull(tab);
  ck_assert_int_eq(fib_slit_table_build(h, a, tab), FIB_SUCCESS);
  fib_flow pois = {&fib_flow_poiseuille, 1.0, 0.0, h};
  unsigned long long seed = 29;
  for (size_t in = 0; in < 5; in++) {
    size_t n = Ns[in], d = 3 * n;
    double *r = malloc(d * sizeof *r), *F = malloc(d * sizeof *F), *U = malloc(d * sizeof *U);
    double *Uw = malloc(d * sizeof *Uw), *M = malloc(d * d * sizeof *M), *Mw = malloc(d * d * sizeof *Mw);
    double *Rm = calloc(d * d, sizeof *Rm), *Ua = calloc(d, sizeof *Ua);
    ref_bead *B = malloc(n * sizeof *B);
    ck_assert(r && F && U && Uw && M && Mw && Rm && Ua && B);
    for (size_t i = 0; i < n; i++) {
      /* a loose column along x over 45 = 11h (pairs in all 8 panels and beyond) */
      r[3 * i] = 45.0 * (double)i / (double)(n > 1 ? n - 1 : 1) + 0.1 * fib_test_uniform(&seed);
      r[3 * i + 1] = 2.0 * fib_test_uniform(&seed);
      r[3 * i + 2] = a + (h - 2 * a) * fib_test_uniform(&seed);
      if (i % 5 == 1) r[3 * i + 2] = 0.6 * a * fib_test_uniform(&seed);             /* near the bottom */
      if (i % 7 == 3) r[3 * i + 2] = h - 0.3 * a - 0.5 * a * fib_test_uniform(&seed); /* near the top */
      if (i == 30) r[3 * i + 2] = -0.2;                                              /* outside: b = 0 */
      for (int p = 0; p < 3; p++) F[3 * i + (size_t)p] = 2 * fib_test_uniform(&seed) - 1;
    }
    ref_beads(tab, h, r, n, B);
    double mu = 1.0 / (6.0 * a);
    for (size_t i = 0; i < n; i++)
      for (size_t j = 0; j < n; j++) {
        double R[9], c = mu * B[i].b * B[j].b, dU[3], E[9];
        ref_block(tab, h, &B[i], &B[j], R);
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) Rm[(3 * i + (size_t)p) * d + 3 * j + (size_t)q] = c * R[3 * p + q];
        fib_flow_strain(&pois, r + 3 * j, E);
        ref_stresslet(tab, h, &B[i], &B[j], dU);
        for (int p = 0; p < 3; p++) Ua[3 * i + (size_t)p] += B[i].b * B[j].b * 0.5 * (E[2] + E[6]) * dU[p];
      }
    /* rpy-wall2's parts */
    fib_mobility *w = fib_mobility_alloc(fib_mobility_lookup("rpy-wall2"), n, 2, h, &pois);
    ck_assert_ptr_nonnull(w);
    ck_assert_int_eq(fib_mobility_assemble(w, r, Mw), FIB_SUCCESS);
    for (size_t k = 0; k < d * d; k++) Mw[k] += Rm[k];
    ck_assert_int_eq(fib_mobility_apply(w, r, F, Uw), FIB_SUCCESS);
    for (size_t k = 0; k < d; k++)
      for (size_t l = 0; l < d; l++) Uw[k] += Rm[k * d + l] * F[l];
    double *Uaw = malloc(d * sizeof *Uaw);
    ck_assert_ptr_nonnull(Uaw);
    ck_assert_int_eq(fib_mobility_ambient(w, r, Uaw), FIB_SUCCESS);
    for (size_t k = 0; k < d; k++) Uaw[k] += Ua[k];
    fib_mobility_free(w);
    fib_mobility *s = fib_mobility_alloc(fib_mobility_lookup("rpy-slit"), n, 2, h, &pois);
    ck_assert_ptr_nonnull(s);
    double sM = max_abs(Mw, d * d), sU = max_abs(Uw, d), sA = max_abs(Uaw, d);
    for (int t = 1; t <= 3; t++) {
      ck_assert_int_eq(fib_mobility_set_threads(s, t), FIB_SUCCESS);
      double em = 0.0, eu = 0.0, ea = 0.0;
      ck_assert_int_eq(fib_mobility_assemble(s, r, M), FIB_SUCCESS);
      for (size_t k = 0; k < d * d; k++) em = fmax(em, fabs(M[k] - Mw[k]));
      ck_assert_int_eq(fib_mobility_apply(s, r, F, U), FIB_SUCCESS);
      for (size_t k = 0; k < d; k++) eu = fmax(eu, fabs(U[k] - Uw[k]));
      ck_assert_int_eq(fib_mobility_ambient(s, r, U), FIB_SUCCESS);
      for (size_t k = 0; k < d; k++) ea = fmax(ea, fabs(U[k] - Uaw[k]));
      ck_assert_msg(em <= 1e-13 * sM && eu <= 1e-13 * sU && ea <= 1e-13 * sA,
                    "N = %zu, %d threads: dense %.3g of %.3g, M F %.3g of %.3g, ambient %.3g of %.3g", n, t, em,
                    sM, eu, sU, ea, sA);
    }
    fib_mobility_free(s);
    free(r);
    free(F);
    free(U);
    free(Uw);
    free(M);
    free(Mw);
    free(Rm);
    free(Ua);
    free(Uaw);
    free(B);
  }
  free(tab);
}
END_TEST

/* Oracle: the stresslet coupling's Fourier route (lib/slit.h, P, Q, W) for the
 * bottom wall alone against the closed-form Rotne-Prager-Blake stresslet image
 * of lib/wall_kernels.h (scripts/derive/wall_kernels.py's sympy derivation): the
 * same derivation as the slit correction but for one wall, so it checks its
 * angular structure and signs, self and pairs, to 1e-12 (rate x length). */
START_TEST(test_stresslet_one_wall) {
  unsigned long long seed = 21;
  const double h = 50.0, E[9] = {0, 0, 1, 0, 0, 0, 1, 0, 0};
  double worst = 0.0;
  for (int it = 0; it < 40; it++) {
    double xi[3] = {0, 0, a + 6.0 * fib_test_uniform(&seed)}, xj[3];
    double rho = it < 8 ? 0.0 : 10.0 * fib_test_uniform(&seed), ph = 6.283185307179586 * fib_test_uniform(&seed);
    xi[0] = rho * cos(ph);
    xi[1] = rho * sin(ph);
    xj[0] = xj[1] = 0.0;
    xj[2] = it < 4 ? xi[2] : a + 6.0 * fib_test_uniform(&seed);
    double P[3], dU[3], e[2] = {rho > 0 ? cos(ph) : 0.0, rho > 0 ? sin(ph) : 0.0};
    ck_assert_int_eq(fib_slit_direct_stresslet(h, a, rho, xi[2], xj[2], 24, 80.0, 1, P), FIB_SUCCESS);
    fib_wall_stresslet(xi, xj, E, a, dU);
    double got[3] = {P[0] - P[1] * (e[0] * e[0] - 0.5), -P[1] * e[0] * e[1], P[2] * e[0]};
    for (int p = 0; p < 3; p++) worst = fmax(worst, fabs(got[p] - dU[p]));
  }
  ck_assert_msg(worst < 1e-12, "one-wall stresslet image: Fourier vs closed form %.3g", worst);
}
END_TEST

/* Oracle: slit_reference.py's lags of a free force-free bead in simple shear
 * (the fixtures' 59 lag lines; issue 16: -0.042834 at h = 3, z = 2a; -0.037296
 * at 5, 2.5a; -0.010401 at 10, 5a): the rung's ambient velocity minus v0
 * (Faxen vanishes in a linear flow), to 1e-9 (units gdot a). */
START_TEST(test_stresslet_lags) {
  read_fixtures();
  double worst = 0.0, hm = -1.0;
  fib_mobility *m = NULL;
  for (int k = 0; k < nlag; k++) {
    double h = lags[k][0], z = lags[k][1];
    if (h != hm) {
      fib_mobility_free(m);
      fib_flow sh = {&fib_flow_shear, 0.0, 1.0, h};
      m = fib_mobility_alloc(fib_mobility_lookup("rpy-slit"), 1, 2, h, &sh);
      ck_assert_ptr_nonnull(m);
      hm = h;
    }
    double r[3] = {0.4, 0.1, z}, U[3], v0[3];
    ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
    fib_flow_eval(&m->flow, r, v0, NULL, NULL);
    worst = fmax(worst, fabs((U[0] - v0[0]) / a - lags[k][2]));
    ck_assert_double_eq_tol(U[1], 0.0, 1e-15);
    ck_assert_double_eq_tol(U[2], 0.0, 1e-15);
    if ((h == 3.0 && z == 1.0) || (h == 5.0 && z == 1.25) || (h == 10.0 && z == 2.5)) {
      double want = h == 3.0 ? -0.042834 : h == 5.0 ? -0.037296 : -0.010401;
      ck_assert_msg(fabs((U[0] - v0[0]) / a - want) < 5e-7, "h = %g z = %g: %.7f", h, z, (U[0] - v0[0]) / a);
    }
  }
  fib_mobility_free(m);
  ck_assert_msg(worst < 1e-9, "lags: largest |diff| %.3g", worst);
}
END_TEST

/* Oracle: the rung's stresslet pass against the direct quadrature: for pairs
 * of beads in shear at h = 4 (inside the table), the ambient term of rpy-slit
 * minus rpy-wall2's is the correction P, Q, W of fib_slit_direct_stresslet,
 * both directions of each pair, to 1e-9 (the source's strain Exz = gdot/2). */
START_TEST(test_stresslet_pass_vs_direct) {
  const double h = 4.0;
  fib_flow sh = {&fib_flow_shear, 0.0, 1.0, h};
  fib_mobility *s = fib_mobility_alloc(fib_mobility_lookup("rpy-slit"), 2, 2, h, &sh);
  fib_mobility *w = fib_mobility_alloc(fib_mobility_lookup("rpy-wall2"), 2, 2, h, &sh);
  ck_assert(s && w);
  unsigned long long seed = 5;
  double worst = 0.0;
  for (int it = 0; it < 12; it++) {
    double rho = 1.2 + 20.0 * fib_test_uniform(&seed), ph = 6.283185307179586 * fib_test_uniform(&seed);
    double r[6] = {rho * cos(ph), rho * sin(ph), a + (h - 2 * a) * fib_test_uniform(&seed), 0, 0,
                   a + (h - 2 * a) * fib_test_uniform(&seed)};
    double Us[6], Uw[6];
    ck_assert_int_eq(fib_mobility_ambient(s, r, Us), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_ambient(w, r, Uw), FIB_SUCCESS);
    for (int i = 0; i < 2; i++) {
      int j = 1 - i;
      double e[2] = {(r[3 * i] - r[3 * j]) / rho, (r[3 * i + 1] - r[3 * j + 1]) / rho}, P[3], Pself[3];
      ck_assert_int_eq(fib_slit_direct_stresslet(h, a, rho, r[3 * i + 2], r[3 * j + 2], 16, 60.0, 0, P), FIB_SUCCESS);
      ck_assert_int_eq(fib_slit_direct_stresslet(h, a, 0.0, r[3 * i + 2], r[3 * i + 2], 16, 60.0, 0, Pself),
                       FIB_SUCCESS);
      double want[3] = {0.5 * (P[0] - P[1] * (e[0] * e[0] - 0.5) + Pself[0]), -0.5 * P[1] * e[0] * e[1],
                        0.5 * P[2] * e[0]};
      for (int p = 0; p < 3; p++) worst = fmax(worst, fabs(Us[3 * i + p] - Uw[3 * i + p] - want[p]));
    }
  }
  ck_assert_msg(worst < 1e-9, "stresslet pass vs direct %.3g", worst);
  fib_mobility_free(s);
  fib_mobility_free(w);
}
END_TEST

/* Oracle: the exact slit's stresslet far field is Hele-Shaw's d/dz0,
 *   dU_a = -(20/3) pi eta a^3 Exz 3 w_i (h - 2 z_j)(2 e_a e_x - delta_ax)/(2 pi eta h^3 rho^2),
 * checked on the table at rho = 6h (1e-5 of its scale: the evanescent modes), and
 * the rung's ambient term is continuous across its switch to it at rho = 8h. */
START_TEST(test_stresslet_far_field) {
  static const double cases[][3] = {{3.0, 1.0, 1.7}, {6.0, 3.0, 1.2}, {10.0, 2.0, 7.5}};
  double *tab = malloc(FIB_SLIT_TABLE_DOUBLES * sizeof *tab);
  ck_assert_ptr_nonnull(tab);
  for (int k = 0; k < 3; k++) {
    double h = cases[k][0], zi = cases[k][1], zj = cases[k][2], ph = 0.6, e[2] = {cos(ph), sin(ph)};
    ck_assert_int_eq(fib_slit_table_build(h, a, tab), FIB_SUCCESS);
    double rho = 6 * h, Ti[FIB_SLIT_NZ], Tj[FIB_SLIT_NZ], P[3];
    fib_slit_cheb_z(tab, zi, Ti);
    fib_slit_cheb_z(tab, zj, Tj);
    fib_slit_eval_stresslet(tab, rho, Ti, Tj, P);
    /* exact = free pair + superposed images + correction */
    double xi[3] = {rho * e[0], rho * e[1], zi}, xj[3] = {0, 0, zj}, E[9] = {0, 0, 1, 0, 0, 0, 1, 0, 0};
    double Ub[3], Ut[3], Uf[3], d[3] = {xi[0], xi[1], zi - zj}, r = sqrt(rho * rho + d[2] * d[2]), al, be;
    double nn[3] = {d[0] / r, d[1] / r, d[2] / r};
    fib_rpy_stresslet(r, a, &al, &be);
    fib_rpy_stresslet_apply(al, be, nn, E, Uf);
    fib_wall_stresslet(xi, xj, E, a, Ub);
    fib_wall_stresslet_top(xi, xj, E, a, h, Ut);
    double got[3] = {P[0] - P[1] * (e[0] * e[0] - 0.5), -P[1] * e[0] * e[1], P[2] * e[0]};
    double wi = zi * (h - zi) - a * a / 3, c = -(20.0 / 3.0) * a * a * a * 3 * wi * (h - 2 * zj) / (2 * h * h * h * rho * rho);
    double hs[3] = {c * (2 * e[0] * e[0] - 1), c * 2 * e[0] * e[1], 0.0}, worst = 0.0;
    for (int p = 0; p < 3; p++) worst = fmax(worst, fabs(Uf[p] + Ub[p] + Ut[p] + got[p] - hs[p]));
    ck_assert_msg(worst < 1e-5 * fabs(c), "h = %g: stresslet Hele-Shaw at 6h: %.3g of %.3g", h, worst, fabs(c));
    /* the rung across rho = 8h */
    fib_flow sh = {&fib_flow_shear, 0.0, 1.0, h};
    fib_mobility *m = fib_mobility_alloc(fib_mobility_lookup("rpy-slit"), 2, 2, h, &sh);
    ck_assert_ptr_nonnull(m);
    double U[2][6], s8 = FIB_SLIT_RHO_MAX * h;
    for (int q = 0; q < 2; q++) {
      double f = q ? 1 + 1e-12 : 1 - 1e-12, rr[6] = {s8 * f * e[0], s8 * f * e[1], zi, 0, 0, zj};
      ck_assert_int_eq(fib_mobility_ambient(m, rr, U[q]), FIB_SUCCESS);
    }
    double jump = 0.0;
    for (int p = 0; p < 6; p++) jump = fmax(jump, fabs(U[0][p] - U[1][p]));
    ck_assert_msg(jump < 1e-10, "h = %g: ambient jump at rho = 8h %.3g", h, jump);
    fib_mobility_free(m);
  }
  free(tab);
}
END_TEST

/* Oracle: the reciprocal theorem M = M^T (1e-14 relative) and the mirror
 * z -> h - z: M(mirrored beads) = P M P, P = diag(1, 1, -1) per bead. */
START_TEST(test_reciprocity_mirror) {
  enum { N = 12 };
  static const double hs[] = {2.5, 5.0, 30.0};
  unsigned long long seed = 3;
  for (size_t ih = 0; ih < 3; ih++) {
    double h = hs[ih], r[3 * N], rm[3 * N], M[9 * N * N], Mm[9 * N * N];
    for (int i = 0; i < N; i++) {
      /* a loose column (no two beads closer than 2a in x) over the whole width */
      r[3 * i] = 1.1 * i + 0.05 * fib_test_uniform(&seed);
      r[3 * i + 1] = 3.0 * fib_test_uniform(&seed) + (i % 3 == 0 ? 30.0 * h : 0.0); /* some beyond 8h */
      r[3 * i + 2] = a + (h - 2 * a) * fib_test_uniform(&seed);
      rm[3 * i] = r[3 * i];
      rm[3 * i + 1] = r[3 * i + 1];
      rm[3 * i + 2] = h - r[3 * i + 2];
    }
    fib_mobility *m = rung("rpy-slit", N, h);
    dense(m, r, N, M);
    dense(m, rm, N, Mm);
    fib_mobility_free(m);
    double sc = 0.0, asym = 0.0, mir = 0.0;
    size_t d = 3 * N;
    for (size_t k = 0; k < d * d; k++) sc = fmax(sc, fabs(M[k]));
    for (size_t i = 0; i < d; i++)
      for (size_t j = 0; j < d; j++) {
        asym = fmax(asym, fabs(M[i * d + j] - M[j * d + i]));
        double sg = ((i % 3 == 2) != (j % 3 == 2)) ? -1.0 : 1.0;
        mir = fmax(mir, fabs(Mm[i * d + j] - sg * M[i * d + j]));
      }
    ck_assert_msg(asym <= 1e-14 * sc, "h = %g: |M - M^T| %.3g", h, asym);
    ck_assert_msg(mir <= 1e-12 * sc, "h = %g: mirror %.3g", h, mir);
  }
}
END_TEST

/* Oracle: receding walls.  On the midplane of a wide slit the exact parallel
 * self mobility is 1 - 1.00412 (a/l) + O((a/l)^3), l = h/2 (Faxen's series at
 * RPY level, doc/hydrodynamics.md 3.2), the superposition 1 - 2 (9/16)(a/l) +
 * O((a/l)^3): h R_xx -> a (9/4 - 2 x 1.00412) = 0.12088 (three digits at h = 200),
 * and R vanishes like 1/h also for a pair 20 d from both walls at h = 50. */
START_TEST(test_receding_walls) {
  double prev = 0.0;
  static const double hs[] = {50.0, 100.0, 200.0};
  for (int k = 0; k < 3; k++) {
    double h = hs[k], r[6] = {0, 0, h / 2, 3.0, 0, h / 2}, Ms[36], Mw[36];
    fib_mobility *s = rung("rpy-slit", 2, h), *w = rung("rpy-wall2", 2, h);
    dense(s, r, 2, Ms);
    dense(w, r, 2, Mw);
    double hR = h * (Ms[0] - Mw[0]);
    if (k == 2) ck_assert_msg(fabs(hR - a * (2.25 - 2 * 1.00412)) < 2e-4, "h R_xx = %.6f", hR);
    if (k > 0) ck_assert_msg(fabs(hR - prev) < 2e-3 * hR, "h R_xx %.6f then %.6f", prev, hR);
    prev = hR;
    if (k == 0) {
      double r2[6] = {0, 0, 20.0, 3.0, 0, 30.0};
      dense(s, r2, 2, Ms);
      dense(w, r2, 2, Mw);
      for (int p = 0; p < 36; p++) ck_assert_double_le(fabs(Ms[p] - Mw[p]), 0.02);
    }
    fib_mobility_free(s);
    fib_mobility_free(w);
  }
}
END_TEST

/* Oracle: Hele-Shaw's far field M_ab = 3 w_i w_j (2 e_a e_b - delta_ab)/(2 pi eta
 * h^3 rho^2), w = z (h - z) - a^2/3 (doc/hydrodynamics.md 3.2), at rho = 6h
 * inside the table (1e-5 relative: the evanescent modes, e^{-6 pi} ~ 7e-9
 * times their amplitude); the rung's switch to it at rho = 8h is continuous
 * to 1e-10 mu0. */
START_TEST(test_hele_shaw) {
  static const double cases[][3] = {{3.0, 1.0, 1.7}, {6.0, 3.0, 1.2}, {10.0, 2.0, 7.5}};
  for (int k = 0; k < 3; k++) {
    double h = cases[k][0], zi = cases[k][1], zj = cases[k][2], ph = 0.6;
    fib_mobility *m = rung("rpy-slit", 2, h);
    double rho = 6 * h, e[2] = {cos(ph), sin(ph)}, r[6] = {rho * e[0], rho * e[1], zi, 0, 0, zj}, M[36];
    dense(m, r, 2, M);
    double wi = zi * (h - zi) - a * a / 3, wj = zj * (h - zj) - a * a / 3, worst = 0.0, sc = 0.0;
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) {
        double hs = (p < 2 && q < 2) ? 9 * a * wi * wj * (2 * e[p] * e[q] - (p == q)) / (h * h * h * rho * rho) : 0.0;
        worst = fmax(worst, fabs(M[6 * p + 3 + q] - hs));
        sc = fmax(sc, fabs(hs));
      }
    ck_assert_msg(worst < 1e-5 * sc, "h = %g: Hele-Shaw at 6h: %.3g of %.3g", h, worst, sc);
    /* across the switch */
    double Mlo[36], Mhi[36], rl[6], rr[6], s8 = FIB_SLIT_RHO_MAX * h;
    memcpy(rl, r, sizeof r);
    memcpy(rr, r, sizeof r);
    rl[0] = s8 * (1 - 1e-12) * e[0];
    rl[1] = s8 * (1 - 1e-12) * e[1];
    rr[0] = s8 * (1 + 1e-12) * e[0];
    rr[1] = s8 * (1 + 1e-12) * e[1];
    dense(m, rl, 2, Mlo);
    dense(m, rr, 2, Mhi);
    double jump = 0.0;
    for (int p = 0; p < 36; p++) jump = fmax(jump, fabs(Mlo[p] - Mhi[p]));
    ck_assert_msg(jump < 1e-10, "h = %g: jump at rho = 8h %.3g mu0", h, jump);
    fib_mobility_free(m);
  }
}
END_TEST

/* 0 when the dense mobility of the rung at r (n beads) has a Cholesky factor. */
static int cholesky(const char *name, double h, const double *r, size_t n) {
  size_t d = 3 * n;
  double *M = malloc(d * d * sizeof *M);
  ck_assert_ptr_nonnull(M);
  fib_mobility *m = rung(name, n, h);
  ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
  fib_mobility_free(m);
  lapack_int info = LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', (lapack_int)d, M, (lapack_int)d);
  free(M);
  return (int)info;
}

/* Oracle: the slit mobility is a Gram matrix (doc/hydrodynamics.md 1), so
 * positive definite: rows of k beads (spacing 1.05) touching both walls, and
 * straight midplane fibers of 10-60 beads (spacing 1.05), at h = 2.5, 5, 10,
 * 50 -- including the cases rpy-wall2 fails (asserted too: the midplane fiber
 * of 30 at h = 10, the rows of 10 at h = 50, doc/accuracy.md narrow channels). */
START_TEST(test_definite) {
  static const double hs[] = {2.5, 5.0, 10.0, 50.0};
  static const int ks[] = {1, 5, 10, 30};
  static const int Ns[] = {10, 30, 60};
  double *r = malloc(3 * 60 * sizeof *r);
  ck_assert_ptr_nonnull(r);
  for (int ih = 0; ih < 4; ih++) {
    double h = hs[ih];
    for (int q = 0; q < 4; q++) {
      int k = ks[q];
      for (int i = 0; i < k; i++) {
        r[3 * i] = r[3 * (k + i)] = 1.05 * i;
        r[3 * i + 1] = r[3 * (k + i) + 1] = 0.0;
        r[3 * i + 2] = a;
        r[3 * (k + i) + 2] = h - a;
      }
      ck_assert_msg(cholesky("rpy-slit", h, r, (size_t)(2 * k)) == 0, "rows of %d at h = %g", k, h);
    }
    for (int q = 0; q < 3; q++) {
      int N = Ns[q];
      for (int i = 0; i < N; i++) {
        r[3 * i] = 1.05 * i;
        r[3 * i + 1] = 0.0;
        r[3 * i + 2] = h / 2;
      }
      ck_assert_msg(cholesky("rpy-slit", h, r, (size_t)N) == 0, "midplane fiber of %d at h = %g", N, h);
    }
  }
  for (int i = 0; i < 30; i++) {
    r[3 * i] = 1.05 * i;
    r[3 * i + 1] = 0.0;
    r[3 * i + 2] = 5.0;
  }
  ck_assert_int_ne(cholesky("rpy-wall2", 10.0, r, 30), 0);
  for (int i = 0; i < 10; i++) {
    r[3 * i] = r[3 * (10 + i)] = 1.05 * i;
    r[3 * i + 1] = r[3 * (10 + i) + 1] = 0.0;
    r[3 * i + 2] = a;
    r[3 * (10 + i) + 2] = 50.0 - a;
  }
  ck_assert_int_ne(cholesky("rpy-wall2", 50.0, r, 20), 0);
  free(r);
}
END_TEST

/* Oracle: doc/model.md 3 -- the rung accepts two walls at h > 2 d only; an
 * instance needs h > 2a (the table's height range). */
START_TEST(test_accepts) {
  const fib_mobility_type *T = fib_mobility_lookup("rpy-slit");
  ck_assert_ptr_nonnull(T);
  fib_fiber_spec fs;
  memset(&fs, 0, sizeof fs);
  fs.N = 20; fs.k = 10.0; fs.l0 = 1.05; fs.z0 = 1.2;
  fib_scene s;
  memset(&s, 0, sizeof s);
  s.n_fibers = 1; s.fiber = &fs; s.walls = 2; s.vm = 1.0;
  char msg[256];
  s.h = 2.1;
  ck_assert_int_eq(fib_mobility_accepts(T, &s, msg, sizeof msg), FIB_SUCCESS);
  s.h = 2.0;
  ck_assert_int_eq(fib_mobility_accepts(T, &s, msg, sizeof msg), FIB_EREFUSED);
  ck_assert_ptr_nonnull(strstr(msg, "channel.h"));
  s.h = 10.0;
  s.walls = 1;
  ck_assert_int_eq(fib_mobility_accepts(T, &s, msg, sizeof msg), FIB_EREFUSED);
  ck_assert_ptr_nonnull(strstr(msg, "channel.walls"));
  ck_assert_ptr_null(fib_mobility_alloc(T, 3, 2, 1.0, NULL));
}
END_TEST

static Suite *rpy_slit_suite(void) {
  Suite *s = suite_create("rpy_slit");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, test_direct_fixtures);
  tcase_add_test(tc, test_rung_fixtures);
  tcase_add_test(tc, test_issue_table);
  tcase_add_test(tc, test_table_vs_direct);
  tcase_add_test(tc, test_pass_vs_eval);
  tcase_add_test(tc, test_pass_vs_reference);
  tcase_add_test(tc, test_stresslet_one_wall);
  tcase_add_test(tc, test_stresslet_lags);
  tcase_add_test(tc, test_stresslet_far_field);
  tcase_add_test(tc, test_stresslet_pass_vs_direct);
  tcase_add_test(tc, test_reciprocity_mirror);
  tcase_add_test(tc, test_receding_walls);
  tcase_add_test(tc, test_hele_shaw);
  tcase_add_test(tc, test_definite);
  tcase_add_test(tc, test_accepts);
  suite_add_tcase(s, tc);
  return s;
}

FIB_CHECK_MAIN(rpy_slit_suite)
