/* fib_ode.h -- adaptive integration with GSL odeiv2, events and budgets.
 *
 * A thin, generic layer over gsl_odeiv2 (GSL 2.7 manual, "Ordinary
 * Differential Equations"): it advances y' = f(t, y) step by step with any GSL
 * stepper chosen by name, delivers the state at every output time (landing on
 * it, or interpolating inside a step: fib_ode_opts.interpolate), locates the zeros
 * of user event functions g_k(t, y) inside steps (regula falsi, Illinois
 * variant, on re-integrations from the saved state before the step, with a
 * second driver so the main stepper's history stays intact), enforces step,
 * wall-clock and interrupt budgets, and turns every failure into an end code
 * (FIB_END_*, fib_status.h) instead of a crash.  GSL's error handler must be off
 * (fib_ode_run turns it off).  Implicit steppers always get a Jacobian: the
 * problem's, or forward differences (dim + 1 RHS calls) with step
 * sqrt(eps) max(1, |y_j|).
 *
 * fib_ode_run allocates its workspaces once at the start; the right-hand side
 * and Jacobian are called on caller-sized arrays and should not allocate.
 */
#ifndef FIB_ODE_H
#define FIB_ODE_H

#include <signal.h>
#include <stddef.h>
#include <gsl/gsl_odeiv2.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The ODE.  Callbacks return 0 on success; > 0 when the state is not allowed,
 * the value being the end code (FIB_END_*, e.g. FIB_END_NON_FINITE) to report
 * if the integrator cannot get past it by retrying smaller steps (the barrier
 * pattern of ecosystem.md 1.5); < 0 on a fatal error (ends as solver-failure). */
typedef struct fib_ode_problem {
  size_t dim;
  int (*rhs)(double t, const double *y, double *f, void *ctx);
  /* Row-major J[i*dim + j] = df_i/dy_j.  NULL: forward differences. */
  int (*jac)(double t, const double *y, double *J, void *ctx);
  size_t n_events;                         /* number of event functions */
  /* Events are changes of side of g_k (last non-zero sign); g_k = 0 counts
   * as no side, so a function that stays at 0 never fires and one that
   * touches 0 and returns does not fire. */
  void (*events)(double t, const double *y, double *g, void *ctx); /* g[n_events] */
  void *ctx;
  int autonomous;                          /* 1: f does not depend on t (df/dt = 0 for bsimp) */
} fib_ode_problem;

/* Hooks: each returns 0 to go on or an end code (> 0, FIB_END_*) to stop. */
typedef struct fib_ode_hooks {
  /* At t0 and at every output time t0 + k dt_out (and at the final t). */
  int (*on_output)(double t, const double *y, void *ctx);
  /* At each located zero of event k; dir = +1 (g rises) or -1. */
  int (*on_event)(size_t k, int dir, double t, const double *y, void *ctx);
  /* After each accepted step; may fill detail[0..len) when it stops. */
  int (*on_step)(double t, const double *y, void *ctx, char *detail, size_t len);
  void *ctx;
} fib_ode_hooks;

typedef struct fib_ode_opts {
  const char *stepper;     /* GSL name: rk2 rk4 rkf45 rkck rk8pd rk1imp rk2imp rk4imp bsimp msadams msbdf */
  double rtol, atol;       /* gsl_odeiv2_control_y_new(atol, rtol) */
  double t0, t_end, dt_out;
  double h0;               /* first trial step (0: dt_out/100) */
  unsigned long max_steps; /* 0: none */
  double max_wall_s;       /* 0: none */
  double event_tol;        /* absolute time tolerance of event location (0: 1e-7) */
  volatile sig_atomic_t *interrupt; /* non-zero stops with FIB_END_INTERRUPTED; may be NULL */
  /* 0: every output time is the end of a step (steps are shortened to land on
   * it).  1: steps are never shortened for outputs, only capped at dt_out, and
   * the state at an output time inside a step is interpolated: explicit
   * steppers (and msadams) by the cubic Hermite interpolant through the step's
   * ends and slopes (free for the Runge-Kutta steppers, two RHS calls at most
   * per step holding an output for msadams); implicit ones by the polynomial
   * through the last q + 1 step ends, q = the order the stepper reports (<= 5),
   * values only, since slopes of a stiff
   * problem carry |lambda| x the distance from the slow manifold.  rk8pd and
   * bsimp, whose orders and steps no such interpolant matches, land on output
   * times either way.  Events and the final state are never interpolated. */
  int interpolate;
  /* NULL: start at t0 with the first frame there.  Else go on with an
   * integration that stopped at resume->t (t0 <= t < t_end) in state y: no
   * frame at the start, outputs stay at t0 + k dt_out (the first one after t),
   * the first trial step is resume->h, the event functions keep the sides
   * they had (so a zero just located is not counted again) and accepted steps
   * count on from resume->n_steps (also against max_steps).  The stepper's
   * own history starts afresh: a one-step stepper (the Runge-Kutta ones)
   * resumed at the end of a step goes on exactly as without the stop;
   * multistep steppers (msbdf, msadams) restart at order 1, and the
   * value-only interpolant of the implicit steppers has one point to start
   * from. */
  const struct fib_ode_resume *resume;
  /* NULL, or [n_events]: receives on return each event function's last
   * non-zero sign (0: none yet), what fib_ode_resume.side takes. */
  int *side_out;
} fib_ode_opts;

/* Where a stopped integration goes on from (fib_ode_opts.resume). */
typedef struct fib_ode_resume {
  double t;              /* time of the state handed to fib_ode_run */
  double h;              /* first trial step (> 0): fib_ode_result.h of the stopped run */
  unsigned long n_steps; /* accepted steps before */
  const int *side;       /* [n_events] last non-zero sign of each event function */
} fib_ode_resume;

typedef struct fib_ode_result {
  int end;                 /* FIB_END_* */
  char detail[256];        /* words: what happened, where, when */
  double t;                /* time reached */
  unsigned long n_steps, n_rhs, n_jac; /* accepted steps, RHS and Jacobian calls (all drivers) */
  double cpu_s, wall_s;
  double h;                /* the step the main stepper would try next (fib_ode_resume.h) */
} fib_ode_result;

/* The GSL stepper type of a name, or NULL. */
const gsl_odeiv2_step_type *fib_ode_stepper(const char *name);

/* NULL-terminated list of the stepper names fib_ode_stepper knows. */
extern const char *const fib_ode_stepper_names[];

/* 1 if the stepper needs a Jacobian (rk1imp rk2imp rk4imp bsimp msbdf). */
int fib_ode_stepper_implicit(const char *name);

/* Integrate from o->t0 to o->t_end, y[dim] in/out.  Returns FIB_SUCCESS when the
 * run ended with an end code in res (any of FIB_END_*), FIB_ENAME for an unknown
 * stepper, FIB_EINVAL for bad options, FIB_ENOMEM.  Allocates its workspaces on
 * entry and frees them on return. */
int fib_ode_run(const fib_ode_problem *p, const fib_ode_opts *o, const fib_ode_hooks *h,
                double *y, fib_ode_result *res, char *msg, size_t len);

#ifdef __cplusplus
}
#endif

#endif
