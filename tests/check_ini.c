/* check_ini.c -- the library's INI reader (include/fib_ini.h, lib/ini.c), shared
 * by the programs, C programs and the Python binding: line numbers, duplicates,
 * sections, --set overrides, where validation errors are reported, and the
 * one-call fib_scene_read_ini.  Files are written into a fresh temporary
 * directory. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include "fibtest.h"
#include "fibflow.h"

static char dir[64], path[128];
static fib_ini *I;
static char msg[2048];

static void setup(void) {
  snprintf(dir, sizeof dir, "/tmp/check_scene_ini.XXXXXX");
  ck_assert_ptr_nonnull(mkdtemp(dir));
  snprintf(path, sizeof path, "%s/scene.ini", dir);
  I = fib_ini_alloc();
  ck_assert_ptr_nonnull(I);
  msg[0] = '\0';
}
static void teardown(void) {
  fib_ini_free(I);
  unlink(path);
  rmdir(dir);
}

/* Write text (n bytes) to path. */
static void write_n(const char *text, size_t n) {
  FILE *f = fopen(path, "wb");
  ck_assert_ptr_nonnull(f);
  ck_assert_uint_eq(fwrite(text, 1, n, f), n);
  ck_assert_int_eq(fclose(f), 0);
}
static void write_file(const char *text) { write_n(text, strlen(text)); }

static int read_file(const char *text) {
  write_file(text);
  return fib_ini_read_file(I, path, msg, sizeof msg);
}

/* msg starts with "PATH:LINE: " followed by rest (rest may be NULL). */
static void assert_at(int line, const char *rest) {
  char want[512];
  snprintf(want, sizeof want, "%s:%d: %s", path, line, rest ? rest : "");
  ck_assert_msg(strncmp(msg, want, strlen(want)) == 0, "message \"%s\", want prefix \"%s\"", msg,
                want);
  ck_assert_msg(strchr(msg, '\n') == NULL, "message is not one line: %s", msg);
}

START_TEST(test_good_file) {
  static const char text[] =
      "; a comment\n"
      "# another\n"
      "\n"
      "[fiber]\n"
      "N = 30\n"
      "A = 2 ; inline comment\n"
      "[run]\n"
      "t_end = 100\n"
      "[fiber.2]\n"
      "z0 = 30\n";
  ck_assert_int_eq(read_file(text), FIB_SUCCESS);
  const fib_scene *s = fib_ini_scene(I);
  ck_assert_int_eq(s->fiber[0].N, 30);
  ck_assert_double_eq(s->fiber[0].A_bend, 2);
  ck_assert_double_eq(s->t_end, 100);
  ck_assert_uint_eq(s->n_fibers, 2);
  ck_assert_int_eq(s->fiber[1].N, 30);
  const char *src, *val;
  int line;
  ck_assert(fib_ini_origin(I, "fiber.N", &src, &line, &val));
  ck_assert_str_eq(src, path);
  ck_assert_int_eq(line, 5);
  ck_assert_str_eq(val, "30");
  ck_assert(fib_ini_origin(I, "fiber.A", &src, &line, &val));
  ck_assert_int_eq(line, 6);
  ck_assert_str_eq(val, "2");
  ck_assert(fib_ini_origin(I, "fiber.2.z0", &src, &line, &val));
  ck_assert_int_eq(line, 10);
  ck_assert(!fib_ini_origin(I, "fiber.k", &src, &line, &val));
  ck_assert_str_eq(fib_ini_text(I), text);
  ck_assert_int_eq(fib_ini_validate(I, msg, sizeof msg), FIB_SUCCESS);
}
END_TEST

START_TEST(test_error_line) {
  ck_assert_int_eq(read_file("; c\n\n[fiber]\nN = 20\n\n; c\nk = 10x\nl0 = 1\n"), FIB_EVALUE);
  assert_at(7, "fiber.k = \"10x\": not a number");
}
END_TEST

START_TEST(test_unknown_section) {
  ck_assert_int_eq(read_file("[fiber]\nN = 20\n[fibre]\nN = 5\n"), FIB_EKEY);
  assert_at(4, "fibre.N = \"5\": unknown section [fibre]");
}
END_TEST

START_TEST(test_unknown_key) {
  ck_assert_int_eq(read_file("[fiber]\n\n\nbeads = 5\n"), FIB_EKEY);
  assert_at(4, "fiber.beads = \"5\": unknown key \"beads\"");
  /* A dotted name must not slip into another section (fiber.2 here). */
  fib_ini_free(I);
  I = fib_ini_alloc();
  ck_assert_int_eq(read_file("[fiber]\n2.z0 = 5\n"), FIB_EKEY);
  assert_at(2, "fiber.2.z0 = \"5\": unknown key \"2.z0\" in [fiber]");
  fib_ini_free(I);
  I = fib_ini_alloc();
  ck_assert_int_eq(read_file("[flo]\ntype.x = 5\n"), FIB_EKEY);
  assert_at(2, "flo.type.x = \"5\": unknown section [flo]");
}
END_TEST

START_TEST(test_out_of_range_and_word) {
  ck_assert_int_eq(read_file("[channel]\nwalls = 3\n"), FIB_ERANGE);
  assert_at(2, "channel.walls = 3: must be 0, 1 or 2");
  fib_ini_free(I);
  I = fib_ini_alloc();
  ck_assert_int_eq(read_file("[flow]\ntype = swirl\n"), FIB_ENAME);
  assert_at(2, "flow.type = \"swirl\": unknown flow type");
}
END_TEST

START_TEST(test_duplicate) {
  ck_assert_int_eq(read_file("[fiber]\nN = 20\nk = 5\n[run]\nt_end = 9\n[fiber]\nN = 30\n"),
                   FIB_EKEY);
  assert_at(7, "fiber.N = \"30\": given twice in this file (lines 2 and 7)");
}
END_TEST

START_TEST(test_same_name_other_fiber) {
  /* N of [fiber] and N of [fiber.2] are different keys. */
  ck_assert_int_eq(read_file("[fiber]\nN = 20\n[fiber.2]\nN = 10\nz0 = 30\n"), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_scene(I)->fiber[1].N, 10);
}
END_TEST

START_TEST(test_indentation) {
  /* Indented lines are ordinary lines, not continuations of a value. */
  ck_assert_int_eq(read_file("[fiber]\n  N = 12\n\tk = 3\n  [run]\n  t_end = 40\n"), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_scene(I)->fiber[0].N, 12);
  ck_assert_double_eq(fib_ini_scene(I)->fiber[0].k, 3);
  ck_assert_double_eq(fib_ini_scene(I)->t_end, 40);
}
END_TEST

START_TEST(test_crlf_bom_section_blanks) {
  ck_assert_int_eq(read_file("\xEF\xBB\xBF[fiber]\r\nN = 7\r\n[ run ]\r\nt_end = 30\r\n"),
                   FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_scene(I)->fiber[0].N, 7);
  ck_assert_double_eq(fib_ini_scene(I)->t_end, 30);
}
END_TEST

START_TEST(test_syntax_errors) {
  ck_assert_int_eq(read_file("[fiber]\nN = 20\nk 10\n"), FIB_EVALUE);
  assert_at(3, "syntax error: \"k 10\"");
  fib_ini_free(I);
  I = fib_ini_alloc();
  ck_assert_int_eq(read_file("; x\n[fiber\nN = 5\n"), FIB_EVALUE);
  assert_at(2, "syntax error");
  fib_ini_free(I);
  I = fib_ini_alloc();
  /* The first error wins, whichever kind. */
  ck_assert_int_eq(read_file("[fiber]\nN = x\nk 10\n"), FIB_EVALUE);
  assert_at(2, "fiber.N = \"x\"");
  fib_ini_free(I);
  I = fib_ini_alloc();
  ck_assert_int_eq(read_file("[fiber]\nk 10\nN = x\n"), FIB_EVALUE);
  assert_at(2, "syntax error");
}
END_TEST

START_TEST(test_outside_section) {
  ck_assert_int_eq(read_file("; top\nN = 5\n"), FIB_EKEY);
  assert_at(2, "N = \"5\": key outside any section");
}
END_TEST

START_TEST(test_long_line) {
  char text[512];
  int n = snprintf(text, sizeof text, "[output]\nfile = ");
  memset(text + n, 'x', 300);
  strcpy(text + n + 300, "\n[fiber]\nN = 5\n");
  ck_assert_int_eq(read_file(text), FIB_EVALUE);
  assert_at(2, "line longer than");
  /* Lines after a long one keep their numbers. */
  fib_ini_free(I);
  I = fib_ini_alloc();
  strcpy(text + n + 300, "\n[fiber]\nN = 1\n");
  text[n + 100] = ';'; /* (still too long) */
  ck_assert_int_eq(read_file(text), FIB_EVALUE);
  assert_at(2, NULL);
}
END_TEST

START_TEST(test_hash_hint) {
  ck_assert_int_eq(read_file("[fiber]\nN = 20 # beads\n"), FIB_EVALUE);
  assert_at(2, "fiber.N = \"20 # beads\"");
  ck_assert_ptr_nonnull(strstr(msg, "start with \" ;\""));
}
END_TEST

START_TEST(test_missing_and_binary) {
  snprintf(path, sizeof path, "%s/none.ini", dir);
  ck_assert_int_eq(fib_ini_read_file(I, path, msg, sizeof msg), FIB_EIO);
  ck_assert_ptr_nonnull(strstr(msg, path));
  ck_assert_ptr_nonnull(strstr(msg, "cannot read"));
  snprintf(path, sizeof path, "%s/scene.ini", dir);
  write_n("[fiber]\nN = 2\0\n", 15);
  ck_assert_int_eq(fib_ini_read_file(I, path, msg, sizeof msg), FIB_EVALUE);
  assert_at(2, "NUL byte");
}
END_TEST

START_TEST(test_empty_file) {
  ck_assert_int_eq(read_file(""), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_validate(I, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_scene(I)->fiber[0].N, 20);
}
END_TEST

/* ---- --set and options ------------------------------------------------------ */

START_TEST(test_set_overrides) {
  ck_assert_int_eq(read_file("[fiber]\nN = 20\n"), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_set_arg(I, "fiber.N=30", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_set_arg(I, " fiber.2.z0 = 25 ", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_set_arg(I, "output.file=a=b.h5", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_set_arg(I, "fiber.N=31", msg, sizeof msg), FIB_SUCCESS);
  const fib_scene *s = fib_ini_scene(I);
  ck_assert_int_eq(s->fiber[0].N, 31); /* the last override wins */
  ck_assert_double_eq(s->fiber[1].z0, 25);
  ck_assert_str_eq(s->output_file, "a=b.h5"); /* split at the first '=' */
  const char *src, *val;
  int line;
  ck_assert(fib_ini_origin(I, "fiber.N", &src, &line, &val));
  ck_assert_str_eq(src, "--set");
  ck_assert_int_eq(line, 0);
  ck_assert_str_eq(val, "31");
  ck_assert_int_eq(fib_ini_set_option(I, "-o", "output.file", "c.h5", msg, sizeof msg),
                   FIB_SUCCESS);
  ck_assert_str_eq(s->output_file, "c.h5");
  ck_assert_str_eq(fib_ini_text(I), "[fiber]\nN = 20\n--set fiber.N=30\n--set  fiber.2.z0 = 25 \n"
                                      "--set output.file=a=b.h5\n--set fiber.N=31\n-o c.h5\n");
}
END_TEST

static const struct {
  const char *arg, *want;
  int status;
} bad_sets[] = {
    {"fiber.N=1.5", "--set fiber.N=1.5: not an integer (trailing \".5\")", FIB_EVALUE},
    {"fiber.N=1", "--set fiber.N=1: must be >= 2 (at most 100000)", FIB_ERANGE},
    {"fiber.N", "--set fiber.N: expected section.key=value", FIB_EVALUE},
    {"=3", "--set =3: expected section.key=value", FIB_EKEY},
    {"fibre.N=3", "--set fibre.N=3: unknown section [fibre]", FIB_EKEY},
    {"fiber.beads=3", "--set fiber.beads=3: unknown key \"beads\"", FIB_EKEY},
    {"model.rung=nope", "--set model.rung=nope: unknown rung (known: auto, ", FIB_ENAME},
    {"run.stepper=euler", "--set run.stepper=euler: unknown stepper", FIB_ENAME},
    {"flow.vm=", "--set flow.vm=: not a number", FIB_EVALUE},
    {"fiber.N=20 x", "--set fiber.N=20 x: not an integer (trailing \" x\")", FIB_EVALUE},
};

START_TEST(test_set_errors) {
  int st = fib_ini_set_arg(I, bad_sets[_i].arg, msg, sizeof msg);
  ck_assert_int_eq(st, bad_sets[_i].status);
  ck_assert_msg(strncmp(msg, bad_sets[_i].want, strlen(bad_sets[_i].want)) == 0,
                "message \"%s\", want prefix \"%s\"", msg, bad_sets[_i].want);
  /* A refused override leaves no trace in the input text. */
  ck_assert_str_eq(fib_ini_text(I), "");
}
END_TEST

START_TEST(test_option_error) {
  ck_assert_int_eq(fib_ini_set_option(I, "-o", "output.file", "", msg, sizeof msg), FIB_EVALUE);
  ck_assert_str_eq(msg, "-o : must not be empty");
}
END_TEST

/* ---- validation errors at the place of the key ---------------------------- */

START_TEST(test_validate_names_line) {
  ck_assert_int_eq(read_file("[fiber]\nN = 20\n\nz0 = 0.2\n"), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_validate(I, msg, sizeof msg), FIB_EGEOMETRY);
  assert_at(4, "fiber.z0 = 0.2: bead 1 of fiber 1");
}
END_TEST

START_TEST(test_validate_names_fiber2_line) {
  ck_assert_int_eq(read_file("[fiber]\nz0 = 10\n[fiber.2]\nN = 10\nz0 = 10.5\n"), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_validate(I, msg, sizeof msg), FIB_EGEOMETRY);
  assert_at(5, "fiber.2.z0 = 10.5: initial fibers overlap");
}
END_TEST

START_TEST(test_validate_inherited) {
  /* fiber.2.z0 is not given: the report goes to the fiber.z0 it inherits. */
  ck_assert_int_eq(read_file("[fiber]\nz0 = 10\n[fiber.2]\nN = 10\n"), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_validate(I, msg, sizeof msg), FIB_EGEOMETRY);
  assert_at(2, "fiber.z0 = 10: initial fibers overlap");
  ck_assert_ptr_nonnull(strstr(msg, "(fiber.2.z0 inherits fiber.z0)"));
}
END_TEST

START_TEST(test_validate_partner_key) {
  /* flow.type keeps its default; the conflicting channel.walls was given. */
  ck_assert_int_eq(read_file("[run]\nt_end = 100\n[channel]\nwalls = 1\n"), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_validate(I, msg, sizeof msg), FIB_ERANGE);
  assert_at(4, "channel.walls = 1: flow.type = poiseuille");
}
END_TEST

START_TEST(test_validate_set) {
  ck_assert_int_eq(read_file("[fiber]\nz0 = 20\n"), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_set_arg(I, "fiber.z0=49.9", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_validate(I, msg, sizeof msg), FIB_EGEOMETRY);
  ck_assert_msg(strncmp(msg, "--set fiber.z0=49.9: bead 1 of fiber 1", 38) == 0, "%s", msg);
  ck_assert_int_eq(fib_ini_set_arg(I, "run.dt_out=50000", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_set_arg(I, "fiber.z0=20", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_validate(I, msg, sizeof msg), FIB_ERANGE);
  ck_assert_str_eq(msg, "--set run.dt_out=50000: must be <= run.t_end = 20000");
}
END_TEST

START_TEST(test_validate_gap) {
  ck_assert_int_eq(read_file("[fiber]\nN = 10\n[fiber.3]\nz0 = 30\n"), FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_validate(I, msg, sizeof msg), FIB_EKEY);
  assert_at(4, "fiber.3.z0 = 30: fiber 3 is given but fiber 2 is not");
}
END_TEST

START_TEST(test_report_default) {
  char out[256];
  fib_ini_report(I, "output.file", FIB_EIO, "cannot create it", out, sizeof out);
  ck_assert_str_eq(out, "output.file = fibflow.h5: cannot create it");
  ck_assert_int_eq(read_file("[output]\nfile = x/y.h5\n"), FIB_SUCCESS);
  fib_ini_report(I, "output.file", FIB_EIO, "cannot create it", out, sizeof out);
  snprintf(msg, sizeof msg, "%s", out);
  assert_at(2, "output.file = x/y.h5: cannot create it");
}
END_TEST

START_TEST(test_read_text) {
  ck_assert_int_eq(fib_ini_read_text(I, "(default scene)", "[run]\nmax_flips = 3\n", msg,
                                       sizeof msg),
                   FIB_SUCCESS);
  ck_assert_int_eq(fib_ini_scene(I)->max_flips, 3);
  ck_assert_str_eq(fib_ini_text(I), "[run]\nmax_flips = 3\n");
  ck_assert_int_eq(fib_ini_read_text(I, "inline", "[run]\n\nmax_flips = -3", msg, sizeof msg),
                   FIB_ERANGE);
  ck_assert_str_eq(msg, "inline:3: run.max_flips = -3: must be >= 0");
}
END_TEST

/* ---- extra sections (fibflow-sweep's [sweep]) ------------------------------ */

static int n_sweep, sweep_line;
static char sweep_key[64], sweep_value[64];
static int on_sweep(void *ctx, const char *section, const char *name, const char *value,
                    const char *source, int line, char *why, size_t len) {
  (void)ctx;
  (void)source;
  ck_assert_str_eq(section, "sweep");
  if (strcmp(name, "bad") == 0) {
    snprintf(why, len, "not a sweep key");
    return FIB_EKEY;
  }
  n_sweep++;
  sweep_line = line;
  snprintf(sweep_key, sizeof sweep_key, "%s", name);
  snprintf(sweep_value, sizeof sweep_value, "%s", value);
  return FIB_SUCCESS;
}

START_TEST(test_extra_section) {
  static const char text[] = "[fiber]\nN = 10\n[sweep]\nfiber.A = 0.25, 0.5, 1\n";
  /* Without registration [sweep] is an unknown section... */
  ck_assert_int_eq(read_file(text), FIB_EKEY);
  assert_at(4, "sweep.fiber.A = \"0.25, 0.5, 1\": unknown section [sweep]");
  /* ...with it the handler gets the keys, and their lines. */
  fib_ini_free(I);
  I = fib_ini_alloc();
  n_sweep = 0;
  ck_assert_int_eq(fib_ini_allow_section(I, "sweep", on_sweep, NULL), FIB_SUCCESS);
  ck_assert_int_eq(read_file(text), FIB_SUCCESS);
  ck_assert_int_eq(n_sweep, 1);
  ck_assert_int_eq(sweep_line, 4);
  ck_assert_str_eq(sweep_key, "fiber.A");
  ck_assert_str_eq(sweep_value, "0.25, 0.5, 1");
  ck_assert_double_eq(fib_ini_scene(I)->fiber[0].A_bend, 0.5); /* untouched */
  /* Its errors are placed like any other. */
  fib_ini_free(I);
  I = fib_ini_alloc();
  fib_ini_allow_section(I, "sweep", on_sweep, NULL);
  ck_assert_int_eq(read_file("[sweep]\nfiber.N = 5, 6\nbad = 1\n"), FIB_EKEY);
  assert_at(3, "sweep.bad = 1: not a sweep key");
  fib_ini_free(I);
  I = fib_ini_alloc();
  fib_ini_allow_section(I, "sweep", on_sweep, NULL);
  ck_assert_int_eq(read_file("[sweep]\nfiber.N = 5, 6\nfiber.N = 7\n"), FIB_EKEY);
  assert_at(3, "sweep.fiber.N = \"7\": given twice in this file (lines 2 and 3)");
}
END_TEST

/* fib_scene_read_ini: the oracle is the same keys set one by one through
 * fib_scene_set and fib_scene_validate; errors keep the reader's FILE:LINE form. */
START_TEST(test_read_ini_one_call) {
  write_file("[fiber]\nN = 12\nz0 = 7.5\n[model]\nrung = rpy\n");
  int st = -1;
  fib_scene *s = fib_scene_read_ini(path, &st, msg, sizeof msg);
  ck_assert_msg(s != NULL, "%s", msg);
  ck_assert_int_eq(st, FIB_SUCCESS);
  fib_scene *t = fib_scene_alloc();
  char bad[64];
  ck_assert_int_eq(fib_scene_set(t, "fiber.N", "12", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(t, "fiber.z0", "7.5", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(t, "model.rung", "rpy", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_validate(t, bad, sizeof bad, msg, sizeof msg), FIB_SUCCESS);
  size_t n = fib_scene_value_count(s);
  ck_assert_uint_eq(n, fib_scene_value_count(t));
  for (size_t i = 0; i < n; i++) {
    fib_scene_value a, b;
    ck_assert_int_eq(fib_scene_value_at(s, i, &a), FIB_SUCCESS);
    ck_assert_int_eq(fib_scene_value_at(t, i, &b), FIB_SUCCESS);
    ck_assert_str_eq(a.key, b.key);
    if (a.kind == FIB_VALUE_INT) ck_assert_int_eq(a.i, b.i);
    else if (a.kind == FIB_VALUE_REAL) ck_assert_msg(a.x == b.x || (a.x != a.x && b.x != b.x), "%s", a.key);
    else ck_assert_str_eq(a.s, b.s);
  }
  ck_assert_str_eq(s->rung_resolved, "rpy");
  fib_scene_free(t);
  fib_scene_free(s);
  /* A bad value, and a cross-key error, at their lines. */
  write_file("[fiber]\nN = 12\nA = soft\n");
  ck_assert_ptr_null(fib_scene_read_ini(path, &st, msg, sizeof msg));
  ck_assert_int_eq(st, FIB_EVALUE);
  assert_at(3, "fiber.A = \"soft\": not a number");
  write_file("[fiber]\nN = 20\n\nz0 = 0.2\n");
  ck_assert_ptr_null(fib_scene_read_ini(path, &st, msg, sizeof msg));
  ck_assert_int_eq(st, FIB_EGEOMETRY);
  assert_at(4, "fiber.z0 = 0.2: bead 1 of fiber 1");
  unlink(path);
  ck_assert_ptr_null(fib_scene_read_ini(path, &st, msg, sizeof msg));
  ck_assert_int_eq(st, FIB_EIO);
  ck_assert_ptr_null(fib_scene_read_ini(NULL, &st, msg, sizeof msg));
  ck_assert_int_eq(st, FIB_EINVAL);
}
END_TEST

START_TEST(test_read_ini_text_one_call) {
  int st = -1;
  fib_scene *s = fib_scene_read_ini_text("inline", "[run]\nt_end = 42\n", &st, msg, sizeof msg);
  ck_assert_msg(s != NULL, "%s", msg);
  ck_assert_double_eq(s->t_end, 42);
  fib_scene_free(s);
  ck_assert_ptr_null(fib_scene_read_ini_text("inline", "[run]\nbogus = 1\n", &st, msg, sizeof msg));
  ck_assert_int_eq(st, FIB_EKEY);
  ck_assert_msg(strncmp(msg, "inline:2: ", 10) == 0, "%s", msg);
  ck_assert_ptr_null(fib_scene_read_ini_text("inline", NULL, &st, msg, sizeof msg));
  ck_assert_int_eq(st, FIB_EINVAL);
}
END_TEST

static Suite *fib_ini_suite(void) {
  Suite *s = suite_create("fib_ini");
  TCase *tc = tcase_create("file");
  tcase_add_checked_fixture(tc, setup, teardown);
  tcase_add_test(tc, test_good_file);
  tcase_add_test(tc, test_error_line);
  tcase_add_test(tc, test_unknown_section);
  tcase_add_test(tc, test_unknown_key);
  tcase_add_test(tc, test_out_of_range_and_word);
  tcase_add_test(tc, test_duplicate);
  tcase_add_test(tc, test_same_name_other_fiber);
  tcase_add_test(tc, test_indentation);
  tcase_add_test(tc, test_crlf_bom_section_blanks);
  tcase_add_test(tc, test_syntax_errors);
  tcase_add_test(tc, test_outside_section);
  tcase_add_test(tc, test_long_line);
  tcase_add_test(tc, test_hash_hint);
  tcase_add_test(tc, test_missing_and_binary);
  tcase_add_test(tc, test_empty_file);
  tcase_add_test(tc, test_read_text);
  tcase_add_test(tc, test_extra_section);
  suite_add_tcase(s, tc);

  TCase *ts = tcase_create("set");
  tcase_add_checked_fixture(ts, setup, teardown);
  tcase_add_test(ts, test_set_overrides);
  tcase_add_loop_test(ts, test_set_errors, 0, (int)(sizeof bad_sets / sizeof bad_sets[0]));
  tcase_add_test(ts, test_option_error);
  suite_add_tcase(s, ts);

  TCase *tv = tcase_create("validate");
  tcase_add_checked_fixture(tv, setup, teardown);
  tcase_add_test(tv, test_validate_names_line);
  tcase_add_test(tv, test_validate_names_fiber2_line);
  tcase_add_test(tv, test_validate_inherited);
  tcase_add_test(tv, test_validate_partner_key);
  tcase_add_test(tv, test_validate_set);
  tcase_add_test(tv, test_validate_gap);
  tcase_add_test(tv, test_report_default);
  tcase_add_test(tv, test_read_ini_one_call);
  tcase_add_test(tv, test_read_ini_text_one_call);
  suite_add_tcase(s, tv);
  return s;
}

FIB_CHECK_MAIN(fib_ini_suite)
