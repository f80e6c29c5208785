/* sweep_wire.c -- a finished run as bytes: the frames a run keeps in memory
 * (record), their serialisation by the computing rank and rank 0's decoding
 * (one architecture on every rank: native byte order). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sweep_prog.h"

/* ---- the run's record: frames kept in memory -------------------------------- */


void fs_record_free(record *rc) {
  free(rc->step);
  free(rc->t);
  free(rc->r);
  free(rc->obs);
  memset(rc, 0, sizeof *rc);
}

int fs_record_frame(void *ctx, const fib_frame *fr) {
  record *rc = ctx;
  if (rc->n_frames == 0 && rc->cap == 0) {
    rc->n_beads = fr->n_beads;
    rc->n_fibers = fr->n_fibers;
  }
  if (fr->n_beads != rc->n_beads || fr->n_fibers != rc->n_fibers) return FIB_EINVAL;
  if (rc->n_frames == rc->cap) {
    size_t cap = rc->cap ? 2 * rc->cap : 256, nr = 3 * rc->n_beads, no = FIB_OBS_COUNT * rc->n_fibers;
    int64_t *s = realloc(rc->step, cap * sizeof *s);
    if (s) rc->step = s;
    double *t = realloc(rc->t, cap * sizeof *t);
    if (t) rc->t = t;
    double *r = realloc(rc->r, cap * nr * sizeof *r);
    if (r) rc->r = r;
    double *o = realloc(rc->obs, cap * no * sizeof *o);
    if (o) rc->obs = o;
    if (!s || !t || !r || !o) return FIB_ENOMEM;
    rc->cap = cap;
  }
  size_t f = rc->n_frames, nr = 3 * rc->n_beads, no = FIB_OBS_COUNT * rc->n_fibers;
  rc->step[f] = (int64_t)fr->step;
  rc->t[f] = fr->t;
  memcpy(rc->r + f * nr, fr->r, nr * sizeof *rc->r);
  memcpy(rc->obs + f * no, fr->obs, no * sizeof *rc->obs);
  rc->n_frames++;
  return FIB_SUCCESS;
}

/* ---- results: serialised runs ------------------------------------------------ */


static void put(bytes *b, const void *x, size_t n) {
  if (b->oom || n == 0) return;
  if (b->n + n > b->cap) {
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < b->n + n) cap *= 2;
    unsigned char *g = realloc(b->p, cap);
    if (!g) {
      b->oom = 1;
      return;
    }
    b->p = g;
    b->cap = cap;
  }
  memcpy(b->p + b->n, x, n);
  b->n += n;
}
static void put_u64(bytes *b, uint64_t v) { put(b, &v, sizeof v); }
static void put_d(bytes *b, double v) { put(b, &v, sizeof v); }

typedef struct reader {
  const unsigned char *p;
  size_t n, off;
  int bad;
} reader;

static void get(reader *r, void *x, size_t n) {
  if (r->bad || n > r->n - r->off) {
    r->bad = 1;
    memset(x, 0, n);
    return;
  }
  memcpy(x, r->p + r->off, n);
  r->off += n;
}
static uint64_t get_u64(reader *r) {
  uint64_t v;
  get(r, &v, sizeof v);
  return v;
}
static double get_d(reader *r) {
  double v;
  get(r, &v, sizeof v);
  return v;
}
/* n doubles into a new array (NULL for n = 0 or on error). */
static double *get_doubles(reader *r, uint64_t n) {
  if (r->bad || n == 0) return NULL;
  if (n > (r->n - r->off) / sizeof(double)) {
    r->bad = 1;
    return NULL;
  }
  double *x = malloc((size_t)n * sizeof *x);
  if (!x) {
    r->bad = 1;
    return NULL;
  }
  get(r, x, (size_t)n * sizeof *x);
  return x;
}


void fs_result_free(result *R) {
  if (R->fiber)
    for (size_t f = 0; f < R->sum.n_fibers; f++) {
      free(R->fiber[f].flips);
      free(R->fiber[f].z_mid_flip);
      free(R->fiber[f].tau);
      free(R->fiber[f].dz_mid);
    }
  free(R->fiber);
  fs_record_free(&R->rec);
  memset(R, 0, sizeof *R);
}


void fs_put_header(bytes *b, long run, int ok, const char *msg) {
  char host[HOST_MAX] = "", m[MSG_MAX] = "";
  uint32_t magic = RESULT_MAGIC;
  int32_t r = fs_rank, o = ok;
  int64_t idx = run;
  if (gethostname(host, sizeof host) != 0) snprintf(host, sizeof host, "unknown");
  host[sizeof host - 1] = '\0';
  snprintf(m, sizeof m, "%s", msg ? msg : "");
  put(b, &magic, sizeof magic);
  put(b, &idx, sizeof idx);
  put(b, &o, sizeof o);
  put(b, &r, sizeof r);
  put(b, host, sizeof host);
  put(b, m, sizeof m);
}

void fs_put_run(bytes *b, const fib_run_summary *s, const record *rc) {
  int32_t end = s->end;
  put(b, &end, sizeof end);
  put(b, s->detail, sizeof s->detail);
  put_d(b, s->t_final);
  put_u64(b, s->n_steps);
  put_u64(b, s->n_rhs);
  put_u64(b, s->n_jac);
  put_d(b, s->cpu_s);
  put_d(b, s->wall_s);
  put_u64(b, s->n_fibers);
  for (size_t f = 0; f < s->n_fibers; f++) {
    const fib_fiber_result *fr = &s->fiber[f];
    size_t m = fr->n_flips > 0 ? fr->n_flips - 1 : 0;
    put_u64(b, fr->n_flips);
    put(b, fr->flips, fr->n_flips * sizeof(double));
    put(b, fr->z_mid_flip, fr->n_flips * sizeof(double));
    put(b, fr->tau, m * sizeof(double));
    put(b, fr->dz_mid, m * sizeof(double));
    put_d(b, fr->dz_per_tau);
    put_d(b, fr->migration_rate);
    put_d(b, fr->lag_rate);
  }
  put_u64(b, rc->n_beads);
  put_u64(b, rc->n_fibers);
  put_u64(b, rc->n_frames);
  put(b, rc->step, rc->n_frames * sizeof *rc->step);
  put(b, rc->t, rc->n_frames * sizeof *rc->t);
  put(b, rc->r, rc->n_frames * 3 * rc->n_beads * sizeof *rc->r);
  put(b, rc->obs, rc->n_frames * FIB_OBS_COUNT * rc->n_fibers * sizeof *rc->obs);
}

/* Decode bytes into R; 0 or -1 (malformed). */
int fs_decode(const unsigned char *p, size_t n, result *R) {
  memset(R, 0, sizeof *R);
  reader r = {p, n, 0, 0};
  uint32_t magic;
  int64_t idx;
  int32_t ok, rank, end;
  get(&r, &magic, sizeof magic);
  get(&r, &idx, sizeof idx);
  get(&r, &ok, sizeof ok);
  get(&r, &rank, sizeof rank);
  get(&r, R->host, sizeof R->host);
  get(&r, R->msg, sizeof R->msg);
  R->host[HOST_MAX - 1] = R->msg[MSG_MAX - 1] = '\0';
  if (r.bad || magic != RESULT_MAGIC) return -1;
  R->run = (long)idx;
  R->ok = ok;
  R->rank = rank;
  if (!ok) return 0;
  fib_run_summary *s = &R->sum;
  s->state = NULL; /* the continuation state stays on the worker */
  get(&r, &end, sizeof end);
  s->end = end;
  get(&r, s->detail, sizeof s->detail);
  s->detail[sizeof s->detail - 1] = '\0';
  s->t_final = get_d(&r);
  s->n_steps = (unsigned long)get_u64(&r);
  s->n_rhs = (unsigned long)get_u64(&r);
  s->n_jac = (unsigned long)get_u64(&r);
  s->cpu_s = get_d(&r);
  s->wall_s = get_d(&r);
  uint64_t nf = get_u64(&r);
  if (r.bad || nf == 0 || nf > 100000) return -1;
  s->n_fibers = (size_t)nf;
  if (!(R->fiber = calloc(s->n_fibers, sizeof *R->fiber))) return -1;
  s->fiber = R->fiber;
  for (size_t f = 0; f < s->n_fibers && !r.bad; f++) {
    fib_fiber_result *fr = &R->fiber[f];
    uint64_t nfl = get_u64(&r), m = nfl > 0 ? nfl - 1 : 0;
    fr->n_flips = (size_t)nfl;
    fr->flips = get_doubles(&r, nfl);
    fr->z_mid_flip = get_doubles(&r, nfl);
    fr->tau = get_doubles(&r, m);
    fr->dz_mid = get_doubles(&r, m);
    fr->dz_per_tau = get_d(&r);
    fr->migration_rate = get_d(&r);
    fr->lag_rate = get_d(&r);
  }
  record *rc = &R->rec;
  rc->n_beads = (size_t)get_u64(&r);
  rc->n_fibers = (size_t)get_u64(&r);
  uint64_t nfr = get_u64(&r);
  if (r.bad || rc->n_beads == 0 || rc->n_fibers != s->n_fibers ||
      nfr > (r.n - r.off) / sizeof(double))
    return -1;
  rc->n_frames = rc->cap = (size_t)nfr;
  if (nfr) {
    if (!(rc->step = malloc(rc->n_frames * sizeof *rc->step))) return -1;
    get(&r, rc->step, rc->n_frames * sizeof *rc->step);
    rc->t = get_doubles(&r, nfr);
    rc->r = get_doubles(&r, nfr * 3 * rc->n_beads);
    rc->obs = get_doubles(&r, nfr * FIB_OBS_COUNT * rc->n_fibers);
  }
  return r.bad || r.off != r.n ? -1 : 0;
}

