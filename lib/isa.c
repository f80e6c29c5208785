/* isa.c -- run-time choice of the pair-kernel variant (include/fib_isa.h). */
#include <stdlib.h>
#include <string.h>
#include "fib_isa.h"
#include "fib_status.h"
#include "pair_kernels.h"
#include "pair_dispatch.h"

static const fib_pair_kernels *selected = NULL;

static int cpu_has(const char *name) {
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  if (strcmp(name, "avx512") == 0) return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma");
  if (strcmp(name, "avx2") == 0) return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  (void)name;
#endif
  return 0;
}

static const fib_pair_kernels *by_name(const char *name) {
  if (strcmp(name, "scalar") == 0) return &fib_pair_kernels_scalar;
#if defined(__x86_64__) && defined(__GNUC__)
  if (strcmp(name, "avx2") == 0) return &fib_pair_kernels_avx2;
  if (strcmp(name, "avx512") == 0) return &fib_pair_kernels_avx512;
#endif
  return NULL;
}

static const fib_pair_kernels *widest(void) {
  if (cpu_has("avx512")) return by_name("avx512");
  if (cpu_has("avx2")) return by_name("avx2");
  return &fib_pair_kernels_scalar;
}

int fib_isa_supported(const char *name) {
  if (!name) return 0;
  if (strcmp(name, "scalar") == 0) return 1;
  return by_name(name) && cpu_has(name);
}

static int choose(const char *what, const char *name, char *msg, size_t len) {
  if (strcmp(name, "auto") == 0 || name[0] == '\0') {
    selected = widest();
    return FIB_SUCCESS;
  }
  if (strcmp(name, "scalar") != 0 && strcmp(name, "avx2") != 0 && strcmp(name, "avx512") != 0)
    return fib_error_raise(FIB_EVALUE, msg, len, "%s = \"%s\": not one of auto, scalar, avx2, avx512", what,
                           name);
  if (!fib_isa_supported(name))
    return fib_error_raise(FIB_EREFUSED, msg, len, "%s = \"%s\": this CPU or build cannot run it (use %s)",
                           what, name, widest()->isa);
  selected = by_name(name);
  return FIB_SUCCESS;
}

int fib_isa_select(const char *name, char *msg, size_t len) {
  if (!name) return fib_error_raise(FIB_EINVAL, msg, len, "no instruction-set name");
  return choose("instruction set", name, msg, len);
}

int fib_isa_from_env(char *msg, size_t len) {
  const char *env = getenv("FIBFLOW_ISA");
  return choose("FIBFLOW_ISA", env ? env : "auto", msg, len);
}

const fib_pair_kernels *fib_pair_kernels_current(void) {
  if (!selected && fib_isa_from_env(NULL, 0) != FIB_SUCCESS) selected = widest();
  return selected;
}

const char *fib_isa_name(void) { return fib_pair_kernels_current()->isa; }
