/* check_multipole.c -- the `multipole` rung (issue 17; lib/multipole.h,
 * lib/mobility_multipole.c, doc/hydrodynamics.md 7) against its oracles:
 *   - HYDROLIB (K. Hinsen's Fortran 77 multipole code, github.com/khinsen/HYDROLIB commit
 *     c0e7834; Hinsen, Comput. Phys. Commun. 88, 327, 1995), built and run by
 *     scripts/derive/hydrolib_reference.py: the FT friction matrices of pairs, a triangle and
 *     straight and bent 20-bead chains at every order L = 1 .. 4, without lubrication (the
 *     same truncated method: agreement to rounding) and with it (HYDROLIB's cutoffs, no taper:
 *     agreement to its interpolated tables), and its own example (six touching spheres);
 *     its multipole system driven by the ambient strain (scripts/derive/hydrolib_strain.py):
 *     the velocities of chains in shear and of the seed fiber's flip frame;
 *   - order L = 1 against RPY (the cross mobility exactly, the self mobility's difference
 *     -(1/5)(a/r)^6 along the axis and -(1/20)(a/r)^6 across it);
 *   - two spheres against the exact Jeffrey-Onishi functions (lib/lub_functions.h): the
 *     error falls with L; with lubrication the pair is exact;
 *   - Batchelor & Green's A, B (Wilson's independent values) from the rung's velocities;
 *   - a doublet's Jeffery orbit (a fibflow run);
 *   - reciprocity, positive definiteness, exchange and reflection symmetry;
 *   - the chains' rotation in shear and stretch under end forces per L.
 * Units: a = 1/2, eta = 1/pi, mu0 = 1/3 (doc/model.md 1). */
#include <gsl/gsl_math.h>
#include <lapacke.h>
#include <stdio.h>
#include <string.h>
#include "fibtest.h"
#include "fibtest_scene.h"
#include "fibtest_pair.h"
#include "fibflow.h"
#include "lub_functions.h"
#include "multipole.h"
#include "multipole_rung.h"

static const double a = 0.5;
#define MU0 (1.0 / 3.0)

static fib_mobility *rung(size_t n, int L, double cut, double taper, const fib_flow *flow) {
  fib_mobility *m = fib_mobility_alloc(&fib_mobility_multipole, n, 0, 50.0, flow);
  ck_assert_ptr_nonnull(m);
  ck_assert_int_eq(fib_multipole_set(m, L, cut, taper), FIB_SUCCESS);
  return m;
}

static const fib_flow still = {&fib_flow_none, 0.0, 0.0, 50.0};

/* ---- HYDROLIB's friction matrices ---- */

/* One case of tests/data/hydrolib_friction.txt (format in its header). */
typedef struct hl_case {
  char name[32];
  int lmax, lub, rigid, np, dim;
  double pos[20][3];
  double *zeta; /* dim x dim row-major */
} hl_case;

static int hl_read(FILE *f, hl_case *c) {
  char line[1 << 16];
  for (;;) {
    if (!fgets(line, sizeof line, f)) return 0;
    if (line[0] != '#') break;
  }
  int L;
  ck_assert_int_eq(sscanf(line, "case %31s lmax %d L %d lub %d rigid %d np %d dim %d", c->name, &c->lmax, &L,
                          &c->lub, &c->rigid, &c->np, &c->dim),
                   7);
  ck_assert_int_le(c->np, 20);
  for (int i = 0; i < c->np; i++) {
    ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
    ck_assert_int_eq(sscanf(line, "%lf %lf %lf", &c->pos[i][0], &c->pos[i][1], &c->pos[i][2]), 3);
  }
  c->zeta = malloc((size_t)c->dim * (size_t)c->dim * sizeof *c->zeta);
  for (int i = 0; i < c->dim; i++) {
    ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
    char *p = line;
    for (int j = 0; j < c->dim; j++) c->zeta[i * c->dim + j] = strtod(p, &p);
  }
  return 1;
}

/* HYDROLIB's lubrication cutoffs (centre distance in radii) for l_max = 0 .. 3 (its
 * lubrication_dp.f); a pair at the cutoff is corrected. */
static const double hl_cut[4] = {4.0, 3.8, 3.0, 2.6};

/* The rung's friction matrix in HYDROLIB's units (a = 1, eta = 1/(4 pi)) and ordering (per
 * sphere U then Omega): Z[36 np^2] row-major. */
static void friction_hl(const double (*pos)[3], int np, int L, int lub, double *Z) {
  const size_t N = (size_t)np, n6 = 6 * N;
  double r[60], *R = malloc(n6 * n6 * sizeof *R);
  for (size_t i = 0; i < N; i++)
    for (int p = 0; p < 3; p++) r[3 * i + p] = a * pos[i][p];
  fib_mobility *m = rung(N, L, lub ? hl_cut[L - 1] + 1e-9 : 2.0, 0.0, &still);
  ck_assert_int_eq(fib_multipole_resistance(m, r, R, NULL), FIB_SUCCESS);
  /* translation by 6 pi eta a: 3 here, 1.5 there; rotation by 8 pi eta a^3: 1 here, 2 there */
  const double sc[2] = {sqrt(0.5), sqrt(2.0)};
  for (size_t i = 0; i < N; i++)
    for (int P = 0; P < 6; P++)
      for (size_t j = 0; j < N; j++)
        for (int Q = 0; Q < 6; Q++) {
          size_t gi = P < 3 ? 3 * i + P : 3 * N + 3 * i + P - 3, gj = Q < 3 ? 3 * j + Q : 3 * N + 3 * j + Q - 3;
          Z[(6 * i + P) * n6 + 6 * j + Q] = sc[P / 3] * sc[Q / 3] * R[gi + gj * n6];
        }
  fib_mobility_free(m);
  free(R);
}

/* Oracle: HYDROLIB's friction matrices, every stored case without rigid connections.
 * Without lubrication both codes truncate the same induced-force system at order L, so they
 * agree to rounding (measured 5e-12 ... 1.4e-9 of max |zeta|, the largest on the chains at
 * L = 3, 4; held to 1e-8).  With lubrication (HYDROLIB's cutoffs, no taper) they differ by
 * HYDROLIB's linearly interpolated tables of the two-sphere remainder (node spacing 0.006
 * radii): measured <= 4.8e-5 of max |zeta| (3e-7 ... 4e-5 against the exact functions for the
 * pair at 2.1 radii, growing with L as its scripts report), held to 1e-4. */
START_TEST(test_hydrolib_friction) {
  FILE *f = fopen("tests/data/hydrolib_friction.txt", "r");
  ck_assert_msg(f != NULL, "tests/data/hydrolib_friction.txt: run from the repository root");
  hl_case c;
  int ncase = 0;
  double worst[2] = {0.0, 0.0};
  while (hl_read(f, &c)) {
    if (!c.rigid) {
      const size_t d = (size_t)c.dim;
      double *Z = malloc(d * d * sizeof *Z), zmax = 0.0, dev = 0.0;
      friction_hl((const double(*)[3])c.pos, c.np, c.lmax + 1, c.lub, Z);
      for (size_t k = 0; k < d * d; k++) {
        zmax = fmax(zmax, fabs(c.zeta[k]));
        dev = fmax(dev, fabs(Z[k] - c.zeta[k]));
      }
      dev /= zmax;
      worst[c.lub] = fmax(worst[c.lub], dev);
      ck_assert_msg(dev <= (c.lub ? 1e-4 : 1e-8), "%s l_max %d lub %d: max |zeta - HYDROLIB| = %.3g of max |zeta|",
                    c.name, c.lmax, c.lub, dev);
      free(Z);
      ncase++;
    }
    free(c.zeta);
  }
  fclose(f);
  ck_assert_int_eq(ncase, 48);
  printf("HYDROLIB friction: %d cases, worst %.2e (no lubrication), %.2e (lubrication)\n", ncase, worst[0],
         worst[1]);
}
END_TEST

/* Oracle: HYDROLIB's own example (example.f): six touching spheres in a rigid line, l_max = 2
 * (L = 3), lubrication, the rigid cluster's friction about its centre: along the axis
 * 3.28879, perpendicular 4.29691, rotation about the axis 9.91290, perpendicular 94.71505
 * (HYDROLIB's units; its output, also stored as the example6 case).  HYDROLIB drops the
 * diverging lubrication terms of rigidly connected pairs (they cancel in rigid motion); the
 * rung has no rigid connections, so the spheres sit at a gap xi = 1e-6 (the exact functions'
 * floor): the singular terms then cancel in rigid motion up to O(xi ln xi).  Within 1e-4
 * (issue 17). */
START_TEST(test_hydrolib_example) {
  enum { NS = 6 };
  const double xi = 1e-6, ref[4] = {3.28879, 4.29691, 9.91290, 94.71505};
  double pos[NS][3], Z[36 * NS * NS], P[6 * NS * 6], Zr[36];
  for (int i = 0; i < NS; i++) {
    pos[i][0] = (2.0 + xi) * (i - 2.5);
    pos[i][1] = pos[i][2] = 0.0;
  }
  friction_hl((const double(*)[3])pos, NS, 3, 1, Z);
  /* rigid-body projection: U_i = U + Omega x x_i, Omega_i = Omega */
  memset(P, 0, sizeof P);
  for (int i = 0; i < NS; i++)
    for (int p = 0; p < 3; p++) {
      P[(6 * i + p) * 6 + p] = 1.0;
      P[(6 * i + 3 + p) * 6 + 3 + p] = 1.0;
    }
  for (int i = 0; i < NS; i++) { /* (Omega x x)_p = eps_pqr Omega_q x_r, x = (x, 0, 0) */
    P[(6 * i + 1) * 6 + 5] = pos[i][0];  /* U_y = Omega_z x */
    P[(6 * i + 2) * 6 + 4] = -pos[i][0]; /* U_z = -Omega_y x */
  }
  for (int A = 0; A < 6; A++)
    for (int B = 0; B < 6; B++) {
      double acc = 0.0;
      for (int k = 0; k < 6 * NS; k++)
        for (int l = 0; l < 6 * NS; l++) acc += P[k * 6 + A] * Z[k * 6 * NS + l] * P[l * 6 + B];
      Zr[6 * A + B] = acc;
    }
  fib_ck_rel(Zr[0], ref[0], 1e-4);
  fib_ck_rel(Zr[7], ref[1], 1e-4);
  fib_ck_rel(Zr[21], ref[2], 1e-4);
  fib_ck_rel(Zr[28], ref[3], 1e-4);
  printf("HYDROLIB example: %.6f %.6f %.6f %.6f (HYDROLIB 3.28879 4.29691 9.91290 94.71505)\n", Zr[0], Zr[7],
         Zr[21], Zr[28]);
}
END_TEST

/* Oracle: HYDROLIB's own multipole system driven by the ambient strain (a driver of ours linked
 * with HYDROLIB's unmodified objects, scripts/derive/hydrolib_strain.py; tests/data/
 * hydrolib_strain.txt): every bead's velocity of a straight 20-bead chain force-free in shear
 * gdot = 1, aligned and tilted 30 degrees, and of the seed fiber's flip frame with its spring and
 * bending forces in gdot = 0.032, at L = 2, 3, 4, HYDROLIB's cutoffs without taper.  Relative
 * to the largest disturbance max_i |U_i - v0(x_i)|: without lubrication ('lub 0') and with
 * lubrication from exact pair friction ('lub 2', HYDROLIB's patch without its interpolated
 * tables) the two codes solve the same system: measured <= 3e-9, held to 1e-8; with HYDROLIB's
 * own tables ('lub 1') they differ by those tables' interpolation, held to 2e-4. */
START_TEST(test_hydrolib_strain) {
  FILE *f = fopen("tests/data/hydrolib_strain.txt", "r");
  ck_assert_msg(f != NULL, "tests/data/hydrolib_strain.txt: run from the repository root");
  char line[4096];
  int ncase = 0;
  double worst[3] = {0.0, 0.0, 0.0};
  while (fgets(line, sizeof line, f)) {
    char name[16];
    int lmax, lub;
    double tilt_or_frame;
    if (sscanf(line, "case %15s %*s %lf lmax %d lub %d", name, &tilt_or_frame, &lmax, &lub) != 4) continue;
    const int seed = strcmp(name, "seed") == 0, nb = 20;
    const double gdot = seed ? 0.032 : 1.0;
    double r[60], F[60] = {0}, UH[60], U[60];
    for (int i = 0; i < nb; i++) {
      ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
      double x[3], Fi[3] = {0, 0, 0}, u[3];
      int got = seed ? sscanf(line, "%*d r %lf %lf %lf F %lf %lf %lf U %lf %lf %lf", &x[0], &x[1], &x[2], &Fi[0],
                              &Fi[1], &Fi[2], &u[0], &u[1], &u[2])
                     : sscanf(line, "%*d r %lf %lf %lf U %lf %lf %lf", &x[0], &x[1], &x[2], &u[0], &u[1], &u[2]);
      ck_assert_int_eq(got, seed ? 9 : 6);
      for (int p = 0; p < 3; p++) { /* HYDROLIB's radius 1 -> fibflow's 1/2: lengths and velocities / 2 */
        r[3 * i + p] = 0.5 * x[p];
        F[3 * i + p] = Fi[p];
        UH[3 * i + p] = 0.5 * u[p];
      }
    }
    fib_flow sh = {&fib_flow_shear, 0.0, gdot, 50.0};
    fib_mobility *m = rung(nb, lmax + 1, lub ? hl_cut[lmax] + 1e-9 : 2.0, 0.0, &sh);
    ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
    fib_mobility_free(m);
    double scale = 0.0, dev = 0.0;
    for (int i = 0; i < nb; i++)
      for (int p = 0; p < 3; p++) {
        scale = fmax(scale, fabs(UH[3 * i + p] - (p == 0 ? gdot * r[3 * i + 2] : 0.0)));
        dev = fmax(dev, fabs(U[3 * i + p] - UH[3 * i + p]));
      }
    dev /= scale;
    worst[lub] = fmax(worst[lub], dev);
    ck_assert_msg(dev <= (lub == 1 ? 2e-4 : 1e-8), "%s %g l_max %d lub %d: max |U - U_HYDROLIB| = %.3g of the disturbance",
                  name, tilt_or_frame, lmax, lub, dev);
    ncase++;
  }
  fclose(f);
  ck_assert_int_eq(ncase, 27);
  printf("HYDROLIB strain response: %d cases, worst %.2e (no lubrication), %.2e (its tables), %.2e (exact pair "
         "friction)\n", ncase, worst[0], worst[1], worst[2]);
}
END_TEST

/* ---- order 1 and RPY ---- */

/* Oracle: the RPY tensor (Rotne & Prager 1969; Yamakawa 1970) for s = r/a >= 2, and the rpy
 * rung's pair block:
 * mu0 [(3/(4s) + 1/(2s^3)) I + (3/(4s) - 3/(2s^3)) r^r^].  At L = 1 the induced
 * multipoles are the force, the torque and the degenerate quadrupole, whose flows are
 * exactly RPY's: the cross mobility is RPY's to rounding, through every order; the self
 * mobility differs by the degenerate quadrupole's reflection, -(1/5)(a/r)^6 along the axis
 * and -(1/20)(a/r)^6 across it (scripts/derive/multipole.py, check 5), here held to 2 %
 * of that coefficient at s >= 10 (the next terms are (a/r)^2 smaller). */
START_TEST(test_order1_rpy) {
  const double ss[] = {2.1, 3.0, 5.0, 10.0, 20.0}, e[3] = {0.48, 0.6, 0.64};
  for (size_t k = 0; k < 5; k++) {
    const double s = ss[k], r = s * a;
    double x[6] = {0.1, 0.2, 0.3, 0.1 + r * e[0], 0.2 + r * e[1], 0.3 + r * e[2]}, M[36];
    fib_mobility *m = rung(2, 1, 2.0, 0.0, &still);
    fib_mobility *rp = fib_mobility_alloc(fib_mobility_lookup("rpy"), 2, 0, 50.0, &still);
    double Mr[36];
    ck_assert_ptr_nonnull(rp);
    ck_assert_int_eq(fib_mobility_assemble(m, x, M), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(rp, x, Mr), FIB_SUCCESS);
    for (int p = 0; p < 3; p++) /* the rpy rung's pair block */
      for (int q = 0; q < 3; q++) ck_assert(fabs(M[6 * p + 3 + q] - Mr[6 * p + 3 + q]) <= 1e-13 * MU0);
    fib_mobility_free(rp);
    double cI = 0.75 / s + 0.5 / (s * s * s), cR = 0.75 / s - 1.5 / (s * s * s), s6 = pow(s, -6.0);
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) {
        double rpy = MU0 * (cI * (p == q) + cR * e[p] * e[q]);
        ck_assert_msg(fabs(M[6 * p + 3 + q] - rpy) <= 1e-13 * MU0, "s = %g cross (%d,%d): %.17g vs RPY %.17g", s,
                      p, q, M[6 * p + 3 + q], rpy);
        if (s >= 10.0) {
          double dself = (M[6 * p + q] / MU0 - (p == q)) / s6;
          double want = -0.2 * e[p] * e[q] - 0.05 * ((p == q) - e[p] * e[q]);
          ck_assert_msg(fabs(dself - want) <= 0.02 * 0.2, "s = %g self (%d,%d): s^6 dM = %.6g, want %.6g", s, p,
                        q, dself, want);
        }
      }
    fib_mobility_free(m);
  }
}
END_TEST

/* ---- two spheres ---- */

/* Oracle: the exact two-sphere resistance functions (Jeffrey & Onishi 1984, Jeffrey 1992;
 * lib/lub_functions.h, themselves tested against Wilson's tables in tests/check_lub.c).  The
 * truncated method converges to them as L grows: the largest relative error over the ten FT
 * functions and the three strain combinations at s = 2.1, 3, 5 falls with L (table printed
 * and in doc/hydrodynamics.md 7) from L = 2 on, and at s = 5 it is below 1e-3 at L = 4.  With
 * lubrication the rung's pair IS the exact pair (the correction replaces the truncated
 * two-body part): its resistance equals the exact functions to 1e-10. */
START_TEST(test_two_sphere_convergence) {
  const double ss[] = {2.1, 3.0, 5.0};
  static double work[5 * FIB_MP_NBMAX * FIB_MP_NBMAX + 28 * FIB_MP_NBMAX];
  printf("two spheres, max relative error of X^A .. Y^C, X^G - X^G, Y^G - Y^G, Y^H + Y^H:\n  s    ");
  for (int L = 1; L <= FIB_MP_LMAX; L++) printf("   L = %d  ", L);
  printf("\n");
  for (size_t k = 0; k < 3; k++) {
    double X[FIB_LUB_PAIR_N], G[FIB_LUB_STRAIN_N], prev = INFINITY;
    fib_lub_pair_exact(ss[k] - 2.0, X);
    fib_lub_strain_exact(ss[k] - 2.0, G);
    const double g[3] = {G[FIB_LUB_XG11] - G[FIB_LUB_XG12], G[FIB_LUB_YG11] - G[FIB_LUB_YG12],
                         G[FIB_LUB_YH11] + G[FIB_LUB_YH12]};
    printf("  %-4g", ss[k]);
    for (int L = 1; L <= FIB_MP_LMAX; L++) {
      fib_mp c;
      double XL[10], gL[3], err = 0.0;
      ck_assert_int_eq(fib_mp_init(&c, L, a, 1.0 / M_PI), FIB_SUCCESS);
      ck_assert_int_eq(fib_mp_two_sphere(&c, ss[k] * a, XL, gL, work), FIB_SUCCESS);
      for (int q = 0; q < 10; q++)
        if (fabs(X[q]) > 1e-3) err = fmax(err, fabs(XL[q] / X[q] - 1.0));
      if (L >= 2) /* no strain response at L = 1 (no stresslet) */
        for (int q = 0; q < 3; q++) err = fmax(err, fabs(gL[q] / g[q] - 1.0));
      printf("  %.2e", err);
      if (L >= 2) {
        ck_assert_msg(err < prev, "s = %g: error %.3g at L = %d not below %.3g", ss[k], err, L, prev);
        if (ss[k] >= 5.0 && L == FIB_MP_LMAX) ck_assert_double_lt(err, 1e-3);
      }
      prev = err;
    }
    printf("\n");
  }
  /* with lubrication: exact */
  const double e[3] = {0.0, 0.0, 1.0};
  for (size_t k = 0; k < 3; k++) {
    double X[FIB_LUB_PAIR_N], x[6] = {0, 0, 0, 0, 0, ss[k] * a}, R[144], D[144];
    fib_lub_pair_exact(ss[k] - 2.0, X);
    fib_lub_pair_matrix(a, X, e, D); /* (Omega_1, Omega_2, U_1, U_2) */
    fib_mobility *m = rung(2, 3, 6.0, 1.0, &still);
    ck_assert_int_eq(fib_multipole_resistance(m, x, R, NULL), FIB_SUCCESS); /* (U_1, U_2, Omega_1, Omega_2) */
    const int map[12] = {6, 7, 8, 9, 10, 11, 0, 1, 2, 3, 4, 5};
    for (int P = 0; P < 12; P++)
      for (int Q = 0; Q < 12; Q++)
        ck_assert_msg(fabs(R[map[P] + 12 * map[Q]] - D[12 * P + Q]) <= 1e-10 * 3.0, "s = %g (%d,%d): %.15g vs %.15g",
                      ss[k], P, Q, R[map[P] + 12 * map[Q]], D[12 * P + Q]);
    fib_mobility_free(m);
  }
}
END_TEST

/* A and B of a force-free, torque-free pair in unbounded shear gdot z x^ from the rung's
 * ambient velocities (as tests/check_lub_flow.c: along (x^ + z^)/sqrt 2 the strain is
 * radial, along x^ transverse), order L, lubrication cutoff 12a. */
static void rung_AB(double s, int L, int coupling, double *A, double *B) {
  fib_flow sh = {&fib_flow_shear, 0.0, 1.0, 50.0};
  fib_mobility *m = rung(2, L, 12.0, 1.0, &sh);
  ck_assert_int_eq(fib_multipole_set_strain_coupling(m, coupling), FIB_SUCCESS);
  fib_test_ambient_AB(m, a, s, A, B);
  fib_mobility_free(m);
}

/* Oracle: Wilson's independent two-sphere mobility functions (Lamb's method; the MIT-licensed
 * tables of Pecnut/stokesian-dynamics, tests/data/batchelor_green_AB.txt) give Batchelor &
 * Green's A, B (J. Fluid Mech. 56, 375, 1972) at s = 2.025 ... 10: the rung's velocities at
 * L = 2, 3, 4 within 2e-5 (A) and 2e-4 (B), the tolerances of tests/check_lub_flow.c (Wilson's
 * own convergence); without the strain response the rung misses them by > 1 %. */
START_TEST(test_AB_wilson) {
  FILE *f = fopen("tests/data/batchelor_green_AB.txt", "r");
  ck_assert_msg(f != NULL, "tests/data/batchelor_green_AB.txt: run from the repository root");
  char line[512];
  int n = 0;
  double worst_off = 0.0;
  while (fgets(line, sizeof line, f)) {
    double s, Aw, Bw, A, B;
    if (line[0] == '#' || sscanf(line, "%lf %lf %lf", &s, &Aw, &Bw) != 3) continue;
    if (s < 2.02 || s > 10.0) continue;
    for (int L = 2; L <= FIB_MP_LMAX; L++) {
      rung_AB(s, L, 1, &A, &B);
      fib_ck_rel(A, Aw, 2e-5);
      fib_ck_rel(B, Bw, 2e-4);
    }
    rung_AB(s, 3, 0, &A, &B);
    worst_off = fmax(worst_off, fmax(fabs(A / Aw - 1.0), fabs(B / Bw - 1.0)));
    n++;
  }
  fclose(f);
  ck_assert_int_ge(n, 10);
  ck_assert_msg(worst_off > 1e-2, "without the strain response A, B should be off (worst %.3g)", worst_off);
}
END_TEST

/* ---- symmetries ---- */

/* Oracles: Lorentz reciprocity (M = M^T), dissipation (M positive definite), exchange of
 * bead labels (M permutes with them) and the mirror y -> -y (M -> P M P, P = diag(1,-1,1)),
 * and the ambient velocities of the mirrored configuration in the mirror-symmetric shear
 * gdot z x^.  A random 7-bead cluster (gaps >= 0.1a), L = 3 and 4, lubrication on. */
START_TEST(test_symmetries) {
  enum { NB = 7 };
  double r[3 * NB], rp[3 * NB], rm[3 * NB];
  unsigned long long seed = 17;
  for (int k = 0; k < NB; k++) {
    for (;;) {
      for (int p = 0; p < 3; p++) r[3 * k + p] = 3.0 * fib_test_uniform(&seed);
      int ok = 1;
      for (int j = 0; j < k; j++) {
        double d2 = 0.0;
        for (int p = 0; p < 3; p++) d2 += (r[3 * k + p] - r[3 * j + p]) * (r[3 * k + p] - r[3 * j + p]);
        if (d2 < (2.1 * a) * (2.1 * a)) ok = 0;
      }
      if (ok) break;
    }
  }
  const int perm[NB] = {3, 0, 6, 1, 5, 2, 4};
  for (int k = 0; k < NB; k++)
    for (int p = 0; p < 3; p++) {
      rp[3 * k + p] = r[3 * perm[k] + p];
      rm[3 * k + p] = p == 1 ? -r[3 * k + p] : r[3 * k + p];
    }
  fib_flow sh = {&fib_flow_shear, 0.0, 1.0, 50.0};
  for (int L = 3; L <= 4; L++) {
    fib_mobility *m = rung(NB, L, 6.0, 1.0, &sh);
    double M[9 * NB * NB], Mp[9 * NB * NB], Mm[9 * NB * NB], C[9 * NB * NB], U[3 * NB], Um[3 * NB];
    ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, rp, Mp), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, rm, Mm), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_ambient(m, rm, Um), FIB_SUCCESS);
    const int n = 3 * NB;
    for (int i = 0; i < n; i++)
      for (int j = 0; j < n; j++) {
        ck_assert_msg(fabs(M[i * n + j] - M[j * n + i]) <= 1e-12 * MU0, "L = %d: M not symmetric at (%d,%d)", L, i, j);
        int bi = i / 3, bj = j / 3, pi_ = i % 3, pj = j % 3;
        /* bead k of rp is bead perm[k] of r */
        ck_assert_msg(fabs(Mp[i * n + j] - M[(3 * perm[bi] + pi_) * n + 3 * perm[bj] + pj]) <= 1e-12 * MU0,
                      "L = %d: exchange", L);
        double sg = ((pi_ == 1) != (pj == 1)) ? -1.0 : 1.0;
        ck_assert_msg(fabs(Mm[i * n + j] - sg * M[i * n + j]) <= 1e-12 * MU0, "L = %d: mirror", L);
      }
    for (int i = 0; i < n; i++) {
      double sg = i % 3 == 1 ? -1.0 : 1.0;
      ck_assert_msg(fabs(Um[i] - sg * U[i]) <= 1e-12, "L = %d: mirrored ambient U[%d] %.15g vs %.15g", L, i, Um[i], U[i]);
    }
    memcpy(C, M, sizeof C);
    ck_assert_int_eq(LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', n, C, n), 0);
    fib_mobility_free(m);
  }
}
END_TEST

/* ---- chains ---- */

/* End-to-end rotation rate (x-z plane) and stretch rate d ln|R|/dt of a straight chain of NB
 * beads, bond 1.05 d, tilted by th in the shear plane, force-free in shear gdot = 1 (flow = 1)
 * or pulled apart by unit end forces without flow (flow = 0). */
static void chain_rates_strain(int L, double cut, double th, int flow, int strain, double *rot, double *stretch) {
  enum { NB = 20 };
  fib_flow sh = {&fib_flow_shear, 0.0, 1.0, 50.0};
  fib_mobility *m = rung(NB, L, cut, cut > 6.0 ? 1.0 : 0.0, flow ? &sh : &still);
  ck_assert_int_eq(fib_multipole_set_strain_coupling(m, strain), FIB_SUCCESS);
  double r[3 * NB], F[3 * NB] = {0}, U[3 * NB];
  for (int k = 0; k < NB; k++) {
    double t = 1.05 * (k - 0.5 * (NB - 1));
    r[3 * k] = t * cos(th);
    r[3 * k + 1] = 0.0;
    r[3 * k + 2] = 10.0 + t * sin(th);
  }
  if (!flow) {
    F[0] = -cos(th);
    F[2] = -sin(th);
    F[3 * (NB - 1)] = cos(th);
    F[3 * (NB - 1) + 2] = sin(th);
  }
  ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
  double R[3], dR[3];
  for (int p = 0; p < 3; p++) {
    R[p] = r[3 * (NB - 1) + p] - r[p];
    dR[p] = U[3 * (NB - 1) + p] - U[p];
  }
  double R2 = R[0] * R[0] + R[2] * R[2];
  *rot = (R[0] * dR[2] - R[2] * dR[0]) / R2;
  *stretch = (R[0] * dR[0] + R[2] * dR[2]) / R2;
  fib_mobility_free(m);
}

static void chain_rates(int L, double cut, double th, int flow, double *rot, double *stretch) {
  chain_rates_strain(L, cut, th, flow, 1, rot, stretch);
}

/* Oracles: convergence in L (the last step, L = 4 to 5, is smaller than the one before), and
 * HYDROLIB at L = 4 with its lubrication as run for issue 11 (its FT friction plus its own
 * multipole system's strain response; the numbers are the issue's): the flow-aligned chain
 * rotates at -3.7377e-3 gdot, and stretches at d ln|R|/dt = 0.02118 under unit end forces.
 * The rung with HYDROLIB's cutoff (2.6 radii at L = 4) within 1 % of both; the aligned
 * rotation needs the strain response (off: the aligned chain does not rotate at all). */
START_TEST(test_chain_convergence) {
  double rot[2][FIB_MP_LMAX + 1], str[2][FIB_MP_LMAX + 1], pull[FIB_MP_LMAX + 1];
  printf("20-bead chain, l0 = 1.05, shear gdot = 1 (rotation, d ln|R|/dt) and end forces (d ln|R|/dt):\n");
  for (int L = 1; L <= FIB_MP_LMAX; L++) {
    double dummy;
    chain_rates(L, 6.0, 0.0, 1, &rot[0][L], &str[0][L]);
    chain_rates(L, 6.0, M_PI / 6.0, 1, &rot[1][L], &str[1][L]);
    chain_rates(L, 6.0, 0.0, 0, &dummy, &pull[L]);
    printf("  L = %d: aligned %.6e %.3e, tilted 30 deg %.6e %.6e, pulled %.6f\n", L, rot[0][L], str[0][L],
           rot[1][L], str[1][L], pull[L]);
  }
  /* not monotone in L (issue 17 saw the same in HYDROLIB's tumbling times), but each step from
   * L = 3 on is smaller than the one before (doc/hydrodynamics.md 7.4); the last is asserted */
  const int K = FIB_MP_LMAX;
  ck_assert_msg(fabs(rot[0][K] - rot[0][K - 1]) < fabs(rot[0][K - 1] - rot[0][K - 2]), "aligned rotation");
  ck_assert_msg(fabs(rot[1][K] - rot[1][K - 1]) < fabs(rot[1][K - 1] - rot[1][K - 2]), "tilted rotation");
  ck_assert_msg(fabs(str[1][K] - str[1][K - 1]) < fabs(str[1][K - 1] - str[1][K - 2]), "tilted stretch");
  ck_assert_msg(fabs(pull[K] - pull[K - 1]) < fabs(pull[K - 1] - pull[K - 2]), "pulled chain");
  double r4, s4, p4, d;
  chain_rates(4, 2.6 + 1e-9, 0.0, 1, &r4, &s4);
  chain_rates(4, 2.6 + 1e-9, 0.0, 0, &d, &p4);
  printf("  L = 4, HYDROLIB's cutoff: aligned rotation %.6e (HYDROLIB -3.7377e-3), pulled %.6f (0.02118)\n", r4, p4);
  fib_ck_rel(r4, -3.7377e-3, 0.01);
  fib_ck_rel(p4, 0.02118, 0.01);
  double r4off;
  chain_rates_strain(4, 2.6 + 1e-9, 0.0, 1, 0, &r4off, &s4);
  printf("  without the strain response: aligned rotation %.6e\n", r4off);
  ck_assert_msg(fabs(r4off / -3.7377e-3 - 1.0) > 0.05, "without the strain response the rotation is %g", r4off);
}
END_TEST

/* ---- runs ---- */

/* Oracle: a rigid doublet in shear tumbles on a Jeffery orbit (Bretherton 1962; Batchelor &
 * Green 1972) with r_e^2 = (2 - B)/B, B the exact two-sphere function at its separation
 * (tests/check_lub_flow.c, exact_AB): flip-to-flip time (pi/gdot)(r_e + 1/r_e).  With
 * lubrication the rung's pair is exact at every order, so a fibflow run (k = 1e4, tilt 0.1,
 * l0 = 1.05, L = 3; a few hundred RHS calls) gives it within 1e-3 (issue 11 asks 0.5 %);
 * without the strain response the doublet does not tumble at all. */
START_TEST(test_doublet_jeffery) {
  /* without the strain response each bead follows the flow's rigid part at its centre: the
   * doublet aligns and does not tumble within t_end (Jeffery's r_e -> infinity) */
  double tau[2], lm, lm0;
  tau[1] = fib_test_doublet_tau("multipole", 1.05, fib_multipole_set_strain_coupling, 1, &lm);
  tau[0] = fib_test_doublet_tau("multipole", 1.05, fib_multipole_set_strain_coupling, 0, &lm0);
  double A, B;
  fib_test_exact_AB(lm / a, &A, &B);
  double re = sqrt((2.0 - B) / B), jef = M_PI * (re + 1.0 / re);
  printf("doublet l0 = 1.05: tau %.6f, Jeffery %.6f; without the strain response %.6f\n", tau[1], jef, tau[0]);
  fib_ck_rel(tau[1], jef, 1e-3);
  ck_assert_msg(fabs(tau[0] / jef - 1.0) > 5e-3, "without the strain response tau = %g, Jeffery %g", tau[0], jef);
}
END_TEST

/* The rung refuses walled scenes and touching beads with a one-line reason, overlapping
 * positions with a status, and its keys are range-checked. */
START_TEST(test_accepts) {
  char msg[256];
  for (long w = 1; w <= 2; w++) {
    fib_scene *s = fib_scene_alloc();
    char bad[64];
    ck_assert_ptr_nonnull(s);
    ck_assert_int_eq(fib_scene_set(s, "model.rung", "multipole", msg, sizeof msg), FIB_SUCCESS);
    ck_assert_int_eq(fib_scene_set(s, "channel.walls", w == 1 ? "1" : "2", msg, sizeof msg), FIB_SUCCESS);
    ck_assert_int_eq(fib_scene_set(s, "flow.type", "shear", msg, sizeof msg), FIB_SUCCESS);
    ck_assert_int_ne(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg), FIB_SUCCESS);
    ck_assert_msg(strstr(msg, "multipole") && strstr(msg, "channel.walls") && !strchr(msg, '\n'), "%s", msg);
    fib_scene_free(s);
  }
  {
    fib_scene *s = fib_scene_alloc();
    char bad[64];
    ck_assert_ptr_nonnull(s);
    ck_assert_int_eq(fib_scene_set(s, "model.rung", "multipole", msg, sizeof msg), FIB_SUCCESS);
    ck_assert_int_eq(fib_scene_set(s, "channel.walls", "0", msg, sizeof msg), FIB_SUCCESS);
    ck_assert_int_eq(fib_scene_set(s, "flow.type", "shear", msg, sizeof msg), FIB_SUCCESS);
    ck_assert_int_eq(fib_scene_set(s, "fiber.l0", "0.9", msg, sizeof msg), FIB_SUCCESS);
    ck_assert_int_ne(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg), FIB_SUCCESS);
    ck_assert_msg(strstr(msg, "fiber.l0 = 0.9") && !strchr(msg, '\n'), "%s", msg);
    fib_scene_free(s);
  }
  fib_mobility *m = rung(2, 3, 6.0, 1.0, &still);
  double x[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.99}, F[6] = {0}, U[6];
  ck_assert_int_eq(fib_mobility_velocity(m, x, F, U), FIB_ESOLVER); /* overlapping: refused */
  ck_assert_int_eq(fib_multipole_set(m, 0, 6.0, 1.0), FIB_ERANGE);
  ck_assert_int_eq(fib_multipole_set(m, FIB_MP_LMAX + 1, 6.0, 1.0), FIB_ERANGE);
  ck_assert_int_eq(fib_multipole_set(m, 3, 2.5, 1.0), FIB_ERANGE);
  fib_mobility_free(m);
}
END_TEST

static Suite *multipole_suite(void) {
  Suite *s = suite_create("multipole");
  TCase *tk = tcase_create("kernels");
  tcase_set_timeout(tk, 300);
  tcase_add_test(tk, test_hydrolib_friction);
  tcase_add_test(tk, test_hydrolib_example);
  tcase_add_test(tk, test_hydrolib_strain);
  tcase_add_test(tk, test_order1_rpy);
  tcase_add_test(tk, test_two_sphere_convergence);
  tcase_add_test(tk, test_AB_wilson);
  tcase_add_test(tk, test_symmetries);
  tcase_add_test(tk, test_chain_convergence);
  tcase_add_test(tk, test_accepts);
  suite_add_tcase(s, tk);
  TCase *tr = tcase_create("runs");
  tcase_set_timeout(tr, 600);
  tcase_add_test(tr, test_doublet_jeffery);
  suite_add_tcase(s, tr);
  return s;
}

FIB_CHECK_MAIN(multipole_suite)
