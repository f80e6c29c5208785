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
 * The R pass is a serial O(n^2) loop (run.threads splits only the fused passes). */
#include <math.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "mobility_internal.h"
#include "rpy_kernels.h"
#include "slit.h"
#include "wall_kernels.h"

/* Workspace: [rpy-wall2's][table FIB_SLIT_TABLE_DOUBLES][xt 3n][b n][Tz NZ n]
 * [W FIB_SLIT_W_DOUBLES n][exz n] (14 KB a bead: each bead's source contraction
 * for the panel being processed). */
static size_t work_size(size_t n) {
  return fib_wall_work_size(n) +
         (FIB_SLIT_TABLE_DOUBLES + (5 + FIB_SLIT_NZ + FIB_SLIT_W_DOUBLES) * n) * sizeof(double);
}

typedef struct slit_view { double *tab, *xt, *b, *Tz, *W, *exz; } slit_view;

static slit_view view(const fib_mobility *m) {
  double *w = (double *)(void *)((char *)m->work + fib_wall_work_size(m->n));
  size_t n = m->n;
  slit_view v = {w, w + FIB_SLIT_TABLE_DOUBLES, w + FIB_SLIT_TABLE_DOUBLES + 3 * n,
                 w + FIB_SLIT_TABLE_DOUBLES + 4 * n, w + FIB_SLIT_TABLE_DOUBLES + (4 + FIB_SLIT_NZ) * n,
                 w + FIB_SLIT_TABLE_DOUBLES + (4 + FIB_SLIT_NZ + FIB_SLIT_W_DOUBLES) * n};
  return v;
}

static int init(fib_mobility *m) { return fib_slit_table_build(m->h, m->a, view(m).tab); }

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

/* The R pass over every pair i <= j (self terms included), damping b_i b_j
 * folded into each block: table panel by table panel, each bead's source
 * contraction made once per panel in use, then the pairs beyond the table. */
static void slit_pass(const fib_mobility *m, const slit_view *v, const double *F, double *U, double *M) {
  size_t n = m->n;
  double mu = 1.0 / (6.0 * m->a), rmax = v->tab[2], e[2], R[9], S[5];
  unsigned used = 0, far = 0;
  for (size_t i = 0; i < n; i++)
    for (size_t j = i; j < n; j++) {
      double rho = separation(v, i, j, e);
      if (rho < rmax) used |= 1u << fib_slit_panel(v->tab, rho);
      else far = 1;
    }
  for (int p = 0; p < FIB_SLIT_PANELS; p++) {
    if (!(used & (1u << p))) continue;
    for (size_t j = 0; j < n; j++) fib_slit_contract(v->tab, p, 0, 4, v->Tz + FIB_SLIT_NZ * j, v->W + FIB_SLIT_W_DOUBLES * j);
    for (size_t i = 0; i < n; i++)
      for (size_t j = i; j < n; j++) {
        double c = mu * v->b[i] * v->b[j], rho = separation(v, i, j, e);
        if (c == 0.0 || rho >= rmax || fib_slit_panel(v->tab, rho) != p) continue;
        fib_slit_eval_contracted(v->tab, rho, v->Tz + FIB_SLIT_NZ * i, v->Tz + FIB_SLIT_NZ * j,
                                 v->W + FIB_SLIT_W_DOUBLES * i, v->W + FIB_SLIT_W_DOUBLES * j, S);
        fib_slit_block(S, e, R);
        add_block(n, i, j, c, R, F, U, M);
      }
  }
  if (!far) return;
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      double c = mu * v->b[i] * v->b[j], rho = separation(v, i, j, e);
      if (c == 0.0 || rho < rmax) continue;
      far_block(m, v, i, j, rho, e, R);
      add_block(n, i, j, c, R, F, U, M);
    }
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

/* rpy-wall2's ambient term plus the slit correction of the stresslet coupling
 * for the Exz part of each bead's strain (every flow of fib_flow.h is of that
 * form; other components keep the superposed images): the self terms, the
 * pairs panel by panel as in slit_pass (both directions of a pair: the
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
  double rmax = v.tab[2], e[2], PQW[3];
  unsigned used = 0, far = 0;
  for (size_t i = 0; i < n; i++)
    for (size_t j = i; j < n; j++) {
      double rho = separation(&v, i, j, e);
      if (rho < rmax) used |= 1u << fib_slit_panel(v.tab, rho);
      else far = 1;
    }
  for (int p = 0; p < FIB_SLIT_PANELS; p++) {
    if (!(used & (1u << p))) continue;
    for (size_t j = 0; j < n; j++)
      fib_slit_contract(v.tab, p, FIB_SLIT_P, FIB_SLIT_NS, v.Tz + FIB_SLIT_NZ * j, v.W + FIB_SLIT_W_DOUBLES * j);
    for (size_t i = 0; i < n; i++)
      for (size_t j = i; j < n; j++) {
        double rho = separation(&v, i, j, e);
        if (v.b[i] * v.b[j] == 0.0 || rho >= rmax || fib_slit_panel(v.tab, rho) != p) continue;
        /* target i, source j (direction e) */
        double c = v.b[i] * v.exz[j];
        fib_slit_eval_stresslet_contracted(v.tab, rho, v.Tz + FIB_SLIT_NZ * i, v.W + FIB_SLIT_W_DOUBLES * j, PQW);
        U[3 * i] += c * (PQW[0] - PQW[1] * (e[0] * e[0] - 0.5));
        U[3 * i + 1] -= c * PQW[1] * e[0] * e[1];
        U[3 * i + 2] += c * PQW[2] * e[0];
        if (j == i) continue;
        /* target j, source i (direction -e) */
        c = v.b[j] * v.exz[i];
        fib_slit_eval_stresslet_contracted(v.tab, rho, v.Tz + FIB_SLIT_NZ * j, v.W + FIB_SLIT_W_DOUBLES * i, PQW);
        U[3 * j] += c * (PQW[0] - PQW[1] * (e[0] * e[0] - 0.5));
        U[3 * j + 1] -= c * PQW[1] * e[0] * e[1];
        U[3 * j + 2] -= c * PQW[2] * e[0];
      }
  }
  if (!far) return FIB_SUCCESS;
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      double rho = separation(&v, i, j, e), dU[3], me[2] = {-e[0], -e[1]};
      if (v.b[i] * v.b[j] == 0.0 || rho < rmax) continue;
      far_stresslet(m, &v, i, j, rho, e, dU);
      for (int p = 0; p < 3; p++) U[3 * i + p] += v.b[i] * v.exz[j] * dU[p];
      far_stresslet(m, &v, j, i, rho, me, dU);
      for (int p = 0; p < 3; p++) U[3 * j + p] += v.b[j] * v.exz[i] * dU[p];
    }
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
