/* driver_util.h -- what fibflow and fibflow-sweep share beyond the library:
 * exit statuses, one-line messages on stderr and the command line as
 * provenance.  Not library API: the library never prints or exits. */
#ifndef DRIVER_UTIL_H
#define DRIVER_UTIL_H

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

#endif
