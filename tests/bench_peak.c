/* bench_peak.c -- this machine's double-precision FMA peak per core, the
 * yardstick of the pair kernels' flop rates (part of `make bench`).
 *
 * Twelve independent FMA chains (enough to cover the FMA latency on current
 * x86 cores) on 512-, 256- and 64-bit registers, each variant only where the
 * CPU has it; one thread.  Prints CSV isa,gflops (an FMA counts 2 flops per
 * lane). */
#define _POSIX_C_SOURCE 200809L
#include <immintrin.h>
#include <stdio.h>
#include "bench_util.h"

#define CHAINS 12
static const long ITERS = 20000000;

/* Twelve named accumulators (an array would live in memory and chain the
 * FMAs through store-to-load forwarding). */
#define TWELVE(X) X(0) X(1) X(2) X(3) X(4) X(5) X(6) X(7) X(8) X(9) X(10) X(11)

__attribute__((target("avx512f,fma"))) static double peak_avx512(void) {
  __m512d b = _mm512_set1_pd(0.999999), c = _mm512_set1_pd(1e-9);
#define DECL(k) __m512d a##k = _mm512_set1_pd((double)k);
#define STEP(k) a##k = _mm512_fmadd_pd(a##k, b, c);
#define SUM(k) s += _mm512_reduce_add_pd(a##k);
  TWELVE(DECL)
  double t0 = bench_now();
  for (long i = 0; i < ITERS; i++) {
    TWELVE(STEP)
  }
  double t = bench_now() - t0, s = 0.0;
  TWELVE(SUM)
#undef DECL
#undef STEP
#undef SUM
  if (s == 42.0) puts("");
  return 2.0 * 8 * CHAINS * (double)ITERS / t * 1e-9;
}

__attribute__((target("avx2,fma"))) static double peak_avx2(void) {
  __m256d b = _mm256_set1_pd(0.999999), c = _mm256_set1_pd(1e-9);
#define DECL(k) __m256d a##k = _mm256_set1_pd((double)k);
#define STEP(k) a##k = _mm256_fmadd_pd(a##k, b, c);
#define SUM(k) _mm256_storeu_pd(lane, a##k); s += lane[0] + lane[1] + lane[2] + lane[3];
  TWELVE(DECL)
  double t0 = bench_now();
  for (long i = 0; i < ITERS; i++) {
    TWELVE(STEP)
  }
  double t = bench_now() - t0, s = 0.0, lane[4];
  TWELVE(SUM)
#undef DECL
#undef STEP
#undef SUM
  if (s == 42.0) puts("");
  return 2.0 * 4 * CHAINS * (double)ITERS / t * 1e-9;
}

/* Scalar: a multiply and an add per step (no FMA in the generic x86-64 build). */
static double peak_scalar(void) {
  double b = 0.999999, c = 1e-9;
#define DECL(k) double a##k = (double)k;
#define STEP(k) a##k = a##k * b + c;
#define SUM(k) s += a##k;
  TWELVE(DECL)
  double t0 = bench_now();
  for (long i = 0; i < ITERS; i++) {
    TWELVE(STEP)
  }
  double t = bench_now() - t0, s = 0.0;
  TWELVE(SUM)
#undef DECL
#undef STEP
#undef SUM
  if (s == 42.0) puts("");
  return 2.0 * CHAINS * (double)ITERS / t * 1e-9;
}

int main(void) {
  __builtin_cpu_init();
  printf("isa,gflops\n");
  printf("scalar,%.4g\n", peak_scalar());
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) printf("avx2,%.4g\n", peak_avx2());
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma")) printf("avx512,%.4g\n", peak_avx512());
  return 0;
}
