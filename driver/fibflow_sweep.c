/* fibflow_sweep.c -- parameter sweeps over MPI, gathered into one HDF5 file:
 * start-up, signals and the order of things (main).  The rest, one concern
 * a file: sweep_cli.c (options, --help), sweep_agree.c (the ranks agree),
 * sweep_wire.c (runs as bytes), sweep_farm.c (computing, dispatch, workers),
 * sweep_file.c (OUT.h5: claim, resume, runs, /summary), sweep_dry.c
 * (--dry-run); sweep_prog.h declares what they share.
 *
 *   mpirun -np P fibflow-sweep SWEEP.ini -o OUT.h5 [--resume] [--force] [--dry-run] [--quiet]
 *   fibflow-sweep --help | --version
 *
 * A thin layer over the library and driver/sweep.c (the MPI-free part: the
 * expansion of [sweep] and [sweep.zip], run ids, the vm = 1 equivalent).
 *
 * Start-up.  Rank 0 reads SWEEP.ini and broadcasts its text; every rank parses
 * it and validates every run (sweep_expand), and the ranks agree on the outcome
 * before anything runs: a bad sweep ends every rank with exit 2 and one line
 * from rank 0.  Rank 0 then creates OUT.h5 (or, with --resume, reopens it).
 *
 * Scheduling.  Rank 0 hands out runs one at a time, longest expected first
 * (sweep_order), to ranks 1..P-1 and waits for results, polling with short
 * sleeps so that it does not take a core from the workers; with P = 1 it runs
 * every run itself.  A worker runs the scene with one BLAS thread, keeps every
 * output frame in memory and sends the whole run back: positions, observables,
 * flips and the summary, serialised as bytes (MPI_BYTE, pieces of at most
 * CHUNK_BYTES; the ranks must share one architecture).  Rank 0 is the only
 * writer: it replays the frames through the library's writer (fib_h5_create_in
 * on /runs/<id>, fib_h5_frame, fib_h5_finish), so a sweep run's tree is written
 * by the same code as a single run's, adds the equivalent vm = 1 values to
 * /parameters, sets complete = 1 last and flushes.  The file is therefore only
 * being modified while rank 0 writes one finished run (milliseconds), never
 * while runs compute: a SIGKILL at any moment keeps every finished run, and a
 * cluster needs no shared scratch space for the workers.  Every run computes
 * the same whichever rank runs it and in whatever order, so the file does not
 * depend on the number of ranks (except cpu_s, wall_s and provenance).
 *
 * Failures.  A run that ends with a failure status (wall-contact, max-steps,
 * ...) is a recorded, complete run; the sweep goes on.  SIGINT/SIGTERM (on any
 * rank, or a run reported interrupted) stop the sweep: running runs end as
 * "interrupted" and are written without complete = 1, no new run starts, the
 * summary is written, and the exit status is 128 + the signal number.
 * --resume deletes incomplete runs and runs what is missing.  An internal
 * failure of one run (out of memory) is reported and the sweep goes on, ending
 * with exit 1; a failure to write OUT.h5 stops the sweep (exit 1).
 */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <gsl/gsl_errno.h>
#include <hdf5.h>
#include <mpi.h>
#include <omp.h>

#include "sweep_prog.h"

int fs_rank = 0, fs_size = 1;

/* ---- signals ----------------------------------------------------------------- */

/* Set by SIGINT/SIGTERM (or by rank 0's interrupt message on a worker). */
volatile sig_atomic_t fs_interrupted = 0;
volatile sig_atomic_t fs_signal_seen = 0;
static void on_signal(int sig) {
  fs_interrupted = 1;
  fs_signal_seen = sig;
}

static void install_signals(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND; /* a second signal kills at once */
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
}

/* ---- main ---------------------------------------------------------------------- */

static void say_line(void *ctx, const char *line) {
  (void)ctx;
  driver_say(0, "%s", line);
}

/* Rank 0 only, once the sweep will go ahead (a refused sweep stays one line). */
static void warn(const sweep *sw, const fib_ini *ini) {
  if (fs_rank == 0) sweep_warnings(sw, ini, say_line, NULL);
}


#if defined(__SANITIZE_ADDRESS__)
#define FIB_SWEEP_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FIB_SWEEP_ASAN 1
#endif
#endif
#ifdef FIB_SWEEP_ASAN
/* Under ASan (make SANITIZE=1): Open MPI keeps allocations from MPI_Init to
 * exit, which LeakSanitizer reports as leaks; their stacks end in unloaded MCA
 * components, so no suppression can match them.  Leak detection is off by
 * default in this program, as ecosystem.md 4.4 advises for MPI programs
 * (ASAN_OPTIONS=detect_leaks=1 turns it back on).  sweep.c is leak-checked
 * by tests/check_sweep. */
const char *__asan_default_options(void);
const char *__asan_default_options(void) { return "detect_leaks=0"; }
#endif

extern void openblas_set_num_threads(int n);

/* The rank before MPI_Init (Open MPI, MPICH/PMI), for who prints usage errors. */
static int env_rank(void) {
  const char *v = getenv("OMPI_COMM_WORLD_RANK");
  if (!v) v = getenv("PMI_RANK");
  if (!v) v = getenv("PMIX_RANK");
  return v ? atoi(v) : 0;
}

int main(int argc, char **argv) {
  gsl_set_error_handler_off();
  if (!getenv("OPENBLAS_NUM_THREADS")) openblas_set_num_threads(1);
  options opt;
  memset(&opt, 0, sizeof opt);
  /* Usage, --help and --version need no MPI (and work outside mpirun). */
  int loud = env_rank() == 0;
  int code = fs_parse_args(argc, argv, &opt, loud);
  if (code) return code;
  /* run.threads = 0 (automatic) means one thread per rank: the ranks fill the
   * cores.  An explicit run.threads still gets its count. */
  omp_set_num_threads(1);
  char isa_msg[256];
  if (fib_isa_from_env(isa_msg, sizeof isa_msg)) {
    if (loud) fprintf(stderr, PROG ": %s\n", isa_msg);
    return EXIT_BAD_INPUT;
  }
  if (opt.help || opt.version) {
    if (loud) {
      if (opt.help) fs_print_help();
      else printf(PROG " %s (library %s, git %s)\n", FIB_VERSION, fib_version(), fib_git_revision());
    }
    return fflush(stdout) ? EXIT_INTERNAL : 0;
  }

  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &fs_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &fs_size);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  char msg[2048] = "";

  /* The sweep text, read once and broadcast. */
  char *text = NULL;
  unsigned long long tlen = 0;
  int st = 0;
  if (fs_rank == 0) {
    st = fs_read_sweep_text(opt.sweep_file, &text, msg, sizeof msg);
    if (!st) tlen = strlen(text);
  }
  code = fs_agree(st ? driver_exit_code(st) : 0, msg);
  if (code) goto finalize;
  MPI_Bcast(&tlen, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  if (fs_rank != 0 && !(text = malloc((size_t)tlen + 1))) {
    driver_say(0, PROG ": rank %d: out of memory", fs_rank);
    MPI_Abort(MPI_COMM_WORLD, EXIT_INTERNAL);
  }
  MPI_Bcast(text, (int)tlen, MPI_CHAR, 0, MPI_COMM_WORLD);
  text[tlen] = '\0';

  /* Every rank parses and validates the whole sweep. */
  fib_ini *ini = fib_ini_alloc();
  sweep *sw = sweep_alloc();
  msg[0] = '\0';
  if (!ini || !sw || sweep_attach(sw, ini)) st = fib_error_raise(FIB_ENOMEM, msg, sizeof msg, PROG ": out of memory");
  else st = fib_ini_read_text(ini, opt.sweep_file, text, msg, sizeof msg);
  /* A dry run of a huge sweep lists its runs as it builds them (nothing kept
   * per run); everything else holds every run's validated scene. */
  int stream = 0;
  if (!st) st = sweep_count(sw, opt.sweep_file, msg, sizeof msg);
  if (!st && opt.dry_run && sweep_runs(sw) > SWEEP_LIST_MAX) stream = 1;
  else if (!st) st = sweep_expand(sw, ini, opt.sweep_file, msg, sizeof msg);
  const char *out_path = opt.out;
  const char *osrc = NULL;
  if (!st && !out_path && fib_ini_origin(ini, "output.file", &osrc, NULL, NULL))
    out_path = fib_ini_scene(ini)->output_file;
  if (!st && !out_path && !opt.dry_run)
    st = fib_error_raise(FIB_EVALUE, msg, sizeof msg, PROG ": no output file: give -o OUT.h5");
  code = fs_agree(st ? driver_exit_code(st) : 0, msg);
  if (code) goto cleanup;
  if (stream) {
    msg[0] = '\0';
    if (fs_rank == 0) {
      warn(sw, ini);
      code = fs_stream_runs(sw, ini, opt.sweep_file, opt.resume ? out_path : NULL, text, msg,
                            sizeof msg);
      if (code && msg[0]) driver_say(0, "%s", msg);
    }
    MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
    goto cleanup;
  }

  size_t n = sweep_runs(sw);
  size_t *order = malloc(n * sizeof *order);
  outfile out = {H5I_INVALID_HID, H5I_INVALID_HID, H5I_INVALID_HID, calloc(n, 1), out_path, NULL};
  st = !order || !out.done;
  if (!st) sweep_order(sw, order);
  code = fs_agree(st ? EXIT_INTERNAL : 0, PROG ": out of memory");
  if (code) goto cleanup2;

  if (opt.dry_run) {
    /* Nothing is written; with --resume, say what is done already. */
    int have = 0;
    msg[0] = '\0';
    if (fs_rank == 0 && opt.resume && out_path && access(out_path, F_OK) == 0) {
      code = fs_open_output(&out, &opt, sw, text, 1, msg, sizeof msg);
      have = !code;
    }
    code = fs_agree(code, msg);
    if (!code && fs_rank == 0) {
      warn(sw, ini);
      fs_print_runs(sw, order, have ? out.done : NULL);
      if (fflush(stdout)) code = EXIT_INTERNAL;
    }
    char why[512];
    if (fs_rank == 0) fs_close_output(&out, why);
    MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
    goto cleanup2;
  }

  /* Rank 0 opens the output; from here signals end runs as fs_interrupted. */
  msg[0] = '\0';
  code = 0;
  if (fs_rank == 0) code = fs_open_output(&out, &opt, sw, text, 0, msg, sizeof msg);
  code = fs_agree(code, msg);
  if (code) {
    char why[512];
    if (fs_rank == 0) fs_close_output(&out, why);
    goto cleanup2;
  }
  install_signals();
  warn(sw, ini);

  if (fs_rank == 0) {
    char *cl = driver_command_line(argc, argv);
    size_t nq = 0, before = 0;
    for (size_t q = 0; q < n; q++)
      if (!out.done[order[q]]) order[nq++] = order[q];
      else before++;
    master M;
    memset(&M, 0, sizeof M);
    M.opt = &opt;
    M.sw = sw;
    M.out = &out;
    M.text = text;
    M.command_line = cl ? cl : "";
    M.total = n;
    M.done_before = before;
    M.t0 = fs_now_s();
    M.tty = isatty(STDERR_FILENO);
    if (!opt.quiet)
      driver_say(0, PROG ": %zu runs (%zu to run, %zu complete in %s), %d rank%s%s", n, nq, before,
          out_path, fs_size, fs_size == 1 ? "" : "s",
          fs_size == 1 ? "" : " (rank 0 schedules and writes)");
    if (fs_size == 1) fs_run_serial(&M, order, nq);
    else fs_run_master(&M, order, nq);
    fs_end_line(&M);
    size_t n_complete = 0, n_failed = 0;
    int wst = M.fatal ? 0 : fs_write_summary(&out, sw, &n_complete, &n_failed, msg, sizeof msg);
    if (wst) driver_say(0, PROG ": %s", msg);
    char why[512];
    if (fs_close_output(&out, why) != 0 && !M.fatal && !wst) {
      driver_say(0, PROG ": %s: close: %s", out_path, why);
      M.fatal = 1;
    }
    if (M.fatal || wst) {
      /* What is really in the file: the runs flushed before the failure. */
      n_complete = 0;
      for (size_t r = 0; r < n; r++) n_complete += out.done[r] != 0;
    }
    if (M.fatal || wst) code = EXIT_INTERNAL;
    else if (fs_interrupted || M.stopping) code = 128 + (fs_signal_seen ? (int)fs_signal_seen : SIGTERM);
    else if (M.lost) code = EXIT_INTERNAL;
    if (!opt.quiet || code) {
      if (code == EXIT_INTERNAL && !M.lost)
        driver_say(0, PROG ": stopped by an internal failure: %zu of %zu runs complete in %s; "
                   "continue with --resume", n_complete, n, out_path);
      else if (code > 128)
        driver_say(0, PROG ": fs_interrupted: %zu of %zu runs complete in %s; continue with --resume",
            n_complete, n, out_path);
      else
        driver_say(0, PROG ": %zu of %zu runs complete (%zu now, %zu before), %zu failed%s%s; wrote %s",
            n_complete, n, M.done_now, before, n_failed, M.lost ? ", internal failures: " : "",
            M.lost ? "see above" : "", out_path);
    }
    free(cl);
  } else {
    fs_run_worker(sw);
  }
  MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);

cleanup2:
  free(order);
  free(out.done);
cleanup:
  sweep_free(sw);
  fib_ini_free(ini);
  free(text);
finalize:
  MPI_Finalize();
  return code;
}
