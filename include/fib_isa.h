/* fib_isa.h -- which instruction-set variant runs the pair kernels.
 *
 * The RPY rungs' pair passes (rpy, rpy-wall1, rpy-wall2 and the far field they
 * share) are compiled for three variants: "scalar" (generic x86-64 or any other
 * CPU, no FMA: the reference), "avx2" (AVX2 with FMA) and "avx512" (AVX-512F
 * with FMA).  By default the library uses the widest one the CPU supports; the
 * environment variable FIBFLOW_ISA (scalar | avx2 | avx512 | auto), read once at
 * the first kernel call, or fib_isa_select() forces one.  Variants differ in the
 * last bits (vector reductions and FMA rounding, within 1e-13 relative of the
 * scalar variant, tests/check_pair_kernels.c); for a given machine and variant
 * results are deterministic.  Not thread-safe against concurrent kernel calls:
 * select before running.
 */
#ifndef FIB_ISA_H
#define FIB_ISA_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 1 when this CPU (and build) can run the variant `name`, else 0 (also for
 * unknown names). */
int fib_isa_supported(const char *name);

/* Use the variant `name` ("auto": the widest supported).  FIB_SUCCESS, or
 * FIB_EVALUE (unknown name) / FIB_EREFUSED (not supported here) with a one-line
 * msg naming the value; the selection is then unchanged. */
int fib_isa_select(const char *name, char *msg, size_t len);

/* Apply FIBFLOW_ISA from the environment now (unset or empty: auto).  What the
 * programs call at start-up so that a bad value is an input error (status and
 * msg as fib_isa_select, naming FIBFLOW_ISA) instead of a silent fallback. */
int fib_isa_from_env(char *msg, size_t len);

/* The variant in use ("scalar", "avx2", "avx512"); static string. */
const char *fib_isa_name(void);

#ifdef __cplusplus
}
#endif

#endif
