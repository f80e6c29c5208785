/* check_physics.c -- whole runs against physical oracles (tag "long": skipped
 * under the sanitizers, never in the plain run). */
#include <string.h>
#include <gsl/gsl_math.h>
#include "fibflow.h"
#include "fibtest_scene.h"

/* What the tests watch along a run. */
typedef struct watch {
  size_t frames;
  double max_dev_z;      /* max |z_i - z0| over beads and frames */
  double max_abs_dz;     /* max |dz| of fiber 1 */
  double z0, t_last, xM_last, dz_last, zM_first, zM_max_dev;
} watch;

static int watch_frame(void *ctx, const fib_frame *fr) {
  watch *w = ctx;
  size_t nf = fr->n_fibers;
  for (size_t b = 0; b < fr->n_beads; b++) {
    double d = fabs(fr->r[3 * b + 2] - w->z0);
    if (d > w->max_dev_z) w->max_dev_z = d;
  }
  double dz = fr->obs[FIB_OBS_DZ * nf];
  if (fabs(dz) > w->max_abs_dz) w->max_abs_dz = fabs(dz);
  double zM = fr->obs[FIB_OBS_Z_M * nf];
  if (w->frames == 0) w->zM_first = zM;
  if (fabs(zM - w->zM_first) > w->zM_max_dev) w->zM_max_dev = fabs(zM - w->zM_first);
  w->t_last = fr->t;
  w->xM_last = fr->obs[FIB_OBS_X_M * nf];
  w->dz_last = dz;
  w->frames++;
  return 0;
}

static fib_run *run_scene(const fib_scene *s, watch *w) {
  int st = 0;
  char msg[256];
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s", msg);
  fib_run_hooks h = {watch_frame, NULL, w, NULL};
  ck_assert_msg(fib_run_execute(run, &h, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  return run;
}

/* Oracle: on the centreline of plane Poiseuille flow the strain vanishes and a
 * straight fiber along x feels no force, so every bead moves with
 * v0(h/2) + Faxen = v_m (1 - (4/3) a^2/h^2) (doc/model.md 2, 9): the fiber only
 * translates, at exactly that speed, for every rung that models this channel
 * (the two walls' images cancel on the midplane by mirror symmetry). */
START_TEST(test_centreline_translates) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  const char *rung = T->name;
  if ((T->caps & FIB_MOB_WALL1) && !(T->caps & FIB_MOB_WALL2)) return; /* one-wall rung: not a channel */
  {
    fib_scene *d = fib_scene_alloc(); /* the defaults: the two-wall channel */
    char why[256];
    ck_assert_ptr_nonnull(d);
    int refused = fib_mobility_accepts(T, d, why, sizeof why) != FIB_SUCCESS;
    fib_scene_free(d);
    if (refused) return; /* an unbounded-only rung (multipole) */
  }
  char rk[64];
  snprintf(rk, sizeof rk, "model.rung=%s", rung);
  const char *kv[] = {"fiber.z0=25", "run.t_end=400", "run.dt_out=20", rk, NULL};
  fib_scene *s = fib_test_scene(kv);
  watch w = {0};
  w.z0 = 25.0;
  fib_run *run = run_scene(s, &w);
  const fib_run_summary *sum = fib_run_get_summary(run);
  ck_assert_str_eq(fib_end_word(sum->end), "t-end");
  ck_assert_uint_eq(sum->fiber[0].n_flips, 0);
  ck_assert_double_lt(w.max_dev_z, 1e-10);
  double a = FIB_BEAD_RADIUS, h = 50.0, speed = 1.0 - (4.0 / 3.0) * a * a / (h * h);
  fib_ck_rel(w.xM_last, speed * 400.0, 1e-9);
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* Oracle (doc/model.md 3): force-only models keep the straight aligned fiber at
 * a fixed point (free: dz stays exactly 0), while the bead-stresslet coupling
 * of rpy rotates it out of alignment by itself, in Jeffery's sense for the
 * local shear (positive shear below the centreline: the leading end goes
 * down, dz < 0). */
START_TEST(test_rpy_starts_to_rotate) {
  const char *kv_rpy[] = {"fiber.z0=15", "run.t_end=300", "run.dt_out=10", "model.rung=rpy", NULL};
  const char *kv_free[] = {"fiber.z0=15", "run.t_end=300", "run.dt_out=10", "model.rung=free", NULL};
  fib_scene *s1 = fib_test_scene(kv_rpy), *s2 = fib_test_scene(kv_free);
  watch w1 = {0}, w2 = {0};
  w1.z0 = w2.z0 = 15.0;
  fib_run *r1 = run_scene(s1, &w1), *r2 = run_scene(s2, &w2);
  ck_assert_double_lt(w1.dz_last, -0.1);
  ck_assert_double_eq(w2.max_abs_dz, 0.0);
  fib_run_free(r1);
  fib_run_free(r2);
  fib_scene_free(s1);
  fib_scene_free(s2);
}
END_TEST

/* Oracle (doc/model.md 9): a stiff, fore-aft symmetric fiber in unbounded
 * simple shear tumbles periodically (reversibility of Stokes flow under
 * x -> -x), so successive tumbling times agree and it does not migrate in z. */
START_TEST(test_stiff_fiber_tumbles_periodically) {
  const char *kv[] = {"channel.walls=0", "flow.type=shear", "flow.shear_rate=1", "flow.vm=0",
                      "fiber.N=5", "fiber.z0=0", "fiber.A=200", "fiber.k=2000",
                      "run.t_end=400", "run.dt_out=1", "run.rtol=1e-9", "run.atol=1e-11",
                      "run.max_flips=6", "model.rung=rpy", NULL};
  fib_scene *s = fib_test_scene(kv);
  watch w = {0};
  fib_run *run = run_scene(s, &w);
  const fib_run_summary *sum = fib_run_get_summary(run);
  ck_assert_str_eq(fib_end_word(sum->end), "max-flips");
  const fib_fiber_result *fr = &sum->fiber[0];
  ck_assert_uint_eq(fr->n_flips, 6);
  for (size_t k = 1; k + 1 < fr->n_flips; k++)
    ck_assert_msg(fabs(fr->tau[k] - fr->tau[0]) < 1e-4 * fr->tau[0], "tau_%zu = %.10g, tau_1 = %.10g",
                  k + 1, fr->tau[k], fr->tau[0]);
  for (size_t k = 0; k + 1 < fr->n_flips; k++) ck_assert_double_lt(fabs(fr->dz_mid[k]), 1e-6);
  ck_assert_double_lt(w.zM_max_dev, 1e-6);
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* Time series of fiber 1 along a run. */
typedef struct series {
  size_t n, cap;
  double *t, *zmid, *dx, *dz, max_abs_y;
} series;

static int series_frame(void *ctx, const fib_frame *fr) {
  series *S = ctx;
  if (S->n == S->cap) {
    S->cap = S->cap ? 2 * S->cap : 256;
    S->t = realloc(S->t, S->cap * sizeof *S->t);
    S->zmid = realloc(S->zmid, S->cap * sizeof *S->zmid);
    S->dx = realloc(S->dx, S->cap * sizeof *S->dx);
    S->dz = realloc(S->dz, S->cap * sizeof *S->dz);
    ck_assert(S->t && S->zmid && S->dx && S->dz);
  }
  size_t nf = fr->n_fibers;
  S->t[S->n] = fr->t;
  S->zmid[S->n] = fr->obs[FIB_OBS_Z_MID * nf];
  S->dx[S->n] = fr->obs[FIB_OBS_DX * nf];
  S->dz[S->n] = fr->obs[FIB_OBS_DZ * nf];
  for (size_t b = 0; b < fr->n_beads; b++) S->max_abs_y = fmax(S->max_abs_y, fabs(fr->r[3 * b + 1]));
  S->n++;
  return 0;
}

static void series_free(series *S) {
  free(S->t);
  free(S->zmid);
  free(S->dx);
  free(S->dz);
}

static fib_run *run_series(const char *const *kv, series *S) {
  fib_scene *s = fib_test_scene(kv);
  int st = 0;
  char msg[256];
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s", msg);
  fib_run_hooks h = {series_frame, NULL, S, NULL};
  ck_assert_msg(fib_run_execute(run, &h, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  fib_scene_free(s);
  return run;
}

/* Oracles (doc/model.md 9) on the seed's fiber between the walls (rpy-wall2,
 * the default scene's rung), rtol 1e-11 over 3 flips (the model is mirror
 * symmetric to 1e-12, check_wall_rungs; the runs differ by 6e-7 in z_mid at
 * rtol 1e-11 and 7.5e-7 at 1e-10, rounding amplified while the fiber buckles):
 *  - Poiseuille flow and the slit are symmetric under z -> h - z, so runs
 *    from z0 and h - z0 are mirror images: z_mid(t; h - z0) = h - z_mid(t; z0)
 *    (to 1e-6), dx equal, dz opposite, flips at the same times;
 *  - the planar (x, z) integration of this planar scene equals the full 3D
 *    one (z_mid, dx, dz, flip times to 1e-7 relative), and in 3D the fiber
 *    started in y = 0 stays there (y -> -y symmetry). */
START_TEST(test_wall2_mirror_planar_runs) {
  const char *base[] = {"run.max_flips=3", "run.rtol=1e-11", "run.atol=1e-13", "model.rung=rpy-wall2",
                        "fiber.z0=15", NULL, NULL};
  series lo = {0}, hi = {0}, d3 = {0};
  fib_run *r1 = run_series(base, &lo);
  base[4] = "fiber.z0=35";
  fib_run *r2 = run_series(base, &hi);
  base[4] = "fiber.z0=15";
  base[5] = "model.planar=off";
  fib_run *r3 = run_series(base, &d3);
  ck_assert_int_eq(fib_run_planar(r1), 1);
  ck_assert_int_eq(fib_run_planar(r3), 0);
  const fib_run_summary *s1 = fib_run_get_summary(r1), *s2 = fib_run_get_summary(r2),
                        *s3 = fib_run_get_summary(r3);
  ck_assert_str_eq(fib_end_word(s1->end), "max-flips");
  ck_assert_uint_eq(s1->fiber[0].n_flips, 3);
  ck_assert_uint_eq(s2->fiber[0].n_flips, 3);
  ck_assert_uint_eq(s3->fiber[0].n_flips, 3);
  for (size_t k = 0; k < 3; k++) {
    double f1 = s1->fiber[0].flips[k];
    ck_assert_double_lt(fabs(s2->fiber[0].flips[k] - f1), 1e-6 * f1);
    ck_assert_double_lt(fabs(s3->fiber[0].flips[k] - f1), 1e-7 * f1);
  }
  size_t n = lo.n < hi.n ? lo.n : hi.n;
  ck_assert_uint_gt(n, 500);
  for (size_t i = 0; i < n && lo.t[i] == hi.t[i]; i++) {
    ck_assert_double_lt(fabs(hi.zmid[i] - (50.0 - lo.zmid[i])), 1e-6);
    /* dx, dz: 1e-6 of the fiber length.  Measured 1e-5 d at the third flip
     * at rtol 1e-10 and 1e-11 alike: not integration error but rounding
     * (z and h - z are not both exact) amplified by the buckling of the
     * flexible fiber while it flips. */
    ck_assert_double_lt(fabs(hi.dx[i] - lo.dx[i]), 1e-6 * 20.0);
    ck_assert_double_lt(fabs(hi.dz[i] + lo.dz[i]), 1e-6 * 20.0);
  }
  n = lo.n < d3.n ? lo.n : d3.n;
  for (size_t i = 0; i < n && lo.t[i] == d3.t[i]; i++) {
    ck_assert_double_le(fabs(d3.zmid[i] - lo.zmid[i]), 1e-7 * fabs(lo.zmid[i]));
    ck_assert_double_le(fabs(d3.dx[i] - lo.dx[i]), 1e-7 * 20.0); /* relative to the fiber length */
    ck_assert_double_le(fabs(d3.dz[i] - lo.dz[i]), 1e-7 * 20.0);
  }
  ck_assert_double_eq(d3.max_abs_y, 0.0);
  fib_run_free(r1);
  fib_run_free(r2);
  fib_run_free(r3);
  series_free(&lo);
  series_free(&hi);
  series_free(&d3);
}
END_TEST

/* Oracle (doc/model.md 9): a rigid fore-aft symmetric fiber tumbles periodically
 * without net migration (reversibility of Stokes flow), so for a nearly rigid
 * fiber between the walls the tumbling times agree and the net migration per
 * tumbling time, a flexibility effect, falls like 1/A as A and k grow
 * together (A = k = 1e2, 1e3, 1e4: successive ratios within 10 % of 10). */
START_TEST(test_wall2_rigid_limit) {
  double dz[3];
  const char *As[] = {"100", "1000", "10000"};
  for (int c = 0; c < 3; c++) {
    char ka[64], kk[64];
    snprintf(ka, sizeof ka, "fiber.A=%s", As[c]);
    snprintf(kk, sizeof kk, "fiber.k=%s", As[c]);
    const char *kv[] = {ka, kk, "run.max_flips=4", "run.rtol=1e-10", "run.atol=1e-12",
                        "model.rung=rpy-wall2", NULL};
    series S = {0};
    fib_run *run = run_series(kv, &S);
    const fib_fiber_result *fr = &fib_run_get_summary(run)->fiber[0];
    ck_assert_uint_eq(fr->n_flips, 4);
    dz[c] = fr->dz_per_tau;
    ck_assert(isfinite(dz[c]));
    if (c == 2)
      for (size_t k = 1; k < 3; k++) ck_assert_double_lt(fabs(fr->tau[k] - fr->tau[0]), 1e-3 * fr->tau[0]);
    fib_run_free(run);
    series_free(&S);
  }
  for (int c = 0; c < 2; c++) {
    double ratio = dz[c] / dz[c + 1];
    ck_assert_msg(ratio > 9.0 && ratio < 11.0, "dz_per_tau(A=%s) / dz_per_tau(A=%s) = %g", As[c], As[c + 1], ratio);
  }
}
END_TEST

static Suite *physics_suite(void) {
  Suite *s = suite_create("physics");
  TCase *tc = tcase_create("runs");
  tcase_set_tags(tc, "long");
  tcase_set_timeout(tc, 300);
  size_t n = 0;
  while (fib_mobility_registry[n]) n++;
  tcase_add_loop_test(tc, test_centreline_translates, 0, (int)n);
  tcase_add_test(tc, test_rpy_starts_to_rotate);
  tcase_add_test(tc, test_stiff_fiber_tumbles_periodically);
  tcase_add_test(tc, test_wall2_mirror_planar_runs);
  tcase_add_test(tc, test_wall2_rigid_limit);
  suite_add_tcase(s, tc);
  return s;
}

FIB_CHECK_MAIN(physics_suite)
