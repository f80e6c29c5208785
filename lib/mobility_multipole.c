/* mobility_multipole.c -- the `multipole` rung: induced-force multipoles of order L with
 * lubrication, unbounded fluid (doc/hydrodynamics.md 7; lib/multipole.h).
 *
 * Per evaluation (positions r):
 *   1. B (n = N nb unknowns: self blocks and every pair block, lib/multipole.c), Cholesky
 *      B = U^T U;
 *   2. Y = U^-T K and the truncated FT grand resistance R_L = Y^T Y (6N x 6N, unknowns
 *      ordered U_1 .. U_N, Omega_1 .. Omega_N); the strain drive Phi_L = Y^T U^-T c_rel, c_rel
 *      the projection of the ambient flow relative to each bead's rigid part (its rate of
 *      strain and, for v0_x(z) flows, its curvature: the response to the ambient strain);
 *   3. lubrication (Cichocki et al. 1994, section V): every pair closer than the cutoff adds
 *      w (R^2B_exact - R^2B_L) and w (Phi^2B_exact - Phi^2B_L), the exact two-sphere functions
 *      of lib/lub_functions.h minus the same order-L method's own two-sphere values
 *      (fib_mp_two_sphere), so nothing is counted twice; w = 1 - 3u^2 + 2u^3 in the taper;
 *   4. Cholesky of R; torque-free beads with forces F move with
 *        V = V_inf + R^-1 ([F; 0] + Phi),   V_inf = (v0(x_i), omega0/2).
 * The factorisation is cached for the last positions (apply and ambient at one
 * configuration share it), which makes an instance unsafe to share between threads.
 * Cost ~ (N nb)^3 / 3 flops per evaluation (nb = 9, 24, 45, 72, 105 for L = 1 .. 5); the
 * workspace is sized for FIB_MP_LMAX whatever the order. */
#include <lapacke.h>
#include <math.h>
#include <string.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "lub_functions.h"
#include "multipole.h"
#include "multipole_rung.h"

#define ETA (1.0 / FIB_MP_PI) /* fibflow's units (fib_mobility.h) */

typedef struct mp_state {
  fib_mp c;
  double cut, taper; /* lubrication cutoff (r/a) and taper width (a) */
  int strain_off;    /* test-only: no strain response */
  int cached;        /* rc holds the positions of the factorisation */
} mp_state;

typedef struct mp_view {
  mp_state *st;
  double *B, *Y, *Yt, *R, *crel, *phi, *v, *rc, *blk, *two;
} mp_view;

static size_t round8(size_t x) { return (x + 7u) & ~(size_t)7u; }

static size_t doubles(size_t N) {
  const size_t nb = FIB_MP_NBMAX, n = N * nb, n6 = 6 * N;
  return n * n + 2 * n * n6 + n6 * n6 + n + 3 * n6 + 3 * N + 2 * nb * nb + FIB_MP_NROT +
         fib_mp_two_work(FIB_MP_NBMAX);
}

static size_t work_size(size_t N) { return round8(sizeof(mp_state)) + doubles(N) * sizeof(double); }

static mp_view view(const fib_mobility *m) {
  mp_view v;
  const size_t N = m->n, n = N * (size_t)FIB_MP_NBMAX, n6 = 6 * N;
  v.st = (mp_state *)m->work;
  double *p = (double *)((char *)m->work + round8(sizeof(mp_state)));
  v.B = p;
  p += n * n;
  v.Y = p;
  p += n * n6;
  v.Yt = p;
  p += n * n6;
  v.R = p;
  p += n6 * n6;
  v.crel = p;
  p += n;
  v.phi = p;
  p += n6;
  v.v = p;
  p += 2 * n6;
  v.rc = p;
  p += 3 * N;
  v.blk = p;
  p += 2 * FIB_MP_NBMAX * FIB_MP_NBMAX + FIB_MP_NROT;
  v.two = p;
  return v;
}

/* y[0 .. m) += f x[0 .. m): the rank-1 updates of R_L (forced to vector code: at -O2 the
 * compiler's cheap cost model leaves this loop scalar). */
static void axpy(size_t m, double f, const double *restrict x, double *restrict y) {
#pragma omp simd
  for (size_t q = 0; q < m; q++) y[q] += f * x[q];
}

static int init(fib_mobility *m) {
  mp_state *st = (mp_state *)m->work;
  st->cut = FIB_MP_LUB_CUTOFF;
  st->taper = FIB_MP_LUB_TAPER;
  st->strain_off = 0;
  st->cached = 0;
  return fib_mp_init(&st->c, FIB_MP_ORDER_DEFAULT, m->a, ETA);
}

int fib_multipole_set(fib_mobility *m, int order, double cut, double taper) {
  if (!m || m->type != &fib_mobility_multipole) return FIB_EINVAL;
  if (order < 1 || order > FIB_MP_LMAX || !(taper >= 0.0) || !(cut - taper >= 2.0) || !isfinite(cut))
    return FIB_ERANGE;
  mp_view v = view(m);
  int st = fib_mp_init(&v.st->c, order, m->a, ETA);
  if (st) return st;
  v.st->cut = cut;
  v.st->taper = taper;
  v.st->cached = 0;
  return FIB_SUCCESS;
}

int fib_multipole_set_strain_coupling(fib_mobility *m, int on) {
  if (!m || m->type != &fib_mobility_multipole) return FIB_EINVAL;
  mp_view v = view(m);
  v.st->strain_off = !on;
  v.st->cached = 0;
  return FIB_SUCCESS;
}

/* c_rel of bead i (nb entries) and its rigid ambient motion (v0, omega0/2). */
static void ambient_bead(const fib_mobility *m, const fib_mp *c, const double x[3], double *crel,
                         double Vi[6], int strain_off) {
  double v[3], g[9], lap[3], E[9];
  fib_flow_eval(&m->flow, x, v, g, lap);
  for (int b = 0; b < 3; b++)
    for (int d = 0; d < 3; d++) E[3 * b + d] = 0.5 * (g[3 * b + d] + g[3 * d + b]);
  Vi[0] = v[0];
  Vi[1] = v[1];
  Vi[2] = v[2];
  Vi[3] = 0.5 * (g[7] - g[5]);
  Vi[4] = 0.5 * (g[2] - g[6]);
  Vi[5] = 0.5 * (g[3] - g[1]);
  for (int k = 0; k < c->nb; k++) {
    double acc = 0.0;
    if (!strain_off) {
      for (int q = 0; q < 9; q++) acc += c->E[9 * k + q] * E[q];
      for (int b = 0; b < 3; b++) acc += c->H[3 * k + b] * lap[b];
    }
    crel[k] = acc;
  }
}

/* Factorise for positions r: the Cholesky factor of R in v.R, Phi in v.phi. */
static int prepare(const fib_mobility *m, const double *r, const mp_view *v) {
  const size_t N = m->n;
  if (v->st->cached && memcmp(v->rc, r, 3 * N * sizeof *r) == 0) return FIB_SUCCESS;
  v->st->cached = 0;
  const fib_mp *c = &v->st->c;
  const int nb = c->nb;
  const size_t n = N * (size_t)nb, n6 = 6 * N;
  const double a = m->a;
  /* 1. B, upper triangle, column-major: block (j, i), j < i, holds B_ji = B_ij^T, so each
   * row of the pair block B_ij (d = R_i - R_j) is one contiguous column segment */
  for (size_t i = 0; i < N; i++) {
    for (int q = 0; q < nb; q++)
      for (int p = 0; p <= q; p++) v->B[(i * nb + p) + (i * nb + q) * n] = c->S[p * nb + q];
    for (size_t j = 0; j < i; j++) {
      const double d[3] = {r[3 * i] - r[3 * j], r[3 * i + 1] - r[3 * j + 1], r[3 * i + 2] - r[3 * j + 2]};
      /* touching or overlapping spheres: outside the pair series' range (and lubrication
       * keeps free beads apart, so only a failed step gets here) */
      if (!(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 4.0 * c->a * c->a)) return FIB_ESOLVER;
      double *out = v->two; /* nb^2 scratch: the two-sphere work is free here */
      fib_mp_pair_block(c, d, out, v->blk);
      for (int q = 0; q < nb; q++) memcpy(v->B + j * nb + (i * nb + q) * n, out + q * nb, (size_t)nb * sizeof *out);
    }
  }
  if (LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'U', (lapack_int)n, v->B, (lapack_int)n) != 0)
    return FIB_ESOLVER;
  /* 2. Y = U^-T K (B = U^T U), R_L = Y^T Y; c_rel and Phi_L */
  memset(v->Y, 0, n * n6 * sizeof *v->Y);
  for (size_t i = 0; i < N; i++)
    for (int k = 0; k < nb; k++)
      for (int b = 0; b < 3; b++) {
        v->Y[(i * nb + k) + (3 * i + b) * n] = c->K[6 * k + b];
        v->Y[(i * nb + k) + (3 * N + 3 * i + b) * n] = c->K[6 * k + 3 + b];
      }
  LAPACKE_dtrtrs_work(LAPACK_COL_MAJOR, 'U', 'T', 'N', (lapack_int)n, (lapack_int)n6, v->B, (lapack_int)n,
                      v->Y, (lapack_int)n);
  /* R_L = Y^T Y as rank-1 updates over the rows of Y (the inner loop runs along a column of
   * R: contiguous, so it vectorises); Yt = Y transposed */
  for (size_t P = 0; P < n6; P++)
    for (size_t p = 0; p < n; p++) v->Yt[p * n6 + P] = v->Y[p + P * n];
  memset(v->R, 0, n6 * n6 * sizeof *v->R);
  for (size_t p = 0; p < n; p++) {
    const double *y = v->Yt + p * n6;
    for (size_t P = 0; P < n6; P++) {
      const double f = y[P];
      if (f == 0.0) continue; /* Y's column of bead b is zero above b's rows */
      axpy(n6 - P, f, y + P, v->R + P * n6 + P);
    }
  }
  double *Vinf = v->v + n6; /* second half of v: the rigid ambient motions */
  for (size_t i = 0; i < N; i++) {
    double Vi[6];
    ambient_bead(m, c, r + 3 * i, v->crel + i * nb, Vi, v->st->strain_off);
    for (int b = 0; b < 3; b++) {
      Vinf[3 * i + b] = Vi[b];
      Vinf[3 * N + 3 * i + b] = Vi[3 + b];
    }
  }
  LAPACKE_dtrtrs_work(LAPACK_COL_MAJOR, 'U', 'T', 'N', (lapack_int)n, 1, v->B, (lapack_int)n, v->crel,
                      (lapack_int)n);
  for (size_t P = 0; P < n6; P++) {
    double acc = 0.0;
    const double *yp = v->Y + P * n;
    for (size_t p = 0; p < n; p++) acc += yp[p] * v->crel[p];
    v->phi[P] = acc;
  }
  /* 3. lubrication */
  for (size_t i = 0; i < N; i++)
    for (size_t j = i + 1; j < N; j++) {
      double d[3] = {r[3 * j] - r[3 * i], r[3 * j + 1] - r[3 * i + 1], r[3 * j + 2] - r[3 * i + 2]};
      const double rr = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), s = rr / a;
      const double w = fib_lub_taper(s, v->st->cut, v->st->taper);
      if (w == 0.0) continue;
      for (int p = 0; p < 3; p++) d[p] /= rr; /* unit vector from i (1) to j (2) */
      double XL[10], gL[3], X[10], G[FIB_LUB_STRAIN_N], dX[10], D[144];
      if (fib_mp_two_sphere(c, rr, XL, gL, v->two)) return FIB_ESOLVER;
      fib_lub_pair_exact(s - 2.0, X);
      for (int q = 0; q < 10; q++) dX[q] = w * (X[q] - XL[q]);
      fib_lub_pair_matrix(a, dX, d, D);
      size_t gi[12];
      for (int p = 0; p < 3; p++) {
        gi[p] = 3 * N + 3 * i + (size_t)p;
        gi[3 + p] = 3 * N + 3 * j + (size_t)p;
        gi[6 + p] = 3 * i + (size_t)p;
        gi[9 + p] = 3 * j + (size_t)p;
      }
      for (int P = 0; P < 12; P++)
        for (int Q = 0; Q < 12; Q++)
          if (gi[P] >= gi[Q]) v->R[gi[P] + gi[Q] * n6] += D[12 * P + Q];
      if (v->st->strain_off) continue;
      double Ec[9], mid[3], Gd[12];
      for (int p = 0; p < 3; p++) mid[p] = 0.5 * (r[3 * i + p] + r[3 * j + p]);
      fib_flow_strain(&m->flow, mid, Ec);
      fib_lub_strain_exact(s - 2.0, G);
      fib_lub_strain_drive(a, w * (G[FIB_LUB_XG11] - G[FIB_LUB_XG12] - gL[0]),
                           w * (G[FIB_LUB_YG11] - G[FIB_LUB_YG12] - gL[1]),
                           w * (G[FIB_LUB_YH11] + G[FIB_LUB_YH12] - gL[2]), d, Ec, Gd);
      for (int P = 0; P < 12; P++) v->phi[gi[P]] += Gd[P];
    }
  /* 4. Cholesky of R */
  if (LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', (lapack_int)n6, v->R, (lapack_int)n6) != 0)
    return FIB_ESOLVER;
  memcpy(v->rc, r, 3 * N * sizeof *r);
  v->st->cached = 1;
  return FIB_SUCCESS;
}

static int apply(const fib_mobility *m, const double *r, const double *F, double *U) {
  mp_view v = view(m);
  int st = prepare(m, r, &v);
  if (st) return st;
  const size_t N = m->n, n6 = 6 * N;
  memset(v.v, 0, n6 * sizeof *v.v);
  memcpy(v.v, F, 3 * N * sizeof *F);
  LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'L', (lapack_int)n6, 1, v.R, (lapack_int)n6, v.v, (lapack_int)n6);
  memcpy(U, v.v, 3 * N * sizeof *U);
  return FIB_SUCCESS;
}

static int ambient(const fib_mobility *m, const double *r, double *U) {
  mp_view v = view(m);
  int st = prepare(m, r, &v);
  if (st) return st;
  const size_t N = m->n, n6 = 6 * N;
  double *x = v.v, *Vinf = v.v + n6;
  memcpy(x, v.phi, n6 * sizeof *x);
  LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'L', (lapack_int)n6, 1, v.R, (lapack_int)n6, x, (lapack_int)n6);
  for (size_t p = 0; p < 3 * N; p++) U[p] = Vinf[p] + x[p];
  return FIB_SUCCESS;
}

int fib_multipole_resistance(const fib_mobility *m, const double *r, double *R, double *phi) {
  if (!m || m->type != &fib_mobility_multipole) return FIB_EINVAL;
  mp_view v = view(m);
  v.st->cached = 0;
  /* prepare leaves the Cholesky factor: R = L L^T */
  int st = prepare(m, r, &v);
  if (st) return st;
  const size_t n6 = 6 * m->n;
  for (size_t P = 0; P < n6; P++)
    for (size_t Q = 0; Q <= P; Q++) {
      double acc = 0.0;
      for (size_t k = 0; k <= Q; k++) acc += v.R[P + k * n6] * v.R[Q + k * n6];
      R[P + Q * n6] = R[Q + P * n6] = acc;
    }
  if (phi) memcpy(phi, v.phi, n6 * sizeof *phi);
  return FIB_SUCCESS;
}

static int accepts(const fib_scene *s, char *msg, size_t len) {
  if (s->walls != 0)
    return fib_error_raise(FIB_EREFUSED, msg, len,
                           "multipole models unbounded fluid only (channel.walls = 0), but "
                           "channel.walls = %ld: its wall stage is not built yet (use lub or "
                           "rpy-wall2 for walled scenes)",
                           s->walls);
  /* the pair series holds for centre distances above 2a (one bead diameter, 1 d) */
  for (size_t k = 0; k < s->n_fibers; k++)
    if (!(s->fiber[k].l0 > 1.0))
      return fib_error_raise(FIB_EREFUSED, msg, len,
                             "multipole needs beads that do not touch (bond length above one bead "
                             "diameter, 1 d), but fiber %zu has fiber.l0 = %g",
                             k + 1, s->fiber[k].l0);
  return FIB_SUCCESS;
}

static const fib_rung_key keys[] = {
    {.key = "model.multipole_order", .kind = FIB_VALUE_INT, .def = "3",
     .range = FIB_RANGE_GE | FIB_RANGE_LE, .lo = 1, .hi = FIB_MP_LMAX, .valid = "in [1, 5]", .unit = "1",
     .meaning = "multipole: multipole order L (Cichocki et al. 1994; HYDROLIB's l_max = L - 1)"},
    {.key = "model.multipole_lub_cutoff", .kind = FIB_VALUE_REAL, .def = "6",
     .range = FIB_RANGE_GE, .lo = 3, .valid = ">= 3", .unit = "a",
     .meaning = "multipole: pairs with centre distance below this (bead radii) get the lubrication "
                "correction"},
    {.key = NULL},
};

static int configure(fib_mobility *m, const fib_scene *s, char *msg, size_t len) {
  fib_scene_value order, cut;
  if (fib_scene_get(s, keys[0].key, &order) || fib_scene_get(s, keys[1].key, &cut))
    return fib_error_raise(FIB_EINTERNAL, msg, len, "%s, %s: not in the scene", keys[0].key, keys[1].key);
  int st = fib_multipole_set(m, (int)order.i, cut.x, FIB_MP_LUB_TAPER);
  if (st)
    return fib_error_raise(st, msg, len, "%s = %ld, %s = %g: refused by multipole", keys[0].key,
                           order.i, keys[1].key, cut.x);
  return FIB_SUCCESS;
}

const fib_mobility_type fib_mobility_multipole = {
    .name = "multipole",
    .description = "induced-force multipoles of order L (model.multipole_order) with exact two-sphere "
                   "lubrication (FTS: strain response included); unbounded fluid only",
    .reference = "Cichocki, Felderhof, Hinsen, Wajnryb & Blawzdziewicz, J. Chem. Phys. 100, 3780 (1994); "
                 "Hinsen, Comput. Phys. Commun. 88, 327 (1995); Jeffrey & Onishi, J. Fluid Mech. 139, "
                 "261 (1984); Jeffrey, Phys. Fluids A 4, 16 (1992)",
    .caps = FIB_MOB_PAIR | FIB_MOB_STRESSLET,
    .work_size = work_size,
    .accepts = accepts,
    .apply = apply,
    .ambient = ambient,
    .assemble = NULL,
    .keys = keys,
    .configure = configure,
    .init = init,
};
