/* ode.c -- stepping, output times, event location and budgets over GSL odeiv2
 * (fib_ode.h).  The main loop takes one step at a time (step_once: the step
 * logic of gsl_odeiv2_evolve_apply on the driver's step and control objects,
 * ecosystem.md 1.1), so it knows the state before every step; zeros of the
 * event functions found between two steps are located by re-integrating from
 * that state with a second stepper. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <gsl/gsl_errno.h>
#include "fib_ode.h"
#include "fib_status.h"

/* RHS barrier codes handed through GSL: offset so they never collide with
 * GSL's own error numbers (GSL_EFAULT = 3, GSL_EBADFUNC = 9, ...). */
#define BARRIER_BASE 1000

static const struct {
  const char *name;
  const gsl_odeiv2_step_type *const *type;
  int implicit;
} steppers[] = {
    {"rk2", &gsl_odeiv2_step_rk2, 0},       {"rk4", &gsl_odeiv2_step_rk4, 0},
    {"rkf45", &gsl_odeiv2_step_rkf45, 0},   {"rkck", &gsl_odeiv2_step_rkck, 0},
    {"rk8pd", &gsl_odeiv2_step_rk8pd, 0},   {"rk1imp", &gsl_odeiv2_step_rk1imp, 1},
    {"rk2imp", &gsl_odeiv2_step_rk2imp, 1}, {"rk4imp", &gsl_odeiv2_step_rk4imp, 1},
    {"bsimp", &gsl_odeiv2_step_bsimp, 1},   {"msadams", &gsl_odeiv2_step_msadams, 0},
    {"msbdf", &gsl_odeiv2_step_msbdf, 1},
};
#define N_STEPPERS (sizeof steppers / sizeof steppers[0])

const char *const fib_ode_stepper_names[] = {
    "rk2", "rk4", "rkf45", "rkck", "rk8pd", "rk1imp", "rk2imp", "rk4imp", "bsimp", "msadams", "msbdf", NULL,
};

static int stepper_index(const char *name) {
  for (size_t i = 0; name && i < N_STEPPERS; i++)
    if (strcmp(name, steppers[i].name) == 0) return (int)i;
  return -1;
}

const gsl_odeiv2_step_type *fib_ode_stepper(const char *name) {
  int i = stepper_index(name);
  return i < 0 ? NULL : *steppers[i].type;
}

int fib_ode_stepper_implicit(const char *name) {
  int i = stepper_index(name);
  return i < 0 ? 0 : steppers[i].implicit;
}

/* Step ends kept for the value-only interpolant (degree <= 5). */
#define HIST 6

/* Everything one integration needs, allocated once in fib_ode_run. */
typedef struct ode_work {
  const fib_ode_problem *p;
  unsigned long n_rhs, n_jac;
  int barrier;                  /* last barrier end code the RHS returned in this step */
  volatile sig_atomic_t *interrupt; /* opts->interrupt, read before every RHS evaluation */
  int interrupted;              /* an RHS evaluation was refused because it was set */
  double *fd_f0, *fd_f1, *fd_y; /* finite-difference Jacobian scratch [dim] */
  double *y_prev, *y_lo, *y_mid; /* states before the step and of the event bracket */
  double *g_prev, *g_now, *g_tmp; /* event values [n_events] */
  double *root_t, *root_y;       /* located roots of one step [n_events], states [n_events*dim] */
  int *root_dir;
  size_t *root_k;
  int *side;                     /* last non-zero sign of each event function */
  double *y_out;                 /* [dim] an interpolated output state */
  double *fe, *fe2;              /* [dim] slopes at step ends for the interpolant (multistep steppers) */
  double fe_t;                   /* fe = f(fe_t, y(fe_t)) of the main trajectory; NAN: none */
  double hist_t[HIST];           /* the last accepted step ends of the main trajectory, */
  double *hist_y;                /* [HIST * dim], ring buffer (implicit steppers' interpolant) */
  size_t hist_n, hist_head;      /* points held; index of the newest */
} ode_work;

static int wrap_rhs(double t, const double y[], double f[], void *params) {
  ode_work *w = params;
  /* A signal is acted on at the next evaluation, not at the next step: on a
   * big scene one step can take many evaluations of seconds each.  GSL's
   * steppers return at once on GSL_EBADFUNC, leaving the last good state. */
  if (w->interrupt && *w->interrupt) {
    w->interrupted = 1;
    return GSL_EBADFUNC;
  }
  w->n_rhs++;
  int st = w->p->rhs(t, y, f, w->p->ctx);
  if (st < 0) return GSL_EBADFUNC;
  if (st > 0) {
    w->barrier = st;
    return BARRIER_BASE + st;
  }
  return GSL_SUCCESS;
}

/* Forward differences, step sqrt(eps) max(1, |y_j|) (ecosystem.md 1.7);
 * dfdt likewise so bsimp sees a non-autonomous RHS correctly. */
static int wrap_jac(double t, const double y[], double *dfdy, double dfdt[], void *params) {
  ode_work *w = params;
  const fib_ode_problem *p = w->p;
  size_t n = p->dim;
  if (w->interrupt && *w->interrupt) { /* as in wrap_rhs */
    w->interrupted = 1;
    return GSL_EBADFUNC;
  }
  w->n_jac++;
  int st;
  if (p->jac) {
    st = p->jac(t, y, dfdy, p->ctx);
    if (st) return st < 0 ? GSL_EBADFUNC : BARRIER_BASE + st;
  }
  const double sq = sqrt(DBL_EPSILON);
  if (p->autonomous) {
    memset(dfdt, 0, n * sizeof *dfdt);
    if (p->jac) return GSL_SUCCESS;
    if ((st = wrap_rhs(t, y, w->fd_f0, w)) != GSL_SUCCESS) return st;
  } else {
    if ((st = wrap_rhs(t, y, w->fd_f0, w)) != GSL_SUCCESS) return st;
    double dt = sq * fmax(1.0, fabs(t));
    if ((st = wrap_rhs(t + dt, y, w->fd_f1, w)) != GSL_SUCCESS) return st;
    for (size_t i = 0; i < n; i++) dfdt[i] = (w->fd_f1[i] - w->fd_f0[i]) / dt;
    if (p->jac) return GSL_SUCCESS;
  }
  memcpy(w->fd_y, y, n * sizeof *y);
  for (size_t j = 0; j < n; j++) {
    double dy = sq * fmax(1.0, fabs(y[j]));
    w->fd_y[j] = y[j] + dy;
    dy = w->fd_y[j] - y[j]; /* the step actually representable */
    st = wrap_rhs(t, w->fd_y, w->fd_f1, w);
    w->fd_y[j] = y[j];
    if (st != GSL_SUCCESS) return st;
    for (size_t i = 0; i < n; i++) dfdy[i * n + j] = (w->fd_f1[i] - w->fd_f0[i]) / dy;
  }
  return GSL_SUCCESS;
}

static double now_s(clockid_t id) {
  struct timespec ts;
  clock_gettime(id, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int sign_of(double g) { return (g > 0.0) - (g < 0.0); }

/* Turn a GSL status of evolve_apply into an end code with words. */
static int end_of_gsl(int st, double t, char *detail, size_t len) {
  if (st >= BARRIER_BASE && st - BARRIER_BASE < FIB_END_COUNT_) {
    int end = st - BARRIER_BASE;
    snprintf(detail, len, "the state became inadmissible (%s) at t = %.9g; the step shrank to nothing",
             fib_end_word(end), t);
    return end;
  }
  if (st == GSL_FAILURE) {
    snprintf(detail, len, "the step size underflowed at t = %.9g (required accuracy not reachable)", t);
    return FIB_END_STEP_UNDERFLOW;
  }
  snprintf(detail, len, "the GSL stepper failed at t = %.9g: %s (GSL error %d)", t,
           gsl_strerror(st), st);
  return FIB_END_SOLVER_FAILURE;
}

/* One GSL stepper with its control, stepped by step_once.  gsl_odeiv2_evolve_apply
 * (GSL 2.7, ode-initval2/evolve.c) evaluates dydt_in = f(t, y) afresh on every
 * call, and asks every stepper that gives one for dydt_out, which msbdf
 * computes with one more RHS call at the step's end.  The multistep steppers
 * (msbdf, msadams) use dydt_in only to start their Nordsieck history, which
 * they can do themselves, and in the dydt term of the error level, which
 * gsl_odeiv2_control_y_new weights by 0; their dydt_out is read by nothing.
 * For them step_once passes neither (measured on the default scene: 11133 ->
 * 6958 RHS calls for the same 3531 steps; check_ode: test_step_economy).  The
 * Runge-Kutta steppers get the previous step's exact dydt_out as dydt_in.
 * Otherwise step_once keeps evolve's logic: halve h on a stepper failure, let
 * the control shrink it on an error-test failure, give up when t would no
 * longer change. */
typedef struct stepper {
  gsl_odeiv2_driver *d;      /* owns the step and control objects (msbdf needs a driver) */
  double *f_in, *f_out;      /* [dim] f at the current state; f at the end of the last step */
  double *y0, *yerr, *zero;  /* [dim] state before the step, error estimate, zeros */
  int use_in, want_out;      /* pass dydt_in; ask for dydt_out (then f_in is kept across steps) */
  int f_in_valid;            /* f_in = f(t, y) of the current state */
  double h_max;              /* largest step (0: none) */
} stepper;

static void stepper_free(stepper *S) {
  if (S->d) gsl_odeiv2_driver_free(S->d);
  free(S->f_in); free(S->f_out); free(S->y0); free(S->yerr); free(S->zero);
  memset(S, 0, sizeof *S);
}

static int stepper_alloc(stepper *S, gsl_odeiv2_system *sys, const gsl_odeiv2_step_type *T,
                         double h, double atol, double rtol) {
  size_t dim = sys->dimension;
  memset(S, 0, sizeof *S);
  S->d = gsl_odeiv2_driver_alloc_y_new(sys, T, h, atol, rtol);
  S->f_in = malloc(dim * sizeof(double));
  S->f_out = malloc(dim * sizeof(double));
  S->y0 = malloc(dim * sizeof(double));
  S->yerr = malloc(dim * sizeof(double));
  S->zero = calloc(dim, sizeof(double));
  if (!S->d || !S->f_in || !S->f_out || !S->y0 || !S->yerr || !S->zero) {
    stepper_free(S);
    return FIB_ENOMEM;
  }
  int multistep = T == gsl_odeiv2_step_msbdf || T == gsl_odeiv2_step_msadams;
  S->use_in = T->can_use_dydt_in && !multistep;
  S->want_out = S->use_in && T->gives_exact_dydt_out;
  return FIB_SUCCESS;
}

/* Forget the stepper's history (the state is about to jump). */
static void stepper_restart(stepper *S) {
  gsl_odeiv2_step_reset(S->d->s);
  S->f_in_valid = 0;
}

/* One accepted step from *t towards t1 (never past it), the step size *h in
 * and suggested out, as gsl_odeiv2_evolve_apply. */
static int step_once(stepper *S, const gsl_odeiv2_system *sys, double *t, double t1, double *h,
                     double *y) {
  const size_t dim = sys->dimension;
  const double t0 = *t, dt = t1 - t0;
  double h0 = *h;
  gsl_odeiv2_step *s = S->d->s;
  memcpy(S->y0, y, dim * sizeof *y);
  if (S->use_in && !S->f_in_valid) {
    int st = GSL_ODEIV_FN_EVAL(sys, t0, y, S->f_in);
    if (st) return st;
    S->f_in_valid = 1;
  }
  for (;;) {
    if (S->h_max > 0.0 && h0 > S->h_max) h0 = S->h_max;
    int final_step = h0 > dt;
    if (final_step) h0 = dt;
    int st = gsl_odeiv2_step_apply(s, t0, h0, y, S->yerr, S->use_in ? S->f_in : NULL,
                                   S->want_out ? S->f_out : NULL, sys);
    if (st == GSL_EFAULT || st == GSL_EBADFUNC) return st;
    const double h_old = h0; /* the step just taken; the control rewrites h0 */
    int retry = 0;
    if (st != GSL_SUCCESS) {
      h0 *= 0.5;
      retry = 1;
    } else if (gsl_odeiv2_control_hadjust(S->d->c, s, y, S->yerr, S->zero, &h0) == GSL_ODEIV_HADJ_DEC) {
      retry = 1;
      st = GSL_FAILURE;
    }
    if (retry) {
      if (fabs(h0) < fabs(h_old) && t0 + h0 != t0) {
        memcpy(y, S->y0, dim * sizeof *y);
        continue;
      }
      memcpy(y, S->y0, dim * sizeof *y);
      *h = h0;
      return st;
    }
    *t = final_step ? t1 : t0 + h_old;
    if (!final_step) *h = h0;
    if (S->want_out) {
      double *tmp = S->f_in;
      S->f_in = S->f_out;
      S->f_out = tmp;
    } else {
      S->f_in_valid = 0;
    }
    return GSL_SUCCESS;
  }
}

/* Integrate (t0, y0) -> t1 with the event driver into y (dim). */
static int advance(stepper *ed, const gsl_odeiv2_system *sys, double h, double t0,
                   const double *y0, double t1, double *y) {
  memcpy(y, y0, sys->dimension * sizeof *y);
  if (t1 <= t0) return GSL_SUCCESS;
  stepper_restart(ed);
  double t = t0;
  h = fmin(h, t1 - t0);
  while (t < t1) {
    double t_before = t;
    int st = step_once(ed, sys, &t, t1, &h, y);
    if (st != GSL_SUCCESS) return st;
    if (t == t_before) return GSL_FAILURE;
  }
  return GSL_SUCCESS;
}

/* Locate the zero of event k in (ta, tb) by regula falsi with the Illinois
 * modification (Dowell & Jarratt, BIT 11, 168, 1971), each trial point reached by
 * re-integration from the bracket's left end.  On success *t_root and y_root. */
static int locate(ode_work *w, stepper *ed, const gsl_odeiv2_system *sys, double h, size_t k, double ta,
                  const double *ya, double ga, double tb, const double *yb, double gb,
                  double tol, double *t_root, double *y_root) {
  const fib_ode_problem *p = w->p;
  size_t dim = p->dim;
  double tl = ta, gl = ga, tr = tb, gr = gb, tm = tb, tm_old = ta;
  int side = 0;
  memcpy(w->y_lo, ya, dim * sizeof *ya);
  memcpy(y_root, yb, dim * sizeof *yb);
  for (int it = 0; it < 200 && tr - tl > tol; it++) {
    tm = tr - gr * (tr - tl) / (gr - gl);
    double wdt = tr - tl;
    if (!(tm > tl + 1e-3 * wdt && tm < tr - 1e-3 * wdt)) tm = 0.5 * (tl + tr);
    int st = advance(ed, sys, h, tl, w->y_lo, tm, w->y_mid);
    if (st != GSL_SUCCESS) return st;
    p->events(tm, w->y_mid, w->g_tmp, p->ctx);
    double gm = w->g_tmp[k];
    memcpy(y_root, w->y_mid, dim * sizeof *y_root);
    if (gm == 0.0) break;
    if (sign_of(gm) == sign_of(gl)) {
      tl = tm;
      gl = gm;
      memcpy(w->y_lo, w->y_mid, dim * sizeof *y_root);
      if (side == -1) gr *= 0.5;
      side = -1;
    } else {
      tr = tm;
      gr = gm;
      if (side == 1) gl *= 0.5;
      side = 1;
    }
    /* Superlinear convergence: successive estimates this close bound the error. */
    if (fabs(tm - tm_old) < 0.1 * tol) break;
    tm_old = tm;
  }
  *t_root = tm;
  return GSL_SUCCESS;
}

static void free_work(ode_work *w) {
  free(w->fd_f0); free(w->fd_f1); free(w->fd_y);
  free(w->y_prev); free(w->y_lo); free(w->y_mid);
  free(w->g_prev); free(w->g_now); free(w->g_tmp);
  free(w->root_t); free(w->root_y); free(w->root_dir); free(w->root_k); free(w->side);
  free(w->y_out); free(w->fe); free(w->fe2); free(w->hist_y);
}

static void hist_push(ode_work *w, double t, const double *y) {
  size_t dim = w->p->dim;
  w->hist_head = (w->hist_head + 1) % HIST;
  w->hist_t[w->hist_head] = t;
  memcpy(w->hist_y + w->hist_head * dim, y, dim * sizeof *y);
  if (w->hist_n < HIST) w->hist_n++;
}

/* Lagrange interpolant through the last n step ends (the newest is the
 * end of the step being interpolated, the one before its start) at t.  Only
 * values, no slopes: with a stiff stepper the slope at a step end carries the
 * stiff residual |lambda| x (distance from the slow manifold), which h |lambda|
 * >> 1 would amplify in a Hermite interpolant (1e-4 d in bond lengths seen at
 * vm = 1e-6), while the values themselves lie on the manifold to the
 * tolerance.  Error ~ |prod (t - t_i)| max|y''''| / 24. */
static void lagrange(const ode_work *w, size_t n, double t, double *y) {
  size_t dim = w->p->dim;
  memset(y, 0, dim * sizeof *y);
  for (size_t a = 0; a < n; a++) {
    size_t ia = (w->hist_head + HIST - a) % HIST;
    double L = 1.0;
    for (size_t b = 0; b < n; b++) {
      if (b == a) continue;
      size_t ib = (w->hist_head + HIST - b) % HIST;
      L *= (t - w->hist_t[ib]) / (w->hist_t[ia] - w->hist_t[ib]);
    }
    const double *ya = w->hist_y + ia * dim;
    for (size_t i = 0; i < dim; i++) y[i] += L * ya[i];
  }
}

/* The slopes f0 = f(t0, y0), f1 = f(t1, y1) at both ends of the step just
 * taken, for the interpolant.  The Runge-Kutta steppers have both (dydt_in and
 * the exact dydt_out); for the others they are computed, f0 reused from the
 * previous step when that one needed its end slope too. */
static int step_slopes(ode_work *w, stepper *S, double t0, const double *y0, double t1,
                       const double *y1, const double **f0, const double **f1) {
  if (S->want_out) {
    *f0 = S->f_out; /* after the swap in step_once: the step's dydt_in */
    *f1 = S->f_in;
    return GSL_SUCCESS;
  }
  int st;
  if (w->fe_t != t0 && (st = wrap_rhs(t0, y0, w->fe, w)) != GSL_SUCCESS) return st;
  if ((st = wrap_rhs(t1, y1, w->fe2, w)) != GSL_SUCCESS) return st;
  double *tmp = w->fe;
  w->fe = w->fe2;
  w->fe2 = tmp;
  w->fe_t = t1;
  *f0 = w->fe2;
  *f1 = w->fe;
  return GSL_SUCCESS;
}

/* Cubic Hermite interpolant of the step (t0, y0, f0) -> (t1, y1, f1) at t:
 * exact for cubics, error at most h^4 max|d4y/dt4| / 384 (h = t1 - t0). */
static void hermite(size_t dim, double t0, const double *y0, const double *f0, double t1,
                    const double *y1, const double *f1, double t, double *y) {
  double h = t1 - t0, s = (t - t0) / h, r = 1.0 - s;
  double h00 = (1.0 + 2.0 * s) * r * r, h10 = s * r * r * h;
  double h01 = s * s * (3.0 - 2.0 * s), h11 = -s * s * r * h;
  for (size_t i = 0; i < dim; i++) y[i] = h00 * y0[i] + h10 * f0[i] + h01 * y1[i] + h11 * f1[i];
}

/* Output times inside the step just taken (interpolated output). */
typedef struct out_clock {
  const fib_ode_opts *o;
  const fib_ode_hooks *hk;
  unsigned long k;   /* index of the next output time */
  double t_next;     /* the next output time t0 + k dt_out (or t_end) */
  int slopes;        /* f0, f1 of this step are known */
  int by_values;     /* interpolate through past values (implicit steppers), not Hermite */
  const double *f0, *f1;
} out_clock;

/* The state at t inside the step (t_prev, y_prev) -> (t1, y1) into w->y_out.
 * Explicit steppers: the cubic Hermite interpolant (their steps are short,
 * set by accuracy or stability).  Implicit steppers: the polynomial through
 * the last q + 1 step ends, q = min(the order the stepper reports after the
 * step, HIST - 1): of BDF's order but not its Nordsieck polynomial, which
 * msbdf rescales on step changes (Byrne & Hindmarsh, ACM TOMS 1, 71, 1975). */
static int output_state(out_clock *c, ode_work *w, stepper *S, double t_prev, double t1,
                        const double *y1, double t) {
  if (c->by_values) {
    size_t q = gsl_odeiv2_step_order(S->d->s);
    if (q < 1) q = 1;
    size_t n = q + 1 < w->hist_n ? q + 1 : w->hist_n;
    if (n > HIST) n = HIST;
    lagrange(w, n, t, w->y_out);
    return GSL_SUCCESS;
  }
  if (!c->slopes) {
    int st = step_slopes(w, S, t_prev, w->y_prev, t1, y1, &c->f0, &c->f1);
    if (st != GSL_SUCCESS) return st;
    c->slopes = 1;
  }
  hermite(w->p->dim, t_prev, w->y_prev, c->f0, t1, y1, c->f1, t, w->y_out);
  return GSL_SUCCESS;
}

/* Deliver the output times t_next < t_lim (<= when incl) of the step
 * (t_prev, y_prev) -> (t, y): interpolated inside, y itself at t.  Returns an
 * end code (FIB_END_NONE to go on); *t_out is the time of the last frame delivered. */
static int emit_outputs(out_clock *c, ode_work *w, stepper *S, double t_prev, double t,
                        const double *y, double t_lim, int incl, double *t_out, char *det, size_t dlen) {
  const fib_ode_opts *o = c->o;
  int end = FIB_END_NONE;
  while (end == FIB_END_NONE && (c->t_next < t_lim || (incl && c->t_next == t_lim))) {
    const double *yo = y;
    if (c->t_next < t) {
      int st = output_state(c, w, S, t_prev, t, y, c->t_next);
      /* only the slopes can fail (an RHS call at the accepted end y, which
       * msadams had not evaluated): the run ends there, at t */
      if (st != GSL_SUCCESS) return end_of_gsl(st, t, det, dlen);
      yo = w->y_out;
    }
    if (c->hk && c->hk->on_output) end = c->hk->on_output(c->t_next, yo, c->hk->ctx);
    *t_out = c->t_next;
    if (c->t_next >= o->t_end && end == FIB_END_NONE) {
      snprintf(det, dlen, "reached t_end = %.9g", o->t_end);
      end = FIB_END_T_END;
    }
    c->k++;
    c->t_next = fmin(o->t0 + (double)c->k * o->dt_out, o->t_end);
  }
  return end;
}

int fib_ode_run(const fib_ode_problem *p, const fib_ode_opts *o, const fib_ode_hooks *hk,
                double *y, fib_ode_result *res, char *msg, size_t len) {
  memset(res, 0, sizeof *res);
  res->end = FIB_END_NONE;
  res->t = o->t0;
  const gsl_odeiv2_step_type *T = fib_ode_stepper(o->stepper);
  if (!T) return fib_error_raise(FIB_ENAME, msg, len, "unknown stepper \"%s\"", o->stepper ? o->stepper : "");
  if (!p || !p->rhs || p->dim == 0 || !(o->t_end > o->t0) || !(o->dt_out > 0.0) ||
      !(o->rtol > 0.0) || !(o->atol > 0.0) || (p->n_events && !p->events))
    return fib_error_raise(FIB_EINVAL, msg, len, "invalid ODE problem or options");
  const fib_ode_resume *rs = o->resume;
  if (rs && (!(rs->t >= o->t0 && rs->t < o->t_end) || !(rs->h > 0.0) || !isfinite(rs->h) ||
             (p->n_events && !rs->side)))
    return fib_error_raise(FIB_EINVAL, msg, len, "invalid resume point (t = %g, h = %g, t_end = %g)",
                           rs->t, rs->h, o->t_end);
  gsl_set_error_handler_off(); /* the default handler aborts (ecosystem.md 1.6) */

  size_t dim = p->dim, ne = p->n_events;
  ode_work w;
  memset(&w, 0, sizeof w);
  w.p = p;
  w.interrupt = o->interrupt;
  w.fd_f0 = malloc(dim * sizeof(double));
  w.fd_f1 = malloc(dim * sizeof(double));
  w.fd_y = malloc(dim * sizeof(double));
  w.y_prev = malloc(dim * sizeof(double));
  w.y_lo = malloc(dim * sizeof(double));
  w.y_mid = malloc(dim * sizeof(double));
  size_t nev = ne ? ne : 1;
  w.g_prev = malloc(nev * sizeof(double));
  w.g_now = malloc(nev * sizeof(double));
  w.g_tmp = malloc(nev * sizeof(double));
  w.root_t = malloc(nev * sizeof(double));
  w.root_y = malloc(nev * dim * sizeof(double));
  w.root_dir = malloc(nev * sizeof(int));
  w.root_k = malloc(nev * sizeof(size_t));
  w.side = calloc(nev, sizeof(int));
  w.y_out = malloc(dim * sizeof(double));
  w.fe = malloc(dim * sizeof(double));
  w.fe2 = malloc(dim * sizeof(double));
  w.fe_t = NAN;
  w.hist_y = malloc(HIST * dim * sizeof(double));
  gsl_odeiv2_system sys = {wrap_rhs, wrap_jac, dim, &w};
  double span = fmin(o->dt_out, o->t_end - o->t0);
  double h = rs ? rs->h : o->h0 > 0.0 ? o->h0 : 1e-3 * span;
  stepper d, ed;
  int d_ok = stepper_alloc(&d, &sys, T, h, o->atol, o->rtol) == FIB_SUCCESS;
  int need_ed = ne != 0;
  int ed_ok = !need_ed || stepper_alloc(&ed, &sys, T, h, o->atol, o->rtol) == FIB_SUCCESS;
  if (!need_ed) memset(&ed, 0, sizeof ed);
  /* Steps of at most dt_out with interpolated output: the checks at step
   * ends (on_step: walls, overlaps) keep the resolution they have when steps
   * land on output times, and the cubic interpolant never spans more than
   * one output interval.  On the default scene this also cuts the error of
   * the first tumbling time of msbdf 1.7-6.5-fold at rtol 1e-5 ... 1e-9 for
   * -3 ... +5 % RHS calls (e.g. 6.3e-6 -> 2.4e-6 at 1e-7; measured with and
   * without the cap, AMD EPYC VM, 2026-12-17): long steps in the aligned
   * phases are where BDF's error, amplified by the flip, comes from. */
  int interp = o->interpolate && T != gsl_odeiv2_step_rk8pd && T != gsl_odeiv2_step_bsimp;
  if (d_ok && interp) d.h_max = o->dt_out;
  if (!w.fd_f0 || !w.fd_f1 || !w.fd_y || !w.y_prev || !w.y_lo || !w.y_mid || !w.g_prev ||
      !w.g_now || !w.g_tmp || !w.root_t || !w.root_y || !w.root_dir || !w.root_k || !w.side || !w.y_out || !w.fe || !w.fe2 || !w.hist_y || !d_ok ||
      !ed_ok) {
    free_work(&w);
    stepper_free(&d);
    stepper_free(&ed);
    return fib_error_raise(FIB_ENOMEM, msg, len, "out of memory for the integrator (dim %zu)", dim);
  }

  double tol_ev = o->event_tol > 0.0 ? o->event_tol : 1e-7;
  double wall0 = now_s(CLOCK_MONOTONIC), cpu0 = (double)clock() / CLOCKS_PER_SEC;
  double t = rs ? rs->t : o->t0;
  int end = FIB_END_NONE;
  char *det = res->detail;
  size_t dlen = sizeof res->detail;
  out_clock oclk = {o, hk, 1, fmin(o->t0 + o->dt_out, o->t_end), 0, fib_ode_stepper_implicit(o->stepper),
                    NULL, NULL};
  if (rs) {
    /* The first output time after t, computed as an uninterrupted run does. */
    unsigned long k = (unsigned long)floor((t - o->t0) / o->dt_out);
    while (k > 1 && o->t0 + (double)(k - 1) * o->dt_out > t) k--;
    if (k < 1) k = 1;
    while (o->t0 + (double)k * o->dt_out <= t) k++;
    oclk.k = k;
    oclk.t_next = fmin(o->t0 + (double)k * o->dt_out, o->t_end);
    res->n_steps = rs->n_steps;
  }
  hist_push(&w, t, y);
  unsigned tiny_steps = 0;
  /* Time of the last frame delivered: the final state is a frame unless it is
   * that one (a run that ends where it stood, after a non-finite step rolled
   * back or an event at the step's start, must not repeat it). */
  double t_out = t;

  if (ne) {
    p->events(t, y, w.g_prev, p->ctx);
    for (size_t k = 0; k < ne; k++) w.side[k] = rs ? rs->side[k] : sign_of(w.g_prev[k]);
  }
  /* A resumed integration's state is the stopped run's last frame already. */
  if (!rs && hk && hk->on_output) end = hk->on_output(t, y, hk->ctx);

  while (end == FIB_END_NONE) {
    if (o->interrupt && *o->interrupt) {
      snprintf(det, dlen, "interrupted by a signal at t = %.9g", t);
      end = FIB_END_INTERRUPTED;
      break;
    }
    if (o->max_steps && res->n_steps >= o->max_steps) {
      snprintf(det, dlen, "step budget run.max_steps = %lu used up at t = %.9g", o->max_steps, t);
      end = FIB_END_MAX_STEPS;
      break;
    }
    if (o->max_wall_s > 0.0 && now_s(CLOCK_MONOTONIC) - wall0 > o->max_wall_s) {
      snprintf(det, dlen, "wall-clock budget run.max_wall_s = %g s used up at t = %.9g", o->max_wall_s, t);
      end = FIB_END_WALL_CLOCK;
      break;
    }
    double t_prev = t, h_try = h;
    memcpy(w.y_prev, y, dim * sizeof *y);
    /* Interpolated output steps to t_end, never shortened to land on an output
     * time but never longer than dt_out (d.h_max). */
    double t_target = interp ? o->t_end : oclk.t_next;
    int clipped = h_try > t_target - t;
    if (!tiny_steps) w.barrier = 0;
    int st = step_once(&d, &sys, &t, t_target, &h, y);
    oclk.slopes = 0;
    if (st == GSL_SUCCESS && interp && oclk.by_values) hist_push(&w, t, y); /* read by lagrange only */
    if (st != GSL_SUCCESS) {
      /* evolve leaves t, y at the last good state */
      end = end_of_gsl(st, t, det, dlen);
      break;
    }
    res->n_steps++;
    /* Steps at the resolution of t make no progress; against an RHS barrier
     * this is how the barrier ends the run (ecosystem.md 1.5). */
    if (t - t_prev <= 1e-13 * fmax(fabs(t), span)) tiny_steps++;
    else tiny_steps = 0;
    if (tiny_steps >= 50) {
      end = w.barrier ? w.barrier : FIB_END_STEP_UNDERFLOW;
      snprintf(det, dlen, "%s at t = %.9g: the step size fell to the resolution of t",
               w.barrier ? "the state became inadmissible" : "no progress", t);
      break;
    }
    /* A step shortened to land on an output time says nothing about the
     * natural step size: keep the longer suggestion (only if it did land there;
     * a step shrunk by failures must keep its smaller size). */
    if (clipped && t == t_target && h < h_try) h = h_try;
    int finite = 1;
    for (size_t i = 0; i < dim; i++) finite &= isfinite(y[i]);
    if (!finite) {
      memcpy(y, w.y_prev, dim * sizeof *y);
      t = t_prev;
      snprintf(det, dlen, "the state became non-finite in the step from t = %.9g", t_prev);
      end = FIB_END_NON_FINITE;
      break;
    }
    if (ne) {
      p->events(t, y, w.g_now, p->ctx);
      size_t nr = 0;
      for (size_t k = 0; k < ne; k++) {
        /* An event is a change of side: g = 0 (no side) in between does not
         * count twice, and g that stays 0 never counts (hysteresis on the last
         * non-zero sign). */
        int sp = sign_of(w.g_prev[k]), sn = sign_of(w.g_now[k]);
        if (sn != 0 && w.side[k] == 0) w.side[k] = sn;
        if (sn == 0 || w.side[k] == 0 || sn == w.side[k]) continue;
        double tr;
        if (sp == 0) {
          /* it left the zero band on the other side within this step: the
           * crossing is where it was last at zero, the step's start */
          tr = t_prev;
          memcpy(w.root_y + nr * dim, w.y_prev, dim * sizeof *y);
        } else {
          int ls = locate(&w, &ed, &sys, h, k, t_prev, w.y_prev, w.g_prev[k], t, y, w.g_now[k], tol_ev, &tr,
                          w.root_y + nr * dim);
          if (ls != GSL_SUCCESS) {
            end = end_of_gsl(ls, t_prev, det, dlen);
            break;
          }
        }
        w.root_t[nr] = tr;
        w.root_dir[nr] = sn > 0 ? 1 : -1;
        w.root_k[nr] = k;
        w.side[k] = sn;
        nr++;
      }
      if (end != FIB_END_NONE) break;
      /* Deliver the roots of this step in time order (insertion sort: few). */
      for (size_t a = 0; a < nr; a++) {
        size_t best = a;
        for (size_t b = a + 1; b < nr; b++)
          if (w.root_t[b] < w.root_t[best]) best = b;
        if (best != a) {
          double tt = w.root_t[a]; w.root_t[a] = w.root_t[best]; w.root_t[best] = tt;
          int dd = w.root_dir[a]; w.root_dir[a] = w.root_dir[best]; w.root_dir[best] = dd;
          size_t kk = w.root_k[a]; w.root_k[a] = w.root_k[best]; w.root_k[best] = kk;
          for (size_t i = 0; i < dim; i++) {
            double v = w.root_y[a * dim + i];
            w.root_y[a * dim + i] = w.root_y[best * dim + i];
            w.root_y[best * dim + i] = v;
          }
        }
        /* Interpolated outputs before the event come first. */
        int e = emit_outputs(&oclk, &w, &d, t_prev, t, y, w.root_t[a], 0, &t_out, det, dlen);
        if (e != FIB_END_NONE) {
          end = e;
          break;
        }
        if (hk && hk->on_event) {
          e = hk->on_event(w.root_k[a], w.root_dir[a], w.root_t[a], w.root_y + a * dim, hk->ctx);
          if (e != FIB_END_NONE) {
            /* The run ends at the event itself. */
            end = e;
            t = w.root_t[a];
            memcpy(y, w.root_y + a * dim, dim * sizeof *y);
            break;
          }
        }
      }
      memcpy(w.g_prev, w.g_now, ne * sizeof *w.g_now);
      if (end != FIB_END_NONE) break;
    }
    end = emit_outputs(&oclk, &w, &d, t_prev, t, y, t, 0, &t_out, det, dlen);
    if (end != FIB_END_NONE) break;
    if (hk && hk->on_step) {
      end = hk->on_step(t, y, hk->ctx, det, dlen);
      if (end != FIB_END_NONE) break;
    }
    end = emit_outputs(&oclk, &w, &d, t_prev, t, y, t, 1, &t_out, det, dlen);
  }
  if (w.interrupted) {
    end = FIB_END_INTERRUPTED;
    snprintf(det, dlen, "interrupted by a signal at t = %.9g", t);
  }
  /* The final state is always an output frame. */
  if (t > t_out && hk && hk->on_output) hk->on_output(t, y, hk->ctx);

  if (o->side_out)
    for (size_t k = 0; k < ne; k++) o->side_out[k] = w.side[k];
  res->end = end;
  res->t = t;
  res->h = h;
  res->n_rhs = w.n_rhs;
  res->n_jac = w.n_jac;
  res->wall_s = now_s(CLOCK_MONOTONIC) - wall0;
  res->cpu_s = (double)clock() / CLOCKS_PER_SEC - cpu0;
  stepper_free(&d);
  stepper_free(&ed);
  free_work(&w);
  return FIB_SUCCESS;
}
