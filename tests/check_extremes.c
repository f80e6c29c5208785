/* check_extremes.c -- stability at the extremes (issue 4): the embedded default
 * scene (doc/model.md 10 defaults + run.max_flips = 3; rung auto -> rpy-wall2,
 * stepper msbdf, rtol 1e-7, atol 1e-9, frozen Jacobian) with ONE factor pushed
 * to an extreme, and the outcome each one must have, written next to it in the
 * table `cases` below.  An outcome is one of
 *   COMPLETE  the run ends normally (t-end or max-flips, as the row says) with
 *             finite frames, every bead centre strictly inside (0, h) (no wall
 *             crossing), length/L0 within the row's band at every frame
 *             (length = sum l_i + 1, L0 = (N - 1) l0 + 1, doc/model.md 6), min_gap
 *             above the row's floor, and the row's number of flips;
 *   STOP      the run ends early with the named status (fib_end_word), frames
 *             finite and centres within [0, h] up to the stop;
 *   REFUSED   fib_scene_set or fib_scene_validate returns the named status (the
 *             program then exits with status 2: tests/cli-extremes.sh).
 * A budget stop (max-steps, wall-clock) is a failure unless the row expects it.
 * Some rows add an oracle of their own (the `extra` check, named in the row).
 * Where a row changes run.t_end / run.dt_out from the defaults (20000 / 10) to
 * keep the suite short or to follow a rescaled time unit, the keys say so.
 *
 * Tags: every case is tagged "extremes" (CK_INCLUDE_TAGS=extremes runs them
 * alone); the cases taking more than ~1 s in the plain build are in the TCase
 * "extremes-long", also tagged "long" (skipped by the sanitizer run).
 * Times are CPU seconds of the plain build (-O2) on the project's 2-core VM.
 */
#include <stdio.h>
#include <string.h>
#include "fibtest.h"
#include "fibflow.h"

#define MAX_BEADS 200

typedef enum { COMPLETE, STOP, REFUSED_SET, REFUSED_VALIDATE } expect_kind;

/* What a run looked like, frame by frame (the sink sees every output frame
 * and the final state). */
typedef struct rec {
  double L0;
  long walls;
  size_t frames, B;
  int nonfinite;           /* some position or observable not finite */
  double lmin, lmax;       /* length / L0 over frames */
  double gap_min;          /* min over frames of min_gap */
  double zmin, zmax;       /* bead centres over frames */
  double t_last;
  double r_last[3 * MAX_BEADS];
} rec;

typedef struct extreme_case extreme_case;
typedef void extra_check(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum,
                         const rec *r);
typedef void custom_run(const extreme_case *c, const fib_scene *s);

struct extreme_case {
  const char *name;
  const char *keys[6];  /* overrides of the embedded default scene, "key=value" */
  expect_kind expect;
  int code;             /* FIB_END_* for runs, FIB_E* for refusals */
  double band;          /* COMPLETE: max |length/L0 - 1| at every frame */
  double gap_floor;     /* COMPLETE: min_gap must stay above this (d) */
  int check_flips;      /* COMPLETE: 1 when `flips` is asserted */
  long flips;           /* COMPLETE: expected flips of fiber 1 */
  const char *blame;    /* REFUSED: the key the refusal names (bad_key / the key set) */
  extra_check *extra;   /* further oracle of the row, or NULL */
  custom_run *start;    /* runs the scene from a state of its own (NULL: fib_run_execute) */
  int is_long;          /* > ~1 s in the plain build: TCase "extremes-long" */
  const char *why;
};

/* ---- helpers -------------------------------------------------------------- */

/* The embedded default scene (run.max_flips = 3) plus kv; the status of the
 * first failing fib_scene_set, else of fib_scene_validate.  *out owns the scene. */
static int scene_try(const char *const *kv, fib_scene **out, char *msg, size_t len, char *bad,
                     size_t blen, int *at_set) {
  fib_scene *s = fib_scene_alloc();
  ck_assert_ptr_nonnull(s);
  *out = s;
  *at_set = 1;
  int st = fib_scene_set(s, "run.max_flips", "3", msg, len);
  ck_assert_int_eq(st, FIB_SUCCESS);
  for (; *kv; kv++) {
    char key[64];
    const char *eq = strchr(*kv, '=');
    ck_assert_ptr_nonnull(eq);
    size_t n = (size_t)(eq - *kv);
    ck_assert_uint_lt(n, sizeof key);
    memcpy(key, *kv, n);
    key[n] = 0;
    snprintf(bad, blen, "%s", key);
    if ((st = fib_scene_set(s, key, eq + 1, msg, len)) != FIB_SUCCESS) return st;
  }
  *at_set = 0;
  return fib_scene_validate(s, bad, blen, msg, len);
}

static fib_scene *scene_ok(const char *name, const char *const *kv) {
  fib_scene *s;
  char msg[512], bad[64];
  int at_set;
  int st = scene_try(kv, &s, msg, sizeof msg, bad, sizeof bad, &at_set);
  ck_assert_msg(st == FIB_SUCCESS, "%s: scene refused (%s): %s: %s", name, fib_strerror(st), bad, msg);
  return s;
}

static void rec_init(rec *r, const fib_scene *s) {
  memset(r, 0, sizeof *r);
  r->L0 = (double)(s->fiber[0].N - 1) * s->fiber[0].l0 + 1.0;
  r->walls = s->walls;
  r->lmin = r->gap_min = r->zmin = HUGE_VAL;
  r->lmax = r->zmax = -HUGE_VAL;
}

/* One state's bookkeeping: positions r[3B] (lab frame) and, when obs is not
 * NULL, the run's observables (else length and gaps are computed here). */
static void rec_state(rec *w, double t, size_t B, const double *r, const double *obs, size_t nf) {
  for (size_t i = 0; i < 3 * B; i++)
    if (!isfinite(r[i])) w->nonfinite = 1;
  for (size_t b = 0; b < B; b++) {
    double z = r[3 * b + 2];
    if (z < w->zmin) w->zmin = z;
    if (z > w->zmax) w->zmax = z;
  }
  double len, gap;
  if (obs) {
    for (int o = 0; o < FIB_OBS_COUNT; o++) {
      double v = obs[(size_t)o * nf];
      if (!isfinite(v) && !(o == FIB_OBS_MIN_WALL && w->walls == 0)) w->nonfinite = 1;
    }
    len = obs[FIB_OBS_LENGTH * nf];
    gap = obs[FIB_OBS_MIN_GAP * nf];
  } else {
    len = 1.0;
    gap = HUGE_VAL;
    for (size_t i = 0; i < B; i++)
      for (size_t j = i + 1; j < B; j++) {
        const double *a = r + 3 * i, *b = r + 3 * j;
        double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                        (a[2] - b[2]) * (a[2] - b[2]));
        if (j == i + 1) len += d;
        if (d - 1.0 < gap) gap = d - 1.0;
      }
  }
  if (!isfinite(len)) w->nonfinite = 1;
  if (len / w->L0 < w->lmin) w->lmin = len / w->L0;
  if (len / w->L0 > w->lmax) w->lmax = len / w->L0;
  if (gap < w->gap_min) w->gap_min = gap;
  w->t_last = t;
  w->B = B;
  if (B <= MAX_BEADS) memcpy(w->r_last, r, 3 * B * sizeof *r);
  w->frames++;
}

static int rec_frame(void *ctx, const fib_frame *fr) {
  rec_state(ctx, fr->t, fr->n_beads, fr->r, fr->obs, fr->n_fibers);
  return 0;
}

/* Run a validated scene through fib_run_execute; the run (owner of the
 * summary) is returned. */
static fib_run *run_scene(const char *name, const fib_scene *s, rec *r) {
  int st = 0;
  char msg[512];
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s: fib_run_alloc: %s", name, msg);
  rec_init(r, s);
  fib_run_hooks h = {rec_frame, NULL, r, NULL};
  st = fib_run_execute(run, &h, msg, sizeof msg);
  ck_assert_msg(st == FIB_SUCCESS, "%s: fib_run_execute: %s (%s)", name, fib_strerror(st), msg);
  return run;
}

/* Bead numbers of a bead-overlap detail ("bead I of fiber F and bead J of fiber G ..."). */
static void overlap_beads(const char *name, const char *detail, size_t *i, size_t *j) {
  size_t f, g;
  ck_assert_msg(sscanf(detail, "bead %zu of fiber %zu and bead %zu of fiber %zu", i, &f, j, &g) == 4,
                "%s: cannot read the bead-overlap detail \"%s\"", name, detail);
}

/* ---- the extra oracles of some rows --------------------------------------- */

/* A fully flexible chain (A = 0) has no excluded volume: it folds in the
 * compressional quadrant until two NON-neighbouring beads meet. */
static void x_folds(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum, const rec *r) {
  (void)s, (void)r;
  size_t i, j;
  overlap_beads(c->name, sum->detail, &i, &j);
  ck_assert_msg(j > i + 1, "%s: expected two non-adjacent beads to meet, got %zu and %zu (%s)", c->name, i, j,
                sum->detail);
}

/* Springs too soft for the compressive viscous stress collapse: two NEIGHBOURS
 * meet (a crushed bond), and the fiber had shrunk well below L0 before. */
static void x_bond_crushed(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum, const rec *r) {
  (void)s, (void)r;
  size_t i, j;
  overlap_beads(c->name, sum->detail, &i, &j);
  ck_assert_msg(j == i + 1, "%s: expected a crushed bond (neighbours), got beads %zu and %zu (%s)", c->name, i, j,
                sum->detail);
}

/* On the centreline the ambient strain vanishes: a straight fiber along x
 * feels no force and no rotation, so every bead keeps its z and the fiber its
 * rest length (to round-off) for the whole run. */
static void x_stays_on_centreline(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum,
                                  const rec *r) {
  (void)sum;
  double z0 = s->fiber[0].z0;
  ck_assert_msg(fabs(r->zmin - z0) < 1e-9 && fabs(r->zmax - z0) < 1e-9, "%s: z left %g: [%.12g, %.12g]",
                c->name, z0, r->zmin, r->zmax);
}

/* rtol = 1e-12 (with the default atol = 1e-9, which then dominates the error
 * test: |z| ~ 15 gives rtol |z| ~ 1.5e-11 < atol) must reproduce the default
 * scene's first tumbling time, tau_1 = 2453.4 on rpy-wall2 (README, rungs table). */
static void x_tau_default(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum, const rec *r) {
  (void)s, (void)r;
  ck_assert_uint_ge(sum->fiber[0].n_flips, 2);
  ck_assert_msg(fabs(sum->fiber[0].tau[0] - 2453.4) < 1e-3 * 2453.4, "%s: tau1 = %.9g, default scene 2453.4",
                c->name, sum->fiber[0].tau[0]);
}

/* Mirror symmetry about the midplane: a fiber across the centreline, centred
 * on it, maps onto itself under (x, z) -> (x, h - z) with the bead order
 * reversed, and so does the flow; the state must keep that symmetry (x_i =
 * x_{N+1-i}, z_i + z_{N+1-i} = h), so dx = 0 for all time and the fiber never
 * flips (the row expects 0 flips: zeros of round-off in dx are not flips). */
static void x_mirror_symmetric(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum,
                               const rec *r) {
  (void)sum;
  size_t N = r->B;
  for (size_t i = 0; i < N / 2; i++) {
    const double *p = r->r_last + 3 * i, *q = r->r_last + 3 * (N - 1 - i);
    ck_assert_msg(fabs(p[0] - q[0]) < 1e-6 && fabs(p[2] + q[2] - s->h) < 1e-6,
                  "%s: beads %zu and %zu not mirror images at t = %g: (%.9g, %.9g) vs (%.9g, %.9g)", c->name,
                  i + 1, N - i, r->t_last, p[0], p[2], q[0], q[2]);
  }
}

/* Time rescaling: with vm -> 1e-6 v_m the fiber is effectively rigid
 * (k/vm = 1e7, A/vm = 5e5 in units of the flow), so in the rescaled time t vm
 * it must flip when a nearly rigid fiber (A = 1e3, k = 10) at vm = 1 does:
 * within 2 % (measured 1382.1 against 1370.2: the residual flexibility of the
 * A = 1e3 reference; k = 1e3 too gives 1381.7). */
static void x_rigid_time_scale(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum,
                               const rec *r) {
  (void)r;
  ck_assert_uint_eq(sum->fiber[0].n_flips, 1);
  const char *kv[] = {"fiber.A=1e3", "run.t_end=1500", NULL};
  fib_scene *sr = scene_ok("rigid reference", kv);
  rec rr;
  fib_run *run = run_scene("rigid reference", sr, &rr);
  const fib_run_summary *ref = fib_run_get_summary(run);
  ck_assert_uint_eq(ref->fiber[0].n_flips, 1);
  double t1 = sum->fiber[0].flips[0] * s->vm, t1_ref = ref->fiber[0].flips[0];
  ck_assert_msg(fabs(t1 - t1_ref) < 0.02 * t1_ref, "%s: first flip at t vm = %.6g, rigid reference %.6g",
                c->name, t1, t1_ref);
  fib_run_free(run);
  fib_scene_free(sr);
}

/* An explicit stepper on the stiffest scene is bounded by stability, not
 * accuracy: the spring modes (rate ~ mu0 k ~ 3e3 v_m/d) hold rkf45 to steps of
 * ~1e-3 d/v_m, so the step budget is used up long before the first tumble
 * (t ~ 1e3), with a finite state at rest length (a stable explicit stepper:
 * no blow-up).  msbdf covers t = 1500 of the same scene in ~6000 steps. */
static void x_explicit_budget(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum,
                              const rec *r) {
  (void)r;
  ck_assert_uint_eq(sum->n_steps, (unsigned long)s->max_steps);
  ck_assert_msg(sum->t_final > 0.1 && sum->t_final < 10.0, "%s: t_final = %g after %lu steps", c->name,
                sum->t_final, sum->n_steps);
  ck_assert_msg(r->lmin > 1 - 1e-3 && r->lmax < 1 + 1e-3, "%s: length/L0 in [%.9g, %.9g]", c->name, r->lmin,
                r->lmax);
}

static void check_outcome(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum, const rec *r);

/* ---- the folded fiber: a state the scene keys cannot describe -------------
 * A hairpin in the x-z plane at z0 = 15: beads 1..10 on the arm z0 + l0/2 and
 * beads 11..20 on the arm z0 - l0/2, both arms pointing upstream (-x) from
 * the fold (beads 10, 11 one above the other), every bond at rest length l0,
 * the arms' centres l0 = 1.05 apart (surface gap 0.05).  The default scene's
 * run object supplies the right-hand side (fib_run_rhs: forces + rpy-wall2)
 * and the frozen Jacobian, integrated with fib_ode_run from this state, as in
 * check_run.c; an on_step hook applies the run's own stops (a centre reaching
 * a wall, two centres closer than run.min_center_distance). */
typedef struct fold_ctx { fib_run *run; const fib_scene *s; rec *w; double *r; } fold_ctx;

static int fold_rhs(double t, const double *y, double *f, void *ctx) {
  return fib_run_rhs(((fold_ctx *)ctx)->run, t, y, f) ? FIB_END_NON_FINITE : 0;
}

static int fold_jac(double t, const double *y, double *J, void *ctx) {
  return fib_run_jacobian(((fold_ctx *)ctx)->run, t, y, J) ? FIB_END_NON_FINITE : 0;
}

static int fold_step(double t, const double *y, void *ctx, char *detail, size_t len) {
  fold_ctx *c = ctx;
  size_t B = fib_scene_beads(c->s);
  fib_run_positions(c->run, t, y, c->r);
  for (size_t b = 0; b < B; b++)
    if (c->r[3 * b + 2] <= 0.0 || c->r[3 * b + 2] >= c->s->h) {
      snprintf(detail, len, "bead %zu reached a wall at t = %.9g", b + 1, t);
      return FIB_END_WALL_CONTACT;
    }
  double dmin = c->s->min_center_distance;
  for (size_t i = 0; i < B; i++)
    for (size_t j = i + 1; j < B; j++) {
      const double *a = c->r + 3 * i, *b = c->r + 3 * j;
      double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
      if (d < dmin) {
        snprintf(detail, len, "bead %zu of fiber 1 and bead %zu of fiber 1 came within %.6g at t = %.9g", i + 1,
                 j + 1, d, t);
        return FIB_END_BEAD_OVERLAP;
      }
    }
  return 0;
}

static int fold_output(double t, const double *y, void *ctx) {
  fold_ctx *c = ctx;
  fib_run_positions(c->run, t, y, c->r);
  rec_state(c->w, t, fib_scene_beads(c->s), c->r, NULL, 1);
  return 0;
}

static void fold_start(const extreme_case *c, const fib_scene *s) {
  int st;
  char msg[512];
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s", msg);
  size_t B = fib_scene_beads(s), dim = fib_run_dim(run), half = B / 2;
  ck_assert_uint_eq(B, 20);
  double l0 = s->fiber[0].l0, z0 = s->fiber[0].z0;
  double *y = malloc(dim * sizeof *y), r[3 * 20];
  ck_assert_ptr_nonnull(y);
  fib_run_initial_state(run, y); /* path integrals q = 0 */
  for (size_t i = 0; i < B; i++) {
    double x = i < half ? -(double)(half - 1 - i) * l0 : -(double)(i - half) * l0;
    double z = i < half ? z0 + 0.5 * l0 : z0 - 0.5 * l0;
    if (fib_run_planar(run)) {
      y[2 * i] = x;
      y[2 * i + 1] = z;
    } else {
      y[3 * i] = x;
      y[3 * i + 1] = 0.0;
      y[3 * i + 2] = z;
    }
  }
  rec w;
  rec_init(&w, s);
  fold_ctx ctx = {run, s, &w, r};
  int implicit = fib_ode_stepper_implicit(s->stepper) && strcmp(s->jacobian, "frozen") == 0;
  fib_ode_problem p = {dim, fold_rhs, implicit ? fold_jac : NULL, 0, NULL, &ctx, 1};
  fib_ode_opts o;
  memset(&o, 0, sizeof o);
  o.stepper = s->stepper;
  o.rtol = s->rtol;
  o.atol = s->atol;
  o.t_end = s->t_end;
  o.dt_out = s->dt_out;
  o.max_steps = (unsigned long)s->max_steps;
  fib_ode_hooks hk = {fold_output, NULL, fold_step, &ctx};
  fib_ode_result res;
  ck_assert_int_eq(fib_ode_run(&p, &o, &hk, y, &res, msg, sizeof msg), FIB_SUCCESS);
  /* The run's outcome in the summary form the table checks (no flips here). */
  fib_fiber_result fr0;
  memset(&fr0, 0, sizeof fr0);
  fib_run_summary sum;
  memset(&sum, 0, sizeof sum);
  sum.end = res.end;
  memcpy(sum.detail, res.detail, sizeof sum.detail);
  sum.t_final = res.t;
  sum.n_steps = res.n_steps;
  sum.n_fibers = 1;
  sum.fiber = &fr0;
  check_outcome(c, s, &sum, &w);
  /* Unfolded: the end-to-end distance close to the straight (N - 1) l0. */
  const double *rl = w.r_last;
  double ee = sqrt((rl[3 * (B - 1)] - rl[0]) * (rl[3 * (B - 1)] - rl[0]) +
                   (rl[3 * (B - 1) + 1] - rl[1]) * (rl[3 * (B - 1) + 1] - rl[1]) +
                   (rl[3 * (B - 1) + 2] - rl[2]) * (rl[3 * (B - 1) + 2] - rl[2]));
  ck_assert_msg(ee >= 0.95 * (double)(B - 1) * l0, "%s: end-to-end %.6g at t = %g: not unfolded", c->name, ee, res.t);
  free(y);
  fib_run_free(run);
}

/* ---- the table ------------------------------------------------------------
 * One row per extreme: the keys changed from the embedded default scene, the
 * expected outcome (kind and status; for COMPLETE the band of length/L0, the
 * min_gap floor and the number of flips of fiber 1), an extra oracle, and why.
 * The numbers in `why` are measurements of lib at 9b1a9da (plain build,
 * rpy-wall2, msbdf).  Short rows first, then the long ones (TCase split). */
#define PI_2 "1.5707963267948966"
#define FLIPS(n) .check_flips = 1, .flips = (n)
static const extreme_case cases[] = {
    {.name = "A=0", .keys = {"fiber.A=0"}, .expect = STOP, .code = FIB_END_BEAD_OVERLAP, .extra = x_folds,
     .why = "no bending stiffness: a freely jointed chain buckles in the compressional quadrant and, "
            "lacking excluded volume, folds until beads 15 and 20 meet (t = 642)"},
    {.name = "A=1e3", .keys = {"fiber.A=1e3", "run.t_end=1500"}, .expect = COMPLETE, .code = FIB_END_T_END,
     .band = 0.10, .gap_floor = -0.1, FLIPS(1),
     .why = "nearly rigid: one rigid-rod flip by t = 1500 (at t = 1370; t_end cut from the 3-flip "
            "6883); the rod does not buckle, so its k = 10 springs carry the whole axial viscous "
            "tension: length -6.0 %/+7.2 % of L0 (band 10 %), bonds down to 0.964 d (gap floor -0.1)"},
    {.name = "k=0", .keys = {"fiber.k=0"}, .expect = REFUSED_SET, .code = FIB_ERANGE, .blame = "fiber.k",
     .why = "just beyond k = 0.1: the valid range is k > 0"},
    {.name = "k=0.1", .keys = {"fiber.k=0.1"}, .expect = STOP, .code = FIB_END_BEAD_OVERLAP, .extra = x_bond_crushed,
     .why = "soft springs: the compressive viscous stress (~0.1 f0) crushes a bond; length down to "
            "0.59 L0, then neighbours 16 and 17 meet (t = 759)"},
    {.name = "N=2", .keys = {"fiber.N=2"}, .expect = COMPLETE, .code = FIB_END_MAX_FLIPS, .band = 0.05,
     .gap_floor = -0.1, FLIPS(3), .why = "dimer (no bending term): tumbles as a dumbbell, tau1 = 397.6; length +-0.2 %"},
    {.name = "N=3", .keys = {"fiber.N=3"}, .expect = COMPLETE, .code = FIB_END_MAX_FLIPS, .band = 0.05,
     .gap_floor = -0.1, FLIPS(3), .why = "shortest fiber with bending: tau1 = 537.2; length +-0.4 %"},
    {.name = "l0=1.0", .keys = {"fiber.l0=1.0"}, .expect = COMPLETE, .code = FIB_END_MAX_FLIPS, .band = 0.05,
     .gap_floor = -0.1, FLIPS(3),
     .why = "touching beads at rest (gap 0): like the default scene, tau1 = 2127.2; length "
            "-1.2 %/+3.5 %, beads overlapping by at most 0.026 d (overlap-regularised RPY)"},
    {.name = "z0=a-0.01", .keys = {"fiber.z0=0.49"}, .expect = REFUSED_VALIDATE, .code = FIB_EGEOMETRY,
     .blame = "fiber.z0", .why = "the neighbour of z0 = a + 0.01 outside the valid range: bead centres below a"},
    {.name = "z0=a+0.01", .keys = {"fiber.z0=0.51", "run.t_end=1000"}, .expect = COMPLETE, .code = FIB_END_T_END,
     .band = 0.05, .gap_floor = -0.1,
     .why = "gap 0.01 d above the wall z = 0: the wall rung damps EVERY term of a bead's velocity "
            "(b_i -> 0) as its centre reaches the wall (doc/accuracy.md, 'Near the wall'), so its z can only "
            "decay towards 0, never cross it. t_end 1000 covers the approach (bead 20 sinks to "
            "z = 0.34 with that damping; the flip that follows near t = 1500 folds the fiber "
            "against the wall, non-neighbours down to 0.56 d: a far-field limitation outside this "
            "row). FAILS with lib as of 9b1a9da: wall-contact at t = 498.6 (bead 20), driven by the "
            "undamped free-space stresslet coupling (see the report)"},
    {.name = "z0=h-a-0.01", .keys = {"fiber.z0=49.49", "run.t_end=1000"}, .expect = COMPLETE,
     .code = FIB_END_T_END, .band = 0.05, .gap_floor = -0.1,
     .why = "the mirror image of z0 = a + 0.01 at the top wall; same expectation and, as of "
            "9b1a9da, the same failure (wall-contact at t = 498.6)"},
    {.name = "z0=h/2", .keys = {"fiber.z0=25"}, .expect = COMPLETE, .code = FIB_END_T_END, .band = 1e-9,
     .gap_floor = 0.0499, FLIPS(0), .extra = x_stays_on_centreline,
     .why = "on the centreline (no strain): translates straight at rest length to t_end = 20000"},
    {.name = "h=3,auto", .keys = {"channel.h=3", "fiber.z0=1.5"}, .expect = REFUSED_VALIDATE,
     .code = FIB_EREFUSED, .blame = "model.rung",
     .why = "auto picks rpy-wall2, which refuses channels narrower than 6 d (superposed images not "
            "positive definite)"},
    {.name = "h=3,rpy", .keys = {"channel.h=3", "fiber.z0=1.5", "model.rung=rpy"}, .expect = COMPLETE,
     .code = FIB_END_T_END, .band = 1e-9, .gap_floor = 0.0499, FLIPS(0), .extra = x_stays_on_centreline,
     .why = "the same scene on rpy (walls ignored hydrodynamically) is accepted; on the centreline "
            "of the 3 d slit it translates straight to t_end = 20000"},
    {.name = "vm=1e3", .keys = {"flow.vm=1e3", "run.t_end=20", "run.dt_out=0.01"}, .expect = STOP,
     .code = FIB_END_BEAD_OVERLAP, .extra = x_bond_crushed,
     .why = "t_end, dt_out scaled by 1/vm (20, 0.01): equivalent to k = 0.01, A = 5e-4 at vm = 1, "
            "softer than k = 0.1: stretched to 1.24 L0, then neighbours 17 and 18 meet at t = 0.94"},
    {.name = "folded", .keys = {"run.t_end=1000"}, .expect = COMPLETE, .code = FIB_END_T_END, .band = 0.05,
     .gap_floor = -0.2, .start = fold_start,
     .why = "hairpin from a custom state (fold_start): bending opens it, straight (end-to-end "
            ">= 0.95 (N - 1) l0) by t = 1000; non-neighbours never closer than 0.89 d; length "
            "-0.5 %/+2.3 %"},
    {.name = "cross,symmetric", .keys = {"fiber.z0=25", "fiber.tilt=" PI_2, "run.t_end=500"}, .expect = COMPLETE,
     .code = FIB_END_T_END, .band = 0.05, .gap_floor = -0.1, FLIPS(0), .extra = x_mirror_symmetric,
     .why = "normal to the flow, centred on the centreline: bends into a symmetric U (dz 19.95 -> "
            "9.0, steady by t ~ 2000), dx = 0 by symmetry, no flip. FAILS with lib as of 9b1a9da: "
            "sign changes of round-off in dx (|dx| ~ 1e-15) are counted as flips (max-flips at "
            "t ~ 10-17, depending on the build; see the report)"},
    {.name = "cross,offset", .keys = {"fiber.z0=20", "fiber.tilt=" PI_2}, .expect = COMPLETE,
     .code = FIB_END_MAX_FLIPS, .band = 0.05, .gap_floor = -0.1, FLIPS(3),
     .why = "normal to the flow across the centreline, 5 d off it: tumbles, tau1 = 4382; length "
            "-1.0 %/+3.2 %"},
    {.name = "cross,offset,bsimp", .keys = {"fiber.z0=20", "fiber.tilt=" PI_2, "run.stepper=bsimp", "run.t_end=50"},
     .expect = COMPLETE, .code = FIB_END_T_END, .band = 0.05, .gap_floor = -0.1,
     .why = "the same start on bsimp must integrate like any other (from x = 0 exactly it takes 10 "
            "steps to t = 50, length +3.2 %). FAILS with lib as of 9b1a9da: step-underflow at "
            "t = 3.3e-13: every bead's x is s_i cos(pi/2) ~ 1e-16, not 0, and GSL bsimp's runaway "
            "test weighs each component by |y_i| (see the report)"},
    {.name = "rtol=1e-1", .keys = {"run.rtol=1e-1"}, .expect = STOP, .code = FIB_END_BEAD_OVERLAP,
     .why = "rtol 0.1 of |z| ~ 15 admits position errors of ~1 d per step: msbdf crushes an end bond "
            "(beads 1 and 2 at 0.40 d, t = 3331) and the run stops as bead-overlap instead of going "
            "on with garbage (bsimp and rk4imp happen to stay accurate)"},
    /* ---- long (> ~1 s) ---- */
    {.name = "k=1e4", .keys = {"fiber.k=1e4", "run.t_end=1500"}, .expect = COMPLETE, .code = FIB_END_T_END,
     .band = 1e-3, .gap_floor = 0.04, FLIPS(1), .is_long = 1,
     .why = "stiffest springs (rate ~ mu0 k ~ 3e3): one flip by t = 1500 (at t = 967); length "
            "+-3e-5 (band 1e-3); 6183 steps, 2.3 s (t_end cut from the 3-flip 5894: 7.3 s)"},
    {.name = "N=200", .keys = {"fiber.N=200", "run.t_end=100"}, .expect = COMPLETE, .code = FIB_END_T_END,
     .band = 0.05, .gap_floor = 0.0, FLIPS(0), .is_long = 1,
     .why = "long fiber (400 unknowns, dense 600 x 600 mobility in the Jacobian): finite, at rest "
            "length to 4e-5 by t_end = 100 (cut: ~25 ms per step), 1.4 s"},
    {.name = "vm=1e-6", .keys = {"flow.vm=1e-6", "run.t_end=1.5e9", "run.dt_out=1e7"}, .expect = COMPLETE,
     .code = FIB_END_T_END, .band = 1e-4, .gap_floor = 0.0499, FLIPS(1), .extra = x_rigid_time_scale, .is_long = 1,
     .why = "t_end, dt_out scaled by 1/vm (1.5e9, 1e7): a rigid rod, one flip at t vm = 1382 as "
            "the A = 1e3 fiber at vm = 1 (1370); 4.6 s + 0.8 s for the reference"},
    {.name = "rtol=1e-12", .keys = {"run.rtol=1e-12"}, .expect = COMPLETE, .code = FIB_END_MAX_FLIPS, .band = 0.05,
     .gap_floor = -0.1, FLIPS(3), .extra = x_tau_default, .is_long = 1,
     .why = "tight rtol (the default atol 1e-9 then dominates): the default scene's 3 flips, "
            "tau1 = 2453.4; 1.8 s"},
    {.name = "rkf45,k=1e4", .keys = {"fiber.k=1e4", "run.stepper=rkf45", "run.max_steps=2000"}, .expect = STOP,
     .code = FIB_END_MAX_STEPS, .extra = x_explicit_budget, .is_long = 1,
     .why = "explicit stepper on the stiffest scene: stability-bound steps (~1e-3), so the budget "
            "run.max_steps = 2000 ends it at t = 2.1 (3 flips would take ~6e6 steps, ~1 h); 1.3 s"},
};
#define N_CASES (sizeof cases / sizeof cases[0])

static size_t n_short(void) {
  size_t n = 0;
  while (n < N_CASES && !cases[n].is_long) n++;
  return n;
}

/* The checks every outcome shares. */
static void check_outcome(const extreme_case *c, const fib_scene *s, const fib_run_summary *sum, const rec *r) {
  const char *got = fib_end_word(sum->end), *want = fib_end_word(c->code);
  ck_assert_msg(sum->end == c->code, "%s: ended %s, expected %s (t = %.9g: %s)", c->name, got, want,
                sum->t_final, sum->detail);
  ck_assert_msg(r->frames >= 1 && !r->nonfinite, "%s: non-finite frame (%zu frames)", c->name, r->frames);
  ck_assert_double_eq(r->t_last, sum->t_final); /* the final state is a frame */
  if (c->code != FIB_END_WALL_CONTACT)
    ck_assert_msg(r->zmin >= 0.0 && (s->walls < 2 || r->zmax <= s->h), "%s: a bead beyond a wall: z in [%.9g, %.9g]",
                  c->name, r->zmin, r->zmax);
  if (c->expect == STOP) {
    ck_assert_msg(sum->t_final < s->t_end, "%s: stopped at t_end", c->name);
  } else {
    ck_assert_msg(r->zmin > 0.0 && (s->walls < 2 || r->zmax < s->h), "%s: z in [%.9g, %.9g]", c->name, r->zmin,
                  r->zmax);
    ck_assert_msg(r->lmin >= 1.0 - c->band && r->lmax <= 1.0 + c->band,
                  "%s: length/L0 in [%.9g, %.9g], band +-%g", c->name, r->lmin, r->lmax, c->band);
    ck_assert_msg(r->gap_min > c->gap_floor, "%s: min_gap %.9g <= %g", c->name, r->gap_min, c->gap_floor);
    if (c->check_flips)
      ck_assert_msg(sum->fiber[0].n_flips == (size_t)c->flips, "%s: %zu flips, expected %ld (first at %.9g)",
                    c->name, sum->fiber[0].n_flips, c->flips,
                    sum->fiber[0].n_flips ? sum->fiber[0].flips[0] : NAN);
  }
  if (c->extra) c->extra(c, s, sum, r);
}

/* ---- the generic row test -------------------------------------------------- */

static void run_row(const extreme_case *c) {
  fib_scene *s;
  char msg[512], bad[64];
  int at_set;
  int st = scene_try(c->keys, &s, msg, sizeof msg, bad, sizeof bad, &at_set);
  if (c->expect == REFUSED_SET || c->expect == REFUSED_VALIDATE) {
    ck_assert_msg(st == c->code && at_set == (c->expect == REFUSED_SET),
                  "%s: %s returned %s (%s: %s), expected %s from %s", c->name,
                  at_set ? "fib_scene_set" : "fib_scene_validate", fib_strerror(st), bad, msg, fib_strerror(c->code),
                  c->expect == REFUSED_SET ? "fib_scene_set" : "fib_scene_validate");
    ck_assert_msg(msg[0] != '\0', "%s: refusal without a message", c->name);
    ck_assert_msg(strcmp(bad, c->blame) == 0, "%s: the refusal names %s, expected %s (%s)", c->name, bad, c->blame,
                  msg);
    fib_scene_free(s);
    return;
  }
  ck_assert_msg(st == FIB_SUCCESS, "%s: scene refused (%s): %s: %s", c->name, fib_strerror(st), bad, msg);
  if (c->start) {
    c->start(c, s);
  } else {
    rec r;
    fib_run *run = run_scene(c->name, s, &r);
    check_outcome(c, s, fib_run_get_summary(run), &r);
    fib_run_free(run);
  }
  fib_scene_free(s);
}

START_TEST(test_extreme_short) { run_row(&cases[_i]); }
END_TEST

START_TEST(test_extreme_long) { run_row(&cases[n_short() + (size_t)_i]); }
END_TEST

/* The table is sorted: short rows, then long ones. */
START_TEST(test_table_sorted) {
  for (size_t k = n_short(); k < N_CASES; k++) ck_assert_msg(cases[k].is_long, "row %s out of order", cases[k].name);
}
END_TEST

static Suite *extremes_suite(void) {
  Suite *s = suite_create("extremes");
  TCase *tc = tcase_create("extremes");
  tcase_set_tags(tc, "extremes");
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, test_table_sorted);
  tcase_add_loop_test(tc, test_extreme_short, 0, (int)n_short());
  suite_add_tcase(s, tc);
  TCase *tl = tcase_create("extremes-long");
  tcase_set_tags(tl, "extremes long");
  tcase_set_timeout(tl, 300);
  tcase_add_loop_test(tl, test_extreme_long, 0, (int)(N_CASES - n_short()));
  suite_add_tcase(s, tl);
  return s;
}

FIB_CHECK_MAIN(extremes_suite)
