/* check_ode.c -- the integration layer (lib/ode.c) against exact solutions. */
#include <string.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_math.h>
#include "fibtest.h"
#include "fib_ode.h"
#include "fib_status.h"

/* Damped rotation y' = A y, A = [[-c, w], [-w, -c]]: exact solution from (1, 0)
 * is e^{-ct} (cos wt, -sin wt). */
typedef struct { double c, w; int use_jac; } rot_ctx;

static int rot_rhs(double t, const double *y, double *f, void *ctx) {
  (void)t;
  rot_ctx *r = ctx;
  f[0] = -r->c * y[0] + r->w * y[1];
  f[1] = -r->w * y[0] - r->c * y[1];
  return 0;
}

static int rot_jac(double t, const double *y, double *J, void *ctx) {
  (void)t; (void)y;
  rot_ctx *r = ctx;
  J[0] = -r->c; J[1] = r->w; J[2] = -r->w; J[3] = -r->c;
  return 0;
}

static void rot_events(double t, const double *y, double *g, void *ctx) {
  (void)t; (void)ctx;
  g[0] = y[0];
}

typedef struct { size_t n_out; double last_out; int bad_grid; double dt;
                 size_t n_ev; double ev_t[64]; int ev_dir[64]; long stop_after;
                 double seq_last; int out_of_order; int repeated; } rec_ctx;

/* Frames and events in the order delivered: never back in time, no frame twice. */
static void rec_seq(rec_ctx *r, double t, int frame) {
  if (r->n_out + r->n_ev > 0 && t < r->seq_last) r->out_of_order++;
  if (frame && r->n_out > 0 && !(t > r->last_out)) r->repeated++;
  r->seq_last = t;
}

static int rec_output(double t, const double *y, void *ctx) {
  (void)y;
  rec_ctx *r = ctx;
  /* Output times are exact multiples of dt_out (or the end). */
  double k = t / r->dt;
  if (fabs(k - floor(k + 0.5)) > 1e-12 * fmax(1.0, k)) r->bad_grid++;
  rec_seq(r, t, 1);
  r->n_out++;
  r->last_out = t;
  return 0;
}

static int rec_event(size_t k, int dir, double t, const double *y, void *ctx) {
  (void)k; (void)y;
  rec_ctx *r = ctx;
  rec_seq(r, t, 0);
  if (r->n_ev < 64) { r->ev_t[r->n_ev] = t; r->ev_dir[r->n_ev] = dir; }
  r->n_ev++;
  return (r->stop_after && (long)r->n_ev >= r->stop_after) ? FIB_END_MAX_FLIPS : 0;
}

static int sign_of_test(double g) { return (g > 0.0) - (g < 0.0); }

static fib_ode_opts opts(const char *stepper, double tol, double t_end, double dt_out) {
  fib_ode_opts o;
  memset(&o, 0, sizeof o);
  o.stepper = stepper;
  o.rtol = tol;
  o.atol = tol;
  o.t0 = 0.0;
  o.t_end = t_end;
  o.dt_out = dt_out;
  return o;
}

/* Global error at t = 10 against the exact solution, one stepper. */
static double rot_error(const char *name, double tol, fib_ode_result *res, rec_ctx *rec) {
  rot_ctx rc = {0.1, 1.0, 0};
  fib_ode_problem p = {2, rot_rhs, NULL, 0, NULL, &rc, 1};
  fib_ode_opts o = opts(name, tol, 10.0, 1.0);
  memset(rec, 0, sizeof *rec);
  rec->dt = 1.0;
  fib_ode_hooks h = {rec_output, NULL, NULL, rec};
  double y[2] = {1.0, 0.0};
  char msg[256];
  ck_assert_int_eq(fib_ode_run(&p, &o, &h, y, res, msg, sizeof msg), FIB_SUCCESS);
  double e = exp(-1.0);
  return hypot(y[0] - e * cos(10.0), y[1] + e * sin(10.0));
}

/* Every GSL stepper, implicit ones with the finite-difference Jacobian, on the
 * exact solution: the error is small and shrinks when the tolerance does
 * (convergence: any order >= 1 gains at least 100^(1/2) = 10 for a 100x
 * tighter tolerance; 3 is asserted), outputs land on the grid. */
START_TEST(test_linear_every_stepper) {
  const char *name = fib_ode_stepper_names[_i];
  double tol = strcmp(name, "rk1imp") == 0 ? 1e-4 : 1e-6; /* first order: keep it affordable */
  fib_ode_result res;
  rec_ctx rec;
  double e1 = rot_error(name, tol, &res, &rec);
  ck_assert_str_eq(fib_end_word(res.end), "t-end");
  ck_assert_double_eq(res.t, 10.0);
  ck_assert_int_eq(rec.n_out, 11);
  ck_assert_int_eq(rec.bad_grid, 0);
  if (fib_ode_stepper_implicit(name)) ck_assert_uint_gt(res.n_jac, 0);
  double e2 = rot_error(name, 1e-2 * tol, &res, &rec);
  /* bsimp is exact for a linear system with an exact Jacobian: at the
   * round-off floor there is nothing left to converge. */
  ck_assert_msg(e1 < 0.05 && (e2 < e1 / 3.0 || e1 < 1e-13), "%s: error %.3g at tol %.1g, %.3g at tol %.1g", name,
                e1, tol, e2, 1e-2 * tol);
}
END_TEST

/* The rotation through GSL's own system interface, counting calls. */
static int ref_rhs(double t, const double y[], double f[], void *params) {
  ++*(unsigned long *)params;
  rot_ctx rc = {0.1, 1.0, 0};
  return rot_rhs(t, y, f, &rc);
}

static int ref_jac(double t, const double y[], double *dfdy, double dfdt[], void *params) {
  (void)params;
  rot_ctx rc = {0.1, 1.0, 0};
  dfdt[0] = dfdt[1] = 0.0;
  return rot_jac(t, y, dfdy, &rc);
}

/* The stepping loop against GSL's own gsl_odeiv2_evolve_apply as the oracle
 * (the loop of ecosystem.md 1.1 on the same driver settings): the same
 * accepted steps and the same final state to the last bit, for every
 * stepper (the start slope carried over from the last step end, or none for
 * the multistep ones, must change nothing).  For rkf45 and rk8pd the RHS calls
 * are the same too; the calls evolve_apply makes for msbdf that msbdf does not
 * read are at least one per step that the loop saves; no stepper costs more.
 * One output at t_end, so no step is shortened except the last, as in the
 * reference loop. */
START_TEST(test_step_economy) {
  const char *name = fib_ode_stepper_names[_i];
  rot_ctx rc = {0.1, 1.0, 0};
  fib_ode_problem p = {2, rot_rhs, rot_jac, 0, NULL, &rc, 1};
  fib_ode_opts o = opts(name, 1e-8, 10.0, 10.0);
  o.h0 = 1e-3;
  fib_ode_result res;
  double y[2] = {1.0, 0.0};
  char msg[256];
  ck_assert_int_eq(fib_ode_run(&p, &o, NULL, y, &res, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_str_eq(fib_end_word(res.end), "t-end");

  unsigned long calls = 0;
  gsl_odeiv2_system sys = {ref_rhs, ref_jac, 2, &calls};
  gsl_odeiv2_driver *d = gsl_odeiv2_driver_alloc_y_new(&sys, fib_ode_stepper(name), 1e-3, 1e-8, 1e-8);
  double t = 0.0, h = 1e-3, yr[2] = {1.0, 0.0};
  unsigned long steps = 0;
  while (t < 10.0) {
    ck_assert_int_eq(gsl_odeiv2_evolve_apply(d->e, d->c, d->s, &sys, &t, 10.0, &h, yr), GSL_SUCCESS);
    steps++;
  }
  gsl_odeiv2_driver_free(d);
  ck_assert_uint_eq(res.n_steps, steps);
  ck_assert_msg(y[0] == yr[0] && y[1] == yr[1], "%s: (%.17g, %.17g) against GSL's (%.17g, %.17g)", name,
                y[0], y[1], yr[0], yr[1]);
  if (!strcmp(name, "rkf45") || !strcmp(name, "rk8pd"))
    ck_assert_msg(res.n_rhs == calls, "%s: %lu RHS calls against GSL's %lu in %lu steps", name,
                  res.n_rhs, calls, steps);
  else if (!strcmp(name, "msbdf"))
    ck_assert_msg(res.n_rhs + steps <= calls, "msbdf: %lu RHS calls against GSL's %lu in %lu steps",
                  res.n_rhs, calls, steps);
  else
    ck_assert_msg(res.n_rhs <= calls, "%s: %lu RHS calls against GSL's %lu in %lu steps", name,
                  res.n_rhs, calls, steps);
}
END_TEST

/* Interpolated output (fib_ode_opts.interpolate) against the exact solution:
 * every frame of the damped rotation lands on its time and lies within 1e-6
 * of the solution at tolerance 1e-9, for the Hermite interpolant (explicit
 * steppers) and the values-only one (implicit steppers). */
typedef struct { size_t n; double err, dt; int bad_grid; } interp_rec;

static int interp_output(double t, const double *y, void *ctx) {
  interp_rec *r = ctx;
  double e = exp(-0.1 * t);
  r->err = fmax(r->err, hypot(y[0] - e * cos(t), y[1] + e * sin(t)));
  double k = t / r->dt;
  if (fabs(k - floor(k + 0.5)) > 1e-12 * fmax(1.0, k)) r->bad_grid++;
  r->n++;
  return 0;
}

START_TEST(test_interpolated_output) {
  static const char *const names[] = {"rkf45", "rkck", "msadams", "msbdf", "rk4imp", "rk2imp"};
  const char *name = names[_i];
  rot_ctx rc = {0.1, 1.0, 0};
  fib_ode_problem p = {2, rot_rhs, rot_jac, 0, NULL, &rc, 1};
  fib_ode_opts o = opts(name, 1e-9, 10.0, 0.25);
  o.interpolate = 1;
  interp_rec r = {0, 0.0, 0.25, 0};
  fib_ode_hooks h = {interp_output, NULL, NULL, &r};
  fib_ode_result res;
  double y[2] = {1.0, 0.0};
  char msg[256];
  ck_assert_int_eq(fib_ode_run(&p, &o, &h, y, &res, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_str_eq(fib_end_word(res.end), "t-end");
  ck_assert_uint_eq(r.n, 41);
  ck_assert_int_eq(r.bad_grid, 0);
  ck_assert_msg(r.err < 1e-6, "%s: frame error %.3g", name, r.err);
}
END_TEST

/* A stiff problem with a slow solution: y' = -L (y - cos t) - sin t, y(0) = 1,
 * exact y = cos t, L = 1e6.  The implicit steppers take steps with h L >> 1;
 * their frames come from step-end values, which lie on the slow solution to
 * the tolerance.  (A Hermite interpolant through the step-end slopes would
 * carry L x the residual of each end, times h: 1e-4 to 1e-2 here.) */
static int stiff_rhs(double t, const double *y, double *f, void *ctx) {
  (void)ctx;
  f[0] = -1e6 * (y[0] - cos(t)) - sin(t);
  return 0;
}

static int stiff_jac(double t, const double *y, double *J, void *ctx) {
  (void)t; (void)y; (void)ctx;
  J[0] = -1e6;
  return 0;
}

static int stiff_output(double t, const double *y, void *ctx) {
  interp_rec *r = ctx;
  r->err = fmax(r->err, fabs(y[0] - cos(t)));
  r->n++;
  return 0;
}

START_TEST(test_interpolated_stiff) {
  static const char *const names[] = {"msbdf", "rk4imp", "rk2imp"};
  const char *name = names[_i];
  fib_ode_problem p = {1, stiff_rhs, stiff_jac, 0, NULL, NULL, 0};
  fib_ode_opts o = opts(name, 1e-8, 20.0, 1.0);
  o.interpolate = 1;
  interp_rec r = {0, 0.0, 1.0, 0};
  fib_ode_hooks h = {stiff_output, NULL, NULL, &r};
  fib_ode_result res;
  double y[1] = {1.0};
  char msg[256];
  ck_assert_int_eq(fib_ode_run(&p, &o, &h, y, &res, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_str_eq(fib_end_word(res.end), "t-end");
  ck_assert_uint_eq(r.n, 21);
  ck_assert_msg(r.err < 1e-5, "%s: frame error %.3g in %lu steps", name, r.err, res.n_steps);
}
END_TEST

/* rk8pd and bsimp land on output times even when asked to interpolate: the
 * same run, bit for bit, as without interpolation. */
START_TEST(test_interpolate_ignored) {
  const char *name = _i == 0 ? "rk8pd" : "bsimp";
  double y[2][2];
  unsigned long steps[2];
  for (int mode = 0; mode < 2; mode++) {
    rot_ctx rc = {0.1, 1.0, 0};
    fib_ode_problem p = {2, rot_rhs, rot_jac, 0, NULL, &rc, 1};
    fib_ode_opts o = opts(name, 1e-9, 10.0, 0.25);
    o.interpolate = mode;
    fib_ode_result res;
    y[mode][0] = 1.0;
    y[mode][1] = 0.0;
    char msg[256];
    ck_assert_int_eq(fib_ode_run(&p, &o, NULL, y[mode], &res, msg, sizeof msg), FIB_SUCCESS);
    steps[mode] = res.n_steps;
  }
  ck_assert_uint_eq(steps[0], steps[1]);
  ck_assert(y[0][0] == y[1][0] && y[0][1] == y[1][1]);
}
END_TEST

/* The problem's own Jacobian is used when given (same accuracy, fewer RHS calls). */
START_TEST(test_user_jacobian) {
  rot_ctx rc = {0.1, 1.0, 0};
  fib_ode_problem p_fd = {2, rot_rhs, NULL, 0, NULL, &rc, 1};
  fib_ode_problem p_an = {2, rot_rhs, rot_jac, 0, NULL, &rc, 1};
  fib_ode_opts o = opts("bsimp", 1e-9, 10.0, 10.0);
  double y1[2] = {1, 0}, y2[2] = {1, 0};
  fib_ode_result r1, r2;
  ck_assert_int_eq(fib_ode_run(&p_fd, &o, NULL, y1, &r1, NULL, 0), FIB_SUCCESS);
  ck_assert_int_eq(fib_ode_run(&p_an, &o, NULL, y2, &r2, NULL, 0), FIB_SUCCESS);
  ck_assert_double_eq_tol(y1[0], y2[0], 1e-7);
  ck_assert_uint_lt(r2.n_rhs, r1.n_rhs);
}
END_TEST

/* Events: the zeros of y0 = e^{-ct} cos t are t_k = pi/2 + k pi exactly, with
 * alternating directions (first one falling).  Located to 1e-6 in time. */
START_TEST(test_event_location) {
  /* each stepper with output landing on dt_out (_i < 4) and interpolated (the
   * production default): frames before an event inside a step come first */
  static const char *const names[] = {"rk8pd", "msbdf", "rkf45", "bsimp"};
  rot_ctx rc = {0.05, 1.0, 0};
  fib_ode_problem p = {2, rot_rhs, NULL, 1, rot_events, &rc, 1};
  fib_ode_opts o = opts(names[_i % 4], 1e-10, 20.0, _i < 4 ? 5.0 : 0.5);
  o.interpolate = _i >= 4;
  rec_ctx rec = {0};
  rec.dt = o.dt_out;
  fib_ode_hooks h = {rec_output, rec_event, NULL, &rec};
  double y[2] = {1, 0};
  fib_ode_result res;
  ck_assert_int_eq(fib_ode_run(&p, &o, &h, y, &res, NULL, 0), FIB_SUCCESS);
  ck_assert_int_eq(rec.n_ev, 6); /* pi/2 .. 11 pi/2 < 20 */
  ck_assert_int_eq(rec.n_out, (size_t)ceil(20.0 / o.dt_out - 1e-9) + 1); /* t = 0, every dt_out, t_end */
  ck_assert_int_eq(rec.bad_grid, 0);
  ck_assert_int_eq(rec.out_of_order, 0);
  ck_assert_int_eq(rec.repeated, 0);
  for (size_t k = 0; k < rec.n_ev; k++) {
    double exact = M_PI_2 + (double)k * M_PI;
    ck_assert_msg(fabs(rec.ev_t[k] - exact) < 1e-6, "%s: event %zu at %.12g, exact %.12g",
                  names[_i], k, rec.ev_t[k], exact);
    ck_assert_int_eq(rec.ev_dir[k], (k % 2 == 0) ? -1 : 1);
  }
}
END_TEST

/* Resuming (fib_ode_opts.resume): rkf45 landing on outputs, stopped at the
 * output time t = 6 and resumed to 20, delivers exactly the uninterrupted
 * run's later frames and events (bit for bit), no frame at the resume point;
 * resumed right at an event (stop_after), the event is not counted again and
 * the later events are the exact ones (located to 1e-6); bad resume points
 * are refused. */
typedef struct { size_t n; double t[64], y0[64]; } tape_ctx;
static int tape_output(double t, const double *y, void *ctx) {
  tape_ctx *T = ctx;
  if (T->n < 64) { T->t[T->n] = t; T->y0[T->n] = y[0]; }
  T->n++;
  return 0;
}
START_TEST(test_resume) {
  rot_ctx rc = {0.05, 1.0, 0};
  fib_ode_problem p = {2, rot_rhs, NULL, 1, rot_events, &rc, 1};
  tape_ctx U = {0}, A = {0}, B = {0};
  fib_ode_hooks hu = {tape_output, NULL, NULL, &U}, ha = {tape_output, NULL, NULL, &A},
                hb = {tape_output, NULL, NULL, &B};
  fib_ode_opts o = opts("rkf45", 1e-9, 20.0, 1.0);
  fib_ode_result ru, ra, rb;
  double yu[2] = {1, 0}, y[2] = {1, 0};
  int side[1];
  ck_assert_int_eq(fib_ode_run(&p, &o, &hu, yu, &ru, NULL, 0), FIB_SUCCESS);
  o.t_end = 6.0;
  o.side_out = side;
  ck_assert_int_eq(fib_ode_run(&p, &o, &ha, y, &ra, NULL, 0), FIB_SUCCESS);
  ck_assert_int_eq(ra.end, FIB_END_T_END);
  ck_assert(ra.h > 0.0);
  ck_assert_int_eq(side[0], sign_of_test(y[0]));
  fib_ode_resume rs = {ra.t, ra.h, ra.n_steps, side};
  o.t_end = 20.0;
  o.resume = &rs;
  ck_assert_int_eq(fib_ode_run(&p, &o, &hb, y, &rb, NULL, 0), FIB_SUCCESS);
  ck_assert_uint_eq(A.n + B.n, U.n);
  ck_assert(B.t[0] == 7.0);
  for (size_t i = 0; i < B.n; i++) {
    ck_assert(B.t[i] == U.t[A.n + i]);
    ck_assert(B.y0[i] == U.y0[A.n + i]);
  }
  ck_assert(y[0] == yu[0] && y[1] == yu[1]);
  ck_assert_uint_eq(rb.n_steps, ru.n_steps);
  /* Stopped at the third zero of y0 and resumed: zeros 4 .. 6 follow. */
  rec_ctx r1 = {0}, r2 = {0};
  r1.dt = r2.dt = 1.0;
  r1.stop_after = 3;
  fib_ode_hooks h1 = {rec_output, rec_event, NULL, &r1}, h2 = {rec_output, rec_event, NULL, &r2};
  fib_ode_opts o1 = opts("msbdf", 1e-10, 20.0, 1.0);
  o1.side_out = side;
  double z[2] = {1, 0};
  ck_assert_int_eq(fib_ode_run(&p, &o1, &h1, z, &ra, NULL, 0), FIB_SUCCESS);
  ck_assert_int_eq(ra.end, FIB_END_MAX_FLIPS);
  ck_assert_int_eq(side[0], -1); /* y0 = e^{-ct} cos t fell through its third zero, 5 pi / 2 */
  fib_ode_resume r3 = {ra.t, ra.h, ra.n_steps, side};
  o1.resume = &r3;
  ck_assert_int_eq(fib_ode_run(&p, &o1, &h2, z, &rb, NULL, 0), FIB_SUCCESS);
  ck_assert_int_eq(rb.end, FIB_END_T_END);
  ck_assert_uint_eq(r2.n_ev, 3);
  for (size_t k = 0; k < 3; k++)
    ck_assert_msg(fabs(r2.ev_t[k] - (M_PI_2 + (double)(k + 3) * M_PI)) < 1e-6, "event %zu at %.12g", k + 4,
                  r2.ev_t[k]);
  ck_assert_double_eq(r2.last_out, 20.0);
  ck_assert_int_eq(r2.repeated, 0);
  ck_assert_int_eq(r2.bad_grid, 0);
  /* Refused: t at t_end, no step, no sides. */
  char msg[256];
  fib_ode_resume bad[3] = {{20.0, 0.1, 0, side}, {5.0, 0.0, 0, side}, {5.0, 0.1, 0, NULL}};
  for (int i = 0; i < 3; i++) {
    o1.resume = &bad[i];
    ck_assert_int_eq(fib_ode_run(&p, &o1, &h2, z, &rb, msg, sizeof msg), FIB_EINVAL);
  }
}
END_TEST

/* An event hook can end the run, which then stops at the event itself. */
START_TEST(test_event_stops_run) {
  rot_ctx rc = {0.0, 1.0, 0};
  fib_ode_problem p = {2, rot_rhs, NULL, 1, rot_events, &rc, 1};
  fib_ode_opts o = opts("rk8pd", 1e-10, 100.0, 1.0);
  rec_ctx rec = {0};
  rec.dt = 1.0;
  rec.stop_after = 3;
  fib_ode_hooks h = {rec_output, rec_event, NULL, &rec};
  double y[2] = {1, 0};
  fib_ode_result res;
  ck_assert_int_eq(fib_ode_run(&p, &o, &h, y, &res, NULL, 0), FIB_SUCCESS);
  ck_assert_str_eq(fib_end_word(res.end), "max-flips");
  ck_assert_double_eq_tol(res.t, 2.5 * M_PI, 1e-6);
  ck_assert_double_eq_tol(y[0], 0.0, 1e-6);
  ck_assert_double_eq(rec.last_out, res.t); /* final state delivered */
  ck_assert_int_eq(rec.out_of_order, 0);
  ck_assert_int_eq(rec.repeated, 0);
}
END_TEST

/* A run that ends where it stood must not deliver that frame again: the RHS
 * turns non-finite after t = 1.05, so the step from the output time t = 1.0 is
 * rolled back and the run ends there (the final frame is the one already
 * delivered), with output landing on dt_out and interpolated. */
static int nan_rhs(double t, const double *y, double *f, void *ctx) {
  (void)ctx;
  f[0] = t > 1.05 ? NAN : -y[1];
  f[1] = y[0];
  return 0;
}

START_TEST(test_no_repeated_frame) {
  static const char *const names[] = {"rk4", "rkf45", "msbdf"};
  fib_ode_problem p = {2, nan_rhs, NULL, 0, NULL, NULL, 0};
  fib_ode_opts o = opts(names[_i % 3], 1e-8, 3.0, 0.1);
  o.interpolate = _i >= 3;
  rec_ctx rec = {0};
  rec.dt = 0.1;
  fib_ode_hooks h = {rec_output, NULL, NULL, &rec};
  double y[2] = {1, 0};
  fib_ode_result res;
  ck_assert_int_eq(fib_ode_run(&p, &o, &h, y, &res, NULL, 0), FIB_SUCCESS);
  ck_assert_msg(res.end != FIB_END_T_END, "%s ran through NaN", names[_i % 3]);
  ck_assert_double_le(res.t, 1.05 + 1e-12);
  ck_assert_int_eq(rec.out_of_order, 0);
  ck_assert_int_eq(rec.repeated, 0);
  ck_assert_double_eq(rec.last_out, res.t); /* the final state is a frame, once */
}
END_TEST

/* Issue 12: a signal is acted on at the next right-hand-side evaluation, not
 * at the next step: the RHS sets the interrupt flag at its 7th call (inside a
 * step of every stepper here) and is never called again; the run ends
 * interrupted at a state that is a good step end. */
typedef struct sig_ctx {
  volatile sig_atomic_t flag;
  int calls;
} sig_ctx;

static int signalling_rhs(double t, const double *y, double *f, void *ctx) {
  sig_ctx *c = ctx;
  (void)t;
  if (++c->calls == 7) c->flag = 1;
  f[0] = -y[1];
  f[1] = y[0];
  return 0;
}

START_TEST(test_interrupt_at_rhs) {
  static const char *const names[] = {"rk8pd", "rkf45", "msbdf", "rk4imp"};
  sig_ctx c = {0, 0};
  fib_ode_problem p = {2, signalling_rhs, NULL, 0, NULL, &c, 1};
  fib_ode_opts o = opts(names[_i], 1e-8, 100.0, 1.0);
  o.interrupt = &c.flag;
  double y[2] = {1, 0};
  fib_ode_result res;
  ck_assert_int_eq(fib_ode_run(&p, &o, NULL, y, &res, NULL, 0), FIB_SUCCESS);
  ck_assert_int_eq(res.end, FIB_END_INTERRUPTED);
  ck_assert_msg(c.calls == 7, "%s: %d RHS calls, the 7th set the flag", names[_i], c.calls);
  ck_assert(isfinite(y[0]) && isfinite(y[1]));
  ck_assert_double_eq_tol(y[0] * y[0] + y[1] * y[1], 1.0, 1e-6); /* on the circle */
}
END_TEST

/* y' = 1 with a barrier at y = 0.5: the RHS refuses the state beyond it, the
 * integrator shrinks the step onto the barrier and reports the RHS's end code. */
static int barrier_rhs(double t, const double *y, double *f, void *ctx) {
  (void)t; (void)ctx;
  if (y[0] > 0.5) return FIB_END_WALL_CONTACT;
  f[0] = 1.0;
  return 0;
}

START_TEST(test_barrier) {
  fib_ode_problem p = {1, barrier_rhs, NULL, 0, NULL, NULL, 0};
  fib_ode_opts o = opts(fib_ode_stepper_names[_i], 1e-8, 10.0, 1.0);
  double y[1] = {0.0};
  fib_ode_result res;
  ck_assert_int_eq(fib_ode_run(&p, &o, NULL, y, &res, NULL, 0), FIB_SUCCESS);
  ck_assert_str_eq(fib_end_word(res.end), "wall-contact");
  ck_assert_double_le(y[0], 0.5);
  ck_assert_double_gt(y[0], 0.5 - 1e-6);
}
END_TEST

/* y' = y^2, y(0) = 1 blows up at t = 1: the run must end before t = 1 with a
 * named failure, never a crash or a NaN state. */
static int blowup_rhs(double t, const double *y, double *f, void *ctx) {
  (void)t; (void)ctx;
  f[0] = y[0] * y[0];
  return 0;
}

START_TEST(test_blowup) {
  fib_ode_problem p = {1, blowup_rhs, NULL, 0, NULL, NULL, 0};
  fib_ode_opts o = opts(fib_ode_stepper_names[_i], 1e-8, 2.0, 0.5);
  double y[1] = {1.0};
  fib_ode_result res;
  ck_assert_int_eq(fib_ode_run(&p, &o, NULL, y, &res, NULL, 0), FIB_SUCCESS);
  ck_assert_msg(res.end == FIB_END_STEP_UNDERFLOW || res.end == FIB_END_NON_FINITE ||
                    res.end == FIB_END_SOLVER_FAILURE,
                "%s ended with %s", fib_ode_stepper_names[_i], fib_end_word(res.end));
  ck_assert_double_lt(res.t, 1.01); /* the numerical blow-up lags the exact t = 1 slightly */
  ck_assert(isfinite(y[0]));
  ck_assert(strlen(res.detail) > 0);
}
END_TEST

START_TEST(test_budgets) {
  rot_ctx rc = {0.1, 1.0, 0};
  fib_ode_problem p = {2, rot_rhs, NULL, 0, NULL, &rc, 1};
  fib_ode_opts o = opts("rkf45", 1e-10, 1000.0, 1.0);
  o.max_steps = 25;
  double y[2] = {1, 0};
  fib_ode_result res;
  ck_assert_int_eq(fib_ode_run(&p, &o, NULL, y, &res, NULL, 0), FIB_SUCCESS);
  ck_assert_str_eq(fib_end_word(res.end), "max-steps");
  ck_assert_uint_eq(res.n_steps, 25);

  volatile sig_atomic_t flag = 1;
  o.max_steps = 0;
  o.interrupt = &flag;
  y[0] = 1; y[1] = 0;
  ck_assert_int_eq(fib_ode_run(&p, &o, NULL, y, &res, NULL, 0), FIB_SUCCESS);
  ck_assert_str_eq(fib_end_word(res.end), "interrupted");
}
END_TEST

START_TEST(test_bad_options) {
  rot_ctx rc = {0.1, 1.0, 0};
  fib_ode_problem p = {2, rot_rhs, NULL, 0, NULL, &rc, 1};
  fib_ode_opts o = opts("rk45", 1e-6, 1.0, 1.0);
  double y[2] = {1, 0};
  fib_ode_result res;
  char msg[128];
  ck_assert_int_eq(fib_ode_run(&p, &o, NULL, y, &res, msg, sizeof msg), FIB_ENAME);
  ck_assert_ptr_nonnull(strstr(msg, "rk45"));
  ck_assert_ptr_null(fib_ode_stepper("nope"));
  o = opts("rk8pd", 1e-6, -1.0, 1.0);
  ck_assert_int_eq(fib_ode_run(&p, &o, NULL, y, &res, msg, sizeof msg), FIB_EINVAL);
}
END_TEST

static Suite *ode_suite(void) {
  Suite *s = suite_create("ode");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 60);
  size_t n = 0;
  while (fib_ode_stepper_names[n]) n++;
  tcase_add_loop_test(tc, test_linear_every_stepper, 0, (int)n);
  tcase_add_loop_test(tc, test_step_economy, 0, (int)n);
  tcase_add_loop_test(tc, test_interpolated_output, 0, 6);
  tcase_add_loop_test(tc, test_interpolated_stiff, 0, 3);
  tcase_add_loop_test(tc, test_interpolate_ignored, 0, 2);
  tcase_add_test(tc, test_user_jacobian);
  tcase_add_loop_test(tc, test_event_location, 0, 8);
  tcase_add_test(tc, test_event_stops_run);
  tcase_add_test(tc, test_resume);
  tcase_add_loop_test(tc, test_no_repeated_frame, 0, 6);
  tcase_add_loop_test(tc, test_barrier, 0, (int)n);
  tcase_add_loop_test(tc, test_blowup, 0, (int)n);
  tcase_add_test(tc, test_budgets);
  tcase_add_loop_test(tc, test_interrupt_at_rhs, 0, 4);
  tcase_add_test(tc, test_bad_options);
  suite_add_tcase(s, tc);
  return s;
}

FIB_CHECK_MAIN(ode_suite)
