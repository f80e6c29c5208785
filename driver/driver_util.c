/* driver_util.c -- exit statuses, messages and the command line (driver_util.h). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "driver_util.h"
#include "fib_ini.h"
#include "fib_output.h"
#include "fib_status.h"

/* Shell quoting: plain words as they are, anything else in '...' with ' as '\''. */
char *driver_command_line(int argc, char **argv) {
  size_t n = 1;
  for (int i = 0; i < argc; i++) n += 4 * strlen(argv[i]) + 3;
  char *s = malloc(n), *p = s;
  if (!s) return NULL;
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    int plain = *a != '\0';
    for (const char *c = a; *c; c++)
      if (!strchr("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=:,+@%", *c))
        plain = 0;
    if (i) *p++ = ' ';
    if (plain) {
      p += sprintf(p, "%s", a);
      continue;
    }
    *p++ = '\'';
    for (const char *c = a; *c; c++) {
      if (*c == '\'') p += sprintf(p, "'\\''");
      else *p++ = *c;
    }
    *p++ = '\'';
  }
  *p = '\0';
  return s;
}

int driver_say(int code, const char *fmt, ...) {
  char raw[4096], quoted[4 * sizeof raw];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(raw, sizeof raw, fmt, ap);
  va_end(ap);
  /* One line, whatever a file name or value holds: control bytes and bytes
   * that are not UTF-8 are written as \xNN. */
  fputs(fib_output_quote(raw, quoted, sizeof quoted), stderr);
  fputc('\n', stderr);
  return code;
}

int driver_exit_code(int status) {
  return (status == FIB_ENOMEM || status == FIB_EINTERNAL) ? EXIT_INTERNAL : EXIT_BAD_INPUT;
}


const char *driver_rtol_advice(double rtol) {
  if (!(rtol > DRIVER_RTOL_ADVISED)) return NULL;
  return "warning: above 1e-3 the flips and tumbling times are not resolved; the value is used "
         "(README \"Speed against accuracy\": the default 1e-7 suffices, 1e-8 near a wall)";
}

int driver_rtol_warning(const fib_ini *ini, char *msg, size_t len) {
  const fib_scene *s = fib_ini_scene(ini);
  const char *why = driver_rtol_advice(s->rtol), *src, *val;
  int line;
  if (!why) return 0;
  if (!fib_ini_origin(ini, "run.rtol", &src, &line, &val))
    snprintf(msg, len, "run.rtol = %.15g: %s", s->rtol, why);
  else if (line > 0)
    snprintf(msg, len, "%s:%d: run.rtol = %s: %s", src, line, val, why);
  else if (strcmp(src, "--set") == 0)
    snprintf(msg, len, "--set run.rtol=%s: %s", val, why);
  else
    snprintf(msg, len, "%s %s: %s", src, val, why);
  return 1;
}

void driver_openblas_quiet_start(char **argv) {
  if (getenv("FIBFLOW_OPENBLAS_REEXEC")) {
    unsetenv("FIBFLOW_OPENBLAS_REEXEC");
    unsetenv("OPENBLAS_NUM_THREADS");
    return;
  }
  if (getenv("OPENBLAS_NUM_THREADS") || !argv || !argv[0]) return;
  if (setenv("OPENBLAS_NUM_THREADS", "1", 1) || setenv("FIBFLOW_OPENBLAS_REEXEC", "1", 1)) return;
  execv("/proc/self/exe", argv);
  /* no exec (no /proc): go on as started */
  unsetenv("FIBFLOW_OPENBLAS_REEXEC");
  unsetenv("OPENBLAS_NUM_THREADS");
}
