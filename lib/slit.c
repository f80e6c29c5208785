/* slit.c -- the exact slit reflection correction and its table (slit.h).
 *
 * Per wavenumber k the reflected field of the slit is computed as in
 * scripts/derive/slit_reference.py (the same wall data, basis and boundary
 * rows), but only its difference to the two single-wall reflections is kept:
 * the single-wall coefficients are the closed forms of that script's
 * _one_wall, subtracted coefficient by coefficient in long double.  Long double
 * (64-bit mantissa) instead of the script's mpmath: the first node of the
 * first panel sits at kh ~ 5e-3, where the 4 x 4 system's condition is ~2e5,
 * leaving ~1e-14 relative, well inside the 1e-10 mu0 the rung needs.  The
 * stresslet coupling (slit.h, P, Q, W) reuses the same systems with the
 * stresslet's Faxen coefficient a^2/10 and the source-height derivative of the
 * wall data (the force dipole), as slit_reference.py's stresslet_lag. */
#include <gsl/gsl_math.h>
#include <gsl/gsl_sf_bessel.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fib_status.h"
#include "slit.h"
#include "pair_dispatch.h"

typedef long double ld;

static const ld PI_L = 3.141592653589793238462643383279502884L;
/* The table's wavenumber grid: range KFAC_TABLE/(h + 2a) (the slowest decay,
 * e^{-40} 40^4 ~ 1e-11 of the integrand's scale), panels WFAC_TABLE pi/(8h)
 * wide with NODES_TABLE nodes.  Halving the width, 16 nodes and range 50 move
 * the table by < 1e-13 mu0 (measured at h = 2.1 ... 50): the interpolation,
 * not the quadrature, sets the table's error. */
#ifndef KFAC_TABLE
#define KFAC_TABLE 40.0
#endif
#ifndef WFAC_TABLE
#define WFAC_TABLE 3.0
#endif
#ifndef NODES_TABLE
#define NODES_TABLE 20
#endif

/* Gauss-Legendre nodes x[n] and weights w[n] on [-1, 1] (n <= 32), Newton on
 * the Legendre recurrence in long double. */
static void gauss_legendre(int n, double *x, double *w) {
  for (int i = 0; i < n; i++) {
    ld t = cosl(PI_L * ((ld)i + 0.75L) / ((ld)n + 0.5L)), dp = 1.0L;
    for (int it = 0; it < 100; it++) {
      ld p0 = 1.0L, p1 = t;
      for (int k = 2; k <= n; k++) {
        ld p2 = ((2 * k - 1) * t * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (t * p1 - p0) / (t * t - 1.0L);
      ld dt = p1 / dp;
      t -= dt;
      if (fabsl(dt) < 1e-19L) break;
    }
    x[i] = (double)t;
    w[i] = (double)(2.0L / ((1.0L - t * t) * dp * dp));
  }
}

/* The free Stokeslet with the source's Faxen operator (coefficient fa: a^2/6
 * for a force, a^2/10 for a stresslet) on a wall at offset s = z_wall - z0,
 * eta = 1/pi: w = T, L, Z, X of slit_reference.py's wall_data; deriv = 1: their
 * derivative in the source height z0 (= -d/ds; the force dipole). */
static void wall_data(ld k, ld s, ld fa, int deriv, ld w[4]) {
  const ld eta = 1.0L / PI_L;
  ld d = fabsl(s), E = expl(-k * d), sg = s > 0 ? 1.0L : -1.0L;
  if (!deriv) {
    w[0] = E / (2 * eta * k);
    w[1] = (1 - k * d) * E / (4 * eta * k) + fa * k * E / (2 * eta);
    w[2] = (1 + k * d) * E / (4 * eta * k) - fa * k * E / (2 * eta);
    w[3] = -s * E / (4 * eta) + fa * k * sg * E / (2 * eta);
    return;
  }
  w[0] = sg * E / (2 * eta);
  w[1] = sg * (2 - k * d) * E / (4 * eta) + sg * fa * k * k * E / (2 * eta);
  w[2] = sg * k * d * E / (4 * eta) - sg * fa * k * k * E / (2 * eta);
  w[3] = (1 - k * d) * E / (4 * eta) + fa * k * k * E / (2 * eta);
}

/* The poloidal basis e^{-kz}, kz e^{-kz}, e^{-k(h-z)}, k(h-z) e^{-k(h-z)} and
 * its derivatives d^r/dz^r / k^r, r = 0..3: B[r][basis]. */
static void basis(ld k, ld z, ld h, ld B[4][4]) {
  ld q = k * z, p = k * (h - z), e1 = expl(-q), e3 = expl(-p);
  ld b[4][4] = {{e1, q * e1, e3, p * e3},
                {-e1, (1 - q) * e1, e3, -(1 - p) * e3},
                {e1, (q - 2) * e1, e3, (p - 2) * e3},
                {-e1, (3 - q) * e1, e3, -(3 - p) * e3}};
  memcpy(B, b, sizeof b);
}

/* Coefficients of (slit reflection) - (bottom) - (top) for a source at z0. */
typedef struct src_coef { ld al, be, cz[4], ce[4]; } src_coef;

/* Solve the 4 x 4 system M c = rhs for two right-hand sides (partial pivoting). */
static void solve4(ld M[4][4], ld r[2][4]) {
  for (int c = 0; c < 4; c++) {
    int p = c;
    for (int i = c + 1; i < 4; i++)
      if (fabsl(M[i][c]) > fabsl(M[p][c])) p = i;
    if (p != c) {
      for (int j = 0; j < 4; j++) {
        ld t = M[c][j];
        M[c][j] = M[p][j];
        M[p][j] = t;
      }
      for (int q = 0; q < 2; q++) {
        ld t = r[q][c];
        r[q][c] = r[q][p];
        r[q][p] = t;
      }
    }
    for (int i = c + 1; i < 4; i++) {
      ld f = M[i][c] / M[c][c];
      for (int j = c; j < 4; j++) M[i][j] -= f * M[c][j];
      for (int q = 0; q < 2; q++) r[q][i] -= f * r[q][c];
    }
  }
  for (int q = 0; q < 2; q++)
    for (int i = 3; i >= 0; i--) {
      ld s = r[q][i];
      for (int j = i + 1; j < 4; j++) s -= M[i][j] * r[q][j];
      r[q][i] = s / M[i][i];
    }
}

/* mode: SLIT_CORR = the slit's reflection minus both single-wall ones (the
 * correction), SLIT_BOTTOM = the bottom wall's reflection alone (the oracle
 * against lib/wall_kernels.h's closed forms). */
enum { SLIT_CORR = 0, SLIT_BOTTOM = 1 };

static void source_coef(ld k, ld h, ld z0, ld fa, int deriv, int mode, src_coef *c) {
  ld Wb[4], Wt[4];
  wall_data(k, -z0, fa, deriv, Wb);
  wall_data(k, h - z0, fa, deriv, Wt);
  /* right-hand sides (w, w'/k at z = 0, h) cancelling the free field: z force, e force */
  ld rz[4] = {-Wb[2], -Wb[3], -Wt[2], -Wt[3]};
  ld re[4] = {-Wb[3], Wb[1], -Wt[3], Wt[1]};
  if (mode == SLIT_BOTTOM) {
    /* bottom alone: (A, B) = (w(0), w(0) + w'(0)/k) */
    c->al = -Wb[0];
    c->be = 0.0L;
    c->cz[0] = rz[0];
    c->cz[1] = rz[1] + rz[0];
    c->ce[0] = re[0];
    c->ce[1] = re[1] + re[0];
    c->cz[2] = c->cz[3] = c->ce[2] = c->ce[3] = 0.0L;
    return;
  }
  /* transverse: the slit's [[1, E], [E, 1]] solve minus the one-wall -Tb, -Tt, in
   * the form without cancellation */
  ld E = expl(-k * h), det = -expm1l(-2 * k * h);
  c->al = E * (Wt[0] - E * Wb[0]) / det;
  c->be = E * (Wb[0] - E * Wt[0]) / det;
  ld B0[4][4], BH[4][4], M[4][4], r[2][4];
  basis(k, 0.0L, h, B0);
  basis(k, h, h, BH);
  for (int j = 0; j < 4; j++) {
    M[0][j] = B0[0][j];
    M[1][j] = B0[1][j];
    M[2][j] = BH[0][j];
    M[3][j] = BH[1][j];
    r[0][j] = rz[j];
    r[1][j] = re[j];
  }
  solve4(M, r);
  /* bottom alone: (A, B) = (w(0), w(0) + w'(0)/k); top alone: (C, D) = (w(h), w(h) - w'(h)/k) */
  const ld *rr[2] = {rz, re};
  ld *out[2] = {c->cz, c->ce};
  for (int q = 0; q < 2; q++) {
    out[q][0] = r[q][0] - rr[q][0];
    out[q][1] = r[q][1] - (rr[q][1] + rr[q][0]);
    out[q][2] = r[q][2] - rr[q][2];
    out[q][3] = r[q][3] - (rr[q][2] - rr[q][3]);
  }
}

/* The five Fourier scalars T, L, X, Y, Z of the correction at a target height
 * with basis B (and e^{-kz}, e^{-k(h-z)}), the target's Faxen operator applied. */
static void target_eval(const src_coef *c, ld B[4][4], ld eb, ld et, ld k, ld fa, ld out[5]) {
  ld w[2][4];
  const ld *cc[2] = {c->cz, c->ce};
  for (int q = 0; q < 2; q++)
    for (int rr = 0; rr < 4; rr++)
      w[q][rr] = cc[q][0] * B[rr][0] + cc[q][1] * B[rr][1] + cc[q][2] * B[rr][2] + cc[q][3] * B[rr][3];
  ld k2 = fa * k * k;
  out[0] = c->al * eb + c->be * et;                   /* T (no Faxen: (d_z^2 - k^2) v = 0) */
  out[1] = -(w[1][1] + k2 * (w[1][3] - w[1][1]));     /* L */
  out[2] = w[0][1] + k2 * (w[0][3] - w[0][1]);        /* X */
  out[3] = w[1][0] + k2 * (w[1][2] - w[1][0]);        /* Y */
  out[4] = w[0][0] + k2 * (w[0][2] - w[0][0]);        /* Z */
}

static void fourier(ld k, ld h, ld z, ld z0, ld fa_src, ld fa_tgt, int deriv, int mode, ld out[5]) {
  src_coef c;
  ld B[4][4];
  source_coef(k, h, z0, fa_src, deriv, mode, &c);
  basis(k, z, h, B);
  target_eval(&c, B, expl(-k * z), expl(-k * (h - z)), k, fa_tgt, out);
}

/* The stresslet integrands at one node (before the Bessel factor and k dk/(2 pi)):
 * P (J0), Q (J2), W (J1) of slit.h from the force dipole's (deriv = 1: T1, L1,
 * Y1) and the point force's (X, Z) reflections, both with the source's Faxen
 * a^2/10. */
static void stresslet_integrands(ld k, ld h, ld z, ld z0, ld a, int mode, ld pqw[3]) {
  ld F0[5], F1[5], fs = a * a / 10.0L, ft = a * a / 6.0L;
  fourier(k, h, z, z0, fs, ft, 0, mode, F0);
  fourier(k, h, z, z0, fs, ft, 1, mode, F1);
  pqw[0] = 0.5L * (F1[0] + F1[1]) + 0.5L * k * F0[2];
  pqw[1] = (F1[1] - F1[0]) + k * F0[2];
  pqw[2] = k * F0[4] - F1[3];
}

/* -S_xz / E_xz for eta = 1/pi: S = (20/3) pi eta a^3 E (Batchelor 1970's rigid
 * sphere), u_a = -S_bc d/dz0_c G_ab */
static ld stresslet_scale(ld a) { return -(20.0L / 3.0L) * a * a * a; }

static void bessel012(double x, double *j0, double *j1, double *j2) {
  *j0 = gsl_sf_bessel_J0(x);
  *j1 = gsl_sf_bessel_J1(x);
  /* the recurrence loses digits only where J2 ~ x^2/8 is tiny */
  *j2 = x > 0.1 ? 2.0 * *j1 / x - *j0 : gsl_sf_bessel_Jn(2, x);
}

int fib_slit_direct(double h, double a, double rho, double z, double z0, int nodes, double kfac,
                    double S[5]) {
  if (!(h > 2 * a) || nodes < 2 || nodes > 32 || !(kfac > 0) || rho < 0) return FIB_EINVAL;
  double gx[32], gw[32];
  gauss_legendre(nodes, gx, gw);
  double cr = 2 * h - fabs(z - z0), w = 1.0 / h;
  if (rho > 0 && M_PI / rho < w) w = M_PI / rho;
  int npan = (int)ceil(kfac / cr / w);
  ld acc[5] = {0, 0, 0, 0, 0}, fa = (ld)a * a / 6.0L;
  for (int p = 0; p < npan; p++)
    for (int i = 0; i < nodes; i++) {
      double k = w * (p + 0.5 * (gx[i] + 1.0)), wk = 0.5 * w * gw[i], j0, j1, j2;
      ld F[5];
      fourier(k, h, z, z0, fa, fa, 0, SLIT_CORR, F);
      bessel012(k * rho, &j0, &j1, &j2);
      ld f = (ld)(wk * k) / (2 * PI_L);
      acc[0] += f * 0.5L * (F[0] + F[1]) * j0;
      acc[1] += f * (F[1] - F[0]) * j2;
      acc[2] += f * F[2] * j1;
      acc[3] += f * F[3] * j1;
      acc[4] += f * F[4] * j0;
    }
  /* units of mu0 = 1/(6 pi eta a), eta = 1/pi */
  for (int s = 0; s < 5; s++) S[s] = (double)(acc[s] * 6.0L * a);
  return FIB_SUCCESS;
}

int fib_slit_direct_stresslet(double h, double a, double rho, double z, double z0, int nodes, double kfac,
                              int bottom_only, double PQW[3]) {
  if (!(h > 2 * a) || nodes < 2 || nodes > 32 || !(kfac > 0) || rho < 0) return FIB_EINVAL;
  double gx[32], gw[32];
  gauss_legendre(nodes, gx, gw);
  double cr = bottom_only ? z + z0 : 2 * h - fabs(z - z0), w = bottom_only ? 1.0 / cr : 1.0 / h;
  if (rho > 0 && M_PI / rho < w) w = M_PI / rho;
  int npan = (int)ceil(kfac / cr / w);
  ld acc[3] = {0, 0, 0};
  for (int p = 0; p < npan; p++)
    for (int i = 0; i < nodes; i++) {
      double k = w * (p + 0.5 * (gx[i] + 1.0)), wk = 0.5 * w * gw[i], j0, j1, j2;
      ld F[3];
      stresslet_integrands(k, h, z, z0, a, bottom_only ? SLIT_BOTTOM : SLIT_CORR, F);
      bessel012(k * rho, &j0, &j1, &j2);
      ld f = (ld)(wk * k) / (2 * PI_L);
      acc[0] += f * F[0] * j0;
      acc[1] += f * F[1] * j2;
      acc[2] += f * F[2] * j1;
    }
  for (int s = 0; s < 3; s++) PQW[s] = (double)(acc[s] * stresslet_scale(a));
  return FIB_SUCCESS;
}

/* Chebyshev T_0..T_{n-1} at t. */
static void cheb(double t, int n, double *T) {
  T[0] = 1.0;
  if (n > 1) T[1] = t;
  for (int m = 2; m < n; m++) T[m] = 2.0 * t * T[m - 1] - T[m - 2];
}

/* Values at the n Chebyshev-Lobatto points cos(pi j/(n - 1)) -> coefficients
 * of T_0..T_{n-1} (the discrete cosine transform of type I), in place along one
 * axis of stride st; cs[n * n] = cos(pi j k/(n - 1)), tmp[n] scratch. */
static void dct1(double *v, int n, size_t st, const double *cs, double *tmp) {
  for (int k = 0; k < n; k++) {
    double s = 0.0;
    for (int j = 0; j < n; j++) {
      double f = v[(size_t)j * st] * cs[k * n + j];
      s += (j == 0 || j == n - 1) ? 0.5 * f : f;
    }
    s *= 2.0 / (double)(n - 1);
    tmp[k] = (k == 0 || k == n - 1) ? 0.5 * s : s;
  }
  for (int k = 0; k < n; k++) v[(size_t)k * st] = tmp[k];
}

static void dct1_table(int n, double *cs) {
  for (int k = 0; k < n; k++)
    for (int j = 0; j < n; j++) cs[k * n + j] = cos(M_PI * (double)j * (double)k / (double)(n - 1));
}

/* Per table scalar (slit.h order A, B, X, Z, P, Q, W): the Bessel order of its
 * Hankel transform, its parity under the mirror (1: odd in (t_z, t_z0) jointly)
 * and whether reciprocity makes it symmetric in (z, z0). */
static const int ORDER[FIB_SLIT_NS] = {0, 2, 1, 0, 0, 2, 1};
static const int ODD[FIB_SLIT_NS] = {0, 0, 1, 0, 1, 1, 0};
static const int RECIP[FIB_SLIT_NS] = {1, 1, 0, 1, 0, 0, 0};

int fib_slit_table_build(double h, double a, double *tab) {
  if (!(h > 2 * a) || !tab) return FIB_EINVAL;
  enum { NZ = FIB_SLIT_NZ, NR = FIB_SLIT_NR, NP = FIB_SLIT_PANELS, NN = NODES_TABLE, NS = FIB_SLIT_NS };
  double gx[NN], gw[NN];
  gauss_legendre(NN, gx, gw);
  /* one wavenumber grid for every (z, z0): the slowest decay 2h - |z - z0| >= h + 2a,
   * panels resolving J(k rho) up to the table's end */
  double w = WFAC_TABLE * M_PI / (FIB_SLIT_RHO_MAX * h);
  if (1.0 / h < w) w = 1.0 / h;
  int npan = (int)ceil(KFAC_TABLE / (h + 2 * a) / w);
  size_t nk = (size_t)npan * NN, nzz = (size_t)NZ * NZ;
  double *k = malloc(nk * sizeof *k), *J = malloc(3 * nk * sizeof *J);
  double *F = malloc(NS * nzz * nk * sizeof *F);
  if (!k || !J || !F) {
    free(k);
    free(J);
    free(F);
    return FIB_ENOMEM;
  }
  double zn[NZ];
  for (int m = 0; m < NZ; m++) zn[m] = 0.5 * h + (0.5 * h - a) * cos(M_PI * m / (NZ - 1));
  ld fa = (ld)a * a / 6.0L, fs = (ld)a * a / 10.0L;
  for (int p = 0; p < npan; p++)
    for (int i = 0; i < NN; i++) {
      size_t ik = (size_t)p * NN + (size_t)i;
      ld kk = w * (p + 0.5 * (gx[i] + 1.0)), wq = 0.5 * w * gw[i] * kk / (2 * PI_L);
      ld f = wq * 6.0L * a, fst = wq * stresslet_scale(a);
      k[ik] = (double)kk;
      /* the sources: a point force (Faxen a^2/6), a stresslet's point force and
       * force dipole (Faxen a^2/10) */
      src_coef c[NZ], c0[NZ], c1[NZ];
      for (int n = 0; n < NZ; n++) {
        source_coef(kk, h, zn[n], fa, 0, SLIT_CORR, &c[n]);
        source_coef(kk, h, zn[n], fs, 0, SLIT_CORR, &c0[n]);
        source_coef(kk, h, zn[n], fs, 1, SLIT_CORR, &c1[n]);
      }
      for (int m = 0; m < NZ; m++) {
        ld B[4][4], eb = expl(-kk * zn[m]), et = expl(-kk * (h - zn[m]));
        basis(kk, zn[m], h, B);
        for (int n = 0; n < NZ; n++) {
          if (m + n > NZ - 1) continue; /* the mirror fills it */
          ld o[5], o0[5], o1[5];
          target_eval(&c[n], B, eb, et, kk, fa, o);
          target_eval(&c0[n], B, eb, et, kk, fa, o0);
          target_eval(&c1[n], B, eb, et, kk, fa, o1);
          size_t mn = (size_t)m * NZ + (size_t)n;
          double v[NS] = {(double)(f * 0.5L * (o[0] + o[1])), (double)(f * (o[1] - o[0])), (double)(f * o[2]),
                          (double)(f * o[4]), (double)(fst * (0.5L * (o1[0] + o1[1]) + 0.5L * kk * o0[2])),
                          (double)(fst * ((o1[1] - o1[0]) + kk * o0[2])), (double)(fst * (kk * o0[4] - o1[3]))};
          for (int s = 0; s < NS; s++) F[((size_t)s * nzz + mn) * nk + ik] = v[s];
        }
      }
    }
  tab[0] = h;
  tab[1] = a;
  tab[2] = FIB_SLIT_RHO_MAX * h;
  tab[3] = 0.0;
  double *C = tab + 4;
  const size_t per_q = nzz, per_p = (size_t)NR * nzz, per_s = (size_t)NP * per_p;
  for (int p = 0; p < NP; p++)
    for (int q = 0; q < NR; q++) {
      double rho = h * (p + 0.5 * (1.0 + cos(M_PI * q / (NR - 1))));
      for (size_t ik = 0; ik < nk; ik++) bessel012(k[ik] * rho, &J[ik], &J[nk + ik], &J[2 * nk + ik]);
      for (int m = 0; m < NZ; m++)
        for (int n = 0; n < NZ - m; n++) {
          size_t mn = (size_t)m * NZ + (size_t)n;
          for (int s = 0; s < NS; s++) {
            if (RECIP[s] && m > n) continue; /* reciprocity fills it */
            const double *Fs = F + ((size_t)s * nzz + mn) * nk, *Js = J + (size_t)ORDER[s] * nk;
            double acc[4] = {0, 0, 0, 0};
            size_t ik = 0;
            for (; ik + 4 <= nk; ik += 4)
              for (int u = 0; u < 4; u++) acc[u] += Fs[ik + (size_t)u] * Js[ik + (size_t)u];
            for (; ik < nk; ik++) acc[0] += Fs[ik] * Js[ik];
            C[(size_t)s * per_s + (size_t)p * per_p + (size_t)q * per_q + mn] = (acc[0] + acc[1]) + (acc[2] + acc[3]);
          }
        }
      /* the rest of the (z, z0) grid: reciprocity (A, B, Z symmetric), then the
       * mirror (node m <-> NZ - 1 - m; the odd scalars change sign) */
      for (int s = 0; s < NS; s++) {
        double *v = C + (size_t)s * per_s + (size_t)p * per_p + (size_t)q * per_q;
        if (RECIP[s])
          for (int m = 0; m < NZ; m++)
            for (int n = 0; n < m && m + n <= NZ - 1; n++) v[m * NZ + n] = v[n * NZ + m];
        double sg = ODD[s] ? -1.0 : 1.0;
        for (int m = 0; m < NZ; m++)
          for (int n = NZ - m; n < NZ; n++) v[m * NZ + n] = sg * v[(NZ - 1 - m) * NZ + (NZ - 1 - n)];
      }
    }
  free(k);
  free(J);
  free(F);
  /* values -> coefficients along rho (q), z (m), z0 (n) */
  double tmp[NR > NZ ? NR : NZ], csr[NR * NR], csz[NZ * NZ];
  dct1_table(NR, csr);
  dct1_table(NZ, csz);
  for (int s = 0; s < NS; s++)
    for (int p = 0; p < NP; p++) {
      double *blk = C + (size_t)s * per_s + (size_t)p * per_p;
      for (size_t mn = 0; mn < nzz; mn++) dct1(blk + mn, NR, per_q, csr, tmp);
      for (int q = 0; q < NR; q++) {
        for (int n = 0; n < NZ; n++) dct1(blk + (size_t)q * per_q + (size_t)n, NZ, NZ, csz, tmp);
        for (int m = 0; m < NZ; m++) dct1(blk + (size_t)q * per_q + (size_t)m * NZ, NZ, 1, csz, tmp);
        double *c = blk + (size_t)q * per_q;
        /* the mirror z -> h - z is t -> -t on both heights: T_m T_n picks (-1)^(m+n) */
        for (int m = 0; m < NZ; m++)
          for (int n = 0; n < NZ; n++)
            if (((m + n) & 1) != ODD[s]) c[m * NZ + n] = 0.0;
        if (RECIP[s])
          for (int m = 0; m < NZ; m++)
            for (int n = m + 1; n < NZ; n++) c[m * NZ + n] = c[n * NZ + m] = 0.5 * (c[m * NZ + n] + c[n * NZ + m]);
      }
    }
  return FIB_SUCCESS;
}

void fib_slit_cheb_z(const double *tab, double z, double T[FIB_SLIT_NZ]) {
  double h = tab[0], a = tab[1], t = (2.0 * z - h) / (h - 2.0 * a);
  t = t < -1.0 ? -1.0 : (t > 1.0 ? 1.0 : t);
  cheb(t, FIB_SLIT_NZ, T);
}

/* The plain evaluation of table scalar s at rho for height vectors Ti, Tj;
 * *y (X only, else untouched) gets the swapped contraction -X(rho, zj, zi). */
static double eval_one(const double *tab, int s, double rho, const double *Ti, const double *Tj, double *y) {
  enum { NZ = FIB_SLIT_NZ, NR = FIB_SLIT_NR, NP = FIB_SLIT_PANELS };
  double u = rho / tab[0];
  int p = fib_slit_panel(tab, rho);
  double Tr[NR];
  cheb(2.0 * (u - p) - 1.0, NR, Tr);
  const size_t per_q = (size_t)NZ * NZ, per_p = (size_t)NR * per_q, per_s = (size_t)NP * per_p;
  const double *c = tab + 4 + (size_t)s * per_s + (size_t)p * per_p;
  int odd = ODD[s];
  double D[NZ * NZ];
  /* contract rho first (contiguous), then the two heights over the nonzero parity */
  for (size_t mn = 0; mn < per_q; mn++) D[mn] = 0.0;
  for (int q = 0; q < NR; q++) {
    const double *cq = c + (size_t)q * per_q;
    double t = Tr[q];
    for (size_t mn = 0; mn < per_q; mn++) D[mn] += t * cq[mn];
  }
  double acc = 0.0, accy = 0.0;
  for (int m = 0; m < NZ; m++) {
    double row = 0.0, rowy = 0.0;
    for (int n = (m + odd) & 1; n < NZ; n += 2) {
      row += D[m * NZ + n] * Tj[n];
      rowy += D[m * NZ + n] * Ti[n];
    }
    acc += Ti[m] * row;
    accy += Tj[m] * rowy;
  }
  if (y) *y = -accy;
  return acc;
}

void fib_slit_eval(const double *tab, double rho, const double *Ti, const double *Tj, double S[5]) {
  S[0] = eval_one(tab, FIB_SLIT_A, rho, Ti, Tj, NULL);
  S[1] = eval_one(tab, FIB_SLIT_B, rho, Ti, Tj, NULL);
  S[2] = eval_one(tab, FIB_SLIT_X, rho, Ti, Tj, &S[3]); /* Y(rho, zi, zj) = -X(rho, zj, zi) */
  S[4] = eval_one(tab, FIB_SLIT_Z, rho, Ti, Tj, NULL);
}

void fib_slit_eval_stresslet(const double *tab, double rho, const double *Ti, const double *Tj, double PQW[3]) {
  for (int s = 0; s < 3; s++) PQW[s] = eval_one(tab, FIB_SLIT_P + s, rho, Ti, Tj, NULL);
}

int fib_slit_panel(const double *tab, double rho) {
  int p = (int)(rho / tab[0]);
  return p >= FIB_SLIT_PANELS ? FIB_SLIT_PANELS - 1 : (p < 0 ? 0 : p);
}

int fib_slit_contraction_slot(int s, int over_source) {
  /* A, B, Z are symmetric to the last bit (the build averages c[m][n] and
   * c[n][m]): one slot serves both heights */
  static const int tgt[FIB_SLIT_NS] = {0, 1, 3, 2, 5, 7, 9};
  return tgt[s] + (over_source && !RECIP[s]);
}

void fib_slit_contraction_tables(const double *tab, double *ct) {
  enum { NZ = FIB_SLIT_NZ, NR = FIB_SLIT_NR, NP = FIB_SLIT_PANELS, NW = NZ * NR };
  const size_t per_q = (size_t)NZ * NZ, per_p = (size_t)NR * per_q, per_s = (size_t)NP * per_p;
  for (int s = 0; s < FIB_SLIT_NS; s++)
    for (int os = 0; os <= !RECIP[s]; os++)
      for (int p = 0; p < NP; p++) {
        const double *c = tab + 4 + (size_t)s * per_s + (size_t)p * per_p;
        double *t = ct + ((size_t)fib_slit_contraction_slot(s, os) * NP + (size_t)p) * NZ * NW;
        for (int q = 0; q < NR; q++)
          for (int m = 0; m < NZ; m++)
            for (int n = 0; n < NZ; n++) {
              /* the contracted height outermost: [j][q][k] */
              int jj = os ? n : m, k = os ? m : n;
              t[(size_t)jj * NW + (size_t)q * NZ + (size_t)k] = c[(size_t)q * per_q + (size_t)m * NZ + (size_t)n];
            }
      }
}

const double *fib_slit_contraction(const double *ct, int s, int p, int over_source) {
  enum { NW = FIB_SLIT_NZ * FIB_SLIT_NR };
  return ct + ((size_t)fib_slit_contraction_slot(s, over_source) * FIB_SLIT_PANELS + (size_t)p) * FIB_SLIT_NZ * NW;
}

const fib_slit_kernels *fib_slit_kernels_current(void) {
  const char *isa = fib_pair_kernels_current()->isa;
#if defined(__x86_64__) && defined(__GNUC__)
  if (strcmp(isa, "avx512") == 0) return &fib_slit_kernels_avx512;
  if (strcmp(isa, "avx2") == 0) return &fib_slit_kernels_avx2;
#endif
  return &fib_slit_kernels_scalar;
}

void fib_slit_block(const double S[5], const double e[2], double R[9]) {
  double A = S[0], B = S[1], X = S[2], Y = S[3];
  R[0] = A - B * (e[0] * e[0] - 0.5);
  R[1] = R[3] = -B * e[0] * e[1];
  R[4] = A - B * (e[1] * e[1] - 0.5);
  R[2] = -X * e[0];
  R[5] = -X * e[1];
  R[6] = -Y * e[0];
  R[7] = -Y * e[1];
  R[8] = S[4];
}
