/* initial.c -- initial beads from a file (fiber.initial; fib_scene.h,
 * fib_scene_read_beads): a frame of a fibflow output or a text bead list. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <hdf5.h>
#include "fib_scene.h"
#include "fib_status.h"

#define BEADS_MAX 100000  /* fiber.N's bound */
#define LINE_SHOW 60

/* Consecutive beads at one place make a bond of length 0 (a force of 0/0). */
static int check_bonds(const double *r, size_t n, char *msg, size_t len) {
  for (size_t i = 0; i + 1 < n; i++) {
    const double *a = r + 3 * i, *b = a + 3;
    if (a[0] == b[0] && a[1] == b[1] && a[2] == b[2])
      return fib_error_raise(FIB_ERANGE, msg, len, "beads %zu and %zu are at the same place (%.9g, %.9g, %.9g)",
                             i + 1, i + 2, a[0], a[1], a[2]);
  }
  return FIB_SUCCESS;
}

/* A line for a message: at most LINE_SHOW characters, controls as '?'. */
static void show_line(const char *t, size_t n, char *buf) {
  size_t k = 0;
  for (; k < n && k < LINE_SHOW; k++) buf[k] = (unsigned char)t[k] < 0x20 ? '?' : t[k];
  if (k < n) memcpy(buf + k, "...", 4);
  else buf[k] = '\0';
}

static int read_text(const char *path, double **out, size_t *n_out, char *msg, size_t len) {
  FILE *fp = fopen(path, "r");
  if (!fp) return fib_error_raise(FIB_EIO, msg, len, "cannot open %s: %s", path, strerror(errno));
  size_t cap = 64, n = 0;
  double *r = malloc(3 * cap * sizeof *r);
  char line[512], shown[LINE_SHOW + 4];
  int st = r ? FIB_SUCCESS : FIB_ENOMEM, lineno = 0;
  while (st == FIB_SUCCESS && fgets(line, sizeof line, fp)) {
    lineno++;
    size_t ln = strlen(line);
    if (ln == sizeof line - 1 && line[ln - 1] != '\n') {
      st = fib_error_raise(FIB_EVALUE, msg, len, "%s:%d: line longer than %zu characters", path, lineno,
                           sizeof line - 2);
      break;
    }
    char *hash = strchr(line, '#');
    if (hash) *hash = '\0';
    char *p = line;
    while (isspace((unsigned char)*p)) p++;
    if (!*p) continue;
    double v[3];
    int k = 0;
    char *end = p;
    for (; k < 3; k++) {
      errno = 0;
      v[k] = strtod(p, &end);
      if (end == p || !(isspace((unsigned char)*end) || *end == '\0') || !isfinite(v[k])) break;
      p = end;
      while (*p == ' ' || *p == '\t') p++;
    }
    while (isspace((unsigned char)*p)) p++;
    if (k < 3 || *p) {
      size_t l2 = strcspn(line, "\r\n");
      show_line(line, l2, shown);
      st = fib_error_raise(FIB_EVALUE, msg, len, "%s:%d: \"%s\": want three finite numbers \"x y z\" per bead",
                           path, lineno, shown);
      break;
    }
    if (n == BEADS_MAX) {
      st = fib_error_raise(FIB_ERANGE, msg, len, "%s: more than %d beads", path, BEADS_MAX);
      break;
    }
    if (n == cap) {
      double *g = realloc(r, 6 * cap * sizeof *r);
      if (!g) {
        st = FIB_ENOMEM;
        break;
      }
      r = g;
      cap *= 2;
    }
    memcpy(r + 3 * n, v, sizeof v);
    n++;
  }
  if (st == FIB_SUCCESS && ferror(fp)) st = fib_error_raise(FIB_EIO, msg, len, "cannot read %s: %s", path, strerror(errno));
  fclose(fp);
  if (st == FIB_ENOMEM) fib_error_raise(FIB_ENOMEM, msg, len, "out of memory reading %s", path);
  if (st == FIB_SUCCESS && n < 2)
    st = fib_error_raise(FIB_ERANGE, msg, len, "%s: %zu bead%s (a fiber needs at least 2 \"x y z\" lines)", path, n,
                         n == 1 ? "" : "s");
  if (st == FIB_SUCCESS) st = check_bonds(r, n, msg, len);
  if (st) {
    free(r);
    return st;
  }
  *out = r;
  *n_out = n;
  return FIB_SUCCESS;
}

/* 1 when the file starts with the HDF5 signature. */
static int is_hdf5(const char *path) {
  static const unsigned char sig[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  unsigned char b[8];
  FILE *fp = fopen(path, "rb");
  if (!fp) return 0;
  size_t n = fread(b, 1, 8, fp);
  fclose(fp);
  return n == 8 && memcmp(b, sig, 8) == 0;
}

static int read_h5(const char *path, int has_frame, long frame, size_t fiber, double **out, size_t *n_out,
                   char *msg, size_t len) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT), d = -1, di = -1, fs = -1, ms = -1;
  if (f < 0) {
    H5Eclear2(H5E_DEFAULT);
    return fib_error_raise(FIB_EIO, msg, len, "cannot open %s as HDF5", path);
  }
  int st = FIB_EVALUE;
  double *all = NULL, *r = NULL;
  int32_t *index = NULL;
  hsize_t dims[3] = {0, 0, 0}, di_n = 0;
  if (H5Lexists(f, "particles", H5P_DEFAULT) <= 0 || H5Lexists(f, "particles/fiber", H5P_DEFAULT) <= 0 ||
      H5Lexists(f, "particles/fiber/position", H5P_DEFAULT) <= 0 ||
      (d = H5Dopen2(f, "particles/fiber/position/value", H5P_DEFAULT)) < 0 ||
      (di = H5Dopen2(f, "particles/fiber/fiber_index", H5P_DEFAULT)) < 0 || (fs = H5Dget_space(d)) < 0 ||
      H5Sget_simple_extent_ndims(fs) != 3 || H5Sget_simple_extent_dims(fs, dims, NULL) != 3 || dims[2] != 3) {
    fib_error_raise(FIB_EVALUE, msg, len,
                    "%s: no /particles/fiber/position/value and fiber_index (not a single run's fibflow output)",
                    path);
    goto out;
  }
  {
    hid_t is = H5Dget_space(di);
    if (is < 0 || H5Sget_simple_extent_ndims(is) != 1 || H5Sget_simple_extent_dims(is, &di_n, NULL) != 1 ||
        di_n != dims[1]) {
      if (is >= 0) H5Sclose(is);
      fib_error_raise(FIB_EVALUE, msg, len, "%s: fiber_index does not match the positions", path);
      goto out;
    }
    H5Sclose(is);
  }
  long nfr = (long)dims[0], k = has_frame ? frame : -1;
  if (k < 0) k += nfr;
  if (nfr == 0 || k < 0 || k >= nfr) {
    st = FIB_ERANGE;
    if (has_frame)
      fib_error_raise(FIB_ERANGE, msg, len, "%s: frame %ld out of range (it has %ld frames: 0 ... %ld, or -1 for the last)",
                      path, frame, nfr, nfr - 1);
    else
      fib_error_raise(FIB_ERANGE, msg, len, "%s: no frames", path);
    goto out;
  }
  size_t B = (size_t)dims[1];
  all = malloc(3 * B * sizeof *all);
  index = malloc(B * sizeof *index);
  if (!all || !index) {
    st = fib_error_raise(FIB_ENOMEM, msg, len, "out of memory reading %s", path);
    goto out;
  }
  hsize_t start[3] = {(hsize_t)k, 0, 0}, count[3] = {1, B, 3};
  if (H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) < 0 ||
      (ms = H5Screate_simple(3, count, NULL)) < 0 ||
      H5Dread(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, all) < 0 ||
      H5Dread(di, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, index) < 0) {
    st = fib_error_raise(FIB_EIO, msg, len, "%s: cannot read frame %ld", path, k);
    goto out;
  }
  /* Fibers of the file: 1 .. max(index), beads in order. */
  int32_t nf = 0;
  for (size_t b = 0; b < B; b++) nf = index[b] > nf ? index[b] : nf;
  int32_t want = nf == 1 ? 1 : (int32_t)(fiber + 1);
  if (want > nf) {
    st = fib_error_raise(FIB_ERANGE, msg, len, "%s has %d fibers: none for fiber %zu (a file of one fiber gives it to "
                         "every fiber, one of several fibers gives fiber K its fiber K)", path, (int)nf, fiber + 1);
    goto out;
  }
  size_t n = 0, first = 0;
  for (size_t b = 0; b < B; b++)
    if (index[b] == want) {
      if (!n) first = b;
      n++;
    }
  if (n < 2) {
    st = fib_error_raise(FIB_ERANGE, msg, len, "%s: fiber %d has %zu beads", path, (int)want, n);
    goto out;
  }
  if (!(r = malloc(3 * n * sizeof *r))) {
    st = fib_error_raise(FIB_ENOMEM, msg, len, "out of memory reading %s", path);
    goto out;
  }
  memcpy(r, all + 3 * first, 3 * n * sizeof *r);
  for (size_t i = 0; i < 3 * n; i++)
    if (!isfinite(r[i])) {
      st = fib_error_raise(FIB_EVALUE, msg, len, "%s: frame %ld holds non-finite positions", path, k);
      goto out;
    }
  if ((st = check_bonds(r, n, msg, len))) goto out;
  *out = r;
  r = NULL;
  *n_out = n;
  st = FIB_SUCCESS;
out:
  free(r);
  free(all);
  free(index);
  if (ms >= 0) H5Sclose(ms);
  if (fs >= 0) H5Sclose(fs);
  if (di >= 0) H5Dclose(di);
  if (d >= 0) H5Dclose(d);
  H5Fclose(f);
  H5Eclear2(H5E_DEFAULT);
  return st;
}

int fib_scene_read_beads(const char *spec, size_t fiber, double **r, size_t *n, char *msg, size_t len) {
  if (!spec || !r || !n) return fib_error_raise(FIB_EINVAL, msg, len, "no file");
  *r = NULL;
  *n = 0;
  /* FILE.h5:FRAME when the part before the last ':' is an HDF5 file and the
   * rest an integer. */
  const char *colon = strrchr(spec, ':');
  if (colon && colon > spec) {
    char *end;
    errno = 0;
    long k = strtol(colon + 1, &end, 10);
    size_t pl = (size_t)(colon - spec);
    char path[FIB_PATH_MAX];
    if (pl < sizeof path) {
      memcpy(path, spec, pl);
      path[pl] = '\0';
      if (is_hdf5(path)) {
        if (!colon[1] || *end || errno == ERANGE)
          return fib_error_raise(FIB_EVALUE, msg, len, "\"%s\": the frame after ':' is not an integer", colon + 1);
        return read_h5(path, 1, k, fiber, r, n, msg, len);
      }
    }
  }
  if (is_hdf5(spec)) return read_h5(spec, 0, -1, fiber, r, n, msg, len);
  return read_text(spec, r, n, msg, len);
}
