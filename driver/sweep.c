/* sweep.c -- sweep files: [sweep] and [sweep.zip] expanded into runs (sweep.h). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "sweep.h"
#include "fib_run.h"
#include "fib_status.h"

#define ITEMS_MAX 100000

typedef struct skey {
  char key[64];  /* the scene key, e.g. "fiber.z0" */
  char *text;    /* the list as given */
  char **item;   /* [n] trimmed items */
  size_t n;
  char *source;  /* file name ("--set" is not possible: sections come from files) */
  int line;
  int zip;       /* member of the zip group */
} skey;

struct sweep {
  skey *key;
  size_t n_key, cap_key;
  char **zip;    /* [n_zip] names from [sweep.zip] keys */
  size_t n_zip;
  char *zip_text, *zip_source;
  int zip_line;
  fib_scene *scratch; /* checks single items */
  size_t n_runs;
  fib_scene **scene;  /* [n_runs] */
  char (*id)[SWEEP_ID_LEN];
  double *cost;
};

static char *dup_str(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

/* A value for a message: at most 60 characters, control characters as '?'. */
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

/* The reason of a library message "KEY = VALUE: reason" ("KEY = "VALUE": ..."). */
static const char *reason_of(const char *msg, const char *key) {
  size_t kn = strlen(key);
  if (strncmp(msg, key, kn) != 0 || strncmp(msg + kn, " = ", 3) != 0) return msg;
  const char *v = msg + kn + 3;
  if (*v == '"') {
    const char *q = strstr(v + 1, "\": ");
    if (q) return q + 3;
  }
  const char *colon = strstr(v, ": ");
  return colon ? colon + 2 : msg;
}

/* Split "a, b ,c" at commas into trimmed items (malloc'd). */
static int split(const char *text, char ***items, size_t *n) {
  *items = NULL;
  *n = 0;
  size_t cap = 1;
  for (const char *c = text; *c; c++) cap += *c == ',';
  if (cap > ITEMS_MAX) return FIB_ERANGE;
  char **it = calloc(cap, sizeof *it);
  if (!it) return FIB_ENOMEM;
  const char *p = text;
  for (size_t i = 0; i < cap; i++) {
    const char *e = strchr(p, ',');
    if (!e) e = p + strlen(p);
    while (p < e && (*p == ' ' || *p == '\t')) p++;
    const char *q = e;
    while (q > p && (q[-1] == ' ' || q[-1] == '\t')) q--;
    it[i] = malloc((size_t)(q - p) + 1);
    if (!it[i]) {
      for (size_t j = 0; j < i; j++) free(it[j]);
      free(it);
      return FIB_ENOMEM;
    }
    memcpy(it[i], p, (size_t)(q - p));
    it[i][q - p] = '\0';
    p = *e ? e + 1 : e;
  }
  *items = it;
  *n = cap;
  return FIB_SUCCESS;
}

static void free_items(char **it, size_t n) {
  for (size_t i = 0; i < n; i++) free(it[i]);
  free(it);
}

/* The kind of a scene key: fiber.K.x is fiber.x's; FIB_VALUE_WORD also for an
 * unknown key (fib_scene_set then says why). */
static fib_value_kind key_kind(const char *name) {
  char base[80];
  if (strncmp(name, "fiber.", 6) == 0 && isdigit((unsigned char)name[6]) && strchr(name + 6, '.'))
    snprintf(base, sizeof base, "fiber%s", strchr(name + 6, '.'));
  else
    snprintf(base, sizeof base, "%s", name);
  for (const fib_scene_keyinfo *k = fib_scene_keys(); k->key; k++)
    if (strcmp(k->key, base) == 0) return k->kind;
  return FIB_VALUE_WORD;
}

/* One number of a range, the whole (trimmed) text: 1, else 0. */
static int range_number(const char *p, size_t n, int integer, double *x) {
  char buf[64], *end;
  while (n && (*p == ' ' || *p == '\t')) p++, n--;
  while (n && (p[n - 1] == ' ' || p[n - 1] == '\t')) n--;
  if (!n || n >= sizeof buf) return 0;
  memcpy(buf, p, n);
  buf[n] = '\0';
  if (integer) {
    errno = 0;
    long v = strtol(buf, &end, 10);
    if (*end || errno) return 0;
    *x = (double)v;
    return 1;
  }
  *x = strtod(buf, &end);
  return !*end && isfinite(*x);
}

/* Items start:stop:step of numeric keys become start, start + step, ...,
 * (doc/sweeps.md "Ranges"): value i is start + i step, written with %.15g
 * (integers with %ld), up to the last within 1e-9 |step| of stop (rounding
 * must not drop a stop that the steps hit: 0.1:0.5:0.1 has 5 values), and
 * stop itself for that last one when it is within the tolerance.  Errors
 * name the item (1-based, as given) in why[0..len). */
static int expand_ranges(const char *name, char ***items, size_t *n, char *why, size_t len) {
  fib_value_kind kind = key_kind(name);
  size_t total = 0, has = 0;
  if (kind == FIB_VALUE_WORD) return FIB_SUCCESS; /* words (a file name) may hold ':' */
  for (size_t i = 0; i < *n; i++) has += strchr((*items)[i], ':') != NULL;
  if (!has) return FIB_SUCCESS;
  int integer = kind == FIB_VALUE_INT;
  char sv[80];
  /* First pass: check every range and count the values. */
  size_t *count = calloc(*n, sizeof *count);
  double (*rng)[3] = calloc(*n, sizeof *rng);
  if (!count || !rng) {
    free(count);
    free(rng);
    return fib_error_raise(FIB_ENOMEM, why, len, "out of memory");
  }
  int st = FIB_SUCCESS;
  for (size_t i = 0; i < *n && !st; i++) {
    const char *it = (*items)[i], *c1 = strchr(it, ':'), *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
    if (!c1) {
      count[i] = 1;
      total++;
      continue;
    }
    double *v = rng[i];
    show(it, sv, sizeof sv);
    if (!c2 || strchr(c2 + 1, ':')) {
      st = fib_error_raise(FIB_EVALUE, why, len, "value %zu \"%s\": a range is start:stop:step", i + 1, sv);
      break;
    }
    const char *part[3] = {it, c1 + 1, c2 + 1};
    size_t plen[3] = {(size_t)(c1 - it), (size_t)(c2 - c1 - 1), strlen(c2 + 1)};
    for (int j = 0; j < 3 && !st; j++)
      if (!range_number(part[j], plen[j], integer, &v[j])) {
        double dummy;
        st = fib_error_raise(FIB_EVALUE, why, len, "value %zu \"%s\": %s", i + 1, sv,
                             integer && range_number(part[j], plen[j], 0, &dummy)
                                 ? "a fractional range for an integer key (start, stop and step must be integers)"
                                 : "start, stop and step must be numbers");
      }
    if (st) break;
    double q = (v[1] - v[0]) / v[2];
    if (v[2] == 0)
      st = fib_error_raise(FIB_EVALUE, why, len, "value %zu \"%s\": step 0", i + 1, sv);
    else if (!(q >= 0))
      st = fib_error_raise(FIB_EVALUE, why, len, "value %zu \"%s\": the step goes away from stop "
                           "(a falling range needs a negative step)", i + 1, sv);
    else if ((double)total + q + 1 > ITEMS_MAX + 1e-9)
      st = fib_error_raise(FIB_ERANGE, why, len, "value %zu \"%s\": more than %d values", i + 1, sv,
                           ITEMS_MAX);
    else {
      count[i] = integer ? (size_t)(labs((long)v[1] - (long)v[0]) / labs((long)v[2])) + 1
                         : (size_t)floor(q + 1e-9) + 1;
      total += count[i];
    }
  }
  if (!st && total > ITEMS_MAX) st = fib_error_raise(FIB_ERANGE, why, len, "more than %d values", ITEMS_MAX);
  char **out = st ? NULL : calloc(total ? total : 1, sizeof *out);
  if (!st && !out) st = fib_error_raise(FIB_ENOMEM, why, len, "out of memory");
  size_t m = 0;
  for (size_t i = 0; i < *n && !st; i++) {
    if (!strchr((*items)[i], ':')) {
      out[m++] = (*items)[i];
      (*items)[i] = NULL;
      continue;
    }
    const double *v = rng[i];
    for (size_t k = 0; k < count[i] && !st; k++) {
      char num[40];
      double x = v[0] + (double)k * v[2];
      if (k + 1 == count[i] && fabs(x - v[1]) <= 1e-9 * fabs(v[2])) x = v[1];
      if (integer) snprintf(num, sizeof num, "%ld", (long)v[0] + (long)k * (long)v[2]);
      else snprintf(num, sizeof num, "%.15g", x);
      if (!(out[m] = dup_str(num))) st = fib_error_raise(FIB_ENOMEM, why, len, "out of memory");
      else m++;
    }
  }
  free(count);
  free(rng);
  if (st) {
    if (out) free_items(out, m);
    return st;
  }
  free_items(*items, *n);
  *items = out;
  *n = total;
  return FIB_SUCCESS;
}

sweep *sweep_alloc(void) {
  sweep *sw = calloc(1, sizeof *sw);
  if (!sw) return NULL;
  if (!(sw->scratch = fib_scene_alloc())) {
    free(sw);
    return NULL;
  }
  return sw;
}

void sweep_free(sweep *sw) {
  if (!sw) return;
  for (size_t k = 0; k < sw->n_key; k++) {
    free(sw->key[k].text);
    free(sw->key[k].source);
    free_items(sw->key[k].item, sw->key[k].n);
  }
  free(sw->key);
  free_items(sw->zip, sw->n_zip);
  free(sw->zip_text);
  free(sw->zip_source);
  fib_scene_free(sw->scratch);
  if (sw->scene)
    for (size_t r = 0; r < sw->n_runs; r++) fib_scene_free(sw->scene[r]);
  free(sw->scene);
  free(sw->id);
  free(sw->cost);
  free(sw);
}

static int find_key(const sweep *sw, const char *key) {
  for (size_t k = 0; k < sw->n_key; k++)
    if (strcmp(sw->key[k].key, key) == 0) return (int)k;
  return -1;
}

/* [sweep] KEY = a, b, c */
static int on_sweep(void *ctx, const char *section, const char *name, const char *value,
                    const char *source, int line, char *why, size_t len) {
  sweep *sw = ctx;
  (void)section;
  char sv[80];
  if (strcmp(name, "output.file") == 0)
    return fib_error_raise(FIB_EKEY, why, len,
                           "output.file cannot be swept (a sweep writes one file: -o OUT.h5)");
  if (strlen(name) >= sizeof sw->key[0].key)
    return fib_error_raise(FIB_EKEY, why, len, "key name too long");
  if (!*value)
    return fib_error_raise(FIB_EVALUE, why, len, "empty list (give comma-separated values)");
  char **items;
  size_t n;
  int st = split(value, &items, &n);
  if (st == FIB_ERANGE)
    return fib_error_raise(st, why, len, "more than %d values", ITEMS_MAX);
  if (st) return fib_error_raise(st, why, len, "out of memory");
  if ((st = expand_ranges(name, &items, &n, why, len))) {
    free_items(items, n);
    return st;
  }
  char lib[1024];
  for (size_t i = 0; i < n && !st; i++) {
    if (!items[i][0]) {
      st = fib_error_raise(FIB_EVALUE, why, len, "value %zu of %zu is empty", i + 1, n);
      break;
    }
    int s = fib_scene_set(sw->scratch, name, items[i], lib, sizeof lib);
    if (s == FIB_EKEY) st = fib_error_raise(s, why, len, "%s", reason_of(lib, name));
    else if (s)
      st = fib_error_raise(s, why, len, "value %zu \"%s\": %s", i + 1,
                           show(items[i], sv, sizeof sv), reason_of(lib, name));
  }
  if (st) {
    free_items(items, n);
    return st;
  }
  if (sw->n_key == sw->cap_key) {
    size_t cap = sw->cap_key ? 2 * sw->cap_key : 8;
    skey *grown = realloc(sw->key, cap * sizeof *grown);
    if (!grown) {
      free_items(items, n);
      return fib_error_raise(FIB_ENOMEM, why, len, "out of memory");
    }
    sw->key = grown;
    sw->cap_key = cap;
  }
  skey *k = &sw->key[sw->n_key];
  memset(k, 0, sizeof *k);
  snprintf(k->key, sizeof k->key, "%s", name);
  k->item = items;
  k->n = n;
  k->line = line;
  k->text = dup_str(value);
  k->source = dup_str(source);
  if (!k->text || !k->source) {
    free(k->text);
    free(k->source);
    free_items(items, n);
    return fib_error_raise(FIB_ENOMEM, why, len, "out of memory");
  }
  sw->n_key++;
  return FIB_SUCCESS;
}

/* [sweep.zip] keys = KEY, KEY, ... */
static int on_zip(void *ctx, const char *section, const char *name, const char *value,
                  const char *source, int line, char *why, size_t len) {
  sweep *sw = ctx;
  (void)section;
  char sv[80];
  if (strcmp(name, "keys") != 0)
    return fib_error_raise(FIB_EKEY, why, len,
                           "unknown key \"%s\" in [sweep.zip] (known: keys)", show(name, sv, sizeof sv));
  char **items;
  size_t n;
  int st = split(value, &items, &n);
  if (st) return fib_error_raise(st, why, len, st == FIB_ENOMEM ? "out of memory" : "too many keys");
  for (size_t i = 0; i < n && !st; i++) {
    if (!items[i][0]) st = fib_error_raise(FIB_EVALUE, why, len, "key %zu of %zu is empty", i + 1, n);
    for (size_t j = 0; j < i && !st; j++)
      if (strcmp(items[i], items[j]) == 0)
        st = fib_error_raise(FIB_EVALUE, why, len, "\"%s\" is named twice",
                             show(items[i], sv, sizeof sv));
  }
  if (!st && n < 2)
    st = fib_error_raise(FIB_EVALUE, why, len, "a zip group needs at least two keys");
  if (!st && (!(sw->zip_text = dup_str(value)) || !(sw->zip_source = dup_str(source))))
    st = fib_error_raise(FIB_ENOMEM, why, len, "out of memory");
  if (st) {
    free_items(items, n);
    return st;
  }
  sw->zip = items;
  sw->n_zip = n;
  sw->zip_line = line;
  return FIB_SUCCESS;
}

int sweep_attach(sweep *sw, fib_ini *ini) {
  if (!sw || !ini) return FIB_EINVAL;
  int st = fib_ini_allow_section(ini, "sweep", on_sweep, sw);
  return st ? st : fib_ini_allow_section(ini, "sweep.zip", on_zip, sw);
}

/* ---- resolved values, ids ------------------------------------------------ */

uint64_t sweep_fnv1a(uint64_t h, const void *data, size_t n) {
  const unsigned char *p = data;
  for (size_t i = 0; i < n; i++) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

void sweep_hex(uint64_t h, char out[SWEEP_ID_LEN]) {
  static const char hex[] = "0123456789abcdef";
  for (int i = 15; i >= 0; i--) {
    out[i] = hex[h & 15];
    h >>= 4;
  }
  out[16] = '\0';
}

int sweep_value(const fib_scene *s, const char *key, fib_scene_value *v) {
  size_t n = fib_scene_value_count(s);
  for (size_t i = 0; i < n; i++)
    if (fib_scene_value_at(s, i, v) == FIB_SUCCESS && strcmp(v->key, key) == 0) return 1;
  return 0;
}

char *sweep_resolved_text(const fib_scene *s) {
  size_t n = fib_scene_value_count(s), used = 0, cap = 1024;
  char *t = malloc(cap);
  if (!t) return NULL;
  t[0] = '\0';
  for (size_t i = 0; i < n; i++) {
    fib_scene_value v;
    /* where the output goes and how many threads compute it are not the run */
    if (fib_scene_value_at(s, i, &v) != FIB_SUCCESS || strcmp(v.key, "output.file") == 0 ||
        strcmp(v.key, "run.threads") == 0)
      continue;
    char val[FIB_PATH_MAX + 32];
    size_t kl = strlen(v.key);
    if (kl >= 8 && strcmp(v.key + kl - 8, ".initial") == 0) {
      /* fiber.initial names a file: the id hashes its beads, not its name
       * (and a straight fiber, "none", adds nothing, so ids of scenes
       * without the key are those they always were). */
      if (strcmp(v.s, "none") == 0) continue;
      size_t f = 0;
      if (strncmp(v.key, "fiber.", 6) == 0 && isdigit((unsigned char)v.key[6])) f = (size_t)atol(v.key + 6) - 1;
      const fib_fiber_spec *fs = f < s->n_fibers ? &s->fiber[f] : NULL;
      uint64_t h = SWEEP_FNV_OFFSET;
      for (long b = 0; fs && fs->init_r && b < 3 * fs->N; b++) {
        char num[40];
        int k = snprintf(num, sizeof num, "%.17g\n", fs->init_r[b]);
        h = sweep_fnv1a(h, num, (size_t)k);
      }
      char hex[SWEEP_ID_LEN];
      sweep_hex(h, hex);
      snprintf(val, sizeof val, "beads:%s", hex);
    } else if (v.kind == FIB_VALUE_INT) snprintf(val, sizeof val, "%ld", v.i);
    else if (v.kind == FIB_VALUE_REAL) snprintf(val, sizeof val, "%.17g", v.x);
    else
      snprintf(val, sizeof val, "%s",
               strcmp(v.key, "model.rung") == 0 && s->rung_resolved[0] ? s->rung_resolved : v.s);
    size_t need = used + strlen(v.key) + strlen(val) + 3;
    if (need > cap) {
      while (cap < need) cap *= 2;
      char *grown = realloc(t, cap);
      if (!grown) {
        free(t);
        return NULL;
      }
      t = grown;
    }
    used += (size_t)sprintf(t + used, "%s=%s\n", v.key, val);
  }
  return t;
}

/* ---- expansion ------------------------------------------------------------- */

size_t sweep_runs(const sweep *sw) { return sw->n_runs; }
size_t sweep_keys(const sweep *sw) { return sw->n_key; }
const char *sweep_key(const sweep *sw, size_t k) { return sw->key[k].key; }
int sweep_key_zipped(const sweep *sw, size_t k) { return sw->key[k].zip; }
/* The item of key k in run r: mixed radix, the last factor fastest; the
 * zipped keys share one digit, taken at the first of them in file order.
 * Computed, not stored, so that a sweep of 10^6 runs can be listed without
 * memory per run (sweep_count). */
static size_t item_digit(const sweep *sw, size_t r, size_t k) {
  size_t nk = sw->n_key, zip_first = nk, rest = r;
  for (size_t j = 0; j < nk && zip_first == nk; j++)
    if (sw->key[j].zip) zip_first = j;
  size_t want = sw->key[k].zip ? zip_first : k;
  for (size_t j = nk; j-- > 0;) {
    const skey *K = &sw->key[j];
    if (K->zip && j != zip_first) continue;
    size_t digit = rest % K->n;
    rest /= K->n;
    if (j == want) return digit;
  }
  return 0;
}

const char *sweep_item(const sweep *sw, size_t run, size_t k) {
  return sw->key[k].item[item_digit(sw, run, k)];
}
const fib_scene *sweep_scene(const sweep *sw, size_t run) { return sw->scene[run]; }
const char *sweep_id(const sweep *sw, size_t run) { return sw->id[run]; }
double sweep_cost(const sweep *sw, size_t run) { return sw->cost[run]; }

char *sweep_point_text(const sweep *sw, size_t run, char *buf, size_t len) {
  size_t used = 0;
  buf[0] = '\0';
  for (size_t k = 0; k < sw->n_key && used + 1 < len; k++) {
    int n = snprintf(buf + used, len - used, "%s%s = %s", k ? ", " : "", sw->key[k].key,
                     sweep_item(sw, run, k));
    if (n < 0) break;
    used += (size_t)n;
  }
  if (used >= len && len > 4) memcpy(buf + len - 4, "...", 4);
  return buf;
}

/* Mark the zip group; FIB_SUCCESS or an error at the [sweep.zip] line. */
static int check_zip(sweep *sw, char *msg, size_t len) {
  if (!sw->n_zip) return FIB_SUCCESS;
  char sv[80], sn[80];
  show(sw->zip_text, sv, sizeof sv);
  int first = -1;
  for (size_t i = 0; i < sw->n_zip; i++) {
    int k = find_key(sw, sw->zip[i]);
    if (k < 0)
      return fib_error_raise(FIB_EKEY, msg, len,
                             "%s:%d: sweep.zip.keys = %s: \"%s\" is not a key of [sweep] (zip "
                             "keys must also be listed there)",
                             sw->zip_source, sw->zip_line, sv, show(sw->zip[i], sn, sizeof sn));
    sw->key[k].zip = 1;
    if (first < 0) first = k;
    const skey *a = &sw->key[first], *b = &sw->key[k];
    if (a->n != b->n)
      return fib_error_raise(FIB_EVALUE, msg, len,
                             "%s:%d: sweep.zip.keys = %s: zipped lists differ in length: %s has "
                             "%zu values (line %d), %s has %zu (line %d)",
                             sw->zip_source, sw->zip_line, sv, a->key, a->n, a->line, b->key,
                             b->n, b->line);
  }
  return FIB_SUCCESS;
}

/* A value given twice in the list of a key that is not zipped (a zipped key may
 * repeat values: the group's tuples are checked as scenes). */
static int check_repeats(const sweep *sw, char *msg, size_t len) {
  char sv[80], st[80];
  for (size_t k = 0; k < sw->n_key; k++) {
    const skey *K = &sw->key[k];
    if (K->zip) continue;
    for (size_t i = 1; i < K->n; i++)
      for (size_t j = 0; j < i; j++)
        if (strcmp(K->item[i], K->item[j]) == 0)
          return fib_error_raise(FIB_EVALUE, msg, len,
                                 "%s:%d: sweep.%s = %s: value %zu \"%s\" repeats value %zu",
                                 K->source, K->line, K->key, show(K->text, st, sizeof st), i + 1,
                                 show(K->item[i], sv, sizeof sv), j + 1);
  }
  return FIB_SUCCESS;
}

/* Report a validation failure of run r: at the place where the offending key
 * (or, for fiber.K.x, the fiber.x it inherits) was given. */
static int report_run(const sweep *sw, const fib_ini *ini, const char *file, size_t r,
                      int st, const char *bad, const char *why, char *msg, size_t len) {
  char point[240], sv[80], parent[80] = "";
  sweep_point_text(sw, r, point, sizeof point);
  const char *last = strrchr(bad, '.');
  if (strncmp(bad, "fiber.", 6) == 0 && last && last != bad + 5)
    snprintf(parent, sizeof parent, "fiber%s", last);
  const char *cand[2] = {bad, parent};
  for (int c = 0; c < 2; c++) {
    if (!cand[c][0]) continue;
    int k = find_key(sw, cand[c]);
    if (k >= 0)
      return fib_error_raise(st, msg, len, "%s:%d: %s = %s: %s (run %zu of %zu: %s)",
                             sw->key[k].source, sw->key[k].line, cand[c],
                             show(sweep_item(sw, r, (size_t)k), sv, sizeof sv),
                             reason_of(why, bad), r + 1, sw->n_runs, point);
  }
  for (int c = 0; c < 2; c++) {
    const char *src, *val;
    int line;
    if (cand[c][0] && fib_ini_origin(ini, cand[c], &src, &line, &val) && line > 0)
      return fib_error_raise(st, msg, len, "%s:%d: %s = %s: %s (run %zu of %zu: %s)", src, line,
                             cand[c], show(val, sv, sizeof sv), reason_of(why, bad), r + 1,
                             sw->n_runs, point);
  }
  return fib_error_raise(st, msg, len, "%s: run %zu of %zu (%s): %s", file, r + 1, sw->n_runs,
                         point[0] ? point : "the base scene", why);
}

static double expected_cost(const fib_scene *s) {
  double B = (double)fib_scene_beads(s), speed = 1;
  if (strcmp(s->flow_type, "poiseuille") == 0) speed = fabs(s->vm);
  else if (strcmp(s->flow_type, "shear") == 0) speed = fabs(s->shear_rate) * s->h;
  if (!(speed > 1e-3)) speed = 1e-3;
  return s->t_end * speed * B * B;
}

typedef struct id_row {
  const char *id;
  size_t run;
} id_row;

static int by_id(const void *a, const void *b) {
  const id_row *x = a, *y = b;
  int c = strcmp(x->id, y->id);
  return c ? c : (x->run < y->run ? -1 : x->run > y->run);
}

int sweep_count(sweep *sw, const char *file, char *msg, size_t len) {
  if (!sw || !file) return fib_error_raise(FIB_EINVAL, msg, len, "sweep_count: NULL argument");
  int st = check_zip(sw, msg, len);
  if (!st) st = check_repeats(sw, msg, len);
  if (st) return st;
  /* Factors: every key not zipped, and the zip group at its first key. */
  size_t n_runs = 1;
  int zip_seen = 0;
  for (size_t k = 0; k < sw->n_key; k++) {
    if (sw->key[k].zip && zip_seen) continue;
    zip_seen |= sw->key[k].zip;
    if (n_runs > SWEEP_RUNS_MAX / sw->key[k].n)
      return fib_error_raise(FIB_ERANGE, msg, len, "%s: the sweep has more than %d runs", file,
                             SWEEP_RUNS_MAX);
    n_runs *= sw->key[k].n;
  }
  sw->n_runs = n_runs;
  return FIB_SUCCESS;
}

int sweep_build(sweep *sw, const fib_ini *ini, const char *file, size_t r, fib_scene **out,
                char id[SWEEP_ID_LEN], char *msg, size_t len) {
  *out = NULL;
  const fib_scene *base = fib_ini_scene(ini);
  char why[1024], bad[64], sv[80];
  int st = FIB_SUCCESS;
  fib_scene *s = fib_scene_clone(base);
  if (!s) return fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory", file);
  for (size_t k = 0; k < sw->n_key && !st; k++) {
    const skey *K = &sw->key[k];
    const char *item = sweep_item(sw, r, k);
    int s1 = fib_scene_set(s, K->key, item, why, sizeof why);
    if (s1)
      st = fib_error_raise(s1, msg, len, "%s:%d: %s = %s: %s (run %zu)", K->source, K->line,
                           K->key, show(item, sv, sizeof sv), reason_of(why, K->key), r + 1);
  }
  if (!st) {
    bad[0] = '\0';
    int s2 = fib_scene_validate(s, bad, sizeof bad, why, sizeof why);
    if (s2) st = report_run(sw, ini, file, r, s2, bad, why, msg, len);
  }
  if (!st) {
    /* What the run itself refuses is bad input too, found before anything runs. */
    int s3;
    fib_run *run = fib_run_alloc(s, &s3, why, sizeof why);
    if (!run) st = report_run(sw, ini, file, r, s3, "", why, msg, len);
    fib_run_free(run);
  }
  if (!st) {
    char *text = sweep_resolved_text(s);
    if (!text) st = fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory", file);
    else {
      sweep_hex(sweep_fnv1a(SWEEP_FNV_OFFSET, text, strlen(text)), id);
      free(text);
    }
  }
  if (!st) {
    /* output.file names the run's place in the sweep file (not part of the id). */
    char where[SWEEP_ID_LEN + 8];
    snprintf(where, sizeof where, "/runs/%s", id);
    if ((st = fib_scene_set(s, "output.file", where, why, sizeof why)) != FIB_SUCCESS ||
        (st = fib_scene_validate(s, NULL, 0, why, sizeof why)) != FIB_SUCCESS)
      st = fib_error_raise(st, msg, len, "%s: run %zu: %s", file, r + 1, why);
  }
  if (st) {
    fib_scene_free(s);
    return st;
  }
  *out = s;
  return FIB_SUCCESS;
}

int sweep_expand(sweep *sw, const fib_ini *ini, const char *file, char *msg, size_t len) {
  if (!sw || !ini || !file) return fib_error_raise(FIB_EINVAL, msg, len, "sweep_expand: NULL argument");
  if (sw->scene) return fib_error_raise(FIB_EINVAL, msg, len, "sweep_expand: called twice");
  int st = sweep_count(sw, file, msg, len);
  if (st) return st;
  size_t n_runs = sw->n_runs;
  sw->scene = calloc(n_runs, sizeof *sw->scene);
  sw->id = calloc(n_runs, sizeof *sw->id);
  sw->cost = calloc(n_runs, sizeof *sw->cost);
  id_row *rows = calloc(n_runs, sizeof *rows);
  if (!sw->scene || !sw->id || !sw->cost || !rows) {
    free(rows);
    return fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory for %zu runs", file, n_runs);
  }
  for (size_t r = 0; r < n_runs && !st; r++) {
    st = sweep_build(sw, ini, file, r, &sw->scene[r], sw->id[r], msg, len);
    if (st) break;
    sw->cost[r] = expected_cost(sw->scene[r]);
    rows[r].id = sw->id[r];
    rows[r].run = r;
  }
  if (!st) {
    qsort(rows, n_runs, sizeof *rows, by_id);
    for (size_t i = 1; i < n_runs && !st; i++)
      if (strcmp(rows[i].id, rows[i - 1].id) == 0) {
        char p1[160], p2[160];
        st = fib_error_raise(FIB_EVALUE, msg, len,
                             "%s: runs %zu (%s) and %zu (%s) are the same scene (id %s): "
                             "remove the repeated value",
                             file, rows[i - 1].run + 1, sweep_point_text(sw, rows[i - 1].run, p1, sizeof p1),
                             rows[i].run + 1, sweep_point_text(sw, rows[i].run, p2, sizeof p2),
                             rows[i].id);
      }
  }
  free(rows);
  return st;
}

size_t sweep_warnings(const sweep *sw, const fib_ini *ini, void (*say)(void *ctx, const char *line),
                      void *ctx) {
  char line[1024], sl[80], si[80];
  int k = find_key(sw, "run.rtol");
  if (k < 0) {
    if (!driver_rtol_warning(ini, line, sizeof line)) return 0;
    say(ctx, line);
    return 1;
  }
  /* Items passed fib_scene_set, so they are numbers; "0.1" and "1e-1" (a zip
   * group may hold both) are one value and one warning. */
  const skey *K = &sw->key[k];
  size_t n = 0;
  for (size_t i = 0; i < K->n; i++) {
    double x = strtod(K->item[i], NULL);
    const char *why = driver_rtol_advice(x);
    int seen = 0;
    for (size_t j = 0; j < i && !seen; j++) seen = strtod(K->item[j], NULL) == x;
    if (!why || seen) continue;
    snprintf(line, sizeof line, "%s:%d: sweep.run.rtol = %s: value %zu \"%s\": %s", K->source, K->line,
             show(K->text, sl, sizeof sl), i + 1, show(K->item[i], si, sizeof si), why);
    say(ctx, line);
    n++;
  }
  return n;
}

typedef struct cost_row {
  double cost;
  size_t run;
} cost_row;

static int by_cost(const void *a, const void *b) {
  const cost_row *x = a, *y = b;
  if (x->cost != y->cost) return x->cost > y->cost ? -1 : 1;
  return x->run < y->run ? -1 : x->run > y->run;
}

void sweep_order(const sweep *sw, size_t *order) {
  cost_row *rows = malloc((sw->n_runs ? sw->n_runs : 1) * sizeof *rows);
  if (!rows) { /* out of memory: run order is a fine order too */
    for (size_t r = 0; r < sw->n_runs; r++) order[r] = r;
    return;
  }
  for (size_t r = 0; r < sw->n_runs; r++) rows[r] = (cost_row){sw->cost[r], r};
  qsort(rows, sw->n_runs, sizeof *rows, by_cost);
  for (size_t r = 0; r < sw->n_runs; r++) order[r] = rows[r].run;
  free(rows);
}

/* ---- the vm = 1 equivalent ------------------------------------------------- */

size_t sweep_equivalent(const fib_scene *s, sweep_equiv *eq, size_t max) {
  const double alpha = s->vm;
  if (!(alpha > 0) || !isfinite(alpha)) return 0;
  size_t n = fib_scene_value_count(s), m = 0;
  for (size_t i = 0; i < n && m < max; i++) {
    fib_scene_value v;
    if (fib_scene_value_at(s, i, &v) != FIB_SUCCESS || v.kind != FIB_VALUE_REAL || !v.unit)
      continue;
    double x;
    /* Time in d/v_m grows with the reference speed; velocities (v_m, v_m/d)
     * and forces (f0 = pi eta d v_m: k in f0/d, A in f0 d^2, repulsion in f0)
     * shrink with it. */
    if (strcmp(v.unit, "d/v_m") == 0) x = v.x * alpha;
    else if (strncmp(v.unit, "f0", 2) == 0 || strcmp(v.unit, "v_m") == 0 ||
             strcmp(v.unit, "v_m/d") == 0)
      x = v.x / alpha;
    else continue;
    snprintf(eq[m].key, sizeof eq[m].key, "equivalent.%s", v.key);
    eq[m].x = x;
    m++;
  }
  return m;
}

fib_scene *sweep_equivalent_scene(const fib_scene *s) {
  sweep_equiv eq[SWEEP_EQUIV_MAX];
  size_t n = sweep_equivalent(s, eq, SWEEP_EQUIV_MAX);
  fib_scene *e = n ? fib_scene_clone(s) : NULL;
  if (!e) return NULL;
  char val[64], why[512];
  for (size_t i = 0; i < n; i++) {
    snprintf(val, sizeof val, "%.17g", eq[i].x);
    if (fib_scene_set(e, eq[i].key + strlen("equivalent."), val, why, sizeof why)) {
      fib_scene_free(e);
      return NULL;
    }
  }
  if (fib_scene_validate(e, NULL, 0, why, sizeof why)) {
    fib_scene_free(e);
    return NULL;
  }
  return e;
}
