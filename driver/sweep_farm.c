/* sweep_farm.c -- the task farm: computing one run on any rank, rank 0's
 * dispatch (longest first, one run per worker, polling with short sleeps),
 * the workers' loop, progress lines, and rank 0 running everything alone
 * when P = 1. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <mpi.h>

#include "sweep_prog.h"

/* ---- time ------------------------------------------------------------------ */

double fs_now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sleep_ns(long ns) {
  struct timespec ts = {0, ns};
  nanosleep(&ts, NULL);
}

static void format_duration(double s, char *buf, size_t len) {
  if (!(s >= 0) || s > 1e8) snprintf(buf, len, "?");
  else if (s < 60) snprintf(buf, len, "%.0fs", s);
  else if (s < 3600) snprintf(buf, len, "%dm%02ds", (int)(s / 60), (int)s % 60);
  else snprintf(buf, len, "%dh%02dm", (int)(s / 3600), (int)(s / 60) % 60);
}

/* ---- computing one run (any rank) -------------------------------------------- */

typedef struct run_ctx {
  record rec;
  int poll_master; /* a worker: look for rank 0's interrupt message */
} run_ctx;

static int on_frame(void *ctx, const fib_frame *fr) {
  return fs_record_frame(&((run_ctx *)ctx)->rec, fr);
}

/* Called at every output frame: a worker notices rank 0's interrupt. */
static void on_progress(void *ctx, double t, double t_end, unsigned long steps, const size_t *flips,
                        size_t n_fibers) {
  run_ctx *c = ctx;
  (void)t, (void)t_end, (void)steps, (void)flips, (void)n_fibers;
  if (!c->poll_master) return;
  int flag = 0;
  MPI_Iprobe(0, TAG_INTERRUPT, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
  if (flag) {
    MPI_Recv(NULL, 0, MPI_BYTE, 0, TAG_INTERRUPT, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    fs_interrupted = 1;
  }
}

/* Run `run` of the sweep into out (a serialised result, also for failures). */
static void compute(const sweep *sw, size_t run, bytes *out) {
  char msg[MSG_MAX - 32]; /* room for "the run failed: " */
  int st;
  out->n = 0;
  out->oom = 0;
  fib_run *fr = fib_run_alloc(sweep_scene(sw, run), &st, msg, sizeof msg);
  if (!fr) {
    fs_put_header(out, (long)run, 0, msg);
    return;
  }
  run_ctx c;
  memset(&c, 0, sizeof c);
  c.poll_master = fs_size > 1 && fs_rank > 0;
  fib_run_hooks hooks = {on_frame, on_progress, &c, &fs_interrupted};
  msg[0] = '\0';
  int rst = fib_run_execute(fr, &hooks, msg, sizeof msg);
  if (rst) {
    char m[MSG_MAX];
    snprintf(m, sizeof m, "the run failed: %s", msg[0] ? msg : fib_strerror(rst));
    fs_put_header(out, (long)run, 0, m);
  } else {
    fs_put_header(out, (long)run, 1, "");
    fs_put_run(out, fib_run_get_summary(fr), &c.rec);
  }
  fs_record_free(&c.rec);
  fib_run_free(fr);
}

/* ---- rank 0: dispatch, progress ---------------------------------------------- */


static void progress(master *M, const result *R) {
  if (M->opt->quiet) return;
  size_t done = M->done_before + M->done_now;
  double el = fs_now_s() - M->t0;
  char e1[32], e2[32], line[256];
  format_duration(el, e1, sizeof e1);
  format_duration(M->done_now ? el / (double)M->done_now * (double)(M->total - done) : -1, e2,
                  sizeof e2);
  int n = snprintf(line, sizeof line, "%zu/%zu runs done, %zu failed, elapsed %s, ETA %s", done,
                   M->total, M->failed, e1, e2);
  if (M->tty) {
    /* One line rewritten in place: short enough for an 80-column terminal. */
    fprintf(stderr, "\r" PROG ": %-64s", line);
    M->printed = 1;
  } else {
    /* A log: one line per run, saying which run ended how. */
    if (n > 0 && (size_t)n < sizeof line)
      snprintf(line + n, sizeof line - (size_t)n, " (run %ld %s: %s)", R->run + 1,
               sweep_id(M->sw, (size_t)R->run), R->ok ? fib_end_word(R->sum.end) : "internal failure");
    fprintf(stderr, PROG ": %s\n", line);
  }
}

void fs_end_line(master *M) {
  if (M->printed) fputc('\n', stderr);
  M->printed = 0;
}

/* Take in one result (bytes from any rank): write it, count it. */
static void take(master *M, const unsigned char *p, size_t n, long expect) {
  result R;
  char msg[1024];
  if (fs_decode(p, n, &R) != 0 || R.run < 0 || (size_t)R.run >= M->total ||
      (expect >= 0 && R.run != expect)) {
    fs_end_line(M);
    driver_say(0, PROG ": a malformed result arrived (run %ld): internal failure", R.run + 1);
    M->fatal = 1;
    fs_result_free(&R);
    return;
  }
  if (!R.ok) {
    fs_end_line(M);
    driver_say(0, PROG ": run %ld (%s), rank %d on %s: %s", R.run + 1, sweep_id(M->sw, (size_t)R.run),
        R.rank, R.host, R.msg);
    M->lost++;
  } else {
    if (R.sum.end == FIB_END_INTERRUPTED) M->stopping = 1;
    if (!M->fatal) {
      if (fs_write_run(M->out, M->sw, &R, M->text, M->command_line, msg, sizeof msg) != 0) {
        fs_end_line(M);
        driver_say(0, PROG ": %s", msg);
        M->fatal = 1;
      } else if (R.sum.end != FIB_END_INTERRUPTED) {
        M->done_now++;
        if (!fib_end_is_normal(R.sum.end)) M->failed++;
        progress(M, &R);
      }
    }
  }
  fs_result_free(&R);
}

/* P = 1: rank 0 runs everything itself. */
void fs_run_serial(master *M, const size_t *queue, size_t nq) {
  bytes b = {NULL, 0, 0, 0};
  for (size_t q = 0; q < nq && !M->stopping && !M->fatal && !fs_interrupted; q++) {
    compute(M->sw, queue[q], &b);
    if (b.oom) {
      fs_end_line(M);
      driver_say(0, PROG ": run %zu: out of memory for its result", queue[q] + 1);
      M->lost++;
      continue;
    }
    take(M, b.p, b.n, (long)queue[q]);
  }
  free(b.p);
}

/* Receive a result announced by `head` from `src` into *buf. */
static int recv_result(int src, uint64_t nbytes, unsigned char **buf) {
  *buf = malloc(nbytes ? (size_t)nbytes : 1);
  int ok = *buf != NULL;
  for (uint64_t off = 0; off < nbytes;) {
    int piece = (int)(nbytes - off > CHUNK_BYTES ? CHUNK_BYTES : nbytes - off);
    static unsigned char sink[1];
    /* Out of memory: drain the pieces anyway so the worker is not left hanging. */
    if (ok) MPI_Recv(*buf + off, piece, MPI_BYTE, src, TAG_DATA, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    else {
      unsigned char *tmp = malloc((size_t)piece);
      MPI_Recv(tmp ? tmp : sink, tmp ? piece : 0, MPI_BYTE, src, TAG_DATA, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
      free(tmp);
    }
    off += (uint64_t)piece;
  }
  return ok ? 0 : -1;
}

/* P > 1: rank 0 hands out runs and writes what comes back. */
void fs_run_master(master *M, const size_t *queue, size_t nq) {
  int nw = fs_size - 1;
  long *busy = malloc((size_t)nw * sizeof *busy);
  if (!busy) {
    driver_say(0, PROG ": out of memory");
    M->fatal = 1;
  }
  size_t next = 0;
  int active = 0, told = 0;
  for (int w = 1; w <= nw; w++) {
    if (busy && next < nq && !M->fatal) {
      long r = (long)queue[next++];
      MPI_Send(&r, 1, MPI_LONG, w, TAG_WORK, MPI_COMM_WORLD);
      busy[w - 1] = r;
      active++;
    } else {
      MPI_Send(NULL, 0, MPI_BYTE, w, TAG_STOP, MPI_COMM_WORLD);
      if (busy) busy[w - 1] = -1;
    }
  }
  while (active > 0) {
    if ((fs_interrupted || M->stopping || M->fatal) && !told) {
      /* Stop the running runs: they end as fs_interrupted and come back. */
      told = 1;
      M->stopping = 1;
      for (int w = 1; w <= nw; w++)
        if (busy[w - 1] >= 0) MPI_Send(NULL, 0, MPI_BYTE, w, TAG_INTERRUPT, MPI_COMM_WORLD);
    }
    int flag = 0;
    MPI_Status ms;
    MPI_Iprobe(MPI_ANY_SOURCE, TAG_HEAD, MPI_COMM_WORLD, &flag, &ms);
    if (!flag) {
      sleep_ns(POLL_NS);
      continue;
    }
    int src = ms.MPI_SOURCE;
    uint64_t head[2];
    MPI_Recv(head, 2, MPI_UINT64_T, src, TAG_HEAD, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    unsigned char *buf = NULL;
    int got = recv_result(src, head[1], &buf);
    long was = busy[src - 1];
    busy[src - 1] = -1;
    /* An fs_interrupted run stops the sweep: peek at its end code (right after
     * the header) before handing out the next run. */
    if (got == 0 && head[1] >= OFF_END + 4) {
      int32_t ok, end;
      memcpy(&ok, buf + OFF_OK, sizeof ok);
      memcpy(&end, buf + OFF_END, sizeof end);
      if (ok && end == FIB_END_INTERRUPTED) M->stopping = 1;
    }
    /* The next run first, so the worker computes while rank 0 writes. */
    if (next < nq && !M->stopping && !M->fatal && !fs_interrupted) {
      long r = (long)queue[next++];
      MPI_Send(&r, 1, MPI_LONG, src, TAG_WORK, MPI_COMM_WORLD);
      busy[src - 1] = r;
    } else {
      MPI_Send(NULL, 0, MPI_BYTE, src, TAG_STOP, MPI_COMM_WORLD);
      active--;
    }
    if (got == 0) take(M, buf, (size_t)head[1], was);
    else {
      fs_end_line(M);
      driver_say(0, PROG ": run %ld: out of memory for its result", was + 1);
      M->lost++;
    }
    free(buf);
  }
  free(busy);
}

/* Ranks 1..P-1: run what rank 0 sends until it says stop. */
void fs_run_worker(const sweep *sw) {
  bytes b = {NULL, 0, 0, 0};
  for (;;) {
    MPI_Status ms;
    long r = -1;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &ms);
    if (ms.MPI_TAG == TAG_WORK) {
      MPI_Recv(&r, 1, MPI_LONG, 0, TAG_WORK, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    } else {
      MPI_Recv(NULL, 0, MPI_BYTE, 0, ms.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (ms.MPI_TAG == TAG_STOP) break;
      continue; /* an interrupt for a run already finished */
    }
    if (r >= 0 && (size_t)r < sweep_runs(sw)) compute(sw, (size_t)r, &b);
    if (b.oom || r < 0 || (size_t)r >= sweep_runs(sw)) {
      const char *why = b.oom ? "out of memory for the result" : "no such run";
      b.n = 0;
      b.oom = 0;
      fs_put_header(&b, r, 0, why);
    }
    uint64_t head[2] = {(uint64_t)r, (uint64_t)b.n};
    MPI_Send(head, 2, MPI_UINT64_T, 0, TAG_HEAD, MPI_COMM_WORLD);
    for (size_t off = 0; off < b.n;) {
      int piece = (int)(b.n - off > CHUNK_BYTES ? CHUNK_BYTES : b.n - off);
      MPI_Send(b.p + off, piece, MPI_BYTE, 0, TAG_DATA, MPI_COMM_WORLD);
      off += (size_t)piece;
    }
  }
  free(b.p);
}

