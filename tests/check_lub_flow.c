/* check_lub_flow.c -- the `lub` rung in ambient flows: its strain coupling
 * (lib/mobility_lub.c: the near field on U - U_inf with the X^G, Y^G, Y^H strain
 * drive, the far field's stresslet rotlets), against two-sphere oracles and whole
 * runs.  Each test names its oracle; the flow-driven ones also show that the
 * test-only switch fib_lub_set_strain_coupling(m, 0) (the old rigid-reference
 * coupling) fails them.  Units: a = 0.5, eta = 1/pi (README "Units"). */
#include <string.h>
#include <gsl/gsl_math.h>
#include <lapacke.h>
#include "fibtest.h"
#include "fibtest_scene.h"
#include "fibtest_pair.h"
#include "fibflow.h"
#include "lub_farfield.h"
#include "lub_functions.h"
#include "lub_rung.h"

static const double a = FIB_BEAD_RADIUS;

/* ---- the exact two-sphere oracle ----
 * Batchelor & Green's A, B from the two-sphere resistance functions by the mode formulas of
 * tests/fibtest_pair.h (fib_test_exact_AB).  This is a different path from the rung's (a
 * 6n x 6n resistance with the far field and its two-body restriction, Cholesky, Schur
 * complement): agreement tests the rung's assembly, the far-field subtraction and the signs of
 * the strain drive; the functions themselves are tested against public tables in
 * tests/check_lub.c.  A and B here are also checked against Batchelor & Green's far-field
 * series and Wilson's independent mobility functions below. */
static void exact_AB(double s, double *A, double *B) { fib_test_exact_AB(s, A, B); }

/* Batchelor & Green's far-field series (J. Fluid Mech. 56, 375, 1972; s = r/a), through
 * s^-12, with the coefficients derived exactly (rational arithmetic) from the
 * Jeffrey-Onishi recurrences by scripts/derive/lub_tables.py (bg_far_series): they
 * agree with Batchelor & Green's through s^-11 for A and through s^-12 for B; A's
 * s^-12 coefficient comes out 935/2 (a remembered "430" for it could not be checked
 * against the paper). */
static double bg_A_far(double s) {
  double u = 1.0 / s, u3 = u * u * u;
  return u3 * (5.0 + u * u * (-8.0 + u * (25.0 + u * (0.0 + u * (-35.0 + u * (125.0 + u * (-102.0 + u * (12.5 + u * 467.5))))))));
}
static double bg_B_far(double s) {
  double u = 1.0 / s, u5 = u * u * u * u * u;
  return u5 * (16.0 + u * u * u * (10.0 + u * u * (-36.0 + u * (-25.0 + u * -36.0)))) / 3.0;
}

/* A and B from the rung's ambient velocities of a force-free pair in unbounded
 * simple shear gdot z x^ (E_xz = 1/2, Omega = y^/2): along r^ = (x^ + z^)/sqrt 2 the
 * strain is purely radial, (U_2 - U_1).r^ = (r/2)(1 - A); along r^ = x^ it is purely
 * transverse, (U_2 - U_1)_z = -(r/2) B (the rotation -r/2 plus E.r = r/2 z^ times
 * 1 - B).  Pair cutoff 12a: the near field covers every s <= 11. */
static void rung_AB(double s, int coupling, double *A, double *B) {
  fib_flow sh = {&fib_flow_shear, 0.0, 1.0, 50.0};
  fib_mobility *m = fib_mobility_alloc(&fib_mobility_lub, 2, 0, 50.0, &sh);
  ck_assert_ptr_nonnull(m);
  ck_assert_int_eq(fib_lub_set_cutoffs(m, 12.0, 1.0, FIB_LUB_WALL_CUTOFF, FIB_LUB_WALL_TAPER), FIB_SUCCESS);
  ck_assert_int_eq(fib_lub_set_strain_coupling(m, coupling), FIB_SUCCESS);
  fib_test_ambient_AB(m, a, s, A, B);
  fib_mobility_free(m);
}

/* Oracle: the exact two-sphere A(s), B(s) above, r/a = 2.01 ... 10.  Issue 11 asks
 * for 1e-4; the rung's assembly (far field, its two-body restriction, Cholesky,
 * Schur complement) reproduces the mode formula to rounding (measured 1e-14), so the
 * test holds it to 1e-9.  The old rigid-reference coupling misses them by far more. */
START_TEST(test_pair_AB_exact) {
  const double ss[] = {2.01, 2.02, 2.05, 2.1, 2.2, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0};
  double worst_old = 0.0;
  for (size_t k = 0; k < sizeof ss / sizeof ss[0]; k++) {
    double A, B, Ae, Be, Ao, Bo;
    exact_AB(ss[k], &Ae, &Be);
    rung_AB(ss[k], 1, &A, &B);
    fib_ck_rel(A, Ae, 1e-9);
    fib_ck_rel(B, Be, 1e-9);
    rung_AB(ss[k], 0, &Ao, &Bo);
    worst_old = fmax(worst_old, fmax(fabs(Ao / Ae - 1.0), fabs(Bo / Be - 1.0)));
  }
  ck_assert_msg(worst_old > 1e-2, "the old coupling should miss A, B (worst %.3g)", worst_old);
}
END_TEST

/* Oracle: Batchelor & Green's far-field series through s^-12 for s >= 5, for the
 * rung and for the exact oracle.  The tolerance is three times the series' last
 * term (467.5 s^-12 for A, 12 s^-12 for B) relative to the value: the next terms
 * are of that size (the measured remainder at s = 5 is 7e-7 of A, 3.9e-5 of B) and
 * fall off as s^-13 or faster. */
START_TEST(test_pair_AB_far_series) {
  for (double s = 5.0; s <= 10.01; s += 1.0) {
    double A, B, Ae, Be, s12 = pow(s, -12.0);
    rung_AB(s, 1, &A, &B);
    exact_AB(s, &Ae, &Be);
    double tA = 3.0 * 467.5 * s12 / bg_A_far(s), tB = 3.0 * 12.0 * s12 / bg_B_far(s);
    fib_ck_rel(A, bg_A_far(s), tA);
    fib_ck_rel(Ae, bg_A_far(s), tA);
    fib_ck_rel(B, bg_B_far(s), tB);
    fib_ck_rel(Be, bg_B_far(s), tB);
  }
}
END_TEST

/* Oracle: Batchelor & Green's near-contact forms: 1 - A ~ 4.077 xi (their eq. 5.16,
 * the constant from the squeeze resistance 1/(4 xi) and the contact strain drive)
 * and B growing only logarithmically towards its contact value ~0.406, so B stays
 * between its value at xi = 1e-2 and 0.406 while rising as xi falls. */
START_TEST(test_pair_AB_near_contact) {
  double A, B, Bprev = 0.0;
  for (double xi = 1e-2; xi > 5e-5; xi /= 10.0) {
    rung_AB(2.0 + xi, 1, &A, &B);
    if (xi < 2e-4) fib_ck_rel((1.0 - A) / xi, 4.077, 0.02);
    ck_assert_double_gt(B, Bprev);
    ck_assert_double_lt(B, 0.406);
    Bprev = B;
  }
  double Ao, Bo;
  rung_AB(2.0001, 0, &Ao, &Bo);
  ck_assert_msg(fabs((1.0 - Ao) / 1e-4 / 4.077 - 1.0) > 0.05, "old coupling 1 - A = %.4g xi", (1.0 - Ao) / 1e-4);
}
END_TEST

/* Oracle: Wilson's independent two-sphere mobility functions (Lamb's method, via
 * the MIT-licensed tables of Pecnut/stokesian-dynamics; tests/data/
 * batchelor_green_AB.txt names the source and the conversion): A, B at its nodes in
 * [2.025, 10] from the exact oracle above and from the rung. */
START_TEST(test_pair_AB_wilson) {
  FILE *f = fopen("tests/data/batchelor_green_AB.txt", "r");
  ck_assert_msg(f != NULL, "tests/data/batchelor_green_AB.txt: run from the repository root");
  char line[512];
  int n = 0;
  while (fgets(line, sizeof line, f)) {
    double s, Aw, Bw;
    if (line[0] == '#' || sscanf(line, "%lf %lf %lf", &s, &Aw, &Bw) != 3) continue;
    if (s < 2.02 || s > 10.0) continue;
    double A, B, Ae, Be;
    exact_AB(s, &Ae, &Be);
    rung_AB(s, 1, &A, &B);
    fib_ck_rel(Ae, Aw, 2e-5);
    fib_ck_rel(Be, Bw, 2e-4);
    fib_ck_rel(A, Aw, 2e-5);
    fib_ck_rel(B, Bw, 2e-4);
    n++;
  }
  fclose(f);
  ck_assert_int_ge(n, 10);
}
END_TEST

/* Oracle: the channel's mirror symmetry z -> h - z .  Plane Poiseuille
 * flow is symmetric about the midplane, so a configuration and its mirror image have
 * mirrored ambient velocities (U_x, U_y equal, U_z opposite) and mobilities; this
 * holds only if the top wall's images of every term -- the stresslet rotlets'
 * pseudovector sign included -- mirror the bottom wall's.  A 6-bead chain within the
 * wall cutoff of the bottom wall (pairs and bead-wall gaps corrected), h = 8. */
START_TEST(test_mirror_channel) {
  enum { NB = 6 };
  const double h = 8.0;
  double r[3 * NB], rm[3 * NB], U[3 * NB], Um[3 * NB], F[3 * NB], Fm[3 * NB];
  unsigned long long seed = 77;
  for (int k = 0; k < NB; k++) {
    r[3 * k] = 1.06 * k + 0.1 * fib_test_uniform(&seed);
    r[3 * k + 1] = 0.2 * fib_test_uniform(&seed);
    r[3 * k + 2] = 0.9 + 0.25 * k + 0.2 * fib_test_uniform(&seed);
    for (int p = 0; p < 3; p++) F[3 * k + p] = fib_test_uniform(&seed) - 0.5;
  }
  for (int k = 0; k < NB; k++) {
    rm[3 * k] = r[3 * k];
    rm[3 * k + 1] = r[3 * k + 1];
    rm[3 * k + 2] = h - r[3 * k + 2];
    Fm[3 * k] = F[3 * k];
    Fm[3 * k + 1] = F[3 * k + 1];
    Fm[3 * k + 2] = -F[3 * k + 2];
  }
  fib_flow pois = {&fib_flow_poiseuille, 1.0, 0.0, h};
  fib_mobility *m = fib_mobility_alloc(&fib_mobility_lub, NB, 2, h, &pois);
  ck_assert_ptr_nonnull(m);
  for (int on = 0; on <= 1; on++) {
    ck_assert_int_eq(fib_lub_set_strain_coupling(m, on), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_velocity(m, rm, Fm, Um), FIB_SUCCESS);
    double sc = 0.0;
    for (int i = 0; i < 3 * NB; i++) sc = fmax(sc, fabs(U[i]));
    for (int k = 0; k < NB; k++) {
      ck_assert_double_eq_tol(Um[3 * k], U[3 * k], 1e-12 * sc);
      ck_assert_double_eq_tol(Um[3 * k + 1], U[3 * k + 1], 1e-12 * sc);
      ck_assert_double_eq_tol(Um[3 * k + 2], -U[3 * k + 2], 1e-12 * sc);
    }
  }
  fib_mobility_free(m);
}
END_TEST

/* In-place inverse of a symmetric positive definite 6 x 6 matrix (LAPACK Cholesky;
 * a symmetric matrix is its own transpose, so the storage order does not matter). */
static void inv6(double *A) {
  ck_assert_int_eq(LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', 6, A, 6), 0);
  ck_assert_int_eq(LAPACKE_dpotri(LAPACK_COL_MAJOR, 'L', 6, A, 6), 0);
  for (int j = 0; j < 6; j++)
    for (int i = j + 1; i < 6; i++) A[j + 6 * i] = A[i + 6 * j];
}

/* Oracle: the rung's equation for one bead near a wall in shear gdot z x^, rebuilt
 * from independent pieces: the far field's free velocity U^f (rung rpy-wall1), the
 * rung's resistance R with and without the wall correction (the far-field self block
 * of lub_farfield.h inverted), and the far field's spin of a free bead from the
 * closed form of its stresslet image, Omega^f_y = (gdot/2) [1 + b^2 (-(5/16)(a/z~)^3 +
 * (1/4)(a/z~)^5)] (z~ = max(z, a), b = min(1, z/a): scripts/derive/wall_kernels.py;
 * Goldman, Cox & Brenner 1967 for the leading term):
 *   U = U^f - [R^-1 dR_W delta]_U,   delta = (Omega^f, U^f - 0),   dR_W = R - R_far.
 * Heights 1.5a and 0.8a (damped, clamped); 1e-12 of |U^f|.  Leaving the wall images
 * out of the far field's spin moves U by about 1e-3 of it. */
START_TEST(test_wall_spin_reconstructed) {
  const double gd = 0.7, heights[] = {1.5 * a, 0.8 * a};
  fib_flow sh = {&fib_flow_shear, 0.0, gd, 50.0};
  for (int k = 0; k < 2; k++) {
    double x[3] = {0.3, -0.2, heights[k]}, U[3], Uf[3], R[36], Rf[36], Rm[36], dR[36];
    fib_mobility *m = fib_mobility_alloc(&fib_mobility_lub, 1, 1, 50.0, &sh);
    fib_mobility *f = fib_mobility_alloc(fib_mobility_lookup("rpy-wall1"), 1, 1, 50.0, &sh);
    ck_assert_ptr_nonnull(m);
    ck_assert_ptr_nonnull(f);
    ck_assert_int_eq(fib_mobility_ambient(m, x, U), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_ambient(f, x, Uf), FIB_SUCCESS);
    ck_assert_int_eq(fib_lub_resistance(m, x, R), FIB_SUCCESS); /* column-major = row-major (symmetric) */
    double b = fmin(1.0, x[2] / a), xt[3] = {x[0], x[1], fmax(x[2], a)}, t = a / xt[2];
    fib_lub_far_wall_self(a, xt, b, 0, Rf);
    inv6(Rf);
    for (int e = 0; e < 36; e++) dR[e] = R[e] - Rf[e];
    double dl[6] = {0.0, 0.5 * gd * (1.0 + b * b * (-(5.0 / 16.0) * t * t * t + 0.25 * t * t * t * t * t)), 0.0,
                    Uf[0], Uf[1], Uf[2]};
    double bb[6], y[6];
    for (int P = 0; P < 6; P++) {
      bb[P] = 0.0;
      for (int Q = 0; Q < 6; Q++) bb[P] += dR[6 * P + Q] * dl[Q];
    }
    memcpy(Rm, R, sizeof Rm);
    inv6(Rm);
    for (int P = 0; P < 6; P++) {
      y[P] = 0.0;
      for (int Q = 0; Q < 6; Q++) y[P] += Rm[6 * P + Q] * bb[Q];
    }
    double sc = fabs(Uf[0]);
    for (int p = 0; p < 3; p++)
      ck_assert_msg(fabs(U[p] - (Uf[p] - y[3 + p])) <= 1e-12 * sc, "z = %g: U[%d] = %.15g, rebuilt %.15g",
                    x[2], p, U[p], Uf[p] - y[3 + p]);
    fib_mobility_free(m);
    fib_mobility_free(f);
  }
}
END_TEST

/* ---- whole runs ---- */

/* Half period (flip to flip) of a stiff doublet with rest length l0 in unbounded
 * shear gdot = 1, and its mean bond length (tests/fibtest_pair.h). */
static double doublet_run(double l0, int coupling, double *mean_bond) {
  double tau = fib_test_doublet_tau("lub", l0, fib_lub_set_strain_coupling, coupling, mean_bond);
  ck_assert_msg(isfinite(tau), "l0 = %g: the doublet did not flip 3 times", l0);
  return tau;
}

/* Oracle: a rigid doublet in shear rotates on a Jeffery orbit (Bretherton 1962;
 * Batchelor & Green 1972) with the equivalent aspect ratio r_e^2 = (2 - B)/B, B the
 * exact two-sphere function at its separation: flip-to-flip time (pi/gdot)(r_e +
 * 1/r_e).  A fibflow run (k = 1e4, tilt 0.1) at l0 = 1.01, 1.05, 1.1, 1.5, B at the
 * run's mean bond length: issue 11 asks for 0.5 %, the runs agree to 1e-4 (table in
 * doc/accuracy.md, "Why lub matters for fibers"), held to 1e-3; the old coupling is off by 5-10 %. */
START_TEST(test_doublet_jeffery) {
  const double l0s[] = {1.01, 1.05, 1.1, 1.5};
  for (size_t k = 0; k < 4; k++) {
    double lm, A, B;
    double tau = doublet_run(l0s[k], 1, &lm);
    exact_AB(lm / a, &A, &B);
    double re = sqrt((2.0 - B) / B), jef = M_PI * (re + 1.0 / re);
    fib_ck_rel(tau, jef, 1e-3);
    if (l0s[k] <= 1.05) {
      double lo, tau_old = doublet_run(l0s[k], 0, &lo);
      ck_assert_msg(fabs(tau_old / jef - 1.0) > 5e-3, "old coupling tau = %g, Jeffery %g", tau_old, jef);
    }
  }
}
END_TEST

/* ---- a 20-bead chain against the multipole solution ---- */

/* Oracle: HYDROLIB (K. Hinsen's multipole + lubrication code for spheres in unbounded
 * fluid, github.com/khinsen/HYDROLIB; Hinsen, Comput. Phys. Commun. 88, 327, 1995),
 * run by the author at multipole order L = 4 (its l_max = 3) with
 * lubrication, FT friction of the 20 spheres, issue 11 of this project: a straight
 * 20-bead chain along x with bonds 1.05 d (s = 2.1), no flow, unit forces pulling
 * the end beads apart along the axis, d ln|R|/dt = (U_N,x - U_1,x)/|R| = 0.02118
 * (fibflow units).  Within 3 % (issue 11); rpy gives 0.03216 (+52 %).  The chain's
 * rotation in shear and the seed fiber's tumbling time are not asserted: the rung
 * (like an FTS far field, tests/lubmodel_fts.py) misses HYDROLIB's by more than the
 * 2 % asked (doc/accuracy.md, "lub against a multipole solution"). */
START_TEST(test_hydrolib_chain_stretch) {
  enum { NB = 20 };
  double r[3 * NB], F[3 * NB] = {0}, U[3 * NB];
  for (int k = 0; k < NB; k++) {
    r[3 * k] = 1.05 * (k - 0.5 * (NB - 1));
    r[3 * k + 1] = 0.0;
    r[3 * k + 2] = 10.0;
  }
  F[0] = -1.0;
  F[3 * (NB - 1)] = 1.0;
  fib_flow none = {&fib_flow_none, 0.0, 0.0, 50.0};
  fib_mobility *m = fib_mobility_alloc(&fib_mobility_lub, NB, 0, 50.0, &none);
  ck_assert_ptr_nonnull(m);
  ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
  double rate = (U[3 * (NB - 1)] - U[0]) / (1.05 * (NB - 1));
  fib_ck_rel(rate, 0.02118, 0.03);
  fib_mobility_free(m);
}
END_TEST

static Suite *lub_flow_suite(void) {
  Suite *s = suite_create("lub-flow");
  TCase *tp = tcase_create("pair");
  tcase_add_test(tp, test_pair_AB_exact);
  tcase_add_test(tp, test_pair_AB_far_series);
  tcase_add_test(tp, test_pair_AB_near_contact);
  tcase_add_test(tp, test_pair_AB_wilson);
  tcase_add_test(tp, test_mirror_channel);
  tcase_add_test(tp, test_wall_spin_reconstructed);
  suite_add_tcase(s, tp);
  TCase *tr = tcase_create("runs");
  tcase_set_timeout(tr, 600);
  tcase_add_test(tr, test_doublet_jeffery);
  tcase_add_test(tr, test_hydrolib_chain_stretch);
  suite_add_tcase(s, tr);
  return s;
}

FIB_CHECK_MAIN(lub_flow_suite)
