/* check_sweep.c -- sweep files without MPI (driver/sweep.h): the Cartesian
 * product and its order, zipped keys, deterministic run ids, one-line errors
 * for bad sweeps, the equivalent vm = 1 values, and the flow-amplitude
 * equivalence itself run through the library (doc/model.md section 1): a run at
 * vm = alpha equals the run of its equivalent vm = 1 scene, positions at
 * corresponding output times to 1e-8 relative and flip times to their location
 * tolerance. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fibtest.h"
#include "fibtest_scene.h"
#include "fibflow.h"
#include "fib_ini.h"
#include "../driver/sweep.h"

static fib_ini *I;
static sweep *S;
static char msg[2048];

static void setup(void) {
  I = fib_ini_alloc();
  S = sweep_alloc();
  ck_assert_ptr_nonnull(I);
  ck_assert_ptr_nonnull(S);
  ck_assert_int_eq(sweep_attach(S, I), FIB_SUCCESS);
  msg[0] = '\0';
}
static void teardown(void) {
  sweep_free(S);
  fib_ini_free(I);
  S = NULL;
  I = NULL;
}

/* Read and expand text as "test.ini"; the status of the first failing step. */
static int expand(const char *text) {
  int st = fib_ini_read_text(I, "test.ini", text, msg, sizeof msg);
  return st ? st : sweep_expand(S, I, "test.ini", msg, sizeof msg);
}
static void expand_ok(const char *text) {
  int st = expand(text);
  ck_assert_msg(st == FIB_SUCCESS, "status %d: %s", st, msg);
}

static double value_x(const fib_scene *s, const char *key) {
  fib_scene_value v;
  ck_assert_msg(sweep_value(s, key, &v), "no key %s", key);
  return v.kind == FIB_VALUE_INT ? (double)v.i : v.x;
}

/* ---- expansion ------------------------------------------------------------- */

START_TEST(test_product_order) {
  expand_ok("[fiber]\nN = 10\n[sweep]\nfiber.z0 = 5, 10\nfiber.N = 8, 12, 16\n");
  ck_assert_uint_eq(sweep_runs(S), 6);
  ck_assert_uint_eq(sweep_keys(S), 2);
  ck_assert_str_eq(sweep_key(S, 0), "fiber.z0");
  ck_assert_str_eq(sweep_key(S, 1), "fiber.N");
  /* Nested loops in file order: the first key varies slowest. */
  static const double z[6] = {5, 5, 5, 10, 10, 10}, N[6] = {8, 12, 16, 8, 12, 16};
  for (size_t r = 0; r < 6; r++) {
    const fib_scene *s = sweep_scene(S, r);
    ck_assert_double_eq(value_x(s, "fiber.z0"), z[r]);
    ck_assert_double_eq(value_x(s, "fiber.N"), N[r]);
    /* Everything else is the base scene. */
    ck_assert_double_eq(value_x(s, "fiber.A"), 0.5);
    ck_assert_str_eq(s->rung_resolved, "rpy-wall2");
  }
  ck_assert_str_eq(sweep_item(S, 4, 0), "10");
  ck_assert_str_eq(sweep_item(S, 4, 1), "12");
  char p[128];
  ck_assert_str_eq(sweep_point_text(S, 4, p, sizeof p), "fiber.z0 = 10, fiber.N = 12");
}
END_TEST

START_TEST(test_zip) {
  /* The zip group stands where its first key stands in [sweep]: between z0 and N. */
  expand_ok("[sweep.zip]\nkeys = fiber.k, fiber.A\n"
            "[sweep]\nfiber.z0 = 5, 10\nfiber.A = 0.25, 0.5, 1\nfiber.N = 8, 12\n"
            "fiber.k = 5, 10, 20\n");
  ck_assert_uint_eq(sweep_runs(S), 2 * 3 * 2);
  ck_assert(!sweep_key_zipped(S, 0));
  ck_assert(sweep_key_zipped(S, 1));
  ck_assert(!sweep_key_zipped(S, 2));
  ck_assert(sweep_key_zipped(S, 3));
  for (size_t r = 0; r < sweep_runs(S); r++) {
    const fib_scene *s = sweep_scene(S, r);
    size_t zi = r / 2 % 3;
    ck_assert_double_eq(value_x(s, "fiber.z0"), r < 6 ? 5 : 10);
    ck_assert_double_eq(value_x(s, "fiber.A"), 0.25 * (double)(1u << zi));
    ck_assert_double_eq(value_x(s, "fiber.k"), 5 * (double)(1u << zi));
    ck_assert_double_eq(value_x(s, "fiber.N"), r % 2 ? 12 : 8);
  }
}
END_TEST

START_TEST(test_zip_repeats_values) {
  /* A zipped key may repeat values: the tuples are what must differ. */
  expand_ok("[sweep]\nfiber.z0 = 5, 10, 15\nrun.max_steps = 0, 0, 30\n"
            "[sweep.zip]\nkeys = fiber.z0, run.max_steps\n");
  ck_assert_uint_eq(sweep_runs(S), 3);
  ck_assert_double_eq(value_x(sweep_scene(S, 2), "run.max_steps"), 30);
}
END_TEST

START_TEST(test_no_sweep_is_one_run) {
  expand_ok("[fiber]\nN = 12\n");
  ck_assert_uint_eq(sweep_runs(S), 1);
  ck_assert_uint_eq(sweep_keys(S), 0);
  ck_assert_double_eq(value_x(sweep_scene(S, 0), "fiber.N"), 12);
  char p[16];
  ck_assert_str_eq(sweep_point_text(S, 0, p, sizeof p), "");
}
END_TEST

START_TEST(test_any_key) {
  /* Words and fiber.K keys sweep like numbers; every run is validated. */
  expand_ok("[channel]\nwalls = 0\n[sweep]\nmodel.rung = free, rpy\nrun.stepper = msbdf, rk8pd\n"
            "fiber.2.z0 = 4, 30\n");
  ck_assert_uint_eq(sweep_runs(S), 8);
  const fib_scene *s = sweep_scene(S, 7);
  ck_assert_str_eq(s->rung_resolved, "rpy");
  ck_assert_str_eq(s->stepper, "rk8pd");
  ck_assert_uint_eq(s->n_fibers, 2);
  ck_assert_double_eq(s->fiber[1].z0, 30);
}
END_TEST

START_TEST(test_output_file_names_the_group) {
  expand_ok("[sweep]\nfiber.z0 = 5, 10\n");
  for (size_t r = 0; r < 2; r++) {
    char want[64];
    snprintf(want, sizeof want, "/runs/%s", sweep_id(S, r));
    ck_assert_str_eq(sweep_scene(S, r)->output_file, want);
  }
}
END_TEST

START_TEST(test_order_longest_first) {
  expand_ok("[sweep]\nfiber.N = 10, 30, 20\nrun.t_end = 100, 200\n");
  size_t order[6];
  sweep_order(S, order);
  /* cost ~ t_end N^2: (30, 200) first, (10, 100) last; ties in run order. */
  ck_assert_double_eq(value_x(sweep_scene(S, order[0]), "fiber.N"), 30);
  ck_assert_double_eq(value_x(sweep_scene(S, order[0]), "run.t_end"), 200);
  ck_assert_double_eq(value_x(sweep_scene(S, order[5]), "fiber.N"), 10);
  ck_assert_double_eq(value_x(sweep_scene(S, order[5]), "run.t_end"), 100);
  for (size_t q = 1; q < 6; q++) ck_assert(sweep_cost(S, order[q]) <= sweep_cost(S, order[q - 1]));
}
END_TEST

/* Ranges start:stop:step expand in place, mix with plain items, fall with a
 * negative step, keep a stop the steps hit within rounding, and give
 * integer keys integers. */
static void expect_items(const char *text, size_t k, const char *const *want) {
  teardown();
  setup();
  expand_ok(text);
  size_t n = 0;
  while (want[n]) n++;
  ck_assert_msg(sweep_runs(S) == n, "%s: %zu runs, want %zu", text, sweep_runs(S), n);
  for (size_t r = 0; r < n; r++)
    ck_assert_msg(strcmp(sweep_item(S, r, k), want[r]) == 0, "%s: run %zu: \"%s\", want \"%s\"", text,
                  r + 1, sweep_item(S, r, k), want[r]);
}

START_TEST(test_ranges) {
  static const char *const w1[] = {"5", "10", "15", "20", NULL};
  expect_items("[sweep]\nfiber.z0 = 5:20:5\n", 0, w1);
  for (size_t r = 0; r < 4; r++) ck_assert_double_eq(value_x(sweep_scene(S, r), "fiber.z0"), 5.0 * (double)(r + 1));
  static const char *const w2[] = {"1", "5", "10", "15", "20", "40", NULL};
  expect_items("[sweep]\nfiber.z0 = 1, 5:20:5, 40\n", 0, w2);
  /* 0.1 + 2 * 0.1 is not 0.3 in binary; the values are written to 15 digits. */
  static const char *const w3[] = {"0.1", "0.2", "0.3", "0.4", "0.5", NULL};
  expect_items("[sweep]\nfiber.A = 0.1:0.5:0.1\n", 0, w3);
  ck_assert_double_eq(value_x(sweep_scene(S, 2), "fiber.A"), 0.3);
  /* (0.7 - 0.1) / 0.2 = 2.9999999999999996: the stop is hit within rounding. */
  static const char *const w4[] = {"0.1", "0.3", "0.5", "0.7", NULL};
  expect_items("[sweep]\nfiber.A = 0.1:0.7:0.2\n", 0, w4);
  /* A stop the steps do not hit is not a value. */
  static const char *const w5[] = {"1", "1.3", "1.6", "1.9", NULL};
  expect_items("[sweep]\nfiber.A = 1:2:0.3\n", 0, w5);
  static const char *const w6[] = {"20", "15", "10", "5", NULL};
  expect_items("[sweep]\nfiber.z0 = 20:5:-5\n", 0, w6);
  static const char *const w7[] = {"7", NULL};
  expect_items("[sweep]\nfiber.z0 = 7:7:1\n", 0, w7);
  static const char *const w8[] = {"8", "12", "16", "20", NULL};
  expect_items("[sweep]\nfiber.N = 8:20:4\n", 0, w8);
  ck_assert_double_eq(value_x(sweep_scene(S, 3), "fiber.N"), 20);
  static const char *const w9[] = {"12", "10", "8", NULL};
  expect_items("[fiber.2]\nz0 = 30\n[sweep]\nfiber.2.N = 12:8:-2\n", 0, w9);
  ck_assert_int_eq(sweep_scene(S, 1)->fiber[1].N, 10);
  /* A zip group counts the expanded values. */
  teardown();
  setup();
  expand_ok("[sweep]\nfiber.z0 = 5:15:5\nfiber.N = 8, 10:12:2\n[sweep.zip]\nkeys = fiber.z0, fiber.N\n");
  ck_assert_uint_eq(sweep_runs(S), 3);
  ck_assert_double_eq(value_x(sweep_scene(S, 2), "fiber.N"), 12);
}
END_TEST

/* ---- ids -------------------------------------------------------------------- */

START_TEST(test_fnv1a_vectors) {
  /* Published FNV-1a 64-bit test vectors (Fowler, Noll, Vo). */
  char h[SWEEP_ID_LEN];
  sweep_hex(sweep_fnv1a(SWEEP_FNV_OFFSET, "", 0), h);
  ck_assert_str_eq(h, "cbf29ce484222325");
  sweep_hex(sweep_fnv1a(SWEEP_FNV_OFFSET, "a", 1), h);
  ck_assert_str_eq(h, "af63dc4c8601ec8c");
  sweep_hex(sweep_fnv1a(SWEEP_FNV_OFFSET, "foobar", 6), h);
  ck_assert_str_eq(h, "85944171f73967e8");
}
END_TEST

START_TEST(test_ids) {
  expand_ok("[sweep]\nfiber.z0 = 5, 10\nfiber.N = 8, 12\n");
  for (size_t r = 0; r < 4; r++) {
    const char *id = sweep_id(S, r);
    ck_assert_uint_eq(strlen(id), 16);
    ck_assert_uint_eq(strspn(id, "0123456789abcdef"), 16);
    /* The id is the hash of the resolved parameters. */
    char *t = sweep_resolved_text(sweep_scene(S, r));
    ck_assert_ptr_nonnull(t);
    ck_assert_ptr_null(strstr(t, "output.file"));
    ck_assert_ptr_nonnull(strstr(t, "model.rung=rpy-wall2\n"));
    char h[SWEEP_ID_LEN];
    sweep_hex(sweep_fnv1a(SWEEP_FNV_OFFSET, t, strlen(t)), h);
    ck_assert_str_eq(h, id);
    free(t);
    for (size_t q = 0; q < r; q++) ck_assert_str_ne(sweep_id(S, q), id);
  }
  /* The same scenes in another sweep file (other key order, other spelling,
   * the value in the base instead) get the same ids. */
  char ids[4][SWEEP_ID_LEN];
  for (size_t r = 0; r < 4; r++) memcpy(ids[r], sweep_id(S, r), SWEEP_ID_LEN);
  teardown();
  setup();
  expand_ok("[sweep]\nfiber.N = 8, 12\nfiber.z0 = 5.0, 1e1\n");
  ck_assert_str_eq(sweep_id(S, 0), ids[0]); /* N 8, z0 5 */
  ck_assert_str_eq(sweep_id(S, 1), ids[2]); /* N 8, z0 10 */
  ck_assert_str_eq(sweep_id(S, 2), ids[1]);
  ck_assert_str_eq(sweep_id(S, 3), ids[3]);
  teardown();
  setup();
  expand_ok("[fiber]\nz0 = 10\n[sweep]\nfiber.N = 12\n");
  ck_assert_str_eq(sweep_id(S, 0), ids[3]);
}
END_TEST

/* ---- errors: one line naming file, line, key and value ---------------------- */

static const struct bad_case {
  const char *text;
  int status;
  const char *prefix, *needle;
} bad_cases[] = {
    {"[sweep]\nfiber.zz = 1, 2\n", FIB_EKEY, "test.ini:2: sweep.fiber.zz = 1, 2: ", "unknown key \"zz\""},
    {"[sweep]\nzz = 1, 2\n", FIB_EKEY, "test.ini:2: sweep.zz = 1, 2: ", "unknown key"},
    {"[sweep]\nfiber.z0 =\n", FIB_EVALUE, "test.ini:2: sweep.fiber.z0 = : ", "empty list"},
    {"[sweep]\nfiber.z0 = 5,,10\n", FIB_EVALUE, "test.ini:2: sweep.fiber.z0 = 5,,10: ", "value 2 of 3 is empty"},
    {"[sweep]\nfiber.z0 = 5, 10,\n", FIB_EVALUE, "test.ini:2: ", "value 3 of 3 is empty"},
    {"[sweep]\nfiber.N = 10, ten\n", FIB_EVALUE, "test.ini:2: sweep.fiber.N = 10, ten: ", "value 2 \"ten\": not an integer"},
    {"[sweep]\nfiber.N = 10, 1\n", FIB_ERANGE, "test.ini:2: ", "value 2 \"1\": must be >= 2"},
    {"[sweep]\nflow.type = poiseuille, swirl\n", FIB_ENAME, "test.ini:2: ", "\"swirl\""},
    {"[sweep]\noutput.file = a, b\n", FIB_EKEY, "test.ini:2: ", "cannot be swept"},
    {"[sweep]\nfiber.z0 = 5, 5\n", FIB_EVALUE, "test.ini:2: sweep.fiber.z0 = 5, 5: ", "value 2 \"5\" repeats value 1"},
    {"[sweep]\nfiber.z0 = 5, 5.0\n", FIB_EVALUE, "test.ini: runs 1 (fiber.z0 = 5) and 2 (fiber.z0 = 5.0) ", "same scene"},
    {"[sweep]\nfiber.A = 1, 2, 3\nfiber.k = 10, 20\n[sweep.zip]\nkeys = fiber.A, fiber.k\n", FIB_EVALUE,
     "test.ini:5: sweep.zip.keys = fiber.A, fiber.k: ", "fiber.A has 3 values (line 2), fiber.k has 2 (line 3)"},
    {"[sweep]\nfiber.A = 1, 2\n[sweep.zip]\nkeys = fiber.A, fiber.k\n", FIB_EKEY,
     "test.ini:4: sweep.zip.keys = fiber.A, fiber.k: ", "\"fiber.k\" is not a key of [sweep]"},
    {"[sweep]\nfiber.A = 1, 2\n[sweep.zip]\nkeys = fiber.A\n", FIB_EVALUE, "test.ini:4: ", "at least two keys"},
    {"[sweep]\nfiber.A = 1, 2\nfiber.k = 1, 2\n[sweep.zip]\nkeys = fiber.A, fiber.A\n", FIB_EVALUE,
     "test.ini:5: ", "named twice"},
    {"[sweep.zip]\nkey = fiber.A, fiber.k\n", FIB_EKEY, "test.ini:2: sweep.zip.key = ", "unknown key \"key\""},
    {"[sweep]\nfiber.z0 = 10, 0.2\n", FIB_EGEOMETRY, "test.ini:2: fiber.z0 = 0.2: ", "(run 2 of 2: fiber.z0 = 0.2)"},
    {"[fiber]\nz0 = 0.3\n[sweep]\nfiber.N = 10, 20\n", FIB_EGEOMETRY, "test.ini:2: fiber.z0 = 0.3: ", "(run 1 of 2: fiber.N = 10)"},
    {"[sweep]\nmodel.rung = rpy, rpy-wall1\n", FIB_EREFUSED, "test.ini:2: model.rung = rpy-wall1: ", "(run 2 of 2"},
    {"[sweep]\nfiber.z0 = 10\nfiber.z0 = 20\n", FIB_EKEY, "test.ini:3: ", "given twice"},
    {"[sweep]\nfiber.z0 = 5:20:0\n", FIB_EVALUE, "test.ini:2: sweep.fiber.z0 = 5:20:0: ", "value 1 \"5:20:0\": step 0"},
    {"[sweep]\nfiber.z0 = 1, 5:20:-5\n", FIB_EVALUE, "test.ini:2: sweep.fiber.z0 = 1, 5:20:-5: ",
     "value 2 \"5:20:-5\": the step goes away from stop"},
    {"[sweep]\nfiber.z0 = 20:5:5\n", FIB_EVALUE, "test.ini:2: ", "value 1 \"20:5:5\": the step goes away"},
    {"[sweep]\nfiber.z0 = 5:x:5\n", FIB_EVALUE, "test.ini:2: sweep.fiber.z0 = 5:x:5: ", "must be numbers"},
    {"[sweep]\nfiber.z0 = 5:20\n", FIB_EVALUE, "test.ini:2: ", "value 1 \"5:20\": a range is start:stop:step"},
    {"[sweep]\nfiber.z0 = 5:20:5:1\n", FIB_EVALUE, "test.ini:2: ", "a range is start:stop:step"},
    {"[sweep]\nfiber.z0 = 5:inf:5\n", FIB_EVALUE, "test.ini:2: ", "must be numbers"},
    {"[sweep]\nfiber.N = 8:12:0.5\n", FIB_EVALUE, "test.ini:2: sweep.fiber.N = 8:12:0.5: ",
     "value 1 \"8:12:0.5\": a fractional range for an integer key"},
    {"[sweep]\nfiber.2.N = 8.5:12:1\n", FIB_EVALUE, "test.ini:2: ", "a fractional range for an integer key"},
    {"[sweep]\nfiber.z0 = 1:2:1e-6\n", FIB_ERANGE, "test.ini:2: sweep.fiber.z0 = 1:2:1e-6: ", "more than 100000 values"},
    {"[sweep]\nfiber.z0 = 1:50000:1, 50001:100001:1\n", FIB_ERANGE, "test.ini:2: ", "more than 100000 values"},
    {"[sweep]\nfiber.z0 = 5, 5:10:5\n", FIB_EVALUE, "test.ini:2: ", "value 2 \"5\" repeats value 1"},
    {"[sweep]\nfiber.N = 1:3:1\n", FIB_ERANGE, "test.ini:2: ", "value 1 \"1\": must be >= 2"},
};

START_TEST(test_bad_sweep) {
  const struct bad_case *c = &bad_cases[_i];
  int st = expand(c->text);
  ck_assert_msg(st == c->status, "case %d: status %d, want %d: %s", _i, st, c->status, msg);
  ck_assert_msg(strncmp(msg, c->prefix, strlen(c->prefix)) == 0, "case %d: \"%s\", want prefix \"%s\"",
                _i, msg, c->prefix);
  ck_assert_msg(strstr(msg, c->needle), "case %d: \"%s\" lacks \"%s\"", _i, msg, c->needle);
  ck_assert_msg(!strchr(msg, '\n'), "case %d: not one line: %s", _i, msg);
}
END_TEST

START_TEST(test_too_many_runs) {
  int st = expand("[sweep]\nfiber.z0 = 1,2,3,4,5,6,7,8,9,10\nfiber.x0 = 1,2,3,4,5,6,7,8,9,10\n"
                  "fiber.y0 = 1,2,3,4,5,6,7,8,9,10\nfiber.tilt = 1,2,3,4,5,6,7,8,9,10\n"
                  "fiber.azimuth = 1,2,3,4,5,6,7,8,9,10\nrun.rtol = 0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,0.01\n"
                  "run.atol = 0.1,0.2\n");
  ck_assert_int_eq(st, FIB_ERANGE);
  ck_assert_ptr_nonnull(strstr(msg, "more than 1000000 runs"));
}
END_TEST

/* ---- warnings ----------------------------------------------------------------- */

typedef struct said {
  size_t n;
  char line[4][512];
} said;

static void keep_line(void *ctx, const char *line) {
  said *w = ctx;
  ck_assert_msg(!strchr(line, '\n'), "not one line: %s", line);
  if (w->n < 4) snprintf(w->line[w->n], sizeof w->line[0], "%s", line);
  w->n++;
}

/* run.rtol above 1e-3 is warned about once per distinct value, where it was
 * given, and not at all at or below 1e-3; the sweep still expands. */
START_TEST(test_rtol_warnings) {
  said w;
  memset(&w, 0, sizeof w);
  expand_ok("[sweep]\nfiber.z0 = 5, 10, 15, 20, 25\nrun.rtol = 1e-1, 1e-3, 0.1, 2e-3, 1e-8\n"
            "[sweep.zip]\nkeys = fiber.z0, run.rtol\n");
  ck_assert_uint_eq(sweep_runs(S), 5);
  ck_assert_uint_eq(sweep_warnings(S, I, keep_line, &w), 2);
  ck_assert_uint_eq(w.n, 2);
  const char *pre = "test.ini:3: sweep.run.rtol = 1e-1, 1e-3, 0.1, 2e-3, 1e-8: value ";
  ck_assert_msg(strncmp(w.line[0], pre, strlen(pre)) == 0, "%s", w.line[0]);
  ck_assert_ptr_nonnull(strstr(w.line[0], "value 1 \"1e-1\": warning: above 1e-3"));
  ck_assert_ptr_nonnull(strstr(w.line[1], "value 4 \"2e-3\": warning: above 1e-3"));
  ck_assert_ptr_nonnull(strstr(w.line[1], "README"));
  /* Not swept: once, at the base scene's line, whatever the number of runs. */
  teardown();
  setup();
  memset(&w, 0, sizeof w);
  expand_ok("[run]\nrtol = 0.01\n[sweep]\nfiber.z0 = 5, 10, 15\n");
  ck_assert_uint_eq(sweep_warnings(S, I, keep_line, &w), 1);
  ck_assert_msg(strncmp(w.line[0], "test.ini:2: run.rtol = 0.01: warning: ", 38) == 0, "%s", w.line[0]);
  /* At or below 1e-3: nothing. */
  teardown();
  setup();
  memset(&w, 0, sizeof w);
  expand_ok("[run]\nrtol = 1e-3\n[sweep]\nfiber.z0 = 5, 10\n");
  ck_assert_uint_eq(sweep_warnings(S, I, keep_line, &w), 0);
  teardown();
  setup();
  expand_ok("[sweep]\nrun.rtol = 1e-3, 1e-7\n");
  ck_assert_uint_eq(sweep_warnings(S, I, keep_line, &w), 0);
  ck_assert_uint_eq(w.n, 0);
}
END_TEST

/* ---- the vm = 1 equivalent ------------------------------------------------- */

static double equiv(const sweep_equiv *eq, size_t n, const char *key) {
  for (size_t i = 0; i < n; i++)
    if (strcmp(eq[i].key, key) == 0) return eq[i].x;
  ck_abort_msg("no %s", key);
  return NAN;
}

START_TEST(test_equivalent_values) {
  static const char *const kv[] = {"flow.vm=0.25", "fiber.A=0.5", "fiber.k=10", "run.t_end=100",
                                   "run.dt_out=2", "channel.repulsion=0.1", "fiber.2.z0=30",
                                   "fiber.2.k=20", NULL};
  fib_scene *s = fib_test_scene(kv);
  sweep_equiv eq[SWEEP_EQUIV_MAX];
  size_t n = sweep_equivalent(s, eq, SWEEP_EQUIV_MAX);
  ck_assert_double_eq(equiv(eq, n, "equivalent.flow.vm"), 1);
  ck_assert_double_eq(equiv(eq, n, "equivalent.fiber.A"), 2);
  ck_assert_double_eq(equiv(eq, n, "equivalent.fiber.k"), 40);
  ck_assert_double_eq(equiv(eq, n, "equivalent.fiber.2.k"), 80);
  ck_assert_double_eq(equiv(eq, n, "equivalent.fiber.2.A"), 2);
  ck_assert_double_eq(equiv(eq, n, "equivalent.run.t_end"), 25);
  ck_assert_double_eq(equiv(eq, n, "equivalent.run.dt_out"), 0.5);
  ck_assert_double_eq(equiv(eq, n, "equivalent.channel.repulsion"), 0.4);
  ck_assert_double_eq(equiv(eq, n, "equivalent.flow.shear_rate"), 0);
  /* Lengths, angles, tolerances and wall-clock budgets do not scale. */
  for (size_t i = 0; i < n; i++) {
    ck_assert_ptr_null(strstr(eq[i].key, "z0"));
    ck_assert_ptr_null(strstr(eq[i].key, "l0"));
    ck_assert_ptr_null(strstr(eq[i].key, "tol"));
    ck_assert_ptr_null(strstr(eq[i].key, "max_wall_s"));
    ck_assert_ptr_null(strstr(eq[i].key, "channel.h"));
  }
  fib_scene *e = sweep_equivalent_scene(s);
  ck_assert_ptr_nonnull(e);
  ck_assert_double_eq(e->vm, 1);
  ck_assert_double_eq(e->fiber[0].A_bend, 2);
  ck_assert_double_eq(e->t_end, 25);
  fib_scene_free(e);
  fib_scene_free(s);
  /* No equivalent without a positive reference speed. */
  static const char *const kv0[] = {"flow.vm=0", NULL};
  s = fib_test_scene(kv0);
  ck_assert_uint_eq(sweep_equivalent(s, eq, SWEEP_EQUIV_MAX), 0);
  ck_assert_ptr_null(sweep_equivalent_scene(s));
  fib_scene_free(s);
}
END_TEST

/* Frames and flips of one run. */
typedef struct trace {
  size_t n, cap, dim;
  double *t, *r;
} trace;

static int keep_frame(void *ctx, const fib_frame *fr) {
  trace *tr = ctx;
  if (tr->n == tr->cap) {
    tr->cap = tr->cap ? 2 * tr->cap : 64;
    tr->t = realloc(tr->t, tr->cap * sizeof *tr->t);
    tr->r = realloc(tr->r, tr->cap * 3 * fr->n_beads * sizeof *tr->r);
    ck_assert(tr->t && tr->r);
  }
  tr->dim = 3 * fr->n_beads;
  tr->t[tr->n] = fr->t;
  memcpy(tr->r + tr->n * tr->dim, fr->r, tr->dim * sizeof *tr->r);
  tr->n++;
  return 0;
}

/* Run s; frames into tr; the run is returned for its summary. */
static fib_run *run_scene(const fib_scene *s, trace *tr) {
  int st;
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s", msg);
  fib_run_hooks hooks = {keep_frame, NULL, tr, NULL};
  ck_assert_msg(fib_run_execute(run, &hooks, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  return run;
}

/* A run at vm = alpha (alpha a power of two; A, k times alpha and every time
 * key divided by alpha relative to the vm = 1 scene) against its equivalent
 * vm = 1 scene from sweep_equivalent_scene. */
START_TEST(test_vm_equivalence) {
  static const double alphas[] = {0.25, 2, 0.125};
  const double alpha = alphas[_i];
  char kv_text[6][64];
  const char *kv[10];
  snprintf(kv_text[0], 64, "flow.vm=%.17g", alpha);
  snprintf(kv_text[1], 64, "fiber.A=%.17g", 0.5 * alpha);
  snprintf(kv_text[2], 64, "fiber.k=%.17g", 10 * alpha);
  snprintf(kv_text[3], 64, "run.t_end=%.17g", 3000 / alpha);
  snprintf(kv_text[4], 64, "run.dt_out=%.17g", 10 / alpha);
  snprintf(kv_text[5], 64, "run.max_flips=2");
  for (int i = 0; i < 6; i++) kv[i] = kv_text[i];
  kv[6] = "fiber.N=8";
  kv[7] = "fiber.z0=8";
  kv[8] = "fiber.tilt=0.1";
  kv[9] = NULL;
  static const char *const tight[] = {"run.rtol=1e-10", "run.atol=1e-12", NULL};
  fib_scene *sa = fib_test_scene(kv);
  char why[256];
  for (int i = 0; tight[i]; i++) {
    const char *eq = strchr(tight[i], '=');
    char key[32];
    snprintf(key, sizeof key, "%.*s", (int)(eq - tight[i]), tight[i]);
    ck_assert_int_eq(fib_scene_set(sa, key, eq + 1, why, sizeof why), FIB_SUCCESS);
  }
  ck_assert_int_eq(fib_scene_validate(sa, NULL, 0, why, sizeof why), FIB_SUCCESS);
  fib_scene *s1 = sweep_equivalent_scene(sa);
  ck_assert_ptr_nonnull(s1);
  /* The equivalent is exactly the vm = 1 scene (powers of two scale exactly). */
  ck_assert_double_eq(s1->vm, 1);
  ck_assert_double_eq(s1->fiber[0].A_bend, 0.5);
  ck_assert_double_eq(s1->fiber[0].k, 10);
  ck_assert_double_eq(s1->t_end, 3000);
  ck_assert_double_eq(s1->dt_out, 10);

  trace ta = {0, 0, 0, NULL, NULL}, t1 = {0, 0, 0, NULL, NULL};
  fib_run *ra = run_scene(sa, &ta), *r1 = run_scene(s1, &t1);
  const fib_run_summary *qa = fib_run_get_summary(ra), *q1 = fib_run_get_summary(r1);
  ck_assert_int_eq(qa->end, FIB_END_MAX_FLIPS);
  ck_assert_int_eq(q1->end, FIB_END_MAX_FLIPS);
  /* Output frames correspond (t1 = alpha ta), bar the final frame at the stop. */
  ck_assert_uint_eq(ta.n, t1.n);
  for (size_t f = 0; f < ta.n; f++) {
    ck_assert_double_le(fabs(alpha * ta.t[f] - t1.t[f]), 1e-9 * fmax(1, t1.t[f]));
    double dmax = 0, rmax = 0;
    for (size_t i = 0; i < ta.dim; i++) {
      dmax = fmax(dmax, fabs(ta.r[f * ta.dim + i] - t1.r[f * t1.dim + i]));
      rmax = fmax(rmax, fabs(t1.r[f * t1.dim + i]));
    }
    ck_assert_msg(dmax <= 1e-8 * rmax, "alpha %g frame %zu (t = %g): |dr| %.3g > 1e-8 * %.3g", alpha,
                  f, t1.t[f], dmax, rmax);
  }
  /* Flips located to 1e-6 in time (doc/model.md section 6), in either scene's units. */
  ck_assert_uint_eq(qa->fiber[0].n_flips, q1->fiber[0].n_flips);
  ck_assert_uint_eq(q1->fiber[0].n_flips, 2);
  for (size_t k = 0; k < q1->fiber[0].n_flips; k++)
    ck_assert_msg(fabs(alpha * qa->fiber[0].flips[k] - q1->fiber[0].flips[k]) <= 1e-6 * fmax(1, alpha),
                  "alpha %g flip %zu: %.12g vs %.12g", alpha, k, alpha * qa->fiber[0].flips[k],
                  q1->fiber[0].flips[k]);
  fib_run_free(ra);
  fib_run_free(r1);
  free(ta.t);
  free(ta.r);
  free(t1.t);
  free(t1.r);
  fib_scene_free(sa);
  fib_scene_free(s1);
}
END_TEST

static Suite *sweep_suite(void) {
  Suite *s = suite_create("sweep");
  TCase *c = tcase_create("expand");
  tcase_add_checked_fixture(c, setup, teardown);
  tcase_add_test(c, test_product_order);
  tcase_add_test(c, test_zip);
  tcase_add_test(c, test_zip_repeats_values);
  tcase_add_test(c, test_no_sweep_is_one_run);
  tcase_add_test(c, test_any_key);
  tcase_add_test(c, test_output_file_names_the_group);
  tcase_add_test(c, test_order_longest_first);
  tcase_add_test(c, test_fnv1a_vectors);
  tcase_add_test(c, test_ids);
  tcase_add_loop_test(c, test_bad_sweep, 0, (int)(sizeof bad_cases / sizeof bad_cases[0]));
  tcase_add_test(c, test_too_many_runs);
  tcase_add_test(c, test_ranges);
  tcase_add_test(c, test_rtol_warnings);
  suite_add_tcase(s, c);
  TCase *e = tcase_create("equivalent");
  tcase_add_checked_fixture(e, setup, teardown);
  tcase_set_timeout(e, 60);
  tcase_add_test(e, test_equivalent_values);
  tcase_add_loop_test(e, test_vm_equivalence, 0, 3);
  suite_add_tcase(s, e);
  return s;
}

FIB_CHECK_MAIN(sweep_suite)
