/* sweep_prog.h -- what the files of the fibflow-sweep program share (not
 * library API; see fibflow_sweep.c for the design).  Functions return exit
 * codes (0, 1, 2) or 0 / -1 with a message, as each says. */
#ifndef SWEEP_PROG_H
#define SWEEP_PROG_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include <hdf5.h>

#include "fibflow.h"
#include "fib_ini.h"
#include "driver_util.h"
#include "sweep.h"

#define CHUNK_BYTES (1 << 28) /* 256 MiB per MPI message: far inside int counts */
#define POLL_NS 2000000L      /* rank 0 sleeps 2 ms between probes */
#define RESULT_MAGIC 0x46425357u
#define HOST_MAX 64
#define MSG_MAX 512
#define PROG "fibflow-sweep"

enum { TAG_WORK = 1, TAG_STOP, TAG_INTERRUPT, TAG_HEAD, TAG_DATA };

/* This rank and the number of ranks (fibflow_sweep.c). */
extern int fs_rank, fs_size;
/* Set by SIGINT/SIGTERM (or by rank 0's interrupt message on a worker), and
 * the signal seen (fibflow_sweep.c). */
extern volatile sig_atomic_t fs_interrupted, fs_signal_seen;

/* ---- the command line (sweep_cli.c) ---- */
typedef struct options {
  const char *sweep_file, *out;
  int resume, dry_run, quiet, help, version, force;
} options;

/* Parse argv into o (zeroed by the caller); usage errors are printed when
 * loud, and return 2. */
int fs_parse_args(int argc, char **argv, options *o, int loud);
void fs_print_help(void);

/* ---- agreement (sweep_agree.c) ---- */
/* Every rank passes its outcome; all return the same code (rank 0's message
 * printed, or a lone failing rank's). */
int fs_agree(int code, const char *msg);
/* Rank 0 reads the sweep file into *text (malloc'd); a status and msg. */
int fs_read_sweep_text(const char *path, char **text, char *msg, size_t len);

/* ---- runs as bytes (sweep_wire.c) ---- */
typedef struct record {
  size_t n_beads, n_fibers, n_frames, cap;
  int64_t *step;
  double *t, *r, *obs;
} record;
typedef struct bytes {
  unsigned char *p;
  size_t n, cap;
  int oom;
} bytes;
/* A run as rank 0 receives it. */
typedef struct result {
  long run;
  int ok;                 /* 0: internal failure, msg says why */
  int rank;
  char host[HOST_MAX];
  char msg[MSG_MAX];
  fib_run_summary sum;
  fib_fiber_result *fiber;
  record rec;
} result;
/* Layout: magic u32, run i64, ok i32, rank i32, host, msg, then (ok) the
 * end code i32 and the rest of the summary, fibers and frames (put_run). */
#define OFF_OK (4 + 8)
#define OFF_END (4 + 8 + 4 + 4 + HOST_MAX + MSG_MAX)

int fs_record_frame(void *ctx, const fib_frame *fr); /* a fib_run_hooks.frame */
void fs_record_free(record *rc);
void fs_put_header(bytes *b, long run, int ok, const char *msg);
void fs_put_run(bytes *b, const fib_run_summary *s, const record *rc);
int fs_decode(const unsigned char *p, size_t n, result *R); /* 0, or -1: malformed */
void fs_result_free(result *R);

/* ---- the sweep file (sweep_file.c, rank 0) ---- */
typedef struct outfile {
  hid_t file, runs, gcpl;
  char *done;     /* [n_runs]: complete in the file */
  const char *path;
  fib_output *claim; /* the lock and checks of fib_output.h (rank 0, not for dry runs) */
} outfile;

int fs_open_output(outfile *o, const options *opt, const sweep *sw, const char *text,
                   int read_only, char *msg, size_t len);
int fs_close_output(outfile *o, char *why);
int fs_write_run(outfile *o, const sweep *sw, const result *R, const char *text,
                 const char *command_line, char *msg, size_t len);
int fs_write_summary(outfile *o, const sweep *sw, size_t *n_complete, size_t *n_failed,
                     char *msg, size_t len);

/* ---- the farm (sweep_farm.c) ---- */
typedef struct master {
  const options *opt;
  const sweep *sw;
  outfile *out;
  const char *text, *command_line;
  size_t total, done_before, done_now, failed, lost;
  double t0;
  int tty, printed, fatal, stopping;
} master;

double fs_now_s(void);
void fs_end_line(master *M);
void fs_run_serial(master *M, const size_t *queue, size_t nq);
void fs_run_master(master *M, const size_t *queue, size_t nq);
void fs_run_worker(const sweep *sw);

int fs_complete_ids(const char *path, const char *text, char (**ids)[SWEEP_ID_LEN], size_t *n,
                    char *msg, size_t len);

/* ---- --dry-run (sweep_dry.c) ---- */
/* The listing of an expanded sweep: run, id, dispatch order, state (done:
 * done[r] != 0; no column without done), the swept values. */
void fs_print_runs(const sweep *sw, const size_t *order, const char *done);
/* The listing of a sweep counted only (sweep_count, beyond SWEEP_LIST_MAX
 * runs), each run built and validated as it is printed, in memory that does
 * not grow with the runs; with resume_path, the state of each run in that
 * file.  Exit codes 0, 1, 2 with msg (the first invalid run stops it). */
int fs_stream_runs(sweep *sw, const fib_ini *ini, const char *file, const char *resume_path,
                   const char *text, char *msg, size_t len);

#endif
