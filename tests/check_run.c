/* check_run.c -- the run module (lib/run.c): state layout, exact relaxations,
 * end statuses. */
#include <string.h>
#include <gsl/gsl_math.h>
#include "fibflow.h"
#include "fibtest_eig.h"
#include "fibtest_scene.h"

typedef struct { size_t n; double t[64], len[64]; double t_last; size_t frames; } rec;

static int rec_frame(void *ctx, const fib_frame *fr) {
  rec *r = ctx;
  if (r->n < 64) {
    const double *a = fr->r, *b = fr->r + 3;
    r->t[r->n] = fr->t;
    r->len[r->n] = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                        (a[2] - b[2]) * (a[2] - b[2]));
    r->n++;
  }
  r->t_last = fr->t;
  r->frames++;
  return 0;
}

static const fib_run_summary *execute(fib_run **run, const fib_scene *s, rec *r,
                                      volatile sig_atomic_t *flag) {
  int st = 0;
  char msg[256];
  *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(*run != NULL, "%s", msg);
  fib_run_hooks h = {rec_frame, NULL, r, flag};
  ck_assert_msg(fib_run_execute(*run, &h, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  return fib_run_get_summary(*run);
}

/* RHS of the run as a plain ODE, to integrate from a state the scene keys
 * cannot describe (a stretched bond). */
static int run_rhs(double t, const double *y, double *f, void *ctx) {
  return fib_run_rhs(ctx, t, y, f) ? FIB_END_NON_FINITE : 0;
}

/* Oracle: a free-draining dimer stretched to l(0) in quiescent fluid relaxes
 * along its axis as dl/dt = -2 mu0 k (l - l0), so
 * l(t) - l0 = (l(0) - l0) exp(-2 mu0 k t), mu0 = 1/3 (doc/model.md 1, 3). */
START_TEST(test_dimer_relaxes) {
  const char *kv[] = {"channel.walls=0", "flow.type=none", "model.rung=free", "fiber.N=2",
                      "fiber.k=3", "fiber.l0=1.0", "fiber.tilt=0.3", "fiber.azimuth=0.7", NULL};
  fib_scene *s = fib_test_scene(kv);
  int st;
  char msg[256];
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_ptr_nonnull(run);
  size_t dim = fib_run_dim(run);
  ck_assert_uint_eq(dim, 7); /* 3 N positions + 1 path integral */
  double y[7];
  fib_run_initial_state(run, y);
  for (int p = 0; p < 3; p++) y[3 + p] = y[p] + 1.5 * (y[3 + p] - y[p]); /* l(0) = 1.5 */
  fib_ode_problem pb = {dim, run_rhs, NULL, 0, NULL, run, 1};
  fib_ode_opts o;
  memset(&o, 0, sizeof o);
  o.stepper = "rk8pd";
  o.rtol = o.atol = 1e-12;
  o.t_end = 1.5;
  o.dt_out = 1.5;
  fib_ode_result res;
  ck_assert_int_eq(fib_ode_run(&pb, &o, NULL, y, &res, msg, sizeof msg), FIB_SUCCESS);
  double l = sqrt((y[3] - y[0]) * (y[3] - y[0]) + (y[4] - y[1]) * (y[4] - y[1]) +
                  (y[5] - y[2]) * (y[5] - y[2]));
  double exact = 1.0 + 0.5 * exp(-2.0 * 3.0 * 1.5 / 3.0);
  fib_ck_rel(l - 1.0, exact - 1.0, 1e-9);
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* A fiber started at rest length in quiescent fluid stays exactly there, for
 * every rung (no force, no flow: U = 0). */
START_TEST(test_rest_stays) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  char rk[64], wk[32];
  snprintf(rk, sizeof rk, "model.rung=%s", T->name);
  /* The walls the rung models (it refuses other scenes). */
  snprintf(wk, sizeof wk, "channel.walls=%d", (T->caps & FIB_MOB_WALL2) ? 2 : (T->caps & FIB_MOB_WALL1) ? 1 : 0);
  const char *kv[] = {wk, "flow.type=none", rk, "fiber.N=6", "fiber.tilt=0.4",
                      "run.t_end=5", "run.dt_out=1", NULL};
  fib_scene *s = fib_test_scene(kv);
  fib_run *run;
  rec r = {0};
  const fib_run_summary *sum = execute(&run, s, &r, NULL);
  ck_assert_str_eq(fib_end_word(sum->end), "t-end");
  ck_assert_uint_eq(r.frames, 6);
  for (size_t k = 0; k < r.n; k++) ck_assert_double_eq_tol(r.len[k], 1.05, 1e-12);
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* A long fiber tilted near the wall z = 0 in shear rotates into it: the run
 * ends as wall-contact with the bead and time in the detail, never a NaN. */
START_TEST(test_wall_contact) {
  const char *kv[] = {"channel.walls=1", "flow.type=shear", "flow.shear_rate=0.1", "model.rung=rpy",
                      "fiber.N=20", "fiber.z0=3", "fiber.tilt=-0.2", "run.t_end=2000",
                      "run.dt_out=10", NULL};
  fib_scene *s = fib_test_scene(kv);
  fib_run *run;
  rec r = {0};
  const fib_run_summary *sum = execute(&run, s, &r, NULL);
  ck_assert_str_eq(fib_end_word(sum->end), "wall-contact");
  ck_assert_ptr_nonnull(strstr(sum->detail, "fiber 1"));
  ck_assert_ptr_nonnull(strstr(sum->detail, "z = 0"));
  ck_assert_double_lt(sum->t_final, 2000.0);
  ck_assert_double_eq(r.t_last, sum->t_final); /* the final state is a frame */
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* Budgets and the interrupt flag end runs with their own words. */
START_TEST(test_budget_statuses) {
  const char *kv[] = {"run.max_steps=5", NULL};
  fib_scene *s = fib_test_scene(kv);
  fib_run *run;
  rec r = {0};
  const fib_run_summary *sum = execute(&run, s, &r, NULL);
  ck_assert_str_eq(fib_end_word(sum->end), "max-steps");
  ck_assert_uint_eq(sum->n_steps, 5);
  fib_run_free(run);
  volatile sig_atomic_t flag = 1;
  rec r2 = {0};
  sum = execute(&run, s, &r2, &flag);
  ck_assert_str_eq(fib_end_word(sum->end), "interrupted");
  ck_assert_uint_ge(r2.frames, 1);
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* Two fibers pushed together end as bead-overlap, naming both. */
START_TEST(test_bead_overlap) {
  const char *kv[] = {"channel.walls=0", "flow.type=shear", "flow.shear_rate=1", "model.rung=free",
                      "fiber.N=3", "fiber.z0=0", "fiber.2.z0=0.6", "fiber.2.x0=-20",
                      "run.min_center_distance=0.9", "run.t_end=100", "run.dt_out=1", NULL};
  fib_scene *s = fib_test_scene(kv);
  fib_run *run;
  rec r = {0};
  const fib_run_summary *sum = execute(&run, s, &r, NULL);
  ck_assert_str_eq(fib_end_word(sum->end), "bead-overlap");
  ck_assert_ptr_nonnull(strstr(sum->detail, "fiber 2"));
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* Superposed wall images (rpy-wall2) lose definiteness with rows of beads at
 * both walls (check_wall_rungs: 10 per wall at h = 50) and with long fibers
 * far from both (issue 16: 30 beads on the midplane of h = 10, lambda_min =
 * -0.096 mu0, which the old near-both-walls band never checked and which a
 * straight fiber keeps by symmetry to t_end).  Oracle: the smallest
 * eigenvalue of the initial dense mobility (LAPACKE_dsyev): two fibers of 12
 * beads along the walls, or the midplane fiber (negative), end at the first
 * check as solver-failure naming the cause; with the second fiber on the
 * centreline (positive) the run goes on to t_end. */
static double initial_min_eig(const fib_scene *s) {
  size_t n = fib_scene_beads(s);
  fib_flow flow = {fib_flow_lookup(s->flow_type), s->vm, s->shear_rate, s->h};
  fib_mobility *m = fib_mobility_alloc(fib_mobility_lookup("rpy-wall2"), n, s->walls, s->h, &flow);
  double *r = malloc(3 * n * sizeof *r);
  ck_assert(m && r);
  fib_scene_initial_positions(s, r);
  double e = fib_test_min_eig(m, r, n);
  free(r);
  fib_mobility_free(m);
  return e;
}

START_TEST(test_indefinite_mobility) {
  const char *kv[] = {"model.rung=rpy-wall2", "fiber.N=12", "fiber.z0=0.51", "fiber.2.z0=49.49",
                      "run.t_end=5", "run.dt_out=1", NULL};
  const char *kv_ok[] = {"model.rung=rpy-wall2", "fiber.N=12", "fiber.z0=0.51", "fiber.2.z0=25",
                         "run.t_end=5", "run.dt_out=1", NULL};
  const char *kv_mid[] = {"model.rung=rpy-wall2", "channel.h=10", "fiber.N=30", "fiber.z0=5",
                          "run.t_end=5", "run.dt_out=1", NULL};
  fib_scene *s = fib_test_scene(_i == 0 ? kv : _i == 1 ? kv_ok : kv_mid);
  double e = initial_min_eig(s);
  fib_run *run;
  rec r = {0};
  const fib_run_summary *sum = execute(&run, s, &r, NULL);
  if (_i != 1) {
    ck_assert_double_lt(e, 0.0);
    ck_assert_str_eq(fib_end_word(sum->end), "solver-failure");
    ck_assert_ptr_nonnull(strstr(sum->detail, "not positive definite"));
    ck_assert_ptr_nonnull(strstr(sum->detail, "superposed single-wall images"));
    ck_assert_double_lt(sum->t_final, 1.0);
    /* the detail's eigenvalue is the oracle's, in mu0 = 1/3 */
    const char *ev = strstr(sum->detail, "smallest eigenvalue ");
    ck_assert_ptr_nonnull(ev);
    double ed = strtod(ev + strlen("smallest eigenvalue "), NULL);
    ck_assert_double_lt(fabs(ed - 3.0 * e), 0.01 * fabs(3.0 * e) + 1e-3);
  } else {
    ck_assert_double_gt(e, 0.0);
    ck_assert_str_eq(fib_end_word(sum->end), "t-end");
  }
  ck_assert_double_eq(r.t_last, sum->t_final); /* the final state is a frame */
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* Oracle: the exact slit mobility is positive definite (doc/accuracy.md,
 * rpy-slit): the issue-16 scene that ends rpy-wall2 at its first check (30
 * beads on the midplane of h = 10) runs to t_end on rpy-slit; and on the
 * default scene (h = 50, the far wall 40 d from the fiber) rpy-slit flips 3
 * times with tau_1 within 1 % of rpy-wall2's (measured -0.58 %, doc/accuracy.md). */
START_TEST(test_slit_rung_runs) {
  const char *kv_mid[] = {"model.rung=rpy-slit", "channel.h=10", "fiber.N=30", "fiber.z0=5",
                          "run.t_end=5", "run.dt_out=1", NULL};
  fib_scene *s = fib_test_scene(kv_mid);
  fib_run *run;
  rec r = {0};
  const fib_run_summary *sum = execute(&run, s, &r, NULL);
  ck_assert_msg(strcmp(fib_end_word(sum->end), "t-end") == 0, "%s: %s", fib_end_word(sum->end), sum->detail);
  fib_run_free(run);
  fib_scene_free(s);
  double tau1[2];
  for (int k = 0; k < 2; k++) {
    const char *kv[] = {k ? "model.rung=rpy-slit" : "model.rung=rpy-wall2", "run.max_flips=3", NULL};
    s = fib_test_scene(kv);
    rec r2 = {0};
    sum = execute(&run, s, &r2, NULL);
    ck_assert_str_eq(fib_end_word(sum->end), "max-flips");
    ck_assert_uint_eq(sum->fiber[0].n_flips, 3);
    tau1[k] = sum->fiber[0].tau[0];
    fib_run_free(run);
    fib_scene_free(s);
  }
  ck_assert_msg(fabs(tau1[1] - tau1[0]) < 0.01 * tau1[0], "tau_1 %.6g (rpy-slit) vs %.6g", tau1[1], tau1[0]);
}
END_TEST

/* Model only what the scene needs: a planar scene integrates (x, z) per bead,
 * a non-planar one (x, y, z); model.planar = off forces 3D. */
START_TEST(test_planar_dimension) {
  const char *kv_p[] = {"fiber.N=7", NULL};
  const char *kv_off[] = {"fiber.N=7", "model.planar=off", NULL};
  const char *kv_3d[] = {"fiber.N=7", "fiber.azimuth=0.1", NULL};
  const char *const *cases[] = {kv_p, kv_off, kv_3d};
  const size_t dims[] = {2 * 7 + 1, 3 * 7 + 1, 3 * 7 + 1};
  for (int c = 0; c < 3; c++) {
    fib_scene *s = fib_test_scene(cases[c]);
    int st;
    char msg[256];
    fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
    ck_assert_ptr_nonnull(run);
    ck_assert_uint_eq(fib_run_dim(run), dims[c]);
    ck_assert_int_eq(fib_run_planar(run), c == 0);
    /* The packed state unpacks to the scene's initial positions. */
    double y[32], r[21], r0[21];
    fib_run_initial_state(run, y);
    fib_run_positions(run, 0.0, y, r);
    fib_scene_initial_positions(s, r0);
    for (int i = 0; i < 21; i++) ck_assert_double_eq(r[i], r0[i]);
    fib_run_free(run);
    fib_scene_free(s);
  }
}
END_TEST

/* Oracle: the bead-wall repulsion is minus the derivative of its energy
 * E = eps delta/3 (1 - g/delta)^3 (g = surface gap < delta), checked by
 * central differences, and vanishes beyond delta. */
START_TEST(test_wall_repulsion_force) {
  const char *kv[] = {"fiber.N=2", "channel.h=10", "fiber.z0=5", "channel.repulsion=3",
                      "channel.repulsion_range=0.4", "fiber.A=0", NULL};
  fib_scene *s = fib_test_scene(kv);
  int st;
  char msg[256];
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_ptr_nonnull(run);
  const double a = FIB_BEAD_RADIUS, eps = 3, del = 0.4, h = 10;
  const double zs[] = {0.55, 0.7, 0.89, 0.95, 9.3, 9.45, 5.0};
  for (size_t k = 0; k < sizeof zs / sizeof zs[0]; k++) {
    /* Bond at rest length so only the wall force remains on bead 1. */
    double r[6] = {0, 0, zs[k], 1.05, 0, zs[k]}, F[6];
    ck_assert_int_eq(fib_run_forces(run, r, F), FIB_SUCCESS);
    double E[2], dz = 1e-6;
    for (int sgn = 0; sgn < 2; sgn++) {
      double z = zs[k] + (sgn ? dz : -dz), e = 0;
      double g1 = z - a, g2 = h - a - z;
      if (g1 < del) e += eps * del / 3 * pow(1 - g1 / del, 3);
      if (g2 < del) e += eps * del / 3 * pow(1 - g2 / del, 3);
      E[sgn] = e;
    }
    double fd = -(E[1] - E[0]) / (2 * dz);
    ck_assert_msg(fabs(F[2] - fd) < 1e-7 * fmax(1.0, fabs(fd)), "z = %g: F_z = %.12g, -dE/dz = %.12g",
                  zs[k], F[2], fd);
    ck_assert_double_eq_tol(F[0], 0.0, 1e-12);
  }
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* What the progress hook saw last. */
typedef struct { size_t calls, n_fibers, flips[4]; int differed; } seen_progress;

static void watch_progress(void *ctx, double t, double t_end, unsigned long steps, const size_t *flips,
                           size_t n_fibers) {
  seen_progress *p = ctx;
  (void)t, (void)t_end, (void)steps;
  p->calls++;
  p->n_fibers = n_fibers;
  for (size_t f = 0; f < n_fibers && f < 4; f++) p->flips[f] = flips[f];
  for (size_t f = 1; f < n_fibers; f++) p->differed |= flips[f] != flips[0];
}

/* The progress hook gets every fiber's flip count, not fiber 1's alone: at the
 * final frame they are the summary's, and on the way (fibers at different
 * heights tumble at different rates) they differ. */
START_TEST(test_progress_every_fiber) {
  const char *kv[] = {"model.rung=rpy", "fiber.N=8", "fiber.z0=10", "fiber.2.z0=35",
                      "run.max_flips=3", "run.dt_out=5", NULL};
  fib_scene *s = fib_test_scene(kv);
  int st;
  char msg[256];
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s", msg);
  seen_progress p;
  memset(&p, 0, sizeof p);
  fib_run_hooks h = {NULL, watch_progress, &p, NULL};
  ck_assert_msg(fib_run_execute(run, &h, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  const fib_run_summary *sum = fib_run_get_summary(run);
  ck_assert_uint_gt(p.calls, 1);
  ck_assert_uint_eq(p.n_fibers, 2);
  for (size_t f = 0; f < 2; f++) ck_assert_uint_eq(p.flips[f], sum->fiber[f].n_flips);
  ck_assert_uint_ge(p.flips[0], 3);
  ck_assert_uint_ge(p.flips[1], 3);
  ck_assert(p.differed);
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

/* Oracle: for the free rung U = v0(r) + Faxen + mu0 F(r) exactly, so the
 * "frozen mobility" Jacobian mu0 dF/dr + grad v0 is the exact Jacobian: it
 * must equal central differences of the right-hand side, in 3D and planar
 * states, with the path-integral rows. */
START_TEST(test_frozen_jacobian_free_rung) {
  const char *kv3[] = {"model.rung=free", "fiber.N=6", "fiber.azimuth=0.3", "fiber.tilt=0.2",
                       "channel.repulsion=2", "fiber.z0=1.3", NULL};
  const char *kv2[] = {"model.rung=free", "fiber.N=6", "fiber.tilt=0.2", "fiber.2.z0=30", NULL};
  const char *const *cases[] = {kv3, kv2};
  for (int c = 0; c < 2; c++) {
    fib_scene *s = fib_test_scene(cases[c]);
    int st;
    char msg[256];
    fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
    ck_assert_ptr_nonnull(run);
    size_t dim = fib_run_dim(run);
    double y[64], yp[64], fp[64], fm[64], J[64 * 64];
    fib_run_initial_state(run, y);
    unsigned long long seed = 7;
    for (size_t i = 0; i < dim; i++) y[i] += 0.05 * (fib_test_uniform(&seed) - 0.5); /* bend, stretch */
    ck_assert_int_eq(fib_run_jacobian(run, 0.0, y, J), FIB_SUCCESS);
    for (size_t j = 0; j < dim; j++) {
      double h = 1e-6;
      memcpy(yp, y, dim * sizeof *y);
      yp[j] = y[j] + h;
      ck_assert_int_eq(fib_run_rhs(run, 0.0, yp, fp), 0);
      yp[j] = y[j] - h;
      ck_assert_int_eq(fib_run_rhs(run, 0.0, yp, fm), 0);
      for (size_t i = 0; i < dim; i++) {
        double fd = (fp[i] - fm[i]) / (2 * h);
        ck_assert_msg(fabs(J[i * dim + j] - fd) < 1e-6 * (1.0 + fabs(fd)), "case %d: J[%zu][%zu] = %.10g, fd %.10g",
                      c, i, j, J[i * dim + j], fd);
      }
    }
    fib_run_free(run);
    fib_scene_free(s);
  }
}
END_TEST

static Suite *run_suite(void) {
  Suite *s = suite_create("run");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 60);
  tcase_add_test(tc, test_dimer_relaxes);
  size_t n = 0;
  while (fib_mobility_registry[n]) n++;
  tcase_add_loop_test(tc, test_rest_stays, 0, (int)n);
  tcase_add_test(tc, test_wall_contact);
  tcase_add_test(tc, test_budget_statuses);
  tcase_add_test(tc, test_bead_overlap);
  tcase_add_loop_test(tc, test_indefinite_mobility, 0, 3);
  tcase_add_test(tc, test_slit_rung_runs);
  tcase_add_test(tc, test_planar_dimension);
  tcase_add_test(tc, test_wall_repulsion_force);
  tcase_add_test(tc, test_frozen_jacobian_free_rung);
  tcase_add_test(tc, test_progress_every_fiber);
  suite_add_tcase(s, tc);
  return s;
}

FIB_CHECK_MAIN(run_suite)
