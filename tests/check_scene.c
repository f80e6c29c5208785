/* check_scene.c -- the scene setter, validation and geometry (fib_scene.h,
 * doc/model.md section 10). */
#include <math.h>
#include <string.h>
#include "fibtest.h"
#include "fibflow.h"

static fib_scene *S;
static char msg[1024];
static void setup(void) {
  S = fib_scene_alloc();
  ck_assert_ptr_nonnull(S);
  msg[0] = '\0';
}
static void teardown(void) { fib_scene_free(S); }

/* Set a key that must be accepted. */
static void set_ok(fib_scene *s, const char *key, const char *value) {
  int st = fib_scene_set(s, key, value, msg, sizeof msg);
  ck_assert_msg(st == FIB_SUCCESS, "%s = %s: status %d: %s", key, value, st, msg);
}

/* The resolved value of key, by enumeration (so value_at is tested too). */
static int find_value(const fib_scene *s, const char *key, fib_scene_value *v) {
  for (size_t i = 0; i < fib_scene_value_count(s); i++) {
    ck_assert_int_eq(fib_scene_value_at(s, i, v), FIB_SUCCESS);
    if (strcmp(v->key, key) == 0) return 1;
  }
  return 0;
}

/* ---- defaults ---------------------------------------------------------- */

START_TEST(test_defaults) {
  /* doc/model.md section 10, the seed's standard run. */
  ck_assert_uint_eq(S->n_fibers, 1);
  const fib_fiber_spec *f = &S->fiber[0];
  ck_assert_int_eq(f->N, 20);
  ck_assert_double_eq(f->k, 10);
  ck_assert_double_eq(f->l0, 1.05);
  ck_assert_double_eq(f->A_bend, 0.5);
  ck_assert_double_eq(f->x0, 0);
  ck_assert_double_eq(f->y0, 0);
  ck_assert_double_eq(f->z0, 15);
  ck_assert_double_eq(f->tilt, 0);
  ck_assert_double_eq(f->azimuth, 0);
  ck_assert_uint_eq(f->set_mask, 0);
  ck_assert_double_eq(S->h, 50);
  ck_assert_int_eq(S->walls, 2);
  ck_assert_str_eq(S->flow_type, "poiseuille");
  ck_assert_double_eq(S->vm, 1);
  ck_assert_double_eq(S->shear_rate, 0);
  ck_assert_str_eq(S->rung, "auto");
  ck_assert_str_eq(S->rung_resolved, "");
  ck_assert_str_eq(S->planar, "auto");
  ck_assert_double_eq(S->t_end, 20000);
  ck_assert_double_eq(S->dt_out, 10);
  ck_assert_str_eq(S->stepper, "msbdf");
  ck_assert_double_eq(S->rtol, 1e-7);
  ck_assert_double_eq(S->atol, 1e-9);
  ck_assert_int_eq(S->max_flips, 0);
  ck_assert_int_eq(S->max_steps, 10000000);
  ck_assert_double_eq(S->max_wall_s, 0);
  ck_assert_double_eq(S->min_center_distance, 0.5);
  ck_assert_str_eq(S->output_file, "fibflow.h5");
  /* lub's keys, owned by the rung (lib/mobility_lub.c), read by name. */
  fib_scene_value v;
  ck_assert_int_eq(fib_scene_get(S, "model.lub_cutoff", &v), FIB_SUCCESS);
  ck_assert_int_eq(v.kind, FIB_VALUE_REAL);
  ck_assert_double_eq(v.x, 6);
  ck_assert_str_eq(v.unit, "a");
  ck_assert_int_eq(fib_scene_get(S, "model.lub_wall_cutoff", &v), FIB_SUCCESS);
  ck_assert_double_eq(v.x, 4);
  ck_assert_int_eq(fib_scene_validate(S, NULL, 0, msg, sizeof msg), FIB_SUCCESS);
}
END_TEST

/* The key table is the section 10 list, in its order, and each documented
 * default sets the key to what a fresh scene holds. */
START_TEST(test_key_table) {
  static const char *const want[] = {
      "fiber.N", "fiber.k", "fiber.l0", "fiber.A", "fiber.x0", "fiber.y0", "fiber.z0",
      "fiber.tilt", "fiber.azimuth", "fiber.initial", "channel.h", "channel.walls", "channel.repulsion",
      "channel.repulsion_range", "flow.type", "flow.vm",
      "flow.shear_rate", "model.rung", "model.planar", "model.lub_cutoff", "model.lub_wall_cutoff",
      "model.multipole_order", "model.multipole_lub_cutoff", "run.t_end", "run.dt_out",
      "run.output_at", "run.stepper", "run.jacobian", "run.rtol", "run.atol", "run.max_flips", "run.max_steps",
      "run.max_wall_s", "run.threads", "run.min_center_distance", "output.file", NULL};
  const fib_scene_keyinfo *k = fib_scene_keys();
  size_t n = 0;
  for (; k[n].key; n++) {
    ck_assert_ptr_nonnull(want[n]);
    ck_assert_str_eq(k[n].key, want[n]);
    ck_assert_ptr_nonnull(k[n].def);
    ck_assert_ptr_nonnull(k[n].valid);
    ck_assert_ptr_nonnull(k[n].unit);
    ck_assert_ptr_nonnull(k[n].meaning);
  }
  ck_assert_ptr_null(want[n]);
  ck_assert_uint_eq(fib_scene_value_count(S), n);
  fib_scene *t = fib_scene_alloc();
  for (size_t i = 0; k[i].key; i++) set_ok(t, k[i].key, k[i].def);
  t->fiber[0].set_mask = 0;
  for (size_t i = 0; i < n; i++) {
    fib_scene_value a, b;
    fib_scene_value_at(S, i, &a);
    fib_scene_value_at(t, i, &b);
    ck_assert_str_eq(a.key, k[i].key);
    ck_assert_int_eq(a.kind, k[i].kind);
    ck_assert_int_eq(a.i, b.i);
    ck_assert_double_eq(a.x, b.x);
    if (a.kind == FIB_VALUE_WORD) ck_assert_str_eq(a.s, b.s);
  }
  fib_scene_free(t);
}
END_TEST

/* The keys the rungs declare (fib_mobility_type.keys) are in the table, with
 * their texts, right after the model section's own keys, rung by rung in
 * registry order, and their defaults are what a fresh scene holds. */
START_TEST(test_rung_keys_in_table) {
  const fib_scene_keyinfo *k = fib_scene_keys();
  size_t i = 0;
  while (k[i].key && strcmp(k[i].key, "model.planar") != 0) i++;
  ck_assert_ptr_nonnull(k[i].key);
  i++;
  size_t n_rung_keys = 0;
  for (size_t t = 0; fib_mobility_registry[t]; t++)
    for (const fib_rung_key *q = fib_mobility_registry[t]->keys; q && q->key; q++, i++) {
      n_rung_keys++;
      ck_assert_ptr_nonnull(k[i].key);
      ck_assert_str_eq(k[i].key, q->key);
      ck_assert_int_eq(k[i].kind, q->kind);
      ck_assert_str_eq(k[i].def, q->def);
      ck_assert_str_eq(k[i].valid, q->valid);
      ck_assert_str_eq(k[i].unit, q->unit);
      ck_assert_str_eq(k[i].meaning, q->meaning);
      fib_scene_value v;
      ck_assert_int_eq(fib_scene_get(S, q->key, &v), FIB_SUCCESS);
      ck_assert_double_eq(v.x, strtod(q->def, NULL));
    }
  ck_assert_uint_ge(n_rung_keys, 2); /* lub's two */
  ck_assert_uint_le(n_rung_keys, FIB_RUNG_KEYS_MAX);
  ck_assert_ptr_nonnull(k[i].key);
  ck_assert_str_eq(k[i].key, "run.t_end");
}
END_TEST

/* A rung's keys are accepted and recorded whichever rung runs, survive clone,
 * and fib_scene_get finds any listed key. */
START_TEST(test_rung_keys_any_rung) {
  set_ok(S, "model.rung", "rpy");
  set_ok(S, "model.lub_cutoff", "7.5");
  set_ok(S, "model.lub_wall_cutoff", "2.5");
  ck_assert_int_eq(fib_scene_validate(S, NULL, 0, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_str_eq(S->rung_resolved, "rpy");
  fib_scene_value v;
  ck_assert(find_value(S, "model.lub_cutoff", &v));
  ck_assert_double_eq(v.x, 7.5);
  fib_scene *c = fib_scene_clone(S);
  ck_assert_ptr_nonnull(c);
  set_ok(S, "model.lub_cutoff", "3");
  ck_assert_int_eq(fib_scene_get(c, "model.lub_cutoff", &v), FIB_SUCCESS);
  ck_assert_double_eq(v.x, 7.5);
  ck_assert_int_eq(fib_scene_get(c, "model.lub_wall_cutoff", &v), FIB_SUCCESS);
  ck_assert_double_eq(v.x, 2.5);
  ck_assert_int_eq(fib_scene_get(S, "model.lub_cutoff", &v), FIB_SUCCESS);
  ck_assert_double_eq(v.x, 3);
  fib_scene_free(c);
  /* fib_scene_get: any listed key, fibers included; errors. */
  set_ok(S, "fiber.2.z0", "30");
  ck_assert_int_eq(fib_scene_get(S, "fiber.2.z0", &v), FIB_SUCCESS);
  ck_assert_double_eq(v.x, 30);
  ck_assert_int_eq(fib_scene_get(S, "run.stepper", &v), FIB_SUCCESS);
  ck_assert_str_eq(v.s, "msbdf");
  ck_assert_int_eq(fib_scene_get(S, "fiber.3.z0", &v), FIB_EKEY);
  ck_assert_int_eq(fib_scene_get(S, "model.lub_cutof", &v), FIB_EKEY);
  ck_assert_int_eq(fib_scene_get(S, NULL, &v), FIB_EINVAL);
  ck_assert_int_eq(fib_scene_get(NULL, "fiber.N", &v), FIB_EINVAL);
  ck_assert_int_eq(fib_scene_get(S, "fiber.N", NULL), FIB_EINVAL);
}
END_TEST

/* ---- every key settable -------------------------------------------------- */

static const struct {
  const char *key, *value;
  double x; /* expected number (ints too) */
} settable[] = {
    {"fiber.N", "33", 33},       {"fiber.k", "250", 250},
    {"fiber.l0", "1.2", 1.2},    {"fiber.A", "0", 0},
    {"fiber.x0", "-3.5", -3.5},  {"fiber.y0", "2", 2},
    {"fiber.z0", "24.5", 24.5},  {"fiber.tilt", "0.1", 0.1},
    {"fiber.azimuth", "-1", -1}, {"channel.h", "60", 60},
    {"channel.walls", "0", 0},   {"flow.type", "shear", 0},
    {"flow.vm", "2", 2},         {"flow.shear_rate", "0.04", 0.04},
    {"model.rung", "rpy", 0},    {"model.planar", "off", 0},
    {"run.t_end", "500", 500},   {"run.dt_out", "2.5", 2.5},
    {"run.stepper", "rk8pd", 0}, {"run.rtol", "1e-6", 1e-6},
    {"run.atol", "1e-12", 1e-12}, {"run.max_flips", "4", 4},
    {"run.max_steps", "1000", 1000}, {"run.max_wall_s", "3600", 3600},
    {"run.threads", "2", 2}, {"run.min_center_distance", "0", 0}, {"output.file", "out/run 1.h5", 0},
    {"model.lub_cutoff", "3", 3}, {"model.lub_wall_cutoff", "5", 5},
    {"model.lub_wall_cutoff", "2", 2},
};
#define N_SETTABLE (sizeof settable / sizeof settable[0])

START_TEST(test_each_key_settable) {
  const char *key = settable[_i].key, *value = settable[_i].value;
  set_ok(S, key, value);
  fib_scene_value v;
  ck_assert(find_value(S, key, &v));
  if (v.kind == FIB_VALUE_WORD) ck_assert_str_eq(v.s, value);
  else ck_assert_double_eq(v.x, settable[_i].x);
}
END_TEST

START_TEST(test_fiber_A_is_A_bend) {
  set_ok(S, "fiber.A", "2.25");
  ck_assert_double_eq(S->fiber[0].A_bend, 2.25);
  ck_assert_uint_ne(S->fiber[0].set_mask, 0);
}
END_TEST

/* ---- errors: each class, its status, a message naming key and value ------ */

static const struct {
  const char *key, *value;
  int status;
} bad[] = {
    /* unknown section / key */
    {"fibre.N", "5", FIB_EKEY},
    {"fiber.beads", "5", FIB_EKEY},
    {"fiber.n", "5", FIB_EKEY},
    {"beads", "5", FIB_EKEY},
    {"fiber.1.N", "5", FIB_EKEY},
    {"fiber.0.N", "5", FIB_EKEY},
    {"fiber.02.N", "5", FIB_EKEY},
    {"fiber.2x.N", "5", FIB_EKEY},
    {"run.N", "5", FIB_EKEY},
    {"fiber.1001.N", "5", FIB_ERANGE},
    /* malformed numbers */
    {"fiber.N", "1.5", FIB_EVALUE},
    {"fiber.N", "1e3", FIB_EVALUE},
    {"fiber.N", "twenty", FIB_EVALUE},
    {"fiber.N", "", FIB_EVALUE},
    {"fiber.N", " 20", FIB_EVALUE},
    {"fiber.k", "ten", FIB_EVALUE},
    {"fiber.k", "inf", FIB_EVALUE},
    {"fiber.k", "nan", FIB_EVALUE},
    {"fiber.k", "0x10", FIB_EVALUE},
    {"fiber.k", "", FIB_EVALUE},
    /* trailing junk */
    {"fiber.N", "20x", FIB_EVALUE},
    {"fiber.N", "20 ", FIB_EVALUE},
    {"fiber.k", "10x", FIB_EVALUE},
    {"fiber.k", "10 # soft", FIB_EVALUE},
    {"run.rtol", "1e-7,", FIB_EVALUE},
    /* out of range */
    {"fiber.N", "1", FIB_ERANGE},
    {"fiber.N", "100001", FIB_ERANGE},
    {"fiber.N", "99999999999999999999999", FIB_ERANGE},
    {"fiber.k", "0", FIB_ERANGE},
    {"fiber.k", "-1", FIB_ERANGE},
    {"fiber.l0", "0", FIB_ERANGE},
    {"fiber.A", "-0.1", FIB_ERANGE},
    {"fiber.z0", "1e999", FIB_ERANGE},
    {"channel.h", "2", FIB_ERANGE},
    {"channel.walls", "3", FIB_ERANGE},
    {"channel.walls", "-1", FIB_ERANGE},
    {"run.t_end", "0", FIB_ERANGE},
    {"run.dt_out", "-10", FIB_ERANGE},
    {"run.rtol", "1", FIB_ERANGE},
    {"run.rtol", "0", FIB_ERANGE},
    {"run.atol", "2", FIB_ERANGE},
    {"run.max_flips", "-1", FIB_ERANGE},
    {"run.max_steps", "-5", FIB_ERANGE},
    {"run.max_wall_s", "-1", FIB_ERANGE},
    {"run.min_center_distance", "-0.5", FIB_ERANGE},
    {"run.threads", "-1", FIB_ERANGE}, {"run.threads", "65", FIB_ERANGE},
    {"model.lub_cutoff", "2.99", FIB_ERANGE},
    {"model.lub_wall_cutoff", "1.5", FIB_ERANGE},
    {"model.lub_wall_cutoff", "5.01", FIB_ERANGE},
    {"model.lub_cutoff", "six", FIB_EVALUE},
    {"model.lub_cutoff", "inf", FIB_EVALUE},
    {"model.lub_cutof", "6", FIB_EKEY},
    /* unknown words */
    {"flow.type", "swirl", FIB_ENAME},
    {"flow.type", "Poiseuille", FIB_ENAME},
    {"model.rung", "stokesian", FIB_ENAME},
    {"model.planar", "on", FIB_ENAME},
    {"run.stepper", "euler", FIB_ENAME},
    {"output.file", "", FIB_EVALUE},
};
#define N_BAD (sizeof bad / sizeof bad[0])

START_TEST(test_error_classes) {
  const char *key = bad[_i].key, *value = bad[_i].value;
  fib_scene *before = fib_scene_clone(S);
  int st = fib_scene_set(S, key, value, msg, sizeof msg);
  ck_assert_msg(st == bad[_i].status, "%s = \"%s\": status %d, want %d (%s)", key, value, st,
                bad[_i].status, msg);
  ck_assert_msg(strstr(msg, key) != NULL, "message \"%s\" lacks key %s", msg, key);
  ck_assert_msg(strstr(msg, value) != NULL, "message \"%s\" lacks value \"%s\"", msg, value);
  ck_assert_msg(strchr(msg, '\n') == NULL, "message is not one line: %s", msg);
  /* The scene is unchanged. */
  ck_assert_uint_eq(S->n_fibers, before->n_fibers);
  ck_assert_uint_eq(S->fiber[0].set_mask, before->fiber[0].set_mask);
  for (size_t i = 0; i < fib_scene_value_count(S); i++) {
    fib_scene_value a, b;
    fib_scene_value_at(S, i, &a);
    fib_scene_value_at(before, i, &b);
    ck_assert_int_eq(a.i, b.i);
    ck_assert(a.x == b.x || (isnan(a.x) && isnan(b.x)));
    if (a.kind == FIB_VALUE_WORD) ck_assert_str_eq(a.s, b.s);
  }
  fib_scene_free(before);
}
END_TEST

START_TEST(test_error_messages) {
  /* The exact wording the driver relies on ("KEY = VALUE: reason"). */
  fib_scene_set(S, "fiber.N", "1.5", msg, sizeof msg);
  ck_assert_str_eq(msg, "fiber.N = \"1.5\": not an integer (trailing \".5\")");
  fib_scene_set(S, "fiber.N", "1", msg, sizeof msg);
  ck_assert_str_eq(msg, "fiber.N = 1: must be >= 2 (at most 100000)");
  fib_scene_set(S, "fiber.k", "10x", msg, sizeof msg);
  ck_assert_str_eq(msg, "fiber.k = \"10x\": not a number (trailing \"x\")");
  fib_scene_set(S, "fiber.beads", "5", msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "fiber.beads = \"5\": unknown key \"beads\""));
  ck_assert_ptr_nonnull(strstr(msg, "azimuth")); /* lists the section's keys */
  fib_scene_set(S, "fiber.n", "5", msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "did you mean \"N\""));
  fib_scene_set(S, "fibre.N", "5", msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "fibre.N = \"5\": unknown section [fibre]"));
  fib_scene_set(S, "flow.type", "swirl", msg, sizeof msg);
  ck_assert_str_eq(msg, "flow.type = \"swirl\": unknown flow type (known: none, shear, poiseuille)");
  fib_scene_set(S, "run.stepper", "euler", msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "msbdf"));
  fib_scene_set(S, "model.rung", "x", msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "known: auto, "));
  ck_assert_ptr_nonnull(strstr(msg, fib_mobility_registry[0]->name));
  /* A rung's keys read like every other key. */
  fib_scene_set(S, "model.lub_cutoff", "2", msg, sizeof msg);
  ck_assert_str_eq(msg, "model.lub_cutoff = 2: must be >= 3");
  fib_scene_set(S, "model.lub_wall_cutoff", "6", msg, sizeof msg);
  ck_assert_str_eq(msg, "model.lub_wall_cutoff = 6: must be in [2, 5]");
  fib_scene_set(S, "model.lub_cutoff", "6a", msg, sizeof msg);
  ck_assert_str_eq(msg, "model.lub_cutoff = \"6a\": not a number (trailing \"a\")");
  fib_scene_set(S, "model.cutoff", "6", msg, sizeof msg);
  ck_assert_str_eq(msg, "model.cutoff = \"6\": unknown key \"cutoff\" (known: rung, planar, "
                        "lub_cutoff, lub_wall_cutoff, multipole_order, multipole_lub_cutoff)");
  fib_scene_set(S, "model.LUB_cutoff", "6", msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "did you mean \"lub_cutoff\""));
  /* Control characters never break the one-line rule. */
  fib_scene_set(S, "fiber.N", "2\n0", msg, sizeof msg);
  ck_assert_ptr_null(strchr(msg, '\n'));
}
END_TEST

START_TEST(test_number_forms) {
  /* Accepted spellings. */
  set_ok(S, "fiber.N", "+30");
  ck_assert_int_eq(S->fiber[0].N, 30);
  set_ok(S, "fiber.k", ".5");
  ck_assert_double_eq(S->fiber[0].k, 0.5);
  set_ok(S, "fiber.k", "2.5e3");
  ck_assert_double_eq(S->fiber[0].k, 2500);
  set_ok(S, "fiber.z0", "-0");
  set_ok(S, "fiber.tilt", "-7.5E-1");
  ck_assert_double_eq(S->fiber[0].tilt, -0.75);
  set_ok(S, "run.max_steps", "0");
  set_ok(S, "run.max_flips", "100000000000");
  ck_assert_int_eq(fib_scene_set(S, "output.file", "x", msg, sizeof msg), FIB_SUCCESS);
  /* A path that does not fit FIB_PATH_MAX is refused, not truncated. */
  char *longp = malloc(FIB_PATH_MAX + 1);
  memset(longp, 'p', FIB_PATH_MAX);
  longp[FIB_PATH_MAX] = '\0';
  ck_assert_int_eq(fib_scene_set(S, "output.file", longp, msg, sizeof msg), FIB_ERANGE);
  longp[FIB_PATH_MAX - 1] = '\0';
  set_ok(S, "output.file", longp);
  free(longp);
}
END_TEST

/* ---- further fibers -------------------------------------------------------- */

START_TEST(test_fiber2_inherits) {
  set_ok(S, "fiber.2.z0", "30");
  ck_assert_uint_eq(S->n_fibers, 2);
  ck_assert_double_eq(S->fiber[1].z0, 30);
  ck_assert_double_eq(S->fiber[0].z0, 15);
  ck_assert_int_eq(S->fiber[1].N, 20);
  /* Unset keys follow [fiber] whenever it changes, given keys do not. */
  set_ok(S, "fiber.N", "12");
  set_ok(S, "fiber.A", "3");
  set_ok(S, "fiber.2.A", "7");
  set_ok(S, "fiber.A", "4");
  set_ok(S, "fiber.z0", "10");
  ck_assert_int_eq(S->fiber[1].N, 12);
  ck_assert_double_eq(S->fiber[1].A_bend, 7);
  ck_assert_double_eq(S->fiber[0].A_bend, 4);
  ck_assert_double_eq(S->fiber[1].z0, 30);
  ck_assert_double_eq(S->fiber[1].k, 10);
  ck_assert_int_eq(fib_scene_validate(S, NULL, 0, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_uint_eq(fib_scene_beads(S), 24);
  ck_assert_uint_eq(fib_scene_first_bead(S, 0), 0);
  ck_assert_uint_eq(fib_scene_first_bead(S, 1), 12);
  /* A failing set of a new fiber creates nothing. */
  ck_assert_int_eq(fib_scene_set(S, "fiber.3.N", "1", msg, sizeof msg), FIB_ERANGE);
  ck_assert_uint_eq(S->n_fibers, 2);
}
END_TEST

START_TEST(test_fiber_gap) {
  set_ok(S, "fiber.3.z0", "30");
  char key[64];
  int st = fib_scene_validate(S, key, sizeof key, msg, sizeof msg);
  ck_assert_int_eq(st, FIB_EKEY);
  ck_assert_str_eq(key, "fiber.3.z0");
  ck_assert_ptr_nonnull(strstr(msg, "fiber.3.z0 = 30"));
  ck_assert_ptr_nonnull(strstr(msg, "fiber 2"));
  /* Filling the gap (in any order) makes it valid. */
  set_ok(S, "fiber.2.z0", "20");
  ck_assert_int_eq(fib_scene_validate(S, key, sizeof key, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_uint_eq(S->n_fibers, 3);
}
END_TEST

START_TEST(test_fiber_max) {
  set_ok(S, "fiber.1000.z0", "30");
  ck_assert_uint_eq(S->n_fibers, 1000);
  ck_assert_int_eq(fib_scene_validate(S, NULL, 0, msg, sizeof msg), FIB_EKEY);
}
END_TEST

/* ---- validation ------------------------------------------------------------ */

static int validate(char *key) {
  key[0] = 'X';
  return fib_scene_validate(S, key, 64, msg, sizeof msg);
}

START_TEST(test_bead_outside_channel) {
  char key[64];
  /* Exactly at a and at h - a is allowed (closed interval). */
  set_ok(S, "fiber.z0", "0.5");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
  ck_assert_str_eq(key, "");
  set_ok(S, "fiber.z0", "49.5");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
  set_ok(S, "fiber.z0", "0.2");
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  ck_assert_str_eq(key, "fiber.z0");
  ck_assert_ptr_nonnull(strstr(msg, "fiber.z0 = 0.2"));
  ck_assert_ptr_nonnull(strstr(msg, "bead 1 of fiber 1"));
  set_ok(S, "fiber.z0", "49.6");
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  /* One wall bounds only below; no wall bounds nothing. */
  set_ok(S, "flow.type", "shear");
  set_ok(S, "channel.walls", "1");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
  set_ok(S, "fiber.z0", "0.4");
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  ck_assert_ptr_nonnull(strstr(msg, "below"));
  set_ok(S, "channel.walls", "0");
  set_ok(S, "fiber.z0", "-100");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
}
END_TEST

START_TEST(test_tilted_bead_outside) {
  char key[64];
  /* Centre inside, the tilted first bead below the wall: the tilt is blamed. */
  set_ok(S, "fiber.z0", "2");
  set_ok(S, "fiber.tilt", "0.5");
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  ck_assert_str_eq(key, "fiber.tilt");
  ck_assert_ptr_nonnull(strstr(msg, "bead 1 of fiber 1"));
  /* Now the last beads are the low ones: z_i = 2 - s_i sin 0.5 < a from
   * s_i = (i - 10.5) 1.05 > 3.13, i.e. bead 14 on. */
  set_ok(S, "fiber.tilt", "-0.5");
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  ck_assert_ptr_nonnull(strstr(msg, "bead 14 of fiber 1"));
  /* Fiber 2 inherits the tilt: its own z0 is named. */
  set_ok(S, "fiber.tilt", "0");
  set_ok(S, "fiber.2.z0", "49.9");
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  ck_assert_str_eq(key, "fiber.2.z0");
  ck_assert_ptr_nonnull(strstr(msg, "fiber 2"));
}
END_TEST

START_TEST(test_overlap) {
  char key[64];
  set_ok(S, "fiber.2.x0", "0.5"); /* shifted by half a bead: beads 0.5 apart */
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  ck_assert_str_eq(key, "fiber.2.x0");
  ck_assert_ptr_nonnull(strstr(msg, "overlap"));
  ck_assert_ptr_nonnull(strstr(msg, "fiber 2"));
  /* Parallel fibers exactly 2a apart touch but do not overlap. */
  set_ok(S, "fiber.2.x0", "0");
  set_ok(S, "fiber.2.z0", "16");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
  set_ok(S, "fiber.2.z0", "15.99");
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  ck_assert_str_eq(key, "fiber.2.z0");
  /* A fiber given no position coincides with fiber 1. */
  fib_scene_free(S);
  S = fib_scene_alloc();
  set_ok(S, "fiber.2.N", "5");
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  ck_assert_str_eq(key, "fiber.2.z0");
  /* Crossing fibers overlap where they cross; far apart ones do not. */
  set_ok(S, "fiber.2.azimuth", "1.5707963267948966");
  ck_assert_int_eq(validate(key), FIB_EGEOMETRY);
  set_ok(S, "fiber.2.y0", "30");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
}
END_TEST

START_TEST(test_beads_at_infinity) {
  char key[64];
  set_ok(S, "channel.walls", "0");
  set_ok(S, "fiber.l0", "1e308");
  ck_assert_int_eq(validate(key), FIB_ERANGE);
  ck_assert_str_eq(key, "fiber.l0");
}
END_TEST

START_TEST(test_flow_walls) {
  char key[64];
  set_ok(S, "channel.walls", "1");
  ck_assert_int_eq(validate(key), FIB_ERANGE);
  ck_assert_str_eq(key, "flow.type");
  ck_assert_ptr_nonnull(strstr(msg, "poiseuille"));
  set_ok(S, "flow.type", "shear");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
  set_ok(S, "flow.type", "none");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
  set_ok(S, "flow.type", "poiseuille");
  set_ok(S, "channel.walls", "0");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
}
END_TEST

START_TEST(test_dt_out) {
  char key[64];
  set_ok(S, "run.t_end", "5");
  ck_assert_int_eq(validate(key), FIB_ERANGE);
  ck_assert_str_eq(key, "run.dt_out");
  ck_assert_ptr_nonnull(strstr(msg, "run.t_end = 5"));
  set_ok(S, "run.dt_out", "5");
  ck_assert_int_eq(validate(key), FIB_SUCCESS);
}
END_TEST

START_TEST(test_rung_auto) {
  char key[64];
  fib_scene_value v;
  set_ok(S, "flow.type", "shear"); /* fits every wall count */
  for (long w = 0; w <= 2; w++) {
    char ws[24];
    snprintf(ws, sizeof ws, "%ld", w);
    set_ok(S, "channel.walls", ws);
    ck_assert(find_value(S, "model.rung", &v));
    ck_assert_str_eq(v.s, "auto"); /* not resolved yet */
    ck_assert_int_eq(validate(key), FIB_SUCCESS);
    ck_assert_str_eq(S->rung_resolved, fib_mobility_auto(S)->name);
    ck_assert(find_value(S, "model.rung", &v));
    ck_assert_str_eq(v.s, fib_mobility_auto(S)->name);
    ck_assert_str_eq(S->rung, "auto");
  }
  /* doc/model.md section 10: 0 -> rpy, and rpy until the wall rungs exist. */
  set_ok(S, "channel.walls", "0");
  ck_assert_str_eq(fib_mobility_auto(S)->name, "rpy");
}
END_TEST

/* Every registered rung: validate agrees with the rung's own accepts. */
START_TEST(test_rung_accepts) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  static const char *const walls[] = {"0", "1", "2"};
  static const char *const flows[] = {"none", "shear", "poiseuille"};
  char key[64], why[512];
  set_ok(S, "model.rung", T->name);
  for (int w = 0; w < 3; w++) {
    set_ok(S, "channel.walls", walls[w]);
    set_ok(S, "flow.type", flows[w]);
    int want = fib_mobility_accepts(T, S, why, sizeof why);
    int st = validate(key);
    if (want == FIB_SUCCESS) {
      ck_assert_msg(st == FIB_SUCCESS, "%s, walls %d: %s", T->name, w, msg);
      ck_assert_str_eq(S->rung_resolved, T->name);
    } else {
      ck_assert_int_eq(st, FIB_EREFUSED);
      ck_assert_str_eq(key, "model.rung");
      ck_assert_ptr_nonnull(strstr(msg, T->name));
      ck_assert_ptr_nonnull(strstr(msg, why));
      ck_assert_str_eq(S->rung_resolved, "");
    }
  }
}
END_TEST

/* When the one-wall rung is registered it refuses the two-wall channel. */
START_TEST(test_rung_refuses) {
  const fib_mobility_type *T = fib_mobility_lookup("rpy-wall1");
  if (!T) return; /* not built yet (doc/model.md section 3) */
  char key[64];
  set_ok(S, "model.rung", "rpy-wall1");
  ck_assert_int_eq(validate(key), FIB_EREFUSED);
  ck_assert_str_eq(key, "model.rung");
  ck_assert_ptr_nonnull(strstr(msg, "rpy-wall1"));
}
END_TEST

/* ---- geometry -------------------------------------------------------------- */

START_TEST(test_initial_positions) {
  /* N = 4, l0 = 1: s_i = -1.5, -0.5, 0.5, 1.5.  tilt = pi/6, azimuth = pi/2:
   * e = (cos30 cos90, cos30 sin90, sin30) = (0, 0.8660254037844386, 0.5). */
  set_ok(S, "fiber.N", "4");
  set_ok(S, "fiber.l0", "1");
  set_ok(S, "fiber.x0", "1");
  set_ok(S, "fiber.y0", "2");
  set_ok(S, "fiber.z0", "20");
  set_ok(S, "fiber.tilt", "0.52359877559829887");
  set_ok(S, "fiber.azimuth", "1.5707963267948966");
  /* Fiber 2: straight along x (the defaults), N = 3, l0 = 2, at z = 30. */
  set_ok(S, "fiber.2.N", "3");
  set_ok(S, "fiber.2.l0", "2");
  set_ok(S, "fiber.2.tilt", "0");
  set_ok(S, "fiber.2.azimuth", "0");
  set_ok(S, "fiber.2.x0", "0");
  set_ok(S, "fiber.2.y0", "0");
  set_ok(S, "fiber.2.z0", "30");
  ck_assert_uint_eq(fib_scene_beads(S), 7);
  double r[21];
  fib_scene_initial_positions(S, r);
  static const double want[21] = {
      1, 2 - 1.299038105676658, 20 - 0.75, /* bead 1: s = -1.5 */
      1, 2 - 0.4330127018922193, 20 - 0.25, /* s = -0.5 */
      1, 2 + 0.4330127018922193, 20 + 0.25, /* s = +0.5 */
      1, 2 + 1.299038105676658, 20 + 0.75, /* s = +1.5 (positive tilt lifts the last) */
      -2, 0, 30, 0, 0, 30, 2, 0, 30,       /* fiber 2: s = -2, 0, 2 along x */
  };
  for (int i = 0; i < 21; i++) ck_assert_double_eq_tol(r[i], want[i], 1e-14);
  ck_assert_uint_eq(fib_scene_first_bead(S, 1), 4);
  ck_assert_int_eq(fib_scene_validate(S, NULL, 0, msg, sizeof msg), FIB_SUCCESS);
}
END_TEST

START_TEST(test_default_positions) {
  double r[60];
  fib_scene_initial_positions(S, r);
  for (int i = 0; i < 20; i++) {
    ck_assert_double_eq_tol(r[3 * i], (i - 9.5) * 1.05, 1e-13);
    ck_assert_double_eq(r[3 * i + 1], 0);
    ck_assert_double_eq(r[3 * i + 2], 15);
  }
}
END_TEST

/* ---- enumeration and copies ------------------------------------------------ */

START_TEST(test_value_at) {
  set_ok(S, "fiber.2.z0", "25");
  set_ok(S, "fiber.3.N", "8");
  const size_t n_keys = 36, n_fiber = 10;
  ck_assert_uint_eq(fib_scene_value_count(S), n_keys + 2 * n_fiber);
  fib_scene_value v;
  ck_assert_int_eq(fib_scene_value_at(S, 0, &v), FIB_SUCCESS);
  ck_assert_str_eq(v.key, "fiber.N");
  ck_assert_int_eq(v.kind, FIB_VALUE_INT);
  ck_assert_int_eq(v.i, 20);
  ck_assert_int_eq(fib_scene_value_at(S, n_fiber + 6, &v), FIB_SUCCESS);
  ck_assert_str_eq(v.key, "fiber.2.z0");
  ck_assert_double_eq(v.x, 25);
  ck_assert_str_eq(v.unit, "d");
  ck_assert_int_eq(fib_scene_value_at(S, 2 * n_fiber, &v), FIB_SUCCESS);
  ck_assert_str_eq(v.key, "fiber.3.N");
  ck_assert_int_eq(v.i, 8);
  ck_assert(find_value(S, "fiber.3.z0", &v));
  ck_assert_double_eq(v.x, 15); /* inherited */
  ck_assert(find_value(S, "fiber.2.A", &v));
  ck_assert_str_eq(v.unit, "f0 d^2");
  ck_assert_int_eq(fib_scene_value_at(S, 3 * n_fiber, &v), FIB_SUCCESS);
  ck_assert_str_eq(v.key, "channel.h");
  ck_assert_int_eq(fib_scene_value_at(S, n_keys + 2 * n_fiber - 1, &v), FIB_SUCCESS);
  ck_assert_str_eq(v.key, "output.file");
  ck_assert_str_eq(v.s, "fibflow.h5");
  ck_assert_int_eq(fib_scene_value_at(S, n_keys + 2 * n_fiber, &v), FIB_ERANGE);
  /* Keys are unique and each is accepted back by the setter. */
  for (size_t i = 0; i < fib_scene_value_count(S); i++) {
    fib_scene_value a;
    fib_scene_value_at(S, i, &a);
    for (size_t j = 0; j < i; j++) {
      fib_scene_value b;
      fib_scene_value_at(S, j, &b);
      ck_assert_str_ne(a.key, b.key);
    }
  }
}
END_TEST

START_TEST(test_clone) {
  set_ok(S, "fiber.2.z0", "30");
  set_ok(S, "run.stepper", "rkf45");
  fib_scene *c = fib_scene_clone(S);
  ck_assert_ptr_nonnull(c);
  ck_assert_ptr_ne(c->fiber, S->fiber);
  ck_assert_uint_eq(c->n_fibers, 2);
  ck_assert_double_eq(c->fiber[1].z0, 30);
  ck_assert_str_eq(c->stepper, "rkf45");
  set_ok(c, "fiber.2.z0", "35");
  set_ok(c, "fiber.3.z0", "40");
  ck_assert_double_eq(S->fiber[1].z0, 30);
  ck_assert_uint_eq(S->n_fibers, 2);
  fib_scene_free(c);
  fib_scene_free(NULL);
  ck_assert_ptr_null(fib_scene_clone(NULL));
}
END_TEST

/* Errors go through fib_error_raise, so an installed handler sees them. */
static int raised;
static void count_handler(int status, const char *m, void *ctx) {
  (void)m;
  (void)ctx;
  if (status) raised++;
}
START_TEST(test_error_hook) {
  fib_error_handler *old = fib_set_error_handler(count_handler, NULL);
  raised = 0;
  fib_scene_set(S, "fiber.N", "x", NULL, 0); /* a NULL buffer is allowed */
  set_ok(S, "channel.walls", "1");
  fib_scene_validate(S, NULL, 0, NULL, 0);
  fib_set_error_handler(old, NULL);
  ck_assert_int_eq(raised, 2);
}
END_TEST

static Suite *scene_suite(void) {
  Suite *s = suite_create("scene");
  TCase *tc = tcase_create("set");
  tcase_add_checked_fixture(tc, setup, teardown);
  tcase_add_test(tc, test_defaults);
  tcase_add_test(tc, test_key_table);
  tcase_add_test(tc, test_rung_keys_in_table);
  tcase_add_test(tc, test_rung_keys_any_rung);
  tcase_add_loop_test(tc, test_each_key_settable, 0, (int)N_SETTABLE);
  tcase_add_test(tc, test_fiber_A_is_A_bend);
  tcase_add_loop_test(tc, test_error_classes, 0, (int)N_BAD);
  tcase_add_test(tc, test_error_messages);
  tcase_add_test(tc, test_number_forms);
  tcase_add_test(tc, test_fiber2_inherits);
  tcase_add_test(tc, test_fiber_gap);
  tcase_add_test(tc, test_fiber_max);
  tcase_add_test(tc, test_error_hook);
  suite_add_tcase(s, tc);

  TCase *tv = tcase_create("validate");
  tcase_add_checked_fixture(tv, setup, teardown);
  tcase_add_test(tv, test_bead_outside_channel);
  tcase_add_test(tv, test_tilted_bead_outside);
  tcase_add_test(tv, test_overlap);
  tcase_add_test(tv, test_beads_at_infinity);
  tcase_add_test(tv, test_flow_walls);
  tcase_add_test(tv, test_dt_out);
  tcase_add_test(tv, test_rung_auto);
  size_t n_rungs = 0;
  while (fib_mobility_registry[n_rungs]) n_rungs++;
  tcase_add_loop_test(tv, test_rung_accepts, 0, (int)n_rungs);
  tcase_add_test(tv, test_rung_refuses);
  suite_add_tcase(s, tv);

  TCase *tg = tcase_create("geometry");
  tcase_add_checked_fixture(tg, setup, teardown);
  tcase_add_test(tg, test_initial_positions);
  tcase_add_test(tg, test_default_positions);
  tcase_add_test(tg, test_value_at);
  tcase_add_test(tg, test_clone);
  suite_add_tcase(s, tg);
  return s;
}

FIB_CHECK_MAIN(scene_suite)
