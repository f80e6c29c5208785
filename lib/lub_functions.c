/* lub_functions.c -- evaluation of the tabulated near-field resistance functions
 * (lub_functions.h; data in lub_tables.c).  The arithmetic mirrors pair_eval and
 * wall_eval of scripts/derive/lub_tables.py, which checked it against the reference
 * tables before writing the data. */
#include <math.h>
#include "fib_status.h"
#include "lub_functions.h"

/* The t-geometry of gap xi shared by the ten series (ref 5.2). */
typedef struct series_geom { double t, t2, w, lw, L, wt; int nt; } series_geom;

static series_geom geometry(double xi) {
  series_geom g;
  if (!(xi >= FIB_LUB_GAP_MIN)) xi = FIB_LUB_GAP_MIN;
  const double s = xi + 2.0;
  g.t = 2.0 / s;
  g.t2 = g.t * g.t;
  /* w = 1 - t^2 and the logarithms without cancellation near contact. */
  g.w = xi * (xi + 4.0) / (s * s);
  g.lw = log(g.w);
  g.L = log((xi + 4.0) / xi);
  g.wt = g.w / g.t2;
  /* Powers t^(2j) below 1e-17 of the leading coefficient change nothing. */
  g.nt = FIB_LUB_PAIR_TERMS;
  if (g.t2 < 0.99) {
    double need = ceil(-39.2 / log(g.t2)) + 1.0; /* ln(1e-17) = -39.1 */
    if (need < g.nt) g.nt = (int)need;
  }
  return g;
}

static double series_of(const fib_lub_series *S, const series_geom *g) {
  double acc = 0.0, sing;
  for (int j = g->nt - 1; j >= 0; j--) acc = acc * g->t2 + S->d[j];
  if (S->parity == 0) {
    sing = S->g1 * g->t2 / g->w - S->g2 * g->lw - S->g3 * g->wt * g->lw;
  } else {
    acc *= g->t;
    sing = S->g1 * g->t / g->w + S->g2 * g->L + S->g3 * (g->wt * g->L - 2.0 / g->t);
  }
  return S->sign * (sing + acc);
}

static double series(int k, const series_geom *g) { return series_of(&fib_lub_pair_series[k], g); }

void fib_lub_strain_exact(double xi, double G[FIB_LUB_STRAIN_N]) {
  series_geom g = geometry(xi);
  for (int k = 0; k < FIB_LUB_STRAIN_N; k++) G[k] = series_of(&fib_lub_strain_series[k], &g);
}

void fib_lub_pair_exact(double xi, double X[FIB_LUB_PAIR_N]) {
  series_geom g = geometry(xi);
  for (int k = 0; k < FIB_LUB_PAIR_N; k++) X[k] = series(k, &g);
}

void fib_lub_pair_rpy(double s, double x[FIB_LUB_PAIR_N]) {
  double f, g, mtr, cI, cR;
  if (s >= 2.0) {
    const double q = 1.0 / (s * s), s3 = q / s;
    f = 0.75 / s * (1.0 + 2.0 * q / 3.0); /* translation: mu0 (f I + g dd) */
    g = 0.75 / s * (1.0 - 2.0 * q);
    mtr = -0.5 * q;                        /* y12b = -4 pi eta a^2 mu_tr */
    cI = -0.5 * s3;                        /* rotation: (cI I + cR dd)/(8 pi eta a^3) */
    cR = 1.5 * s3;
  } else {
    f = 1.0 - 9.0 * s / 32.0;
    g = 3.0 * s / 32.0;
    mtr = -0.25 * s * (1.0 - 3.0 * s / 8.0);
    cI = 1.0 - 27.0 * s / 32.0 + 5.0 * s * s * s / 64.0;
    cR = 9.0 * s / 32.0 - 3.0 * s * s * s / 64.0;
  }
  x[FIB_LUB_XA11] = x[FIB_LUB_YA11] = x[FIB_LUB_XC11] = x[FIB_LUB_YC11] = 1.0;
  x[FIB_LUB_YB11] = 0.0;
  x[FIB_LUB_XA12] = f + g;
  x[FIB_LUB_YA12] = f;
  x[FIB_LUB_YB12] = mtr;
  x[FIB_LUB_XC12] = cI + cR;
  x[FIB_LUB_YC12] = cI;
}

/* Inverse of the symmetric 2x2 [[p, r], [r, q]] into (P, R, Q); 0 if singular. */
static int inv2(double p, double r, double q, double *P, double *R, double *Q) {
  double det = p * q - r * r;
  if (!(fabs(det) > 0.0) || !isfinite(det)) return 0;
  *P = q / det;
  *R = -r / det;
  *Q = p / det;
  return 1;
}

int fib_lub_pair_invert(const double in[FIB_LUB_PAIR_N], double out[FIB_LUB_PAIR_N],
                        int to_resistance) {
  /* Normalisations with pi eta = a = 1 (only the ratio cA cC / cB^2 = 3 matters). */
  const double cA = to_resistance ? 6.0 : 1.0 / 6.0, cB = to_resistance ? 4.0 : 0.25,
               cC = to_resistance ? 8.0 : 0.125;
  /* Axial modes: x11 +- x12 = 1/(X11 +- X12) for both A and C. */
  for (int k = 0; k < 2; k++) {
    int i11 = k ? FIB_LUB_XC11 : FIB_LUB_XA11, i12 = i11 + 1;
    double sp = in[i11] + in[i12], sm = in[i11] - in[i12];
    if (!(fabs(sp) > 0.0) || !(fabs(sm) > 0.0)) return FIB_ESOLVER;
    out[i11] = 0.5 * (1.0 / sp + 1.0 / sm);
    out[i12] = 0.5 * (1.0 / sp - 1.0 / sm);
  }
  /* Transverse modes (ref 5.1): (u+, w-) couples Y11A + Y12A, Y11B + Y12B,
   * Y11C - Y12C; (u-, w+) the other signs.  The block [[A/cA, -B/cB], [-B/cB, C/cC]]
   * of one kind inverts to [[cA A', -cB B'], [-cB B', cC C']] of the other. */
  double A[2], B[2], C[2];
  for (int k = 0; k < 2; k++) {
    double sg = k ? -1.0 : 1.0;
    double a = in[FIB_LUB_YA11] + sg * in[FIB_LUB_YA12], b = in[FIB_LUB_YB11] + sg * in[FIB_LUB_YB12],
           c = in[FIB_LUB_YC11] - sg * in[FIB_LUB_YC12];
    double P, R, Q;
    if (!inv2(a / cA, -b / cB, c / cC, &P, &R, &Q)) return FIB_ESOLVER;
    A[k] = P / cA;
    B[k] = -R / cB;
    C[k] = Q / cC; /* Y11C -+ Y12C of the output */
  }
  out[FIB_LUB_YA11] = 0.5 * (A[0] + A[1]);
  out[FIB_LUB_YA12] = 0.5 * (A[0] - A[1]);
  out[FIB_LUB_YB11] = 0.5 * (B[0] + B[1]);
  out[FIB_LUB_YB12] = 0.5 * (B[0] - B[1]);
  out[FIB_LUB_YC11] = 0.5 * (C[0] + C[1]);
  out[FIB_LUB_YC12] = 0.5 * (C[1] - C[0]);
  return FIB_SUCCESS;
}

/* Natural cubic spline through the nodes of column k of the wall table at u. */
static double wall_spline(int k, double u) {
  const fib_lub_wall_table *T = &fib_lub_wall_tab;
  double x = (u - T->u0) / T->du;
  int i = (int)floor(x);
  if (i < 0) i = 0;
  if (i > FIB_LUB_WALL_NODES - 2) i = FIB_LUB_WALL_NODES - 2;
  double B = x - i, A = 1.0 - B;
  const double *y0 = T->node[k][i], *y1 = T->node[k][i + 1];
  return A * y0[0] + B * y1[0] + ((A * A * A - A) * y0[1] + (B * B * B - B) * y1[1]) * T->du * T->du / 6.0;
}

void fib_lub_wall_exact(double eps, double W[FIB_LUB_WALL_N]) {
  if (!(eps >= FIB_LUB_GAP_MIN)) eps = FIB_LUB_GAP_MIN;
  if (eps > FIB_LUB_WALL_EPS_MAX) eps = FIB_LUB_WALL_EPS_MAX;
  const double u = log(eps), L = -u;
  /* Regular parts plus the singular terms of doc/hydrodynamics.md 4.4. */
  W[FIB_LUB_W_PERP] = wall_spline(0, u) + 1.0 / eps + 0.2 * L;
  W[FIB_LUB_W_FSTAR] = wall_spline(1, u) + (8.0 / 15.0) * L;
  W[FIB_LUB_W_GSTAR] = wall_spline(2, u) + 0.1 * L;
  W[FIB_LUB_W_GROT] = wall_spline(3, u) + 0.4 * L;
  /* Normal-axis rotation = counter-rotating spheres at s = 2h/a, xi = 2 eps. */
  series_geom g = geometry(2.0 * eps);
  W[FIB_LUB_W_ZROT] = series(FIB_LUB_XC11, &g) - series(FIB_LUB_XC12, &g);
}

/* D[144] = the 12 x 12 FT two-sphere resistance (or mobility-inverse) block with the
 * ten scalar coefficients X[10] (Jeffrey & Onishi 1984 normalisation: A-type by
 * 6 pi eta a, B-type by 4 pi eta a^2, C-type by 8 pi eta a^3; eta = 1/pi), local
 * order (Omega_i, Omega_j, U_i, U_j), d the unit vector from bead i (1) to j (2). */
void fib_lub_pair_matrix(double a, const double X[FIB_LUB_PAIR_N], const double d[3], double D[144]) {
  const double cA = 6.0 * a, cB = 4.0 * a * a, cC = 8.0 * a * a * a;
  const double E[9] = {0.0, d[2], -d[1], -d[2], 0.0, d[0], d[1], -d[0], 0.0}; /* eps.d */
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) {
      double dd = d[p] * d[q], tr = (p == q ? 1.0 : 0.0) - dd;
      double A11 = cA * (X[FIB_LUB_XA11] * dd + X[FIB_LUB_YA11] * tr);
      double A12 = cA * (X[FIB_LUB_XA12] * dd + X[FIB_LUB_YA12] * tr);
      double C11 = cC * (X[FIB_LUB_XC11] * dd + X[FIB_LUB_YC11] * tr);
      double C12 = cC * (X[FIB_LUB_XC12] * dd + X[FIB_LUB_YC12] * tr);
      double B11 = cB * X[FIB_LUB_YB11] * E[3 * p + q], B12 = cB * X[FIB_LUB_YB12] * E[3 * p + q];
      /* T_alpha = B_ab U_b with B22 = -B11, B21 = -B12 (equal spheres, ref 5.1) */
      const double Bab[2][2] = {{B11, B12}, {-B12, -B11}};
      const double Cab[2][2] = {{C11, C12}, {C12, C11}}, Aab[2][2] = {{A11, A12}, {A12, A11}};
      for (int al = 0; al < 2; al++)
        for (int be = 0; be < 2; be++) {
          int Po = 3 * al + p, Qo = 3 * be + q, Pu = 6 + 3 * al + p, Qu = 6 + 3 * be + q;
          D[12 * Po + Qo] = Cab[al][be];
          D[12 * Pu + Qu] = Aab[al][be];
          D[12 * Po + Qu] = Bab[al][be];                       /* torque on al from U of be */
          D[12 * (6 + 3 * be + q) + 3 * al + p] = Bab[al][be]; /* force on be from Omega of al */
        }
    }
}


void fib_lub_strain_drive(double a, double gx, double gy, double hy, const double d[3],
                          const double E[9], double G[12]) {
  double Ed[3], dEd = 0.0;
  for (int p = 0; p < 3; p++) {
    Ed[p] = E[3 * p] * d[0] + E[3 * p + 1] * d[1] + E[3 * p + 2] * d[2];
    dEd += d[p] * Ed[p];
  }
  const double cG = 4.0 * a * a, cH = 8.0 * a * a * a;
  const double dxE[3] = {d[1] * Ed[2] - d[2] * Ed[1], d[2] * Ed[0] - d[0] * Ed[2], d[0] * Ed[1] - d[1] * Ed[0]};
  for (int p = 0; p < 3; p++) {
    double F = cG * (gx * dEd * d[p] + 2.0 * gy * (Ed[p] - dEd * d[p]));
    G[p] = G[3 + p] = 2.0 * cH * hy * dxE[p];
    G[6 + p] = F;
    G[9 + p] = -F;
  }
}
