/* check_continue.c -- continuing a run (fib_run_resume, fib_h5_read_state,
 * fib_h5_read_frames; README "Continuing and replaying runs").
 *
 * The oracle is the uninterrupted run of the same scene: a run stopped and
 * resumed must give its frames and flips, bit for bit where the stepper has
 * no history (rkf45 stopped at an output time with run.output_at = steps),
 * and otherwise (msbdf, whose history is lost at the stop) within twice the
 * difference the uninterrupted run itself shows between rtol and rtol/10,
 * for the flip times and for the bead positions relative to the fiber's
 * centre at every common output time. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <hdf5.h>
#include "fibtest.h"
#include "fibtest_scene.h"
#include "fib_h5.h"
#include "fib_run.h"
#include "fib_diag.h"

/* Frames of a run kept in memory. */
typedef struct tape {
  size_t n, cap, B, nf;
  double *t, *r, *obs;
  long *step;
} tape;

static int on_frame(void *ctx, const fib_frame *fr) {
  tape *T = ctx;
  if (T->n == T->cap) {
    T->cap = T->cap ? 2 * T->cap : 256;
    T->t = realloc(T->t, T->cap * sizeof *T->t);
    T->step = realloc(T->step, T->cap * sizeof *T->step);
    T->r = realloc(T->r, T->cap * 3 * fr->n_beads * sizeof *T->r);
    T->obs = realloc(T->obs, T->cap * FIB_OBS_COUNT * fr->n_fibers * sizeof *T->obs);
    ck_assert(T->t && T->step && T->r && T->obs);
  }
  T->B = fr->n_beads;
  T->nf = fr->n_fibers;
  T->t[T->n] = fr->t;
  T->step[T->n] = fr->step;
  memcpy(T->r + T->n * 3 * T->B, fr->r, 3 * T->B * sizeof *T->r);
  memcpy(T->obs + T->n * FIB_OBS_COUNT * T->nf, fr->obs, FIB_OBS_COUNT * T->nf * sizeof *T->obs);
  T->n++;
  return 0;
}

static void tape_free(tape *T) {
  free(T->t);
  free(T->step);
  free(T->r);
  free(T->obs);
  memset(T, 0, sizeof *T);
}

/* The scene of kv plus extra settings (NULL-terminated lists). */
static fib_scene *scene2(const char *const *kv, const char *const *more) {
  const char *all[32];
  size_t n = 0;
  for (; *kv; kv++) all[n++] = *kv;
  for (; more && *more; more++) all[n++] = *more;
  all[n] = NULL;
  ck_assert_uint_lt(n, 32);
  return fib_test_scene(all);
}

/* Run scene s (from state `from` when not NULL) recording frames into T;
 * returns the run (to read its summary and state; the caller frees it). */
static fib_run *run_scene(const fib_scene *s, const fib_run_state *from, tape *T) {
  char msg[512];
  int st;
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s", msg);
  if (from) ck_assert_msg(fib_run_resume(run, from, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  fib_run_hooks h = {on_frame, NULL, T, NULL};
  ck_assert_msg(fib_run_execute(run, &h, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  return run;
}

/* Index of the frame at time t exactly, or -1. */
static long frame_at(const tape *T, double t) {
  for (size_t i = 0; i < T->n; i++)
    if (T->t[i] == t) return (long)i;
  return -1;
}

/* max over beads and coordinates of |(r_a - c_a) - (r_b - c_b)|, c the centroid
 * of the frame's beads (one fiber). */
static double shape_diff(const double *ra, const double *rb, size_t B) {
  double ca[3] = {0, 0, 0}, cb[3] = {0, 0, 0}, d = 0;
  for (size_t i = 0; i < B; i++)
    for (int c = 0; c < 3; c++) {
      ca[c] += ra[3 * i + c] / (double)B;
      cb[c] += rb[3 * i + c] / (double)B;
    }
  for (size_t i = 0; i < B; i++)
    for (int c = 0; c < 3; c++) d = fmax(d, fabs((ra[3 * i + c] - ca[c]) - (rb[3 * i + c] - cb[c])));
  return d;
}

/* max shape difference over the output times (not the final, event frame)
 * that tapes a and b share. */
static double tape_shape_diff(const tape *a, const tape *b, size_t *n_common) {
  double d = 0;
  size_t n = 0;
  for (size_t i = 0; i + 1 < a->n; i++) {
    long j = frame_at(b, a->t[i]);
    if (j < 0 || (size_t)j + 1 == b->n) continue;
    d = fmax(d, shape_diff(a->r + i * 3 * a->B, b->r + (size_t)j * 3 * b->B, a->B));
    n++;
  }
  *n_common = n;
  return d;
}

static const char *const RPY[] = {"model.rung=rpy", "fiber.N=12", NULL};

/* rkf45 landing on every output time, stopped at t = 600 (an output time)
 * and resumed to 1000 (past the first flip, near t = 900): the frames after
 * 600, the flip and the step counts are those of the run straight to 1000,
 * bit for bit. */
START_TEST(test_rkf45_bitwise) {
  const char *const base[] = {"model.rung=rpy", "fiber.N=12", "run.stepper=rkf45", "run.output_at=steps", NULL};
  const char *const to600[] = {"run.t_end=600", NULL}, *const to1000[] = {"run.t_end=1000", NULL};
  fib_scene *s1 = scene2(base, to600), *s2 = scene2(base, to1000);
  tape a = {0}, b = {0}, u = {0};
  fib_run *r1 = run_scene(s1, NULL, &a);
  const fib_run_summary *m1 = fib_run_get_summary(r1);
  ck_assert_int_eq(m1->end, FIB_END_T_END);
  ck_assert_ptr_nonnull(m1->state);
  ck_assert(m1->state->t == 600.0);
  fib_run *r2 = run_scene(s2, m1->state, &b);
  fib_run *ru = run_scene(s2, NULL, &u);
  const fib_run_summary *m2 = fib_run_get_summary(r2), *mu = fib_run_get_summary(ru);
  ck_assert_int_eq(m2->end, mu->end);
  ck_assert_uint_eq(m2->n_steps, mu->n_steps);
  ck_assert_uint_ge(mu->fiber[0].n_flips, 1);
  ck_assert_uint_eq(m2->fiber[0].n_flips, mu->fiber[0].n_flips);
  for (size_t k = 0; k < mu->fiber[0].n_flips; k++) {
    ck_assert(m2->fiber[0].flips[k] == mu->fiber[0].flips[k]);
    ck_assert(m2->fiber[0].z_mid_flip[k] == mu->fiber[0].z_mid_flip[k]);
  }
  ck_assert(m2->fiber[0].lag_rate == mu->fiber[0].lag_rate);
  /* No frame at the resume point; the stopped run's frames plus the new ones
   * are the uninterrupted run's. */
  ck_assert_uint_eq(a.n + b.n, u.n);
  for (size_t i = 0; i < u.n; i++) {
    const tape *x = i < a.n ? &a : &b;
    size_t j = i < a.n ? i : i - a.n;
    ck_assert_msg(x->t[j] == u.t[i], "frame %zu: t = %.17g, uninterrupted %.17g", i, x->t[j], u.t[i]);
    ck_assert_int_eq(x->step[j], u.step[i]);
    ck_assert(memcmp(x->r + j * 3 * u.B, u.r + i * 3 * u.B, 3 * u.B * sizeof(double)) == 0);
    ck_assert(memcmp(x->obs + j * FIB_OBS_COUNT * u.nf, u.obs + i * FIB_OBS_COUNT * u.nf,
                     FIB_OBS_COUNT * u.nf * sizeof(double)) == 0);
  }
  fib_run_free(r1);
  fib_run_free(r2);
  fib_run_free(ru);
  tape_free(&a);
  tape_free(&b);
  tape_free(&u);
  fib_scene_free(s1);
  fib_scene_free(s2);
}
END_TEST

/* msbdf (the default stepper) on the seed's fiber (rung rpy, rtol 1e-8)
 * stopped at a flip (max_flips 1, then 3), in an aligned phase (t_end 700)
 * and while the second flip builds up (t_end 2500), each resumed to 3 flips.
 * The resumed msbdf restarts at order 1 without its history, a different
 * step sequence, so its trajectory is an ordinary run of about its
 * tolerance, not a copy of the uninterrupted one.  Oracle: a reference run at
 * rtol 1e-11; the resumed run's flip times and shapes must be no farther from
 * it than twice the farthest of three uninterrupted runs a decade looser
 * (rtol 5e-8, 1e-7, 2e-7): resuming costs at most about a decade of
 * tolerance.  (Measured: up to 1.0x that farthest run, for the second flip
 * after the stop at 2500, where the flip builds up; against uninterrupted runs
 * at the same rtol 1e-8 it is 2.2x, so no same-rtol bound holds.  One run's
 * rtol against rtol/10 difference is no error scale: it moved by 1.2x with a
 * change of summation order in the kernels.  README "Continuing and replaying
 * runs".) */
START_TEST(test_msbdf_within_tolerance) {
  const char *const seed[] = {"model.rung=rpy", "run.rtol=1e-8", NULL};
  const char *const f3[] = {"run.max_flips=3", NULL};
  const char *const fam[4][3] = {{"run.max_flips=3", "run.rtol=5e-8", NULL},
                                 {"run.max_flips=3", "run.rtol=1e-7", NULL},
                                 {"run.max_flips=3", "run.rtol=2e-7", NULL},
                                 {"run.max_flips=3", "run.rtol=1e-11", NULL}};
  const char *const stop[3][2] = {{"run.max_flips=1", NULL}, {"run.t_end=700", NULL}, {"run.t_end=2500", NULL}};
  fib_scene *sa = scene2(seed, f3);
  tape A = {0}, Ref = {0};
  fib_run *ra = run_scene(sa, NULL, &A);
  fib_scene *sref = scene2(seed, fam[3]);
  fib_run *rref = run_scene(sref, NULL, &Ref);
  const fib_run_summary *ma = fib_run_get_summary(ra), *mref = fib_run_get_summary(rref);
  ck_assert_int_eq(ma->end, FIB_END_MAX_FLIPS);
  ck_assert_uint_eq(ma->fiber[0].n_flips, 3);
  ck_assert_uint_eq(mref->fiber[0].n_flips, 3);
  /* the error scale: the farthest of three uninterrupted runs a decade looser */
  double scale[3] = {0.0, 0.0, 0.0}, dscale = 0.0;
  size_t nab;
  tape_shape_diff(&A, &Ref, &nab);
  ck_assert_uint_gt(nab, 100);
  for (int f = 0; f < 3; f++) {
    fib_scene *sf = scene2(seed, fam[f]);
    tape T = {0};
    fib_run *rf = run_scene(sf, NULL, &T);
    const fib_run_summary *mf = fib_run_get_summary(rf);
    ck_assert_uint_eq(mf->fiber[0].n_flips, 3);
    for (size_t k = 0; k < 3; k++) scale[k] = fmax(scale[k], fabs(mf->fiber[0].flips[k] - mref->fiber[0].flips[k]));
    size_t nf;
    dscale = fmax(dscale, tape_shape_diff(&T, &Ref, &nf));
    fib_run_free(rf);
    fib_scene_free(sf);
    tape_free(&T);
  }
  ck_assert(scale[2] > 0.0 && dscale > 0.0); /* the oracle's own spread is measurable */
  for (int c = 0; c < 3; c++) {
    const char *const st1[] = {stop[c][0], NULL};
    fib_scene *s1 = scene2(seed, st1);
    tape a = {0}, b = {0};
    fib_run *r1 = run_scene(s1, NULL, &a);
    const fib_run_summary *m1 = fib_run_get_summary(r1);
    ck_assert_int_eq(m1->end, c == 0 ? FIB_END_MAX_FLIPS : FIB_END_T_END);
    fib_run *r2 = run_scene(sa, m1->state, &b);
    const fib_run_summary *m2 = fib_run_get_summary(r2);
    ck_assert_int_eq(m2->end, FIB_END_MAX_FLIPS);
    ck_assert_uint_eq(m2->fiber[0].n_flips, 3); /* the flip at the stop is not counted twice */
    for (size_t k = 0; k < 3; k++) {
      double dk = fabs(m2->fiber[0].flips[k] - mref->fiber[0].flips[k]);
      ck_assert_msg(dk <= 2.0 * scale[k],
                    "stop %d, flip %zu: |continued - reference| = %.3g > 2 x %.3g (uninterrupted runs)", c, k + 1,
                    dk, scale[k]);
    }
    /* The stopped run's frames followed by the new ones. */
    tape w = {0};
    for (size_t i = 0; i < a.n; i++) {
      fib_frame fr = {a.step[i], a.t[i], a.B, a.nf, a.r + i * 3 * a.B, a.obs + i * FIB_OBS_COUNT * a.nf};
      on_frame(&w, &fr);
    }
    for (size_t i = 0; i < b.n; i++) {
      fib_frame fr = {b.step[i], b.t[i], b.B, b.nf, b.r + i * 3 * b.B, b.obs + i * FIB_OBS_COUNT * b.nf};
      on_frame(&w, &fr);
    }
    size_t n;
    double d = tape_shape_diff(&w, &Ref, &n);
    ck_assert_uint_ge(n, nab - 1);
    ck_assert_msg(d <= 2.0 * dscale, "stop %d: shapes differ from the reference by %.3g > 2 x %.3g", c, d, dscale);
    fprintf(stderr, "check_continue: msbdf stop %d: |flip - reference| %.3g %.3g %.3g (uninterrupted up to %.3g %.3g "
            "%.3g); shape %.3g (up to %.3g)\n", c, fabs(m2->fiber[0].flips[0] - mref->fiber[0].flips[0]),
            fabs(m2->fiber[0].flips[1] - mref->fiber[0].flips[1]), fabs(m2->fiber[0].flips[2] - mref->fiber[0].flips[2]),
            scale[0], scale[1], scale[2], d, dscale);
    fib_run_free(r1);
    fib_run_free(r2);
    fib_scene_free(s1);
    tape_free(&a);
    tape_free(&b);
    tape_free(&w);
  }
  fib_run_free(ra);
  fib_run_free(rref);
  fib_scene_free(sa);
  fib_scene_free(sref);
  tape_free(&A);
  tape_free(&Ref);
}
END_TEST

/* The state written by fib_h5_finish reads back equal, field by field, and
 * the frames read back are those written. */
START_TEST(test_h5_roundtrip) {
  const char *const more[] = {"run.max_flips=1", "fiber.2.z0=25", "fiber.2.N=8", NULL};
  fib_scene *s = scene2(RPY, more);
  char path[] = "/tmp/check_continue_XXXXXX", file[64], msg[512];
  int fd = mkstemp(path);
  ck_assert_int_ge(fd, 0);
  close(fd);
  unlink(path);
  snprintf(file, sizeof file, "%s.h5", path);
  int st;
  fib_h5 *w = fib_h5_create(file, 0, s, NULL, &st, msg, sizeof msg);
  ck_assert_msg(w != NULL, "%s", msg);
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_ptr_nonnull(run);
  tape T = {0}, R = {0};
  fib_run_hooks h = {on_frame, NULL, &T, NULL};
  ck_assert_int_eq(fib_run_execute(run, &h, msg, sizeof msg), FIB_SUCCESS);
  for (size_t i = 0; i < T.n; i++) {
    fib_frame fr = {T.step[i], T.t[i], T.B, T.nf, T.r + i * 3 * T.B, T.obs + i * FIB_OBS_COUNT * T.nf};
    ck_assert_int_eq(fib_h5_frame(w, &fr), 0);
  }
  const fib_run_summary *sum = fib_run_get_summary(run);
  ck_assert_int_eq(fib_h5_finish(w, sum, msg, sizeof msg), 0);
  ck_assert_msg(fib_h5_close(w, msg, sizeof msg) == 0, "%s", msg);
  hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  ck_assert_int_ge(f, 0);
  fib_run_state *rs = fib_h5_read_state(f, &st, msg, sizeof msg);
  ck_assert_msg(rs != NULL, "%s", msg);
  const fib_run_state *m = sum->state;
  ck_assert(rs->t == m->t && rs->h == m->h && rs->frame_velocity == m->frame_velocity);
  ck_assert_uint_eq(rs->dim, m->dim);
  ck_assert_uint_eq(rs->n_fibers, 2);
  ck_assert(memcmp(rs->y, m->y, m->dim * sizeof *m->y) == 0);
  ck_assert(memcmp(rs->xM0, m->xM0, 2 * sizeof *m->xM0) == 0);
  ck_assert(memcmp(rs->lag_fit, m->lag_fit, 12 * sizeof *m->lag_fit) == 0);
  for (size_t k = 0; k < 2; k++) {
    ck_assert_int_eq(rs->side[k], m->side[k]);
    ck_assert_uint_eq(rs->fiber[k].n_flips, m->fiber[k].n_flips);
    for (size_t j = 0; j < m->fiber[k].n_flips; j++) {
      ck_assert(rs->fiber[k].flips[j] == m->fiber[k].flips[j]);
      ck_assert(rs->fiber[k].z_mid_flip[j] == m->fiber[k].z_mid_flip[j]);
    }
  }
  ck_assert_uint_eq(rs->n_steps, m->n_steps);
  ck_assert_uint_eq(rs->n_rhs, m->n_rhs);
  ck_assert_int_ne(rs->side[0], 0); /* fiber 1 flipped: it has a side */
  ck_assert_int_eq(fib_h5_read_frames(f, on_frame, &R, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_uint_eq(R.n, T.n);
  ck_assert(memcmp(R.t, T.t, T.n * sizeof *T.t) == 0);
  ck_assert(memcmp(R.r, T.r, T.n * 3 * T.B * sizeof *T.r) == 0);
  ck_assert(memcmp(R.obs, T.obs, T.n * FIB_OBS_COUNT * T.nf * sizeof *T.obs) == 0);
  /* A state that does not fit is refused with a reason. */
  fib_scene *other = fib_test_scene(RPY);
  fib_run *r2 = fib_run_alloc(other, &st, msg, sizeof msg);
  msg[0] = '\0';
  ck_assert_int_eq(fib_run_resume(r2, rs, msg, sizeof msg), FIB_EINVAL);
  ck_assert_ptr_nonnull(strstr(msg, "fibers"));
  fib_run_free(r2);
  fib_scene_free(other);
  const char *const late[] = {"run.max_flips=1", "fiber.2.z0=25", "fiber.2.N=8", "run.t_end=100", NULL};
  other = scene2(RPY, late);
  r2 = fib_run_alloc(other, &st, msg, sizeof msg);
  ck_assert_int_eq(fib_run_resume(r2, rs, msg, sizeof msg), FIB_EINVAL);
  ck_assert_ptr_nonnull(strstr(msg, "run.t_end"));
  fib_run_free(r2);
  fib_scene_free(other);
  fib_run_state_free(rs);
  /* A file without the group says so. */
  hid_t g = H5Gopen2(f, "/parameters", H5P_DEFAULT);
  rs = fib_h5_read_state(g, &st, msg, sizeof msg);
  ck_assert_ptr_null(rs);
  ck_assert_int_eq(st, FIB_EIO);
  ck_assert_ptr_nonnull(strstr(msg, "continuation"));
  H5Gclose(g);
  H5Fclose(f);
  unlink(file);
  fib_run_free(run);
  fib_scene_free(s);
  tape_free(&T);
  tape_free(&R);
}
END_TEST

static Suite *continue_suite(void) {
  Suite *s = suite_create("continue");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 120);
  tcase_add_test(tc, test_rkf45_bitwise);
  tcase_add_test(tc, test_msbdf_within_tolerance);
  tcase_add_test(tc, test_h5_roundtrip);
  suite_add_tcase(s, tc);
  return s;
}

FIB_CHECK_MAIN(continue_suite)
