/* status.c -- status texts, end words and the error hook (fib_status.h). */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "fib_status.h"

const char *fib_strerror(int status) {
  switch (status) {
#define FIB_STATUS_CASE_(name, value, msg) \
  case name:                               \
    return msg;
    FIB_STATUS_LIST(FIB_STATUS_CASE_)
#undef FIB_STATUS_CASE_
  default:
    return "unknown status";
  }
}

static void silent_handler(int status, const char *msg, void *ctx) {
  (void)status; (void)msg; (void)ctx;
}

static fib_error_handler *handler = silent_handler;
static void *handler_ctx = NULL;

fib_error_handler *fib_set_error_handler(fib_error_handler *h, void *ctx) {
  fib_error_handler *old = handler;
  handler = h ? h : silent_handler;
  handler_ctx = ctx;
  return old;
}

int fib_error_raise(int status, char *msg, size_t len, const char *fmt, ...) {
  char local[512];
  char *buf = (msg && len) ? msg : local;
  size_t n = (msg && len) ? len : sizeof local;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, n, fmt, ap);
  va_end(ap);
  handler(status, buf, handler_ctx);
  return status;
}

static const struct { const char *word; int normal; } ends[] = {
#define FIB_END_ROW_(name, word, normal) {word, normal},
    FIB_END_LIST(FIB_END_ROW_)
#undef FIB_END_ROW_
};

const char *fib_end_word(int end) {
  return (end >= 0 && end < FIB_END_COUNT_) ? ends[end].word : "unknown";
}

int fib_end_is_normal(int end) {
  return (end >= 0 && end < FIB_END_COUNT_) ? ends[end].normal : 0;
}

int fib_end_lookup(const char *word) {
  for (int i = 0; i < FIB_END_COUNT_; i++)
    if (word && strcmp(word, ends[i].word) == 0) return i;
  return -1;
}
