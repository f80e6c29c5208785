/* mobility_wall.c -- the parts shared by the wall rungs rpy-wall1 and rpy-wall2:
 * Rotne-Prager-Blake sums over one wall at z = 0 and, by single-wall
 * superposition, a second one at z = h (doc/model.md sections 3-5;
 * doc/hydrodynamics.md sections 2 and 3.1).
 *
 *   U = b o [ M^RPY(x~) + sum_walls dM^wall(x~) ] (b o F)
 *   U_amb = v0 + Faxen + free-space stresslet pairs
 *           + sum_{i,j} b_i b_j sum_walls dU^wall(x~_i, x~_j; E0(r_j))
 *
 * x~ are the centres clamped to at least a from every modelled wall and
 * b_i = min(1, distance to the nearest modelled wall / a) (>= 0): the damping
 * of Balboa Usabiaga, Delmotte & Donev, J. Chem. Phys. 146, 134104 (2017),
 * App. A, which keeps M symmetric positive definite for every centre above the
 * wall and makes a bead's mobility vanish as its centre reaches the wall; the
 * stresslet wall terms get the same treatment so that nothing diverges before
 * the run ends with wall-contact (doc/model.md 5).  The top wall is the bottom
 * one in mirrored coordinates (x, y, h - z) with P = diag(1, 1, -1):
 * dM_top = P dM_bot P, dU_top(E) = P dU_bot(P E P) (true tensors, no det P). */
#include <string.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "mobility_internal.h"
#include "pair_dispatch.h"
#include "wall_kernels.h"

/* Workspace layout, in doubles: xt[3n] xm[3n] b[n] Ut[3n] E[9n] Ep[9n], then the
 * structure-of-arrays block of the fused passes (pair_dispatch.h). */
size_t fib_wall_work_size(size_t n) {
  return (3 * n + 3 * n + n + 3 * n + 9 * n + 9 * n + FIB_SOA_DOUBLES(n)) * sizeof(double);
}

typedef struct wall_view { double *xt, *xm, *b, *Ut, *E, *Ep, *exz; fib_soa s; } wall_view;

static wall_view view(const fib_mobility *m) {
  double *w = m->work;
  size_t n = m->n;
  wall_view v = {w, w + 3 * n, w + 6 * n, w + 7 * n, w + 10 * n, w + 19 * n, NULL, {0}};
  v.s = fib_soa_view(w + 28 * n, n, &v.exz);
  return v;
}

/* The clamped (and mirrored) centres into the structure-of-arrays block. */
static void soa_positions(const fib_mobility *m, int top, wall_view *v) {
  double *x = (double *)v->s.x, *y = (double *)v->s.y, *z = (double *)v->s.z, *zm = (double *)v->s.zm;
  for (size_t i = 0; i < m->n; i++) {
    x[i] = v->xt[3 * i];
    y[i] = v->xt[3 * i + 1];
    z[i] = v->xt[3 * i + 2];
    zm[i] = top ? v->xm[3 * i + 2] : 0.0;
  }
}

/* Clamped and mirrored centres and the damping factors; returns 1 if some
 * bead is damped (closer than a to a modelled wall). */
static int prepare(const fib_mobility *m, int top, const double *r, wall_view *v) {
  double a = m->a, h = m->h;
  int damped = 0;
  for (size_t i = 0; i < m->n; i++) {
    double z = r[3 * i + 2], zt = z < a ? a : z, d = z;
    if (top) {
      if (zt > h - a) zt = h - a;
      if (h - z < d) d = h - z;
    }
    double b = d / a;
    b = b < 0.0 ? 0.0 : (b > 1.0 ? 1.0 : b);
    damped |= b < 1.0;
    v->b[i] = b;
    v->xt[3 * i] = v->xm[3 * i] = r[3 * i];
    v->xt[3 * i + 1] = v->xm[3 * i + 1] = r[3 * i + 1];
    v->xt[3 * i + 2] = zt;
    v->xm[3 * i + 2] = h - zt;
  }
  return damped;
}

int fib_wall_apply(const fib_mobility *m, int top, const double *r, const double *F, double *U) {
  wall_view v = view(m);
  size_t n = m->n;
  double mu = 1.0 / (6.0 * m->a);
  prepare(m, top, r, &v);
  soa_positions(m, top, &v);
  double *fx = (double *)v.s.fx, *fy = (double *)v.s.fy, *fz = (double *)v.s.fz;
  for (size_t i = 0; i < n; i++) {
    fx[i] = v.b[i] * F[3 * i];
    fy[i] = v.b[i] * F[3 * i + 1];
    fz[i] = v.b[i] * F[3 * i + 2];
  }
  fib_pair_mf(m, &v.s, top ? 2 : 1);
  for (size_t i = 0; i < n; i++) {
    double c = mu * v.b[i];
    U[3 * i] = c * v.s.ux[i];
    U[3 * i + 1] = c * v.s.uy[i];
    U[3 * i + 2] = c * v.s.uz[i];
  }
  return FIB_SUCCESS;
}

/* The dense b o M b o, by the fused assembly pass (free block and images of a
 * pair in one body, pair_dispatch.h), the damping folded into each block. */
int fib_wall_assemble(const fib_mobility *m, int top, const double *r, double *Mfull) {
  wall_view v = view(m);
  prepare(m, top, r, &v);
  soa_positions(m, top, &v);
  fib_pair_dense(m, &v.s, v.b, 1.0 / (6.0 * m->a), top ? 2 : 1, Mfull);
  return FIB_SUCCESS;
}

int fib_wall_ambient(const fib_mobility *m, int top, const double *r, double *U) {
  wall_view v = view(m);
  size_t n = m->n;
  fib_mobility_faxen(m, r, U);
  if (m->flow.type == &fib_flow_none) return FIB_SUCCESS; /* no strain anywhere */
  prepare(m, top, r, &v);
  int xz_only = 1; /* every strain of the form Exz (x^z^ + z^x^): the unidirectional flows */
  for (size_t i = 0; i < n; i++) {
    fib_flow_strain(&m->flow, r + 3 * i, v.E + 9 * i);
    xz_only &= fib_strain_is_xz(v.E + 9 * i);
  }
  if (xz_only) {
    /* the fused pass: free pairs and images in one loop, the source's damping in
     * exz, the target's applied to the sum */
    soa_positions(m, top, &v);
    for (size_t j = 0; j < n; j++) v.exz[j] = v.b[j] * v.E[9 * j + 2];
    fib_pair_stresslet_xz(m, &v.s, v.exz, top ? 2 : 1);
    for (size_t i = 0; i < n; i++) {
      U[3 * i] += v.b[i] * v.s.ux[i];
      U[3 * i + 1] += v.b[i] * v.s.uy[i];
      U[3 * i + 2] += v.b[i] * v.s.uz[i];
    }
    return FIB_SUCCESS;
  }
  /* The free-space stresslet pairs get the same clamping and damping as the
   * wall terms: sum_j b_i b_j K(x~_i - x~_j) E_j, with b_j folded into E_j and
   * b_i applied to the sum (through the scratch Ut), so that a bead's whole
   * velocity relative to the flow vanishes as its centre reaches the wall. */
  for (size_t j = 0; j < n; j++)
    for (int p = 0; p < 9; p++) v.Ep[9 * j + (size_t)p] = v.b[j] * v.E[9 * j + (size_t)p];
  memset(v.Ut, 0, 3 * n * sizeof *v.Ut);
  fib_rpy_stresslet_pairs(m, v.xt, v.Ep, v.Ut);
  for (size_t i = 0; i < n; i++)
    for (int p = 0; p < 3; p++) U[3 * i + p] += v.b[i] * v.Ut[3 * i + p];
  for (size_t j = 0; j < n; j++) {
    const double *Ej = v.E + 9 * j;
    double PEP[9];
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) PEP[3 * p + q] = ((p == 2) != (q == 2)) ? -Ej[3 * p + q] : Ej[3 * p + q];
    for (size_t i = 0; i < n; i++) {
      double bb = v.b[i] * v.b[j], dU[3];
      if (bb == 0.0) continue;
      fib_wall_stresslet(v.xt + 3 * i, v.xt + 3 * j, Ej, m->a, dU);
      for (int p = 0; p < 3; p++) U[3 * i + p] += bb * dU[p];
      if (top) {
        /* top wall: the bottom kernel in mirrored coordinates with P E P */
        fib_wall_stresslet(v.xm + 3 * i, v.xm + 3 * j, PEP, m->a, dU);
        U[3 * i] += bb * dU[0];
        U[3 * i + 1] += bb * dU[1];
        U[3 * i + 2] -= bb * dU[2];
      }
    }
  }
  return FIB_SUCCESS;
}
