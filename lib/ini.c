/* fib_ini.c -- scene files and --set overrides (fib_ini.h).
 *
 * libinih does the INI syntax.  Its handler is not told the line number in
 * the Debian build (INI_HANDLER_LINENO = 0), so the text is fed through our
 * own fgets-like reader (ini_parse_stream) that counts lines: the handler runs
 * right after the reader returned the line it is parsing, so the reader's
 * count is the handler's line.  The reader also drops indentation (inih
 * would otherwise take an indented line as a continuation of the previous
 * value, configparser style) and refuses over-long lines instead of letting
 * inih silently split them.
 */
#include <ctype.h>
#include <errno.h>
#include <ini.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fib_ini.h"
#include "fib_output.h"
#include "fib_status.h"

#define EXTRA_MAX 8
#define FILE_MAX_BYTES (1L << 20) /* a scene file is a few hundred bytes */

typedef struct origin {
  char *key;    /* --set name */
  char *source; /* file name, "--set" or an option */
  int line;     /* 0 for options */
  char *value;  /* as given */
} origin;

typedef struct extra {
  char section[64];
  fib_ini_section_fn *fn;
  void *ctx;
} extra;

struct fib_ini {
  fib_scene *scene;
  char *text;
  size_t text_len, text_cap;
  origin *orig;
  size_t n_orig, cap_orig;
  extra extra[EXTRA_MAX];
  size_t n_extra;
};

/* The state of one parse: the text, the line counter, the first error. */
typedef struct parse {
  fib_ini *ini;
  const char *name;       /* file name for messages */
  const char *p, *end;    /* unread text */
  int line;               /* line most recently handed to inih */
  int err_status, err_line;
  char *msg;
  size_t len;
} parse;

/* A value for a message: at most 60 characters, control characters as '?'
 * (the one-line rule), as the library's own messages show values. */
static const char *show(const char *v, char *buf, size_t len) {
  /* At most 60 bytes of v, non-printable bytes as \xNN (fib_output_quote). */
  char cut[64];
  size_t n = strlen(v);
  snprintf(cut, sizeof cut, "%.60s", v);
  fib_output_quote(cut, buf, len > 4 ? len - 3 : len);
  if (n > 60) strcat(buf, "...");
  return buf;
}

static char *dup_str(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

static int append_text(fib_ini *ini, const char *t, size_t n, int newline) {
  size_t need = ini->text_len + n + 2;
  if (need > ini->text_cap) {
    size_t cap = ini->text_cap ? ini->text_cap : 256;
    while (cap < need) cap *= 2;
    char *grown = realloc(ini->text, cap);
    if (!grown) return FIB_ENOMEM;
    ini->text = grown;
    ini->text_cap = cap;
  }
  memcpy(ini->text + ini->text_len, t, n);
  ini->text_len += n;
  if (newline && (n == 0 || t[n - 1] != '\n')) ini->text[ini->text_len++] = '\n';
  ini->text[ini->text_len] = '\0';
  return FIB_SUCCESS;
}

fib_ini *fib_ini_alloc(void) {
  fib_ini *ini = calloc(1, sizeof *ini);
  if (!ini) return NULL;
  ini->scene = fib_scene_alloc();
  if (!ini->scene || append_text(ini, "", 0, 0)) {
    fib_ini_free(ini);
    return NULL;
  }
  return ini;
}

void fib_ini_free(fib_ini *ini) {
  if (!ini) return;
  for (size_t i = 0; i < ini->n_orig; i++) {
    free(ini->orig[i].key);
    free(ini->orig[i].source);
    free(ini->orig[i].value);
  }
  free(ini->orig);
  free(ini->text);
  fib_scene_free(ini->scene);
  free(ini);
}

fib_scene *fib_ini_scene(const fib_ini *ini) { return ini->scene; }
const char *fib_ini_text(const fib_ini *ini) { return ini->text; }

int fib_ini_allow_section(fib_ini *ini, const char *section, fib_ini_section_fn *fn,
                            void *ctx) {
  if (!ini || !section || !fn || strlen(section) >= sizeof ini->extra[0].section)
    return FIB_EINVAL;
  if (ini->n_extra == EXTRA_MAX) return FIB_ENOMEM;
  extra *e = &ini->extra[ini->n_extra++];
  memcpy(e->section, section, strlen(section) + 1);
  e->fn = fn;
  e->ctx = ctx;
  return FIB_SUCCESS;
}

static origin *find_origin(const fib_ini *ini, const char *key) {
  for (size_t i = 0; i < ini->n_orig; i++)
    if (strcmp(ini->orig[i].key, key) == 0) return &ini->orig[i];
  return NULL;
}

int fib_ini_origin(const fib_ini *ini, const char *key, const char **source, int *line,
                     const char **value) {
  const origin *o = ini && key ? find_origin(ini, key) : NULL;
  if (!o) return 0;
  if (source) *source = o->source;
  if (line) *line = o->line;
  if (value) *value = o->value;
  return 1;
}

/* Record (or, for a later override, replace) where key was given. */
static int note_origin(fib_ini *ini, const char *key, const char *source, int line,
                       const char *value) {
  origin *o = find_origin(ini, key);
  if (!o) {
    if (ini->n_orig == ini->cap_orig) {
      size_t cap = ini->cap_orig ? 2 * ini->cap_orig : 32;
      origin *grown = realloc(ini->orig, cap * sizeof *grown);
      if (!grown) return FIB_ENOMEM;
      ini->orig = grown;
      ini->cap_orig = cap;
    }
    o = &ini->orig[ini->n_orig];
    *o = (origin){NULL, NULL, 0, NULL};
    if (!(o->key = dup_str(key))) return FIB_ENOMEM;
    ini->n_orig++;
  }
  char *s = dup_str(source), *v = dup_str(value);
  if (!s || !v) {
    free(s);
    free(v);
    return FIB_ENOMEM;
  }
  free(o->source);
  free(o->value);
  o->source = s;
  o->value = v;
  o->line = line;
  return FIB_SUCCESS;
}

/* The reason part of a library message "KEY = VALUE: reason" (VALUE bare or
 * quoted), so that an override can be reported as "--set KEY=VALUE: reason".
 * The value is matched as the library shows it; a message of another shape is
 * returned whole. */
static const char *reason_of(const char *msg, const char *key, const char *value) {
  size_t kn = strlen(key);
  if (strncmp(msg, key, kn) != 0 || strncmp(msg + kn, " = ", 3) != 0) return msg;
  const char *v = msg + kn + 3;
  char sv[80];
  show(value, sv, sizeof sv);
  size_t vn = strlen(sv);
  if (v[0] == '"' && strncmp(v + 1, sv, vn) == 0 && strncmp(v + 1 + vn, "\": ", 3) == 0)
    return v + vn + 4;
  if (strncmp(v, sv, vn) == 0 && strncmp(v + vn, ": ", 2) == 0) return v + vn + 2;
  /* Validation messages show the resolved value (e.g. "15" for "15.0"). */
  const char *colon = strstr(v, ": ");
  return colon ? colon + 2 : msg;
}

static int is_extra(const fib_ini *ini, const char *section) {
  for (size_t i = 0; i < ini->n_extra; i++)
    if (strcmp(ini->extra[i].section, section) == 0) return 1;
  return 0;
}

/* A section of the scene: the section part of a key of the table, or fiber.K. */
static int scene_section(const char *section) {
  if (strncmp(section, "fiber.", 6) == 0 && section[6] > '0' && section[6] <= '9' &&
      strspn(section + 6, "0123456789") == strlen(section + 6))
    return 1;
  const fib_scene_keyinfo *k = fib_scene_keys();
  size_t n = strlen(section);
  for (size_t i = 0; k[i].key; i++)
    if (strncmp(k[i].key, section, n) == 0 && k[i].key[n] == '.' && !strchr(k[i].key + n + 1, '.'))
      return 1;
  return 0;
}

/* Apply key = value from `source` (line > 0: a file line).  On error the
 * library's or the extra handler's reason is left in why and the status
 * returned; `full` says whether why already is "KEY = VALUE: reason". */
static int apply(fib_ini *ini, const char *section, const char *name, const char *key,
                 const char *value, const char *source, int line, char *why, size_t len,
                 int *full) {
  *full = 0;
  for (size_t i = 0; i < ini->n_extra; i++)
    if (strcmp(ini->extra[i].section, section) == 0) {
      why[0] = '\0';
      int st = ini->extra[i].fn(ini->extra[i].ctx, section, name, value, source, line, why,
                                len);
      return st ? st : note_origin(ini, key, source, line, value);
    }
  int st = fib_scene_set(ini->scene, key, value, why, len);
  if (st) {
    *full = 1;
    return st;
  }
  return note_origin(ini, key, source, line, value);
}

/* Record the first error of a parse as "NAME:LINE: ...". */
static void parse_error(parse *ps, int status, int line, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
static void parse_error(parse *ps, int status, int line, const char *fmt, ...) {
  if (ps->err_status) return;
  ps->err_status = status;
  ps->err_line = line;
  char body[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(body, sizeof body, fmt, ap);
  va_end(ap);
  fib_error_raise(status, ps->msg, ps->len, "%s:%d: %s", ps->name, line, body);
}

/* fgets for ini_parse_stream over text in memory: one line per call, counted,
 * without its indentation; a line that does not fit num - 1 bytes is an error
 * (inih is then handed a blank line). */
static char *read_line(char *str, int num, void *stream) {
  parse *ps = stream;
  if (ps->p >= ps->end) return NULL;
  const char *nl = memchr(ps->p, '\n', (size_t)(ps->end - ps->p));
  const char *stop = nl ? nl + 1 : ps->end;
  const char *q = ps->p;
  ps->line++;
  while (q < stop && (*q == ' ' || *q == '\t')) q++;
  size_t n = (size_t)(stop - q);
  if (num < 3 || n > (size_t)num - 1) {
    parse_error(ps, FIB_EVALUE, ps->line, "line longer than %d characters", num - 3);
    n = 0;
  }
  /* A carriage return that does not end a CRLF line: old Mac line endings
   * would make the whole file one line, whose keys inih drops silently. */
  int bare_cr = 0;
  for (const char *c = q; n && c < q + n; c++)
    if (*c == '\r' && !(c + 1 < stop && c[1] == '\n') && !(c + 1 == stop && !nl)) bare_cr = 1;
  if (bare_cr) {
    parse_error(ps, FIB_EVALUE, ps->line,
                "a carriage return without a line feed (CR line endings): save the file with "
                "LF (or CRLF) line endings");
    n = 0;
  }
  /* "[run] t_end = 100": inih takes the section and drops the rest of the
   * line; refuse it rather than run with the key's default. */
  if (n && *q == '[') {
    const char *close = memchr(q, ']', n);
    const char *r = close ? close + 1 : q + n;
    while (r < q + n && (*r == ' ' || *r == '\t' || *r == '\r' || *r == '\n')) r++;
    if (close && r < q + n && *r != ';' && *r != '#') {
      char head[64], rest[64], hb[96], rb[96];
      size_t hn = (size_t)(close + 1 - q), rn = (size_t)(q + n - r);
      while (rn > 0 && (r[rn - 1] == '\n' || r[rn - 1] == '\r' || r[rn - 1] == ' ')) rn--;
      snprintf(head, sizeof head, "%.*s", (int)(hn < 60 ? hn : 60), q);
      snprintf(rest, sizeof rest, "%.*s", (int)(rn < 60 ? rn : 60), r);
      parse_error(ps, FIB_EVALUE, ps->line,
                  "\"%s\" after the section header %s: put each key on its own line below it",
                  show(rest, rb, sizeof rb), show(head, hb, sizeof hb));
      n = 0;
    }
  }
  memcpy(str, q, n);
  str[n] = '\0';
  ps->p = stop;
  return str;
}

static void trim(char *s) {
  size_t n = strlen(s), i = 0;
  while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) s[--n] = '\0';
  while (s[i] == ' ' || s[i] == '\t') i++;
  memmove(s, s + i, n - i + 1);
}

/* inih handler: section.name = value at line ps->line. */
static int on_key(void *user, const char *section_in, const char *name, const char *value) {
  parse *ps = user;
  fib_ini *ini = ps->ini;
  if (ps->err_status) return 0; /* the first error is the one reported */
  char section[96], key[192], sv[80], sn[80];
  snprintf(section, sizeof section, "%s", section_in);
  trim(section); /* "[ fiber ]" means [fiber] */
  if (!section[0]) {
    parse_error(ps, FIB_EKEY, ps->line,
                "%s = \"%s\": key outside any section (put it under [fiber], [run], ...)",
                show(name, sn, sizeof sn), show(value, sv, sizeof sv));
    return 0;
  }
  snprintf(key, sizeof key, "%s.%s", section, name);
  /* The library splits a key at its last dot, so a dotted name in a scene
   * section would silently land in another section: refuse it here, where
   * the section is known. */
  if (strchr(name, '.') && !is_extra(ini, section)) {
    char sk[80];
    if (scene_section(section))
      parse_error(ps, FIB_EKEY, ps->line, "%s = \"%s\": unknown key \"%s\" in [%s] (key names have no dots)",
                  show(key, sk, sizeof sk), show(value, sv, sizeof sv), show(name, sn, sizeof sn),
                  section);
    else
      parse_error(ps, FIB_EKEY, ps->line, "%s = \"%s\": unknown section [%s]",
                  show(key, sk, sizeof sk), show(value, sv, sizeof sv), section);
    return 0;
  }
  /* A key once per file: a second one is almost always an edit gone wrong. */
  const origin *o = find_origin(ini, key);
  if (o && o->line > 0 && strcmp(o->source, ps->name) == 0) {
    char lines[64];
    snprintf(lines, sizeof lines, "lines %d and %d", o->line, ps->line);
    char sk[80];
    parse_error(ps, FIB_EKEY, ps->line, "%s = \"%s\": given twice in this file (%s)",
                show(key, sk, sizeof sk), show(value, sv, sizeof sv), lines);
    return 0;
  }
  char why[768];
  int full;
  int st = apply(ini, section, name, key, value, ps->name, ps->line, why, sizeof why, &full);
  if (st) {
    char sk[80];
    /* inih ends a value at " ;" only: a '#' after a value is part of it. */
    const char *hint = strchr(value, '#') ? " (comments after a value start with \" ;\")" : "";
    if (full) parse_error(ps, st, ps->line, "%s%s", why, hint);
    else
      parse_error(ps, st, ps->line, "%s = %s: %s", show(key, sk, sizeof sk),
                  show(value, sv, sizeof sv), why[0] ? why : fib_strerror(st));
    return 0;
  }
  return 1;
}

/* The text of line `line` (1-based) of [t, end), for syntax messages. */
static void line_text(const char *t, const char *end, int line, char *buf, size_t len) {
  for (int l = 1; l < line && t < end; l++) {
    const char *nl = memchr(t, '\n', (size_t)(end - t));
    t = nl ? nl + 1 : end;
  }
  const char *nl = memchr(t, '\n', (size_t)(end - t));
  size_t n = (size_t)((nl ? nl : end) - t);
  while (n > 0 && (t[n - 1] == '\r' || t[n - 1] == ' ' || t[n - 1] == '\t')) n--;
  while (n > 0 && (*t == ' ' || *t == '\t')) t++, n--;
  char raw[256];
  if (n >= sizeof raw) n = sizeof raw - 1;
  memcpy(raw, t, n);
  raw[n] = '\0';
  show(raw, buf, len);
}

static int parse_text(fib_ini *ini, const char *name, const char *text, size_t n,
                      char *msg, size_t len) {
  parse ps = {ini, name, text, text + n, 0, 0, 0, msg, len};
  int ret = ini_parse_stream(read_line, &ps, on_key, &ps);
  if (ret == -2) return fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory", name);
  if (ret > 0 && (!ps.err_status || ret < ps.err_line)) {
    /* An error of inih's own: a line that is neither [section] nor key = value. */
    char lt[80];
    line_text(text, text + n, ret, lt, sizeof lt);
    return fib_error_raise(FIB_EVALUE, msg, len,
                           "%s:%d: syntax error: \"%s\" is neither [section] nor key = value",
                           name, ret, lt);
  }
  if (ps.err_status) return ps.err_status;
  return append_text(ini, text, n, 1)
             ? fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory", name)
             : FIB_SUCCESS;
}

int fib_ini_read_text(fib_ini *ini, const char *name, const char *text, char *msg,
                        size_t len) {
  if (!ini || !name || !text) return fib_error_raise(FIB_EINVAL, msg, len, "no reader or text");
  return parse_text(ini, name, text, strlen(text), msg, len);
}

int fib_ini_load_text(const char *path, const char *what, char **text, size_t *n_out, char *msg,
                        size_t len) {
  if (!path || !what || !text) return fib_error_raise(FIB_EINVAL, msg, len, "no path");
  *text = NULL;
  FILE *fp = fopen(path, "rb");
  if (!fp) return fib_error_raise(FIB_EIO, msg, len, "%s: cannot read: %s", path, strerror(errno));
  char *buf = NULL;
  size_t n = 0, cap = 0;
  int st = FIB_SUCCESS;
  for (;;) {
    if (n + 4096 + 1 > cap) {
      cap = cap ? 2 * cap : 8192;
      char *grown = realloc(buf, cap);
      if (!grown) {
        st = fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory", path);
        break;
      }
      buf = grown;
    }
    size_t got = fread(buf + n, 1, 4096, fp);
    n += got;
    if (got < 4096) {
      if (ferror(fp))
        st = fib_error_raise(FIB_EIO, msg, len, "%s: cannot read: %s", path, strerror(errno));
      break;
    }
    if (n > (size_t)FILE_MAX_BYTES) {
      st = fib_error_raise(FIB_EIO, msg, len, "%s: larger than %ld bytes: not a %s", path,
                           FILE_MAX_BYTES, what);
      break;
    }
  }
  fclose(fp);
  if (!st) {
    buf[n] = '\0';
    const char *nul = memchr(buf, '\0', n);
    if (nul) {
      int line = 1;
      for (const char *c = buf; c < nul; c++) line += *c == '\n';
      st = fib_error_raise(FIB_EVALUE, msg, len, "%s:%d: NUL byte: not a text file", path, line);
    }
  }
  if (st) {
    free(buf);
    return st;
  }
  *text = buf;
  if (n_out) *n_out = n;
  return FIB_SUCCESS;
}

int fib_ini_read_file(fib_ini *ini, const char *path, char *msg, size_t len) {
  if (!ini || !path) return fib_error_raise(FIB_EINVAL, msg, len, "no reader or path");
  char *buf;
  size_t n;
  int st = fib_ini_load_text(path, "scene file", &buf, &n, msg, len);
  if (st) return st;
  st = parse_text(ini, path, buf, n, msg, len);
  free(buf);
  return st;
}

/* Apply an override key = value coming from `source` ("--set" or an option);
 * `shown` is how the error names it ("--set KEY=VALUE", "-o VALUE"). */
static int apply_override(fib_ini *ini, const char *source, const char *key,
                          const char *value, const char *shown, char *msg, size_t len) {
  char section[192];
  const char *dot = strrchr(key, '.');
  size_t ns = dot ? (size_t)(dot - key) : 0;
  if (ns >= sizeof section) ns = sizeof section - 1;
  memcpy(section, key, ns);
  section[ns] = '\0';
  char why[768];
  int full;
  int st = apply(ini, section, dot ? dot + 1 : key, key, value, source, 0, why, sizeof why,
                 &full);
  if (st)
    return fib_error_raise(st, msg, len, "%s: %s", shown,
                           full ? reason_of(why, key, value) : why[0] ? why : fib_strerror(st));
  return FIB_SUCCESS;
}

int fib_ini_set_arg(fib_ini *ini, const char *arg, char *msg, size_t len) {
  char sa[80];
  if (!ini || !arg) return fib_error_raise(FIB_EINVAL, msg, len, "no reader or argument");
  const char *eq = strchr(arg, '=');
  size_t kn = eq ? (size_t)(eq - arg) : 0;
  char key[192];
  if (!eq || kn >= sizeof key)
    return fib_error_raise(eq ? FIB_EKEY : FIB_EVALUE, msg, len,
                           "--set %s: expected section.key=value", show(arg, sa, sizeof sa));
  memcpy(key, arg, kn);
  key[kn] = '\0';
  trim(key);
  char *value = dup_str(eq + 1);
  if (!value) return fib_error_raise(FIB_ENOMEM, msg, len, "--set: out of memory");
  trim(value);
  char shown[192], sk[80], sv[80];
  snprintf(shown, sizeof shown, "--set %s=%s", show(key, sk, sizeof sk),
           show(value, sv, sizeof sv));
  int st = key[0] ? FIB_SUCCESS
                  : fib_error_raise(FIB_EKEY, msg, len, "%s: expected section.key=value", shown);
  if (!st) st = apply_override(ini, "--set", key, value, shown, msg, len);
  free(value);
  if (st) return st;
  if (append_text(ini, "--set ", 6, 0) || append_text(ini, arg, strlen(arg), 1))
    return fib_error_raise(FIB_ENOMEM, msg, len, "--set: out of memory");
  return FIB_SUCCESS;
}

int fib_ini_set_option(fib_ini *ini, const char *option, const char *key,
                         const char *value, char *msg, size_t len) {
  if (!ini || !option || !key || !value)
    return fib_error_raise(FIB_EINVAL, msg, len, "no reader, option or value");
  char shown[192], sv[80];
  snprintf(shown, sizeof shown, "%s %s", option, show(value, sv, sizeof sv));
  int st = apply_override(ini, option, key, value, shown, msg, len);
  if (st) return st;
  if (append_text(ini, option, strlen(option), 0) || append_text(ini, " ", 1, 0) ||
      append_text(ini, value, strlen(value), 1))
    return fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory", option);
  return FIB_SUCCESS;
}

/* Say `reason` about `key` where it was given: "FILE:LINE: KEY = VALUE: ",
 * "--set KEY=VALUE: " or "OPTION VALUE: ". */
static int report_at(const origin *o, int status, const char *reason, const char *note,
                     char *msg, size_t len) {
  char sv[80], sk[80];
  show(o->value, sv, sizeof sv);
  show(o->key, sk, sizeof sk);
  if (o->line > 0)
    return fib_error_raise(status, msg, len, "%s:%d: %s = %s: %s%s", o->source, o->line, sk, sv,
                           reason, note);
  if (strcmp(o->source, "--set") == 0)
    return fib_error_raise(status, msg, len, "--set %s=%s: %s%s", sk, sv, reason, note);
  return fib_error_raise(status, msg, len, "%s %s: %s%s", o->source, sv, reason, note);
}

/* Does msg name key as a whole word ("run.t_end", not "run.t_end2")? */
static int mentions(const char *msg, const char *key) {
  size_t n = strlen(key);
  for (const char *p = strstr(msg, key); p; p = strstr(p + 1, key)) {
    char before = p == msg ? ' ' : p[-1], after = p[n];
    if ((before == ' ' || before == '(') && (after == ' ' || after == '\0' || after == ',' ||
                                             after == ')' || after == ':'))
      return 1;
  }
  return 0;
}

int fib_ini_validate(fib_ini *ini, char *msg, size_t len) {
  char bad[64], why[1024];
  if (!ini) return fib_error_raise(FIB_EINVAL, msg, len, "no reader");
  int st = fib_scene_validate(ini->scene, bad, sizeof bad, why, sizeof why);
  if (!st) return FIB_SUCCESS;
  const origin *o = bad[0] ? find_origin(ini, bad) : NULL;
  if (o) return report_at(o, st, reason_of(why, bad, o->value), "", msg, len);
  /* fiber.K.x not given: it inherited fiber.x, which may have been. */
  const char *last = strrchr(bad, '.');
  if (strncmp(bad, "fiber.", 6) == 0 && last && last != bad + 5) {
    char parent[64], note[160];
    snprintf(parent, sizeof parent, "fiber%s", last);
    if ((o = find_origin(ini, parent))) {
      snprintf(note, sizeof note, " (%s inherits %s)", bad, parent);
      return report_at(o, st, reason_of(why, bad, ""), note, msg, len);
    }
  }
  /* The offending key holds its default, so the conflict comes from a key the
   * message names (run.t_end for a default run.dt_out, channel.walls for a
   * default flow.type): report at that key's place, with the whole message. */
  for (size_t i = 0; i < ini->n_orig; i++)
    if (mentions(why, ini->orig[i].key)) return report_at(&ini->orig[i], st, why, "", msg, len);
  return fib_error_raise(st, msg, len, "%s", why);
}

int fib_ini_report(const fib_ini *ini, const char *key, int status, const char *reason,
                     char *msg, size_t len) {
  const origin *o = ini && key ? find_origin(ini, key) : NULL;
  if (o) return report_at(o, status, reason, "", msg, len);
  char value[80] = "?";
  const fib_scene *s = ini ? ini->scene : NULL;
  for (size_t i = 0; s && key && i < fib_scene_value_count(s); i++) {
    fib_scene_value v;
    if (fib_scene_value_at(s, i, &v) || strcmp(v.key, key) != 0) continue;
    if (v.kind == FIB_VALUE_INT) snprintf(value, sizeof value, "%ld", v.i);
    else if (v.kind == FIB_VALUE_REAL) snprintf(value, sizeof value, "%.15g", v.x);
    else show(v.s, value, sizeof value);
  }
  return fib_error_raise(status, msg, len, "%s = %s: %s", key ? key : "?", value, reason);
}

/* ---- the resolved scene as INI ------------------------------------------- */

char *fib_ini_resolved_text(const fib_scene *s, const char *header, const char *output_file) {
  size_t cap = 4096, used = 0;
  char *buf = malloc(cap), section[80] = "";
  if (!buf) return NULL;
  buf[0] = '\0';
  size_t n = fib_scene_value_count(s);
  for (size_t i = 0; i <= n; i++) {
    char line[FIB_PATH_MAX + 160];
    line[0] = '\0';
    if (i == 0 && header) {
      snprintf(line, sizeof line, "; %s\n", header);
    } else if (i > 0) {
      fib_scene_value v;
      if (fib_scene_value_at(s, i - 1, &v) != FIB_SUCCESS) goto fail;
      const char *dot = strrchr(v.key, '.');
      if (!dot) goto fail;
      size_t ns = (size_t)(dot - v.key);
      int k = 0;
      if (strlen(section) != ns || strncmp(section, v.key, ns) != 0) {
        snprintf(section, sizeof section, "%.*s", (int)ns, v.key);
        k = snprintf(line, sizeof line, "%s[%s]\n", i > 1 ? "\n" : "", section);
      }
      char val[FIB_PATH_MAX + 32];
      switch (v.kind) {
      case FIB_VALUE_INT: snprintf(val, sizeof val, "%ld", v.i); break;
      case FIB_VALUE_REAL: snprintf(val, sizeof val, "%.17g", v.x); break;
      case FIB_VALUE_WORD: {
        const char *w = strcmp(v.key, "model.rung") == 0 && s->rung_resolved[0] ? s->rung_resolved : v.s;
        if (output_file && strcmp(v.key, "output.file") == 0) w = output_file;
        size_t wl = strlen(w);
        if (strpbrk(w, "\n\r") || strstr(w, " ;") || strstr(w, "\t;") ||
            (wl && (isspace((unsigned char)w[0]) || isspace((unsigned char)w[wl - 1]))))
          goto fail;
        snprintf(val, sizeof val, "%s", w);
        break;
      }
      }
      snprintf(line + k, sizeof line - (size_t)k, "%s = %s\n", dot + 1, val);
    }
    size_t ln = strlen(line);
    if (used + ln + 1 > cap) {
      while (used + ln + 1 > cap) cap *= 2;
      char *g = realloc(buf, cap);
      if (!g) goto fail;
      buf = g;
    }
    memcpy(buf + used, line, ln + 1);
    used += ln;
  }
  return buf;
fail:
  free(buf);
  return NULL;
}

/* ---- one file, one scene ------------------------------------------------- */

static fib_scene *read_one(const char *path, const char *name, const char *text, int *status,
                           char *msg, size_t len) {
  int st = FIB_ENOMEM;
  fib_scene *s = NULL;
  fib_ini *ini = fib_ini_alloc();
  if (!ini) {
    fib_error_raise(st, msg, len, "%s: out of memory", path ? path : name);
    goto done;
  }
  st = path ? fib_ini_read_file(ini, path, msg, len) : fib_ini_read_text(ini, name, text, msg, len);
  if (!st) st = fib_ini_validate(ini, msg, len);
  if (!st) {
    s = fib_scene_clone(fib_ini_scene(ini));
    if (!s) st = fib_error_raise(FIB_ENOMEM, msg, len, "%s: out of memory", path ? path : name);
  }
done:
  fib_ini_free(ini);
  if (status) *status = st;
  return s;
}

fib_scene *fib_scene_read_ini(const char *path, int *status, char *msg, size_t len) {
  if (!path) {
    if (status) *status = FIB_EINVAL;
    fib_error_raise(FIB_EINVAL, msg, len, "fib_scene_read_ini: no path");
    return NULL;
  }
  return read_one(path, NULL, NULL, status, msg, len);
}

fib_scene *fib_scene_read_ini_text(const char *name, const char *text, int *status, char *msg,
                                   size_t len) {
  if (!name || !text) {
    if (status) *status = FIB_EINVAL;
    fib_error_raise(FIB_EINVAL, msg, len, "fib_scene_read_ini_text: no name or text");
    return NULL;
  }
  return read_one(NULL, name, text, status, msg, len);
}
