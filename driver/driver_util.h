/* driver_util.h -- what fibflow and fibflow-sweep share beyond the library:
 * exit statuses, one-line messages on stderr and the command line as
 * provenance.  Not library API: the library never prints or exits. */
#ifndef DRIVER_UTIL_H
#define DRIVER_UTIL_H

#include <stddef.h>
#include "fib_ini.h"

/* The program's argv joined by spaces and shell-quoted where needed, so the
 * command can be re-run from the provenance it is written to.  Newly allocated
 * (free it); NULL when out of memory. */
char *driver_command_line(int argc, char **argv);

/* Exit statuses shared by both programs: 2 bad input, 1 internal failure. */
#define EXIT_BAD_INPUT 2
#define EXIT_INTERNAL 1

/* Print one line (fmt, printf-style, plus a newline) on stderr; returns code, so
 * that `return driver_say(EXIT_BAD_INPUT, "...")` reads as what it does. */
int driver_say(int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* The exit status of a library status: out of memory and internal errors are
 * internal failures (1), everything else is bad input (2). */
int driver_exit_code(int status);

/* run.rtol above this is accepted but warned about: the README's advice
 * ("Speed against accuracy": flips are not resolved beyond about 1e-3). */
#define DRIVER_RTOL_ADVISED 1e-3

/* The warning's text after "WHERE: run.rtol = VALUE: " for a run.rtol of
 * rtol (static storage), or NULL when rtol <= DRIVER_RTOL_ADVISED. */
const char *driver_rtol_advice(double rtol);

/* One line in msg[0..len) warning about the scene's run.rtol where it was
 * given ("FILE:LINE: run.rtol = VALUE: warning: ...", "--set run.rtol=VALUE:
 * warning: ..."), when above DRIVER_RTOL_ADVISED: then 1, else 0 (msg
 * untouched).  Not an error: the run goes on. */
int driver_rtol_warning(const fib_ini *ini, char *msg, size_t len);

/* Called first in main: when OPENBLAS_NUM_THREADS is not set, exec the running
 * program (/proc/self/exe, the same argv and environment) once more with
 * OPENBLAS_NUM_THREADS=1 and the marker FIBFLOW_OPENBLAS_REEXEC=1, so that
 * OpenBLAS starts without worker threads that spin at load time (fibflow.c).
 * In the second process (marker set) it removes both variables and returns.
 * Returns as well when the exec fails (the program then runs as it is). */
void driver_openblas_quiet_start(char **argv);

#endif
