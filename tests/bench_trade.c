/* bench_trade.c -- the speed/accuracy trade of `make bench` (issue 4): every
 * rung that accepts a scene x GSL steppers x tolerances, each run timed and its
 * tumbling times and final z_mid compared against tight-tolerance references.
 *
 * Scenes (the embedded defaults of doc/model.md section 10 otherwise, always
 * without run.max_flips, so that every run integrates the same time span):
 *   default    N = 20, A = 0.5, k = 10, l0 = 1.05, h = 50, z0 = 15, vm = 1,
 *              t_end = 6500 (rpy-wall2 flips at 965, 3419, 5917; rpy at 901,
 *              3103, 5305: three flips, so tau1 and tau2, for every tumbling rung)
 *   near-wall  the same with z0 = 5, t_end = 3500 (rpy-wall2 flips at 508,
 *              1681, 2942; rpy at 385, 1400, 2416)
 *   stiff      the default scene with k = 100 (a ten times faster spring
 *              mode), the default rung only, rkf45, rk4imp and msbdf: where
 *              the implicit-explicit ratio of the trade issue is measured
 *              beyond the mildly stiff default (stiff_runs below)
 * `free` never tumbles: its rows have no tau (NaN) but do have z_mid.
 *
 * Grid: rtol = 1e-3 ... 1e-10 (one per decade), atol = 1e-2 rtol (the ratio of
 * the provisional default 1e-7 / 1e-9: bead coordinates are O(1..30) d, so the
 * relative part governs every position and atol only matters near zero);
 * steppers rkf45 rk8pd rk2imp rk4imp bsimp msbdf, the implicit ones with
 * run.jacobian = frozen, plus msbdf with jacobian = fd at 1e-4, 1e-6, 1e-8,
 * all at the scene's run.dt_out = 10 with the default run.output_at =
 * interpolate (no step shortened to land on an output time; rk8pd and bsimp
 * land on them anyway); on the default scene also rkf45, rk4imp, msbdf with
 * run.output_at = steps ("steps": every output time a step end, which is
 * what limited msbdf before interpolated output).
 * Tolerances of one stepper run loose to tight; after a run hits its wall-clock
 * cap (run.max_wall_s) the tighter ones are skipped (rows with status
 * "skipped").  A rung whose velocity evaluation costs more than SLOW_US (a
 * dense-solve rung such as `lub`; --slow-us) gets only rk4imp, bsimp, msbdf at
 * 1e-4, 1e-6, 1e-8 and msbdf/fd at 1e-6.  A global budget (--budget, default
 * 1500 s) skips what is left when it runs out, so `make bench` stays under 30
 * minutes whatever rungs are registered.
 *
 * Errors: numerical error against the reference of the SAME rung and scene,
 * rk8pd at rtol 1e-12 (atol 1e-14): high order and, at that tolerance,
 * accuracy- rather than stability-limited; a second reference of a different
 * family (bsimp, semi-implicit extrapolation, 1e-12) measures the error floor
 * (|ref - check|, columns floor_*).  For slow rungs: bsimp 1e-11 against msbdf
 * 1e-11.  Model error: the rung's reference against the reference of the most
 * accurate rung accepting the scene (the last one in the registry, which is
 * ordered cheapest first: rpy-wall2 in the channel, lub when it exists).
 *
 * Usage: bench_trade [--out=FILE.csv] [--scenes=A,B] [--cap=S] [--budget=S] [--slow-us=US] [--quick]
 * (--scenes: a subset of the scenes, comma-separated; the scenes are
 * independent, so make bench runs two processes and merges their tables)
 * Writes FILE.csv (default out/bench/trade.csv) at the end; one progress line
 * per run on stderr.  Timings are CPU seconds of this process (clock()) and
 * wall seconds, set OPENBLAS_NUM_THREADS=1. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "fibflow.h"
#include "bench_util.h"

#define SLOW_US 220.0 /* default --slow-us: us per velocity evaluation above which a rung is "slow"
                      * (N = 20; measured by us_per_eval: lub 400 on an Intel Xeon VM, 470 on an
                      * AMD EPYC one; rpy-wall2 50 and 110: about a factor 2 from either) */
#define REF_CAP 5.0   /* a reference run gets REF_CAP times the per-run cap */
#define MAX_FLIPS_KEPT 16

typedef struct scene_def {
  const char *name;
  double z0, t_end;
  double k; /* fiber.k; 0: the default */
  int stiff; /* the default rung only, steppers of stiff_runs[], references bsimp 1e-12 and msbdf 1e-11 */
} scene_def;

static const scene_def scenes[] = {
    {"default", 15.0, 6500.0, 0.0, 0},
    {"near-wall", 5.0, 3500.0, 0.0, 0},
    {"stiff", 15.0, 6500.0, 100.0, 1},
};
#define N_SCENES (sizeof scenes / sizeof scenes[0])

static const char *const steppers[] = {"rkf45", "rk8pd", "rk2imp", "rk4imp", "bsimp", "msbdf"};
#define N_STEPPERS (sizeof steppers / sizeof steppers[0])
static const char *const slow_steppers[] = {"rk4imp", "bsimp", "msbdf"};
#define N_SLOW_STEPPERS (sizeof slow_steppers / sizeof slow_steppers[0])

/* The stiff scene (fiber.k = 100): rkf45 is held by stability to steps ten
 * times shorter than at k = 10 (40 s a run on the development VM whatever
 * rtol), so it gets rtol 1e-3 ... 1e-5, rk4imp 1e-4 ... 1e-7, msbdf the full
 * grid.  rk8pd at 1e-12 would take 90 s here: the references are bsimp 1e-12
 * against msbdf 1e-11 (two families; bsimp agrees with rk8pd 1e-12 to 2e-11
 * in tau1). */
typedef struct stiff_run {
  const char *stepper;
  size_t first, n; /* tolerances tols_full[first .. first + n - 1] */
} stiff_run;
static const stiff_run stiff_runs[] = {{"rkf45", 0, 3}, {"rk4imp", 1, 4}, {"msbdf", 0, 8}};
#define N_STIFF_RUNS (sizeof stiff_runs / sizeof stiff_runs[0])

/* Roles of a row. */
enum { ROLE_REF, ROLE_CHECK, ROLE_GRID, ROLE_FD, ROLE_STEPS };
static const char *const role_name[] = {"ref", "ref-check", "grid", "fd", "steps"};

/* Steppers of the steps variant (default scene only): run.output_at = steps,
 * every output time a step end, against the interpolated output of the grid. */
static const char *const steps_steppers[] = {"rkf45", "rk4imp", "msbdf"};
#define N_STEPS_STEPPERS (sizeof steps_steppers / sizeof steps_steppers[0])

typedef struct rec {
  size_t scene;
  const char *rung, *stepper, *jac; /* jac: "frozen", "fd" or "-" (explicit) */
  double rtol, atol, cap_s;
  double dt_out;        /* 0: the scene's (10) */
  int role;
  int ran;              /* 0: skipped */
  const char *skip_why; /* when skipped */
  int end, capped, ok;  /* ok: a normal end (t-end) */
  double t_final, cpu_s, wall_s;
  unsigned long steps, rhs, njac;
  size_t n_flips;
  double flips[MAX_FLIPS_KEPT];
  double tau1, tau2, zmid, t_last;
} rec;

typedef struct rec_list {
  rec *a;
  size_t n, cap;
} rec_list;

static rec *push(rec_list *L) {
  if (L->n == L->cap) {
    size_t c = L->cap ? 2 * L->cap : 64;
    rec *a = realloc(L->a, c * sizeof *a);
    if (!a) {
      fprintf(stderr, "bench_trade: out of memory\n");
      exit(1);
    }
    L->a = a;
    L->cap = c;
  }
  rec *r = &L->a[L->n++];
  memset(r, 0, sizeof *r);
  r->tau1 = r->tau2 = r->zmid = r->t_last = NAN;
  return r;
}

/* Last frame seen (the run always delivers its final state as a frame). */
typedef struct last_frame {
  double t, zmid;
} last_frame;

static int on_frame(void *ctx, const fib_frame *fr) {
  last_frame *lf = ctx;
  lf->t = fr->t;
  lf->zmid = fr->obs[FIB_OBS_Z_MID * fr->n_fibers + 0];
  return 0;
}

static int set(fib_scene *s, const char *key, const char *val) {
  char msg[256];
  int st = fib_scene_set(s, key, val, msg, sizeof msg);
  if (st) fprintf(stderr, "bench_trade: %s = %s: %s\n", key, val, msg);
  return st;
}

static int setd(fib_scene *s, const char *key, double v) {
  char buf[64];
  snprintf(buf, sizeof buf, "%.17g", v);
  return set(s, key, buf);
}

/* The scene of a scene definition and rung (not yet validated); NULL on error. */
static fib_scene *make_scene(const scene_def *d, const char *rung) {
  fib_scene *s = fib_scene_alloc();
  if (!s) return NULL;
  int st = setd(s, "fiber.z0", d->z0) || setd(s, "run.t_end", d->t_end) ||
           (d->k > 0.0 && setd(s, "fiber.k", d->k)) ||
           set(s, "run.max_flips", "0") || set(s, "run.max_steps", "0") ||
           (rung && set(s, "model.rung", rung));
  if (st) {
    fib_scene_free(s);
    return NULL;
  }
  return s;
}

/* One run of the grid: fills r (already holding scene/rung/stepper/tolerances). */
static int run_one(rec *r) {
  const scene_def *d = &scenes[r->scene];
  fib_scene *s = make_scene(d, r->rung);
  if (!s) return 1;
  int st = set(s, "run.stepper", r->stepper) || setd(s, "run.rtol", r->rtol) ||
           setd(s, "run.atol", r->atol) || setd(s, "run.max_wall_s", r->cap_s) ||
           (strcmp(r->jac, "-") && set(s, "run.jacobian", r->jac)) ||
           (r->dt_out > 0.0 && setd(s, "run.dt_out", r->dt_out)) ||
           (r->role == ROLE_STEPS && set(s, "run.output_at", "steps"));
  char msg[512], bad[64];
  if (!st && (st = fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg)))
    fprintf(stderr, "bench_trade: %s: %s\n", bad, msg);
  fib_run *run = st ? NULL : fib_run_alloc(s, &st, msg, sizeof msg);
  if (!run) {
    if (!st) st = 1;
    fprintf(stderr, "bench_trade: cannot set up %s/%s/%s: %s\n", d->name, r->rung, r->stepper, msg);
    fib_scene_free(s);
    return st;
  }
  last_frame lf = {NAN, NAN};
  fib_run_hooks hk = {on_frame, NULL, &lf, NULL};
  st = fib_run_execute(run, &hk, msg, sizeof msg);
  if (st) {
    fprintf(stderr, "bench_trade: run %s/%s/%s failed: %s\n", d->name, r->rung, r->stepper, msg);
  } else {
    const fib_run_summary *S = fib_run_get_summary(run);
    r->ran = 1;
    r->end = S->end;
    r->capped = S->end == FIB_END_WALL_CLOCK;
    r->ok = S->end == FIB_END_T_END;
    r->t_final = S->t_final;
    r->cpu_s = S->cpu_s;
    r->wall_s = S->wall_s;
    r->steps = S->n_steps;
    r->rhs = S->n_rhs;
    r->njac = S->n_jac;
    const fib_fiber_result *F = &S->fiber[0];
    r->n_flips = F->n_flips;
    for (size_t k = 0; k < F->n_flips && k < MAX_FLIPS_KEPT; k++) r->flips[k] = F->flips[k];
    if (F->n_flips >= 2) r->tau1 = F->tau[0];
    if (F->n_flips >= 3) r->tau2 = F->tau[1];
    r->t_last = lf.t;
    r->zmid = lf.zmid;
  }
  fib_run_free(run);
  fib_scene_free(s);
  return st;
}

static void progress(const rec *r, double t0) {
  if (!r->ran) {
    fprintf(stderr, "[%7.1f s] %-9s %-9s %-6s %-6s %-9s %.0e  skipped (%s)\n", bench_now() - t0,
            scenes[r->scene].name, r->rung, r->stepper, r->jac, role_name[r->role], r->rtol, r->skip_why);
    return;
  }
  fprintf(stderr,
          "[%7.1f s] %-9s %-9s %-6s %-6s %-9s %.0e  %-10s cpu %7.2f s  rhs %8lu  jac %6lu  flips %zu  tau1 %.9g\n",
          bench_now() - t0, scenes[r->scene].name, r->rung, r->stepper, r->jac, role_name[r->role], r->rtol,
          fib_end_word(r->end), r->cpu_s, r->rhs, r->njac, r->n_flips, r->tau1);
}

/* Microseconds per velocity evaluation of rung T on the scene's initial fiber. */
static double us_per_eval(const fib_mobility_type *T, const fib_scene *s) {
  size_t n = fib_scene_beads(s);
  double *r = malloc(3 * n * sizeof *r), *F = malloc(3 * n * sizeof *F), *U = malloc(3 * n * sizeof *U);
  fib_flow flow = {fib_flow_lookup(s->flow_type), s->vm, s->shear_rate, s->h};
  fib_mobility *m = fib_mobility_alloc(T, n, s->walls, s->h, &flow);
  double per = NAN;
  if (r && F && U && m) {
    fib_scene_initial_positions(s, r);
    for (size_t i = 0; i < 3 * n; i++) F[i] = sin(1.0 + (double)i);
    per = 1e6 * bench_seconds_per_eval(m, r, F, U, 0.05);
  }
  fib_mobility_free(m);
  free(r);
  free(F);
  free(U);
  return per;
}

/* The reference row (role) of (scene, rung), or NULL. */
static const rec *find_role(const rec_list *L, size_t scene, const char *rung, int role) {
  for (size_t i = 0; i < L->n; i++)
    if (L->a[i].scene == scene && L->a[i].role == role && !strcmp(L->a[i].rung, rung) && L->a[i].ran &&
        L->a[i].ok)
      return &L->a[i];
  return NULL;
}

static double rel(double x, double ref) { return (x - ref) / ref; }

static void machine(char *buf, size_t len) {
  snprintf(buf, len, "unknown");
  FILE *f = fopen("/proc/cpuinfo", "r");
  if (!f) return;
  char line[512], model[256] = "unknown";
  int cores = 0;
  while (fgets(line, sizeof line, f)) {
    if (!strncmp(line, "processor", 9)) cores++;
    if (!strncmp(line, "model name", 10) && !strcmp(model, "unknown")) {
      char *c = strchr(line, ':');
      if (c) {
        c++;
        while (*c == ' ') c++;
        snprintf(model, sizeof model, "%s", c);
        model[strcspn(model, "\n")] = 0;
      }
    }
  }
  fclose(f);
  snprintf(buf, len, "%s, %d logical cores", model, cores);
}

static void pr(FILE *f, double x) {
  if (isnan(x)) fputs(",nan", f);
  else fprintf(f, ",%.12g", x);
}

/* Runs of one stepper over tolerances tl[nt], loose to tight; after a run hits
 * the wall-clock cap the tighter ones are skipped.  jac "" picks frozen for
 * implicit steppers.  Returns the number of runs that could not be set up. */
static int sweep(rec_list *L, size_t sc, const char *rung, const char *stp, const char *jac, int role,
                 double dt_out, const double *tl, size_t nt, double cap, double t0, double budget) {
  int failures = 0;
  const char *skip = NULL;
  for (size_t q = 0; q < nt; q++) {
    rec *r = push(L);
    r->scene = sc;
    r->rung = rung;
    r->role = role;
    r->stepper = stp;
    r->jac = *jac ? jac : fib_ode_stepper_implicit(stp) ? "frozen" : "-";
    r->rtol = tl[q];
    r->atol = 1e-2 * tl[q];
    r->cap_s = cap;
    r->dt_out = dt_out;
    if (!skip && bench_now() - t0 > budget) skip = "global budget used up";
    if (skip) {
      r->skip_why = skip;
    } else {
      if (run_one(r)) failures++;
      if (r->capped) skip = "a looser tolerance hit the wall-clock cap";
    }
    progress(r, t0);
  }
  return failures;
}

/* The stiff scene's runs of one rung (see stiff_runs). */
static int stiff_scene(rec_list *L, size_t sc, const char *rung, const double *tols, int quick, double cap,
                       double t0, double budget) {
  int failures = 0;
  for (int role = ROLE_REF; role <= ROLE_CHECK; role++) {
    rec *r = push(L);
    r->scene = sc;
    r->rung = rung;
    r->role = role;
    r->stepper = role == ROLE_REF ? "bsimp" : "msbdf";
    r->jac = "frozen";
    r->rtol = role == ROLE_REF ? 1e-12 : 1e-11;
    r->atol = 1e-2 * r->rtol;
    r->cap_s = REF_CAP * cap;
    if (bench_now() - t0 > budget) r->skip_why = "global budget used up";
    else if (run_one(r)) failures++;
    progress(r, t0);
  }
  for (size_t j = 0; j < N_STIFF_RUNS; j++) {
    const stiff_run *q = &stiff_runs[j];
    failures += sweep(L, sc, rung, q->stepper, "", ROLE_GRID, 0.0, tols + (quick ? 0 : q->first),
                      quick ? 1 : q->n, cap, t0, budget);
  }
  return failures;
}

int main(int argc, char **argv) {
  const char *out = "out/bench/trade.csv";
  double cap = 60.0, budget = 1500.0, slow_us = SLOW_US;
  int quick = 0;
  int want[N_SCENES];
  for (size_t sc = 0; sc < N_SCENES; sc++) want[sc] = 1;
  for (int i = 1; i < argc; i++) {
    if (!strncmp(argv[i], "--scenes=", 9)) {
      /* a comma-separated subset, so that make bench can run scenes in parallel */
      for (size_t sc = 0; sc < N_SCENES; sc++) want[sc] = 0;
      for (const char *p = argv[i] + 9; *p;) {
        size_t n = strcspn(p, ","), sc = 0;
        while (sc < N_SCENES && (strlen(scenes[sc].name) != n || strncmp(scenes[sc].name, p, n))) sc++;
        if (sc == N_SCENES) {
          fprintf(stderr, "bench_trade: --scenes: unknown scene '%.*s' (default, near-wall, stiff)\n", (int)n, p);
          return 2;
        }
        want[sc] = 1;
        p += n + (p[n] == ',');
      }
    } else if (!strncmp(argv[i], "--out=", 6)) out = argv[i] + 6;
    else if (!strncmp(argv[i], "--cap=", 6)) cap = atof(argv[i] + 6);
    else if (!strncmp(argv[i], "--budget=", 9)) budget = atof(argv[i] + 9);
    else if (!strncmp(argv[i], "--slow-us=", 10)) slow_us = atof(argv[i] + 10);
    else if (!strcmp(argv[i], "--quick")) quick = 1;
    else {
      fprintf(stderr, "usage: bench_trade [--out=FILE.csv] [--scenes=A,B] [--cap=S] [--budget=S] [--slow-us=US] [--quick]\n");
      return 2;
    }
  }
  FILE *fo = fopen(out, "w");
  if (!fo) {
    fprintf(stderr, "bench_trade: cannot write %s\n", out);
    return 1;
  }
  double t0 = bench_now();
  rec_list L = {NULL, 0, 0};
  static const double tols_full[] = {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
  static const double tols_quick[] = {1e-3, 1e-6};
  static const double tols_slow[] = {1e-4, 1e-6, 1e-8};
  static const double tols_fd[] = {1e-4, 1e-6, 1e-8};
  const double *tols = quick ? tols_quick : tols_full;
  size_t ntol = quick ? 2 : sizeof tols_full / sizeof tols_full[0];
  char rungs_doc[N_SCENES][512];
  const char *top[N_SCENES];
  double dt_default[N_SCENES];
  int failures = 0;

  for (size_t sc = 0; sc < N_SCENES; sc++) {
    top[sc] = NULL;
    rungs_doc[sc][0] = 0;
    dt_default[sc] = 0.0;
  }
  for (size_t sc = 0; sc < N_SCENES; sc++) {
    const scene_def *d = &scenes[sc];
    if (!want[sc]) continue;
    fib_scene *base = make_scene(d, NULL);
    char msg[256], bad[64];
    if (!base || fib_scene_validate(base, bad, sizeof bad, msg, sizeof msg)) {
      fprintf(stderr, "bench_trade: scene %s invalid: %s\n", d->name, base ? msg : "out of memory");
      return 1;
    }
    top[sc] = NULL;
    dt_default[sc] = base->dt_out;
    rungs_doc[sc][0] = 0;
    for (size_t k = 0; fib_mobility_registry[k]; k++) {
      const fib_mobility_type *T = fib_mobility_registry[k];
      if (fib_mobility_accepts(T, base, msg, sizeof msg) != FIB_SUCCESS) continue;
      if (d->stiff) {
        /* one rung: no model reference */
        if (strcmp(T->name, base->rung_resolved)) continue;
        snprintf(rungs_doc[sc], sizeof rungs_doc[sc], "%s (the default rung only; rkf45 rtol 1e-3 ... 1e-5, "
                 "rk4imp 1e-4 ... 1e-7, msbdf 1e-3 ... 1e-10; references bsimp 1e-12 and msbdf 1e-11)", T->name);
        failures += stiff_scene(&L, sc, T->name, tols, quick, cap, t0, budget);
        continue;
      }
      top[sc] = T->name;
      double us = us_per_eval(T, base);
      int slow = us > slow_us;
      size_t len = strlen(rungs_doc[sc]);
      snprintf(rungs_doc[sc] + len, sizeof rungs_doc[sc] - len, "%s%s (%.3g us/eval%s)", len ? ", " : "",
               T->name, us, slow ? ", slow: rk4imp bsimp msbdf at 1e-4 1e-6 1e-8 only, references bsimp and msbdf 1e-11" : "");
      /* References first: a primary and a check of another family. */
      for (int role = ROLE_REF; role <= ROLE_CHECK; role++) {
        rec *r = push(&L);
        r->scene = sc;
        r->rung = T->name;
        r->role = role;
        r->stepper = slow ? (role == ROLE_REF ? "bsimp" : "msbdf") : (role == ROLE_REF ? "rk8pd" : "bsimp");
        r->jac = fib_ode_stepper_implicit(r->stepper) ? "frozen" : "-";
        r->rtol = slow ? 1e-11 : 1e-12;
        r->atol = 1e-2 * r->rtol;
        r->cap_s = REF_CAP * cap;
        if (bench_now() - t0 > budget) r->skip_why = "global budget used up";
        else if (run_one(r)) failures++;
        progress(r, t0);
      }
      size_t ns = slow ? N_SLOW_STEPPERS : N_STEPPERS;
      const double *tl = slow ? tols_slow : tols;
      size_t nt = slow ? 3 : ntol;
      for (size_t j = 0; j < ns; j++)
        failures += sweep(&L, sc, T->name, slow ? slow_steppers[j] : steppers[j], "", ROLE_GRID, 0.0, tl, nt,
                          cap, t0, budget);
      /* msbdf with the finite-difference Jacobian, to show what the frozen one saves. */
      failures += sweep(&L, sc, T->name, "msbdf", "fd", ROLE_FD, 0.0, slow ? tols_fd + 1 : tols_fd,
                        quick || slow ? 1 : sizeof tols_fd / sizeof tols_fd[0], cap, t0, budget);
      /* Steps landing on output times (default scene only): what interpolation saves. */
      if (sc == 0)
        for (size_t j = 0; j < (slow ? 0 : N_STEPS_STEPPERS); j++)
          failures += sweep(&L, sc, T->name, steps_steppers[j], "", ROLE_STEPS, 0.0, tl, nt, cap, t0, budget);
    }
    fib_scene_free(base);
  }
  double total = bench_now() - t0;

  /* The table. */
  char mach[384];
  machine(mach, sizeof mach);
  time_t tnow = time(NULL);
  char date[64];
  strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", gmtime(&tnow));
  fprintf(fo,
          "# bench_trade (fibflow %s, git %s): speed against accuracy, one row per run.\n"
          "# machine: %s; date %s; total wall %.1f s; per-run cap run.max_wall_s = %g s (references %g s); budget %g s%s\n",
          fib_version(), fib_git_revision(), mach, date, total, cap, REF_CAP * cap, budget,
          quick ? "; QUICK (2 tolerances)" : "");
  for (size_t sc = 0; sc < N_SCENES; sc++) {
    if (!want[sc]) continue;
    char kdoc[48] = "";
    if (scenes[sc].k > 0.0) snprintf(kdoc, sizeof kdoc, ", fiber.k = %g", scenes[sc].k);
    fprintf(fo, "# scene %s: embedded defaults with fiber.z0 = %g%s, run.t_end = %g, run.max_flips = 0; rungs: %s; model reference: %s\n",
            scenes[sc].name, scenes[sc].z0, kdoc, scenes[sc].t_end, rungs_doc[sc], top[sc] ? top[sc] : "none");
  }
  fputs("# columns: scene, rung, stepper, jacobian (frozen | fd | - for explicit), rtol, atol (= 1e-2 rtol), dt_out,\n"
        "#   role (ref: the rung's reference, rk8pd 1e-12; ref-check: bsimp 1e-12, their difference is the floor (slow rungs:\n"
        "#   bsimp and msbdf 1e-11; the stepper column says which); grid; fd: msbdf with fd Jacobian;\n"
        "#   steps: run.output_at = steps, every output time a step end; the others interpolate),\n"
        "#   status (end word; skipped = not run), capped (1: hit the wall-clock cap or skipped after one),\n"
        "#   t_final, cpu_s (process CPU), wall_s, steps, rhs (RHS calls incl. event location and fd Jacobians), jac (Jacobian calls),\n"
        "#   n_flips, tau1, tau2 (first two tumbling times), z_mid (at the last frame, t_final),\n"
        "#   err_tau1, err_tau2 (signed relative numerical error: (x - ref)/ref, ref = same rung's reference),\n"
        "#   err_zmid (signed absolute, d; NaN unless the run reached t_end),\n"
        "#   floor_tau1, floor_tau2 (|ref - ref-check|/ref), floor_zmid (|ref - ref-check|, d),\n"
        "#   model_tau1, model_tau2, model_zmid (the rung's reference against the model reference rung's reference: rel, rel, d),\n"
        "#   tot_tau1, tot_tau2, tot_zmid (this run against the model reference: numerical + model error),\n"
        "#   flips (flip times, space separated)\n",
        fo);
  fputs("scene,rung,stepper,jacobian,rtol,atol,dt_out,role,status,capped,t_final,cpu_s,wall_s,steps,rhs,jac,n_flips,"
        "tau1,tau2,z_mid,err_tau1,err_tau2,err_zmid,floor_tau1,floor_tau2,floor_zmid,model_tau1,model_tau2,"
        "model_zmid,tot_tau1,tot_tau2,tot_zmid,flips\n",
        fo);
  size_t n_capped = 0, n_skipped = 0, n_bad = 0;
  for (size_t i = 0; i < L.n; i++) {
    const rec *r = &L.a[i];
    const rec *ref = find_role(&L, r->scene, r->rung, ROLE_REF);
    const rec *chk = find_role(&L, r->scene, r->rung, ROLE_CHECK);
    const rec *mref = top[r->scene] ? find_role(&L, r->scene, top[r->scene], ROLE_REF) : NULL;
    double nan = NAN;
    fprintf(fo, "%s,%s,%s,%s,%.0e,%.0e,%g,%s,%s,%d", scenes[r->scene].name, r->rung, r->stepper, r->jac, r->rtol,
            r->atol, r->dt_out > 0.0 ? r->dt_out : dt_default[r->scene], role_name[r->role], r->ran ? fib_end_word(r->end) : "skipped", r->capped || !r->ran);
    if (!r->ran) {
      n_skipped++;
      for (int c = 0; c < 22; c++) fputs(",nan", fo);
      fputs(",\n", fo);
      continue;
    }
    n_capped += (size_t)r->capped;
    n_bad += (size_t)(!r->ok && !r->capped);
    fprintf(fo, ",%.10g,%.4g,%.4g,%lu,%lu,%lu,%zu", r->t_final, r->cpu_s, r->wall_s, r->steps, r->rhs, r->njac,
            r->n_flips);
    pr(fo, r->tau1);
    pr(fo, r->tau2);
    pr(fo, r->zmid);
    pr(fo, ref ? rel(r->tau1, ref->tau1) : nan);
    pr(fo, ref ? rel(r->tau2, ref->tau2) : nan);
    pr(fo, ref && r->ok ? r->zmid - ref->zmid : nan);
    pr(fo, ref && chk ? fabs(rel(chk->tau1, ref->tau1)) : nan);
    pr(fo, ref && chk ? fabs(rel(chk->tau2, ref->tau2)) : nan);
    pr(fo, ref && chk ? fabs(chk->zmid - ref->zmid) : nan);
    pr(fo, ref && mref ? rel(ref->tau1, mref->tau1) : nan);
    pr(fo, ref && mref ? rel(ref->tau2, mref->tau2) : nan);
    pr(fo, ref && mref ? ref->zmid - mref->zmid : nan);
    pr(fo, mref ? rel(r->tau1, mref->tau1) : nan);
    pr(fo, mref ? rel(r->tau2, mref->tau2) : nan);
    pr(fo, mref && r->ok ? r->zmid - mref->zmid : nan);
    fputc(',', fo);
    for (size_t k = 0; k < r->n_flips && k < MAX_FLIPS_KEPT; k++) fprintf(fo, "%s%.10g", k ? " " : "", r->flips[k]);
    fputc('\n', fo);
  }
  fprintf(fo, "# capped (wall-clock): %zu runs; skipped: %zu runs; other abnormal ends: %zu runs\n", n_capped,
          n_skipped, n_bad);
  for (size_t i = 0; i < L.n; i++) {
    const rec *r = &L.a[i];
    if (r->ran && !r->capped && r->ok) continue;
    fprintf(fo, "#   %s %s %s %s %s rtol %.0e: %s\n", scenes[r->scene].name, r->rung, r->stepper, r->jac,
            role_name[r->role], r->rtol,
            !r->ran ? r->skip_why : r->capped ? "capped (wall-clock)" : fib_end_word(r->end));
  }
  int werr = ferror(fo);
  werr |= fclose(fo);
  fprintf(stderr, "bench_trade: %zu rows (%zu capped, %zu skipped, %zu other abnormal) in %.1f s -> %s\n", L.n,
          n_capped, n_skipped, n_bad, total, out);
  free(L.a);
  if (werr) {
    fprintf(stderr, "bench_trade: writing %s failed\n", out);
    return 1;
  }
  return failures ? 1 : 0;
}
