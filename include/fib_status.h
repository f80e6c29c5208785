/* fib_status.h -- status codes and the error hook of libfibflow.
 *
 * Every library call that can fail returns an int from FIB_STATUS_LIST
 * (0 = success).  Following SUNDIALS, callbacks handed to the library
 * (e.g. an ODE right-hand side) return 0 on success, > 0 for a recoverable
 * problem (the integrator retries with a smaller step) and < 0 for a fatal one.
 *
 * The library never prints, exits or aborts.  Every hard error goes through
 * fib_error_raise(), a single breakpoint target that formats the message into
 * the caller's buffer (if any) and then calls a replaceable handler.
 */
#ifndef FIB_STATUS_H
#define FIB_STATUS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* X(enum name, value, message) */
#define FIB_STATUS_LIST(X)                                              \
  X(FIB_SUCCESS, 0, "success")                                          \
  X(FIB_EINVAL, 1, "invalid argument")                                  \
  X(FIB_ENOMEM, 2, "out of memory")                                     \
  X(FIB_EKEY, 3, "unknown key")                                         \
  X(FIB_EVALUE, 4, "malformed value")                                   \
  X(FIB_ERANGE, 5, "value out of range")                                \
  X(FIB_ENAME, 6, "unknown model, flow or stepper name")                \
  X(FIB_EREFUSED, 7, "the model refuses this scene")                    \
  X(FIB_EGEOMETRY, 8, "invalid initial geometry")                       \
  X(FIB_EIO, 9, "input/output error")                                   \
  X(FIB_ENONFINITE, 10, "non-finite value")                             \
  X(FIB_ESOLVER, 11, "solver failure")                                  \
  X(FIB_EINTERNAL, 12, "internal error")

enum fib_status {
#define FIB_STATUS_ENUM_(name, value, msg) name = value,
  FIB_STATUS_LIST(FIB_STATUS_ENUM_)
#undef FIB_STATUS_ENUM_
  FIB_STATUS_COUNT_
};

/* Human-readable text for a status; never NULL ("unknown status" otherwise). */
const char *fib_strerror(int status);

/* Handler called on every raised error, after the message is formatted.
 * msg is the formatted message (valid only during the call); ctx is the
 * pointer given to fib_set_error_handler.  The default handler does nothing. */
typedef void fib_error_handler(int status, const char *msg, void *ctx);

/* Install a handler (NULL restores the silent default); returns the old one.
 * Global state: set it once, before any threads start. */
fib_error_handler *fib_set_error_handler(fib_error_handler *h, void *ctx);

/* Raise an error: format fmt (printf-style) into msg[0..len) when msg is not
 * NULL (truncated, always NUL-terminated), call the handler, return status.
 * Used as `return fib_error_raise(FIB_ERANGE, msg, len, "...", ...);`. */
int fib_error_raise(int status, char *msg, size_t len, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* How a run ended (doc/model.md section 7): one word from a closed list.
 * X(enum name, word, normal end?) */
#define FIB_END_LIST(X)                                \
  X(FIB_END_NONE, "running", 0)                        \
  X(FIB_END_T_END, "t-end", 1)                         \
  X(FIB_END_MAX_FLIPS, "max-flips", 1)                 \
  X(FIB_END_WALL_CONTACT, "wall-contact", 0)           \
  X(FIB_END_BEAD_OVERLAP, "bead-overlap", 0)           \
  X(FIB_END_STEP_UNDERFLOW, "step-underflow", 0)       \
  X(FIB_END_MAX_STEPS, "max-steps", 0)                 \
  X(FIB_END_WALL_CLOCK, "wall-clock", 0)               \
  X(FIB_END_NON_FINITE, "non-finite", 0)               \
  X(FIB_END_SOLVER_FAILURE, "solver-failure", 0)       \
  X(FIB_END_INTERRUPTED, "interrupted", 0)

enum fib_end {
#define FIB_END_ENUM_(name, word, normal) name,
  FIB_END_LIST(FIB_END_ENUM_)
#undef FIB_END_ENUM_
  FIB_END_COUNT_
};

/* The status word of an end code ("t-end", ...); "unknown" if out of range. */
const char *fib_end_word(int end);

/* 1 for the normal ends (t-end, max-flips), else 0. */
int fib_end_is_normal(int end);

/* The end code of a word, or -1. */
int fib_end_lookup(const char *word);

#ifdef __cplusplus
}
#endif

#endif
