/* fibflow.c -- one simulation of a scene, written to an H5MD file.
 *
 *   fibflow [SCENE.ini] [--set section.key=value]... [-o OUT.h5] [--quiet]
 *   fibflow --continue OUT.h5 [--set run.t_end=T]... -o NEW.h5
 *   fibflow --replay OUT.h5 [--run ID] [--set section.key=value]... -o NEW.h5
 *   fibflow mobility [SCENE.ini] [--set section.key=value]...
 *   fibflow --help | --version (-h, -V)
 *
 * A thin layer over the library (style.md): read and validate the scene
 * (fib_ini), create the output, run, report.  Exit status: 0 when the run
 * ended with a recorded status (whichever: t-end, wall-contact, interrupted,
 * ...), 2 for bad input of any kind -- then one line on stderr and nothing
 * written --, 1 for an internal failure.  The output is written as OUT.part
 * and renamed at the end, so an existing OUT survives every failure.
 *
 * --continue reads the stored scene (/parameters/scene_text) and state
 * (/fibflow/continuation), copies the old frames into the new file and goes
 * on (fib_run_resume); --replay runs the stored scene again (README
 * "Continuing and replaying runs").  Neither writes over its input.
 *
 * `fibflow mobility` prints the dense mobility M and the ambient velocities
 * U_amb of the scene's initial configuration (U = M F + U_amb), in the
 * plain-text format that print_mobility documents in its header lines.
 */
#include <errno.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <sys/stat.h>
#include <gsl/gsl_errno.h>
#include <hdf5.h>
#include "fibflow.h"
#include "fib_ini.h"
#include "driver_util.h"

#define MOBILITY_BEADS_MAX 1000 /* the dense matrix has 9 B^2 entries */

/* The embedded default scene (doc/model.md section 10): the defaults, stopped
 * after three flips so that `fibflow` alone is a short demonstration. */
static const char default_scene_name[] = "(default scene)";
static const char default_scene[] =
    "; fibflow's default scene: the seed's standard run, stopped after 3 flips\n"
    "[run]\n"
    "max_flips = 3\n";

typedef struct options {
  int mobility;           /* the subcommand */
  const char *scene_file; /* NULL: the default scene */
  const char **sets;      /* --set arguments, in order */
  size_t n_sets;
  const char *out;        /* -o */
  int quiet, help, version;
  int force;              /* --force: replace a non-fibflow file, overwrite a stale .part */
  const char *cont;       /* --continue FILE */
  const char *replay;     /* --replay FILE */
  const char *run_id;     /* --run ID (a sweep file's run, with --replay) */
} options;

/* Set by SIGINT/SIGTERM; the run polls it and ends as "interrupted". */
static volatile sig_atomic_t interrupted = 0;
static void on_signal(int sig) {
  (void)sig;
  interrupted = 1;
}

static void install_signals(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  /* One-shot: a second Ctrl-C kills at once, for a run that is slow to stop. */
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}



/* ---- the command line ------------------------------------------------------ */

static const char usage_line[] =
    "usage: fibflow [SCENE.ini] [--set section.key=value]... [-o OUT.h5] [--force] [--quiet]\n"
    "       fibflow --continue OUT.h5 [--set run.t_end=T | run.max_flips=N]... -o NEW.h5\n"
    "       fibflow --replay OUT.h5 [--run ID] [--set section.key=value]... -o NEW.h5\n"
    "       fibflow mobility [SCENE.ini] [--set section.key=value]...\n"
    "       fibflow --help | --version\n";

/* Parse argv into o; on error print one line and return 2. */
static int parse_args(int argc, char **argv, options *o) {
  int i = 1;
  if (argc > 1 && strcmp(argv[1], "mobility") == 0) {
    o->mobility = 1;
    i = 2;
  }
  int only_files = 0;
  for (; i < argc; i++) {
    const char *a = argv[i];
    if (!only_files && a[0] == '-' && a[1]) {
      const char *val = NULL;
      if (strcmp(a, "--") == 0) {
        only_files = 1;
        continue;
      } else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
        o->help = 1;
      } else if (strcmp(a, "-V") == 0 || strcmp(a, "--version") == 0) {
        o->version = 1;
      } else if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
        o->quiet = 1;
      } else if (strcmp(a, "--force") == 0) {
        o->force = 1;
      } else if (strcmp(a, "--continue") == 0 || strcmp(a, "--replay") == 0 || strcmp(a, "--run") == 0) {
        val = i + 1 < argc ? argv[++i] : NULL;
        if (!val) return driver_say(EXIT_BAD_INPUT, "fibflow: %s needs %s", a, a[2] == 'r' && a[3] == 'u' ? "a run id" : "a file name");
        if (o->mobility) return driver_say(EXIT_BAD_INPUT, "fibflow mobility: %s: not an option here", a);
        if (a[2] == 'c') o->cont = val;
        else if (a[3] == 'e') o->replay = val;
        else o->run_id = val;
      } else if (strcmp(a, "--set") == 0 || strncmp(a, "--set=", 6) == 0) {
        val = a[5] == '=' ? a + 6 : (i + 1 < argc ? argv[++i] : NULL);
        if (!val) return driver_say(EXIT_BAD_INPUT, "fibflow: --set needs section.key=value");
        o->sets[o->n_sets++] = val;
      } else if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0 ||
                 strncmp(a, "--output=", 9) == 0) {
        val = a[1] == '-' && a[8] == '=' ? a + 9 : (i + 1 < argc ? argv[++i] : NULL);
        if (!val) return driver_say(EXIT_BAD_INPUT, "fibflow: %s needs a file name", a);
        if (o->mobility)
          return driver_say(EXIT_BAD_INPUT, "fibflow mobility: %s: not an option here (it prints to stdout)", a);
        o->out = val;
      } else {
        return driver_say(EXIT_BAD_INPUT, "fibflow: unknown option \"%s\" (see fibflow --help)", a);
      }
    } else if (o->cont || o->replay) {
      return driver_say(EXIT_BAD_INPUT, "fibflow: %s: no scene file with %s (the scene is the stored run's)", a,
                        o->cont ? "--continue" : "--replay");
    } else if (o->scene_file) {
      return driver_say(EXIT_BAD_INPUT, "fibflow: %s: a second scene file (one only; the first is %s)", a,
                  o->scene_file);
    } else {
      o->scene_file = a;
    }
  }
  if (o->cont && o->replay) return driver_say(EXIT_BAD_INPUT, "fibflow: --continue and --replay: one at a time");
  if ((o->cont || o->replay) && o->scene_file)
    return driver_say(EXIT_BAD_INPUT, "fibflow: %s: no scene file with %s (the scene is the stored run's)",
                      o->scene_file, o->cont ? "--continue" : "--replay");
  if (o->run_id && !o->replay) return driver_say(EXIT_BAD_INPUT, "fibflow: --run %s: only with --replay SWEEP.h5", o->run_id);
  return 0;
}


static void print_help(void) {
  fputs(usage_line, stdout);
  fputs("\n"
        "Simulates flexible bead-spring fibers in Stokes flow between walls and writes\n"
        "an H5MD file (doc/model.md section 7).  Without SCENE.ini the embedded default\n"
        "scene runs: the defaults below with run.max_flips = 3.\n"
        "\n"
        "  --set section.key=value  override one scene key (after the file; repeatable)\n"
        "  -o, --output FILE        output file (overrides output.file)\n"
        "      --force              replace an existing OUT.h5 that is not a fibflow\n"
        "                           output, and overwrite a stale OUT.h5.part\n"
        "      --continue OUT.h5    go on with the run of OUT.h5 where it stopped, into a\n"
        "                           new file (-o) holding the whole run: its frames, then\n"
        "                           the new ones; --set may change run.t_end, run.max_flips,\n"
        "                           run.max_steps and run.max_wall_s only\n"
        "      --replay OUT.h5      run again the scene stored in OUT.h5\n"
        "                           (/parameters/scene_text) into a new file (-o)\n"
        "      --run ID             with --replay of a fibflow-sweep file: the run /runs/ID\n"
        "  -q, --quiet              no progress line, no summary\n"
        "  -h, --help               this text\n"
        "  -V, --version            version and git revision\n"
        "  mobility                 print the dense mobility M and the ambient velocities\n"
        "                           U_amb of the initial configuration (U = M F + U_amb)\n"
        "                           as text: '#' header lines, \"bead i x y z\" lines, a\n"
        "                           \"matrix 3B 3B\" line and 3B rows, \"ambient i Ux Uy Uz\"\n"
        "                           lines; numbers %.17g\n"
        "\n"
        "Exit status: 0 the run ended with a recorded status (t-end, max-flips,\n"
        "wall-contact, ..., interrupted: see /fibflow status in the file); 2 bad input\n"
        "(one line on stderr, nothing written); 1 internal failure.  SIGINT or SIGTERM\n"
        "ends the run as \"interrupted\" and keeps the file; a second one kills at once.\n"
        "\n"
        "Scene keys (INI [section] key = value, or --set section.key=value; the\n"
        "section is what precedes the last dot).  Further fibers: [fiber.2], [fiber.3],\n"
        "... (fiber.K.key), numbered without gaps; unset keys take the [fiber] values.\n",
        stdout);
  const fib_scene_keyinfo *k = fib_scene_keys();
  printf("  %-24s %-11s %s\n", "key", "default", "meaning [unit]; valid values");
  for (size_t i = 0; k[i].key; i++) {
    int unit = k[i].unit[0] && strcmp(k[i].unit, "1") != 0;
    printf("  %-24s %-11s %s%s%s%s; %s\n", k[i].key, k[i].def, k[i].meaning, unit ? " [" : "",
           unit ? k[i].unit : "", unit ? "]" : "", k[i].valid);
  }
  printf("\nRungs (model.rung; auto picks the far-field rung of the walls):\n");
  for (size_t i = 0; fib_mobility_registry[i]; i++)
    printf("  %-12s %s\n", fib_mobility_registry[i]->name, fib_mobility_registry[i]->description);
  printf("\nFlows (flow.type):\n");
  for (size_t i = 0; fib_flow_types[i]; i++)
    printf("  %-12s %s\n", fib_flow_types[i]->name, fib_flow_types[i]->description);
  printf("\nSteppers (run.stepper, GSL odeiv2):");
  for (size_t i = 0; fib_ode_stepper_names[i]; i++) printf(" %s", fib_ode_stepper_names[i]);
  printf("\n");
}

/* ---- the scene ------------------------------------------------------------- */

/* Read, override and validate; on error print the one line and return 1 or 2. */
static int load_scene(const options *o, fib_ini **out) {
  char msg[2048];
  fib_ini *ini = fib_ini_alloc();
  if (!ini) return driver_say(EXIT_INTERNAL, "fibflow: out of memory");
  int st = o->scene_file ? fib_ini_read_file(ini, o->scene_file, msg, sizeof msg)
                         : fib_ini_read_text(ini, default_scene_name, default_scene, msg,
                                               sizeof msg);
  for (size_t i = 0; !st && i < o->n_sets; i++) st = fib_ini_set_arg(ini, o->sets[i], msg, sizeof msg);
  if (!st && o->out) st = fib_ini_set_option(ini, "-o", "output.file", o->out, msg, sizeof msg);
  if (!st) st = fib_ini_validate(ini, msg, sizeof msg);
  if (st) {
    fib_ini_free(ini);
    return driver_say(driver_exit_code(st), "%s", msg);
  }
  *out = ini;
  return 0;
}

/* ---- fibflow mobility ------------------------------------------------------ */

static int print_mobility(const options *o, fib_ini *ini) {
  const fib_scene *s = fib_ini_scene(ini);
  char msg[1024];
  size_t B = fib_scene_beads(s), d = 3 * B;
  if (B > MOBILITY_BEADS_MAX) {
    return driver_say(EXIT_BAD_INPUT, "fibflow mobility: %zu beads: at most %d (the matrix has 9 B^2 entries)", B, MOBILITY_BEADS_MAX);
  }
  int st;
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  if (!run) return driver_say(driver_exit_code(st), "fibflow: %s", msg);
  const fib_mobility *m = fib_run_mobility(run);
  double *r = malloc(d * sizeof *r), *M = malloc(d * d * sizeof *M), *U = malloc(d * sizeof *U);
  int code = 0;
  if (!r || !M || !U) {
    code = driver_say(EXIT_INTERNAL, "fibflow: out of memory");
    goto done;
  }
  fib_scene_initial_positions(s, r);
  if ((st = fib_mobility_assemble(m, r, M)) || (st = fib_mobility_ambient(m, r, U))) {
    code = driver_say(EXIT_INTERNAL, "fibflow mobility: the rung failed: %s", fib_strerror(st));
    goto done;
  }
  printf("# fibflow mobility: U = M F + U_amb at the initial configuration\n");
  printf("# scene: %s\n", o->scene_file ? o->scene_file : default_scene_name);
  printf("# rung: %s; beads: %zu; fibers: %zu; walls: %ld; h: %.17g\n", m->type->name, B,
         s->n_fibers, s->walls, s->h);
  printf("# flow: %s (vm %.17g, shear_rate %.17g)\n", s->flow_type, s->vm, s->shear_rate);
  printf("# units: lengths d, velocities v_m, forces f0 = pi eta d v_m; mu0 = 1/(6 pi eta a) = 1/3\n");
  printf("# format: B lines \"bead i x y z\" (i = 1..B, the fibers in order); a line\n"
         "#   \"matrix 3B 3B\", then 3B rows of 3B numbers: row 3(i-1)+c, column 3(j-1)+e\n"
         "#   holds dU_(i,c)/dF_(j,e) (c, e = x, y, z as 0, 1, 2); B lines\n"
         "#   \"ambient i Ux Uy Uz\" (v0, Faxen and the rung's stresslet terms)\n");
  for (size_t i = 0; i < B; i++)
    printf("bead %zu %.17g %.17g %.17g\n", i + 1, r[3 * i], r[3 * i + 1], r[3 * i + 2]);
  printf("matrix %zu %zu\n", d, d);
  for (size_t i = 0; i < d; i++)
    for (size_t j = 0; j < d; j++) printf("%.17g%c", M[i * d + j], j + 1 < d ? ' ' : '\n');
  for (size_t i = 0; i < B; i++)
    printf("ambient %zu %.17g %.17g %.17g\n", i + 1, U[3 * i], U[3 * i + 1], U[3 * i + 2]);
  if (fflush(stdout) || ferror(stdout))
    code = driver_say(EXIT_INTERNAL, "fibflow mobility: cannot write the output: %s", strerror(errno));
done:
  free(r);
  free(M);
  free(U);
  fib_run_free(run);
  return code;
}

/* ---- the run ------------------------------------------------------------- */

/* Seconds between progress lines when stderr is not a terminal (a batch log):
 * FIBFLOW_PROGRESS_S, else this. */
#define LOG_PROGRESS_S 60.0
static double log_progress_s = LOG_PROGRESS_S;

typedef struct driver {
  fib_h5 *w;
  int quiet, tty;
  double t_start, t_last_print;
  int printed;             /* a progress line is on the terminal */
  size_t n_frames;
  double z_first, z_last;  /* z_mid of fiber 1 at the first and last frame */
} driver;

/* The frame hook: note z_mid of fiber 1 for the summary, then write. */
static int on_frame(void *ctx, const fib_frame *fr) {
  driver *d = ctx;
  double z = fr->obs[FIB_OBS_Z_MID * fr->n_fibers];
  if (d->n_frames++ == 0) d->z_first = z;
  d->z_last = z;
  return fib_h5_frame(d->w, fr);
}

static void format_duration(double s, char *buf, size_t len) {
  if (!(s >= 0) || s > 1e8) snprintf(buf, len, "?");
  else if (s < 60) snprintf(buf, len, "%.0fs", s);
  else if (s < 3600) snprintf(buf, len, "%dm%02ds", (int)(s / 60), (int)s % 60);
  else snprintf(buf, len, "%dh%02dm", (int)(s / 3600), (int)(s / 60) % 60);
}

/* FLIPS_LISTED fibers' counts are listed one by one ("3,2,4"); beyond, the
 * line gives the range ("2..5 of 12 fibers") so that it stays one short line. */
#define FLIPS_LISTED 8
static void format_flips(const size_t *flips, size_t n, char *buf, size_t len) {
  size_t used = 0;
  buf[0] = '\0';
  if (n > FLIPS_LISTED) {
    size_t lo = flips[0], hi = flips[0];
    for (size_t f = 1; f < n; f++) {
      if (flips[f] < lo) lo = flips[f];
      if (flips[f] > hi) hi = flips[f];
    }
    snprintf(buf, len, "%zu..%zu of %zu fibers", lo, hi, n);
    return;
  }
  for (size_t f = 0; f < n && used < len; f++) {
    int k = snprintf(buf + used, len - used, "%s%zu", f ? "," : "", flips[f]);
    if (k < 0) return;
    used += (size_t)k;
  }
}

/* Progress: on a terminal after the first 2 s, rewritten in place at most
 * twice a second; in a log (stderr not a terminal) one plain line every
 * log_progress_s of wall time, so a batch job shows it is alive without
 * filling its log.  Lines come at output frames only (the run calls back
 * there), so a long run.dt_out spaces them further. */
static void on_progress(void *ctx, double t, double t_end, unsigned long steps, const size_t *flips,
                        size_t n_fibers) {
  driver *d = ctx;
  if (d->quiet) return;
  double now = now_s(), el = now - d->t_start;
  if (d->tty ? el < 2 || now - d->t_last_print < 0.5 : now - d->t_last_print < log_progress_s) return;
  d->t_last_print = now;
  char eta[32], fl[64], elapsed[32];
  format_duration(t > 0 ? el * (t_end - t) / t : -1, eta, sizeof eta);
  format_flips(flips, n_fibers, fl, sizeof fl);
  char line[200];
  snprintf(line, sizeof line, "t = %.6g / %.6g  steps %lu  flips %s  ETA %s", t, t_end, steps, fl, eta);
  if (d->tty) {
    fprintf(stderr, "\r%-72s", line);
    d->printed = 1;
  } else {
    format_duration(el, elapsed, sizeof elapsed);
    fprintf(stderr, "fibflow: %s  elapsed %s\n", line, elapsed);
  }
}

/* FIBFLOW_PROGRESS_S: seconds >= 0 (0: a line at every output frame). */
static int read_progress_env(void) {
  const char *v = getenv("FIBFLOW_PROGRESS_S");
  if (!v) return 0;
  char *end;
  errno = 0;
  double x = strtod(v, &end);
  while (end != v && (*end == ' ' || *end == '\t')) end++;
  if (end == v || *end || errno || !(x >= 0) || x > 1e9)
    return driver_say(EXIT_BAD_INPUT, "fibflow: FIBFLOW_PROGRESS_S = \"%s\": not a number of seconds in "
                      "[0, 1e9] (the interval of progress lines when stderr is not a terminal)", v);
  log_progress_s = x;
  return 0;
}

/* Up to `max` numbers of a list, "a, b, c, ..." */
static void list_times(const double *x, size_t n, char *buf, size_t len) {
  size_t used = 0, max = 6;
  buf[0] = '\0';
  for (size_t i = 0; i < n && i < max && used < len; i++) {
    int k = snprintf(buf + used, len - used, "%s%.6g", i ? ", " : "", x[i]);
    if (k < 0) return;
    used += (size_t)k;
  }
  if (n > max && used < len) snprintf(buf + used, len - used, ", ... (%zu)", n);
}

static void print_summary(const driver *d, const fib_run_summary *sum, const char *path) {
  fprintf(stderr, "fibflow: %s at t = %.6g: %s\n", fib_end_word(sum->end), sum->t_final,
          sum->detail[0] ? sum->detail : "-");
  for (size_t f = 0; f < sum->n_fibers && f < 10; f++) {
    const fib_fiber_result *fr = &sum->fiber[f];
    char flips[160], tau[160], dz[160];
    size_t m = fr->n_flips > 1 ? fr->n_flips - 1 : 0;
    list_times(fr->flips, fr->n_flips, flips, sizeof flips);
    list_times(fr->tau, m, tau, sizeof tau);
    list_times(fr->dz_mid, m, dz, sizeof dz);
    fprintf(stderr, "fibflow: fiber %zu: %zu flips%s%s%s%s\n", f + 1, fr->n_flips,
            fr->n_flips ? " at t = " : "", flips, m ? "; tau = " : "", m ? tau : "");
    /* Delta z_mid over each tumbling time: the migration the seed studies. */
    if (m) fprintf(stderr, "fibflow: fiber %zu: dz_mid per tau = %s\n", f + 1, dz);
    const char *why = fib_diag_dz_per_tau_note(fr->n_flips);
    if (why[0])
      fprintf(stderr, "fibflow: fiber %zu: dz_per_tau = nan: %s\n", f + 1, why);
    else
      fprintf(stderr, "fibflow: fiber %zu: dz_per_tau = %.6g (mean over tumbles 2 ... %zu)\n", f + 1,
              fr->dz_per_tau, m);
  }
  if (sum->n_fibers > 10) fprintf(stderr, "fibflow: (%zu more fibers)\n", sum->n_fibers - 10);
  if (d->n_frames)
    fprintf(stderr, "fibflow: dz_mid = %+.6g (fiber 1, last frame minus first)\n",
            d->z_last - d->z_first);
  fprintf(stderr, "fibflow: %lu steps, %lu RHS calls, %lu Jacobians, CPU %.3g s, wall %.3g s\n",
          sum->n_steps, sum->n_rhs, sum->n_jac, sum->cpu_s, sum->wall_s);
  fprintf(stderr, "fibflow: wrote %s\n", path);
}

/* What --continue and --replay bring along: the stored run's tree (its
 * frames are copied first when resuming), its state, and the input text. */
typedef struct origin_run {
  hid_t root;             /* the stored run's root group, or H5I_INVALID_HID */
  const fib_run_state *resume; /* go on from here (--continue), or NULL */
  const char *input;      /* /parameters/scene_input of the new file */
} origin_run;

static int run_scene(const options *o, fib_ini *ini, const char *command_line, const origin_run *from) {
  const fib_scene *s = fib_ini_scene(ini);
  char msg[1024], why[1024];
  int st;
  /* Allocate the run before anything is created: a scene the run cannot
   * take is still bad input with nothing written. */
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  if (!run) return driver_say(driver_exit_code(st), "fibflow: %s", msg);
  if (from && from->resume && (st = fib_run_resume(run, from->resume, msg, sizeof msg))) {
    fib_run_free(run);
    return driver_say(driver_exit_code(st), "fibflow: --continue %s: %s", o->cont, msg);
  }
  char *resolved = fib_ini_resolved_text(s, "fibflow: the resolved scene of this run (fibflow FILE reruns it)", NULL);
  if (!resolved) {
    fib_run_free(run);
    return driver_say(EXIT_BAD_INPUT, "fibflow: the scene cannot be written back as INI text (a word with a newline, "
                      "a leading or trailing blank, or \" ;\")");
  }

  /* From here a signal ends the run properly instead of killing the process. */
  install_signals();
  fib_provenance prov = {command_line, resolved, from ? from->input : fib_ini_text(ini)};
  fib_h5 *w = fib_h5_create(s->output_file, o->force ? FIB_OUTPUT_FORCE : 0, s, &prov, &st,
                            why, sizeof why);
  free(resolved);
  if (!w) {
    fib_run_free(run);
    fib_ini_report(ini, "output.file", st, why, msg, sizeof msg);
    return driver_say(st == FIB_ENOMEM ? EXIT_INTERNAL : EXIT_BAD_INPUT, "%s", msg);
  }
  /* Only now, with nothing left to refuse, so that bad input stays one line;
   * and even with --quiet, which silences progress, not advice. */
  if (driver_rtol_warning(ini, msg, sizeof msg)) driver_say(0, "%s", msg);
  driver d = {w, o->quiet, isatty(STDERR_FILENO), now_s(), 0, 0, 0, 0, 0};
  d.t_last_print = d.t_start;
  /* A continued run's file holds the whole run: the stored frames first. */
  if (from && from->resume && (st = fib_h5_read_frames(from->root, on_frame, &d, msg, sizeof msg))) {
    fib_h5_discard(w); /* nothing reaches the final name */
    fib_run_free(run);
    return driver_say(EXIT_INTERNAL, "fibflow: --continue: %s", msg);
  }
  fib_run_hooks hooks = {on_frame, on_progress, &d, &interrupted};
  int rst = fib_run_execute(run, &hooks, msg, sizeof msg);
  if (d.printed) fputc('\n', stderr);
  const fib_run_summary *sum = fib_run_get_summary(run);
  /* Finish and rename whatever happened, so a failed run keeps its frames. */
  char fmsg[1024] = "", cmsg[1024] = "";
  int fst = fib_h5_finish(w, sum, fmsg, sizeof fmsg);
  int cst = fib_h5_close(w, cmsg, sizeof cmsg);
  int code = 0;
  /* One line: a failed write is told by the writer (file, errno text, what
   * was kept), whichever call saw it first. */
  if (cst && (rst || fst)) code = driver_say(EXIT_INTERNAL, "fibflow: %s", cmsg);
  else if (rst) code = driver_say(EXIT_INTERNAL, "fibflow: the run failed: %s", msg[0] ? msg : fib_strerror(rst));
  else if (fst) code = driver_say(EXIT_INTERNAL, "fibflow: %s", fmsg);
  else if (cst) code = driver_say(EXIT_INTERNAL, "fibflow: %s", cmsg);
  if (!o->quiet && !cst) print_summary(&d, sum, s->output_file);
  fib_run_free(run);
  return code;
}

/* ---- --continue and --replay ------------------------------------------------ */

/* The keys --continue may change: how far the run goes, not what it is. */
static const char *const continue_keys[] = {"run.t_end", "run.max_flips", "run.max_steps", "run.max_wall_s", NULL};

/* 1 when a and b name the same existing file. */
static int same_file(const char *a, const char *b) {
  struct stat sa, sb;
  if (strcmp(a, b) == 0) return 1;
  return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* Ends a run may go on from: it stopped on a limit or was interrupted. */
static int continuable(const char *status) {
  static const char *const ok[] = {"t-end", "max-flips", "max-steps", "wall-clock", "interrupted", NULL};
  for (size_t i = 0; ok[i]; i++)
    if (strcmp(status, ok[i]) == 0) return 1;
  return 0;
}

/* Append "LINE\n" to *buf (malloc'd, grown); 0 or -1 when out of memory. */
static int append_line(char **buf, const char *a, const char *b) {
  size_t n = *buf ? strlen(*buf) : 0, m = strlen(a) + strlen(b) + 2;
  char *g = realloc(*buf, n + m + 1);
  if (!g) return -1;
  snprintf(g + n, m + 1, "%s%s\n", a, b);
  *buf = g;
  return 0;
}

/* Every scene key stored as an attribute of /parameters (par), set on ini as
 * "--set key=value" (reals %.17g, exact).  The scene's own keys only: texts,
 * fibflow-sweep's equivalent.* and unknown names are skipped or refused by
 * the setter. */
typedef struct attr_walk {
  fib_ini *ini;
  char *msg;
  size_t len;
  int st;
} attr_walk;

static herr_t set_one_attribute(hid_t loc, const char *name, const H5A_info_t *info, void *data) {
  (void)info;
  attr_walk *aw = data;
  if (strcmp(name, "scene_text") == 0 || strcmp(name, "scene_input") == 0 || strncmp(name, "equivalent.", 11) == 0)
    return 0;
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT), t = a >= 0 ? H5Aget_type(a) : -1;
  char arg[FIB_PATH_MAX + 128];
  int ok = t >= 0;
  if (ok && H5Tget_class(t) == H5T_INTEGER) {
    long long i = 0;
    ok = H5Aread(a, H5T_NATIVE_LLONG, &i) >= 0;
    snprintf(arg, sizeof arg, "%s=%lld", name, i);
  } else if (ok && H5Tget_class(t) == H5T_FLOAT) {
    double x = 0;
    ok = H5Aread(a, H5T_NATIVE_DOUBLE, &x) >= 0;
    snprintf(arg, sizeof arg, "%s=%.17g", name, x);
  } else if (ok && H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) == 0 && H5Tget_size(t) < FIB_PATH_MAX) {
    char v[FIB_PATH_MAX] = "";
    ok = H5Aread(a, t, v) >= 0;
    v[sizeof v - 1] = '\0';
    snprintf(arg, sizeof arg, "%s=%s", name, v);
  } else {
    ok = 0;
  }
  if (t >= 0) H5Tclose(t);
  if (a >= 0) H5Aclose(a);
  if (!ok) {
    aw->st = fib_error_raise(FIB_EIO, aw->msg, aw->len, "/parameters@%s: cannot read it as a scene value", name);
    return 1;
  }
  aw->st = fib_ini_set_arg(aw->ini, arg, aw->msg, aw->len);
  return aw->st ? 1 : 0;
}

static int set_from_attributes(fib_ini *ini, hid_t par, char *msg, size_t len) {
  attr_walk aw = {ini, msg, len, FIB_SUCCESS};
  hsize_t idx = 0;
  if (H5Aiterate2(par, H5_INDEX_NAME, H5_ITER_INC, &idx, set_one_attribute, &aw) < 0 && !aw.st)
    aw.st = fib_error_raise(FIB_EIO, msg, len, "cannot read the /parameters attributes");
  return aw.st;
}

static int continue_or_replay(const options *o, const char *command_line) {
  const char *in = o->cont ? o->cont : o->replay, *opt = o->cont ? "--continue" : "--replay";
  char msg[2048], q[FIB_PATH_MAX + 16];
  fib_output_quote(in, q, sizeof q);
  int is = fib_output_is_fibflow(in, msg, sizeof msg);
  if (is < 0) return driver_say(EXIT_BAD_INPUT, "fibflow: %s %s: %s", opt, q, msg);
  if (is == 0) return driver_say(EXIT_BAD_INPUT, "fibflow: %s %s: not a fibflow output", opt, q);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  hid_t file = H5Fopen(in, H5F_ACC_RDONLY, H5P_DEFAULT), root = -1, par = -1, fg = -1;
  if (file < 0) return driver_say(EXIT_BAD_INPUT, "fibflow: %s %s: cannot open it as HDF5", opt, q);
  int code = 0, st;
  char *text = NULL, *input = NULL, *status = NULL, path[64];
  fib_ini *ini = NULL;
  fib_run_state *state = NULL;
  int sweep = H5Lexists(file, "runs", H5P_DEFAULT) > 0;
  if (sweep && o->cont) {
    code = driver_say(EXIT_BAD_INPUT, "fibflow: --continue %s: a fibflow-sweep file: sweep runs cannot be continued "
                      "(replay one with --replay %s --run ID)", q, q);
    goto out;
  }
  if (sweep && !o->run_id) {
    code = driver_say(EXIT_BAD_INPUT, "fibflow: %s %s: a fibflow-sweep file: say which run with --run ID (its /runs)",
                      opt, q);
    goto out;
  }
  if (!sweep && o->run_id) {
    code = driver_say(EXIT_BAD_INPUT, "fibflow: --run %s: %s is a single run's file, not a sweep's", o->run_id, q);
    goto out;
  }
  if (sweep) snprintf(path, sizeof path, "/runs/%.40s", o->run_id);
  else snprintf(path, sizeof path, "/");
  if (sweep && (strlen(o->run_id) > 40 || strchr(o->run_id, '/') || H5Lexists(file, path, H5P_DEFAULT) <= 0)) {
    code = driver_say(EXIT_BAD_INPUT, "fibflow: --run %s: no run /runs/%s in %s", o->run_id, o->run_id, q);
    goto out;
  }
  if ((root = H5Gopen2(file, path, H5P_DEFAULT)) < 0 || (par = H5Gopen2(root, "parameters", H5P_DEFAULT)) < 0) {
    code = driver_say(EXIT_BAD_INPUT, "fibflow: %s %s: no %s/parameters", opt, q, sweep ? path : "");
    goto out;
  }
  if ((st = fib_h5_read_text(par, "scene_text", &text, msg, sizeof msg))) {
    code = driver_say(driver_exit_code(st), "fibflow: %s: %s", opt, msg);
    goto out;
  }
  /* A file of an older fibflow has no scene_input, and its scene_text is the
   * input as given (with raw --set lines): its scene is rebuilt from the
   * /parameters attributes, one per resolved key, and that text is its input. */
  int old = H5Aexists(par, "scene_input") <= 0 && H5Lexists(par, "scene_input", H5P_DEFAULT) <= 0;
  if (!old && (st = fib_h5_read_text(par, "scene_input", &input, msg, sizeof msg))) {
    code = driver_say(driver_exit_code(st), "fibflow: %s: %s", opt, msg);
    goto out;
  }
  /* The stored scene, then the overrides of this command. */
  char name[FIB_PATH_MAX + 128];
  snprintf(name, sizeof name, "%s:%s%sparameters/scene_text", in, path, sweep ? "/" : "");
  if (!(ini = fib_ini_alloc())) {
    code = driver_say(EXIT_INTERNAL, "fibflow: out of memory");
    goto out;
  }
  if (old) {
    input = text;
    text = NULL;
    st = set_from_attributes(ini, par, msg, sizeof msg);
  } else {
    st = fib_ini_read_text(ini, name, text, msg, sizeof msg);
  }
  if (st) {
    code = driver_say(driver_exit_code(st), "fibflow: %s %s: the stored scene does not read back: %s", opt, q, msg);
    goto out;
  }
  if (append_line(&input, opt[2] == 'c' ? "--continue " : "--replay ", in) ||
      (o->run_id && append_line(&input, "--run ", o->run_id))) {
    code = driver_say(EXIT_INTERNAL, "fibflow: out of memory");
    goto out;
  }
  for (size_t i = 0; i < o->n_sets; i++) {
    if (o->cont) {
      int allowed = 0;
      for (size_t k = 0; continue_keys[k]; k++) {
        size_t n = strlen(continue_keys[k]);
        const char *a = o->sets[i];
        while (*a == ' ' || *a == '\t') a++;
        if (strncmp(a, continue_keys[k], n) == 0 && (a[n] == '=' || a[n] == ' ' || a[n] == '\t')) allowed = 1;
      }
      if (!allowed) {
        code = driver_say(EXIT_BAD_INPUT,
                          "--set %s: --continue changes only run.t_end, run.max_flips, run.max_steps and "
                          "run.max_wall_s (the rest is the stored run's; use --replay to run it with other values)",
                          o->sets[i]);
        goto out;
      }
    }
    if ((st = fib_ini_set_arg(ini, o->sets[i], msg, sizeof msg))) {
      code = driver_say(driver_exit_code(st), "%s", msg);
      goto out;
    }
    if (append_line(&input, "--set ", o->sets[i])) {
      code = driver_say(EXIT_INTERNAL, "fibflow: out of memory");
      goto out;
    }
  }
  if (o->out) {
    if ((st = fib_ini_set_option(ini, "-o", "output.file", o->out, msg, sizeof msg))) {
      code = driver_say(driver_exit_code(st), "%s", msg);
      goto out;
    }
    if (append_line(&input, "-o ", o->out)) {
      code = driver_say(EXIT_INTERNAL, "fibflow: out of memory");
      goto out;
    }
  }
  if ((st = fib_ini_validate(ini, msg, sizeof msg))) {
    code = driver_say(driver_exit_code(st), "%s", msg);
    goto out;
  }
  const fib_scene *s = fib_ini_scene(ini);
  if (same_file(s->output_file, in)) {
    char qo[FIB_PATH_MAX + 16];
    fib_output_quote(s->output_file, qo, sizeof qo);
    code = driver_say(EXIT_BAD_INPUT, "fibflow: %s %s: the output %s%s is the input itself; give -o NEW.h5 (the "
                      "input is never written over)", opt, q, qo, o->out ? "" : " (the stored output.file)");
    goto out;
  }
  origin_run from = {root, NULL, input};
  if (o->cont) {
    if ((fg = H5Gopen2(root, "fibflow", H5P_DEFAULT)) < 0 ||
        (st = fib_h5_read_text(fg, "status", &status, msg, sizeof msg))) {
      code = driver_say(EXIT_BAD_INPUT, "fibflow: --continue %s: no /fibflow status", q);
      goto out;
    }
    if (!continuable(status)) {
      code = driver_say(EXIT_BAD_INPUT, "fibflow: --continue %s: the run ended as %s; only a run that stopped on a "
                        "limit (t-end, max-flips, max-steps, wall-clock) or was interrupted can go on", q, status);
      goto out;
    }
    if (!(state = fib_h5_read_state(root, &st, msg, sizeof msg))) {
      code = driver_say(driver_exit_code(st), "fibflow: --continue: %s", msg);
      goto out;
    }
    if (!(s->t_end > state->t)) {
      code = driver_say(EXIT_BAD_INPUT, "fibflow: --continue %s: run.t_end = %.9g: the run is already at t = %.9g "
                        "(raise it: --set run.t_end=...)", q, s->t_end, state->t);
      goto out;
    }
    int more = s->max_flips == 0;
    for (size_t f = 0; f < state->n_fibers && !more; f++) more = state->fiber[f].n_flips < (size_t)s->max_flips;
    if (!more) {
      code = driver_say(EXIT_BAD_INPUT, "fibflow: --continue %s: run.max_flips = %ld: every fiber has flipped that "
                        "often already (raise it: --set run.max_flips=...)", q, s->max_flips);
      goto out;
    }
    from.resume = state;
  }
  code = run_scene(o, ini, command_line, &from);
out:
  fib_run_state_free(state);
  fib_ini_free(ini);
  free(text);
  free(input);
  free(status);
  if (fg >= 0) H5Gclose(fg);
  if (par >= 0) H5Gclose(par);
  if (root >= 0) H5Gclose(root);
  H5Fclose(file);
  return code;
}

/* OpenBLAS (which also serves GSL's cblas calls once loaded) starts one thread
 * per core when it is loaded, before main, and each extra thread spins for
 * about 2^28 cycles before it sleeps, whatever openblas_set_num_threads says
 * later: 0.09 s of CPU per process here, 45 % of the default scene's.  So a
 * fibflow started without OPENBLAS_NUM_THREADS runs itself once more with
 * OPENBLAS_NUM_THREADS=1 (driver_openblas_quiet_start); the second process
 * removes the variable again, so the library's thread policy (run.threads,
 * lib/run.c) still applies and OpenBLAS grows its pool when a large run asks
 * for threads.  One thread unless the user asked otherwise. */
extern void openblas_set_num_threads(int n);

int main(int argc, char **argv) {
  driver_openblas_quiet_start(argv);
  /* GSL's default handler aborts (ecosystem.md 1.6): every status is checked. */
  gsl_set_error_handler_off();
  if (!getenv("OPENBLAS_NUM_THREADS")) openblas_set_num_threads(1);
  char isa_msg[256];
  if (fib_isa_from_env(isa_msg, sizeof isa_msg)) return driver_say(EXIT_BAD_INPUT, "fibflow: %s", isa_msg);
  options o;
  memset(&o, 0, sizeof o);
  o.sets = malloc((size_t)(argc > 0 ? argc : 1) * sizeof *o.sets);
  if (!o.sets) return driver_say(EXIT_INTERNAL, "fibflow: out of memory");
  int code = parse_args(argc, argv, &o);
  if (code) {
    free(o.sets);
    return code;
  }
  if (o.help || o.version) {
    if (o.help) print_help();
    else printf("fibflow %s (library %s, git %s)\n", FIB_VERSION, fib_version(), fib_git_revision());
    free(o.sets);
    return fflush(stdout) ? EXIT_INTERNAL : 0;
  }
  if ((code = read_progress_env())) {
    free(o.sets);
    return code;
  }
  if (o.cont || o.replay) {
    char *cl = driver_command_line(argc, argv);
    code = cl ? continue_or_replay(&o, cl) : driver_say(EXIT_INTERNAL, "fibflow: out of memory");
    free(cl);
    free(o.sets);
    return code;
  }
  fib_ini *ini = NULL;
  code = load_scene(&o, &ini);
  if (!code) {
    if (o.mobility) {
      code = print_mobility(&o, ini);
    } else {
      char *cl = driver_command_line(argc, argv);
      code = cl ? run_scene(&o, ini, cl, NULL) : driver_say(EXIT_INTERNAL, "fibflow: out of memory");
      free(cl);
    }
  }
  fib_ini_free(ini);
  free(o.sets);
  return code;
}
