/* check_initial.c -- fiber.initial (lib/initial.c, fib_scene_read_beads, and
 * its use in fib_scene_validate): bead lists read back exactly, errors name
 * the line or frame, counts must match fiber.N, frames of a fibflow output
 * give each fiber its own beads. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "fibtest.h"
#include "fibtest_scene.h"
#include "fib_h5.h"
#include "fib_run.h"
#include "fib_scene.h"
#include "fib_status.h"

static char dir[64];

static void setup(void) {
  snprintf(dir, sizeof dir, "/tmp/check_initial_XXXXXX");
  ck_assert_ptr_nonnull(mkdtemp(dir));
}

static void teardown(void) {
  char cmd[128];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  ck_assert_int_eq(system(cmd), 0);
}

static const char *write_file(const char *name, const char *text) {
  static char path[4][128];
  static int k;
  char *p = path[k++ % 4];
  snprintf(p, 128, "%s/%s", dir, name);
  FILE *f = fopen(p, "w");
  ck_assert_ptr_nonnull(f);
  fputs(text, f);
  fclose(f);
  return p;
}

/* A bent fiber of n beads written with %.17g, comments and blank lines mixed
 * in; its coordinates into r[3n]. */
static const char *bent_file(const char *name, size_t n, double z0, double *r) {
  char *text = malloc(64 * n + 256);
  size_t used = (size_t)sprintf(text, "# a bent fiber\n\n");
  for (size_t i = 0; i < n; i++) {
    r[3 * i] = 1.05 * ((double)i - 0.5 * (double)(n - 1)) + 1e-3 * sin((double)i);
    r[3 * i + 1] = 0.0;
    r[3 * i + 2] = z0 + 0.4 * sin(0.7 * (double)i);
    used += (size_t)sprintf(text + used, "%s%.17g\t%.17g %.17g  # bead %zu\n", i == 3 ? "   " : "", r[3 * i],
                            r[3 * i + 1], r[3 * i + 2], i + 1);
  }
  const char *p = write_file(name, text);
  free(text);
  return p;
}

START_TEST(test_text_exact) {
  double want[36], *r = NULL;
  size_t n = 0;
  char msg[512];
  const char *p = bent_file("b.txt", 12, 15, want);
  ck_assert_msg(fib_scene_read_beads(p, 0, &r, &n, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  ck_assert_uint_eq(n, 12);
  ck_assert(memcmp(r, want, sizeof want) == 0);
  free(r);
  /* Through the scene: the initial positions are the file's, bit for bit. */
  fib_scene *s = fib_scene_alloc();
  ck_assert_int_eq(fib_scene_set(s, "fiber.initial", p, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(s, "fiber.N", "12", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(s, "fiber.z0", "40", msg, sizeof msg), FIB_SUCCESS); /* not used */
  char bad[64];
  ck_assert_msg(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  double got[36];
  fib_scene_initial_positions(s, got);
  ck_assert(memcmp(got, want, sizeof want) == 0);
  ck_assert_int_eq(fib_scene_is_planar(s), 1);
  /* A clone owns its own copy. */
  fib_scene *c = fib_scene_clone(s);
  fib_scene_free(s);
  fib_scene_initial_positions(c, got);
  ck_assert(memcmp(got, want, sizeof want) == 0);
  fib_scene_free(c);
}
END_TEST

/* Each malformed file is refused with the line (or reason) named. */
START_TEST(test_text_errors) {
  static const struct { const char *text, *want; int st; } cases[] = {
      {"0 0 15\n1 0 15 4\n", ":2: \"1 0 15 4\"", FIB_EVALUE},
      {"# c\n0 0 15\n1.05 zero 15\n", ":3: \"1.05 zero 15\"", FIB_EVALUE},
      {"0 0 15\n1 0\n", ":2: \"1 0\"", FIB_EVALUE},
      {"0 0 15\n1 nan 15\n", ":2:", FIB_EVALUE},
      {"0 0 15\n", "1 bead", FIB_ERANGE},
      {"# nothing\n\n", "0 beads", FIB_ERANGE},
      {"0 0 15\n0 0 15\n", "beads 1 and 2 are at the same place", FIB_ERANGE},
  };
  for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
    char name[16], msg[512];
    snprintf(name, sizeof name, "e%zu.txt", k);
    const char *p = write_file(name, cases[k].text);
    double *r = NULL;
    size_t n = 0;
    msg[0] = '\0';
    ck_assert_int_eq(fib_scene_read_beads(p, 0, &r, &n, msg, sizeof msg), cases[k].st);
    ck_assert_ptr_null(r);
    ck_assert_msg(strstr(msg, cases[k].want) != NULL, "case %zu: %s", k, msg);
  }
  char msg[512];
  double *r = NULL;
  size_t n;
  char missing[128];
  snprintf(missing, sizeof missing, "%s/none.txt", dir);
  ck_assert_int_eq(fib_scene_read_beads(missing, 0, &r, &n, msg, sizeof msg), FIB_EIO);
  ck_assert_ptr_nonnull(strstr(msg, "No such file"));
}
END_TEST

/* fib_scene_validate names the key and refuses a count that is not
 * fiber.N, beads outside the walls and overlapping fibers. */
START_TEST(test_validate_errors) {
  double r[36];
  const char *p = bent_file("b.txt", 12, 15, r);
  char msg[512], bad[64];
  fib_scene *s = fib_scene_alloc();
  ck_assert_int_eq(fib_scene_set(s, "fiber.initial", p, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg), FIB_ERANGE);
  ck_assert_str_eq(bad, "fiber.initial");
  ck_assert_msg(strstr(msg, "the file has 12 beads, fiber 1 has 20") != NULL, "%s", msg);
  ck_assert_int_eq(fib_scene_set(s, "fiber.N", "12", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg), FIB_SUCCESS);
  /* Fiber 2 inherits fiber.initial: the same beads overlap fiber 1's. */
  ck_assert_int_eq(fib_scene_set(s, "fiber.2.A", "1", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg), FIB_EGEOMETRY);
  ck_assert_str_eq(bad, "fiber.2.initial");
  ck_assert_msg(strstr(msg, "overlap") != NULL, "%s", msg);
  ck_assert_int_eq(fib_scene_set(s, "fiber.2.initial", "none", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(s, "fiber.2.z0", "30", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg), FIB_SUCCESS);
  /* A channel narrower than the file's beads. */
  ck_assert_int_eq(fib_scene_set(s, "channel.h", "15.2", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(s, "fiber.2.z0", "7", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg), FIB_EGEOMETRY);
  ck_assert_str_eq(bad, "fiber.initial");
  ck_assert_msg(strstr(msg, "outside [a, h - a]") != NULL, "%s", msg);
  fib_scene_free(s);
}
END_TEST

/* Frames of a fibflow output: frame 0 is the scene's initial beads, -1 and no
 * frame the last; a two-fiber file gives fiber K its fiber K. */
START_TEST(test_h5_frames) {
  fib_scene *s = fib_test_scene((const char *const[]){"model.rung=free", "fiber.N=6", "fiber.2.N=4",
                                                      "fiber.2.z0=25", "fiber.2.tilt=0.3", "run.t_end=20", NULL});
  char path[128], msg[512];
  snprintf(path, sizeof path, "%s/run.h5", dir);
  int st;
  fib_h5 *w = fib_h5_create(path, 0, s, NULL, &st, msg, sizeof msg);
  ck_assert_msg(w != NULL, "%s", msg);
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  fib_run_hooks h = {fib_h5_frame, NULL, w, NULL};
  ck_assert_int_eq(fib_run_execute(run, &h, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_h5_finish(w, fib_run_get_summary(run), msg, sizeof msg), 0);
  ck_assert_int_eq(fib_h5_close(w, msg, sizeof msg), 0);
  double r0[30];
  fib_scene_initial_positions(s, r0);
  double last[30];
  fib_run_positions(run, fib_run_get_summary(run)->t_final, fib_run_get_summary(run)->state->y, last);
  char spec[160];
  for (int k = 0; k < 3; k++) {
    snprintf(spec, sizeof spec, k == 0 ? "%s:0" : k == 1 ? "%s:-1" : "%s", path);
    for (size_t f = 0; f < 2; f++) {
      double *r = NULL;
      size_t n = 0;
      ck_assert_msg(fib_scene_read_beads(spec, f, &r, &n, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
      ck_assert_uint_eq(n, f == 0 ? 6 : 4);
      const double *want = (k == 0 ? r0 : last) + (f == 0 ? 0 : 18);
      ck_assert_msg(memcmp(r, want, 3 * n * sizeof *r) == 0, "%s fiber %zu", spec, f + 1);
      free(r);
    }
  }
  double *r = NULL;
  size_t n;
  ck_assert_int_eq(fib_scene_read_beads(path, 2, &r, &n, msg, sizeof msg), FIB_ERANGE);
  ck_assert_ptr_nonnull(strstr(msg, "has 2 fibers"));
  snprintf(spec, sizeof spec, "%s:3", path);
  ck_assert_int_eq(fib_scene_read_beads(spec, 0, &r, &n, msg, sizeof msg), FIB_ERANGE);
  ck_assert_ptr_nonnull(strstr(msg, "frame 3 out of range (it has 3 frames"));
  snprintf(spec, sizeof spec, "%s:x", path);
  ck_assert_int_eq(fib_scene_read_beads(spec, 0, &r, &n, msg, sizeof msg), FIB_EVALUE);
  ck_assert_ptr_nonnull(strstr(msg, "not an integer"));
  /* The whole scene from the file's last frame. */
  fib_scene *t = fib_scene_alloc();
  ck_assert_int_eq(fib_scene_set(t, "fiber.N", "6", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(t, "fiber.initial", path, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(t, "fiber.2.N", "4", msg, sizeof msg), FIB_SUCCESS);
  char bad[64];
  ck_assert_msg(fib_scene_validate(t, bad, sizeof bad, msg, sizeof msg) == FIB_SUCCESS, "%s: %s", bad, msg);
  double got[30];
  fib_scene_initial_positions(t, got);
  ck_assert(memcmp(got, last, sizeof got) == 0);
  fib_scene_free(t);
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

static Suite *initial_suite(void) {
  Suite *s = suite_create("initial");
  TCase *tc = tcase_create("core");
  tcase_add_checked_fixture(tc, setup, teardown);
  tcase_set_timeout(tc, 60);
  tcase_add_test(tc, test_text_exact);
  tcase_add_test(tc, test_text_errors);
  tcase_add_test(tc, test_validate_errors);
  tcase_add_test(tc, test_h5_frames);
  suite_add_tcase(s, tc);
  return s;
}

FIB_CHECK_MAIN(initial_suite)
