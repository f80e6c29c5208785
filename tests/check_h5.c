/* check_h5.c -- the HDF5 writer (fib_h5.h) against the doc/model.md section 7 table.
 *
 * Files are written through the public API and read back with the plain HDF5
 * C API, so the checks are independent of the writer's helpers.  The expected
 * observable names are spelled out from doc/model.md, not taken from
 * fib_diag.h, so a drift between the header and the contract fails here.
 */
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <hdf5.h>

#include "fib_diag.h"
#include "fib_h5.h"
#include "fib_isa.h"
#include "fib_status.h"
#include "fib_version.h"
#include "fibtest.h"

/* doc/model.md section 7, in order; min_wall only with walls. */
static const char *const contract_obs[] = {"z_mid", "x_mid", "x_M",    "z_M",
                                           "dx",    "dz",    "lag",    "lag_path",
                                           "length", "min_gap", "min_wall"};
#define N_CONTRACT_OBS 11

/* ---- fixtures ------------------------------------------------------------ */

static char tmpdir[256];

static void make_tmpdir(void) {
  const char *base = getenv("TMPDIR");
  snprintf(tmpdir, sizeof tmpdir, "%s/check_h5.XXXXXX", base && *base ? base : "/tmp");
  ck_assert_msg(mkdtemp(tmpdir) != NULL, "mkdtemp: %s", strerror(errno));
}

static void remove_tmpdir(void) {
  /* Only the files the tests create, then the (then empty) directory. */
  const char *names[] = {"run.h5", "run.h5.part", "sweep.h5", "a.h5", "b.h5", "c.h5",
                         "killed.h5", "killed.h5.part", "bad.h5", "bad.h5.part", "nofinish.h5"};
  char p[512];
  for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
    snprintf(p, sizeof p, "%s/%s", tmpdir, names[i]);
    remove(p);
  }
  rmdir(tmpdir);
}

static void tpath(char *buf, size_t len, const char *name) {
  snprintf(buf, len, "%s/%s", tmpdir, name);
}

static int file_exists(const char *p) {
  struct stat sb;
  return stat(p, &sb) == 0;
}

/* A hand-made scene (the struct is plain data): 2 fibers of 3 and 4 beads. */
static fib_scene *make_scene(long walls) {
  fib_scene *s = calloc(1, sizeof *s);
  ck_assert_ptr_nonnull(s);
  s->n_fibers = 2;
  s->fiber = calloc(2, sizeof *s->fiber);
  ck_assert_ptr_nonnull(s->fiber);
  for (int f = 0; f < 2; f++) {
    fib_fiber_spec *fs = &s->fiber[f];
    fs->N = 3 + f;
    fs->k = 10;
    fs->l0 = 1.05;
    fs->A_bend = 0.5 + f;
    fs->x0 = 10.0 * f;
    fs->y0 = 0;
    fs->z0 = 15 + 5 * f;
  }
  s->h = 50;
  s->walls = walls;
  snprintf(s->flow_type, sizeof s->flow_type, "%s", walls ? "poiseuille" : "shear");
  s->vm = 1;
  s->shear_rate = 0.1;
  snprintf(s->rung, sizeof s->rung, "auto");
  snprintf(s->rung_resolved, sizeof s->rung_resolved, "%s", walls ? "rpy-wall2" : "rpy");
  snprintf(s->planar, sizeof s->planar, "auto");
  s->t_end = 100;
  s->dt_out = 1;
  snprintf(s->stepper, sizeof s->stepper, "rk8pd");
  s->rtol = 1e-8;
  s->atol = 1e-10;
  s->max_flips = 0;
  s->max_steps = 0;
  s->max_wall_s = 0;
  s->min_center_distance = 0.5;
  snprintf(s->output_file, sizeof s->output_file, "out.h5");
  return s;
}

static void free_scene(fib_scene *s) {
  if (s) free(s->fiber);
  free(s);
}

#define NB 7 /* beads of make_scene */
#define NF 2 /* fibers */

/* Synthetic frame f: distinct, exactly representable values. */
static double pos_val(size_t f, size_t b, int k) { return 1000.0 * f + 10.0 * b + k + 0.25; }
static double obs_val(size_t f, int o, size_t fib) { return 100.0 * o + f + 0.5 * fib; }

static void write_frames(fib_h5 *w, size_t n) {
  double r[3 * NB], obs[FIB_OBS_COUNT * NF];
  for (size_t f = 0; f < n; f++) {
    for (size_t b = 0; b < NB; b++)
      for (int k = 0; k < 3; k++) r[3 * b + k] = pos_val(f, b, k);
    for (int o = 0; o < FIB_OBS_COUNT; o++)
      for (size_t i = 0; i < NF; i++) obs[o * NF + i] = obs_val(f, o, i);
    fib_frame fr = {.step = (long)(7 * f), .t = 0.5 * f, .n_beads = NB, .n_fibers = NF,
                    .r = r, .obs = obs};
    ck_assert_int_eq(fib_h5_frame(w, &fr), FIB_SUCCESS);
  }
}

/* The continuation state of the standard file: distinct, exact values. */
#define DIM0 16
static double state_y[DIM0], state_xM0[NF] = {1.5, -2.0}, state_lag[6 * NF];
static int state_side[NF] = {1, -1};
static fib_run_state state0 = {.t = 31.0, .h = 0.75, .frame_velocity = 0.3125, .dim = DIM0, .y = state_y,
                               .n_fibers = NF, .xM0 = state_xM0, .side = state_side, .lag_fit = state_lag,
                               .n_steps = 1234, .n_rhs = 5678, .n_jac = 9, .cpu_s = 1.0, .wall_s = 1.25};
static void fill_state(void) {
  for (int i = 0; i < DIM0; i++) state_y[i] = 0.5 * i - 1.0;
  for (int i = 0; i < 6 * NF; i++) state_lag[i] = 0.25 * i;
}

/* Summary: fiber 1 flipped 3 times, fiber 2 never (empty datasets). */
static double flips1[] = {10.5, 20.25, 31.0}, zflip1[] = {15.0, 15.125, 15.375},
              tau1[] = {9.75, 10.75}, dz1[] = {0.125, 0.25};

static fib_run_summary make_summary(fib_fiber_result res[2], double cpu) {
  fill_state();
  res[0] = (fib_fiber_result){.n_flips = 3, .flips = flips1, .z_mid_flip = zflip1,
                              .tau = tau1, .dz_mid = dz1, .dz_per_tau = 0.25,
                              .migration_rate = 0.0125, .lag_rate = NAN};
  res[1] = (fib_fiber_result){.n_flips = 0, .dz_per_tau = NAN, .migration_rate = NAN,
                              .lag_rate = -0.5};
  fib_run_summary sum = {.end = FIB_END_MAX_FLIPS, .t_final = 31.0, .n_steps = 1234,
                         .n_rhs = 5678, .n_jac = 9, .cpu_s = cpu, .wall_s = cpu + 0.25,
                         .n_fibers = 2, .fiber = res, .state = &state0};
  snprintf(sum.detail, sizeof sum.detail, "fiber 1 reached run.max_flips = 3 at t = 31");
  return sum;
}

static const fib_provenance prov = {
    .command_line = "fibflow --set run.max_flips=3 -o run.h5",
    .scene_text = "[fiber]\nN = 3\n\n[fiber.2]\nN = 4\n\n[run]\nmax_flips = 3\n",
    .scene_input = "[fiber]\nN = 3\n# second fiber\n[fiber.2]\nN = 4\n--set run.max_flips=3\n"};

#define N_FRAMES 150 /* crosses two 64-frame chunk boundaries */

/* Write the standard file at path (single-run API); returns the scene used. */
static void write_run(const char *path, long walls, double cpu) {
  char msg[512];
  int st = -1;
  fib_scene *s = make_scene(walls);
  fib_h5 *w = fib_h5_create(path, 0, s, &prov, &st, msg, sizeof msg);
  ck_assert_msg(w != NULL, "create: %s", msg);
  ck_assert_int_eq(st, FIB_SUCCESS);
  write_frames(w, N_FRAMES);
  fib_fiber_result res[2];
  fib_run_summary sum = make_summary(res, cpu);
  ck_assert_msg(fib_h5_finish(w, &sum, msg, sizeof msg) == FIB_SUCCESS, "finish: %s", msg);
  ck_assert_msg(fib_h5_close(w, msg, sizeof msg) == FIB_SUCCESS, "close: %s", msg);
  free_scene(s);
}

/* ---- readers (plain HDF5 C API) ------------------------------------------- */

static hid_t open_ro(const char *path) {
  hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  ck_assert_msg(f >= 0, "cannot open %s", path);
  return f;
}

/* Open attribute obj@name, check it is scalar; returns the attribute. */
static hid_t attr_open_scalar(hid_t loc, const char *obj, const char *name) {
  hid_t a = H5Aopen_by_name(loc, obj, name, H5P_DEFAULT, H5P_DEFAULT);
  ck_assert_msg(a >= 0, "missing attribute %s@%s", obj, name);
  hid_t sp = H5Aget_space(a);
  ck_assert_int_eq(H5Sget_simple_extent_type(sp), H5S_SCALAR);
  H5Sclose(sp);
  return a;
}

/* Fixed-length NUL-terminated string attribute equal to want. */
static void ck_attr_str(hid_t loc, const char *obj, const char *name, const char *want) {
  hid_t a = attr_open_scalar(loc, obj, name), t = H5Aget_type(a);
  ck_assert_int_eq(H5Tget_class(t), H5T_STRING);
  ck_assert_msg(H5Tis_variable_str(t) == 0, "%s@%s: not a fixed-length string", obj, name);
  ck_assert_int_eq(H5Tget_strpad(t), H5T_STR_NULLTERM);
  size_t n = H5Tget_size(t);
  char *buf = calloc(n + 1, 1);
  ck_assert_ptr_nonnull(buf);
  ck_assert_int_ge(H5Aread(a, t, buf), 0);
  ck_assert_msg(strcmp(buf, want) == 0, "%s@%s = '%s', want '%s'", obj, name, buf, want);
  ck_assert_uint_eq(n, strlen(want) + 1);
  free(buf);
  H5Tclose(t);
  H5Aclose(a);
}

/* A non-empty fixed-length string attribute (provenance); returns it in buf. */
static void ck_attr_str_any(hid_t loc, const char *obj, const char *name, char *buf,
                            size_t len) {
  hid_t a = attr_open_scalar(loc, obj, name), t = H5Aget_type(a);
  ck_assert_int_eq(H5Tget_class(t), H5T_STRING);
  ck_assert_int_eq(H5Tis_variable_str(t), 0);
  size_t n = H5Tget_size(t);
  ck_assert_uint_le(n, len);
  ck_assert_int_ge(H5Aread(a, t, buf), 0);
  buf[n - 1] = '\0';
  H5Tclose(t);
  H5Aclose(a);
}

static long long ck_attr_int(hid_t loc, const char *obj, const char *name, size_t size) {
  hid_t a = attr_open_scalar(loc, obj, name), t = H5Aget_type(a);
  ck_assert_int_eq(H5Tget_class(t), H5T_INTEGER);
  ck_assert_msg(H5Tget_size(t) == size, "%s@%s: %zu-byte integer, want %zu", obj, name,
                H5Tget_size(t), size);
  ck_assert_int_eq(H5Tget_sign(t), H5T_SGN_2);
  int64_t v = 0;
  ck_assert_int_ge(H5Aread(a, H5T_NATIVE_INT64, &v), 0);
  H5Tclose(t);
  H5Aclose(a);
  return (long long)v;
}

static double ck_attr_f64(hid_t loc, const char *obj, const char *name) {
  hid_t a = attr_open_scalar(loc, obj, name), t = H5Aget_type(a);
  ck_assert_int_eq(H5Tget_class(t), H5T_FLOAT);
  ck_assert_uint_eq(H5Tget_size(t), 8);
  double v = 0;
  ck_assert_int_ge(H5Aread(a, H5T_NATIVE_DOUBLE, &v), 0);
  H5Tclose(t);
  H5Aclose(a);
  return v;
}

static herr_t count_cb(hid_t loc, const char *name, const H5A_info_t *info, void *data) {
  (void)loc; (void)name; (void)info;
  ++*(int *)data;
  return 0;
}

/* Exactly n attributes on obj: nothing missing, nothing unexpected. */
static void ck_attr_count(hid_t loc, const char *obj, int n) {
  hid_t o = H5Oopen(loc, obj, H5P_DEFAULT);
  ck_assert_msg(o >= 0, "missing object %s", obj);
  int count = 0;
  ck_assert_int_ge(H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, count_cb, &count), 0);
  ck_assert_msg(count == n, "%s has %d attributes, want %d", obj, count, n);
  H5Oclose(o);
}

/* Exactly n links in group path. */
static void ck_links(hid_t loc, const char *path, hsize_t n) {
  H5G_info_t gi;
  ck_assert_msg(H5Gget_info_by_name(loc, path, &gi, H5P_DEFAULT) >= 0, "missing group %s", path);
  ck_assert_msg(gi.nlinks == n, "%s has %llu links, want %llu", path,
                (unsigned long long)gi.nlinks, (unsigned long long)n);
}

/* No object time stamps stored.  (H5Pget_obj_track_times on a retrieved
 * creation list reports the default in HDF5 1.10, so ask the object header;
 * the object-info call changed in 1.12.) */
static void ck_untimed(hid_t loc, const char *path) {
#if H5_VERSION_GE(1, 12, 0)
  H5O_info2_t oi;
  ck_assert_int_ge(H5Oget_info_by_name3(loc, path, &oi, H5O_INFO_TIME, H5P_DEFAULT), 0);
#else
  H5O_info_t oi;
  ck_assert_int_ge(H5Oget_info_by_name2(loc, path, &oi, H5O_INFO_TIME, H5P_DEFAULT), 0);
#endif
  ck_assert_msg(oi.atime == 0 && oi.mtime == 0 && oi.ctime == 0 && oi.btime == 0,
                "%s: object time stamps are stored", path);
}

/* Dataset of class cls, element size, rank and dims; no time stamps. */
static void ck_dset(hid_t loc, const char *path, H5T_class_t cls, size_t size, int rank,
                    const hsize_t *dims) {
  hid_t d = H5Dopen2(loc, path, H5P_DEFAULT);
  ck_assert_msg(d >= 0, "missing dataset %s", path);
  hid_t t = H5Dget_type(d), sp = H5Dget_space(d), dcpl = H5Dget_create_plist(d);
  ck_assert_msg(H5Tget_class(t) == cls && H5Tget_size(t) == size, "%s: wrong type", path);
  if (cls == H5T_INTEGER) ck_assert_int_eq(H5Tget_sign(t), H5T_SGN_2);
  ck_assert_int_eq(H5Sget_simple_extent_ndims(sp), rank);
  hsize_t got[3] = {0, 0, 0};
  H5Sget_simple_extent_dims(sp, got, NULL);
  for (int i = 0; i < rank; i++)
    ck_assert_msg(got[i] == dims[i], "%s: dim %d is %llu, want %llu", path, i,
                  (unsigned long long)got[i], (unsigned long long)dims[i]);
  ck_untimed(loc, path);
  H5Pclose(dcpl);
  H5Sclose(sp);
  H5Tclose(t);
  H5Dclose(d);
}

/* Chunked, extendible along time, shuffled, deflated and checksummed
 * (Fletcher32 last, so it covers the stored bytes). */
static void ck_series_layout(hid_t loc, const char *path, hsize_t chunk0) {
  hid_t d = H5Dopen2(loc, path, H5P_DEFAULT);
  ck_assert(d >= 0);
  hid_t dcpl = H5Dget_create_plist(d), sp = H5Dget_space(d);
  ck_assert_int_eq(H5Pget_layout(dcpl), H5D_CHUNKED);
  hsize_t chunk[3], maxd[3];
  ck_assert_int_ge(H5Pget_chunk(dcpl, 3, chunk), 1);
  ck_assert_uint_eq(chunk[0], chunk0);
  H5Sget_simple_extent_dims(sp, NULL, maxd);
  ck_assert_msg(maxd[0] == H5S_UNLIMITED, "%s: first dimension not unlimited", path);
  if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
    ck_assert_int_eq(H5Pget_nfilters(dcpl), 3);
    unsigned flags, cd[4];
    size_t ncd = 4;
    ck_assert_int_eq(H5Pget_filter2(dcpl, 0, &flags, &ncd, cd, 0, NULL, NULL), H5Z_FILTER_SHUFFLE);
    ncd = 4;
    ck_assert_int_eq(H5Pget_filter2(dcpl, 1, &flags, &ncd, cd, 0, NULL, NULL), H5Z_FILTER_DEFLATE);
    ck_assert_uint_ge(cd[0], 1);
    ck_assert_uint_le(cd[0], 4);
    ncd = 4;
    ck_assert_int_eq(H5Pget_filter2(dcpl, 2, &flags, &ncd, cd, 0, NULL, NULL), H5Z_FILTER_FLETCHER32);
  }
  H5Sclose(sp);
  H5Pclose(dcpl);
  H5Dclose(d);
}

static void read_dset(hid_t loc, const char *path, hid_t mtype, void *buf) {
  hid_t d = H5Dopen2(loc, path, H5P_DEFAULT);
  ck_assert_msg(d >= 0, "missing dataset %s", path);
  ck_assert_int_ge(H5Dread(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf), 0);
  H5Dclose(d);
}

static void ck_group_untimed(hid_t loc, const char *path) {
  hid_t g = H5Gopen2(loc, path, H5P_DEFAULT);
  ck_assert_msg(g >= 0, "missing group %s", path);
  H5Gclose(g);
  ck_untimed(loc, path);
}

/* Two paths name the same object (hard links).  The object-info call changed
 * in HDF5 1.12 (addresses became tokens). */
static int same_object(hid_t loc, const char *a, const char *b) {
#if H5_VERSION_GE(1, 12, 0)
  H5O_info2_t ia, ib;
  ck_assert_int_ge(H5Oget_info_by_name3(loc, a, &ia, H5O_INFO_BASIC, H5P_DEFAULT), 0);
  ck_assert_int_ge(H5Oget_info_by_name3(loc, b, &ib, H5O_INFO_BASIC, H5P_DEFAULT), 0);
  int cmp = 1;
  H5Otoken_cmp(loc, &ia.token, &ib.token, &cmp);
  return cmp == 0;
#else
  H5O_info_t ia, ib;
  ck_assert_int_ge(H5Oget_info_by_name2(loc, a, &ia, H5O_INFO_BASIC, H5P_DEFAULT), 0);
  ck_assert_int_ge(H5Oget_info_by_name2(loc, b, &ib, H5O_INFO_BASIC, H5P_DEFAULT), 0);
  return ia.addr == ib.addr;
#endif
}

/* path is a soft link; its target goes to buf.  (H5Lget_info changed in 1.12.) */
static void ck_soft_link(hid_t loc, const char *path, char *buf, size_t len) {
#if H5_VERSION_GE(1, 12, 0)
  H5L_info2_t li;
  ck_assert_int_ge(H5Lget_info2(loc, path, &li, H5P_DEFAULT), 0);
#else
  H5L_info_t li;
  ck_assert_int_ge(H5Lget_info(loc, path, &li, H5P_DEFAULT), 0);
#endif
  ck_assert_msg(li.type == H5L_TYPE_SOFT, "%s is not a soft link", path);
  ck_assert_int_ge(H5Lget_val(loc, path, buf, len, H5P_DEFAULT), 0);
}

/* ---- the full check of one run tree under prefix ("" or "/runs/abc") ------ */

static void P(char *buf, size_t len, const char *prefix, const char *rel) {
  snprintf(buf, len, "%s/%s", prefix, rel);
}

static void ck_run_tree(hid_t f, const char *prefix, const fib_scene *s, size_t n_frames,
                        int with_summary) {
  char p[256], q[256], buf[4096];
  const size_t nobs = s->walls > 0 ? N_CONTRACT_OBS : N_CONTRACT_OBS - 1;
  const hsize_t F = n_frames;

  /* the run root: exactly the five groups of the contract */
  snprintf(p, sizeof p, "%s/", prefix);
  ck_links(f, p, 5);
  const char *groups[] = {"h5md", "h5md/author", "h5md/creator", "particles", "particles/fiber",
                          "particles/fiber/box", "particles/fiber/position", "observables",
                          "parameters", "parameters/provenance", "fibflow"};
  for (size_t i = 0; i < sizeof groups / sizeof groups[0]; i++) {
    P(p, sizeof p, prefix, groups[i]);
    ck_group_untimed(f, p);
  }

  /* /h5md: version = [1, 1] int32; author name; creator name and version */
  P(p, sizeof p, prefix, "h5md");
  ck_links(f, p, 2);
  ck_attr_count(f, p, 1);
  {
    hid_t a = H5Aopen_by_name(f, p, "version", H5P_DEFAULT, H5P_DEFAULT);
    ck_assert(a >= 0);
    hid_t t = H5Aget_type(a), sp = H5Aget_space(a);
    hsize_t n = 0;
    ck_assert_int_eq(H5Tget_class(t), H5T_INTEGER);
    ck_assert_uint_eq(H5Tget_size(t), 4);
    ck_assert_int_eq(H5Sget_simple_extent_ndims(sp), 1);
    H5Sget_simple_extent_dims(sp, &n, NULL);
    ck_assert_uint_eq(n, 2);
    int32_t v[2] = {0, 0};
    ck_assert_int_ge(H5Aread(a, H5T_NATIVE_INT32, v), 0);
    ck_assert_int_eq(v[0], 1);
    ck_assert_int_eq(v[1], 1);
    H5Sclose(sp);
    H5Tclose(t);
    H5Aclose(a);
  }
  P(p, sizeof p, prefix, "h5md/author");
  ck_attr_count(f, p, 1);
  ck_attr_str(f, p, "name", "unknown");
  P(p, sizeof p, prefix, "h5md/creator");
  ck_attr_count(f, p, 2);
  ck_attr_str(f, p, "name", "fibflow");
  ck_attr_str_any(f, p, "version", buf, sizeof buf);
  ck_assert_msg(strncmp(buf, fib_version(), strlen(fib_version())) == 0, "creator version %s",
                buf);
  ck_assert_ptr_nonnull(strstr(buf, fib_git_revision()));

  /* /particles/fiber: box, position, fiber_index */
  P(p, sizeof p, prefix, "particles");
  ck_links(f, p, 1);
  P(p, sizeof p, prefix, "particles/fiber");
  ck_links(f, p, 3);
  P(p, sizeof p, prefix, "particles/fiber/box");
  ck_links(f, p, 0);
  ck_attr_count(f, p, 2);
  ck_assert_int_eq(ck_attr_int(f, p, "dimension", 4), 3);
  {
    hid_t a = H5Aopen_by_name(f, p, "boundary", H5P_DEFAULT, H5P_DEFAULT);
    ck_assert(a >= 0);
    hid_t t = H5Aget_type(a), sp = H5Aget_space(a);
    hsize_t n = 0;
    ck_assert_int_eq(H5Tget_class(t), H5T_STRING);
    ck_assert_int_eq(H5Tis_variable_str(t), 0);
    ck_assert_uint_eq(H5Tget_size(t), 5);
    H5Sget_simple_extent_dims(sp, &n, NULL);
    ck_assert_uint_eq(n, 3);
    char b[3][5];
    ck_assert_int_ge(H5Aread(a, t, b), 0);
    for (int i = 0; i < 3; i++) ck_assert_str_eq(b[i], "none");
    H5Sclose(sp);
    H5Tclose(t);
    H5Aclose(a);
  }
  P(p, sizeof p, prefix, "particles/fiber/position");
  ck_links(f, p, 3);
  size_t B = 0;
  for (size_t i = 0; i < s->n_fibers; i++) B += (size_t)s->fiber[i].N;
  {
    const hsize_t d1[1] = {F}, d3[3] = {F, B, 3}, db[1] = {B};
    P(p, sizeof p, prefix, "particles/fiber/position/step");
    ck_dset(f, p, H5T_INTEGER, 8, 1, d1);
    ck_attr_count(f, p, 0);
    ck_series_layout(f, p, 512);
    P(p, sizeof p, prefix, "particles/fiber/position/time");
    ck_dset(f, p, H5T_FLOAT, 8, 1, d1);
    ck_attr_count(f, p, 1);
    ck_attr_str(f, p, FIB_H5_UNIT_ATTR, "d/v_m");
    ck_series_layout(f, p, 512);
    P(p, sizeof p, prefix, "particles/fiber/position/value");
    ck_dset(f, p, H5T_FLOAT, 8, 3, d3);
    ck_attr_count(f, p, 1);
    ck_attr_str(f, p, FIB_H5_UNIT_ATTR, "d");
    ck_series_layout(f, p, 64);
    P(p, sizeof p, prefix, "particles/fiber/fiber_index");
    ck_dset(f, p, H5T_INTEGER, 4, 1, db);
  }
  {
    int32_t *idx = malloc(B * sizeof *idx);
    int64_t *step = malloc(F * sizeof *step);
    double *t = malloc(F * sizeof *t), *r = malloc(F * B * 3 * sizeof *r);
    ck_assert(idx && step && t && r);
    P(p, sizeof p, prefix, "particles/fiber/fiber_index");
    read_dset(f, p, H5T_NATIVE_INT32, idx);
    for (size_t i = 0, b = 0; i < s->n_fibers; i++)
      for (long j = 0; j < s->fiber[i].N; j++) ck_assert_int_eq(idx[b++], (int)i + 1);
    P(p, sizeof p, prefix, "particles/fiber/position/step");
    read_dset(f, p, H5T_NATIVE_INT64, step);
    P(p, sizeof p, prefix, "particles/fiber/position/time");
    read_dset(f, p, H5T_NATIVE_DOUBLE, t);
    P(p, sizeof p, prefix, "particles/fiber/position/value");
    read_dset(f, p, H5T_NATIVE_DOUBLE, r);
    for (size_t fr = 0; fr < F; fr++) {
      ck_assert_int_eq(step[fr], (int64_t)(7 * fr));
      ck_assert(t[fr] == 0.5 * fr);
      for (size_t b = 0; b < B; b++)
        for (int k = 0; k < 3; k++) ck_assert(r[(fr * B + b) * 3 + k] == pos_val(fr, b, k));
    }
    free(idx);
    free(step);
    free(t);
    free(r);
  }

  /* /observables/<name>/{step,time,value}: step/time are position's */
  P(p, sizeof p, prefix, "observables");
  ck_links(f, p, nobs);
  {
    double *v = malloc(F * NF * sizeof *v);
    ck_assert_ptr_nonnull(v);
    for (size_t i = 0; i < nobs; i++) {
      const hsize_t d1[1] = {F}, d2[2] = {F, NF};
      char rel[128];
      snprintf(rel, sizeof rel, "observables/%s", contract_obs[i]);
      P(p, sizeof p, prefix, rel);
      ck_links(f, p, 3);
      ck_group_untimed(f, p);
      ck_attr_count(f, p, 0);
      snprintf(rel, sizeof rel, "observables/%s/step", contract_obs[i]);
      P(p, sizeof p, prefix, rel);
      P(q, sizeof q, prefix, "particles/fiber/position/step");
      ck_dset(f, p, H5T_INTEGER, 8, 1, d1);
      ck_assert_msg(same_object(f, p, q), "%s is not a hard link to %s", p, q);
      snprintf(rel, sizeof rel, "observables/%s/time", contract_obs[i]);
      P(p, sizeof p, prefix, rel);
      P(q, sizeof q, prefix, "particles/fiber/position/time");
      ck_assert_msg(same_object(f, p, q), "%s is not a hard link to %s", p, q);
      ck_attr_str(f, p, FIB_H5_UNIT_ATTR, "d/v_m");
      snprintf(rel, sizeof rel, "observables/%s/value", contract_obs[i]);
      P(p, sizeof p, prefix, rel);
      ck_dset(f, p, H5T_FLOAT, 8, 2, d2);
      ck_series_layout(f, p, 512);
      ck_attr_count(f, p, 1);
      ck_attr_str(f, p, FIB_H5_UNIT_ATTR, "d");
      read_dset(f, p, H5T_NATIVE_DOUBLE, v);
      /* the observable's index in fib_diag.h, found by name */
      int o = -1;
      for (int k = 0; k < FIB_OBS_COUNT; k++)
        if (strcmp(fib_obs_name(k), contract_obs[i]) == 0) o = k;
      ck_assert_msg(o >= 0, "fib_diag.h lacks observable %s", contract_obs[i]);
      for (size_t fr = 0; fr < F; fr++)
        for (size_t j = 0; j < NF; j++) ck_assert(v[fr * NF + j] == obs_val(fr, o, j));
    }
    free(v);
    if (s->walls <= 0) {
      P(p, sizeof p, prefix, "observables/min_wall");
      ck_assert_int_eq(H5Lexists(f, p, H5P_DEFAULT), 0);
    }
  }

  /* /parameters: one attribute per resolved key, plus scene_text and scene_input */
  P(p, sizeof p, prefix, "parameters");
  ck_links(f, p, 1);
  {
    size_t n = fib_scene_value_count(s);
    int seen_N = 0, seen_rung = 0;
    ck_assert_uint_gt(n, 0);
    ck_attr_count(f, p, (int)n + 2);
    for (size_t i = 0; i < n; i++) {
      fib_scene_value v;
      ck_assert_int_eq(fib_scene_value_at(s, i, &v), FIB_SUCCESS);
      switch (v.kind) {
      case FIB_VALUE_INT:
        ck_assert_int_eq(ck_attr_int(f, p, v.key, 8), v.i);
        break;
      case FIB_VALUE_REAL: {
        double x = ck_attr_f64(f, p, v.key);
        ck_assert_msg(x == v.x || (isnan(x) && isnan(v.x)), "%s = %g, want %g", v.key, x, v.x);
        break;
      }
      case FIB_VALUE_WORD:
        if (strcmp(v.key, "model.rung") == 0) {
          ck_attr_str(f, p, v.key, s->rung_resolved);
          seen_rung = 1;
        } else {
          ck_attr_str(f, p, v.key, v.s);
        }
        break;
      }
      if (strcmp(v.key, "fiber.N") == 0) {
        ck_assert_int_eq(ck_attr_int(f, p, "fiber.N", 8), 3);
        seen_N = 1;
      }
    }
    ck_assert_msg(seen_N && seen_rung, "fiber.N or model.rung missing from the scene values");
    ck_attr_str(f, p, "scene_text", prov.scene_text);
    ck_attr_str(f, p, "scene_input", prov.scene_input);
  }
  P(p, sizeof p, prefix, "parameters/provenance");
  ck_links(f, p, 0);
  ck_attr_count(f, p, 10);
  ck_attr_str(f, p, "version", fib_version());
  ck_attr_str(f, p, "pair_kernels_isa", fib_isa_name());
  ck_attr_str(f, p, "git_revision", fib_git_revision());
  ck_attr_str(f, p, "command_line", prov.command_line);
  {
    const char *any[] = {"compiler", "gsl_version", "hdf5_version", "blas_version", "host"};
    for (size_t i = 0; i < sizeof any / sizeof any[0]; i++) {
      ck_attr_str_any(f, p, any[i], buf, sizeof buf);
      ck_assert_msg(buf[0] != '\0', "provenance %s is empty", any[i]);
    }
    unsigned maj, min, rel;
    char want[64];
    H5get_libversion(&maj, &min, &rel);
    snprintf(want, sizeof want, "%u.%u.%u", maj, min, rel);
    ck_attr_str(f, p, "hdf5_version", want);
    ck_attr_str_any(f, p, "date_utc", buf, sizeof buf);
    /* ISO 8601: YYYY-MM-DDTHH:MM:SSZ */
    ck_assert_uint_eq(strlen(buf), 20);
    ck_assert_msg(buf[4] == '-' && buf[7] == '-' && buf[10] == 'T' && buf[13] == ':' &&
                      buf[16] == ':' && buf[19] == 'Z',
                  "date_utc '%s' is not ISO 8601 UTC", buf);
  }

  /* /fibflow: summary attributes, per-fiber results, soft links */
  P(p, sizeof p, prefix, "fibflow");
  if (!with_summary) {
    ck_links(f, p, 0);
    ck_attr_count(f, p, 1);
    ck_attr_str(f, p, "status", "running");
    return;
  }
  ck_links(f, p, 4);
  ck_attr_count(f, p, 8);
  ck_attr_str(f, p, "status", "max-flips");
  ck_attr_str(f, p, "status_detail", "fiber 1 reached run.max_flips = 3 at t = 31");
  ck_assert(ck_attr_f64(f, p, "t_final") == 31.0);
  ck_assert_int_eq(ck_attr_int(f, p, "n_steps", 8), 1234);
  ck_assert_int_eq(ck_attr_int(f, p, "n_rhs", 8), 5678);
  ck_assert_int_eq(ck_attr_int(f, p, "n_jac", 8), 9);
  ck_assert(ck_attr_f64(f, p, "cpu_s") > 0);
  ck_assert(ck_attr_f64(f, p, "wall_s") > 0);
  /* /fibflow/continuation: the state for fib_run_resume */
  P(p, sizeof p, prefix, "fibflow/continuation");
  ck_links(f, p, 4);
  ck_group_untimed(f, p);
  ck_attr_count(f, p, 9);
  ck_assert(ck_attr_f64(f, p, "t") == 31.0);
  ck_assert(ck_attr_f64(f, p, "h") == 0.75);
  ck_assert(ck_attr_f64(f, p, "frame_velocity") == 0.3125);
  ck_assert(ck_attr_f64(f, p, "frame_origin_t") == 0.0);
  ck_assert_int_eq(ck_attr_int(f, p, "n_steps", 8), 1234);
  ck_assert_int_eq(ck_attr_int(f, p, "n_rhs", 8), 5678);
  ck_assert_int_eq(ck_attr_int(f, p, "n_jac", 8), 9);
  ck_assert(ck_attr_f64(f, p, "cpu_s") == 1.0);
  ck_assert(ck_attr_f64(f, p, "wall_s") == 1.25);
  {
    const hsize_t dd[1] = {DIM0}, dn[1] = {NF}, dl[1] = {6 * NF};
    double v[6 * NF > DIM0 ? 6 * NF : DIM0];
    int32_t side[NF];
    P(p, sizeof p, prefix, "fibflow/continuation/state");
    ck_dset(f, p, H5T_FLOAT, 8, 1, dd);
    ck_attr_str(f, p, FIB_H5_UNIT_ATTR, "d");
    read_dset(f, p, H5T_NATIVE_DOUBLE, v);
    for (int i = 0; i < DIM0; i++) ck_assert(v[i] == state_y[i]);
    P(p, sizeof p, prefix, "fibflow/continuation/x_M0");
    ck_dset(f, p, H5T_FLOAT, 8, 1, dn);
    ck_attr_str(f, p, FIB_H5_UNIT_ATTR, "d");
    read_dset(f, p, H5T_NATIVE_DOUBLE, v);
    ck_assert(v[0] == 1.5 && v[1] == -2.0);
    P(p, sizeof p, prefix, "fibflow/continuation/event_side");
    ck_dset(f, p, H5T_INTEGER, 4, 1, dn);
    ck_attr_str(f, p, FIB_H5_UNIT_ATTR, "1");
    read_dset(f, p, H5T_NATIVE_INT32, side);
    ck_assert(side[0] == 1 && side[1] == -1);
    P(p, sizeof p, prefix, "fibflow/continuation/lag_fit");
    ck_dset(f, p, H5T_FLOAT, 8, 1, dl);
    read_dset(f, p, H5T_NATIVE_DOUBLE, v);
    for (int i = 0; i < 6 * NF; i++) ck_assert(v[i] == state_lag[i]);
  }
  P(p, sizeof p, prefix, "fibflow/fibers");
  ck_links(f, p, NF);
  ck_group_untimed(f, p);
  {
    /* fiber 1: 3 flips */
    const hsize_t d3[1] = {3}, d2[1] = {2}, d0[1] = {0};
    double v[3];
    P(p, sizeof p, prefix, "fibflow/fibers/1");
    ck_links(f, p, 4);
    ck_group_untimed(f, p);
    ck_attr_count(f, p, 4);
    ck_assert(ck_attr_f64(f, p, "dz_per_tau") == 0.25);
    ck_attr_str(f, p, "dz_per_tau_note", fib_diag_dz_per_tau_note(3)); /* from the flip count */
    ck_assert(ck_attr_f64(f, p, "migration_rate") == 0.0125);
    ck_assert(isnan(ck_attr_f64(f, p, "lag_rate")));
    P(p, sizeof p, prefix, "fibflow/fibers/1/flips");
    ck_dset(f, p, H5T_FLOAT, 8, 1, d3);
    ck_attr_str(f, p, FIB_H5_UNIT_ATTR, "d/v_m");
    read_dset(f, p, H5T_NATIVE_DOUBLE, v);
    for (int i = 0; i < 3; i++) ck_assert(v[i] == flips1[i]);
    P(p, sizeof p, prefix, "fibflow/fibers/1/z_mid_flip");
    ck_dset(f, p, H5T_FLOAT, 8, 1, d3);
    read_dset(f, p, H5T_NATIVE_DOUBLE, v);
    for (int i = 0; i < 3; i++) ck_assert(v[i] == zflip1[i]);
    P(p, sizeof p, prefix, "fibflow/fibers/1/tau");
    ck_dset(f, p, H5T_FLOAT, 8, 1, d2);
    read_dset(f, p, H5T_NATIVE_DOUBLE, v);
    for (int i = 0; i < 2; i++) ck_assert(v[i] == tau1[i]);
    P(p, sizeof p, prefix, "fibflow/fibers/1/dz_mid");
    ck_dset(f, p, H5T_FLOAT, 8, 1, d2);
    read_dset(f, p, H5T_NATIVE_DOUBLE, v);
    for (int i = 0; i < 2; i++) ck_assert(v[i] == dz1[i]);
    /* fiber 2: no flips, empty datasets of shape (0,) */
    P(p, sizeof p, prefix, "fibflow/fibers/2");
    ck_links(f, p, 4);
    ck_assert(isnan(ck_attr_f64(f, p, "dz_per_tau")));
    ck_attr_str(f, p, "dz_per_tau_note", fib_diag_dz_per_tau_note(0));
    ck_assert(ck_attr_f64(f, p, "lag_rate") == -0.5);
    const char *names[] = {"flips", "tau", "z_mid_flip", "dz_mid"};
    for (int i = 0; i < 4; i++) {
      char rel[64];
      snprintf(rel, sizeof rel, "fibflow/fibers/2/%s", names[i]);
      P(p, sizeof p, prefix, rel);
      ck_dset(f, p, H5T_FLOAT, 8, 1, d0);
    }
    /* the soft links resolve to fiber 1's datasets through the full path */
    P(p, sizeof p, prefix, "fibflow/flips");
    ck_soft_link(f, p, buf, sizeof buf);
    ck_assert_str_eq(buf, "fibers/1/flips");
    ck_dset(f, p, H5T_FLOAT, 8, 1, d3);
    P(q, sizeof q, prefix, "fibflow/fibers/1/flips");
    ck_assert(same_object(f, p, q));
    read_dset(f, p, H5T_NATIVE_DOUBLE, v);
    ck_assert(v[2] == flips1[2]);
    P(p, sizeof p, prefix, "fibflow/tau");
    ck_soft_link(f, p, buf, sizeof buf);
    ck_assert_str_eq(buf, "fibers/1/tau");
    ck_dset(f, p, H5T_FLOAT, 8, 1, d2);
    P(q, sizeof q, prefix, "fibflow/fibers/1/tau");
    ck_assert(same_object(f, p, q));
  }
}

/* ---- tests ------------------------------------------------------------------- */

START_TEST(test_roundtrip) {
  char path[512], part[600];
  tpath(path, sizeof path, "run.h5");
  snprintf(part, sizeof part, "%s.part", path);
  write_run(path, 2, 1.5);
  ck_assert_msg(file_exists(path), "%s missing after close", path);
  ck_assert_msg(!file_exists(part), "%s left behind", part);
  fib_scene *s = make_scene(2);
  hid_t f = open_ro(path);
  ck_run_tree(f, "", s, N_FRAMES, 1);
  ck_assert_int_eq(H5Fclose(f), 0);
  free_scene(s);
}
END_TEST

/* The .part name exists while writing, the final name only after close. */
START_TEST(test_part_then_rename) {
  char path[512], part[600], msg[512];
  int st;
  tpath(path, sizeof path, "run.h5");
  snprintf(part, sizeof part, "%s.part", path);
  /* a stale .part (e.g. of a killed run) is refused, and kept; replaced
   * only with FIB_OUTPUT_FORCE */
  FILE *fp = fopen(part, "w");
  ck_assert_ptr_nonnull(fp);
  fputs("not an HDF5 file\n", fp);
  fclose(fp);
  fib_scene *s = make_scene(2);
  fib_h5 *w = fib_h5_create(path, 0, s, &prov, &st, msg, sizeof msg);
  ck_assert_ptr_null(w);
  ck_assert_int_eq(st, FIB_EIO);
  ck_assert_msg(strstr(msg, "run.h5.part") && strstr(msg, "h5py") && strstr(msg, "--force"),
                "%s", msg);
  ck_assert(file_exists(part));
  w = fib_h5_create(path, FIB_OUTPUT_FORCE, s, &prov, &st, msg, sizeof msg);
  ck_assert_msg(w != NULL, "%s", msg);
  ck_assert(file_exists(part));
  ck_assert(!file_exists(path));
  write_frames(w, 3);
  ck_assert(!file_exists(path));
  ck_assert_int_eq(fib_h5_close(w, msg, sizeof msg), FIB_SUCCESS);
  ck_assert(file_exists(path));
  ck_assert(!file_exists(part));
  /* closed without fib_h5_finish (the caller gave up): status stays "running" */
  hid_t f = open_ro(path);
  ck_run_tree(f, "", s, 3, 0);
  H5Fclose(f);
  ck_assert_int_eq(fib_h5_close(NULL, msg, sizeof msg), FIB_SUCCESS);
  free_scene(s);
}
END_TEST

/* A sweep group: the same tree under /runs/abc, soft links resolve there. */
START_TEST(test_create_in_group) {
  char path[512], msg[512];
  int st;
  tpath(path, sizeof path, "sweep.h5");
  hid_t file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ck_assert(file >= 0);
  hid_t runs = H5Gcreate2(file, "runs", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  hid_t abc = H5Gcreate2(runs, "abc", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ck_assert(runs >= 0 && abc >= 0);
  fib_scene *s = make_scene(0); /* no walls: no min_wall */
  fib_h5 *w = fib_h5_create_in(abc, s, &prov, &st, msg, sizeof msg);
  ck_assert_msg(w != NULL, "%s", msg);
  ck_assert_int_eq(st, FIB_SUCCESS);
  H5Gclose(abc); /* the writer holds its own handle */
  write_frames(w, 5);
  fib_fiber_result res[2];
  fib_run_summary sum = make_summary(res, 2.0);
  ck_assert_msg(fib_h5_finish(w, &sum, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  ck_assert_int_eq(fib_h5_finish(w, &sum, msg, sizeof msg), FIB_EINVAL); /* twice */
  ck_assert_int_eq(fib_h5_close(w, msg, sizeof msg), FIB_SUCCESS);
  /* the writer released every handle it had: only ours remain (file, runs) */
  ck_assert_int_eq(H5Fget_obj_count(file, H5F_OBJ_ALL), 2);
  H5Gclose(runs);
  ck_assert_int_eq(H5Fclose(file), 0);

  hid_t f = open_ro(path);
  ck_links(f, "/", 1);            /* nothing written at the file root */
  ck_links(f, "/runs", 1);
  ck_run_tree(f, "/runs/abc", s, 5, 1);
  ck_assert_int_eq(H5Lexists(f, "/h5md", H5P_DEFAULT), 0);
  /* the h5py-style absolute path through the soft link */
  double v[3];
  read_dset(f, "/runs/abc/fibflow/flips", H5T_NATIVE_DOUBLE, v);
  ck_assert(v[0] == flips1[0] && v[2] == flips1[2]);
  H5Fclose(f);
  free_scene(s);
}
END_TEST

static int handler_calls, handler_status;
static void count_handler(int status, const char *msg, void *ctx) {
  (void)msg; (void)ctx;
  handler_calls++;
  handler_status = status;
}

/* Run fn with stderr redirected to a file; returns the bytes it printed. */
static long stderr_bytes_during(void (*fn)(void)) {
  char p[512];
  tpath(p, sizeof p, "bad.h5");
  fflush(stderr);
  int saved = dup(2), fd = open(p, O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ck_assert(saved >= 0 && fd >= 0);
  dup2(fd, 2);
  close(fd);
  fn();
  fflush(stderr);
  dup2(saved, 2);
  close(saved);
  struct stat sb;
  ck_assert_int_eq(stat(p, &sb), 0);
  remove(p);
  return (long)sb.st_size;
}

static void bad_create_in(void) {
  char msg[512];
  int st = 0;
  fib_scene *s = make_scene(2);
  hid_t sp = H5Screate(H5S_SCALAR); /* not a group: HDF5 itself fails */
  fib_h5 *w = fib_h5_create_in(sp, s, &prov, &st, msg, sizeof msg);
  ck_assert_ptr_null(w);
  ck_assert_int_eq(st, FIB_EIO);
  H5Sclose(sp);
  free_scene(s);
}

START_TEST(test_unwritable_path) {
  char msg[512], dirpart[600];
  int st = 0;
  fib_scene *s = make_scene(2);
  handler_calls = 0;
  fib_error_handler *old = fib_set_error_handler(count_handler, NULL);
  fib_h5 *w = fib_h5_create("/nonexistent/dir/x.h5", 0, s, &prov, &st, msg, sizeof msg);
  ck_assert_ptr_null(w);
  ck_assert_int_eq(st, FIB_EIO);
  ck_assert_int_eq(handler_calls, 1);
  ck_assert_int_eq(handler_status, FIB_EIO);
  ck_assert_msg(strstr(msg, "/nonexistent/dir/x.h5") != NULL, "message lacks the path: %s", msg);
  ck_assert_msg(strstr(msg, strerror(ENOENT)) != NULL, "message lacks the reason: %s", msg);
  ck_assert(!file_exists("/nonexistent/dir/x.h5.part"));
  ck_assert(!file_exists("/nonexistent/dir/x.h5"));

  /* a directory as output path: refused, and no "<dir>.part" is created */
  w = fib_h5_create(tmpdir, 0, s, &prov, &st, msg, sizeof msg);
  ck_assert_ptr_null(w);
  ck_assert_int_eq(st, FIB_EIO);
  ck_assert_ptr_nonnull(strstr(msg, tmpdir));
  snprintf(dirpart, sizeof dirpart, "%s.part", tmpdir);
  ck_assert(!file_exists(dirpart));

  /* bad arguments */
  ck_assert_ptr_null(fib_h5_create("", 0, s, &prov, &st, msg, sizeof msg));
  ck_assert_int_eq(st, FIB_EINVAL);
  ck_assert_ptr_null(fib_h5_create("x.h5", 0, NULL, &prov, &st, msg, sizeof msg));
  ck_assert_int_eq(st, FIB_EINVAL);
  fib_set_error_handler(old, NULL);
  free_scene(s);

  /* an HDF5-level failure is reported through the status, never printed */
  ck_assert_int_eq(stderr_bytes_during(bad_create_in), 0);
}
END_TEST

/* A scene text too long for an attribute becomes a string dataset. */
START_TEST(test_long_scene_text) {
  char path[512], msg[512];
  int st;
  const size_t n = 100000;
  char *text = malloc(n + 1);
  ck_assert_ptr_nonnull(text);
  for (size_t i = 0; i < n; i++) text[i] = (i % 64 == 63) ? '\n' : (char)('a' + i % 26);
  text[n] = '\0';
  fib_provenance big = {.command_line = "fibflow big.ini", .scene_text = text};
  tpath(path, sizeof path, "run.h5");
  fib_scene *s = make_scene(2);
  fib_h5 *w = fib_h5_create(path, 0, s, &big, &st, msg, sizeof msg);
  ck_assert_msg(w != NULL, "%s", msg);
  ck_assert_int_eq(fib_h5_close(w, msg, sizeof msg), FIB_SUCCESS);
  hid_t f = open_ro(path);
  ck_assert_int_eq(H5Aexists_by_name(f, "/parameters", "scene_text", H5P_DEFAULT), 0);
  hid_t d = H5Dopen2(f, "/parameters/scene_text", H5P_DEFAULT);
  ck_assert(d >= 0);
  hid_t t = H5Dget_type(d);
  ck_assert_int_eq(H5Tget_class(t), H5T_STRING);
  ck_assert_int_eq(H5Tis_variable_str(t), 0);
  ck_assert_uint_eq(H5Tget_size(t), n + 1);
  char *back = malloc(n + 1);
  ck_assert_ptr_nonnull(back);
  ck_assert_int_ge(H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, back), 0);
  ck_assert(memcmp(back, text, n + 1) == 0);
  H5Tclose(t);
  H5Dclose(d);
  H5Fclose(f);
  free(back);
  free(text);
  free_scene(s);
}
END_TEST

/* A frame that does not fit the file is refused; close reports it, keeps the
 * .part and does not rename it (a failed write never replaces the output). */
START_TEST(test_bad_frame) {
  char path[512], msg[512];
  int st;
  tpath(path, sizeof path, "run.h5");
  fib_scene *s = make_scene(2);
  fib_h5 *w = fib_h5_create(path, 0, s, &prov, &st, msg, sizeof msg);
  ck_assert_ptr_nonnull(w);
  write_frames(w, 2);
  double r[3 * NB] = {0}, obs[FIB_OBS_COUNT * NF] = {0};
  fib_frame fr = {.step = 1, .t = 1, .n_beads = NB - 1, .n_fibers = NF, .r = r, .obs = obs};
  ck_assert_int_eq(fib_h5_frame(w, &fr), FIB_EINVAL);
  fr.n_beads = NB;
  ck_assert_int_eq(fib_h5_frame(w, &fr), FIB_EIO); /* broken from then on */
  ck_assert_int_eq(fib_h5_frame(NULL, &fr), FIB_EINVAL);
  msg[0] = '\0';
  ck_assert_int_eq(fib_h5_close(w, msg, sizeof msg), FIB_EIO);
  ck_assert_msg(strstr(msg, "beads") != NULL, "close message: %s", msg);
  ck_assert(!file_exists(path));
  char part[600];
  snprintf(part, sizeof part, "%s.part", path);
  ck_assert(file_exists(part));
  hid_t f = open_ro(part);
  const hsize_t d3[3] = {2, NB, 3};
  ck_dset(f, "/particles/fiber/position/value", H5T_FLOAT, 8, 3, d3);
  H5Fclose(f);
  free_scene(s);
}
END_TEST

static int read_file_bytes(const char *path, unsigned char **buf, long *n) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return -1;
  fseek(fp, 0, SEEK_END);
  *n = ftell(fp);
  fseek(fp, 0, SEEK_SET);
  *buf = malloc((size_t)*n + 1);
  size_t got = *buf ? fread(*buf, 1, (size_t)*n, fp) : 0;
  fclose(fp);
  return got == (size_t)*n ? 0 : -1;
}

static long count_diff_bytes(const char *a, const char *b, long *na, long *nb) {
  unsigned char *x = NULL, *y = NULL;
  ck_assert_int_eq(read_file_bytes(a, &x, na), 0);
  ck_assert_int_eq(read_file_bytes(b, &y, nb), 0);
  long d = 0, n = *na < *nb ? *na : *nb;
  for (long i = 0; i < n; i++) d += x[i] != y[i];
  free(x);
  free(y);
  return d;
}

/* Identical runs give identical files; different timings change only the
 * bytes of cpu_s and wall_s (object time stamps are off).  The date is fixed
 * through SOURCE_DATE_EPOCH; host and versions are the same in one process. */
START_TEST(test_reproducible) {
  char a[512], b[512], c[512];
  const char *old = getenv("SOURCE_DATE_EPOCH");
  char *saved = old ? strdup(old) : NULL;
  setenv("SOURCE_DATE_EPOCH", "1700000000", 1);
  tpath(a, sizeof a, "a.h5");
  tpath(b, sizeof b, "b.h5");
  tpath(c, sizeof c, "c.h5");
  write_run(a, 2, 1.5);
  write_run(b, 2, 1.5);
  write_run(c, 2, 3.75);
  if (saved) {
    setenv("SOURCE_DATE_EPOCH", saved, 1);
    free(saved);
  } else {
    unsetenv("SOURCE_DATE_EPOCH");
  }
  long na, nb, nc;
  ck_assert_int_eq(count_diff_bytes(a, b, &na, &nb), 0);
  ck_assert_int_eq(na, nb);
  long d = count_diff_bytes(a, c, &na, &nc);
  ck_assert_int_eq(na, nc);
  ck_assert_msg(d > 0 && d <= 16, "%ld bytes differ; only cpu_s and wall_s should", d);

  hid_t fa = open_ro(a), fc = open_ro(c);
  ck_attr_str(fa, "/parameters/provenance", "date_utc", "2023-11-14T22:13:20Z");
  ck_assert(ck_attr_f64(fc, "/fibflow", "cpu_s") == 3.75);
  ck_assert(ck_attr_f64(fc, "/fibflow", "wall_s") == 4.0);
  H5Fclose(fa);
  H5Fclose(fc);
}
END_TEST

/* A run killed without fib_h5_close keeps every frame up to the last periodic
 * flush in its .part file, readable without h5clear. */
START_TEST(test_killed_run_keeps_frames) {
  char path[512], part[600];
  tpath(path, sizeof path, "killed.h5");
  snprintf(part, sizeof part, "%s.part", path);
  pid_t pid = fork();
  ck_assert_int_ge(pid, 0);
  if (pid == 0) {
    char msg[256];
    int st;
    fib_scene *s = make_scene(2);
    fib_h5 *w = fib_h5_create(path, 0, s, &prov, &st, msg, sizeof msg);
    if (!w) _exit(2);
    double r[3 * NB] = {0}, obs[FIB_OBS_COUNT * NF] = {0};
    for (long f = 0; f < FIB_H5_FLUSH_FRAMES + 50; f++) {
      fib_frame fr = {.step = f, .t = (double)f, .n_beads = NB, .n_fibers = NF, .r = r,
                      .obs = obs};
      if (fib_h5_frame(w, &fr) != FIB_SUCCESS) _exit(3);
    }
    raise(SIGKILL); /* no close, no atexit: as a killed job */
    _exit(4);
  }
  int wst = 0;
  ck_assert_int_eq(waitpid(pid, &wst, 0), pid);
  ck_assert_msg(WIFSIGNALED(wst) && WTERMSIG(wst) == SIGKILL, "child status %d", wst);
  ck_assert(!file_exists(path));
  ck_assert(file_exists(part));
  hid_t f = open_ro(part);
  /* At least the flushed frames; HDF5 may have evicted later metadata too. */
  hid_t d = H5Dopen2(f, "/particles/fiber/position/value", H5P_DEFAULT), sp = H5Dget_space(d);
  hsize_t dims[3] = {0, 0, 0};
  ck_assert(d >= 0 && sp >= 0);
  H5Sget_simple_extent_dims(sp, dims, NULL);
  ck_assert_uint_ge(dims[0], FIB_H5_FLUSH_FRAMES);
  ck_assert_uint_le(dims[0], FIB_H5_FLUSH_FRAMES + 50);
  ck_assert_uint_eq(dims[1], NB);
  H5Sclose(sp);
  H5Dclose(d);
  ck_attr_str(f, "/fibflow", "status", "running");
  double *t = malloc(dims[0] * sizeof *t);
  ck_assert_ptr_nonnull(t);
  read_dset(f, "/particles/fiber/position/time", H5T_NATIVE_DOUBLE, t);
  for (hsize_t i = 0; i < FIB_H5_FLUSH_FRAMES; i++) ck_assert(t[i] == (double)i);
  free(t);
  H5Fclose(f);
}
END_TEST

/* Bytes of a file, for "unchanged" checks. */
static char *slurp(const char *p, size_t *n) {
  FILE *f = fopen(p, "rb");
  ck_assert_ptr_nonnull(f);
  fseek(f, 0, SEEK_END);
  long len = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *b = malloc((size_t)len + 1);
  ck_assert_ptr_nonnull(b);
  ck_assert_uint_eq(fread(b, 1, (size_t)len, f), (size_t)len);
  fclose(f);
  *n = (size_t)len;
  return b;
}

/* In a child with RLIMIT_FSIZE = limit bytes and SIGXFSZ ignored (writes past
 * it fail with EFBIG): write frames over an existing good run.h5 until a
 * write fails, then finish and close as fibflow does, and exit() normally,
 * which runs HDF5's exit handler.  Returns the child's wait status; the
 * child exits 0 only if the failure was reported with the file name and the
 * errno text, 5 if fib_h5_create itself failed that way. */
static int full_disk_child(const char *path, long limit) {
  pid_t pid = fork();
  ck_assert_int_ge(pid, 0);
  if (pid == 0) {
    char msg[1024] = "";
    int st;
    signal(SIGXFSZ, SIG_IGN);
    struct rlimit rl = {(rlim_t)limit, (rlim_t)limit};
    if (setrlimit(RLIMIT_FSIZE, &rl) != 0) _exit(6);
    fib_scene *s = make_scene(2);
    fib_h5 *w = fib_h5_create(path, 0, s, &prov, &st, msg, sizeof msg);
    if (!w) exit(st == FIB_EIO && strstr(msg, "run.h5.part") && strstr(msg, "File too large") ? 5 : 2);
    double r[3 * NB], obs[FIB_OBS_COUNT * NF] = {0};
    int fst = 0;
    for (long f = 0; f < 100000 && !fst; f++) {
      for (size_t b = 0; b < 3 * NB; b++) r[b] = pos_val((size_t)f, b / 3, (int)(b % 3)) * 1.000001;
      fib_frame fr = {.step = f, .t = (double)f, .n_beads = NB, .n_fibers = NF, .r = r, .obs = obs};
      fst = fib_h5_frame(w, &fr);
    }
    fib_fiber_result res[2];
    fib_run_summary sum = make_summary(res, 1.0);
    fib_h5_finish(w, &sum, NULL, 0);
    int cst = fib_h5_close(w, msg, sizeof msg);
    free_scene(s);
    int ok = fst == FIB_EIO && cst == FIB_EIO && strstr(msg, "run.h5.part") &&
             strstr(msg, "File too large") && !strchr(msg, '\n');
    if (!ok) fprintf(stderr, "full_disk_child: frame %d close %d: %s\n", fst, cst, msg);
    exit(ok ? 0 : 3); /* exit(), not _exit(): HDF5's exit handler runs */
  }
  int wst = 0;
  ck_assert_int_eq(waitpid(pid, &wst, 0), pid);
  return wst;
}

/* Issue 12, case 3: on a full disk the writer fails with one line naming the
 * file and the errno text, the process does not crash in HDF5's exit handler
 * (H5F__close_cb from H5F_term_package: rc 139 before the guard driver), the
 * previous run.h5 is untouched and run.h5.part is readable up to its last
 * flushed frame. */
START_TEST(test_full_disk_no_crash) {
  char path[512], part[600];
  tpath(path, sizeof path, "run.h5");
  snprintf(part, sizeof part, "%s.part", path);
  write_run(path, 2, 1.0);
  size_t n0, n1;
  char *before = slurp(path, &n0);
  int wst = full_disk_child(path, 200 * 1024);
  ck_assert_msg(WIFEXITED(wst), "the child died of signal %d", WIFSIGNALED(wst) ? WTERMSIG(wst) : 0);
  ck_assert_int_eq(WEXITSTATUS(wst), 0);
  char *after = slurp(path, &n1);
  ck_assert(n0 == n1 && memcmp(before, after, n0) == 0);
  free(before);
  free(after);
  hid_t f = open_ro(part);
  hid_t d = H5Dopen2(f, "/particles/fiber/position/value", H5P_DEFAULT), sp = H5Dget_space(d);
  hsize_t dims[3] = {0, 0, 0};
  ck_assert(d >= 0 && sp >= 0);
  H5Sget_simple_extent_dims(sp, dims, NULL);
  /* exactly what the periodic flushes wrote, at least one of them */
  ck_assert_uint_ge(dims[0], FIB_H5_FLUSH_FRAMES);
  ck_assert_uint_eq(dims[0] % FIB_H5_FLUSH_FRAMES, 0);
  double *v = malloc(dims[0] * 3 * NB * sizeof *v), *t = malloc(dims[0] * sizeof *t);
  ck_assert(v && t);
  ck_assert(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0);
  read_dset(f, "/particles/fiber/position/time", H5T_NATIVE_DOUBLE, t);
  for (hsize_t i = 0; i < dims[0]; i++) {
    ck_assert(t[i] == (double)i);
    ck_assert(v[i * 3 * NB + 4] == pos_val(i, 1, 1) * 1.000001);
  }
  free(v);
  free(t);
  H5Sclose(sp);
  H5Dclose(d);
  ck_attr_str(f, "/fibflow", "status", "running");
  H5Fclose(f);
  remove(part);
  /* A disk full before the first flush: creation fails the same way, and
   * leaves nothing behind. */
  wst = full_disk_child(path, 2048);
  ck_assert_msg(WIFEXITED(wst) && WEXITSTATUS(wst) == 5, "child status %d", wst);
  ck_assert(!file_exists(part));
}
END_TEST

/* Issue 12, case 6: fib_h5_verify reads every dataset, so a damaged chunk
 * (one flipped byte in the positions' data) is found by its checksum. */
START_TEST(test_verify_finds_damage) {
  char path[512], msg[512];
  tpath(path, sizeof path, "run.h5");
  write_run(path, 2, 1.0);
  hid_t f = open_ro(path);
  ck_assert_msg(fib_h5_verify(f, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  /* The file offset of the first chunk of position/value. */
  hid_t d = H5Dopen2(f, "/particles/fiber/position/value", H5P_DEFAULT);
  ck_assert(d >= 0);
  haddr_t off = HADDR_UNDEF;
  hsize_t nchunks = 0;
  hid_t sp = H5Dget_space(d);
  ck_assert_int_ge(H5Dget_num_chunks(d, sp, &nchunks), 0);
  ck_assert_uint_ge(nchunks, 1);
  hsize_t coff[3];
  unsigned mask;
  hsize_t size = 0;
  ck_assert_int_ge(H5Dget_chunk_info(d, sp, 0, coff, &mask, &off, &size), 0);
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  int fd = open(path, O_RDWR);
  ck_assert_int_ge(fd, 0);
  unsigned char b;
  ck_assert_int_eq(pread(fd, &b, 1, (off_t)(off + size / 2)), 1);
  b ^= 0x5a;
  ck_assert_int_eq(pwrite(fd, &b, 1, (off_t)(off + size / 2)), 1);
  close(fd);
  f = open_ro(path);
  msg[0] = '\0';
  ck_assert_int_eq(fib_h5_verify(f, msg, sizeof msg), FIB_EIO);
  ck_assert_msg(strstr(msg, "particles/fiber/position/value") != NULL, "%s", msg);
  H5Fclose(f);
}
END_TEST

static Suite *h5_suite(void) {
  Suite *s = suite_create("h5");
  TCase *tc = tcase_create("layout");
  tcase_add_checked_fixture(tc, make_tmpdir, remove_tmpdir);
  tcase_set_timeout(tc, 60);
  tcase_add_test(tc, test_roundtrip);
  tcase_add_test(tc, test_part_then_rename);
  tcase_add_test(tc, test_create_in_group);
  tcase_add_test(tc, test_unwritable_path);
  tcase_add_test(tc, test_long_scene_text);
  tcase_add_test(tc, test_bad_frame);
  tcase_add_test(tc, test_reproducible);
  tcase_add_test(tc, test_verify_finds_damage);
  suite_add_tcase(s, tc);
  /* Forks and kills a child: tagged so valgrind runs (CK_FORK=no) skip it. */
  TCase *tk = tcase_create("killed");
  tcase_set_tags(tk, "fork");
  tcase_add_checked_fixture(tk, make_tmpdir, remove_tmpdir);
  tcase_set_timeout(tk, 60);
  tcase_add_test(tk, test_killed_run_keeps_frames);
  tcase_add_test(tk, test_full_disk_no_crash);
  suite_add_tcase(s, tk);
  return s;
}

FIB_CHECK_MAIN(h5_suite)
