/* run.c -- one simulation: scene -> forces + rung -> ODE -> diagnostics -> sink
 * (fib_run.h).  Everything is allocated in fib_run_alloc; the right-hand side
 * only reads the run's workspaces. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* OpenBLAS's thread control (its cblas.h clashes with GSL's declarations). */
extern void openblas_set_num_threads(int n);
#include <string.h>
#include <unistd.h> /* sysconf */
#include <lapacke.h>
#include "fib_run.h"
#include "fib_diag.h"
#include "fib_ode.h"
#include "fib_status.h"

/* Beads up to which a superposed-wall run checks its mobility's definiteness
 * (a dense 3B x 3B copy: 26 MB at 600). */
#define PD_CHECK_MAX_BEADS 600
/* Accepted steps at least between two definiteness checks: a check (assembly +
 * Cholesky, 21 us at 20 beads) once per output interval alone cost 10 % of the
 * default scene's CPU time (592 checks); the step-size control bounds how far
 * the beads move in 64 steps (1/10 of a tumble in the default scene). */
#define PD_CHECK_STEPS 64

/* Running least-squares sums for the lag_rate slope (no storage of samples). */
typedef struct lsq { double n, sx, sy, sxx, sxy, x0; } lsq;

struct fib_run {
  fib_scene *scene;
  size_t B, nf, dim;
  int planar;       /* state holds (x, z) per bead only (doc/model.md: model only what the scene needs) */
  size_t nq;        /* offset of the path integrals in the state: 2B or 3B */
  double *r3, *u3;  /* [3B] full positions and velocities for the RHS of a planar state */
  double *r3h;      /* [3B] full lab-frame positions for the hooks (never used by the RHS) */
  double cx;        /* speed of the co-moving frame along x (see lab_positions) */
  double *qlab;     /* [nf] path integrals in the lab frame, for the hooks */
  int jac_frozen;   /* run.jacobian = frozen and an implicit stepper */
  double *Mden, *K, *JJ; /* [9B^2] mobility, force Jacobian, their product (frozen Jacobian) */
  double *Mpd;      /* [9B^2] the definiteness check's copy of M (superposed walls only), or NULL */
  double t_pd;      /* time of the next definiteness check */
  unsigned long steps_pd; /* ... and its first step count */
  fib_fiber *fib;   /* [nf] elastic parameters */
  size_t *first;    /* [nf] first global bead */
  fib_flow flow;
  fib_mobility *mob;
  double *F;        /* [3B] forces */
  double *obs;      /* [FIB_OBS_COUNT nf] at the current output */
  double *obs_ev;   /* [FIB_OBS_COUNT nf] at an event */
  double *xM0;      /* [nf] */
  fib_fiber_result *fr; /* [nf] */
  size_t *cap;      /* [nf] capacity of the flip arrays */
  size_t *n_flips;  /* [nf] flips so far, the progress hook's copy */
  lsq *lag;         /* [nf] */
  fib_run_summary sum;
  fib_run_state state; /* where the run stopped (arrays below; xM0 and fr shared) */
  double *st_y, *st_lag; /* [dim], [6 nf] */
  int *side;        /* [nf] event sides at the end (fib_ode_opts.side_out) */
  fib_run_state *resume; /* set by fib_run_resume, else NULL */
  const fib_run_hooks *hooks;
  unsigned long steps;
  int io_failed;
  char *msg;
  size_t msg_len;
};

static void centroid(const fib_run *run, size_t f, const double *r, double c[3]);

const fib_mobility *fib_run_mobility(const fib_run *run) { return run->mob; }
size_t fib_run_dim(const fib_run *run) { return run->dim; }
const fib_run_summary *fib_run_get_summary(const fib_run *run) { return &run->sum; }

void fib_run_free(fib_run *run) {
  if (!run) return;
  if (run->fr)
    for (size_t f = 0; f < run->nf; f++) {
      free(run->fr[f].flips);
      free(run->fr[f].z_mid_flip);
      free(run->fr[f].tau);
      free(run->fr[f].dz_mid);
    }
  free(run->fr);
  free(run->cap);
  free(run->n_flips);
  free(run->lag);
  free(run->fib);
  free(run->first);
  free(run->F);
  free(run->r3);
  free(run->u3);
  free(run->r3h);
  free(run->qlab);
  free(run->Mden);
  free(run->Mpd);
  free(run->K);
  free(run->JJ);
  free(run->obs);
  free(run->obs_ev);
  free(run->xM0);
  free(run->st_y);
  free(run->st_lag);
  free(run->side);
  fib_run_state_free(run->resume);
  fib_mobility_free(run->mob);
  fib_scene_free(run->scene);
  free(run);
}

/* Runs refused up front (issue 12): more than FIB_RUN_FRAMES_MAX output
 * frames, or an estimated memory beyond the machine's physical memory.  The
 * estimate counts the dense dim x dim matrices of doubles the run holds at
 * this N: for an implicit stepper GSL's Jacobian and its factorised Newton
 * matrix (msbdf keeps two more), plus the frozen Jacobian's mobility, force
 * Jacobian and product; none for an explicit stepper on a matrix-free
 * rung; on top, the rung's own workspace at this N (its work_size: the rung
 * knows what it holds, e.g. lub's dense force-torque system). */
static int refuse_beyond_limits(const fib_scene *s, char *msg, size_t len) {
  double frames = s->dt_out > 0.0 ? floor(s->t_end / s->dt_out) + 1.0 : INFINITY;
  if (!(frames <= FIB_RUN_FRAMES_MAX))
    return fib_error_raise(FIB_ERANGE, msg, len,
                           "run.dt_out = %g: run.t_end / run.dt_out + 1 = %.8g output frames, more than "
                           "%.0e (raise run.dt_out)",
                           s->dt_out, frames, (double)FIB_RUN_FRAMES_MAX);
  double dim = 3.0 * (double)fib_scene_beads(s) + (double)s->n_fibers;
  int implicit = fib_ode_stepper_implicit(s->stepper);
  int matrices = implicit ? (strcmp(s->stepper, "msbdf") == 0 ? 4 : 2) : 0;
  if (implicit && strcmp(s->jacobian, "frozen") == 0) matrices += 3;
  const fib_mobility_type *T = fib_mobility_lookup(s->rung_resolved);
  double rung_bytes = T && T->work_size ? (double)T->work_size(fib_scene_beads(s)) : 0.0;
  double bytes = (double)matrices * dim * dim * (double)sizeof(double) + rung_bytes;
  long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  double phys = pages > 0 && page > 0 ? (double)pages * (double)page : INFINITY;
  if (bytes > phys)
    return fib_error_raise(FIB_ERANGE, msg, len,
                           "%zu beads: the run needs an estimated %.3g GB (%d dense %.0f x %.0f "
                           "matrices for run.stepper = %s, %.3g GB of workspace for model.rung = %s), "
                           "more than this machine's %.3g GB of memory",
                           fib_scene_beads(s), bytes / 1e9, matrices, dim, dim, s->stepper,
                           rung_bytes / 1e9, s->rung_resolved, phys / 1e9);
  return FIB_SUCCESS;
}

fib_run *fib_run_alloc(const fib_scene *s, int *status, char *msg, size_t len) {
  int st = s ? refuse_beyond_limits(s, msg, len) : FIB_SUCCESS;
  if (st) {
    if (status) *status = st;
    return NULL;
  }
  st = FIB_ENOMEM;
  fib_run *run = calloc(1, sizeof *run);
  if (!run) goto fail;
  run->scene = fib_scene_clone(s);
  if (!run->scene) goto fail;
  s = run->scene;
  run->nf = s->n_fibers;
  run->B = fib_scene_beads(s);
  run->planar = fib_scene_is_planar(s) && strcmp(s->planar, "auto") == 0;
  run->nq = (run->planar ? 2 : 3) * run->B;
  run->dim = run->nq + run->nf;
  /* The scene's flow and rung, its own keys and threads (fib_scene_mobility). */
  run->mob = fib_scene_mobility(s, &st, msg, len);
  if (!run->mob) goto fail_quiet;
  const fib_mobility_type *T = run->mob->type;
  run->flow = run->mob->flow;
  run->fib = calloc(run->nf, sizeof *run->fib);
  run->first = calloc(run->nf, sizeof *run->first);
  run->F = calloc(3 * run->B, sizeof *run->F);
  run->r3 = calloc(3 * run->B, sizeof *run->r3);
  run->u3 = calloc(3 * run->B, sizeof *run->u3);
  run->r3h = calloc(3 * run->B, sizeof *run->r3h);
  run->qlab = calloc(run->nf, sizeof *run->qlab);
  run->obs = calloc(FIB_OBS_COUNT * run->nf, sizeof *run->obs);
  run->obs_ev = calloc(FIB_OBS_COUNT * run->nf, sizeof *run->obs_ev);
  run->xM0 = calloc(run->nf, sizeof *run->xM0);
  run->fr = calloc(run->nf, sizeof *run->fr);
  run->cap = calloc(run->nf, sizeof *run->cap);
  run->n_flips = calloc(run->nf, sizeof *run->n_flips);
  run->lag = calloc(run->nf, sizeof *run->lag);
  run->st_y = calloc(run->dim, sizeof *run->st_y);
  run->st_lag = calloc(6 * run->nf, sizeof *run->st_lag);
  run->side = calloc(run->nf, sizeof *run->side);
  /* One thread policy: OpenBLAS (the implicit steppers' dense algebra) gets the
   * pair passes' count unless the user set its own variable. */
  if (run->mob && !getenv("OPENBLAS_NUM_THREADS")) openblas_set_num_threads(fib_mobility_threads(run->mob));
  run->jac_frozen = fib_ode_stepper_implicit(s->stepper) && strcmp(s->jacobian, "frozen") == 0;
  if (run->jac_frozen) {
    size_t d3 = 3 * run->B;
    run->Mden = malloc(d3 * d3 * sizeof *run->Mden);
    run->K = malloc(d3 * d3 * sizeof *run->K);
    run->JJ = malloc(d3 * d3 * sizeof *run->JJ);
    if (!run->Mden || !run->K || !run->JJ) goto fail;
  }
  /* Superposed single-wall images (rpy-wall2) can lose definiteness in many
   * arrangements (doc/accuracy.md "Narrow channels"): check the mobility at the
   * first step and then at most once per output interval and PD_CHECK_STEPS
   * steps (check_definite), up to PD_CHECK_MAX_BEADS beads (its dense copy).
   * rpy-slit (also both walls) keeps the check as a guard of its table and
   * its clamp near the walls (1 % of its default-scene CPU time). */
  run->t_pd = -INFINITY;
  run->steps_pd = 0;
  if ((T->caps & FIB_MOB_WALL1) && (T->caps & FIB_MOB_WALL2) && run->B <= PD_CHECK_MAX_BEADS) {
    run->Mpd = malloc(9 * run->B * run->B * sizeof *run->Mpd);
    if (!run->Mpd) goto fail;
  }
  if (!run->fib || !run->first || !run->F || !run->r3 || !run->u3 || !run->r3h || !run->qlab || !run->obs || !run->obs_ev || !run->xM0 || !run->fr ||
      !run->cap || !run->n_flips || !run->lag || !run->mob || !run->st_y || !run->st_lag || !run->side)
    goto fail;
  for (size_t f = 0; f < run->nf; f++) {
    const fib_fiber_spec *sp = &s->fiber[f];
    run->fib[f].n = (size_t)sp->N;
    run->fib[f].k = sp->k;
    run->fib[f].l0 = sp->l0;
    run->fib[f].A_bend = sp->A_bend;
    run->first[f] = fib_scene_first_bead(s, f);
  }
  /* The co-moving frame: the mean ambient speed at the fibers' initial centres. */
  fib_scene_initial_positions(s, run->r3h);
  run->cx = 0.0;
  for (size_t f = 0; f < run->nf; f++) {
    double c[3], v[3];
    centroid(run, f, run->r3h, c);
    fib_flow_eval(&run->flow, c, v, NULL, NULL);
    run->cx += v[0] / (double)run->nf;
  }
  return run;
fail:
  st = fib_error_raise(FIB_ENOMEM, msg, len, "out of memory preparing the run");
fail_quiet:
  fib_run_free(run);
  if (status) *status = st;
  return NULL;
}

int fib_run_planar(const fib_run *run) { return run->planar; }

fib_run_state *fib_run_state_alloc(size_t dim, size_t n_fibers, const size_t *n_flips_max) {
  fib_run_state *st = calloc(1, sizeof *st);
  if (!st) return NULL;
  st->owned = 1;
  st->dim = dim;
  st->n_fibers = n_fibers;
  st->y = calloc(dim ? dim : 1, sizeof *st->y);
  st->xM0 = calloc(n_fibers ? n_fibers : 1, sizeof *st->xM0);
  st->side = calloc(n_fibers ? n_fibers : 1, sizeof *st->side);
  st->lag_fit = calloc(6 * (n_fibers ? n_fibers : 1), sizeof *st->lag_fit);
  st->fiber = calloc(n_fibers ? n_fibers : 1, sizeof *st->fiber);
  int ok = st->y && st->xM0 && st->side && st->lag_fit && st->fiber;
  for (size_t f = 0; ok && f < n_fibers; f++) {
    size_t m = n_flips_max ? n_flips_max[f] : 0;
    st->fiber[f].flips = calloc(m ? m : 1, sizeof(double));
    st->fiber[f].z_mid_flip = calloc(m ? m : 1, sizeof(double));
    ok = st->fiber[f].flips && st->fiber[f].z_mid_flip;
  }
  if (!ok) {
    fib_run_state_free(st);
    return NULL;
  }
  return st;
}

void fib_run_state_free(fib_run_state *st) {
  if (!st || !st->owned) return;
  if (st->fiber)
    for (size_t f = 0; f < st->n_fibers; f++) {
      free(st->fiber[f].flips);
      free(st->fiber[f].z_mid_flip);
      free(st->fiber[f].tau);
      free(st->fiber[f].dz_mid);
    }
  free(st->fiber);
  free(st->y);
  free(st->xM0);
  free(st->side);
  free(st->lag_fit);
  free(st);
}

int fib_run_resume(fib_run *run, const fib_run_state *st, char *msg, size_t len) {
  if (!run || !st || !st->y || !st->xM0 || !st->side || !st->lag_fit || !st->fiber)
    return fib_error_raise(FIB_EINVAL, msg, len, "fib_run_resume: NULL run or state");
  if (st->dim != run->dim || st->n_fibers != run->nf)
    return fib_error_raise(FIB_EINVAL, msg, len,
                           "the state has %zu unknowns and %zu fibers, the scene's run %zu and %zu%s",
                           st->dim, st->n_fibers, run->dim, run->nf,
                           st->dim != run->dim && st->n_fibers == run->nf ? " (model.planar or fiber.N differ)" : "");
  if (!(st->t >= 0.0 && st->t < run->scene->t_end))
    return fib_error_raise(FIB_EINVAL, msg, len, "run.t_end = %.9g: not beyond the state's t = %.9g",
                           run->scene->t_end, st->t);
  int ok = isfinite(st->h) && st->h > 0.0 && isfinite(st->frame_velocity);
  for (size_t i = 0; ok && i < st->dim; i++) ok = isfinite(st->y[i]);
  if (!ok) return fib_error_raise(FIB_EINVAL, msg, len, "the state at t = %.9g is not finite", st->t);
  size_t *nmax = calloc(run->nf, sizeof *nmax);
  if (!nmax) return fib_error_raise(FIB_ENOMEM, msg, len, "out of memory for the state");
  for (size_t f = 0; f < run->nf; f++) nmax[f] = st->fiber[f].n_flips;
  fib_run_state *c = fib_run_state_alloc(run->dim, run->nf, nmax);
  free(nmax);
  if (!c) return fib_error_raise(FIB_ENOMEM, msg, len, "out of memory for the state");
  c->t = st->t;
  c->h = st->h;
  c->frame_velocity = st->frame_velocity;
  memcpy(c->y, st->y, run->dim * sizeof *c->y);
  memcpy(c->xM0, st->xM0, run->nf * sizeof *c->xM0);
  memcpy(c->side, st->side, run->nf * sizeof *c->side);
  memcpy(c->lag_fit, st->lag_fit, 6 * run->nf * sizeof *c->lag_fit);
  c->n_steps = st->n_steps;
  c->n_rhs = st->n_rhs;
  c->n_jac = st->n_jac;
  c->cpu_s = st->cpu_s;
  c->wall_s = st->wall_s;
  for (size_t f = 0; f < run->nf; f++) {
    size_t n = st->fiber[f].n_flips;
    if (n && (!st->fiber[f].flips || !st->fiber[f].z_mid_flip)) {
      fib_run_state_free(c);
      return fib_error_raise(FIB_EINVAL, msg, len, "fib_run_resume: fiber %zu: no flip times", f + 1);
    }
    c->fiber[f].n_flips = n;
    if (n) {
      memcpy(c->fiber[f].flips, st->fiber[f].flips, n * sizeof(double));
      memcpy(c->fiber[f].z_mid_flip, st->fiber[f].z_mid_flip, n * sizeof(double));
    }
  }
  fib_run_state_free(run->resume);
  run->resume = c;
  return FIB_SUCCESS;
}

/* Full positions of a state in the co-moving frame (what the RHS needs: every
 * rung and flow is invariant under translations along x): y itself, or
 * (x, 0, z) unpacked into buf. */
static const double *positions(const fib_run *run, const double *y, double *buf) {
  if (!run->planar) return y;
  for (size_t b = 0; b < run->B; b++) {
    buf[3 * b] = y[2 * b];
    buf[3 * b + 1] = 0.0;
    buf[3 * b + 2] = y[2 * b + 1];
  }
  return buf;
}

/* Lab-frame positions at time t into buf: x = xi + cx t.  The state holds xi,
 * positions in a frame moving with cx along x, so that the relative tolerance
 * acts on positions relative to the flow and not on the distance travelled
 * (thousands of d in a seed run: rtol 1e-10 of x ~ 5000 would otherwise allow
 * 5e-7 d of error per step in the fiber's shape). */
static const double *lab_positions(const fib_run *run, double t, const double *y, double *buf) {
  const double *r = positions(run, y, buf);
  if (r != buf) memcpy(buf, r, 3 * run->B * sizeof *buf);
  /* t = 0 unshifted: with an overflowing frame speed (flow.vm = 1e308) inf * 0
   * would make the initial frame NaN. */
  if (t != 0.0)
    for (size_t b = 0; b < run->B; b++) buf[3 * b] += run->cx * t;
  return buf;
}

/* Lab-frame path integrals q_f = int v0_x dt from the state's int (v0_x - cx) dt. */
static const double *lab_paths(const fib_run *run, double t, const double *y) {
  for (size_t f = 0; f < run->nf; f++) run->qlab[f] = y[run->nq + f] + (t != 0.0 ? run->cx * t : 0.0);
  return run->qlab;
}

void fib_run_initial_state(const fib_run *run, double *y) {
  fib_scene_initial_positions(run->scene, run->r3h);
  if (run->planar)
    for (size_t b = 0; b < run->B; b++) {
      y[2 * b] = run->r3h[3 * b];
      y[2 * b + 1] = run->r3h[3 * b + 2];
    }
  else
    memcpy(y, run->r3h, 3 * run->B * sizeof *y);
  for (size_t f = 0; f < run->nf; f++) y[run->nq + f] = 0.0;
}

void fib_run_positions(const fib_run *run, double t, const double *y, double *r) {
  lab_positions(run, t, y, r);
}

int fib_run_forces(const fib_run *run, const double *r, double *F) {
  for (size_t f = 0; f < run->nf; f++) {
    size_t o = 3 * run->first[f];
    int st = fib_fiber_forces(&run->fib[f], r + o, F + o);
    if (st) return st;
  }
  const fib_scene *s = run->scene;
  double eps = s->repulsion, del = s->repulsion_range, a = FIB_BEAD_RADIUS;
  if (eps > 0.0 && s->walls > 0)
    for (size_t b = 0; b < run->B; b++) {
      /* Soft bead-wall repulsion F_z = eps (1 - g/delta)^2 for surface gap
       * g < delta (energy eps delta/3 (1 - g/delta)^3): continuous with its
       * derivative at g = delta, finite at contact. */
      double g = r[3 * b + 2] - a;
      if (g < del) F[3 * b + 2] += eps * (1.0 - g / del) * (1.0 - g / del);
      if (s->walls == 2) {
        g = s->h - a - r[3 * b + 2];
        if (g < del) F[3 * b + 2] -= eps * (1.0 - g / del) * (1.0 - g / del);
      }
    }
  return FIB_SUCCESS;
}

/* Centroid of fiber f. */
static void centroid(const fib_run *run, size_t f, const double *r, double c[3]) {
  size_t n = run->fib[f].n;
  const double *rf = r + 3 * run->first[f];
  c[0] = c[1] = c[2] = 0.0;
  for (size_t i = 0; i < n; i++)
    for (int p = 0; p < 3; p++) c[p] += rf[3 * i + p];
  for (int p = 0; p < 3; p++) c[p] /= (double)n;
}

int fib_run_rhs(fib_run *run, double t, const double *y, double *dydt) {
  (void)t; /* the ambient flows are steady */
  const double *r = positions(run, y, run->r3);
  double *U = run->planar ? run->u3 : dydt;
  int st = fib_run_forces(run, r, run->F);
  if (st) return st;
  st = fib_mobility_velocity(run->mob, r, run->F, U);
  if (st) return st;
  /* In a planar scene U_y = 0 by the y -> -y symmetry: keep (U_x, U_z).  The
   * frame moves with cx along x. */
  if (run->planar)
    for (size_t b = 0; b < run->B; b++) {
      dydt[2 * b] = U[3 * b] - run->cx;
      dydt[2 * b + 1] = U[3 * b + 2];
    }
  else
    for (size_t b = 0; b < run->B; b++) dydt[3 * b] -= run->cx;
  /* q_f' = v0_x(z_M,f): the path integral behind lag_path (doc/model.md 6). */
  for (size_t f = 0; f < run->nf; f++) {
    double c[3], v[3];
    centroid(run, f, r, c);
    fib_flow_eval(&run->flow, c, v, NULL, NULL);
    dydt[run->nq + f] = v[0] - run->cx;
  }
  return FIB_SUCCESS;
}

/* State index of full component c (0, 1, 2) of bead b, or -1 (y of a planar state). */
static long state_index(const fib_run *run, size_t b, int c) {
  if (!run->planar) return (long)(3 * b + (size_t)c);
  return c == 1 ? -1 : (long)(2 * b + (c == 2 ? 1 : 0));
}

int fib_run_jacobian(fib_run *run, double t, const double *y, double *J) {
  (void)t;
  if (!run->jac_frozen) return FIB_EINVAL;
  const fib_scene *s = run->scene;
  size_t B = run->B, d3 = 3 * B, dim = run->dim;
  const double *r = positions(run, y, run->r3);
  /* K = dF/dr: the fibers' analytic blocks, plus the repulsion's diagonal. */
  memset(run->K, 0, d3 * d3 * sizeof *run->K);
  for (size_t f = 0; f < run->nf; f++) {
    size_t o = 3 * run->first[f];
    int st = fib_fiber_jacobian(&run->fib[f], r + o, run->K + o * d3 + o, d3);
    if (st) return st;
  }
  double eps = s->repulsion, del = s->repulsion_range, a = FIB_BEAD_RADIUS;
  if (eps > 0.0 && s->walls > 0)
    for (size_t b = 0; b < B; b++) {
      double g = r[3 * b + 2] - a, *kz = run->K + (3 * b + 2) * d3 + 3 * b + 2;
      if (g < del) *kz -= 2.0 * eps * (1.0 - g / del) / del;
      g = s->h - a - r[3 * b + 2];
      if (s->walls == 2 && g < del) *kz -= 2.0 * eps * (1.0 - g / del) / del;
    }
  int st = fib_mobility_assemble(run->mob, r, run->Mden);
  if (st) return st;
  /* JJ = M K using K's band: bead k couples to beads j of its fiber with |k - j| <= 2. */
  memset(run->JJ, 0, d3 * d3 * sizeof *run->JJ);
  for (size_t f = 0; f < run->nf; f++) {
    size_t b0 = run->first[f], n = run->fib[f].n;
    for (size_t j = b0; j < b0 + n; j++) {
      size_t k0 = j >= b0 + 2 ? j - 2 : b0, k1 = j + 2 < b0 + n ? j + 2 : b0 + n - 1;
      for (size_t i = 0; i < d3; i++) {
        const double *Mi = run->Mden + i * d3;
        double *JJi = run->JJ + i * d3 + 3 * j;
        for (size_t k = k0; k <= k1; k++)
          for (int c = 0; c < 3; c++) {
            double m = Mi[3 * k + c];
            if (m == 0.0) continue;
            const double *Kk = run->K + (3 * k + (size_t)c) * d3 + 3 * j;
            JJi[0] += m * Kk[0];
            JJi[1] += m * Kk[1];
            JJi[2] += m * Kk[2];
          }
      }
    }
  }
  /* The ambient velocity's own gradient at each bead (the Faxen shift is
   * uniform for these flows; the stresslet terms' derivatives are left out of
   * this approximate Jacobian, like dM/dr F). */
  for (size_t b = 0; b < B; b++) {
    double g[9];
    fib_flow_eval(&run->flow, r + 3 * b, NULL, g, NULL);
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) run->JJ[(3 * b + (size_t)p) * d3 + 3 * b + (size_t)q] += g[3 * p + q];
  }
  memset(J, 0, dim * dim * sizeof *J);
  for (size_t bi = 0; bi < B; bi++)
    for (int p = 0; p < 3; p++) {
      long si = state_index(run, bi, p);
      if (si < 0) continue;
      for (size_t bj = 0; bj < B; bj++)
        for (int q = 0; q < 3; q++) {
          long sj = state_index(run, bj, q);
          if (sj >= 0) J[(size_t)si * dim + (size_t)sj] = run->JJ[(3 * bi + (size_t)p) * d3 + 3 * bj + (size_t)q];
        }
    }
  /* q_f' = v0_x(centroid): its gradient spread evenly over the fiber's beads. */
  for (size_t f = 0; f < run->nf; f++) {
    double c[3], g[9];
    centroid(run, f, r, c);
    fib_flow_eval(&run->flow, c, NULL, g, NULL);
    size_t n = run->fib[f].n;
    for (size_t b = run->first[f]; b < run->first[f] + n; b++)
      for (int q = 0; q < 3; q++) {
        long sj = state_index(run, b, q);
        if (sj >= 0) J[(run->nq + f) * dim + (size_t)sj] = g[q] / (double)n;
      }
  }
  return FIB_SUCCESS;
}

/* ODE callbacks: a failed force or velocity evaluation (a collapsed bond, a
 * non-finite rung result) is a barrier: the integrator retries smaller and ends
 * the run as non-finite if it cannot get past it. */
static int ode_rhs(double t, const double *y, double *f, void *ctx) {
  return fib_run_rhs(ctx, t, y, f) ? FIB_END_NON_FINITE : 0;
}

static int ode_jac(double t, const double *y, double *J, void *ctx) {
  return fib_run_jacobian(ctx, t, y, J) ? FIB_END_NON_FINITE : 0;
}

static void ode_events(double t, const double *y, double *g, void *ctx) {
  (void)t;
  fib_run *run = ctx;
  const double *r = positions(run, y, run->r3h);
  /* dx within 1e-9 L0 of 0 is rounding, not a flip (a vertical fiber on the
   * centreline keeps dx = 0 by symmetry up to 1e-15): report it as exactly 0,
   * which fib_ode's events treat as "no side". */
  for (size_t f = 0; f < run->nf; f++) {
    double dx = fib_diag_dx(run->scene, f, r), L0 = (double)(run->fib[f].n - 1) * run->fib[f].l0 + 1.0;
    g[f] = fabs(dx) < 1e-9 * L0 ? 0.0 : dx;
  }
}

/* Global bead b -> (fiber, bead within fiber), both 1-based, for messages. */
static void bead_name(const fib_run *run, size_t b, size_t *f1, size_t *i1) {
  size_t f = 0;
  while (f + 1 < run->nf && run->first[f + 1] <= b) f++;
  *f1 = f + 1;
  *i1 = b - run->first[f] + 1;
}

/* FIB_END_SOLVER_FAILURE when the dense mobility at lab positions r[3B] is not
 * positive definite (its Cholesky factorisation fails: doc/model.md section 7,
 * "a factorisation failed"), else 0.  Wherever the beads are: the loss is not
 * confined to beads near both walls (a straight fiber of 30 beads on the
 * midplane of h = 10 loses it, so does a 3 x 3 patch of touching beads at
 * z = 1 in h = 10: doc/accuracy.md "Narrow channels"), and no cheap geometric
 * test separates the safe arrangements.  The smallest eigenvalue is worked out
 * only on failure, once, for the message. */
static int check_definite(fib_run *run, double t, const double *r, char *det, size_t len) {
  size_t d3 = 3 * run->B;
  if (fib_mobility_assemble(run->mob, r, run->Mpd) != FIB_SUCCESS) return 0; /* the RHS reports it */
  lapack_int info = LAPACKE_dpotrf_work(LAPACK_ROW_MAJOR, 'L', (lapack_int)d3, run->Mpd, (lapack_int)d3);
  if (info == 0) return 0;
  /* dpotrf overwrote the copy; a second assembly is cheap next to the eigensolve. */
  double lmin = NAN, zdum = 0.0;
  lapack_int m = 0, isuppz[2];
  if (fib_mobility_assemble(run->mob, r, run->Mpd) == FIB_SUCCESS &&
      LAPACKE_dsyevr(LAPACK_ROW_MAJOR, 'N', 'I', 'L', (lapack_int)d3, run->Mpd, (lapack_int)d3, 0.0, 0.0, 1, 1, 0.0,
                     &m, &lmin, &zdum, 1, isuppz) != 0)
    lmin = NAN;
  /* rpy-slit has no superposition error: its exact slit mobility is a Gram matrix for
   * beads apart inside the channel, so a failure there points elsewhere */
  const char *why = strcmp(run->mob->type->name, "rpy-slit") == 0
                        ? "not expected of the exact slit mobility (overlapping beads, or beads within a of "
                          "a wall?); use rung lub"
                        : "the superposed single-wall images fail with beads near both walls or fibers or "
                          "clusters wide against h; use a wider channel, rung rpy-slit or rung lub";
  snprintf(det, len,
           "the %s mobility is not positive definite at t = %.9g (smallest eigenvalue %.3g mu0, %zu beads, "
           "h = %g): %s",
           run->mob->type->name, t, 3.0 * lmin /* mu0 = 1/3 */, run->B, run->scene->h, why);
  return FIB_END_SOLVER_FAILURE;
}

static int on_step(double t, const double *ys, void *ctx, char *det, size_t len) {
  fib_run *run = ctx;
  const double *y = positions(run, ys, run->r3h);
  const fib_scene *s = run->scene;
  run->steps++;
  for (size_t b = 0; b < run->B && s->walls > 0; b++) {
    double z = y[3 * b + 2];
    int below = z <= 0.0, above = s->walls == 2 && z >= s->h;
    if (below || above) {
      size_t f1, i1;
      bead_name(run, b, &f1, &i1);
      snprintf(det, len, "bead %zu of fiber %zu reached the wall z = %g at t = %.9g (z = %.9g)", i1, f1,
               below ? 0.0 : s->h, t, z);
      return FIB_END_WALL_CONTACT;
    }
  }
  double dmin = s->min_center_distance;
  if (dmin > 0.0) {
    double d2min = dmin * dmin;
    for (size_t i = 0; i < run->B; i++)
      for (size_t j = i + 1; j < run->B; j++) {
        const double *a = y + 3 * i, *b = y + 3 * j;
        double d2 = (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                    (a[2] - b[2]) * (a[2] - b[2]);
        if (d2 < d2min) {
          size_t fi, ii, fj, ij;
          bead_name(run, i, &fi, &ii);
          bead_name(run, j, &fj, &ij);
          snprintf(det, len,
                   "bead %zu of fiber %zu and bead %zu of fiber %zu came within %.6g of each other "
                   "(run.min_center_distance = %g) at t = %.9g",
                   ii, fi, ij, fj, sqrt(d2), dmin, t);
          return FIB_END_BEAD_OVERLAP;
        }
      }
  }
  if (run->Mpd && t >= run->t_pd && run->steps >= run->steps_pd) {
    run->t_pd = t + s->dt_out;
    run->steps_pd = run->steps + PD_CHECK_STEPS;
    return check_definite(run, t, y, det, len);
  }
  return 0;
}

static int on_output(double t, const double *ys, void *ctx) {
  fib_run *run = ctx;
  size_t nf = run->nf;
  const double *y = lab_positions(run, t, ys, run->r3h);
  fib_diag_eval(run->scene, &run->flow, t, y, lab_paths(run, t, ys), run->xM0, run->obs);
  /* lag_rate: least-squares slope of lag(t) after the first flip. */
  for (size_t f = 0; f < nf; f++) {
    if (run->fr[f].n_flips == 0) continue;
    lsq *L = &run->lag[f];
    if (L->n == 0) L->x0 = t;
    double x = t - L->x0, v = run->obs[FIB_OBS_LAG * nf + f];
    L->n += 1;
    L->sx += x;
    L->sy += v;
    L->sxx += x * x;
    L->sxy += x * v;
  }
  const fib_run_hooks *h = run->hooks;
  /* Only finite frames are written: a run that becomes non-finite keeps its
   * initial frame and its last finite one (the final state, rolled back to
   * the last good step), never a frame of NaN. */
  int finite = 1;
  for (size_t i = 0; i < 3 * run->B; i++) finite &= isfinite(y[i]) != 0;
  if (h && h->frame && finite) {
    fib_frame fr = {(long)run->steps, t, run->B, nf, y, run->obs};
    if (h->frame(h->ctx, &fr)) {
      run->io_failed = 1;
      return FIB_END_SOLVER_FAILURE;
    }
  }
  if (h && h->progress) {
    for (size_t f = 0; f < nf; f++) run->n_flips[f] = run->fr[f].n_flips;
    h->progress(h->ctx, t, run->scene->t_end, run->steps, run->n_flips, nf);
  }
  return 0;
}

static int on_event(size_t k, int dir, double t, const double *y, void *ctx) {
  (void)dir;
  fib_run *run = ctx;
  fib_fiber_result *r = &run->fr[k];
  if (r->n_flips == run->cap[k]) {
    size_t cap = run->cap[k] ? 2 * run->cap[k] : 16;
    double *a = realloc(r->flips, cap * sizeof *a);
    if (a) r->flips = a;
    double *b = realloc(r->z_mid_flip, cap * sizeof *b);
    if (b) r->z_mid_flip = b;
    if (!a || !b) return FIB_END_SOLVER_FAILURE;
    run->cap[k] = cap;
  }
  fib_diag_eval(run->scene, &run->flow, t, lab_positions(run, t, y, run->r3h), lab_paths(run, t, y),
                run->xM0, run->obs_ev);
  r->flips[r->n_flips] = t;
  r->z_mid_flip[r->n_flips] = run->obs_ev[FIB_OBS_Z_MID * run->nf + k];
  r->n_flips++;
  long mf = run->scene->max_flips;
  if (mf > 0) {
    for (size_t f = 0; f < run->nf; f++)
      if (run->fr[f].n_flips < (size_t)mf) return 0;
    return FIB_END_MAX_FLIPS; /* every fiber has flipped max_flips times */
  }
  return 0;
}

/* Per-fiber tumbling times and migration measures from the flips (doc/model.md 6). */
static int finish_fiber(fib_run *run, size_t f) {
  fib_fiber_result *r = &run->fr[f];
  size_t m = r->n_flips > 0 ? r->n_flips - 1 : 0;
  r->tau = malloc((m ? m : 1) * sizeof *r->tau);
  r->dz_mid = malloc((m ? m : 1) * sizeof *r->dz_mid);
  if (!r->tau || !r->dz_mid) return FIB_ENOMEM;
  double sum = 0.0;
  for (size_t k = 0; k < m; k++) {
    r->tau[k] = r->flips[k + 1] - r->flips[k];
    r->dz_mid[k] = r->z_mid_flip[k + 1] - r->z_mid_flip[k];
    if (k >= 1) sum += r->dz_mid[k];
  }
  /* k >= 2 in the 1-based numbering: the first tumble is a start-up transient. */
  r->dz_per_tau = r->n_flips >= FIB_DZ_PER_TAU_MIN_FLIPS ? sum / (double)(m - 1) : NAN;
  r->migration_rate = r->n_flips >= 3 ? fib_diag_slope(r->flips + 1, r->z_mid_flip + 1, r->n_flips - 1) : NAN;
  const lsq *L = &run->lag[f];
  double den = L->n * L->sxx - L->sx * L->sx;
  r->lag_rate = (L->n >= 2 && den > 0.0) ? (L->n * L->sxy - L->sx * L->sy) / den : NAN;
  return FIB_SUCCESS;
}

/* Take over a resumed state: frame, origins, flips and the lag fit. */
static int take_resume(fib_run *run, double *y, fib_ode_resume *rs) {
  const fib_run_state *st = run->resume;
  memcpy(y, st->y, run->dim * sizeof *y);
  run->cx = st->frame_velocity;
  memcpy(run->xM0, st->xM0, run->nf * sizeof *run->xM0);
  for (size_t f = 0; f < run->nf; f++) {
    const double *L = st->lag_fit + 6 * f;
    run->lag[f] = (lsq){L[0], L[1], L[2], L[3], L[4], L[5]};
    fib_fiber_result *r = &run->fr[f];
    size_t n = st->fiber[f].n_flips, cap = n > 16 ? n : 16;
    double *a = realloc(r->flips, cap * sizeof *a);
    if (a) r->flips = a;
    double *b = realloc(r->z_mid_flip, cap * sizeof *b);
    if (b) r->z_mid_flip = b;
    if (!a || !b) return FIB_ENOMEM;
    run->cap[f] = cap;
    r->n_flips = n;
    if (n) {
      memcpy(r->flips, st->fiber[f].flips, n * sizeof *a);
      memcpy(r->z_mid_flip, st->fiber[f].z_mid_flip, n * sizeof *b);
    }
  }
  run->steps = st->n_steps;
  *rs = (fib_ode_resume){st->t, st->h, st->n_steps, st->side};
  return FIB_SUCCESS;
}

int fib_run_execute(fib_run *run, const fib_run_hooks *hooks, char *msg, size_t len) {
  const fib_scene *s = run->scene;
  double *y = malloc(run->dim * sizeof *y);
  if (!y) return fib_error_raise(FIB_ENOMEM, msg, len, "out of memory for the state");
  fib_ode_resume rs;
  run->steps = 0;
  if (run->resume) {
    if (take_resume(run, y, &rs)) {
      free(y);
      return fib_error_raise(FIB_ENOMEM, msg, len, "out of memory for the flips");
    }
  } else {
    fib_run_initial_state(run, y);
    const double *r0 = positions(run, y, run->r3h);
    for (size_t f = 0; f < run->nf; f++) {
      double c[3];
      centroid(run, f, r0, c);
      run->xM0[f] = c[0];
    }
  }
  run->hooks = hooks;
  fib_ode_problem p = {run->dim, ode_rhs, run->jac_frozen ? ode_jac : NULL, run->nf, ode_events, run, 1};
  fib_ode_opts o;
  memset(&o, 0, sizeof o);
  o.stepper = s->stepper;
  o.rtol = s->rtol;
  o.atol = s->atol;
  o.t0 = 0.0;
  o.t_end = s->t_end;
  o.dt_out = s->dt_out;
  o.max_steps = (unsigned long)s->max_steps;
  o.max_wall_s = s->max_wall_s;
  o.event_tol = 1e-7; /* flips to 1e-6 in time, with margin (doc/model.md 6) */
  o.interrupt = hooks ? hooks->interrupt : NULL;
  o.interpolate = strcmp(s->output_at, "interpolate") == 0;
  o.resume = run->resume ? &rs : NULL;
  o.side_out = run->side;
  fib_ode_hooks oh = {on_output, on_event, on_step, run};
  fib_ode_result res;
  int st = fib_ode_run(&p, &o, &oh, y, &res, msg, len);
  if (st) {
    free(y);
    return st;
  }
  /* Where it stopped, for a later fib_run_resume. */
  const fib_run_state *prev = run->resume;
  fib_run_state *ns = &run->state;
  ns->t = res.t;
  ns->h = res.h;
  ns->frame_velocity = run->cx;
  ns->dim = run->dim;
  ns->y = run->st_y;
  memcpy(ns->y, y, run->dim * sizeof *y);
  free(y);
  ns->n_fibers = run->nf;
  ns->xM0 = run->xM0;
  ns->side = run->side;
  ns->lag_fit = run->st_lag;
  for (size_t f = 0; f < run->nf; f++) {
    const lsq *L = &run->lag[f];
    double *o6 = run->st_lag + 6 * f;
    o6[0] = L->n, o6[1] = L->sx, o6[2] = L->sy, o6[3] = L->sxx, o6[4] = L->sxy, o6[5] = L->x0;
  }
  ns->fiber = run->fr;
  ns->owned = 0;
  ns->n_steps = res.n_steps; /* counted on from the resumed state's */
  ns->n_rhs = res.n_rhs + (prev ? prev->n_rhs : 0);
  ns->n_jac = res.n_jac + (prev ? prev->n_jac : 0);
  ns->cpu_s = res.cpu_s + (prev ? prev->cpu_s : 0.0);
  ns->wall_s = res.wall_s + (prev ? prev->wall_s : 0.0);
  fib_run_summary *sum = &run->sum;
  sum->end = res.end;
  memcpy(sum->detail, res.detail, sizeof sum->detail);
  if (res.end == FIB_END_MAX_FLIPS)
    snprintf(sum->detail, sizeof sum->detail, "every fiber flipped run.max_flips = %ld times by t = %.9g",
             s->max_flips, res.t);
  sum->t_final = res.t;
  sum->n_steps = ns->n_steps;
  sum->n_rhs = ns->n_rhs;
  sum->n_jac = ns->n_jac;
  sum->cpu_s = ns->cpu_s;
  sum->wall_s = ns->wall_s;
  sum->n_fibers = run->nf;
  sum->fiber = run->fr;
  sum->state = ns;
  for (size_t f = 0; f < run->nf; f++)
    if (finish_fiber(run, f)) return fib_error_raise(FIB_ENOMEM, msg, len, "out of memory for the summary");
  if (run->io_failed) return fib_error_raise(FIB_EIO, msg, len, "writing an output frame failed at t = %.9g", res.t);
  return FIB_SUCCESS;
}
