/* mobility_rpy_slit.c -- the `rpy-slit` rung: two no-slip walls at z = 0 and
 * z = h without superposition error, at RPY level (issue 16; doc/hydrodynamics.md
 * 3.2; doc/accuracy.md, narrow channels).
 *
 *   U = b o [ M^RPY(x~) + dM_bottom(x~) + dM_top(x~) + R(x~) ] (b o F)
 *
 * The first three terms are rpy-wall2 (lib/mobility_wall.c, its fused passes,
 * the same clamp x~ to [a, h - a] and damping b); R is the exact slit
 * mobility's remainder, the images of images (lib/slit.h), read from a table
 * built once at fib_mobility_alloc (the type's init) for in-plane distances
 * rho < 8h, and beyond as Hele-Shaw minus the rest:
 *   R = M_HS - M^RPY - dM_bottom - dM_top,
 *   M_HS,ab / mu0 = 9 a w_i w_j (2 e_a e_b - delta_ab)/(h^3 rho^2),
 *   w = z (h - z) - a^2/3   (2 pi eta = 2, mu0 = 1/(6a) for eta = 1/pi),
 * the slit's far field to e^{-pi rho/h} ~ 1e-11 (its slowest evanescent mode).
 * M stays symmetric (R_ji = R_ij^T by construction) and, being the exact
 * Gram-form mobility at RPY level for non-overlapping beads, positive definite
 * where superposition is not (tests/check_rpy_slit.c).
 *
 * The ambient term is rpy-wall2's (v0 + Faxen + the stresslet coupling with
 * superposed single-wall images) plus the same kind of correction for the
 * stresslet coupling (lib/slit.h, P, Q, W) of each bead's Exz strain.
 * The R passes go row by row (rows split over the instance's threads like the
 * fused passes, lib/pair_dispatch.c), FIB_SLIT_ROWS rows at a time, table panel
 * by panel: the table contracted with each row bead's height (the group
 * sharing the table's loads), then the row's pairs of that panel
 * FIB_SLIT_CHUNK at a time, one a vector lane (lib/slit.h, fib_slit_kernels):
 * 5 NR (NZ + 1) multiply-adds a pair instead of fib_slit_eval's 4 NR NZ^2. */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <string.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "mobility_internal.h"
#include "pair_dispatch.h"
#include "rpy_kernels.h"
#include "slit.h"
#include "wall_kernels.h"

/* Workspace: [rpy-wall2's][table FIB_SLIT_TABLE_DOUBLES][its contraction
 * order FIB_SLIT_CT_DOUBLES][xt 3n][b n][Tz NZ n][exz n] (4.1 MB + 0.2 KB a
 * bead); the per-row contractions live on the stack (12 KB), the other
 * threads' sums in m->tbuf. */
#define SLIT_FIXED (FIB_SLIT_TABLE_DOUBLES + FIB_SLIT_CT_DOUBLES)
static size_t work_size(size_t n) {
  return fib_wall_work_size(n) + (SLIT_FIXED + (5 + FIB_SLIT_NZ) * n) * sizeof(double);
}

typedef struct slit_view { double *tab, *ct, *xt, *b, *Tz, *exz; } slit_view;

static slit_view view(const fib_mobility *m) {
  double *w = (double *)(void *)((char *)m->work + fib_wall_work_size(m->n));
  size_t n = m->n;
  slit_view v = {w,          w + FIB_SLIT_TABLE_DOUBLES,          w + SLIT_FIXED, w + SLIT_FIXED + 3 * n,
                 w + SLIT_FIXED + 4 * n, w + SLIT_FIXED + (4 + FIB_SLIT_NZ) * n};
  return v;
}

static int init(fib_mobility *m) {
  slit_view v = view(m);
  int st = fib_slit_table_build(m->h, m->a, v.tab);
  if (st == FIB_SUCCESS) fib_slit_contraction_tables(v.tab, v.ct);
  return st;
}

static int accepts(const fib_scene *s, char *msg, size_t len) {
  if (s->walls != 2)
    return fib_error_raise(FIB_EREFUSED, msg, len,
                           "rpy-slit models two walls (z = 0 and z = h), but channel.walls = %ld "
                           "(use rpy-wall1 for one wall, rpy for none)",
                           s->walls);
  if (!(s->h > 2.0))
    return fib_error_raise(FIB_EREFUSED, msg, len,
                           "rpy-slit needs channel.h > 2 (two bead diameters), channel.h = %g", s->h);
  return FIB_SUCCESS;
}

/* Clamped centres x~, damping b (as lib/mobility_wall.c: b = min(1, distance
 * to the nearer wall / a), >= 0) and each bead's Chebyshev height vector. */
static void prepare(const fib_mobility *m, const slit_view *v, const double *r) {
  double a = m->a, h = m->h;
  for (size_t i = 0; i < m->n; i++) {
    double z = r[3 * i + 2], zt = z < a ? a : (z > h - a ? h - a : z), d = z < h - z ? z : h - z;
    double b = d / a;
    v->b[i] = b < 0.0 ? 0.0 : (b > 1.0 ? 1.0 : b);
    v->xt[3 * i] = r[3 * i];
    v->xt[3 * i + 1] = r[3 * i + 1];
    v->xt[3 * i + 2] = zt;
    fib_slit_cheb_z(v->tab, zt, v->Tz + FIB_SLIT_NZ * i);
  }
}

/* In-plane separation of the clamped centres i, j and its direction e (zero at
 * rho = 0). */
static double separation(const slit_view *v, size_t i, size_t j, double e[2]) {
  double dx = v->xt[3 * i] - v->xt[3 * j], dy = v->xt[3 * i + 1] - v->xt[3 * j + 1];
  double rho = sqrt(dx * dx + dy * dy);
  e[0] = rho > 0.0 ? dx / rho : 0.0;
  e[1] = rho > 0.0 ? dy / rho : 0.0;
  return rho;
}

/* R[9] (units of mu0) of target i, source j beyond the table (rho >= 8h):
 * Hele-Shaw minus what the fused pass added. */
static void far_block(const fib_mobility *m, const slit_view *v, size_t i, size_t j, double rho,
                      const double e[2], double R[9]) {
  const double *xi = v->xt + 3 * i, *xj = v->xt + 3 * j;
  double a = m->a, h = m->h, Bm[9], Tm[9], d[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
  double r = sqrt(rho * rho + d[2] * d[2]), f, g;
  fib_rpy_tt(r, a, &f, &g);
  fib_wall_uf(xi, xj, a, Bm);
  fib_wall_uf_top(xi, xj, a, h, Tm);
  double wi = xi[2] * (h - xi[2]) - a * a / 3.0, wj = xj[2] * (h - xj[2]) - a * a / 3.0;
  double hs = 9.0 * a * wi * wj / (h * h * h * rho * rho);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) {
      double H = (p < 2 && q < 2) ? hs * (2.0 * e[p] * e[q] - (p == q ? 1.0 : 0.0)) : 0.0;
      R[3 * p + q] = H - ((p == q ? f : 0.0) + g * d[p] * d[q] / (r * r)) - Bm[3 * p + q] - Tm[3 * p + q];
    }
}

/* Add the block c R of target i, source j and its transpose for (j, i):
 * into U from F (matrix-free, M NULL) or into the dense M (3n columns). */
static void add_block(size_t n, size_t i, size_t j, double c, const double R[9], const double *F, double *U,
                      double *M) {
  if (M) {
    size_t d = 3 * n;
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) {
        M[(3 * i + (size_t)p) * d + 3 * j + (size_t)q] += c * R[3 * p + q];
        if (j != i) M[(3 * j + (size_t)q) * d + 3 * i + (size_t)p] += c * R[3 * p + q];
      }
    return;
  }
  const double *Fj = F + 3 * j, *Fi = F + 3 * i;
  for (int p = 0; p < 3; p++) U[3 * i + p] += c * (R[3 * p] * Fj[0] + R[3 * p + 1] * Fj[1] + R[3 * p + 2] * Fj[2]);
  if (j != i)
    for (int p = 0; p < 3; p++) U[3 * j + p] += c * (R[p] * Fi[0] + R[3 + p] * Fi[1] + R[6 + p] * Fi[2]);
}

/* The panels of row i's pairs (j >= i) inside the table (bit p) and, in *far,
 * whether any pair lies beyond it. */
static unsigned row_panels(const slit_view *v, size_t n, size_t i, int *far) {
  double rmax = v->tab[2], e[2];
  unsigned used = 0;
  *far = 0;
  for (size_t j = i; j < n; j++) {
    double rho = separation(v, i, j, e);
    if (rho < rmax) used |= 1u << fib_slit_panel(v->tab, rho);
    else *far = 1;
  }
  return used;
}

/* One chunk of row i's pairs in panel p: the bead index, rho and the height
 * vector of each lane. */
typedef struct chunk {
  size_t j[FIB_SLIT_CHUNK];
  double rho[FIB_SLIT_CHUNK], e[FIB_SLIT_CHUNK][2], T[FIB_SLIT_NZ * FIB_SLIT_CHUNK];
  int len;
} chunk;

static void chunk_reset(chunk *ch) { ch->len = 0; }

static void chunk_push(chunk *ch, const slit_view *v, size_t j, double rho, const double e[2]) {
  int l = ch->len++;
  ch->j[l] = j;
  ch->rho[l] = rho;
  ch->e[l][0] = e[0];
  ch->e[l][1] = e[1];
  for (int k = 0; k < FIB_SLIT_NZ; k++) ch->T[k * FIB_SLIT_CHUNK + l] = v->Tz[FIB_SLIT_NZ * j + (size_t)k];
}

enum { NW = FIB_SLIT_NZ * FIB_SLIT_NR, L = FIB_SLIT_CHUNK };

/* Row i of the R pass (pairs j >= i, self term included, damping b_i b_j
 * folded into each block) into U (matrix-free) or M (dense). */
static void mob_flush(const fib_mobility *m, const slit_view *v, size_t i, int p, const double *V, chunk *ch,
                      const double *F, double *U, double *M) {
  double out[5 * L], R[9], mu = 1.0 / (6.0 * m->a);
  fib_slit_kernels_current()->chunk(v->tab[0], p, 5, V, ch->rho, ch->T, out);
  for (int l = 0; l < ch->len; l++) {
    size_t j = ch->j[l];
    /* Y(zi, zj) = -X(zj, zi): slot 3 is X with the row as the source */
    double S[5] = {out[l], out[L + l], out[2 * L + l], -out[3 * L + l], out[4 * L + l]};
    fib_slit_block(S, ch->e[l], R);
    add_block(m->n, i, j, mu * v->b[i] * v->b[j], R, F, U, M);
  }
  chunk_reset(ch);
}

/* Rows [g, g + FIB_SLIT_ROWS) with some undamped ones: live[r] (row index or
 * SIZE_MAX), each row's panels, their union, whether any is beyond the table. */
typedef struct row_group {
  size_t live[FIB_SLIT_ROWS];
  unsigned used[FIB_SLIT_ROWS], all;
  int far[FIB_SLIT_ROWS];
} row_group;

static void group_rows(const slit_view *v, size_t n, size_t g, size_t i1, row_group *G) {
  G->all = 0;
  for (int r = 0; r < FIB_SLIT_ROWS; r++) {
    size_t i = g + (size_t)r;
    G->live[r] = SIZE_MAX;
    G->used[r] = 0;
    G->far[r] = 0;
    if (i >= i1 || v->b[i] == 0.0) continue; /* every block of a damped row is zero */
    G->live[r] = i;
    G->used[r] = row_panels(v, n, i, &G->far[r]);
    G->all |= G->used[r];
  }
}

/* V[r] (ns slots) of the group's rows for panel p: slot q of scalar sc[q],
 * contracted in the source's height if os[q]; rows not live write scratch. */
static void group_contract(const slit_view *v, const row_group *G, int p, int ns, const int *sc, const int *os,
                           double *V, double *scratch) {
  const fib_slit_kernels *k = fib_slit_kernels_current();
  size_t first = SIZE_MAX;
  for (int r = 0; r < FIB_SLIT_ROWS && first == SIZE_MAX; r++) first = G->live[r];
  for (int q = 0; q < ns; q++) {
    const double *T[FIB_SLIT_ROWS];
    double *W[FIB_SLIT_ROWS];
    for (int r = 0; r < FIB_SLIT_ROWS; r++) {
      size_t i = G->live[r] == SIZE_MAX ? first : G->live[r];
      T[r] = v->Tz + FIB_SLIT_NZ * i;
      W[r] = G->live[r] == SIZE_MAX ? scratch + (size_t)r * NW : V + ((size_t)r * (size_t)ns + (size_t)q) * NW;
    }
    k->contract(fib_slit_contraction(v->ct, sc[q], p, os[q]), T, W);
  }
}

/* Rows [i0, i1) of the R pass (pairs j >= i, self term included, damping
 * b_i b_j folded into each block) into U (matrix-free) or M (dense), in groups
 * of FIB_SLIT_ROWS rows sharing the table's loads. */
static void mob_rows(const fib_mobility *m, const slit_view *v, size_t i0, size_t i1, const double *F, double *U,
                     double *M) {
  size_t n = m->n;
  /* the row as the target for A, B, X, Z (slots 0, 1, 2, 4), as the source
   * for Y (slot 3) */
  static const int sc[5] = {FIB_SLIT_A, FIB_SLIT_B, FIB_SLIT_X, FIB_SLIT_X, FIB_SLIT_Z};
  static const int os[5] = {0, 0, 0, 1, 0};
  double rmax = v->tab[2], e[2], R[9], V[FIB_SLIT_ROWS * 5 * NW], scratch[FIB_SLIT_ROWS * NW];
  double mu = 1.0 / (6.0 * m->a);
  chunk ch;
  memset(&ch, 0, sizeof ch); /* the lanes past a chunk's length are computed too: finite */
  for (size_t g = i0; g < i1; g += FIB_SLIT_ROWS) {
    row_group G;
    group_rows(v, n, g, i1, &G);
    for (int p = 0; p < FIB_SLIT_PANELS; p++) {
      if (!(G.all & (1u << p))) continue;
      group_contract(v, &G, p, 5, sc, os, V, scratch);
      for (int r = 0; r < FIB_SLIT_ROWS; r++) {
        size_t i = G.live[r];
        if (i == SIZE_MAX || !(G.used[r] & (1u << p))) continue;
        const double *Vr = V + (size_t)r * 5 * NW;
        chunk_reset(&ch);
        for (size_t j = i; j < n; j++) {
          double rho = separation(v, i, j, e);
          if (v->b[j] == 0.0 || rho >= rmax || fib_slit_panel(v->tab, rho) != p) continue;
          chunk_push(&ch, v, j, rho, e);
          if (ch.len == L) mob_flush(m, v, i, p, Vr, &ch, F, U, M);
        }
        if (ch.len) mob_flush(m, v, i, p, Vr, &ch, F, U, M);
      }
    }
    for (int r = 0; r < FIB_SLIT_ROWS; r++) {
      size_t i = G.live[r];
      if (i == SIZE_MAX || !G.far[r]) continue;
      for (size_t j = i + 1; j < n; j++) {
        double c = mu * v->b[i] * v->b[j], rho = separation(v, i, j, e);
        if (c == 0.0 || rho < rmax) continue;
        far_block(m, v, i, j, rho, e, R);
        add_block(n, i, j, c, R, F, U, M);
      }
    }
  }
}

/* Thread t's output for the matrix-free passes: U itself for t = 0, else its
 * zeroed block of m->tbuf (3n of its 3 FIB_SOA_STRIDE(n) doubles). */
static double *thread_out(const fib_mobility *m, int t, double *U) {
  if (!U || t == 0) return U;
  double *b = m->tbuf + (size_t)(t - 1) * 3 * FIB_SOA_STRIDE(m->n);
  memset(b, 0, 3 * m->n * sizeof *b);
  return b;
}

/* The other threads' sums into U in thread order: the result depends on the
 * thread count by rounding only. */
static void thread_reduce(const fib_mobility *m, double *U) {
  for (int t = 1; t < m->threads; t++) {
    const double *b = m->tbuf + (size_t)(t - 1) * 3 * FIB_SOA_STRIDE(m->n);
    for (size_t k = 0; k < 3 * m->n; k++) U[k] += b[k];
  }
}

/* The R pass over every pair i <= j; the dense blocks (i, j) and (j, i) belong
 * to row min(i, j) alone, so threads write M directly. */
static void slit_pass(const fib_mobility *m, const slit_view *v, const double *F, double *U, double *M) {
  if (m->threads <= 1) {
    mob_rows(m, v, 0, m->n, F, U, M);
    return;
  }
#pragma omp parallel num_threads(m->threads)
  {
    int t = omp_get_thread_num();
    double *Ut = thread_out(m, t, U);
    mob_rows(m, v, m->split[t], m->split[t + 1], F, Ut, M);
  }
  if (U) thread_reduce(m, U);
}

static int apply(const fib_mobility *m, const double *r, const double *F, double *U) {
  int st = fib_wall_apply(m, 1, r, F, U);
  if (st) return st;
  slit_view v = view(m);
  prepare(m, &v, r);
  slit_pass(m, &v, F, U, NULL);
  return FIB_SUCCESS;
}

static int assemble(const fib_mobility *m, const double *r, double *M) {
  int st = fib_wall_assemble(m, 1, r, M);
  if (st) return st;
  slit_view v = view(m);
  prepare(m, &v, r);
  slit_pass(m, &v, NULL, NULL, M);
  return FIB_SUCCESS;
}

/* dU[3] (velocity) of target i from the stresslet correction of source j for
 * unit Exz_j, beyond the table: the exact slit's far field minus what
 * fib_wall_ambient added (the free stresslet pair and both single-wall images).
 * The exact far field is Hele-Shaw's d/dz0 (the x derivative acts on the
 * evanescent G_az only): -S_xz d/dz0 M_HS,ax with S_xz = (20/3) a^3 (eta = 1/pi),
 * w_j' = h - 2 z_j (the source's Faxen leaves the derivative of the quadratic). */
static void far_stresslet(const fib_mobility *m, const slit_view *v, size_t i, size_t j, double rho,
                          const double e[2], double dU[3]) {
  const double *xi = v->xt + 3 * i, *xj = v->xt + 3 * j;
  double a = m->a, h = m->h, E[9] = {0, 0, 1, 0, 0, 0, 1, 0, 0}, Ub[3], Ut[3];
  double d[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]}, r = sqrt(rho * rho + d[2] * d[2]);
  double n[3] = {d[0] / r, d[1] / r, d[2] / r}, al, be, Uf[3];
  fib_rpy_stresslet(r, a, &al, &be);
  fib_rpy_stresslet_apply(al, be, n, E, Uf);
  fib_wall_stresslet(xi, xj, E, a, Ub);
  fib_wall_stresslet_top(xi, xj, E, a, h, Ut);
  double wi = xi[2] * (h - xi[2]) - a * a / 3.0, c = -(20.0 / 3.0) * a * a * a * 3.0 * wi * (h - 2.0 * xj[2]) /
                                                           (2.0 * h * h * h * rho * rho);
  double hs[3] = {c * (2.0 * e[0] * e[0] - 1.0), c * 2.0 * e[1] * e[0], 0.0};
  for (int p = 0; p < 3; p++) dU[p] = hs[p] - Uf[p] - Ub[p] - Ut[p];
}

static void amb_flush(const slit_view *v, size_t i, int p, const double *V, chunk *ch, double *U) {
  double out[6 * L];
  fib_slit_kernels_current()->chunk(v->tab[0], p, 6, V, ch->rho, ch->T, out);
  for (int l = 0; l < ch->len; l++) {
    size_t j = ch->j[l];
    const double *e = ch->e[l];
    /* target i, source j (direction e): slots 0..2 */
    double c = v->b[i] * v->exz[j], P = out[l], Q = out[L + l], W = out[2 * L + l];
    U[3 * i] += c * (P - Q * (e[0] * e[0] - 0.5));
    U[3 * i + 1] -= c * Q * e[0] * e[1];
    U[3 * i + 2] += c * W * e[0];
    if (j == i) continue;
    /* target j, source i (direction -e): slots 3..5 */
    c = v->b[j] * v->exz[i];
    P = out[3 * L + l];
    Q = out[4 * L + l];
    W = out[5 * L + l];
    U[3 * j] += c * (P - Q * (e[0] * e[0] - 0.5));
    U[3 * j + 1] -= c * Q * e[0] * e[1];
    U[3 * j + 2] -= c * W * e[0];
  }
  chunk_reset(ch);
}

/* Rows [i0, i1) of the stresslet correction (pairs j >= i, both directions),
 * grouped as in mob_rows. */
static void amb_rows(const fib_mobility *m, const slit_view *v, size_t i0, size_t i1, double *U) {
  size_t n = m->n;
  /* P, Q, W are not symmetric in (z, z0): the row as the target (slots 0..2),
   * then as the source (3..5) */
  static const int sc[6] = {FIB_SLIT_P, FIB_SLIT_Q, FIB_SLIT_W, FIB_SLIT_P, FIB_SLIT_Q, FIB_SLIT_W};
  static const int os[6] = {0, 0, 0, 1, 1, 1};
  double rmax = v->tab[2], e[2], V[FIB_SLIT_ROWS * 6 * NW], scratch[FIB_SLIT_ROWS * NW];
  chunk ch;
  memset(&ch, 0, sizeof ch); /* the lanes past a chunk's length are computed too: finite */
  for (size_t g = i0; g < i1; g += FIB_SLIT_ROWS) {
    row_group G;
    group_rows(v, n, g, i1, &G);
    for (int p = 0; p < FIB_SLIT_PANELS; p++) {
      if (!(G.all & (1u << p))) continue;
      group_contract(v, &G, p, 6, sc, os, V, scratch);
      for (int r = 0; r < FIB_SLIT_ROWS; r++) {
        size_t i = G.live[r];
        if (i == SIZE_MAX || !(G.used[r] & (1u << p))) continue;
        const double *Vr = V + (size_t)r * 6 * NW;
        chunk_reset(&ch);
        for (size_t j = i; j < n; j++) {
          double rho = separation(v, i, j, e);
          if (v->b[j] == 0.0 || rho >= rmax || fib_slit_panel(v->tab, rho) != p) continue;
          chunk_push(&ch, v, j, rho, e);
          if (ch.len == L) amb_flush(v, i, p, Vr, &ch, U);
        }
        if (ch.len) amb_flush(v, i, p, Vr, &ch, U);
      }
    }
    for (int r = 0; r < FIB_SLIT_ROWS; r++) {
      size_t i = G.live[r];
      if (i == SIZE_MAX || !G.far[r]) continue;
      for (size_t j = i + 1; j < n; j++) {
        double rho = separation(v, i, j, e), dU[3], me[2] = {-e[0], -e[1]};
        if (v->b[j] == 0.0 || rho < rmax) continue;
        far_stresslet(m, v, i, j, rho, e, dU);
        for (int q = 0; q < 3; q++) U[3 * i + q] += v->b[i] * v->exz[j] * dU[q];
        far_stresslet(m, v, j, i, rho, me, dU);
        for (int q = 0; q < 3; q++) U[3 * j + q] += v->b[j] * v->exz[i] * dU[q];
      }
    }
  }
}

/* rpy-wall2's ambient term plus the slit correction of the stresslet coupling
 * for the Exz part of each bead's strain (every flow of fib_flow.h is of that
 * form; other components keep the superposed images): the self terms, the
 * pairs row by row as in slit_pass (both directions of a pair: the
 * coefficients are not symmetric in (z_i, z_j)), and Hele-Shaw beyond the table. */
static int ambient(const fib_mobility *m, const double *r, double *U) {
  int st = fib_wall_ambient(m, 1, r, U);
  if (st || m->flow.type == &fib_flow_none) return st;
  slit_view v = view(m);
  prepare(m, &v, r);
  size_t n = m->n;
  int any = 0;
  for (size_t j = 0; j < n; j++) {
    double E[9];
    fib_flow_strain(&m->flow, r + 3 * j, E);
    v.exz[j] = v.b[j] * 0.5 * (E[2] + E[6]);
    any |= v.exz[j] != 0.0;
  }
  if (!any) return FIB_SUCCESS;
  if (m->threads <= 1) {
    amb_rows(m, &v, 0, n, U);
    return FIB_SUCCESS;
  }
#pragma omp parallel num_threads(m->threads)
  {
    int t = omp_get_thread_num();
    double *Ut = thread_out(m, t, U);
    amb_rows(m, &v, m->split[t], m->split[t + 1], Ut);
  }
  thread_reduce(m, U);
  return FIB_SUCCESS;
}

const fib_mobility_type fib_mobility_rpy_slit = {
    .name = "rpy-slit",
    .description = "rpy + exact two-wall (slit) reflection at RPY level, tabulated, for the mobility "
                   "and the stresslet coupling",
    .reference = "Liron & Mochon, J. Eng. Math. 10, 287 (1976); Swan & Brady, Phys. Fluids 22, 103301 "
                 "(2010); Balboa Usabiaga, Delmotte & Donev (2017) (damping)",
    .caps = FIB_MOB_PAIR | FIB_MOB_STRESSLET | FIB_MOB_WALL1 | FIB_MOB_WALL2 | FIB_MOB_DENSE,
    .work_size = work_size,
    .accepts = accepts,
    .apply = apply,
    .ambient = ambient,
    .assemble = assemble,
    .init = init,
};
