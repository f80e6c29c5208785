/* pair_dispatch.c -- the rungs' entry to the fused pair passes (pair_dispatch.h). */
#include <omp.h>
#include <string.h>
#include "pair_dispatch.h"

fib_soa fib_soa_view(double *w, size_t n, double **exz) {
  const size_t st = FIB_SOA_STRIDE(n);
  fib_soa v;
  v.n = n;
  v.x = w;
  v.y = w + st;
  v.z = w + 2 * st;
  v.zm = w + 3 * st;
  v.fx = w + 4 * st;
  v.fy = w + 5 * st;
  v.fz = w + 6 * st;
  v.ux = w + 7 * st;
  v.uy = w + 8 * st;
  v.uz = w + 9 * st;
  if (exz) *exz = w + 10 * st;
  /* Padding beads at height 1 (inside any channel the wall kernels see, so
   * every image distance is positive) with no force and no strain: their pairs
   * add exact zeros to real beads. */
  for (size_t k = n; k < st; k++) {
    for (int c = 0; c < 11; c++) w[(size_t)c * st + k] = 0.0;
    w[2 * st + k] = w[3 * st + k] = 1.0;
  }
  return v;
}

static void zero_out(const fib_soa *v) {
  const size_t st = FIB_SOA_STRIDE(v->n);
  memset(v->ux, 0, st * sizeof *v->ux);
  memset(v->uy, 0, st * sizeof *v->uy);
  memset(v->uz, 0, st * sizeof *v->uz);
}

/* Thread t's view: its own output buffer (t > 0), zeroed. */
static fib_soa thread_view(const fib_mobility *m, const fib_soa *v, int t) {
  fib_soa vt = *v;
  if (t > 0) {
    const size_t st = FIB_SOA_STRIDE(v->n);
    double *b = m->tbuf + (size_t)(t - 1) * 3 * st;
    vt.ux = b;
    vt.uy = b + st;
    vt.uz = b + 2 * st;
    zero_out(&vt);
  }
  return vt;
}

/* The other threads' sums into v, in thread order (deterministic). */
static void reduce(const fib_mobility *m, const fib_soa *v) {
  size_t n = v->n, st = FIB_SOA_STRIDE(n);
  for (int t = 1; t < m->threads; t++) {
    const double *b = m->tbuf + (size_t)(t - 1) * 3 * st;
    for (size_t i = 0; i < n; i++) {
      v->ux[i] += b[i];
      v->uy[i] += b[st + i];
      v->uz[i] += b[2 * st + i];
    }
  }
}

void fib_pair_mf(const fib_mobility *m, const fib_soa *v, int walls) {
  const fib_pair_kernels *k = fib_pair_kernels_current();
  zero_out(v);
  if (m->threads <= 1) {
    k->mf(v, m->a, m->h, walls, 0, v->n);
    return;
  }
#pragma omp parallel num_threads(m->threads)
  {
    int t = omp_get_thread_num();
    fib_soa vt = thread_view(m, v, t);
    k->mf(&vt, m->a, m->h, walls, m->split[t], m->split[t + 1]);
  }
  reduce(m, v);
}

void fib_pair_stresslet_xz(const fib_mobility *m, const fib_soa *v, const double *exz, int walls) {
  const fib_pair_kernels *k = fib_pair_kernels_current();
  zero_out(v);
  if (m->threads <= 1) {
    k->stresslet_xz(v, exz, m->a, m->h, walls, 0, v->n);
    return;
  }
#pragma omp parallel num_threads(m->threads)
  {
    int t = omp_get_thread_num();
    fib_soa vt = thread_view(m, v, t);
    k->stresslet_xz(&vt, exz, m->a, m->h, walls, m->split[t], m->split[t + 1]);
  }
  reduce(m, v);
}

/* The lower block triangle from the upper one, M_ji = M_ij^T, in square tiles
 * so that the strided reads stay in cache. */
#define MIRROR_TILE 48

static void mirror_tile_row(double *M, size_t d, size_t r0) {
  size_t r1 = r0 + MIRROR_TILE < d ? r0 + MIRROR_TILE : d;
  for (size_t c0 = 0; c0 <= r0; c0 += MIRROR_TILE) {
    size_t c1 = c0 + MIRROR_TILE < d ? c0 + MIRROR_TILE : d;
    for (size_t r = r0; r < r1; r++) {
      size_t cend = 3 * (r / 3) < c1 ? 3 * (r / 3) : c1; /* columns of blocks left of r's */
      for (size_t c = c0; c < cend; c++) M[r * d + c] = M[c * d + r];
    }
  }
}

void fib_pair_dense(const fib_mobility *m, const fib_soa *v, const double *damp, double scale, int walls,
                    double *M) {
  const fib_pair_kernels *k = fib_pair_kernels_current();
  size_t d = 3 * v->n;
  if (m->threads <= 1) {
    k->dense(v, damp, m->a, scale, walls, 0, v->n, M);
    for (size_t r0 = 0; r0 < d; r0 += MIRROR_TILE) mirror_tile_row(M, d, r0);
    return;
  }
#pragma omp parallel num_threads(m->threads)
  {
    int t = omp_get_thread_num();
    k->dense(v, damp, m->a, scale, walls, m->split[t], m->split[t + 1], M);
#pragma omp barrier
#pragma omp for schedule(dynamic)
    for (size_t r0 = 0; r0 < d; r0 += MIRROR_TILE) mirror_tile_row(M, d, r0);
  }
}
