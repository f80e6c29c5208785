/* pair_dispatch.c -- the rungs' entry to the fused pair passes (pair_dispatch.h). */
#include <string.h>
#include "pair_dispatch.h"

fib_soa fib_soa_view(double *w, size_t n, double **exz) {
  fib_soa v;
  v.n = n;
  v.x = w;
  v.y = w + n;
  v.z = w + 2 * n;
  v.zm = w + 3 * n;
  v.fx = w + 4 * n;
  v.fy = w + 5 * n;
  v.fz = w + 6 * n;
  v.ux = w + 7 * n;
  v.uy = w + 8 * n;
  v.uz = w + 9 * n;
  if (exz) *exz = w + 10 * n;
  return v;
}

static void zero_out(const fib_soa *v) {
  memset(v->ux, 0, v->n * sizeof *v->ux);
  memset(v->uy, 0, v->n * sizeof *v->uy);
  memset(v->uz, 0, v->n * sizeof *v->uz);
}

void fib_pair_mf(const fib_mobility *m, const fib_soa *v, int walls) {
  zero_out(v);
  fib_pair_kernels_current()->mf(v, m->a, m->h, walls, 0, v->n);
}

void fib_pair_stresslet_xz(const fib_mobility *m, const fib_soa *v, const double *exz, int walls) {
  zero_out(v);
  fib_pair_kernels_current()->stresslet_xz(v, exz, m->a, m->h, walls, 0, v->n);
}
