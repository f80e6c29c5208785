/* check_wall_rungs.c -- the wall rungs rpy-wall1 and rpy-wall2 through the rung
 * interface, against exact and closed-form oracles (doc/model.md 3-5, 9). */
#include <string.h>
#include "fibtest.h"
#include "fibflow.h"
#include "fibtest_eig.h"

static const double a = FIB_BEAD_RADIUS;

static fib_mobility *rung(const char *name, size_t n, long walls, double h, const fib_flow *fl) {
  fib_flow none = {&fib_flow_none, 0, 0, h};
  fib_mobility *m = fib_mobility_alloc(fib_mobility_lookup(name), n, walls, h, fl ? fl : &none);
  ck_assert_ptr_nonnull(m);
  return m;
}

/* Self mobility of one bead at height z: M[9] / mu0. */
static void self_block(fib_mobility *m, double z, double M[9]) {
  double r[3] = {0.3, -0.2, z};
  ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
  for (int p = 0; p < 9; p++) M[p] *= 3.0; /* / mu0 */
}

/* Oracle: doc/model.md 5 table (Brenner 1961 perpendicular; O'Neill / Dean-O'Neill
 * parallel, torque-free) and the RPY-Blake values of the same table.  The rung
 * must reproduce its own model's column to the printed 6 digits, and where it
 * is valid (centre >= 2a) be within the table's error of the exact values:
 * 1.3 % parallel, 5.5 % perpendicular (the worst, at 2a). */
START_TEST(test_one_wall_self_mobility) {
  static const double tab[][5] = {
      /* h/a, exact par, RPY-Blake par, exact perp, RPY-Blake perp */
      {1.1, 0.443050, 0.543743, 0.087266, 0.275315}, {1.5, 0.626811, 0.653807, 0.311974, 0.381687},
      {2, 0.723212, 0.732422, 0.470470, 0.496094},   {3, 0.814894, 0.816872, 0.637265, 0.643004},
      {5, 0.888209, 0.888480, 0.778158, 0.778960},   {10, 0.943857, 0.943874, 0.887947, 0.887999},
  };
  fib_mobility *m = rung("rpy-wall1", 1, 1, 50, NULL);
  for (size_t k = 0; k < sizeof tab / sizeof tab[0]; k++) {
    double M[9];
    self_block(m, tab[k][0] * a, M);
    ck_assert_double_eq_tol(M[0], tab[k][2], 5e-7);
    ck_assert_double_eq_tol(M[4], tab[k][2], 5e-7);
    ck_assert_double_eq_tol(M[8], tab[k][4], 5e-7);
    ck_assert_double_eq_tol(M[1], 0.0, 1e-15);
    ck_assert_double_eq_tol(M[2], 0.0, 1e-15);
    if (tab[k][0] >= 2.0) {
      ck_assert_double_le(fabs(M[0] - tab[k][1]) / tab[k][1], 0.013);
      ck_assert_double_le(fabs(M[8] - tab[k][3]) / tab[k][3], 0.055);
    }
  }
  fib_mobility_free(m);
}
END_TEST

/* Oracle (doc/model.md 9): as the wall recedes the self correction times z/a
 * tends to -(9/16) mu0 (parallel) and -(9/8) mu0 (perpendicular), the leading
 * Lorentz/Faxen reflection; the pair correction (beads 3a apart horizontally)
 * decays like a/z too: z/a times it tends to a constant. */
START_TEST(test_receding_wall) {
  fib_mobility *w = rung("rpy-wall1", 2, 1, 50, NULL), *f = rung("rpy", 2, 0, 50, NULL);
  double prev_pair = 0.0;
  for (double zs = 1e2; zs <= 1e8; zs *= 10) {
    double z = zs * a, r[6] = {0, 0, z, 3 * a, 0, z}, Mw[36], Mf[36];
    ck_assert_int_eq(fib_mobility_assemble(w, r, Mw), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(f, r, Mf), FIB_SUCCESS);
    double par = (Mw[0] - Mf[0]) * 3.0 * zs, perp = (Mw[14] - Mf[14]) * 3.0 * zs;
    /* next order is (a/z)^2 relative... the correction is 1/(8h^3)-type: O(1/zs^2). */
    ck_assert_double_le(fabs(par + 9.0 / 16.0), 2.0 / zs);
    ck_assert_double_le(fabs(perp + 9.0 / 8.0), 2.0 / zs);
    double pair = (Mw[3] - Mf[3]) * 3.0 * zs; /* xx block of beads 1-2 */
    if (zs > 1e2) ck_assert_double_le(fabs(pair - prev_pair), 10.0 / zs);
    prev_pair = pair;
  }
  /* The limit of the pair term is the self term's: at z >> separation both
   * beads see the same image, -(9/16) mu0 a/z. */
  ck_assert_double_eq_tol(prev_pair, -9.0 / 16.0, 1e-6);
  fib_mobility_free(w);
  fib_mobility_free(f);
}
END_TEST

/* Oracle (doc/model.md 4, doc/hydrodynamics.md 2.6): a free sphere in linear shear
 * gamma z x^ above a wall lags the fluid at its centre by one reflection of its
 * stresslet: U_x / (gamma z) - 1 = -(5/16)(a/z)^3 + (1/4)(a/z)^5 - (5/48)(a/z)^7
 * (leading term: Goldman, Cox & Brenner 1967).  No lift (U_z = 0). */
START_TEST(test_shear_lag) {
  fib_flow sh = {&fib_flow_shear, 0, 0.7, 50};
  fib_mobility *m = rung("rpy-wall1", 1, 1, 50, &sh);
  const double hs[] = {1.0, 1.3, 2.0, 5.0, 20.0};
  for (size_t k = 0; k < sizeof hs / sizeof hs[0]; k++) {
    double z = hs[k] * a, r[3] = {1.0, 2.0, z}, U[3];
    ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
    double s = a / z, lag = -5.0 / 16 * pow(s, 3) + 0.25 * pow(s, 5) - 5.0 / 48 * pow(s, 7);
    ck_assert_double_eq_tol(U[0] / (0.7 * z) - 1.0, lag, 1e-14);
    ck_assert_double_eq_tol(U[1], 0.0, 1e-15);
    ck_assert_double_eq_tol(U[2], 0.0, 1e-15);
  }
  fib_mobility_free(m);
}
END_TEST

/* Oracle: the superposition closed form, 1 + dmu(z) + dmu(H - z) with the
 * single-wall self terms of doc/hydrodynamics.md 2.3 -- the "superposition"
 * columns of the H = 100a table (doc/hydrodynamics.md 3.3), an exact unit test. */
START_TEST(test_slit_superposition_table) {
  static const double tab[][3] = {
      {1.1, 0.5380557, 0.2639404}, {1.2, 0.5727774, 0.2902310}, {2, 0.7266822, 0.4846147},
      {4, 0.8554079, 0.7147222},   {10, 0.9376245, 0.8754994},  {20, 0.9648596, 0.9297509},
      {30, 0.9732193, 0.9464485},  {50, 0.9775020, 0.9550080},
  };
  fib_mobility *m = rung("rpy-wall2", 1, 2, 50, NULL);
  for (size_t k = 0; k < sizeof tab / sizeof tab[0]; k++) {
    double M[9];
    self_block(m, tab[k][0] * a, M);
    ck_assert_double_eq_tol(M[0], tab[k][1], 5e-8);
    ck_assert_double_eq_tol(M[8], tab[k][2], 5e-8);
  }
  fib_mobility_free(m);
}
END_TEST

/* Oracle: Faxen's exact midplane result for a sphere between two walls,
 * 6 pi eta a U/F = 1 - 1.004 (a/l) + 0.418 (a/l)^3 + 0.21 (a/l)^4 - 0.169 (a/l)^5,
 * l = H/2 (doc/model.md 5; doc/hydrodynamics.md 3.2).  Superposition overestimates the
 * leading reflection (2 x 9/16 = 1.125 instead of 1.004): the parallel midplane
 * mobility is low by 1.125 (a/l) - 1.004 (a/l) to first order.  Asserted: the
 * error equals that first-order estimate to within the O((a/l)^3) terms. */
START_TEST(test_slit_midplane_faxen) {
  const double H[] = {6.0, 10.0, 20.0, 50.0, 200.0}; /* channel widths, d */
  for (size_t k = 0; k < sizeof H / sizeof H[0]; k++) {
    fib_mobility *m = rung("rpy-wall2", 1, 2, H[k], NULL);
    double M[9];
    self_block(m, H[k] / 2, M);
    double s = a / (H[k] / 2);
    double faxen = 1 - 1.004 * s + 0.418 * pow(s, 3) + 0.21 * pow(s, 4) - 0.169 * pow(s, 5);
    double err = M[0] - faxen, first = -(1.125 - 1.004) * s;
    ck_assert_msg(fabs(err - first) < 0.6 * pow(s, 3) + 1e-12, "H = %g: superposed %.7f, Faxen %.7f",
                  H[k], M[0], faxen);
    fib_mobility_free(m);
  }
}
END_TEST

/* Smallest eigenvalue of the superposed mobility over one bead anywhere in
 * [a, h - a] and two non-overlapping beads anywhere in it (grid scan). */
static double worst_eig(double h) {
  fib_mobility *m1 = rung("rpy-wall2", 1, 2, h, NULL), *m2 = rung("rpy-wall2", 2, 2, h, NULL);
  double worst = INFINITY;
  const int K = 24;
  for (int i = 0; i <= K; i++) {
    double z = a + (h - 2 * a) * i / K, r[3] = {0, 0, z};
    worst = fmin(worst, fib_test_min_eig(m1, r, 1));
  }
  for (int i = 0; i <= K; i++)
    for (int j = 0; j <= K; j++)
      for (int k = 0; k <= 16; k++) {
        double z1 = a + (h - 2 * a) * i / K, z2 = a + (h - 2 * a) * j / K, s = 0.15 * k;
        if (s * s + (z2 - z1) * (z2 - z1) < 4 * a * a) continue;
        double r[6] = {0, 0, z1, s, 0, z2};
        worst = fmin(worst, fib_test_min_eig(m2, r, 2));
      }
  fib_mobility_free(m1);
  fib_mobility_free(m2);
  return worst;
}

/* The narrow-channel limit of rpy-wall2: scanning one and two beads over the
 * valid range, superposition is positive definite at FIB_RPY_WALL2_H_MIN and
 * above, and not just below (the critical width, found by bisection on the
 * scan, lies in [5.6, 6.0) d: two beads touching opposite walls).  The rung
 * refuses channels below the limit and accepts them at it. */
START_TEST(test_wall2_narrow_channel_limit) {
  double hmin = FIB_RPY_WALL2_H_MIN;
  ck_assert_double_gt(worst_eig(hmin), 0.0);
  ck_assert_double_gt(worst_eig(2 * hmin), 0.0);
  ck_assert_double_lt(worst_eig(hmin - 0.4), 0.0);
  double lo = hmin - 0.4, hi = hmin;
  for (int it = 0; it < 8; it++) {
    double mid = 0.5 * (lo + hi);
    if (worst_eig(mid) > 0.0) hi = mid;
    else lo = mid;
  }
  ck_assert_double_ge(lo, 5.6);
  ck_assert_double_lt(hi, hmin);
  /* The rung's own check, both sides. */
  fib_scene *s = fib_scene_alloc();
  char msg[256];
  snprintf(msg, sizeof msg, "%.17g", hmin);
  ck_assert_int_eq(fib_scene_set(s, "channel.h", msg, NULL, 0), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_accepts(fib_mobility_lookup("rpy-wall2"), s, msg, sizeof msg), FIB_SUCCESS);
  snprintf(msg, sizeof msg, "%.17g", hmin * (1 - 1e-12));
  ck_assert_int_eq(fib_scene_set(s, "channel.h", msg, NULL, 0), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_accepts(fib_mobility_lookup("rpy-wall2"), s, msg, sizeof msg), FIB_EREFUSED);
  ck_assert_ptr_nonnull(strstr(msg, "channel.h"));
  fib_scene_free(s);
}
END_TEST

/* Which scenes each rung accepts (doc/model.md 3). */
START_TEST(test_accepts) {
  fib_scene *s = fib_scene_alloc();
  char msg[256];
  const fib_mobility_type *w1 = fib_mobility_lookup("rpy-wall1"), *w2 = fib_mobility_lookup("rpy-wall2");
  for (long walls = 0; walls <= 2; walls++) {
    snprintf(msg, sizeof msg, "%ld", walls);
    ck_assert_int_eq(fib_scene_set(s, "channel.walls", msg, NULL, 0), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_accepts(w1, s, msg, sizeof msg), walls == 1 ? FIB_SUCCESS : FIB_EREFUSED);
    ck_assert_int_eq(fib_mobility_accepts(w2, s, msg, sizeof msg), walls == 2 ? FIB_SUCCESS : FIB_EREFUSED);
    /* auto resolves to the rung that models these walls */
    ck_assert_str_eq(fib_mobility_auto(s)->name, walls == 0 ? "rpy" : walls == 1 ? "rpy-wall1" : "rpy-wall2");
  }
  fib_scene_free(s);
}
END_TEST

/* Oracle: mirror symmetry of the slit.  Under z -> h - z (P = diag(1,1,-1))
 * rpy-wall2's matrix maps to P M P and its velocities (in Poiseuille, which is
 * itself symmetric) to P U, to 1e-12. */
START_TEST(test_wall2_mirror) {
  const double h = 12.0;
  fib_flow po = {&fib_flow_poiseuille, 1.0, 0, h};
  fib_mobility *m = rung("rpy-wall2", 4, 2, h, &po);
  unsigned long long seed = 11;
  for (int trial = 0; trial < 20; trial++) {
    double r[12], rm[12], F[12], Fm[12], U[12], Um[12], M[144], Mm[144];
    for (int i = 0; i < 4; i++) {
      for (int p = 0; p < 3; p++) r[3 * i + p] = 4.0 * (fib_test_uniform(&seed) - 0.5) + 1.1 * i * (p == 0);
      r[3 * i + 2] = a * 0.7 + (h - 1.4 * a) * fib_test_uniform(&seed); /* some beads damped */
      for (int p = 0; p < 3; p++) F[3 * i + p] = fib_test_uniform(&seed) - 0.5;
      rm[3 * i] = r[3 * i];
      rm[3 * i + 1] = r[3 * i + 1];
      rm[3 * i + 2] = h - r[3 * i + 2];
      Fm[3 * i] = F[3 * i];
      Fm[3 * i + 1] = F[3 * i + 1];
      Fm[3 * i + 2] = -F[3 * i + 2];
    }
    ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_velocity(m, rm, Fm, Um), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, rm, Mm), FIB_SUCCESS);
    for (int i = 0; i < 12; i++) {
      double sgn = (i % 3 == 2) ? -1.0 : 1.0;
      ck_assert_double_eq_tol(Um[i], sgn * U[i], 1e-12);
      for (int j = 0; j < 12; j++) {
        double sg = ((i % 3 == 2) != (j % 3 == 2)) ? -1.0 : 1.0;
        ck_assert_double_eq_tol(Mm[12 * i + j], sg * M[12 * i + j], 1e-12);
      }
    }
  }
  fib_mobility_free(m);
}
END_TEST

/* Near the wall: symmetric positive definite for centres at least a from the
 * walls, and, with the overlap damping, also for centres between the wall and
 * a; a bead's mobility vanishes as its centre reaches the wall; the stresslet
 * wall terms stay finite there (no NaN before wall-contact).  Three beads, two
 * at one wall and one at the other, in the seed's channel (for rpy-wall2 see
 * test_wall2_many_beads for why the channel width matters). */
START_TEST(test_near_wall_spd_and_damping) {
  const char *name = _i ? "rpy-wall2" : "rpy-wall1";
  const double h = 50.0;
  fib_flow po = {_i ? &fib_flow_poiseuille : &fib_flow_shear, 1.0, 1.0, h};
  fib_mobility *m = rung(name, 3, _i ? 2 : 1, h, &po);
  unsigned long long seed = 5;
  for (int trial = 0; trial < 400; trial++) {
    double r[9];
    int damped = trial % 2;
    for (int i = 0; i < 3; i++) {
      r[3 * i] = 1.2 * i + 0.3 * fib_test_uniform(&seed);
      r[3 * i + 1] = 0.3 * fib_test_uniform(&seed);
      double z = damped ? 0.05 * a + 1.95 * a * fib_test_uniform(&seed) : a + 1.5 * a * fib_test_uniform(&seed);
      r[3 * i + 2] = (_i && i == 1) ? h - z : z;
    }
    ck_assert_msg(fib_test_min_eig(m, r, 3) > 0.0, "%s: not positive definite (trial %d)", name, trial);
  }
  /* Damping: the self mobility vanishes linearly as the centre reaches z = 0,
   * and the ambient terms stay finite down to it. */
  fib_mobility *m1 = rung(name, 1, _i ? 2 : 1, h, &po);
  double Mprev = 1.0;
  for (double z = a; z > 1e-6; z *= 0.5) {
    double M[9], r[3] = {0, 0, z}, U[3];
    self_block(m1, z, M);
    ck_assert_double_lt(M[8], Mprev);
    Mprev = M[8];
    ck_assert_int_eq(fib_mobility_ambient(m1, r, U), FIB_SUCCESS);
    for (int p = 0; p < 3; p++) ck_assert(isfinite(U[p]));
  }
  ck_assert_double_lt(Mprev, 1e-5);
  fib_mobility_free(m1);
  fib_mobility_free(m);
}
END_TEST

/* Superposition's definiteness also depends on how many beads sit at both
 * walls: k beads in a row along each wall (spacing 1.05, one row above the
 * other) lose it below h ~ 5.5 k d, because the pair couplings across the slit
 * miss the screening of the far wall and add up coherently.  Measured and
 * documented in doc/accuracy.md ("Narrow channels"); pinned here for the seed's channel h = 50: 8 beads
 * per wall keep it, 10 do not.  (One fiber of N = 20 cannot reach both walls of
 * this channel; several fibers can.) */
static double rows_eig(double h, int k) {
  int n = 2 * k;
  fib_mobility *m = rung("rpy-wall2", (size_t)n, 2, h, NULL);
  double *r = malloc(3 * (size_t)n * sizeof *r);
  ck_assert_ptr_nonnull(r);
  for (int i = 0; i < k; i++) {
    r[3 * i] = r[3 * (k + i)] = 1.05 * i;
    r[3 * i + 1] = r[3 * (k + i) + 1] = 0.0;
    r[3 * i + 2] = a;
    r[3 * (k + i) + 2] = h - a;
  }
  double e = fib_test_min_eig(m, r, (size_t)n);
  free(r);
  fib_mobility_free(m);
  return e;
}

START_TEST(test_wall2_many_beads) {
  ck_assert_double_gt(rows_eig(50.0, 8), 0.0);
  ck_assert_double_lt(rows_eig(50.0, 10), 0.0);
  ck_assert_double_gt(rows_eig(5.8, 1), 0.0);
  ck_assert_double_lt(rows_eig(5.6, 1), 0.0);
}
END_TEST

static Suite *wall_rungs_suite(void) {
  Suite *s = suite_create("wall_rungs");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 120);
  tcase_add_test(tc, test_one_wall_self_mobility);
  tcase_add_test(tc, test_receding_wall);
  tcase_add_test(tc, test_shear_lag);
  tcase_add_test(tc, test_slit_superposition_table);
  tcase_add_test(tc, test_slit_midplane_faxen);
  tcase_add_test(tc, test_wall2_narrow_channel_limit);
  tcase_add_test(tc, test_accepts);
  tcase_add_test(tc, test_wall2_mirror);
  tcase_add_loop_test(tc, test_near_wall_spd_and_damping, 0, 2);
  tcase_add_test(tc, test_wall2_many_beads);
  suite_add_tcase(s, tc);
  return s;
}

FIB_CHECK_MAIN(wall_rungs_suite)
