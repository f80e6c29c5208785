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

/* V = sum_j T_j c[j]: NZ axpys along NR NZ contiguous doubles, each vector of
 * V independent of the others (no short dependent sums). */
static void ISA(contract)(const double *c, const double *T, double *V) {
  double t = T[0];
#pragma omp simd
  for (int w = 0; w < NW; w++) V[w] = c[w] * t;
  for (int j = 1; j < NZ; j++) {
    const double *cj = c + (size_t)j * NW;
    t = T[j];
#pragma omp simd
    for (int w = 0; w < NW; w++) V[w] += cj[w] * t;
  }
}

/* out[s st] = <V_s, P0> and, unless P1 is NULL, out[s st + 1] = <V_s, P1>,
 * s < 5 or 6: one pass, each load of V serving both pairs, 5 to 12 independent
 * sums (a single one would wait on its own additions). */

static void dots5(const double *V, const double *P0, const double *P1, double *out, int st) {
  const double *V0 = V, *V1 = V + NW, *V2 = V + 2 * NW, *V3 = V + 3 * NW, *V4 = V + 4 * NW;
  double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0, a4 = 0.0, b0 = 0.0, b1 = 0.0, b2 = 0.0, b3 = 0.0, b4 = 0.0;
  if (!P1) {
#pragma omp simd reduction(+ : a0, a1, a2, a3, a4)
    for (int k = 0; k < NW; k++) {
      a0 += V0[k] * P0[k];
      a1 += V1[k] * P0[k];
      a2 += V2[k] * P0[k];
      a3 += V3[k] * P0[k];
      a4 += V4[k] * P0[k];
    }
  } else {
#pragma omp simd reduction(+ : a0, a1, a2, a3, a4, b0, b1, b2, b3, b4)
    for (int k = 0; k < NW; k++) {
      double v0 = V0[k], v1 = V1[k], v2 = V2[k], v3 = V3[k], v4 = V4[k], p = P0[k], q = P1[k];
      a0 += v0 * p;
      a1 += v1 * p;
      a2 += v2 * p;
      a3 += v3 * p;
      a4 += v4 * p;
      b0 += v0 * q;
      b1 += v1 * q;
      b2 += v2 * q;
      b3 += v3 * q;
      b4 += v4 * q;
    }
    out[1] = b0;
    out[st + 1] = b1;
    out[2 * st + 1] = b2;
    out[3 * st + 1] = b3;
    out[4 * st + 1] = b4;
  }
  out[0] = a0;
  out[st] = a1;
  out[2 * st] = a2;
  out[3 * st] = a3;
  out[4 * st] = a4;
}

static void dots6(const double *V, const double *P0, const double *P1, double *out, int st) {
  const double *V0 = V, *V1 = V + NW, *V2 = V + 2 * NW, *V3 = V + 3 * NW, *V4 = V + 4 * NW, *V5 = V + 5 * NW;
  double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0, a4 = 0.0, a5 = 0.0;
  double b0 = 0.0, b1 = 0.0, b2 = 0.0, b3 = 0.0, b4 = 0.0, b5 = 0.0;
  if (!P1) {
#pragma omp simd reduction(+ : a0, a1, a2, a3, a4, a5)
    for (int k = 0; k < NW; k++) {
      a0 += V0[k] * P0[k];
      a1 += V1[k] * P0[k];
      a2 += V2[k] * P0[k];
      a3 += V3[k] * P0[k];
      a4 += V4[k] * P0[k];
      a5 += V5[k] * P0[k];
    }
  } else {
#pragma omp simd reduction(+ : a0, a1, a2, a3, a4, a5, b0, b1, b2, b3, b4, b5)
    for (int k = 0; k < NW; k++) {
      double v0 = V0[k], v1 = V1[k], v2 = V2[k], v3 = V3[k], v4 = V4[k], v5 = V5[k], p = P0[k], q = P1[k];
      a0 += v0 * p;
      a1 += v1 * p;
      a2 += v2 * p;
      a3 += v3 * p;
      a4 += v4 * p;
      a5 += v5 * p;
      b0 += v0 * q;
      b1 += v1 * q;
      b2 += v2 * q;
      b3 += v3 * q;
      b4 += v4 * q;
      b5 += v5 * q;
    }
    out[1] = b0;
    out[st + 1] = b1;
    out[2 * st + 1] = b2;
    out[3 * st + 1] = b3;
    out[4 * st + 1] = b4;
    out[5 * st + 1] = b5;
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
  double Tr[NR][L], t2[L], P[2][NW];
  /* the rho basis of all lanes at once (each pair its own rho) */
#pragma omp simd
  for (int l = 0; l < L; l++) {
    double t = 2.0 * (rho[l] / h - p) - 1.0;
    Tr[0][l] = 1.0;
    Tr[1][l] = t;
    t2[l] = 2.0 * t;
  }
  for (int q = 2; q < NR; q++) {
#pragma omp simd
    for (int l = 0; l < L; l++) Tr[q][l] = t2[l] * Tr[q - 1][l] - Tr[q - 2][l];
  }
  /* S_s = <V_s, T(rho) x T(z)> against the row's contractions, two pairs a pass */
  for (int l = 0; l < len; l += 2) {
    int two = l + 1 < len;
    for (int u = 0; u <= two; u++) {
      const double *Tl = T + (size_t)(l + u) * NZ;
      for (int q = 0; q < NR; q++) {
        double tq = Tr[q][l + u];
#pragma omp simd
        for (int k = 0; k < NZ; k++) P[u][q * NZ + k] = tq * Tl[k];
      }
    }
    if (ns == 5) dots5(V, P[0], two ? P[1] : NULL, out + l, L);
    else dots6(V, P[0], two ? P[1] : NULL, out + l, L);
  }
}

const fib_slit_kernels ISA(fib_slit_kernels) = {ISA_NAME, ISA(contract), ISA(chunk)};
