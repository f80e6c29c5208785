/* slit_kernels.c -- the hot loops of the rpy-slit pass (lib/slit.h,
 * fib_slit_kernels), compiled once per instruction set like lib/pair_kernels.c
 * (the Makefile's ISA_VARIANTS; the plain object is generic x86-64). */
#include "slit.h"

#include "isa_variant.h"

enum { NZ = FIB_SLIT_NZ, NR = FIB_SLIT_NR, L = FIB_SLIT_CHUNK, NW = NZ * NR };

/* V_r = sum_j T_r[j] c[j] for FIB_SLIT_ROWS rows: NZ axpys along NR NZ
 * contiguous doubles, each load of the table serving every row (a row at a
 * time the pass streams the table from L2 once per row), each vector of V_r
 * independent of the others (no short dependent sums). */
static void ISA(contract)(const double *c, const double *const *T, double *const *V) {
  double *V0 = V[0], *V1 = V[1], *V2 = V[2], *V3 = V[3];
  const double *T0 = T[0], *T1 = T[1], *T2 = T[2], *T3 = T[3];
  /* the heights innermost and unrolled: the four sums of a lane stay in
   * registers (V stored once, not once per height) */
#pragma omp simd
  for (int w = 0; w < NW; w++) {
    double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0;
#pragma GCC unroll 14
    for (int j = 0; j < NZ; j++) {
      double cw = c[j * NW + w];
      a0 += cw * T0[j];
      a1 += cw * T1[j];
      a2 += cw * T2[j];
      a3 += cw * T3[j];
    }
    V0[w] = a0;
    V1[w] = a1;
    V2[w] = a2;
    V3[w] = a3;
  }
}

static void ISA(chunk)(double h, int p, int ns, const double *V, const double *rho, const double *T, double *out) {
  double Tr[NR][L], t2[L];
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
  /* one pair a lane: S_s = sum_q T_q(rho) sum_k V_s[q][k] T_k(z), the height
   * sum unrolled so that it stays in a register, V broadcast from L1 */
  for (int s = 0; s < ns; s++) {
    double acc[L];
    for (int l = 0; l < L; l++) acc[l] = 0.0;
    for (int q = 0; q < NR; q++) {
      const double *Vq = V + (size_t)s * NW + (size_t)q * NZ;
#pragma omp simd
      for (int l = 0; l < L; l++) {
        double u = 0.0;
#pragma GCC unroll 14
        for (int k = 0; k < NZ; k++) u += Vq[k] * T[k * L + l];
        acc[l] += u * Tr[q][l];
      }
    }
    for (int l = 0; l < L; l++) out[s * L + l] = acc[l];
  }
}

const fib_slit_kernels ISA(fib_slit_kernels) = {ISA_NAME, ISA(contract), ISA(chunk)};
