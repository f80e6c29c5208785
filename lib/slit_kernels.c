/* slit_kernels.c -- the hot loops of the rpy-slit pass (lib/slit.h,
 * fib_slit_kernels), compiled once per instruction set like lib/pair_kernels.c
 * (the Makefile's ISA_VARIANTS; the plain object is generic x86-64). */
#include "slit.h"

#if defined(FIB_ISA_AVX512)
#define ISA(name) name##_avx512
#define ISA_NAME "avx512"
#elif defined(FIB_ISA_AVX2)
#define ISA(name) name##_avx2
#define ISA_NAME "avx2"
#else
#define ISA(name) name##_scalar
#define ISA_NAME "scalar"
#endif

enum { NZ = FIB_SLIT_NZ, NR = FIB_SLIT_NR, L = FIB_SLIT_CHUNK, NW = NZ * NR };

/* V[q][k] = sum_j c[q][j][k] T_j: axpys along the contiguous k (no short
 * reductions); the wrong-parity coefficients are exact zeros. */
static void ISA(contract)(const double *c, const double *T, double *V) {
  for (int q = 0; q < NR; q++) {
    const double *cq = c + (size_t)q * NZ * NZ;
    double v[NZ];
    for (int k = 0; k < NZ; k++) v[k] = 0.0;
    for (int j = 0; j < NZ; j++) {
      double t = T[j];
#pragma omp simd
      for (int k = 0; k < NZ; k++) v[k] += cq[j * NZ + k] * t;
    }
    for (int k = 0; k < NZ; k++) V[q * NZ + k] = v[k];
  }
}

/* out[s st] = <V_s, P>, s < 5 or 6: one pass with independent sums (a single
 * one would wait on its own additions). */
static void dots5(const double *V, const double *P, double *out, int st) {
  const double *V0 = V, *V1 = V + NW, *V2 = V + 2 * NW, *V3 = V + 3 * NW, *V4 = V + 4 * NW;
  double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0, a4 = 0.0;
#pragma omp simd reduction(+ : a0, a1, a2, a3, a4)
  for (int k = 0; k < NW; k++) {
    a0 += V0[k] * P[k];
    a1 += V1[k] * P[k];
    a2 += V2[k] * P[k];
    a3 += V3[k] * P[k];
    a4 += V4[k] * P[k];
  }
  out[0] = a0;
  out[st] = a1;
  out[2 * st] = a2;
  out[3 * st] = a3;
  out[4 * st] = a4;
}

static void dots6(const double *V, const double *P, double *out, int st) {
  const double *V0 = V, *V1 = V + NW, *V2 = V + 2 * NW, *V3 = V + 3 * NW, *V4 = V + 4 * NW, *V5 = V + 5 * NW;
  double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0, a4 = 0.0, a5 = 0.0;
#pragma omp simd reduction(+ : a0, a1, a2, a3, a4, a5)
  for (int k = 0; k < NW; k++) {
    a0 += V0[k] * P[k];
    a1 += V1[k] * P[k];
    a2 += V2[k] * P[k];
    a3 += V3[k] * P[k];
    a4 += V4[k] * P[k];
    a5 += V5[k] * P[k];
  }
  out[0] = a0;
  out[st] = a1;
  out[2 * st] = a2;
  out[3 * st] = a3;
  out[4 * st] = a4;
  out[5 * st] = a5;
}

static void ISA(chunk)(double h, int p, int ns, const double *V, int len, const double *rho, const double *T,
                       double *out) {
  for (int l = 0; l < len; l++) {
    double Tr[NR], P[NW], t = 2.0 * (rho[l] / h - p) - 1.0;
    Tr[0] = 1.0;
    Tr[1] = t;
    for (int q = 2; q < NR; q++) Tr[q] = 2.0 * t * Tr[q - 1] - Tr[q - 2];
    /* S_s = <V_s, T(rho) x T(z)> against the row's contractions (in L1) */
    const double *Tl = T + (size_t)l * NZ;
    for (int q = 0; q < NR; q++) {
#pragma omp simd
      for (int k = 0; k < NZ; k++) P[q * NZ + k] = Tr[q] * Tl[k];
    }
    if (ns == 5) dots5(V, P, out + l, L);
    else dots6(V, P, out + l, L);
  }
}

const fib_slit_kernels ISA(fib_slit_kernels) = {ISA_NAME, ISA(contract), ISA(chunk)};
