/* scene.c -- the scene: one validating key-based setter over a key table
 * (fib_scene.h, doc/model.md section 10).
 *
 * Every key is one row of SCENE_KEYS below: where its value lives (an offset
 * into fib_fiber_spec or fib_scene), its kind, its range, the words it accepts,
 * and the text shown by --help.  The keys a rung owns are rows too, taken from
 * its fib_mobility_type.keys (build_table), so a rung adds a key in its own
 * file.  fib_scene_set, the defaults, fib_scene_keys and fib_scene_value_at all
 * read that one table, so a key is added in one place and its documented
 * default is, by construction, the value a scene starts with.
 */
#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include "fib_scene.h"
#include "fib_flow.h"
#include "fib_mobility.h"
#include "fib_ode.h"
#include "fib_status.h"

/* Further fibers are numbered 2..FIBERS_MAX; a bound keeps a typo such as
 * fiber.2000000000.z0 from allocating gigabytes. */
#define FIBERS_MAX 1000
#define N_MAX 100000

/* Range flags of a numeric row (fib_scene.h): which of lo/hi apply, open or closed. */
#define R_GE FIB_RANGE_GE
#define R_GT FIB_RANGE_GT
#define R_LE FIB_RANGE_LE
#define R_LT FIB_RANGE_LT

/* The words a word-valued key accepts: `known` decides (through the module
 * that owns the names), `at` enumerates them for messages (NULL past the end). */
typedef struct word_set {
  const char *what; /* "flow type", ... */
  int (*known)(const char *w);
  const char *(*at)(size_t i);
} word_set;

static int flow_known(const char *w) { return fib_flow_lookup(w) != NULL; }
static const char *flow_at(size_t i) {
  return fib_flow_types[i] ? fib_flow_types[i]->name : NULL;
}
static int stepper_known(const char *w) { return fib_ode_stepper(w) != NULL; }
static const char *stepper_at(size_t i) { return fib_ode_stepper_names[i]; }
static int rung_known(const char *w) {
  return strcmp(w, "auto") == 0 || fib_mobility_lookup(w) != NULL;
}
static const char *rung_at(size_t i) {
  if (i == 0) return "auto";
  const fib_mobility_type *T = fib_mobility_registry[i - 1];
  return T ? T->name : NULL;
}
static const char *const planar_words[] = {"auto", "off", NULL};
static int planar_known(const char *w) {
  for (size_t i = 0; planar_words[i]; i++)
    if (strcmp(w, planar_words[i]) == 0) return 1;
  return 0;
}
static const char *planar_at(size_t i) { return planar_words[i]; }

static const char *const jacobian_words[] = {"frozen", "fd", NULL};
static int jacobian_known(const char *w) {
  for (size_t i = 0; jacobian_words[i]; i++)
    if (strcmp(w, jacobian_words[i]) == 0) return 1;
  return 0;
}
static const char *jacobian_at(size_t i) { return jacobian_words[i]; }

static const word_set FLOWS = {"flow type", flow_known, flow_at};
static const word_set STEPPERS = {"stepper", stepper_known, stepper_at};
static const word_set RUNGS = {"rung", rung_known, rung_at};
static const word_set PLANAR = {"planar mode", planar_known, planar_at};
static const char *const output_at_words[] = {"interpolate", "steps", NULL};
static int output_at_known(const char *w) {
  for (size_t i = 0; output_at_words[i]; i++)
    if (strcmp(w, output_at_words[i]) == 0) return 1;
  return 0;
}
static const char *output_at_at(size_t i) { return output_at_words[i]; }
static const word_set OUTPUT_AT = {"output mode", output_at_known, output_at_at};
static const word_set JACOBIANS = {"Jacobian", jacobian_known, jacobian_at};
#define PATH NULL /* a word without a list: any non-empty text */

/* The key table (doc/model.md section 10), in the order of the README's
 * scene-key table and of fibflow --help, which prints it.
 *   F(name, kind, field of fib_fiber_spec, range flags, lo, hi, default, valid, unit, meaning)
 *   S(section, name, kind, field of fib_scene, range flags, lo, hi, word set, ...)
 * Fiber rows come first: their position is the bit of fib_fiber_spec.set_mask.
 * `valid` reads after "must be" in range messages.  The rungs' keys join the
 * model section at run time (build_table). */
#define SCENE_KEYS(F, S)                                                                  \
  F("N", FIB_VALUE_INT, N, R_GE | R_LE, 2, N_MAX, "20", ">= 2 (at most 100000)", "1",      \
    "beads")                                                                              \
  F("k", FIB_VALUE_REAL, k, R_GT, 0, 0, "10", "> 0", "f0/d", "stretching constant")       \
  F("l0", FIB_VALUE_REAL, l0, R_GT, 0, 0, "1.05", "> 0", "d", "rest bond length")         \
  F("A", FIB_VALUE_REAL, A_bend, R_GE, 0, 0, "0.5", ">= 0", "f0 d^2", "bending stiffness") \
  F("x0", FIB_VALUE_REAL, x0, 0, 0, 0, "0", "finite", "d", "x of the initial centre")     \
  F("y0", FIB_VALUE_REAL, y0, 0, 0, 0, "0", "finite", "d", "y of the initial centre")     \
  F("z0", FIB_VALUE_REAL, z0, 0, 0, 0, "15", "finite; beads within [a, h - a] at walls",  \
    "d", "z of the initial centre")                                                       \
  F("tilt", FIB_VALUE_REAL, tilt, 0, 0, 0, "0", "finite", "rad",                          \
    "axis angle above x in the x-z plane (positive lifts the last bead)")                 \
  F("azimuth", FIB_VALUE_REAL, azimuth, 0, 0, 0, "0", "finite", "rad",                    \
    "rotation of the axis about z")                                                       \
  F("initial", FIB_VALUE_WORD, initial, 0, 0, 0, "none",                                   \
    "none or a readable file of fiber.N beads", "",                                        \
    "initial beads: none (the straight fiber of x0 ... azimuth), FILE.h5[:FRAME] (a frame of a fibflow output) or a text file of \"x y z\" lines") \
  S("channel", "h", FIB_VALUE_REAL, h, R_GT, 2, 0, NULL, "50", "> 2", "d",                \
    "channel width; walls at z = 0 and z = h")                                            \
  S("channel", "walls", FIB_VALUE_INT, walls, R_GE | R_LE, 0, 2, NULL, "2",               \
    "0, 1 or 2", "1", "0: none; 1: z = 0; 2: z = 0 and z = h")                            \
  S("channel", "repulsion", FIB_VALUE_REAL, repulsion, R_GE, 0, 0, NULL, "0", ">= 0",     \
    "f0", "bead-wall repulsion strength eps (0: off), see doc/model.md section 5") \
  S("channel", "repulsion_range", FIB_VALUE_REAL, repulsion_range, R_GT, 0, 0, NULL,      \
    "0.5", "> 0", "d", "gap below which the repulsion acts")                              \
  S("flow", "type", FIB_VALUE_WORD, flow_type, 0, 0, 0, &FLOWS, "poiseuille",             \
    "poiseuille, shear or none", "", "ambient flow (poiseuille needs walls = 2 or 0)")    \
  S("flow", "vm", FIB_VALUE_REAL, vm, 0, 0, 0, NULL, "1", "finite", "v_m",                \
    "maximum Poiseuille velocity")                                                        \
  S("flow", "shear_rate", FIB_VALUE_REAL, shear_rate, 0, 0, 0, NULL, "0", "finite",       \
    "v_m/d", "simple-shear rate")                                                         \
  S("model", "rung", FIB_VALUE_WORD, rung, 0, 0, 0, &RUNGS, "auto",                       \
    "a registered rung or auto", "", "hydrodynamic model (auto: the one modelling the walls)") \
  S("model", "planar", FIB_VALUE_WORD, planar, 0, 0, 0, &PLANAR, "auto", "auto or off",   \
    "", "auto: integrate x-z only when the scene is planar")                              \
  S("run", "t_end", FIB_VALUE_REAL, t_end, R_GT, 0, 0, NULL, "20000", "> 0", "d/v_m",     \
    "end time")                                                                           \
  S("run", "dt_out", FIB_VALUE_REAL, dt_out, R_GT, 0, 0, NULL, "10", "> 0 (<= t_end)",    \
    "d/v_m", "output interval")                                                           \
  S("run", "output_at", FIB_VALUE_WORD, output_at, 0, 0, 0, &OUTPUT_AT, "interpolate",         \
    "interpolate or steps", "",                                                           \
    "interpolate: frames inside steps are interpolated (Hermite or past step ends); steps: steps land on output times") \
  S("run", "stepper", FIB_VALUE_WORD, stepper, 0, 0, 0, &STEPPERS, "msbdf",               \
    "a GSL odeiv2 stepper name", "", "integrator")                                        \
  S("run", "jacobian", FIB_VALUE_WORD, jacobian, 0, 0, 0, &JACOBIANS, "frozen",          \
    "frozen or fd", "", "Jacobian for implicit steppers: M dF/dr + grad v0, or finite differences") \
  S("run", "rtol", FIB_VALUE_REAL, rtol, R_GT | R_LT, 0, 1, NULL, "1e-7", "in (0, 1)",    \
    "1", "relative tolerance")                                                            \
  S("run", "atol", FIB_VALUE_REAL, atol, R_GT | R_LT, 0, 1, NULL, "1e-9", "in (0, 1)",    \
    "d", "absolute tolerance")                                                            \
  S("run", "max_flips", FIB_VALUE_INT, max_flips, R_GE, 0, 0, NULL, "0", ">= 0", "1",     \
    "stop when every fiber has flipped that often (0: no limit)")                                \
  S("run", "max_steps", FIB_VALUE_INT, max_steps, R_GE, 0, 0, NULL, "10000000", ">= 0",   \
    "1", "step budget (0: none)")                                                         \
  S("run", "max_wall_s", FIB_VALUE_REAL, max_wall_s, R_GE, 0, 0, NULL, "0", ">= 0", "s",  \
    "wall-clock budget (0: none)")                                                        \
  S("run", "threads", FIB_VALUE_INT, threads, R_GE | R_LE, 0, FIB_THREADS_MAX, NULL, "0",     \
    "0 to 64", "1", "threads of the pair passes (0: automatic; 1 in sweeps, see README)") \
  S("run", "min_center_distance", FIB_VALUE_REAL, min_center_distance, R_GE, 0, 0, NULL,  \
    "0.5", ">= 0", "d", "bead centres closer than this end the run (bead-overlap)")       \
  S("output", "file", FIB_VALUE_WORD, output_file, 0, 0, 0, PATH, "fibflow.h5",           \
    "a writable path", "", "HDF5 output (-o overrides it)")

typedef struct key_row {
  const char *section, *name;
  fib_value_kind kind;
  int in_fiber;        /* 1: field of fib_fiber_spec, 0: of fib_scene */
  size_t offset, size; /* size: capacity of word fields */
  unsigned range;
  double lo, hi;
  const word_set *words;
  const char *def;
  int in_rung; /* 1: a rung's key, a double in fib_scene.rung_value whatever its kind */
} key_row;

#define ROW_F_(name, kind, field, range, lo, hi, def, valid, unit, meaning)                  \
  {"fiber", name, kind, 1, offsetof(fib_fiber_spec, field),                                \
   sizeof(((fib_fiber_spec *)0)->field), range, lo, hi, NULL, def, 0},
#define ROW_S_(sec, name, kind, field, range, lo, hi, words, def, valid, unit, meaning)      \
  {sec, name, kind, 0, offsetof(fib_scene, field), sizeof(((fib_scene *)0)->field), range, \
   lo, hi, words, def, 0},
static const key_row central_rows[] = {SCENE_KEYS(ROW_F_, ROW_S_)};

#define INFO_F_(name, kind, field, range, lo, hi, def, valid, unit, meaning) \
  {"fiber." name, kind, def, valid, unit, meaning},
#define INFO_S_(sec, name, kind, field, range, lo, hi, words, def, valid, unit, meaning) \
  {sec "." name, kind, def, valid, unit, meaning},
static const fib_scene_keyinfo central_infos[] = {SCENE_KEYS(INFO_F_, INFO_S_)};

#define ONE_F_(...) +1
#define NONE_S_(...)
enum {
  N_CENTRAL = sizeof central_rows / sizeof central_rows[0],
  N_FIBER_KEYS = 0 SCENE_KEYS(ONE_F_, NONE_S_)
};
/* set_mask must hold one bit per fiber key. */
typedef char fiber_mask_fits_[N_FIBER_KEYS <= 32 ? 1 : -1];

/* The whole table: the central rows with the rungs' keys inserted
 * (build_table); infos[n_rows] is the terminator. */
static key_row rows[N_CENTRAL + FIB_RUNG_KEYS_MAX];
static fib_scene_keyinfo infos[N_CENTRAL + FIB_RUNG_KEYS_MAX + 1];
static size_t n_rows;

/* A value for a message: at most 60 characters, control characters as '?',
 * so that a message stays one printable line whatever the input. */
static const char *show(const char *v, char *buf, size_t len) {
  size_t n = 0, max = len - 4 < 60 ? len - 4 : 60;
  for (; v[n] && n < max; n++) {
    unsigned char c = (unsigned char)v[n];
    buf[n] = (c < 0x20 || c == 0x7f) ? '?' : (char)c;
  }
  if (v[n]) memcpy(buf + n, "...", 4);
  else buf[n] = '\0';
  return buf;
}

/* List the words of a set, comma-separated, into buf. */
static const char *list_words(const word_set *w, char *buf, size_t len) {
  size_t used = 0;
  buf[0] = '\0';
  for (size_t i = 0; w->at(i); i++) {
    int n = snprintf(buf + used, len - used, "%s%s", i ? ", " : "", w->at(i));
    if (n < 0 || (size_t)n >= len - used) break;
    used += (size_t)n;
  }
  return buf;
}

/* A parsed value before it is stored. */
typedef struct parsed {
  long i;
  double x;
} parsed;

/* Strict decimal integer: optional sign, digits, nothing else. */
static int parse_int(const key_row *r, const char *key, const char *v, parsed *p, char *msg,
                     size_t len) {
  char sv[80];
  const char *q = v + (*v == '+' || *v == '-');
  if (!isdigit((unsigned char)*q))
    return fib_error_raise(FIB_EVALUE, msg, len, "%s = \"%s\": not an integer", key,
                           show(v, sv, sizeof sv));
  char *end;
  errno = 0;
  long i = strtol(v, &end, 10);
  if (*end) {
    char st[80];
    return fib_error_raise(FIB_EVALUE, msg, len, "%s = \"%s\": not an integer (trailing \"%s\")",
                           key, show(v, sv, sizeof sv), show(end, st, sizeof st));
  }
  if (errno == ERANGE)
    return fib_error_raise(FIB_ERANGE, msg, len, "%s = %s: must be %s", key,
                           show(v, sv, sizeof sv), infos[r - rows].valid);
  p->i = i;
  p->x = (double)i;
  return FIB_SUCCESS;
}

/* Strict finite decimal real: strtod over the whole text, but no leading
 * blanks, no hexadecimal, no inf or nan. */
static int parse_real(const char *key, const char *v, parsed *p, char *msg, size_t len) {
  char sv[80];
  const char *q = v + (*v == '+' || *v == '-');
  if (!(isdigit((unsigned char)*q) || (*q == '.' && isdigit((unsigned char)q[1]))))
    return fib_error_raise(FIB_EVALUE, msg, len, "%s = \"%s\": not a number", key,
                           show(v, sv, sizeof sv));
  if (q[0] == '0' && (q[1] == 'x' || q[1] == 'X'))
    return fib_error_raise(FIB_EVALUE, msg, len, "%s = \"%s\": not a decimal number", key,
                           show(v, sv, sizeof sv));
  char *end;
  double x = strtod(v, &end);
  if (*end) {
    char st[80];
    return fib_error_raise(FIB_EVALUE, msg, len, "%s = \"%s\": not a number (trailing \"%s\")",
                           key, show(v, sv, sizeof sv), show(end, st, sizeof st));
  }
  if (!isfinite(x))
    return fib_error_raise(FIB_ERANGE, msg, len, "%s = %s: not a finite number", key,
                           show(v, sv, sizeof sv));
  p->x = x;
  return FIB_SUCCESS;
}

static int in_range(const key_row *r, double x) {
  if ((r->range & R_GE) && !(x >= r->lo)) return 0;
  if ((r->range & R_GT) && !(x > r->lo)) return 0;
  if ((r->range & R_LE) && !(x <= r->hi)) return 0;
  if ((r->range & R_LT) && !(x < r->hi)) return 0;
  return 1;
}

/* Parse v as row r's type and check its range and words; nothing is stored. */
static int check_value(const key_row *r, const char *key, const char *v, int check_words,
                       parsed *p, char *msg, size_t len) {
  char sv[80];
  int st;
  switch (r->kind) {
  case FIB_VALUE_INT:
    if ((st = parse_int(r, key, v, p, msg, len))) return st;
    break;
  case FIB_VALUE_REAL:
    if ((st = parse_real(key, v, p, msg, len))) return st;
    break;
  case FIB_VALUE_WORD:
    if (!*v)
      return fib_error_raise(FIB_EVALUE, msg, len, "%s = \"\": must not be empty", key);
    if (strlen(v) >= r->size)
      return fib_error_raise(FIB_ERANGE, msg, len, "%s = \"%s\": longer than %zu characters",
                             key, show(v, sv, sizeof sv), r->size - 1);
    if (r->words && check_words && !r->words->known(v)) {
      char known[512];
      return fib_error_raise(FIB_ENAME, msg, len, "%s = \"%s\": unknown %s (known: %s)", key,
                             show(v, sv, sizeof sv), r->words->what,
                             list_words(r->words, known, sizeof known));
    }
    return FIB_SUCCESS;
  }
  if (!in_range(r, p->x))
    return fib_error_raise(FIB_ERANGE, msg, len, "%s = %s: must be %s", key,
                           show(v, sv, sizeof sv), infos[r - rows].valid);
  return FIB_SUCCESS;
}

static void *field(fib_scene *s, const key_row *r, size_t f) {
  return r->in_fiber ? (char *)&s->fiber[f] + r->offset : (char *)s + r->offset;
}
static const void *cfield(const fib_scene *s, const key_row *r, size_t f) {
  return r->in_fiber ? (const char *)&s->fiber[f] + r->offset : (const char *)s + r->offset;
}

static void store(fib_scene *s, const key_row *r, size_t f, const char *v, const parsed *p) {
  void *dst = field(s, r, f);
  switch (r->kind) {
  case FIB_VALUE_INT:
    if (r->in_rung) *(double *)dst = (double)p->i;
    else *(long *)dst = p->i;
    break;
  case FIB_VALUE_REAL: *(double *)dst = p->x; break;
  case FIB_VALUE_WORD: memcpy(dst, v, strlen(v) + 1); break;
  }
}

/* Fibers 2.. take every key they were not given from fiber 1 (the [fiber]
 * section), so the struct always holds the resolved values. */
static void inherit(fib_scene *s) {
  for (size_t f = 1; f < s->n_fibers; f++)
    for (size_t b = 0; b < N_FIBER_KEYS; b++)
      if (!(s->fiber[f].set_mask & (1ul << b)))
        memcpy(field(s, &rows[b], f), cfield(s, &rows[b], 0), rows[b].size);
}

/* A rung key that can join the table after its first n rows: section model, a
 * plain name not taken, a number kind, every text given. */
static int rung_key_fits(const fib_rung_key *q, size_t n) {
  if (strncmp(q->key, "model.", 6) != 0 || !q->key[6] || strchr(q->key + 6, '.')) return 0;
  if (q->kind != FIB_VALUE_REAL && q->kind != FIB_VALUE_INT) return 0;
  if (!q->def || !q->valid || !q->unit || !q->meaning) return 0;
  for (size_t k = 0; k < n; k++)
    if (strcmp(infos[k].key, q->key) == 0) return 0;
  return 1;
}

/* Fill rows[] and infos[]: SCENE_KEYS with the keys of every registered rung
 * after the last model row, rung by rung in registry order (where the central
 * table listed lub's keys before lub owned them, so listings, --help and the
 * files' /parameters keep their order).  Built once, from constant data.
 * 1: built; -1: a rung's key table is malformed, so only the central keys
 * exist and fib_scene_alloc fails. */
static int build_table(void) {
  static int state;
  if (state) return state;
  size_t at = 0, n = 0, slot = 0;
  for (size_t k = 0; k < N_CENTRAL; k++)
    if (strcmp(central_rows[k].section, "model") == 0) at = k + 1;
  for (; n < at; n++) {
    rows[n] = central_rows[n];
    infos[n] = central_infos[n];
  }
  int ok = 1;
  for (size_t t = 0; ok && fib_mobility_registry[t]; t++)
    for (const fib_rung_key *q = fib_mobility_registry[t]->keys; ok && q && q->key; q++) {
      if (slot == FIB_RUNG_KEYS_MAX || !rung_key_fits(q, n)) {
        ok = 0;
        break;
      }
      key_row r = {"model", q->key + 6, q->kind, 0,
                   offsetof(fib_scene, rung_value) + slot * sizeof(double), sizeof(double),
                   q->range, q->lo, q->hi, NULL, q->def, 1};
      fib_scene_keyinfo info = {q->key, q->kind, q->def, q->valid, q->unit, q->meaning};
      rows[n] = r;
      infos[n] = info;
      parsed p = {0, 0};
      if (check_value(&rows[n], q->key, q->def, 0, &p, NULL, 0)) ok = 0;
      n++;
      slot++;
    }
  if (!ok) n = at;
  for (size_t k = at; k < N_CENTRAL; k++, n++) {
    rows[n] = central_rows[k];
    infos[n] = central_infos[k];
  }
  infos[n] = (fib_scene_keyinfo){NULL, FIB_VALUE_INT, NULL, NULL, NULL, NULL};
  n_rows = n;
  state = ok ? 1 : -1;
  return state;
}

const fib_scene_keyinfo *fib_scene_keys(void) {
  build_table();
  return infos;
}

fib_scene *fib_scene_alloc(void) {
  if (build_table() < 0) return NULL;
  fib_scene *s = calloc(1, sizeof *s);
  if (!s) return NULL;
  s->fiber = calloc(1, sizeof *s->fiber);
  if (!s->fiber) {
    free(s);
    return NULL;
  }
  s->n_fibers = 1;
  /* The defaults go through the parser, so the documented text is the value.
   * Their words are not looked up here: validate checks the stepper and the
   * rung, and alloc fails only for want of memory. */
  for (size_t k = 0; k < n_rows; k++) {
    parsed p = {0, 0};
    if (check_value(&rows[k], infos[k].key, rows[k].def, 0, &p, NULL, 0)) {
      fib_scene_free(s); /* a broken default row: caught by the defaults test */
      return NULL;
    }
    store(s, &rows[k], 0, rows[k].def, &p);
  }
  return s;
}

void fib_scene_free(fib_scene *s) {
  if (!s) return;
  for (size_t f = 0; s->fiber && f < s->n_fibers; f++) free(s->fiber[f].init_r);
  free(s->fiber);
  free(s);
}

fib_scene *fib_scene_clone(const fib_scene *s) {
  if (!s) return NULL;
  fib_scene *c = malloc(sizeof *c);
  if (!c) return NULL;
  *c = *s;
  c->fiber = malloc(s->n_fibers * sizeof *c->fiber);
  if (!c->fiber) {
    free(c);
    return NULL;
  }
  memcpy(c->fiber, s->fiber, s->n_fibers * sizeof *c->fiber);
  for (size_t f = 0; f < s->n_fibers; f++) c->fiber[f].init_r = NULL;
  for (size_t f = 0; f < s->n_fibers; f++) {
    if (!s->fiber[f].init_r) continue;
    size_t n = 3 * (size_t)s->fiber[f].N;
    if (!(c->fiber[f].init_r = malloc(n * sizeof(double)))) {
      fib_scene_free(c);
      return NULL;
    }
    memcpy(c->fiber[f].init_r, s->fiber[f].init_r, n * sizeof(double));
  }
  return c;
}

/* Section names for the unknown-section message. */
static const char *section_list(char *buf, size_t len) {
  size_t used = 0;
  int n = snprintf(buf, len, "fiber, fiber.2, fiber.3, ...");
  used = n > 0 ? (size_t)n : 0;
  for (size_t k = N_FIBER_KEYS; k < n_rows && used < len; k++) {
    if (strcmp(rows[k].section, rows[k - 1].section) == 0) continue;
    n = snprintf(buf + used, len - used, ", %s", rows[k].section);
    if (n < 0) break;
    used += (size_t)n;
  }
  return buf;
}

/* Which fiber a section names: 0 for "fiber", K-1 for "fiber.K" (K >= 2,
 * canonical decimal), -1 when the section is not a fiber section, -2 when it
 * is fiber.K with K out of range. */
static long fiber_of_section(const char *sec, size_t n) {
  if (n == 5 && strncmp(sec, "fiber", 5) == 0) return 0;
  if (n < 7 || strncmp(sec, "fiber.", 6) != 0 || sec[6] == '0') return -1;
  long K = 0;
  for (size_t i = 6; i < n; i++) {
    if (!isdigit((unsigned char)sec[i])) return -1;
    if (K <= FIBERS_MAX) K = 10 * K + (sec[i] - '0');
  }
  if (K == 1) return -1;
  return K > FIBERS_MAX ? -2 : K - 1;
}

int fib_scene_set(fib_scene *s, const char *key, const char *value, char *msg, size_t len) {
  if (!s || !key || !value) return fib_error_raise(FIB_EINVAL, msg, len, "no scene, key or value");
  build_table(); /* a scene may be made by hand, without fib_scene_alloc */
  char sv[80], sk[80];
  const char *dot = strrchr(key, '.');
  if (!dot)
    return fib_error_raise(FIB_EKEY, msg, len,
                           "%s = \"%s\": unknown key (keys are section.key, e.g. fiber.N)",
                           show(key, sk, sizeof sk), show(value, sv, sizeof sv));
  size_t n_sec = (size_t)(dot - key);
  const char *name = dot + 1;
  long f = fiber_of_section(key, n_sec);
  if (f == -2)
    return fib_error_raise(FIB_ERANGE, msg, len,
                           "%s = \"%s\": fiber number out of range (2..%d)",
                           show(key, sk, sizeof sk), show(value, sv, sizeof sv), FIBERS_MAX);
  /* The rows of the key's section. */
  size_t first = 0, last = 0;
  if (f >= 0) {
    last = N_FIBER_KEYS;
  } else {
    for (size_t k = N_FIBER_KEYS; k < n_rows; k++)
      if (strlen(rows[k].section) == n_sec && strncmp(rows[k].section, key, n_sec) == 0) {
        if (last == 0) first = k;
        last = k + 1;
      }
    if (last == 0) {
      char secs[256], ss[80], ssv[80];
      snprintf(ss, sizeof ss, "%.*s", (int)(n_sec < 60 ? n_sec : 60), key);
      const char *hint =
          strncmp(key, "fiber.1.", 8) == 0 ? " (fiber 1 is the section [fiber])" : "";
      return fib_error_raise(FIB_EKEY, msg, len,
                             "%s = \"%s\": unknown section [%s]%s (known: %s)",
                             show(key, sk, sizeof sk), show(value, sv, sizeof sv),
                             show(ss, ssv, sizeof ssv), hint, section_list(secs, sizeof secs));
    }
  }
  const key_row *r = NULL;
  for (size_t k = first; k < last; k++)
    if (strcmp(rows[k].name, name) == 0) r = &rows[k];
  if (!r) {
    char names[256] = "";
    size_t used = 0;
    const char *close = NULL;
    for (size_t k = first; k < last; k++) {
      int n = snprintf(names + used, sizeof names - used, "%s%s", k > first ? ", " : "",
                       rows[k].name);
      if (n > 0 && (size_t)n < sizeof names - used) used += (size_t)n;
      if (strcasecmp(rows[k].name, name) == 0) close = rows[k].name;
    }
    char sn[80];
    if (close)
      return fib_error_raise(FIB_EKEY, msg, len,
                             "%s = \"%s\": unknown key \"%s\" (did you mean \"%s\"?)",
                             show(key, sk, sizeof sk), show(value, sv, sizeof sv),
                             show(name, sn, sizeof sn), close);
    return fib_error_raise(FIB_EKEY, msg, len, "%s = \"%s\": unknown key \"%s\" (known: %s)",
                           show(key, sk, sizeof sk), show(value, sv, sizeof sv),
                           show(name, sn, sizeof sn), names);
  }
  parsed p = {0, 0};
  int st = check_value(r, key, value, 1, &p, msg, len);
  if (st) return st;
  /* A new fiber K (and any missing fibers below it, which validate will
   * report as a gap) starts as a copy of fiber 1 that was given nothing. */
  if (f >= 0 && (size_t)f >= s->n_fibers) {
    fib_fiber_spec *grown = realloc(s->fiber, (size_t)(f + 1) * sizeof *grown);
    if (!grown) return fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory", key);
    s->fiber = grown;
    for (size_t g = s->n_fibers; g <= (size_t)f; g++) {
      s->fiber[g] = s->fiber[0];
      s->fiber[g].set_mask = 0;
      s->fiber[g].init_r = NULL; /* validate reads fiber g's own */
    }
    s->n_fibers = (size_t)f + 1;
  }
  store(s, r, f >= 0 ? (size_t)f : 0, value, &p);
  if (f >= 0) s->fiber[f].set_mask |= 1ul << (size_t)(r - rows);
  inherit(s);
  s->rung_resolved[0] = '\0'; /* any key may change what auto means or what a rung accepts */
  return FIB_SUCCESS;
}

/* --set name of fiber key b of fiber f (0-based). */
static const char *fiber_key(size_t f, size_t b, char *buf, size_t len) {
  if (f == 0) snprintf(buf, len, "fiber.%s", rows[b].name);
  else snprintf(buf, len, "fiber.%zu.%s", f + 1, rows[b].name);
  return buf;
}

static size_t row_of(const char *section, const char *name) {
  for (size_t k = 0; k < n_rows; k++)
    if (strcmp(rows[k].section, section) == 0 && strcmp(rows[k].name, name) == 0) return k;
  return n_rows; /* not reached for the names used below */
}

/* Raise a validation error about key `bad`, copying it to bad_key. */
static int invalid(int status, const char *bad, char *bad_key, size_t klen, char *msg,
                   size_t len, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 7, 8)))
#endif
    ;
static int invalid(int status, const char *bad, char *bad_key, size_t klen, char *msg,
                   size_t len, const char *fmt, ...) {
  char reason[768];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(reason, sizeof reason, fmt, ap);
  va_end(ap);
  if (bad_key && klen) snprintf(bad_key, klen, "%s", bad);
  return fib_error_raise(status, msg, len, "%s", reason);
}

size_t fib_scene_beads(const fib_scene *s) {
  size_t B = 0;
  for (size_t f = 0; f < s->n_fibers; f++) B += (size_t)s->fiber[f].N;
  return B;
}

size_t fib_scene_first_bead(const fib_scene *s, size_t f) {
  size_t B = 0;
  for (size_t g = 0; g < f && g < s->n_fibers; g++) B += (size_t)s->fiber[g].N;
  return B;
}

/* Bead i (0-based) of a fiber: centre + s_i e, s_i = (i + 1 - (N + 1)/2) l0,
 * e = (cos tilt cos az, cos tilt sin az, sin tilt) (doc/model.md section 10). */
/* cos and sin of angles that are multiples of pi/2 up to rounding (tilt = pi/2
 * gives cos = 6e-17) are exactly 0: the residue would break the scene's
 * symmetries (a vertical fiber's dx would flicker around 0 and count as flips)
 * and defeats GSL bsimp's relative runaway test on coordinates that should be 0. */
static double trig_clean(double v) { return fabs(v) < 1e-15 ? 0.0 : v; }

static void bead_position(const fib_fiber_spec *fs, long i, double r[3]) {
  if (fs->init_r) {
    memcpy(r, fs->init_r + 3 * i, 3 * sizeof *r);
    return;
  }
  double si = ((double)i - 0.5 * (double)(fs->N - 1)) * fs->l0;
  double ct = trig_clean(cos(fs->tilt)), st = trig_clean(sin(fs->tilt));
  double ca = trig_clean(cos(fs->azimuth)), sa = trig_clean(sin(fs->azimuth));
  r[0] = fs->x0 + si * ct * ca;
  r[1] = fs->y0 + si * ct * sa;
  r[2] = fs->z0 + si * st;
}

void fib_scene_initial_positions(const fib_scene *s, double *r) {
  size_t b = 0;
  for (size_t f = 0; f < s->n_fibers; f++)
    for (long i = 0; i < s->fiber[f].N; i++, b++) bead_position(&s->fiber[f], i, r + 3 * b);
}

/* Axis-aligned box of a straight fiber's bead centres (end beads are extreme). */
static void fiber_box(const fib_fiber_spec *fs, double lo[3], double hi[3]) {
  if (fs->init_r) { /* beads from a file: any shape */
    for (int c = 0; c < 3; c++) lo[c] = hi[c] = fs->init_r[c];
    for (long i = 1; i < fs->N; i++)
      for (int c = 0; c < 3; c++) {
        lo[c] = fmin(lo[c], fs->init_r[3 * i + c]);
        hi[c] = fmax(hi[c], fs->init_r[3 * i + c]);
      }
    return;
  }
  double a[3], b[3];
  bead_position(fs, 0, a);
  bead_position(fs, fs->N - 1, b);
  for (int c = 0; c < 3; c++) {
    lo[c] = a[c] < b[c] ? a[c] : b[c];
    hi[c] = a[c] < b[c] ? b[c] : a[c];
  }
}

/* The key to blame for fiber f's placement: the position key it was given
 * (z0 first), else its z0. */
static size_t placement_row(const fib_fiber_spec *fs) {
  static const char *const order[] = {"z0", "x0", "y0"};
  if (fs->init_r) return row_of("fiber", "initial");
  for (size_t j = 0; j < 3; j++) {
    size_t b = row_of("fiber", order[j]);
    if (fs->set_mask & (1ul << b)) return b;
  }
  return row_of("fiber", "z0");
}

int fib_scene_validate(fib_scene *s, char *bad_key, size_t klen, char *msg, size_t len) {
  char key[64];
  const double a = FIB_BEAD_RADIUS;
  if (bad_key && klen) bad_key[0] = '\0';
  if (!s) return fib_error_raise(FIB_EINVAL, msg, len, "no scene");
  build_table();
  s->rung_resolved[0] = '\0';

  /* Fibers 2.. are numbered without gaps: a fiber that was given no key but
   * has a successor exists only because a higher number was used. */
  for (size_t f = 1; f < s->n_fibers; f++) {
    if (s->fiber[f].set_mask) continue;
    size_t g = f + 1;
    while (g < s->n_fibers && s->fiber[g].set_mask == 0) g++;
    if (g == s->n_fibers) break; /* only fibers created by fib_scene_set follow; not reached */
    size_t b = 0;
    while (!(s->fiber[g].set_mask & (1ul << b))) b++;
    char sv[64];
    const key_row *r = &rows[b];
    const void *v = cfield(s, r, g);
    if (r->kind == FIB_VALUE_INT) snprintf(sv, sizeof sv, "%ld", *(const long *)v);
    else if (r->kind == FIB_VALUE_WORD) show((const char *)v, sv, sizeof sv);
    else snprintf(sv, sizeof sv, "%.15g", *(const double *)v);
    return invalid(FIB_EKEY, fiber_key(g, b, key, sizeof key), bad_key, klen, msg, len,
                   "%s = %s: fiber %zu is given but fiber %zu is not (number further fibers "
                   "2, 3, ... without gaps)",
                   key, sv, g + 1, f + 1);
  }

  if (strcmp(s->flow_type, "poiseuille") == 0 && s->walls == 1)
    return invalid(FIB_ERANGE, "flow.type", bad_key, klen, msg, len,
                   "flow.type = poiseuille: needs channel.walls = 2 (or 0), not 1 (use shear "
                   "or none with one wall)");
  if (!fib_flow_lookup(s->flow_type))
    return invalid(FIB_ENAME, "flow.type", bad_key, klen, msg, len,
                   "flow.type = \"%s\": unknown flow type", s->flow_type);
  if (s->dt_out > s->t_end)
    return invalid(FIB_ERANGE, "run.dt_out", bad_key, klen, msg, len,
                   "run.dt_out = %.15g: must be <= run.t_end = %.15g", s->dt_out, s->t_end);
  if (!fib_ode_stepper(s->stepper)) {
    char known[512];
    return invalid(FIB_ENAME, "run.stepper", bad_key, klen, msg, len,
                   "run.stepper = \"%s\": unknown stepper (known: %s)", s->stepper,
                   list_words(&STEPPERS, known, sizeof known));
  }

  /* fiber.initial: read each fiber's beads (again: the key or N may have
   * changed since the last validation); their count must be fiber.N. */
  for (size_t f = 0; f < s->n_fibers; f++) {
    fib_fiber_spec *fs = &s->fiber[f];
    free(fs->init_r);
    fs->init_r = NULL;
    if (strcmp(fs->initial, "none") == 0) continue;
    char why[600], sv[80];
    double *r = NULL;
    size_t n = 0;
    fiber_key(f, row_of("fiber", "initial"), key, sizeof key);
    int st = fib_scene_read_beads(fs->initial, f, &r, &n, why, sizeof why);
    if (st)
      return invalid(st, key, bad_key, klen, msg, len, "%s = %s: %s", key, show(fs->initial, sv, sizeof sv), why);
    if (n != (size_t)fs->N) {
      free(r);
      return invalid(FIB_ERANGE, key, bad_key, klen, msg, len,
                     "%s = %s: the file has %zu beads, fiber %zu has %ld (fiber.N must match: give N = %zu)",
                     key, show(fs->initial, sv, sizeof sv), n, f + 1, fs->N, n);
    }
    fs->init_r = r;
  }

  /* Finite inputs can still place beads at infinity (l0 = 1e308, N = 20). */
  for (size_t f = 0; f < s->n_fibers; f++) {
    double r0[3], r1[3];
    bead_position(&s->fiber[f], 0, r0);
    bead_position(&s->fiber[f], s->fiber[f].N - 1, r1);
    if (isfinite(r0[0] + r0[1] + r0[2] + r1[0] + r1[1] + r1[2])) continue;
    size_t b = row_of("fiber", "l0");
    fiber_key(f, b, key, sizeof key);
    return invalid(FIB_ERANGE, key, bad_key, klen, msg, len,
                   "%s = %.15g: the initial beads of fiber %zu are not at finite positions", key,
                   s->fiber[f].l0, f + 1);
  }

  /* Every bead centre within [a, h - a] on the sides that have a wall.  The
   * centre out of range blames z0; a centre in range with an end bead out
   * (only possible with tilt) blames tilt. */
  if (s->walls > 0) {
    double zlo = a, zhi = s->walls == 2 ? s->h - a : HUGE_VAL;
    for (size_t f = 0; f < s->n_fibers; f++) {
      const fib_fiber_spec *fs = &s->fiber[f];
      for (long i = 0; i < fs->N; i++) {
        double r[3];
        bead_position(fs, i, r);
        if (r[2] >= zlo && r[2] <= zhi) continue;
        if (fs->init_r) {
          char sv[80];
          fiber_key(f, row_of("fiber", "initial"), key, sizeof key);
          return invalid(FIB_EGEOMETRY, key, bad_key, klen, msg, len,
                         "%s = %s: bead %ld of fiber %zu at z = %.15g is outside [a, h - a] = [%g, %.15g]",
                         key, show(fs->initial, sv, sizeof sv), i + 1, f + 1, r[2], zlo, zhi);
        }
        int centre_out = !(fs->z0 >= zlo && fs->z0 <= zhi);
        size_t b = row_of("fiber", centre_out ? "z0" : "tilt");
        double v = centre_out ? fs->z0 : fs->tilt;
        fiber_key(f, b, key, sizeof key);
        if (s->walls == 2)
          return invalid(FIB_EGEOMETRY, key, bad_key, klen, msg, len,
                         "%s = %.15g: bead %ld of fiber %zu at z = %.15g is outside [a, h - a] "
                         "= [%g, %.15g] (walls at z = 0 and z = %.15g)",
                         key, v, i + 1, f + 1, r[2], zlo, zhi, s->h);
        return invalid(FIB_EGEOMETRY, key, bad_key, klen, msg, len,
                       "%s = %.15g: bead %ld of fiber %zu at z = %.15g is below z = a = %g "
                       "(wall at z = 0)",
                       key, v, i + 1, f + 1, r[2], zlo);
      }
    }
  }

  /* Beads of different fibers at least 2a apart.  Fiber boxes that are 2a
   * apart need no bead pairs, which keeps scenes of many fibers cheap. */
  for (size_t g = 1; g < s->n_fibers; g++) {
    double glo[3], ghi[3];
    fiber_box(&s->fiber[g], glo, ghi);
    for (size_t f = 0; f < g; f++) {
      double flo[3], fhi[3];
      fiber_box(&s->fiber[f], flo, fhi);
      int apart = 0;
      for (int c = 0; c < 3; c++)
        if (flo[c] - ghi[c] >= 2 * a || glo[c] - fhi[c] >= 2 * a) apart = 1;
      if (apart) continue;
      for (long i = 0; i < s->fiber[g].N; i++) {
        double ri[3];
        bead_position(&s->fiber[g], i, ri);
        for (long j = 0; j < s->fiber[f].N; j++) {
          double rj[3];
          bead_position(&s->fiber[f], j, rj);
          double d = hypot(hypot(ri[0] - rj[0], ri[1] - rj[1]), ri[2] - rj[2]);
          if (d >= 2 * a) continue;
          size_t b = placement_row(&s->fiber[g]);
          fiber_key(g, b, key, sizeof key);
          if (s->fiber[g].init_r) {
            char sv[80];
            return invalid(FIB_EGEOMETRY, key, bad_key, klen, msg, len,
                           "%s = %s: initial fibers overlap: bead %ld of fiber %zu and bead %ld of fiber %zu "
                           "are %.6g apart (< 2a = %g)",
                           key, show(s->fiber[g].initial, sv, sizeof sv), i + 1, g + 1, j + 1, f + 1, d, 2 * a);
          }
          return invalid(FIB_EGEOMETRY, key, bad_key, klen, msg, len,
                         "%s = %.15g: initial fibers overlap: bead %ld of fiber %zu and bead "
                         "%ld of fiber %zu are %.6g apart (< 2a = %g)",
                         key, *(const double *)cfield(s, &rows[b], g), i + 1, g + 1, j + 1,
                         f + 1, d, 2 * a);
        }
      }
    }
  }

  /* The rung: auto resolves to the far-field rung of the walls; the rung then
   * decides whether it can run the scene (a refusal, never a fallback). */
  const fib_mobility_type *T =
      strcmp(s->rung, "auto") == 0 ? fib_mobility_auto(s) : fib_mobility_lookup(s->rung);
  if (!T) {
    char known[512];
    return invalid(FIB_ENAME, "model.rung", bad_key, klen, msg, len,
                   "model.rung = \"%s\": unknown rung (known: %s)", s->rung,
                   list_words(&RUNGS, known, sizeof known));
  }
  char why[512] = "";
  int st = fib_mobility_accepts(T, s, why, sizeof why);
  if (st) {
    if (strcmp(s->rung, "auto") == 0)
      return invalid(FIB_EREFUSED, "model.rung", bad_key, klen, msg, len,
                     "model.rung = auto (%s): %s", T->name, why[0] ? why : "refuses this scene");
    return invalid(FIB_EREFUSED, "model.rung", bad_key, klen, msg, len, "model.rung = %s: %s",
                   T->name, why[0] ? why : "refuses this scene");
  }
  if (strlen(T->name) >= sizeof s->rung_resolved)
    return invalid(FIB_EINTERNAL, "model.rung", bad_key, klen, msg, len,
                   "model.rung = %s: rung name too long", T->name);
  memcpy(s->rung_resolved, T->name, strlen(T->name) + 1);
  return FIB_SUCCESS;
}

size_t fib_scene_value_count(const fib_scene *s) {
  build_table();
  return s ? N_FIBER_KEYS * s->n_fibers + (n_rows - N_FIBER_KEYS) : 0;
}

int fib_scene_value_at(const fib_scene *s, size_t idx, fib_scene_value *v) {
  if (!s || !v) return FIB_EINVAL;
  if (idx >= fib_scene_value_count(s)) return FIB_ERANGE;
  size_t f = 0, k;
  if (idx < N_FIBER_KEYS * s->n_fibers) {
    f = idx / N_FIBER_KEYS;
    k = idx % N_FIBER_KEYS;
    fiber_key(f, k, v->key, sizeof v->key);
  } else {
    k = N_FIBER_KEYS + (idx - N_FIBER_KEYS * s->n_fibers);
    snprintf(v->key, sizeof v->key, "%s", infos[k].key);
  }
  const key_row *r = &rows[k];
  const void *p = cfield(s, r, f);
  v->kind = r->kind;
  v->unit = infos[k].unit;
  v->i = 0;
  v->x = 0;
  v->s = NULL;
  switch (r->kind) {
  case FIB_VALUE_INT:
    v->i = r->in_rung ? (long)*(const double *)p : *(const long *)p;
    v->x = (double)v->i;
    break;
  case FIB_VALUE_REAL: v->x = *(const double *)p; break;
  case FIB_VALUE_WORD:
    /* After validation model.rung reports the rung that runs, not "auto". */
    v->s = (p == (const void *)s->rung && s->rung_resolved[0]) ? s->rung_resolved
                                                                : (const char *)p;
    break;
  }
  return FIB_SUCCESS;
}

int fib_scene_get(const fib_scene *s, const char *key, fib_scene_value *v) {
  if (!s || !key || !v) return FIB_EINVAL;
  fib_scene_value w;
  for (size_t i = 0; i < fib_scene_value_count(s); i++)
    if (fib_scene_value_at(s, i, &w) == FIB_SUCCESS && strcmp(w.key, key) == 0) {
      *v = w;
      return FIB_SUCCESS;
    }
  return FIB_EKEY;
}

int fib_scene_is_planar(const fib_scene *s) {
  for (size_t f = 0; f < s->n_fibers; f++)
    for (long i = 0; i < s->fiber[f].N; i++) {
      double r[3];
      bead_position(&s->fiber[f], i, r);
      if (r[1] != 0.0) return 0;
    }
  return 1;
}
