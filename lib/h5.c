/* h5.c -- HDF5 output in the H5MD 1.1 layout of doc/model.md section 7 (fib_h5.h).
 *
 * Layout decisions (the contract is doc/model.md section 7; H5MD 1.1 is
 * de Buyl, Colberg & Hoefling, CPC 185 (2014) 1546, releases/h5md-1.1.0):
 * - Every string attribute is a FIXED-length, NUL-terminated string of exactly
 *   strlen + 1 bytes, scalar dataspace.  H5MD 1.1 mandates fixed-length
 *   strings for h5md/author/name, the h5md/creator attributes and
 *   box/boundary; one string type for everything keeps readers simple (h5py
 *   returns numpy.bytes_).  Free text (scene_text, command_line,
 *   status_detail) is tagged UTF-8, words ASCII.  A text longer than
 *   TEXT_ATTR_MAX would overflow the 64 KiB object-header message limit of the
 *   default file format, so it is written as a scalar string dataset of the
 *   same name instead (python/fibflow/h5.py reads both).
 * - File types are explicit little-endian (I32LE, I64LE, F64LE): files are
 *   the same on every platform.
 * - Time series are extendible (H5S_UNLIMITED first dimension), chunked along
 *   time, shuffled and deflated (level DEFLATE_LEVEL) when the deflate filter
 *   is available.  Positions: CHUNK_FRAMES frames per chunk, fewer for big
 *   scenes so a chunk stays below CHUNK_BYTES, well inside HDF5's default
 *   1 MiB chunk cache.  step, time and observables: SCALAR_CHUNK_FRAMES
 *   frames (fewer for many fibers): with 64 scalars (512 B) per chunk the
 *   chunk index dominated long files (512 made a 20000-frame file 40 %
 *   smaller).
 * - Object time stamps are off on every group and dataset (and the root group,
 *   via the file creation list).  H5MD 1.1 recommends time tracking, but the
 *   contract wants two identical runs to compare equal except for timings and
 *   provenance.  The default (earliest) file format is kept: it survives a
 *   SIGKILL after a flush without h5clear (ecosystem.md 3.5).  (In that format
 *   only datasets would store a time; groups get the setting all the same, so
 *   a later format change cannot bring time stamps back.)
 * - /observables/<name>/{step,time} are hard links to position's datasets, as
 *   H5MD 1.1 allows for elements sampled together.
 * - /fibflow/{flips,tau} are soft links with RELATIVE targets
 *   ("fibers/1/flips"): HDF5 resolves a relative soft link from the group that
 *   holds it, so the same tree works at the file root and under /runs/<id>.
 * - /fibflow is created at once with status "running", so a run killed before
 *   fib_h5_finish says so; fib_h5_finish replaces its attributes.
 * - date_utc honours SOURCE_DATE_EPOCH (the reproducible-builds convention) so
 *   tests can produce byte-identical files.
 */
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <gsl/gsl_version.h>
#include <hdf5.h>

#include "fib_diag.h"
#include "fib_h5.h"
#include "fib_isa.h"
#include "fib_output.h"
#include "fib_status.h"
#include "fib_version.h"

/* OpenBLAS's own description of itself (declared in its cblas.h, which we do
 * not include: it would clash with GSL's cblas declarations). */
char *openblas_get_config(void);

#define CHUNK_FRAMES 64         /* positions: frames per chunk (at most) */
#define CHUNK_BYTES (256 * 1024) /* positions: bytes per chunk (at most) */
#define SCALAR_CHUNK_FRAMES 512 /* step, time, observables: 4 KiB per column */
#define DEFLATE_LEVEL 4
#define TEXT_ATTR_MAX 60000
#define ERR_MAX 1024
#define REASON_MAX 160
#define H5MD_AUTHOR "unknown" /* a constant: files must not depend on who ran them */

#if defined(__clang__)
#define FIB_COMPILER_ "clang " __clang_version__
#elif defined(__GNUC__)
#define FIB_COMPILER_ "gcc " __VERSION__
#else
#define FIB_COMPILER_ "unknown C99 compiler"
#endif

/* Output names of the observables, straight from the X-macro of fib_diag.h. */
static const char *const obs_names[FIB_OBS_COUNT] = {
#define FIB_OBS_NAME_(id, name, meaning) name,
    FIB_OBS_LIST(FIB_OBS_NAME_)
#undef FIB_OBS_NAME_
};

struct fib_h5 {
  hid_t file;   /* owned by the writer (fib_h5_create), else H5I_INVALID_HID */
  hid_t root;   /* the H5MD root: file root or the caller's group */
  hid_t gcpl;   /* group creation: no time stamps */
  hid_t d_step, d_time, d_pos;
  hid_t d_obs[FIB_OBS_COUNT]; /* H5I_INVALID_HID for absent observables */
  size_t n_beads, n_fibers;
  hsize_t n_frames;
  unsigned long since_flush;  /* frames since the last flush */
  double t_flush;             /* CLOCK_MONOTONIC of the last flush, s */
  int finished, failed;
  fib_output *out;            /* the claimed output (fib_h5_create), else NULL */
  int fd;                     /* the file's descriptor (guard driver), -1 if none */
  char where[2 * FIB_PATH_MAX + 8]; /* file (and group) for messages */
  char err[ERR_MAX];          /* the first error, kept for fib_h5_close */
};

/* ---- errors ------------------------------------------------------------ */

/* The most specific reason HDF5 gives: the innermost description (walking
 * upward starts at the function that detected the error), or, when a system
 * call failed, its errno text: the sec2 driver writes "errno = N" into a long
 * description of every failed read or write. */
static herr_t reason_cb(unsigned n, const H5E_error2_t *e, void *data) {
  char *buf = data;
  const char *p = e && e->desc ? strstr(e->desc, "errno = ") : NULL;
  if (p && buf[REASON_MAX] == 0) {
    int num = atoi(p + 8);
    if (num > 0) {
      snprintf(buf, REASON_MAX, "%s (errno %d)", strerror(num), num);
      buf[REASON_MAX] = 1; /* an errno text wins over later descriptions */
    }
  }
  if (n == 0 && e && e->desc && buf[REASON_MAX] == 0) snprintf(buf, REASON_MAX, "%s", e->desc);
  return 0;
}

/* buf has REASON_MAX + 1 bytes (the last one is reason_cb's flag). */
static void h5_reason(char *buf) {
  buf[0] = '\0';
  buf[REASON_MAX] = 0;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, reason_cb, buf);
  H5Eclear2(H5E_DEFAULT);
}

static int guard_errno(int fd, int clear);
static int guard_last;

/* Record an HDF5 failure: "<where>: <what>: <hdf5 reason>" into w->err (the
 * first error wins, later ones still go to the handler), return FIB_EIO. */
static int h5_fail(fib_h5 *w, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static int h5_fail(fib_h5 *w, const char *fmt, ...) {
  char what[256], reason[REASON_MAX + 1], local[ERR_MAX];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  h5_reason(reason);
  /* A write the guard driver saw fail: its errno is the reason. */
  int e = w->fd >= 0 ? guard_errno(w->fd, 0) : guard_last; /* fd < 0: in H5Fcreate */
  if (e) snprintf(reason, REASON_MAX, "%s (errno %d)", strerror(e), e);
  char *buf = w->failed ? local : w->err;
  size_t len = w->failed ? sizeof local : sizeof w->err;
  w->failed = 1;
  return fib_error_raise(FIB_EIO, buf, len, "%s: %s%s%s", w->where, what,
                         reason[0] ? ": " : "", reason);
}

static void copy_msg(char *msg, size_t len, const char *src) {
  if (msg && len) snprintf(msg, len, "%s", src);
}

/* ---- the guard driver ------------------------------------------------------
 *
 * Two problems of writing HDF5 files on a disk that fills up, solved in the
 * file driver:
 * - HDF5 1.10 cannot close a file whose flush fails: H5F__dest frees the file
 *   structure even when closing failed, but the failure keeps the file's ID
 *   in the ID table, and at exit H5F_term_package closes that ID again
 *   through H5F__close_cb on freed memory (a segfault after every full-disk
 *   error; HDFGroup/hdf5 HDFFV-11052, fixed upstream in PR #2291 for
 *   1.14.1/1.12.3, not in Debian 12's 1.10.8; h5py#914 is the same crash seen
 *   from Python).  A failed write leaves dirty metadata that every later
 *   flush retries, so the close fails as well.
 * - A flush that fails half way leaves a file that is no longer readable:
 *   HDF5 writes the new superblock and B-tree nodes before the raw data
 *   chunks they point to (seen with strace: "filter returned failure during
 *   read" afterwards).
 * The guard driver is the sec2 driver with writes deferred: between two
 * flushes every write and truncate of a file is kept in memory (reads see
 * them), and at the flush (the driver's flush callback, the last step of
 * H5Fflush, and at close) the space for all of them is reserved first with
 * posix_fallocate, which fails with ENOSPC or EFBIG before a byte changes;
 * only then are they written.  After a failure nothing more reaches that file
 * and every later write reports success, so the file on disk stays as the
 * last good flush left it, the close succeeds and every ID is released; the
 * writer learns of the failure from the flush and from guard_errno.  The
 * driver is a copy of sec2's class (its functions, found through a file
 * H5FDopen opens), so the files are ordinary sec2 files for every reader.
 * Deferred data are what HDF5 writes between flushes (the chunk cache's
 * evictions and metadata); past GUARD_PENDING_MAX bytes they are written
 * early, the same way. */
#define GUARD_MAX 64
#define GUARD_PENDING_MAX ((size_t)64 << 20)
typedef struct guard_write_rec {
  haddr_t addr;
  size_t size;
  H5FD_mem_t type;
  unsigned char *data;
} guard_write_rec;
typedef struct guard_entry {
  const H5FD_t *f; /* the open file, NULL once closed (the entry keeps fd and err) */
  int fd, err;
  guard_write_rec *w; /* deferred writes, in order */
  size_t n, cap, bytes;
  haddr_t end;        /* end of the furthest deferred write */
  int trunc;          /* a truncate is deferred */
} guard_entry;
static guard_entry guard_tab[GUARD_MAX];
static H5FD_class_t guard_cls;
static hid_t guard_id = H5I_INVALID_HID;
static H5FD_t *(*sec2_open)(const char *, unsigned, hid_t, haddr_t);
static herr_t (*sec2_read)(H5FD_t *, H5FD_mem_t, hid_t, haddr_t, size_t, void *);
static herr_t (*sec2_write)(H5FD_t *, H5FD_mem_t, hid_t, haddr_t, size_t, const void *);
static herr_t (*sec2_truncate)(H5FD_t *, hid_t, hbool_t);
static herr_t (*sec2_flush)(H5FD_t *, hid_t, hbool_t);
static herr_t (*sec2_close)(H5FD_t *);
static haddr_t (*sec2_get_eof)(const H5FD_t *, H5FD_mem_t);
static haddr_t (*sec2_get_eoa)(const H5FD_t *, H5FD_mem_t);
static herr_t (*sec2_get_handle)(H5FD_t *, hid_t, void **);

static guard_entry *guard_find(const H5FD_t *f) {
  for (int i = 0; f && i < GUARD_MAX; i++)
    if (guard_tab[i].f == f) return &guard_tab[i];
  return NULL;
}

static void guard_drop(guard_entry *e) {
  for (size_t i = 0; i < e->n; i++) free(e->w[i].data);
  free(e->w);
  e->w = NULL;
  e->n = e->cap = e->bytes = 0;
  e->end = 0;
  e->trunc = 0;
}

/* errno of the latest failure of any guarded file (reset before H5Fcreate) */

static int guard_fail(guard_entry *e, int err) {
  if (!e->err) e->err = err ? err : EIO;
  guard_last = e->err;
  guard_drop(e);
  return -1;
}

/* Reserve the space of every deferred write, then write them (module comment). */
static int guard_sync(guard_entry *e, H5FD_t *f, hid_t dxpl, hbool_t closing) {
  if (e->err) return 0;
  if (!e->n && !e->trunc) return 0;
  haddr_t need = e->end, eoa = sec2_get_eoa(f, H5FD_MEM_DEFAULT);
  if (e->trunc && eoa != HADDR_UNDEF && eoa > need) need = eoa;
  struct stat sb;
  if (fstat(e->fd, &sb) != 0) return guard_fail(e, errno);
  if ((haddr_t)sb.st_size < need) {
    int r = posix_fallocate(e->fd, sb.st_size, (off_t)(need - (haddr_t)sb.st_size));
    if (r != 0) return guard_fail(e, r);
  }
  for (size_t i = 0; i < e->n; i++) {
    errno = 0;
    if (sec2_write(f, e->w[i].type, dxpl, e->w[i].addr, e->w[i].size, e->w[i].data) < 0)
      return guard_fail(e, errno);
  }
  int trunc = e->trunc;
  guard_drop(e);
  errno = 0;
  if (trunc && sec2_truncate(f, dxpl, closing) < 0) return guard_fail(e, errno);
  return 0;
}

static H5FD_t *guard_open(const char *name, unsigned flags, hid_t fapl, haddr_t maxaddr) {
  H5FD_t *f = sec2_open(name, flags, fapl, maxaddr);
  if (!f) return NULL;
  void *h = NULL;
  int fd = sec2_get_handle(f, H5P_DEFAULT, &h) >= 0 && h ? *(int *)h : -1;
  for (int i = 0; i < GUARD_MAX; i++)
    if (!guard_tab[i].f && guard_tab[i].err == 0) {
      guard_tab[i] = (guard_entry){f, fd, 0, NULL, 0, 0, 0, 0, 0};
      break;
    }
  return f; /* a full table: this file is written through, unguarded */
}

static herr_t guard_read(H5FD_t *f, H5FD_mem_t type, hid_t dxpl, haddr_t addr, size_t size,
                         void *buf) {
  if (sec2_read(f, type, dxpl, addr, size, buf) < 0) return -1;
  guard_entry *e = guard_find(f);
  if (!e) return 0;
  for (size_t i = 0; i < e->n; i++) { /* later writes over earlier ones */
    const guard_write_rec *w = &e->w[i];
    haddr_t lo = addr > w->addr ? addr : w->addr;
    haddr_t hi = addr + size < w->addr + w->size ? addr + size : w->addr + w->size;
    if (lo < hi) memcpy((unsigned char *)buf + (lo - addr), w->data + (lo - w->addr), hi - lo);
  }
  return 0;
}

static herr_t guard_write(H5FD_t *f, H5FD_mem_t type, hid_t dxpl, haddr_t addr, size_t size,
                          const void *buf) {
  guard_entry *e = guard_find(f);
  if (!e) return sec2_write(f, type, dxpl, addr, size, buf);
  if (e->err) return 0; /* after a failure nothing more reaches the file */
  if (e->bytes + size > GUARD_PENDING_MAX && guard_sync(e, f, dxpl, 0) < 0) return -1;
  unsigned char *copy = malloc(size ? size : 1);
  if (e->n == e->cap) {
    size_t cap = e->cap ? 2 * e->cap : 64;
    guard_write_rec *w = realloc(e->w, cap * sizeof *w);
    if (w) {
      e->w = w;
      e->cap = cap;
    }
  }
  if (!copy || e->n == e->cap) { /* out of memory: write what we have, then this */
    free(copy);
    if (guard_sync(e, f, dxpl, 0) < 0) return -1;
    int r = posix_fallocate(e->fd, (off_t)addr, (off_t)(size ? size : 1));
    if (r != 0) return guard_fail(e, r);
    errno = 0;
    if (sec2_write(f, type, dxpl, addr, size, buf) < 0) return guard_fail(e, errno);
    return 0;
  }
  memcpy(copy, buf, size);
  e->w[e->n++] = (guard_write_rec){addr, size, type, copy};
  e->bytes += size;
  if (addr + size > e->end) e->end = addr + size;
  return 0;
}

static haddr_t guard_get_eof(const H5FD_t *f, H5FD_mem_t type) {
  haddr_t eof = sec2_get_eof(f, type);
  const guard_entry *e = guard_find(f);
  return e && eof != HADDR_UNDEF && e->end > eof ? e->end : eof;
}

static herr_t guard_truncate(H5FD_t *f, hid_t dxpl, hbool_t closing) {
  guard_entry *e = guard_find(f);
  if (!e) return sec2_truncate(f, dxpl, closing);
  if (e->err) return 0;
  e->trunc = 1; /* at the next flush, after the writes */
  return 0;
}

static herr_t guard_flush(H5FD_t *f, hid_t dxpl, hbool_t closing) {
  guard_entry *e = guard_find(f);
  if (e && guard_sync(e, f, dxpl, closing) < 0) return -1;
  return sec2_flush ? sec2_flush(f, dxpl, closing) : 0;
}

static herr_t guard_close(H5FD_t *f) {
  guard_entry *e = guard_find(f);
  if (e) {
    /* A failure here is kept for guard_errno, not returned: a failed close
     * is what crashes HDF5 1.10 at exit. */
    guard_sync(e, f, H5P_DEFAULT, 1);
    guard_drop(e);
    e->f = NULL;
    if (!e->err) e->fd = -1;
  }
  return sec2_close(f);
}

/* The errno of the first failed write to the file with descriptor fd (0:
 * none); clear forgets it once the file is closed. */
static int guard_errno(int fd, int clear) {
  int err = 0;
  for (int i = 0; i < GUARD_MAX && fd >= 0; i++)
    if (guard_tab[i].fd == fd && guard_tab[i].err) {
      err = guard_tab[i].err;
      if (clear && !guard_tab[i].f) guard_tab[i] = (guard_entry){NULL, -1, 0, NULL, 0, 0, 0, 0, 0};
    }
  return err;
}

static hid_t guard_driver(void) {
  if (guard_id >= 0 && H5Iis_valid(guard_id) > 0) return guard_id;
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0 || H5Pset_fapl_sec2(fapl) < 0) {
    if (fapl >= 0) H5Pclose(fapl);
    return H5I_INVALID_HID;
  }
  /* Any readable file gives sec2's class. */
  static const char *const probes[] = {"/proc/self/exe", "/dev/null", "."};
  H5FD_t *f = NULL;
  for (int i = 0; i < 3 && !f; i++) f = H5FDopen(probes[i], H5F_ACC_RDONLY, fapl, HADDR_UNDEF);
  H5Pclose(fapl);
  H5Eclear2(H5E_DEFAULT);
  if (!f) return H5I_INVALID_HID;
  guard_cls = *f->cls;
  H5FDclose(f);
  sec2_open = guard_cls.open;
  sec2_read = guard_cls.read;
  sec2_write = guard_cls.write;
  sec2_truncate = guard_cls.truncate;
  sec2_flush = guard_cls.flush;
  sec2_close = guard_cls.close;
  sec2_get_eof = guard_cls.get_eof;
  sec2_get_eoa = guard_cls.get_eoa;
  sec2_get_handle = guard_cls.get_handle;
  if (!sec2_open || !sec2_read || !sec2_write || !sec2_truncate || !sec2_close ||
      !sec2_get_eof || !sec2_get_eoa || !sec2_get_handle)
    return H5I_INVALID_HID;
  for (int i = 0; i < GUARD_MAX; i++) guard_tab[i].fd = -1;
  guard_cls.name = "fibflow-guard";
  guard_cls.terminate = NULL; /* sec2's own entry terminates sec2 */
  guard_cls.open = guard_open;
  guard_cls.read = guard_read;
  guard_cls.write = guard_write;
  guard_cls.truncate = guard_truncate;
  guard_cls.flush = guard_flush;
  guard_cls.close = guard_close;
  guard_cls.get_eof = guard_get_eof;
  guard_id = H5FDregister(&guard_cls);
  return guard_id;
}

hid_t fib_h5_fapl(void) {
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS), drv = guard_driver();
  /* Strong close: H5Fclose really closes (every object) before a rename. */
  if (fapl < 0 || drv < 0 || H5Pset_driver(fapl, drv, NULL) < 0 ||
      H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0) {
    if (fapl >= 0) H5Pclose(fapl);
    return H5I_INVALID_HID;
  }
  return fapl;
}

static int file_fd(hid_t file) {
  void *h = NULL;
  if (file < 0 || H5Fget_vfd_handle(file, H5P_DEFAULT, &h) < 0 || !h) {
    H5Eclear2(H5E_DEFAULT);
    return -1;
  }
  return *(int *)h;
}

int fib_h5_file_errno(hid_t file) { return guard_errno(file_fd(file), 0); }

void fib_h5_error_text(char *buf, size_t len) {
  char reason[REASON_MAX + 1];
  h5_reason(reason);
  if (buf && len) snprintf(buf, len, "%s", reason);
}

/* ---- small HDF5 helpers (each returns < 0 on failure, closes what it opened) */

hid_t fib_h5_string_type(size_t n, int utf8) {
  hid_t t = H5Tcopy(H5T_C_S1);
  if (t < 0) return t;
  if (H5Tset_size(t, n) < 0 || H5Tset_strpad(t, H5T_STR_NULLTERM) < 0 ||
      H5Tset_cset(t, utf8 ? H5T_CSET_UTF8 : H5T_CSET_ASCII) < 0) {
    H5Tclose(t);
    return -1;
  }
  return t;
}

/* Scalar attribute of file type ftype from memory type mtype, replacing one of
 * the same name (so the sweep program can rewrite attributes it wrote). */
static herr_t attr_put(hid_t obj, const char *name, hid_t ftype, hid_t mtype,
                       const void *val) {
  herr_t rc = -1;
  hid_t sp = H5Screate(H5S_SCALAR), a = -1;
  if (sp < 0) return -1;
  if (H5Aexists(obj, name) > 0 && H5Adelete(obj, name) < 0) goto out;
  a = H5Acreate2(obj, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) goto out;
  rc = H5Awrite(a, mtype, val);
out:
  if (a >= 0 && H5Aclose(a) < 0) rc = -1;
  H5Sclose(sp);
  return rc;
}

int fib_h5_attr_f64(hid_t obj, const char *name, double x) {
  return attr_put(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &x);
}

int fib_h5_attr_i64(hid_t obj, const char *name, long long i) {
  int64_t v = (int64_t)i;
  return attr_put(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v);
}

int fib_h5_attr_i32(hid_t obj, const char *name, int i) {
  int32_t v = (int32_t)i;
  return attr_put(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &v);
}

int fib_h5_attr_str(hid_t obj, const char *name, const char *s, int utf8) {
  if (!s) s = "";
  hid_t t = fib_h5_string_type(strlen(s) + 1, utf8);
  if (t < 0) return -1;
  herr_t rc = attr_put(obj, name, t, t, s);
  if (H5Tclose(t) < 0) rc = -1;
  return rc;
}

static herr_t attr_str(hid_t obj, const char *name, const char *s) {
  return fib_h5_attr_str(obj, name, s, 0);
}

/* 1-D attribute of n elements. */
static herr_t attr_array(hid_t obj, const char *name, hid_t ftype, hid_t mtype,
                         hsize_t n, const void *val) {
  herr_t rc = -1;
  hid_t sp = H5Screate_simple(1, &n, NULL), a = -1;
  if (sp < 0) return -1;
  a = H5Acreate2(obj, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) rc = H5Awrite(a, mtype, val);
  if (a >= 0 && H5Aclose(a) < 0) rc = -1;
  H5Sclose(sp);
  return rc;
}

/* A scalar fixed-length string dataset (long texts; see TEXT_ATTR_MAX). */
static herr_t text_dataset(hid_t loc, const char *name, const char *s) {
  herr_t rc = -1;
  hid_t t = fib_h5_string_type(strlen(s) + 1, 1), sp = -1, dcpl = -1, d = -1;
  if (t < 0) return -1;
  if ((sp = H5Screate(H5S_SCALAR)) < 0) goto out;
  if ((dcpl = H5Pcreate(H5P_DATASET_CREATE)) < 0) goto out;
  if (H5Pset_obj_track_times(dcpl, 0) < 0) goto out;
  d = H5Dcreate2(loc, name, t, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (d < 0) goto out;
  rc = H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, s);
out:
  if (d >= 0 && H5Dclose(d) < 0) rc = -1;
  if (dcpl >= 0) H5Pclose(dcpl);
  if (sp >= 0) H5Sclose(sp);
  H5Tclose(t);
  return rc;
}

/* Free text: an attribute, or a dataset when it is too long for one. */
static herr_t put_text(hid_t loc, const char *name, const char *s) {
  if (!s) s = "";
  if (strlen(s) < TEXT_ATTR_MAX) return fib_h5_attr_str(loc, name, s, 1);
  return text_dataset(loc, name, s);
}

static hid_t group_new(fib_h5 *w, hid_t loc, const char *name) {
  return H5Gcreate2(loc, name, H5P_DEFAULT, w->gcpl, H5P_DEFAULT);
}

/* A fixed-size f64 or int32 dataset written at once (n may be 0): one chunk
 * with a Fletcher32 checksum (filters need chunks), contiguous when empty. */
static hid_t dataset_fixed(hid_t loc, const char *name, hid_t ftype, hid_t mtype,
                           hsize_t n, const void *val) {
  hid_t sp = -1, dcpl = -1, d = -1;
  if ((sp = H5Screate_simple(1, &n, NULL)) < 0) goto fail;
  if ((dcpl = H5Pcreate(H5P_DATASET_CREATE)) < 0) goto fail;
  if (H5Pset_obj_track_times(dcpl, 0) < 0) goto fail;
  if (n > 0 && (H5Pset_chunk(dcpl, 1, &n) < 0 || H5Pset_fletcher32(dcpl) < 0)) goto fail;
  if ((d = H5Dcreate2(loc, name, ftype, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT)) < 0) goto fail;
  if (n > 0 && H5Dwrite(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, val) < 0) goto fail;
  H5Pclose(dcpl);
  H5Sclose(sp);
  return d;
fail:
  if (d >= 0) H5Dclose(d);
  if (dcpl >= 0) H5Pclose(dcpl);
  if (sp >= 0) H5Sclose(sp);
  return -1;
}

/* An empty extendible time series: dims {0, row...}, chunk {cf, row...}. */
static hid_t dataset_series(hid_t loc, const char *name, hid_t ftype, int rank,
                            const hsize_t *row, hsize_t cf) {
  hsize_t dims[3] = {0, 0, 0}, maxd[3] = {H5S_UNLIMITED, 0, 0}, chunk[3] = {cf, 1, 1};
  for (int i = 1; i < rank; i++) dims[i] = maxd[i] = chunk[i] = row[i - 1];
  hid_t sp = -1, dcpl = -1, d = -1;
  if ((sp = H5Screate_simple(rank, dims, maxd)) < 0) goto out;
  if ((dcpl = H5Pcreate(H5P_DATASET_CREATE)) < 0) goto out;
  if (H5Pset_obj_track_times(dcpl, 0) < 0 || H5Pset_chunk(dcpl, rank, chunk) < 0) goto out;
  /* Shuffle before deflate: byte planes of doubles compress much better. */
  if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0 &&
      (H5Pset_shuffle(dcpl) < 0 || H5Pset_deflate(dcpl, DEFLATE_LEVEL) < 0))
    goto out;
  /* Last in the pipeline: the checksum covers the bytes on disk, and a read
   * of a damaged chunk fails (fib_h5_verify). */
  if (H5Pset_fletcher32(dcpl) < 0) goto out;
  d = H5Dcreate2(loc, name, ftype, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
out:
  if (dcpl >= 0) H5Pclose(dcpl);
  if (sp >= 0) H5Sclose(sp);
  return d;
}

/* Append one row at index f of an extendible dataset of the given rank. */
static herr_t append_row(hid_t d, int rank, const hsize_t *row, hsize_t f, hid_t mtype,
                         const void *buf) {
  hsize_t dims[3] = {f + 1, 0, 0}, start[3] = {f, 0, 0}, count[3] = {1, 0, 0};
  for (int i = 1; i < rank; i++) dims[i] = count[i] = row[i - 1];
  herr_t rc = -1;
  hid_t fs = -1, ms = -1;
  if (H5Dset_extent(d, dims) < 0) return -1;
  if ((fs = H5Dget_space(d)) < 0) goto out;
  if (H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) < 0) goto out;
  if ((ms = H5Screate_simple(rank, count, NULL)) < 0) goto out;
  rc = H5Dwrite(d, mtype, ms, fs, H5P_DEFAULT, buf);
out:
  if (ms >= 0) H5Sclose(ms);
  if (fs >= 0) H5Sclose(fs);
  return rc;
}

/* Frames per chunk for rows of row_bytes: at most max, and few enough that a
 * chunk stays below CHUNK_BYTES (inside the default chunk cache). */
static hsize_t chunk_frames(size_t row_bytes, hsize_t max) {
  hsize_t cf = CHUNK_BYTES / (row_bytes ? row_bytes : 1);
  return cf < 1 ? 1 : cf > max ? max : cf;
}

static double now_monotonic(void) {
  struct timespec ts;
  if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) return 0.0;
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A write that failed inside a call whose status HDF5 does not pass on
 * (closing a dataset flushes its sieve buffer) is still seen: the guard
 * driver remembers it. */
static int guard_check(fib_h5 *w, const char *what) {
  int e = w->failed ? 0 : guard_errno(w->fd, 0);
  if (!e) return FIB_SUCCESS;
  w->failed = 1;
  return fib_error_raise(FIB_EIO, w->err, sizeof w->err, "%s: %s: %s (errno %d)", w->where, what,
                         strerror(e), e);
}

static int flush(fib_h5 *w) {
  w->since_flush = 0;
  w->t_flush = now_monotonic();
  if (H5Fflush(w->root, H5F_SCOPE_LOCAL) < 0) return h5_fail(w, "flush");
  return guard_check(w, "write");
}

/* ---- the static tree ----------------------------------------------------- */

static int write_h5md(fib_h5 *w) {
  int rc = FIB_EIO;
  hid_t g = -1, a = -1, c = -1;
  const int32_t version[2] = {1, 1};
  char creator_version[128];
  snprintf(creator_version, sizeof creator_version, "%s (git %s)", fib_version(),
           fib_git_revision());
  if ((g = group_new(w, w->root, "h5md")) < 0) { h5_fail(w, "create group h5md"); goto out; }
  if (attr_array(g, "version", H5T_STD_I32LE, H5T_NATIVE_INT32, 2, version) < 0) {
    h5_fail(w, "write h5md/version");
    goto out;
  }
  if ((a = group_new(w, g, "author")) < 0 || attr_str(a, "name", H5MD_AUTHOR) < 0) {
    h5_fail(w, "write h5md/author");
    goto out;
  }
  if ((c = group_new(w, g, "creator")) < 0 || attr_str(c, "name", "fibflow") < 0 ||
      attr_str(c, "version", creator_version) < 0) {
    h5_fail(w, "write h5md/creator");
    goto out;
  }
  rc = FIB_SUCCESS;
out:
  if (c >= 0) H5Gclose(c);
  if (a >= 0) H5Gclose(a);
  if (g >= 0) H5Gclose(g);
  return rc;
}

static int write_particles(fib_h5 *w, const fib_scene *s) {
  int rc = FIB_EIO;
  hid_t p = -1, fg = -1, box = -1, pos = -1, fi = -1, bt = -1;
  int32_t *index = NULL;
  const hsize_t row[2] = {w->n_beads, 3};
  const hsize_t cf = chunk_frames(24 * w->n_beads, CHUNK_FRAMES);

  if ((p = group_new(w, w->root, "particles")) < 0 || (fg = group_new(w, p, "fiber")) < 0) {
    h5_fail(w, "create group particles/fiber");
    goto out;
  }
  /* H5MD 1.1 box: dimension and boundary are required; no edges, since no
   * boundary is periodic (the walls are physics, not box boundaries). */
  if ((box = group_new(w, fg, "box")) < 0 || fib_h5_attr_i32(box, "dimension", 3) < 0) {
    h5_fail(w, "write particles/fiber/box");
    goto out;
  }
  {
    const char boundary[3][5] = {"none", "none", "none"};
    if ((bt = fib_h5_string_type(5, 0)) < 0 || attr_array(box, "boundary", bt, bt, 3, boundary) < 0) {
      h5_fail(w, "write particles/fiber/box/boundary");
      goto out;
    }
  }
  if ((pos = group_new(w, fg, "position")) < 0) {
    h5_fail(w, "create group particles/fiber/position");
    goto out;
  }
  w->d_step = dataset_series(pos, "step", H5T_STD_I64LE, 1, NULL, SCALAR_CHUNK_FRAMES);
  w->d_time = dataset_series(pos, "time", H5T_IEEE_F64LE, 1, NULL, SCALAR_CHUNK_FRAMES);
  w->d_pos = dataset_series(pos, "value", H5T_IEEE_F64LE, 3, row, cf);
  if (w->d_step < 0 || w->d_time < 0 || w->d_pos < 0) {
    h5_fail(w, "create particles/fiber/position datasets");
    goto out;
  }
  if (attr_str(w->d_time, FIB_H5_UNIT_ATTR, "d/v_m") < 0 || attr_str(w->d_pos, FIB_H5_UNIT_ATTR, "d") < 0) {
    h5_fail(w, "write particles/fiber/position unit attributes");
    goto out;
  }
  if (!(index = malloc(w->n_beads * sizeof *index))) {
    rc = fib_error_raise(FIB_ENOMEM, w->err, sizeof w->err, "%s: out of memory", w->where);
    w->failed = 1;
    goto out;
  }
  for (size_t f = 0, b = 0; f < s->n_fibers; f++)
    for (long i = 0; i < s->fiber[f].N; i++) index[b++] = (int32_t)(f + 1);
  fi = dataset_fixed(fg, "fiber_index", H5T_STD_I32LE, H5T_NATIVE_INT32, w->n_beads, index);
  if (fi < 0) {
    h5_fail(w, "write particles/fiber/fiber_index");
    goto out;
  }
  rc = FIB_SUCCESS;
out:
  free(index);
  if (bt >= 0) H5Tclose(bt);
  if (fi >= 0) H5Dclose(fi);
  if (pos >= 0) H5Gclose(pos);
  if (box >= 0) H5Gclose(box);
  if (fg >= 0) H5Gclose(fg);
  if (p >= 0) H5Gclose(p);
  return rc;
}

static int write_observables(fib_h5 *w, const fib_scene *s) {
  int rc = FIB_EIO;
  hid_t og = -1, g = -1;
  const hsize_t row[1] = {w->n_fibers};
  if ((og = group_new(w, w->root, "observables")) < 0) {
    h5_fail(w, "create group observables");
    goto out;
  }
  for (int o = 0; o < FIB_OBS_COUNT; o++) {
    if (o == FIB_OBS_MIN_WALL && s->walls <= 0) continue; /* absent without walls */
    const char *name = obs_names[o];
    if ((g = group_new(w, og, name)) < 0) {
      h5_fail(w, "create group observables/%s", name);
      goto out;
    }
    /* Sampled with the positions: share their step and time (H5MD 1.1,
     * "Time-dependent data"). */
    if (H5Lcreate_hard(w->root, "particles/fiber/position/step", g, "step", H5P_DEFAULT,
                       H5P_DEFAULT) < 0 ||
        H5Lcreate_hard(w->root, "particles/fiber/position/time", g, "time", H5P_DEFAULT,
                       H5P_DEFAULT) < 0) {
      h5_fail(w, "link observables/%s/{step,time}", name);
      goto out;
    }
    w->d_obs[o] = dataset_series(g, "value", H5T_IEEE_F64LE, 2, row,
                                 chunk_frames(8 * w->n_fibers, SCALAR_CHUNK_FRAMES));
    if (w->d_obs[o] < 0 || attr_str(w->d_obs[o], FIB_H5_UNIT_ATTR, "d") < 0) {
      h5_fail(w, "create observables/%s/value", name);
      goto out;
    }
    H5Gclose(g);
    g = -1;
  }
  rc = FIB_SUCCESS;
out:
  if (g >= 0) H5Gclose(g);
  if (og >= 0) H5Gclose(og);
  return rc;
}

static void utc_date(char *buf, size_t len) {
  time_t t = time(NULL);
  /* Reproducible-builds convention: a fixed date for byte-identical files. */
  const char *sde = getenv("SOURCE_DATE_EPOCH");
  if (sde && *sde) {
    char *end;
    long long v = strtoll(sde, &end, 10);
    if (*end == '\0' && v >= 0) t = (time_t)v;
  }
  struct tm tm;
  if (!gmtime_r(&t, &tm) || !strftime(buf, len, "%Y-%m-%dT%H:%M:%SZ", &tm))
    snprintf(buf, len, "unknown");
}

static int write_provenance(fib_h5 *w, hid_t par, const fib_provenance *p) {
  int rc = FIB_EIO;
  hid_t g = -1;
  unsigned maj = 0, min = 0, rel = 0;
  char hdf5[64], host[256], date[64];
  const char *blas = openblas_get_config();
  if (H5get_libversion(&maj, &min, &rel) < 0) {
    h5_fail(w, "query the HDF5 version");
    return FIB_EIO;
  }
  snprintf(hdf5, sizeof hdf5, "%u.%u.%u", maj, min, rel);
  if (gethostname(host, sizeof host) != 0) snprintf(host, sizeof host, "unknown");
  host[sizeof host - 1] = '\0';
  utc_date(date, sizeof date);

  if ((g = group_new(w, par, "provenance")) < 0) {
    h5_fail(w, "create group parameters/provenance");
    goto out;
  }
  if (attr_str(g, "version", fib_version()) < 0 ||
      attr_str(g, "git_revision", fib_git_revision()) < 0 ||
      attr_str(g, "compiler", FIB_COMPILER_) < 0 || attr_str(g, "gsl_version", gsl_version) < 0 ||
      attr_str(g, "hdf5_version", hdf5) < 0 ||
      attr_str(g, "blas_version", blas ? blas : "unknown") < 0 ||
      attr_str(g, "pair_kernels_isa", fib_isa_name()) < 0 ||
      put_text(g, "command_line", p ? p->command_line : NULL) < 0 ||
      attr_str(g, "host", host) < 0 || attr_str(g, "date_utc", date) < 0) {
    h5_fail(w, "write parameters/provenance attributes");
    goto out;
  }
  rc = FIB_SUCCESS;
out:
  if (g >= 0) H5Gclose(g);
  return rc;
}

static int write_parameters(fib_h5 *w, const fib_scene *s, const fib_provenance *p) {
  int rc = FIB_EIO;
  hid_t g = -1;
  if ((g = group_new(w, w->root, "parameters")) < 0) {
    h5_fail(w, "create group parameters");
    goto out;
  }
  /* One attribute per resolved key, named as its --set key; int -> int64,
   * real -> f64, word -> fixed-length string. */
  size_t n = fib_scene_value_count(s);
  for (size_t i = 0; i < n; i++) {
    fib_scene_value v;
    herr_t hr = -1;
    int st = fib_scene_value_at(s, i, &v);
    if (st != FIB_SUCCESS) {
      rc = fib_error_raise(st, w->err, sizeof w->err, "%s: scene value %zu of %zu: %s",
                           w->where, i, n, fib_strerror(st));
      w->failed = 1;
      goto out;
    }
    switch (v.kind) {
    case FIB_VALUE_INT: hr = fib_h5_attr_i64(g, v.key, v.i); break;
    case FIB_VALUE_REAL: hr = fib_h5_attr_f64(g, v.key, v.x); break;
    case FIB_VALUE_WORD: {
      /* The contract: model.rung holds the rung that ran, never "auto". */
      const char *word = v.s;
      if (strcmp(v.key, "model.rung") == 0 && s->rung_resolved[0]) word = s->rung_resolved;
      hr = attr_str(g, v.key, word);
      break;
    }
    }
    if (hr < 0) {
      h5_fail(w, "write parameters attribute '%s'", v.key);
      goto out;
    }
  }
  if (put_text(g, "scene_text", p ? p->scene_text : NULL) < 0) {
    h5_fail(w, "write parameters/scene_text");
    goto out;
  }
  if (put_text(g, "scene_input", p ? p->scene_input : NULL) < 0) {
    h5_fail(w, "write parameters/scene_input");
    goto out;
  }
  rc = write_provenance(w, g, p);
out:
  if (g >= 0) H5Gclose(g);
  return rc;
}

static int write_static(fib_h5 *w, const fib_scene *s, const fib_provenance *p) {
  int rc;
  hid_t g;
  if ((rc = write_h5md(w)) || (rc = write_particles(w, s)) || (rc = write_observables(w, s)) ||
      (rc = write_parameters(w, s, p)))
    return rc;
  if ((g = group_new(w, w->root, "fibflow")) < 0) return h5_fail(w, "create group fibflow");
  herr_t hr = attr_str(g, "status", fib_end_word(FIB_END_NONE));
  H5Gclose(g);
  if (hr < 0) return h5_fail(w, "write fibflow/status");
  /* A first flush: a run killed from here on leaves a readable file. */
  return flush(w);
}

/* ---- writer life cycle ---------------------------------------------------- */

static fib_h5 *writer_new(const fib_scene *s, int *status, char *msg, size_t len) {
  if (!s || s->n_fibers < 1 || !s->fiber) {
    *status = fib_error_raise(FIB_EINVAL, msg, len, "fib_h5: no scene or a scene without fibers");
    return NULL;
  }
  size_t beads = 0;
  for (size_t f = 0; f < s->n_fibers; f++) {
    if (s->fiber[f].N < 1) {
      *status = fib_error_raise(FIB_EINVAL, msg, len, "fib_h5: fiber %zu has %ld beads", f + 1,
                                s->fiber[f].N);
      return NULL;
    }
    beads += (size_t)s->fiber[f].N;
  }
  fib_h5 *w = calloc(1, sizeof *w);
  if (!w) {
    *status = fib_error_raise(FIB_ENOMEM, msg, len, "fib_h5: out of memory");
    return NULL;
  }
  w->file = w->root = w->gcpl = w->d_step = w->d_time = w->d_pos = H5I_INVALID_HID;
  w->fd = -1;
  for (int o = 0; o < FIB_OBS_COUNT; o++) w->d_obs[o] = H5I_INVALID_HID;
  w->n_beads = beads;
  w->n_fibers = s->n_fibers;
  /* The library never prints: HDF5's own error report is replaced by our
   * messages (this is process-wide, as HDF5's setting is). */
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  return w;
}

/* Close every handle the writer holds; returns < 0 if any close failed. */
static herr_t writer_close_handles(fib_h5 *w) {
  herr_t rc = 0;
  hid_t *d[3] = {&w->d_step, &w->d_time, &w->d_pos};
  for (int i = 0; i < 3; i++)
    if (*d[i] >= 0 && H5Dclose(*d[i]) < 0) rc = -1;
  for (int o = 0; o < FIB_OBS_COUNT; o++)
    if (w->d_obs[o] >= 0 && H5Dclose(w->d_obs[o]) < 0) rc = -1;
  if (w->gcpl >= 0 && H5Pclose(w->gcpl) < 0) rc = -1;
  if (w->root >= 0 && H5Oclose(w->root) < 0) rc = -1;
  if (w->file >= 0 && H5Fclose(w->file) < 0) rc = -1;
  w->d_step = w->d_time = w->d_pos = w->gcpl = w->root = w->file = H5I_INVALID_HID;
  for (int o = 0; o < FIB_OBS_COUNT; o++) w->d_obs[o] = H5I_INVALID_HID;
  return rc;
}

static void writer_free(fib_h5 *w) {
  fib_output_free(w->out);
  free(w);
}

static int writer_init(fib_h5 *w, const fib_scene *s, const fib_provenance *p) {
  if ((w->gcpl = H5Pcreate(H5P_GROUP_CREATE)) < 0 || H5Pset_obj_track_times(w->gcpl, 0) < 0)
    return h5_fail(w, "group creation property list");
  return write_static(w, s, p);
}

fib_h5 *fib_h5_create(const char *path, unsigned flags, const fib_scene *s,
                      const fib_provenance *p, int *status, char *msg, size_t len) {
  int st_local;
  if (!status) status = &st_local;
  if (!path || !*path) {
    *status = fib_error_raise(FIB_EINVAL, msg, len, "fib_h5_create: empty output path");
    return NULL;
  }
  fib_h5 *w = writer_new(s, status, msg, len);
  if (!w) return NULL;
  /* Lock, refusals and an empty PATH.part of our own before HDF5 truncates
   * anything (fib_output.h). */
  if (!(w->out = fib_output_claim(path, flags & FIB_OUTPUT_FORCE, status, msg, len))) {
    writer_free(w);
    return NULL;
  }
  const char *part = fib_output_part(w->out);
  fib_output_quote(part, w->where, sizeof w->where);

  int rc = FIB_EIO;
  hid_t fcpl = H5Pcreate(H5P_FILE_CREATE), fapl = fib_h5_fapl();
  /* The file creation list also creates the root group: no time stamp there
   * either. */
  if (fcpl < 0 || fapl < 0 || H5Pset_obj_track_times(fcpl, 0) < 0) {
    h5_fail(w, "file property lists");
  } else if ((guard_last = 0, w->file = H5Fcreate(part, H5F_ACC_TRUNC, fcpl, fapl)) < 0) {
    h5_fail(w, "create file");
  } else {
    w->fd = file_fd(w->file);
    guard_errno(w->fd, 1); /* forget a closed file's failure on the same descriptor */
    if ((w->root = H5Gopen2(w->file, "/", H5P_DEFAULT)) < 0)
      h5_fail(w, "open root group");
    else
      rc = writer_init(w, s, p);
  }
  if (fcpl >= 0) H5Pclose(fcpl);
  if (fapl >= 0) H5Pclose(fapl);
  if (rc != FIB_SUCCESS) {
    writer_close_handles(w);
    guard_errno(w->fd, 1);
    fib_output_discard(w->out, NULL, 0); /* nothing is left behind */
    *status = rc;
    copy_msg(msg, len, w->err);
    writer_free(w);
    return NULL;
  }
  *status = FIB_SUCCESS;
  return w;
}

fib_h5 *fib_h5_create_in(hid_t loc, const fib_scene *s, const fib_provenance *p, int *status,
                         char *msg, size_t len) {
  int st_local;
  if (!status) status = &st_local;
  fib_h5 *w = writer_new(s, status, msg, len);
  if (!w) return NULL;
  char fname[FIB_PATH_MAX], gname[FIB_PATH_MAX];
  if (H5Fget_name(loc, fname, sizeof fname) < 0 || H5Iget_name(loc, gname, sizeof gname) < 0)
    snprintf(w->where, sizeof w->where, "fib_h5_create_in: location %lld",
             (long long)loc);
  else
    snprintf(w->where, sizeof w->where, "%s:%s", fname, gname);
  int rc;
  {
    hid_t f = H5Iget_file_id(loc);
    if (f >= 0) {
      w->fd = file_fd(f);
      H5Fclose(f);
    }
    H5Eclear2(H5E_DEFAULT);
  }
  /* Our own handle on the group, so the caller may close loc at any time. */
  if ((w->root = H5Oopen(loc, ".", H5P_DEFAULT)) < 0)
    rc = h5_fail(w, "open group");
  else if (H5Iget_type(w->root) != H5I_GROUP)
    rc = h5_fail(w, "not a group or file");
  else
    rc = writer_init(w, s, p);
  if (rc != FIB_SUCCESS) {
    writer_close_handles(w);
    *status = rc;
    copy_msg(msg, len, w->err);
    writer_free(w);
    return NULL;
  }
  *status = FIB_SUCCESS;
  return w;
}

int fib_h5_frame(void *ctx, const fib_frame *fr) {
  fib_h5 *w = ctx;
  if (!w || !fr || !fr->r || !fr->obs)
    return fib_error_raise(FIB_EINVAL, NULL, 0, "fib_h5_frame: NULL writer or frame");
  if (w->failed) return FIB_EIO; /* after a failure the datasets may disagree in length */
  if (fr->n_beads != w->n_beads || fr->n_fibers != w->n_fibers) {
    w->failed = 1;
    return fib_error_raise(FIB_EINVAL, w->err, sizeof w->err,
                           "%s: frame has %zu beads, %zu fibers; the file has %zu, %zu", w->where,
                           fr->n_beads, fr->n_fibers, w->n_beads, w->n_fibers);
  }
  if (guard_check(w, "write") != FIB_SUCCESS) return FIB_EIO;
  const hsize_t f = w->n_frames, row_pos[2] = {w->n_beads, 3}, row_obs[1] = {w->n_fibers};
  const int64_t step = (int64_t)fr->step;
  if (append_row(w->d_step, 1, NULL, f, H5T_NATIVE_INT64, &step) < 0 ||
      append_row(w->d_time, 1, NULL, f, H5T_NATIVE_DOUBLE, &fr->t) < 0 ||
      append_row(w->d_pos, 3, row_pos, f, H5T_NATIVE_DOUBLE, fr->r) < 0)
    return h5_fail(w, "append frame %llu to particles/fiber/position", (unsigned long long)f);
  for (int o = 0; o < FIB_OBS_COUNT; o++) {
    if (w->d_obs[o] < 0) continue;
    if (append_row(w->d_obs[o], 2, row_obs, f, H5T_NATIVE_DOUBLE, fr->obs + o * w->n_fibers) < 0)
      return h5_fail(w, "append frame %llu to observables/%s", (unsigned long long)f,
                     obs_names[o]);
  }
  w->n_frames++;
  /* Periodic flush so a killed run keeps its frames; not every frame, which
   * costs ~30x (ecosystem.md 3.4). */
  if (++w->since_flush >= FIB_H5_FLUSH_FRAMES || now_monotonic() - w->t_flush >= FIB_H5_FLUSH_S)
    return flush(w);
  return FIB_SUCCESS;
}

static int write_fiber(fib_h5 *w, hid_t fibers, size_t k, const fib_fiber_result *r) {
  int rc = FIB_EIO;
  char name[32];
  hid_t g = -1, d = -1;
  const hsize_t nf = r->n_flips, nt = nf > 0 ? nf - 1 : 0;
  struct { const char *name, *unit; const double *v; hsize_t n; } ds[4] = {
      {"flips", "d/v_m", r->flips, nf},
      {"tau", "d/v_m", r->tau, nt},
      {"z_mid_flip", "d", r->z_mid_flip, nf},
      {"dz_mid", "d", r->dz_mid, nt},
  };
  snprintf(name, sizeof name, "%zu", k);
  if ((g = group_new(w, fibers, name)) < 0) {
    h5_fail(w, "create group fibflow/fibers/%s", name);
    goto out;
  }
  for (int i = 0; i < 4; i++) {
    if (ds[i].n > 0 && !ds[i].v) {
      rc = fib_error_raise(FIB_EINVAL, w->err, sizeof w->err, "%s: fiber %zu: %s is NULL",
                           w->where, k, ds[i].name);
      w->failed = 1;
      goto out;
    }
    d = dataset_fixed(g, ds[i].name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, ds[i].n, ds[i].v);
    if (d < 0 || attr_str(d, FIB_H5_UNIT_ATTR, ds[i].unit) < 0) {
      h5_fail(w, "write fibflow/fibers/%s/%s", name, ds[i].name);
      goto out;
    }
    H5Dclose(d);
    d = -1;
  }
  if (fib_h5_attr_f64(g, "dz_per_tau", r->dz_per_tau) < 0 ||
      fib_h5_attr_str(g, "dz_per_tau_note", fib_diag_dz_per_tau_note(r->n_flips), 0) < 0 ||
      fib_h5_attr_f64(g, "migration_rate", r->migration_rate) < 0 ||
      fib_h5_attr_f64(g, "lag_rate", r->lag_rate) < 0) {
    h5_fail(w, "write fibflow/fibers/%s attributes", name);
    goto out;
  }
  rc = FIB_SUCCESS;
out:
  if (d >= 0) H5Dclose(d);
  if (g >= 0) H5Gclose(g);
  return rc;
}

/* /fibflow/continuation: what fib_run_resume needs (fib_h5.h). */
static int write_state(fib_h5 *w, hid_t fg, const fib_run_state *st) {
  int rc = FIB_EIO;
  hid_t g = -1, d = -1;
  int32_t *side = malloc((st->n_fibers ? st->n_fibers : 1) * sizeof *side);
  if (!side) return fib_error_raise(FIB_ENOMEM, w->err, sizeof w->err, "%s: out of memory", w->where);
  for (size_t f = 0; f < st->n_fibers; f++) side[f] = (int32_t)st->side[f];
  struct { const char *name, *unit; hid_t ft, mt; const void *v; hsize_t n; } ds[4] = {
      {"state", "d", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, st->y, st->dim},
      {"x_M0", "d", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, st->xM0, st->n_fibers},
      {"event_side", "1", H5T_STD_I32LE, H5T_NATIVE_INT32, side, st->n_fibers},
      {"lag_fit", "1, d/v_m, d, (d/v_m)^2, d^2/v_m, d/v_m", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
       st->lag_fit, 6 * (hsize_t)st->n_fibers},
  };
  if ((g = group_new(w, fg, "continuation")) < 0) {
    h5_fail(w, "create group fibflow/continuation");
    goto out;
  }
  for (int i = 0; i < 4; i++) {
    d = dataset_fixed(g, ds[i].name, ds[i].ft, ds[i].mt, ds[i].n, ds[i].v);
    if (d < 0 || attr_str(d, FIB_H5_UNIT_ATTR, ds[i].unit) < 0) {
      h5_fail(w, "write fibflow/continuation/%s", ds[i].name);
      goto out;
    }
    H5Dclose(d);
    d = -1;
  }
  if (fib_h5_attr_f64(g, "t", st->t) < 0 || fib_h5_attr_f64(g, "h", st->h) < 0 ||
      fib_h5_attr_f64(g, "frame_velocity", st->frame_velocity) < 0 ||
      fib_h5_attr_f64(g, "frame_origin_t", 0.0) < 0 ||
      fib_h5_attr_i64(g, "n_steps", (long long)st->n_steps) < 0 ||
      fib_h5_attr_i64(g, "n_rhs", (long long)st->n_rhs) < 0 ||
      fib_h5_attr_i64(g, "n_jac", (long long)st->n_jac) < 0 ||
      fib_h5_attr_f64(g, "cpu_s", st->cpu_s) < 0 || fib_h5_attr_f64(g, "wall_s", st->wall_s) < 0) {
    h5_fail(w, "write fibflow/continuation attributes");
    goto out;
  }
  rc = FIB_SUCCESS;
out:
  free(side);
  if (d >= 0) H5Dclose(d);
  if (g >= 0) H5Gclose(g);
  return rc;
}

int fib_h5_finish(fib_h5 *w, const fib_run_summary *sum, char *msg, size_t len) {
  if (!w || !sum)
    return fib_error_raise(FIB_EINVAL, msg, len, "fib_h5_finish: NULL writer or summary");
  if (w->finished)
    return fib_error_raise(FIB_EINVAL, msg, len, "%s: fib_h5_finish called twice", w->where);
  if (sum->n_fibers != w->n_fibers || (sum->n_fibers > 0 && !sum->fiber))
    return fib_error_raise(FIB_EINVAL, msg, len, "%s: summary has %zu fibers, the file %zu",
                           w->where, sum->n_fibers, w->n_fibers);
  w->finished = 1;
  if (w->failed) { /* after a failed write nothing more is written */
    copy_msg(msg, len, w->err);
    return FIB_EIO;
  }
  int rc = FIB_EIO;
  hid_t g = -1, fibers = -1;
  char detail[sizeof sum->detail + 1];
  memcpy(detail, sum->detail, sizeof sum->detail);
  detail[sizeof sum->detail] = '\0'; /* borrowed fixed buffer: never trust its NUL */

  if ((g = H5Gopen2(w->root, "fibflow", H5P_DEFAULT)) < 0) {
    h5_fail(w, "open group fibflow");
    goto out;
  }
  /* Replace the provisional status "running" written at creation. */
  if (H5Adelete(g, "status") < 0 || attr_str(g, "status", fib_end_word(sum->end)) < 0 ||
      fib_h5_attr_str(g, "status_detail", detail, 1) < 0 || fib_h5_attr_f64(g, "t_final", sum->t_final) < 0 ||
      fib_h5_attr_i64(g, "n_steps", (long long)sum->n_steps) < 0 ||
      fib_h5_attr_i64(g, "n_rhs", (long long)sum->n_rhs) < 0 ||
      fib_h5_attr_i64(g, "n_jac", (long long)sum->n_jac) < 0 || fib_h5_attr_f64(g, "cpu_s", sum->cpu_s) < 0 ||
      fib_h5_attr_f64(g, "wall_s", sum->wall_s) < 0) {
    h5_fail(w, "write fibflow attributes");
    goto out;
  }
  if ((fibers = group_new(w, g, "fibers")) < 0) {
    h5_fail(w, "create group fibflow/fibers");
    goto out;
  }
  for (size_t k = 0; k < sum->n_fibers; k++)
    if ((rc = write_fiber(w, fibers, k + 1, &sum->fiber[k])) != FIB_SUCCESS) goto out;
  if (sum->state && sum->state->n_fibers == w->n_fibers &&
      (rc = write_state(w, g, sum->state)) != FIB_SUCCESS)
    goto out;
  rc = FIB_EIO;
  /* Relative targets resolve from fibflow/, wherever the run's root is. */
  if (sum->n_fibers > 0 &&
      (H5Lcreate_soft("fibers/1/flips", g, "flips", H5P_DEFAULT, H5P_DEFAULT) < 0 ||
       H5Lcreate_soft("fibers/1/tau", g, "tau", H5P_DEFAULT, H5P_DEFAULT) < 0)) {
    h5_fail(w, "link fibflow/flips, fibflow/tau");
    goto out;
  }
  rc = flush(w);
out:
  if (fibers >= 0) H5Gclose(fibers);
  if (g >= 0) H5Gclose(g);
  if (rc != FIB_SUCCESS) copy_msg(msg, len, w->err);
  return rc;
}

int fib_h5_close(fib_h5 *w, char *msg, size_t len) {
  if (!w) return FIB_SUCCESS;
  int rc = w->failed ? FIB_EIO : FIB_SUCCESS;
  /* Everything to disk while the handles are open: a failure here is seen
   * here, and the guard driver turns every later write into a no-op, so the
   * closes below succeed and no ID is left for HDF5's exit handler. */
  if (rc == FIB_SUCCESS && w->file >= 0 && H5Fflush(w->file, H5F_SCOPE_GLOBAL) < 0)
    rc = h5_fail(w, "flush");
  if (writer_close_handles(w) < 0 && rc == FIB_SUCCESS) rc = h5_fail(w, "close");
  int e = guard_errno(w->fd, 1);
  if (e && rc == FIB_SUCCESS) {
    w->failed = 1;
    rc = fib_error_raise(FIB_EIO, w->err, sizeof w->err, "%s: close: %s (errno %d)", w->where,
                         strerror(e), e);
  }
  if (w->out) {
    char q[FIB_PATH_MAX + 16];
    fib_output_quote(fib_output_path(w->out), q, sizeof q);
    if (rc == FIB_SUCCESS) {
      /* Renamed only now: flushed and closed without error. */
      if ((rc = fib_output_commit(w->out, w->err, sizeof w->err)) != FIB_SUCCESS) w->failed = 1;
    } else {
      size_t n = strlen(w->err);
      snprintf(w->err + n, sizeof w->err - n,
               "; %s was not replaced, %s keeps the frames flushed before the failure", q,
               w->where);
    }
  }
  if (rc != FIB_SUCCESS) copy_msg(msg, len, w->err);
  writer_free(w);
  return rc;
}

void fib_h5_discard(fib_h5 *w) {
  if (!w) return;
  writer_close_handles(w);
  guard_errno(w->fd, 1);
  if (w->out) fib_output_discard(w->out, NULL, 0);
  writer_free(w);
}

/* ---- verification ------------------------------------------------------------ */

/* Read every dataset under loc (recursively; links followed), so that every
 * chunk's Fletcher32 checksum is checked.  name is loc's path for messages. */
static int verify_group(hid_t loc, const char *name, int depth, char *msg, size_t len) {
  H5G_info_t info;
  char why[REASON_MAX + 1];
  if (depth > 16) return FIB_SUCCESS; /* fibflow's trees are 5 deep */
  if (H5Gget_info(loc, &info) < 0) {
    h5_reason(why);
    return fib_error_raise(FIB_EIO, msg, len, "%s: cannot list: %s", name, why);
  }
  for (hsize_t i = 0; i < info.nlinks; i++) {
    char link[256], path[1024];
    if (H5Lget_name_by_idx(loc, ".", H5_INDEX_NAME, H5_ITER_INC, i, link, sizeof link,
                           H5P_DEFAULT) < 0) {
      h5_reason(why);
      return fib_error_raise(FIB_EIO, msg, len, "%s: cannot list: %s", name, why);
    }
    snprintf(path, sizeof path, "%s/%s", name, link);
    hid_t o = H5Oopen(loc, link, H5P_DEFAULT);
    if (o < 0) {
      h5_reason(why);
      return fib_error_raise(FIB_EIO, msg, len, "%s: cannot open: %s", path, why);
    }
    int st = FIB_SUCCESS;
    H5I_type_t type = H5Iget_type(o);
    if (type == H5I_GROUP) {
      st = verify_group(o, path, depth + 1, msg, len);
    } else if (type == H5I_DATASET) {
      hid_t t = H5Dget_type(o), sp = H5Dget_space(o);
      hssize_t np = sp >= 0 ? H5Sget_simple_extent_npoints(sp) : -1;
      size_t ts = t >= 0 ? H5Tget_size(t) : 0;
      void *buf = np > 0 && ts > 0 ? malloc((size_t)np * ts) : NULL;
      if (t < 0 || np < 0 || (np > 0 && ts == 0)) {
        h5_reason(why);
        st = fib_error_raise(FIB_EIO, msg, len, "%s: cannot read: %s", path, why);
      } else if (np > 0 && !buf) {
        st = fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory", path);
      } else if (np > 0 && H5Dread(o, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0) {
        h5_reason(why);
        st = fib_error_raise(FIB_EIO, msg, len, "%s: cannot read: %s", path, why);
      }
      free(buf);
      if (sp >= 0) H5Sclose(sp);
      if (t >= 0) H5Tclose(t);
    }
    H5Oclose(o);
    if (st) return st;
  }
  return FIB_SUCCESS;
}

int fib_h5_verify(hid_t loc, char *msg, size_t len) {
  char name[FIB_PATH_MAX];
  if (H5Iget_name(loc, name, sizeof name) < 0) snprintf(name, sizeof name, "(group)");
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  int st = verify_group(loc, name, 0, msg, len);
  H5Eclear2(H5E_DEFAULT);
  return st;
}
