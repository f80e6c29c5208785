/* check_diag.c -- per-fiber diagnostics (fib_diag.h, doc/model.md section 6).
 *
 * Oracles: hand-made bead configurations whose observables are known by
 * construction (bond vectors chosen with exact lengths, e.g. (0.6, 0, 0.8)),
 * the closed-form flows of doc/model.md section 2 for the lag, and exact line
 * data for the slope.  Scenes are built by hand (fib_scene is plain data), so
 * the test does not depend on the scene module.
 */
#include <string.h>
#include "fibtest.h"
#include "fib_diag.h"
#include "fib_flow.h"
#include "fib_scene.h"

#define MAXF 4

typedef struct {
  fib_scene s;
  fib_fiber_spec spec[MAXF];
} scene_buf;

/* A scene with nf fibers of N[f] beads, channel h and the given walls. */
static void make_scene(scene_buf *b, size_t nf, const long *N, double h, long walls) {
  memset(b, 0, sizeof *b);
  for (size_t f = 0; f < nf; f++) {
    b->spec[f].N = N[f];
    b->spec[f].k = 10.0;
    b->spec[f].l0 = 1.05;
    b->spec[f].A_bend = 0.5;
  }
  b->s.n_fibers = nf;
  b->s.fiber = b->spec;
  b->s.h = h;
  b->s.walls = walls;
}

static double obs_of(const double *obs, size_t nf, int o, size_t f) {
  return obs[(size_t)o * nf + f];
}

/* Odd N = 5: beads built from bonds of exact lengths 1, 1, 1.3, 0.5, so
 * length = 3.8 + 1; middle bead is bead 3 (1-based). */
START_TEST(test_odd_fiber) {
  const double r[15] = {1.0, 0.0, 2.0,  1.6, 0.0, 2.8,  1.6, 1.0, 2.8,
                        2.8, 1.0, 3.3,  3.1, 1.4, 3.3};
  long N[1] = {5};
  scene_buf b;
  make_scene(&b, 1, N, 50.0, 2);
  fib_flow none = {&fib_flow_none, 1.0, 0.0, 50.0};
  double path[1] = {0.0}, xM0[1] = {0.0}, obs[FIB_OBS_COUNT];
  fib_diag_eval(&b.s, &none, 3.0, r, path, xM0, obs);
  fib_ck_rel(obs[FIB_OBS_Z_MID], 2.8, 1e-15);
  fib_ck_rel(obs[FIB_OBS_X_MID], 1.6, 1e-15);
  fib_ck_rel(obs[FIB_OBS_X_M], (1.0 + 1.6 + 1.6 + 2.8 + 3.1) / 5, 1e-15);
  fib_ck_rel(obs[FIB_OBS_Z_M], (2.0 + 2.8 + 2.8 + 3.3 + 3.3) / 5, 1e-15);
  fib_ck_rel(obs[FIB_OBS_DX], 2.1, 1e-15);
  fib_ck_rel(obs[FIB_OBS_DZ], 1.3, 1e-15);
  fib_ck_rel(obs[FIB_OBS_LENGTH], 4.8, 1e-15);
  fib_ck_rel(obs[FIB_OBS_LAG], obs[FIB_OBS_X_M], 1e-15); /* no flow: lag = x_M */
  fib_ck_rel(obs[FIB_OBS_LAG_PATH], obs[FIB_OBS_X_M], 1e-15);
  /* smallest surface gap: the 0.5 bond, centres 0.5 apart -> -0.5 (overlap) */
  fib_ck_rel(obs[FIB_OBS_MIN_GAP], -0.5, 1e-14);
  fib_ck_rel(obs[FIB_OBS_MIN_WALL], 2.0, 1e-15);
  fib_ck_rel(fib_diag_dx(&b.s, 0, r), 2.1, 1e-15);
}
END_TEST

/* Even N = 4: middle = mean of beads 2 and 3 (1-based); x steps of 1.25 with
 * z rising, so the shortest centre distance (the last, flat bond) is 1.25 and
 * min_gap = 0.25. */
START_TEST(test_even_fiber) {
  const double r[12] = {0.0, 0.0, 10.0, 1.25, 0.0, 10.5, 2.5, 0.0, 12.0, 3.75, 0.0, 12.0};
  long N[1] = {4};
  scene_buf b;
  make_scene(&b, 1, N, 50.0, 2);
  const double l12 = sqrt(1.25 * 1.25 + 0.25), l23 = sqrt(1.25 * 1.25 + 1.5 * 1.5), l34 = 1.25;
  fib_flow none = {&fib_flow_none, 1.0, 0.0, 50.0};
  double path[1] = {0.0}, xM0[1] = {0.0}, obs[FIB_OBS_COUNT];
  fib_diag_eval(&b.s, &none, 0.0, r, path, xM0, obs);
  fib_ck_rel(obs[FIB_OBS_X_MID], 0.5 * (1.25 + 2.5), 1e-15);
  fib_ck_rel(obs[FIB_OBS_Z_MID], 0.5 * (10.5 + 12.0), 1e-15);
  fib_ck_rel(obs[FIB_OBS_X_M], 7.5 / 4, 1e-15);
  fib_ck_rel(obs[FIB_OBS_Z_M], 44.5 / 4, 1e-15);
  fib_ck_rel(obs[FIB_OBS_DX], 3.75, 1e-15);
  fib_ck_rel(obs[FIB_OBS_DZ], 2.0, 1e-15);
  fib_ck_rel(obs[FIB_OBS_LENGTH], l12 + l23 + l34 + 1.0, 1e-15);
  fib_ck_rel(obs[FIB_OBS_MIN_GAP], 0.25, 1e-14);
  fib_ck_rel(obs[FIB_OBS_MIN_WALL], 10.0, 1e-15);

  /* N = 2: beads 1 and 2 are the middle pair */
  long N2[1] = {2};
  make_scene(&b, 1, N2, 50.0, 2);
  fib_diag_eval(&b.s, &none, 0.0, r, path, xM0, obs);
  fib_ck_rel(obs[FIB_OBS_X_MID], 0.625, 1e-15);
  fib_ck_rel(obs[FIB_OBS_Z_MID], 10.25, 1e-15);
  fib_ck_rel(obs[FIB_OBS_LENGTH], l12 + 1.0, 1e-15);
}
END_TEST

/* lag = x_M - v0_x(z_M) t with the closed-form flows, and
 * lag_path = x_M - x_M(0) - path. */
START_TEST(test_lag) {
  const double r[9] = {-1.0, 0.5, 7.0, 0.0, 0.5, 8.0, 1.5, 0.5, 12.0};
  long N[1] = {3};
  scene_buf b;
  make_scene(&b, 1, N, 40.0, 2);
  const double xM = 0.5 / 3, zM = 9.0, t = 123.0;
  double path[1] = {17.25}, xM0[1] = {-2.5}, obs[FIB_OBS_COUNT];
  fib_flow po = {&fib_flow_poiseuille, 1.7, 0.0, 40.0};
  fib_diag_eval(&b.s, &po, t, r, path, xM0, obs);
  fib_ck_rel(obs[FIB_OBS_LAG], xM - 4.0 * 1.7 * zM * (40.0 - zM) / 1600.0 * t, 1e-13);
  fib_ck_rel(obs[FIB_OBS_LAG_PATH], xM + 2.5 - 17.25, 1e-14);
  fib_flow sh = {&fib_flow_shear, 1.0, 0.3, 40.0};
  fib_diag_eval(&b.s, &sh, t, r, path, xM0, obs);
  fib_ck_rel(obs[FIB_OBS_LAG], xM - 0.3 * zM * t, 1e-13);
  /* at t = 0 the lag is x_M whatever the flow */
  fib_diag_eval(&b.s, &po, 0.0, r, path, xM0, obs);
  fib_ck_rel(obs[FIB_OBS_LAG], xM, 1e-15);
}
END_TEST

/* Three fibers, obs[o * 3 + f]: fibers 0 and 1 have a close inter-fiber pair
 * (centres 1.3 apart, gap 0.3) closer than their own bonds (2.0 and 2.5, gaps
 * 1.0 and 1.5); fiber 2 is far away and sees only its own bonds (1.2). */
START_TEST(test_two_fibers_gap_layout) {
  long N[3] = {3, 2, 2};
  scene_buf b;
  make_scene(&b, 3, N, 100.0, 2);
  const double r[21] = {
      0.0,  0.0, 20.0, 2.0,  0.0, 20.0, 4.0, 0.0, 20.0, /* fiber 0 */
      4.0,  0.0, 21.3, 6.5,  0.0, 21.3,                 /* fiber 1 */
      50.0, 5.0, 90.0, 51.2, 5.0, 90.0};                /* fiber 2 */
  fib_flow none = {&fib_flow_none, 1.0, 0.0, 100.0};
  double path[3] = {0, 0, 0}, xM0[3] = {0, 1, 2}, obs[FIB_OBS_COUNT * 3];
  for (size_t i = 0; i < sizeof obs / sizeof *obs; i++) obs[i] = -999.0;
  fib_diag_eval(&b.s, &none, 0.0, r, path, xM0, obs);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_MIN_GAP, 0), 0.3, 1e-13);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_MIN_GAP, 1), 0.3, 1e-13);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_MIN_GAP, 2), 0.2, 1e-13);
  /* layout: each observable's row holds the fibers in order */
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_X_M, 0), 2.0, 1e-15);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_X_M, 1), 5.25, 1e-15);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_X_M, 2), 50.6, 1e-15);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_Z_MID, 1), 21.3, 1e-15);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_DX, 2), 1.2, 1e-13);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_LAG_PATH, 2), 48.6, 1e-14);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_LENGTH, 0), 5.0, 1e-15);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_LENGTH, 1), 3.5, 1e-15);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_MIN_WALL, 0), 20.0, 1e-15);
  fib_ck_rel(obs_of(obs, 3, FIB_OBS_MIN_WALL, 2), 10.0, 1e-13);
  for (size_t i = 0; i < sizeof obs / sizeof *obs; i++) ck_assert(obs[i] != -999.0);
  fib_ck_rel(fib_diag_dx(&b.s, 0, r), 4.0, 1e-15);
  fib_ck_rel(fib_diag_dx(&b.s, 1, r), 2.5, 1e-15);
  fib_ck_rel(fib_diag_dx(&b.s, 2, r), 1.2, 1e-13);
}
END_TEST

/* A lone bead has no neighbour: min_gap = +inf.  (Not a valid scene, N >= 2,
 * but the header promises it.) */
START_TEST(test_single_bead) {
  long N[1] = {1};
  scene_buf b;
  make_scene(&b, 1, N, 50.0, 0);
  const double r[3] = {1.0, 2.0, 3.0};
  double path[1] = {0}, xM0[1] = {0}, obs[FIB_OBS_COUNT];
  fib_diag_eval(&b.s, NULL, 0.0, r, path, xM0, obs);
  ck_assert(isinf(obs[FIB_OBS_MIN_GAP]) && obs[FIB_OBS_MIN_GAP] > 0);
  ck_assert(isinf(obs[FIB_OBS_MIN_WALL]) && obs[FIB_OBS_MIN_WALL] > 0);
  ck_assert(obs[FIB_OBS_Z_MID] == 3.0 && obs[FIB_OBS_X_M] == 1.0);
  ck_assert(obs[FIB_OBS_LENGTH] == 1.0);
}
END_TEST

/* min_wall: walls = 0 -> +inf; 1 -> lowest z; 2 -> min(z, h - z), here set by
 * the bead near the top wall. */
START_TEST(test_min_wall) {
  long N[1] = {3};
  scene_buf b;
  const double r[9] = {0.0, 0.0, 5.0, 1.0, 0.0, 20.0, 2.0, 0.0, 47.0};
  double path[1] = {0}, xM0[1] = {0}, obs[FIB_OBS_COUNT];
  fib_flow none = {&fib_flow_none, 1.0, 0.0, 50.0};
  make_scene(&b, 1, N, 50.0, 0);
  fib_diag_eval(&b.s, &none, 0.0, r, path, xM0, obs);
  ck_assert(isinf(obs[FIB_OBS_MIN_WALL]) && obs[FIB_OBS_MIN_WALL] > 0);
  make_scene(&b, 1, N, 50.0, 1);
  fib_diag_eval(&b.s, &none, 0.0, r, path, xM0, obs);
  fib_ck_rel(obs[FIB_OBS_MIN_WALL], 5.0, 1e-15);
  make_scene(&b, 1, N, 50.0, 2);
  fib_diag_eval(&b.s, &none, 0.0, r, path, xM0, obs);
  fib_ck_rel(obs[FIB_OBS_MIN_WALL], 3.0, 1e-15);
}
END_TEST

/* Least-squares slope: exact lines (also far from the origin, where one-pass
 * sums would cancel), a hand-computed non-collinear case, and the NaN cases. */
START_TEST(test_slope) {
  double x[20], y[20];
  for (int i = 0; i < 20; i++) {
    x[i] = 1e4 + 0.5 * i;
    y[i] = 3.0 * x[i] - 2.0;
  }
  fib_ck_rel(fib_diag_slope(x, y, 20), 3.0, 1e-10);
  fib_ck_rel(fib_diag_slope(x, y, 2), 3.0, 1e-10);
  for (int i = 0; i < 5; i++) {
    x[i] = -1.0 + i;
    y[i] = -0.25 * x[i] + 7.0;
  }
  fib_ck_rel(fib_diag_slope(x, y, 5), -0.25, 1e-15);
  /* (0,0), (1,0), (2,3): sxy = 3, sxx = 2 */
  const double xa[3] = {0, 1, 2}, ya[3] = {0, 0, 3};
  fib_ck_rel(fib_diag_slope(xa, ya, 3), 1.5, 1e-15);
  ck_assert(isnan(fib_diag_slope(xa, ya, 1)));
  ck_assert(isnan(fib_diag_slope(xa, ya, 0)));
  const double xe[3] = {0.1, 0.1, 0.1}; /* mean does not round back to 0.1 */
  ck_assert(isnan(fib_diag_slope(xe, ya, 3)));
  ck_assert(isnan(fib_diag_slope(xe, ya, 2)));
}
END_TEST

/* Names are the HDF5 observable names of doc/model.md section 7, in order. */
START_TEST(test_names) {
  static const char *const names[] = {"z_mid", "x_mid", "x_M",     "z_M",    "dx",      "dz",
                                      "lag",   "lag_path", "length", "min_gap", "min_wall"};
  ck_assert_int_eq(FIB_OBS_COUNT, 11);
  for (int o = 0; o < FIB_OBS_COUNT; o++) {
    ck_assert_str_eq(fib_obs_name(o), names[o]);
    ck_assert(fib_obs_meaning(o) && fib_obs_meaning(o)[0]);
  }
  ck_assert_ptr_null(fib_obs_name(-1));
  ck_assert_ptr_null(fib_obs_name(FIB_OBS_COUNT));
  ck_assert_ptr_null(fib_obs_meaning(FIB_OBS_COUNT));
}
END_TEST

/* Oracle: doc/model.md section 6 -- dz_per_tau is the mean of dz_mid over tumbles k >= 2, so it
 * exists from 4 flips on; below that the note names the 4 flips and the key that gets
 * them, from 4 on it is empty. */
START_TEST(test_dz_per_tau_note) {
  for (size_t n = 0; n < 8; n++) {
    const char *why = fib_diag_dz_per_tau_note(n);
    ck_assert_ptr_nonnull(why);
    if (n >= FIB_DZ_PER_TAU_MIN_FLIPS)
      ck_assert_str_eq(why, "");
    else
      ck_assert(strstr(why, "4 flips") && strstr(why, "run.max_flips") && !strchr(why, '\n'));
  }
  ck_assert_int_eq(FIB_DZ_PER_TAU_MIN_FLIPS, 4);
}
END_TEST

static Suite *diag_suite(void) {
  Suite *s = suite_create("diag");
  TCase *tc = tcase_create("observables");
  tcase_add_test(tc, test_odd_fiber);
  tcase_add_test(tc, test_even_fiber);
  tcase_add_test(tc, test_lag);
  tcase_add_test(tc, test_two_fibers_gap_layout);
  tcase_add_test(tc, test_single_bead);
  tcase_add_test(tc, test_min_wall);
  suite_add_tcase(s, tc);
  TCase *tm = tcase_create("misc");
  tcase_add_test(tm, test_slope);
  tcase_add_test(tm, test_names);
  tcase_add_test(tm, test_dz_per_tau_note);
  suite_add_tcase(s, tm);
  return s;
}

FIB_CHECK_MAIN(diag_suite)
