/* h5_read.c -- reading a run back from its file (fib_h5.h): texts, the
 * continuation state, the frames.  Used by `fibflow --continue` and
 * `--replay` (README "Continuing and replaying runs").  The layout read is
 * the one lib/h5.c writes (README "Output"); every read is checked and a
 * failure is a status and one line naming the object. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <hdf5.h>
#include "fib_diag.h"
#include "fib_h5.h"
#include "fib_status.h"

static const char *const obs_names[FIB_OBS_COUNT] = {
#define FIB_OBS_NAME_(id, name, meaning) name,
    FIB_OBS_LIST(FIB_OBS_NAME_)
#undef FIB_OBS_NAME_
};

/* Where loc is, for messages ("FILE:/runs/ID" or "FILE"). */
static void where_of(hid_t loc, char *buf, size_t len) {
  char f[FIB_PATH_MAX] = "?", g[FIB_PATH_MAX] = "";
  if (H5Fget_name(loc, f, sizeof f) < 0) snprintf(f, sizeof f, "?");
  if (H5Iget_name(loc, g, sizeof g) < 0) g[0] = '\0';
  H5Eclear2(H5E_DEFAULT);
  if (!g[0] || strcmp(g, "/") == 0) snprintf(buf, len, "%s", f);
  else snprintf(buf, len, "%s:%s", f, g);
}

int fib_h5_read_text(hid_t loc, const char *name, char **text, char *msg, size_t len) {
  char where[2 * FIB_PATH_MAX + 4];
  *text = NULL;
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  where_of(loc, where, sizeof where);
  hid_t a = -1, d = -1, t = -1;
  int is_attr = H5Aexists(loc, name) > 0;
  if (is_attr) a = H5Aopen(loc, name, H5P_DEFAULT);
  else if (H5Lexists(loc, name, H5P_DEFAULT) > 0) d = H5Dopen2(loc, name, H5P_DEFAULT);
  if (a < 0 && d < 0) {
    H5Eclear2(H5E_DEFAULT);
    return fib_error_raise(FIB_EIO, msg, len, "%s: no %s (not a fibflow output of this version?)", where, name);
  }
  int rc = FIB_EIO;
  char *buf = NULL;
  t = is_attr ? H5Aget_type(a) : H5Dget_type(d);
  if (t < 0 || H5Tget_class(t) != H5T_STRING || H5Tis_variable_str(t) > 0) goto out;
  size_t n = H5Tget_size(t);
  if (!(buf = calloc(n + 1, 1))) {
    rc = fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory for %s", where, name);
    goto out;
  }
  if ((is_attr ? H5Aread(a, t, buf) : H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf)) < 0) goto out;
  *text = buf;
  buf = NULL;
  rc = FIB_SUCCESS;
out:
  if (rc == FIB_EIO) fib_error_raise(FIB_EIO, msg, len, "%s: cannot read %s as a string", where, name);
  free(buf);
  if (t >= 0) H5Tclose(t);
  if (a >= 0) H5Aclose(a);
  if (d >= 0) H5Dclose(d);
  H5Eclear2(H5E_DEFAULT);
  return rc;
}

/* Scalar numeric attribute of g as double (any integer or float type). */
static int attr_num(hid_t g, const char *name, double *x) {
  hid_t a = H5Aexists(g, name) > 0 ? H5Aopen(g, name, H5P_DEFAULT) : -1;
  if (a < 0) return -1;
  herr_t r = H5Aread(a, H5T_NATIVE_DOUBLE, x);
  H5Aclose(a);
  return r < 0 ? -1 : 0;
}

/* 1-D dataset `name` of g with exactly n elements into v (memory type mt). */
static int read_1d(hid_t g, const char *name, hid_t mt, size_t n, void *v) {
  if (H5Lexists(g, name, H5P_DEFAULT) <= 0) return -1;
  hid_t d = H5Dopen2(g, name, H5P_DEFAULT);
  if (d < 0) return -1;
  hid_t sp = H5Dget_space(d);
  hsize_t dims[1] = {0};
  int ok = sp >= 0 && H5Sget_simple_extent_ndims(sp) == 1 && H5Sget_simple_extent_dims(sp, dims, NULL) == 1 &&
           dims[0] == (hsize_t)n;
  if (sp >= 0) H5Sclose(sp);
  if (ok && n > 0) ok = H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0;
  H5Dclose(d);
  return ok ? 0 : -1;
}

/* Elements of the 1-D dataset `name` of g, or -1. */
static long length_1d(hid_t g, const char *name) {
  if (H5Lexists(g, name, H5P_DEFAULT) <= 0) return -1;
  hid_t d = H5Dopen2(g, name, H5P_DEFAULT);
  if (d < 0) return -1;
  hid_t sp = H5Dget_space(d);
  hsize_t dims[1] = {0};
  long n = sp >= 0 && H5Sget_simple_extent_ndims(sp) == 1 && H5Sget_simple_extent_dims(sp, dims, NULL) == 1
               ? (long)dims[0]
               : -1;
  if (sp >= 0) H5Sclose(sp);
  H5Dclose(d);
  return n;
}

fib_run_state *fib_h5_read_state(hid_t root, int *status, char *msg, size_t len) {
  int st_local;
  if (!status) status = &st_local;
  char where[2 * FIB_PATH_MAX + 4];
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  where_of(root, where, sizeof where);
  fib_run_state *st = NULL;
  hid_t c = -1, fibers = -1, g = -1;
  size_t *nfl = NULL;
  int32_t *side = NULL;
  const char *what = "fibflow/continuation";
  *status = FIB_EIO;
  if (H5Lexists(root, "fibflow", H5P_DEFAULT) <= 0 ||
      H5Lexists(root, "fibflow/continuation", H5P_DEFAULT) <= 0 ||
      (c = H5Gopen2(root, "fibflow/continuation", H5P_DEFAULT)) < 0) {
    fib_error_raise(FIB_EIO, msg, len,
                    "%s: no /fibflow/continuation (a file of an older fibflow, of a sweep, or of a run "
                    "that did not finish): it cannot be continued",
                    where);
    goto out;
  }
  long dim = length_1d(c, "state"), nf = length_1d(c, "x_M0");
  if (dim < 1 || nf < 1) goto bad;
  what = "fibflow/fibers";
  if ((fibers = H5Gopen2(root, "fibflow/fibers", H5P_DEFAULT)) < 0) goto bad;
  if (!(nfl = calloc((size_t)nf, sizeof *nfl)) || !(side = calloc((size_t)nf, sizeof *side))) goto nomem;
  for (long f = 0; f < nf; f++) {
    char name[32];
    snprintf(name, sizeof name, "%ld/flips", f + 1);
    long n = length_1d(fibers, name);
    if (n < 0) goto bad;
    nfl[f] = (size_t)n;
  }
  if (!(st = fib_run_state_alloc((size_t)dim, (size_t)nf, nfl))) goto nomem;
  for (long f = 0; f < nf; f++) {
    char name[32], name2[40];
    snprintf(name, sizeof name, "%ld", f + 1);
    if ((g = H5Gopen2(fibers, name, H5P_DEFAULT)) < 0) goto bad;
    st->fiber[f].n_flips = nfl[f];
    if (read_1d(g, "flips", H5T_NATIVE_DOUBLE, nfl[f], st->fiber[f].flips) < 0 ||
        read_1d(g, "z_mid_flip", H5T_NATIVE_DOUBLE, nfl[f], st->fiber[f].z_mid_flip) < 0) {
      snprintf(name2, sizeof name2, "fibflow/fibers/%ld", f + 1);
      H5Gclose(g);
      g = -1;
      fib_error_raise(FIB_EIO, msg, len, "%s: %s: cannot read flips and z_mid_flip", where, name2);
      goto out;
    }
    H5Gclose(g);
    g = -1;
  }
  what = "fibflow/continuation";
  double ns = 0, nr = 0, nj = 0, origin = 0;
  if (read_1d(c, "state", H5T_NATIVE_DOUBLE, (size_t)dim, st->y) < 0 ||
      read_1d(c, "x_M0", H5T_NATIVE_DOUBLE, (size_t)nf, st->xM0) < 0 ||
      read_1d(c, "event_side", H5T_NATIVE_INT32, (size_t)nf, side) < 0 ||
      read_1d(c, "lag_fit", H5T_NATIVE_DOUBLE, 6 * (size_t)nf, st->lag_fit) < 0 ||
      attr_num(c, "t", &st->t) < 0 || attr_num(c, "h", &st->h) < 0 ||
      attr_num(c, "frame_velocity", &st->frame_velocity) < 0 || attr_num(c, "frame_origin_t", &origin) < 0 ||
      attr_num(c, "n_steps", &ns) < 0 || attr_num(c, "n_rhs", &nr) < 0 || attr_num(c, "n_jac", &nj) < 0 ||
      attr_num(c, "cpu_s", &st->cpu_s) < 0 || attr_num(c, "wall_s", &st->wall_s) < 0)
    goto bad;
  if (origin != 0.0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: fibflow/continuation frame_origin_t = %g: only 0 is known", where,
                    origin);
    goto out;
  }
  for (long f = 0; f < nf; f++) st->side[f] = side[f] > 0 ? 1 : side[f] < 0 ? -1 : 0;
  st->n_steps = ns >= 0 ? (unsigned long)ns : 0;
  st->n_rhs = nr >= 0 ? (unsigned long)nr : 0;
  st->n_jac = nj >= 0 ? (unsigned long)nj : 0;
  *status = FIB_SUCCESS;
  goto out;
nomem:
  *status = fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory for the stored state", where);
  goto out;
bad:
  fib_error_raise(FIB_EIO, msg, len, "%s: %s is incomplete or unreadable", where, what);
out:
  if (*status != FIB_SUCCESS) {
    fib_run_state_free(st);
    st = NULL;
  }
  free(nfl);
  free(side);
  if (g >= 0) H5Gclose(g);
  if (fibers >= 0) H5Gclose(fibers);
  if (c >= 0) H5Gclose(c);
  H5Eclear2(H5E_DEFAULT);
  return st;
}

/* Read row f of dataset d (rank 1..3, row shape from its extent) into buf. */
static int read_row(hid_t d, hsize_t f, hid_t mt, void *buf) {
  hid_t fs = H5Dget_space(d), ms = -1;
  int rc = -1;
  if (fs < 0) return -1;
  int rank = H5Sget_simple_extent_ndims(fs);
  hsize_t dims[3] = {0, 1, 1}, start[3] = {f, 0, 0}, count[3] = {1, 1, 1};
  if (rank < 1 || rank > 3 || H5Sget_simple_extent_dims(fs, dims, NULL) != rank || f >= dims[0]) goto out;
  for (int i = 1; i < rank; i++) count[i] = dims[i];
  if (H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) < 0) goto out;
  if ((ms = H5Screate_simple(rank, count, NULL)) < 0) goto out;
  rc = H5Dread(d, mt, ms, fs, H5P_DEFAULT, buf) < 0 ? -1 : 0;
out:
  if (ms >= 0) H5Sclose(ms);
  H5Sclose(fs);
  return rc;
}

static hsize_t frames_of(hid_t d, int rank, hsize_t *row) {
  hid_t sp = H5Dget_space(d);
  hsize_t dims[3] = {0, 0, 0};
  if (sp < 0) return 0;
  if (H5Sget_simple_extent_ndims(sp) != rank || H5Sget_simple_extent_dims(sp, dims, NULL) != rank) dims[0] = 0;
  H5Sclose(sp);
  if (row) row[0] = dims[1], row[1] = dims[2];
  return dims[0];
}

int fib_h5_read_frames(hid_t root, int (*frame)(void *ctx, const fib_frame *fr), void *ctx,
                       char *msg, size_t len) {
  char where[2 * FIB_PATH_MAX + 4];
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  where_of(root, where, sizeof where);
  hid_t ds = -1, dt = -1, dp = -1, dobs[FIB_OBS_COUNT];
  for (int o = 0; o < FIB_OBS_COUNT; o++) dobs[o] = -1;
  double *r = NULL, *obs = NULL;
  int rc = FIB_EIO;
  const char *what = "particles/fiber/position";
  if ((ds = H5Dopen2(root, "particles/fiber/position/step", H5P_DEFAULT)) < 0 ||
      (dt = H5Dopen2(root, "particles/fiber/position/time", H5P_DEFAULT)) < 0 ||
      (dp = H5Dopen2(root, "particles/fiber/position/value", H5P_DEFAULT)) < 0)
    goto bad;
  hsize_t row[2] = {0, 0}, orow[2] = {0, 0};
  hsize_t n = frames_of(dp, 3, row);
  if (frames_of(ds, 1, NULL) != n || frames_of(dt, 1, NULL) != n || row[0] < 1 || row[1] != 3) goto bad;
  size_t B = (size_t)row[0], nf = 0;
  for (int o = 0; o < FIB_OBS_COUNT; o++) {
    char name[64];
    snprintf(name, sizeof name, "observables/%s/value", obs_names[o]);
    if (H5Lexists(root, "observables", H5P_DEFAULT) <= 0) goto bad;
    if (H5Lexists(root, name, H5P_DEFAULT) <= 0) continue; /* min_wall without walls */
    what = "observables";
    if ((dobs[o] = H5Dopen2(root, name, H5P_DEFAULT)) < 0 || frames_of(dobs[o], 2, orow) != n) goto bad;
    if (nf && orow[0] != nf) goto bad;
    nf = (size_t)orow[0];
  }
  if (nf < 1) goto bad;
  r = malloc(3 * B * sizeof *r);
  obs = malloc(FIB_OBS_COUNT * nf * sizeof *obs);
  if (!r || !obs) {
    rc = fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory reading the frames", where);
    goto out;
  }
  for (hsize_t f = 0; f < n; f++) {
    int64_t step = 0;
    double t = 0;
    what = "a frame";
    if (read_row(ds, f, H5T_NATIVE_INT64, &step) < 0 || read_row(dt, f, H5T_NATIVE_DOUBLE, &t) < 0 ||
        read_row(dp, f, H5T_NATIVE_DOUBLE, r) < 0)
      goto bad;
    for (int o = 0; o < FIB_OBS_COUNT; o++) {
      if (dobs[o] < 0) {
        for (size_t k = 0; k < nf; k++) obs[o * nf + k] = INFINITY; /* as fib_diag_eval without walls */
      } else if (read_row(dobs[o], f, H5T_NATIVE_DOUBLE, obs + o * nf) < 0) {
        goto bad;
      }
    }
    fib_frame fr = {(long)step, t, B, nf, r, obs};
    if (frame(ctx, &fr)) {
      rc = fib_error_raise(FIB_EIO, msg, len, "%s: copying frame %llu failed", where, (unsigned long long)f);
      goto out;
    }
  }
  rc = FIB_SUCCESS;
  goto out;
bad:
  fib_error_raise(FIB_EIO, msg, len, "%s: %s is missing, inconsistent or unreadable", where, what);
out:
  free(r);
  free(obs);
  for (int o = 0; o < FIB_OBS_COUNT; o++)
    if (dobs[o] >= 0) H5Dclose(dobs[o]);
  if (dp >= 0) H5Dclose(dp);
  if (dt >= 0) H5Dclose(dt);
  if (ds >= 0) H5Dclose(ds);
  H5Eclear2(H5E_DEFAULT);
  return rc;
}
