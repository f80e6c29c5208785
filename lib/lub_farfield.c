/* lub_farfield.c -- the far-field FT grand mobility of the lub rung (lub_farfield.h). */
#include <math.h>
#include "lub_farfield.h"
#include "lub_functions.h"
#include "wall_kernels.h"

/* R = (xi - xj, yi - yj, zi + zj)/a: unit vector e, |R|, h^ = zj/(zi + zj). */
static double image_geometry(const double xi[3], const double xj[3], double a, double e[3],
                             double *hh) {
  double R[3] = {(xi[0] - xj[0]) / a, (xi[1] - xj[1]) / a, (xi[2] + xj[2]) / a};
  double Rn = sqrt(R[0] * R[0] + R[1] * R[1] + R[2] * R[2]);
  for (int p = 0; p < 3; p++) e[p] = R[p] / Rn;
  *hh = xj[2] / (xi[2] + xj[2]);
  return Rn;
}

void fib_lub_wall_of(const double xi[3], const double xj[3], double a, double W[9]) {
  double e[3], hh, Rn = image_geometry(xi, xj, a, e, &hh);
  const double ex = e[0], ey = e[1], ez = e[2], R2 = 1.0 / (Rn * Rn), R4 = R2 * R2;
  /* doc/hydrodynamics.md 2.4, Delta M^OmegaF, units 1/(8 pi eta a^2) */
  const double g1 = R2, g2 = 2.0 * (6.0 * hh * ez * ez * R2 + (1.0 - 10.0 * ez * ez) * R4),
               g3 = -2.0 * ez * (3.0 * hh * R2 - 5.0 * R4), g4 = -2.0 * ez * (hh * R2 - R4);
  W[0] = g3 * ex * ey;
  W[1] = -g1 * ez + g3 * ey * ey - g4;
  W[2] = (g1 + g2) * ey + g3 * ey * ez;
  W[3] = g1 * ez - g3 * ex * ex + g4;
  W[4] = -g3 * ex * ey;
  W[5] = -(g1 + g2) * ex - g3 * ex * ez;
  W[6] = -g1 * ey;
  W[7] = g1 * ex;
  W[8] = 0.0;
}

void fib_lub_wall_ot(const double xi[3], const double xj[3], double a, double W[9]) {
  double e[3], hh, Rn = image_geometry(xi, xj, a, e, &hh);
  const double ex = e[0], ey = e[1], ez = e[2], R3 = 1.0 / (Rn * Rn * Rn);
  /* doc/hydrodynamics.md 2.4, Delta M^OmegaT, units 1/(8 pi eta a^3) */
  const double q1 = 0.5 * (1.0 - 6.0 * ez * ez) * R3, q2 = -1.5 * R3, q3 = 3.0 * ez * R3, q4 = 3.0 * R3;
  W[0] = q1 + q2 * ex * ex + q4 * ey * ey;
  W[1] = W[3] = (q2 - q4) * ex * ey;
  W[2] = q2 * ex * ez;
  W[4] = q1 + q2 * ey * ey + q4 * ex * ex;
  W[5] = q2 * ey * ez;
  W[6] = q2 * ex * ez + q3 * ex;
  W[7] = q2 * ey * ez + q3 * ey;
  W[8] = q1 + q2 * ez * ez + q3 * ez;
}

void fib_lub_far_geometry(size_t n, double a, long walls, double h, const double *r,
                          double *xt, double *xm, double *b) {
  /* The clamp and damping of lib/mobility_wall.c (prepare), with the mirror image. */
  for (size_t i = 0; i < n; i++) {
    double z = r[3 * i + 2], zt = z, d = z;
    if (walls >= 1 && zt < a) zt = a;
    if (walls == 2) {
      if (zt > h - a) zt = h - a;
      if (h - z < d) d = h - z;
    }
    double bi = 1.0;
    if (walls >= 1) {
      bi = d / a;
      bi = bi < 0.0 ? 0.0 : (bi > 1.0 ? 1.0 : bi);
    }
    b[i] = bi;
    xt[3 * i] = xm[3 * i] = r[3 * i];
    xt[3 * i + 1] = xm[3 * i + 1] = r[3 * i + 1];
    xt[3 * i + 2] = zt;
    xm[3 * i + 2] = h - zt;
  }
}

/* Entries of a 3x3 block with exactly one z index: flipped by P . P. */
static int one_z(int k) { return (k / 3 == 2) != (k % 3 == 2); }

/* Rotation blocks for target i, source j (i == j: self), undamped, physical units:
 * OO[9] (Omega_i from T_j), OU[9] (Omega_i from F_j). */
static void rotation_blocks(double a, long walls, const double *xi, const double *xj,
                            const double *mi, const double *mj, int self, double OO[9],
                            double OU[9]) {
  const double mur = 1.0 / (8.0 * a * a * a), mtr = mur * a; /* 1/(8 pi eta a^3), 1/(8 pi eta a^2) */
  if (self) {
    for (int k = 0; k < 9; k++) {
      OO[k] = (k % 4 == 0) ? mur : 0.0;
      OU[k] = 0.0;
    }
  } else {
    double d[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
    double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), inv = r > 0.0 ? 1.0 / r : 0.0;
    for (int p = 0; p < 3; p++) d[p] *= inv;
    double x[FIB_LUB_PAIR_N];
    fib_lub_pair_rpy(r / a, x);
    const double cI = x[FIB_LUB_YC12], cR = x[FIB_LUB_XC12] - x[FIB_LUB_YC12];
    const double mu_tr = -x[FIB_LUB_YB12] / (4.0 * a * a); /* Omega_i = mu_tr F_j x r^ */
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) OO[3 * p + q] = mur * ((p == q ? cI : 0.0) + cR * d[p] * d[q]);
    /* (eps.r^)_pq = eps_pqk r^_k */
    OU[0] = OU[4] = OU[8] = 0.0;
    OU[1] = mu_tr * d[2];
    OU[2] = -mu_tr * d[1];
    OU[3] = -mu_tr * d[2];
    OU[5] = mu_tr * d[0];
    OU[6] = mu_tr * d[1];
    OU[7] = -mu_tr * d[0];
  }
  if (walls >= 1) {
    double W[9];
    fib_lub_wall_ot(xi, xj, a, W);
    for (int k = 0; k < 9; k++) OO[k] += mur * W[k];
    fib_lub_wall_of(xi, xj, a, W);
    for (int k = 0; k < 9; k++) OU[k] += mtr * W[k];
  }
  if (walls == 2) {
    double W[9];
    fib_lub_wall_ot(mi, mj, a, W);
    for (int k = 0; k < 9; k++) OO[k] += mur * (one_z(k) ? -W[k] : W[k]);
    fib_lub_wall_of(mi, mj, a, W);
    for (int k = 0; k < 9; k++) OU[k] += mtr * (one_z(k) ? W[k] : -W[k]);
  }
}

void fib_lub_far_grand(size_t n, double a, long walls, const double *xt, const double *xm,
                       const double *b, const double *Muu, double *G) {
  const size_t d = 3 * n, ld = 6 * n;
  for (size_t i = 0; i < n; i++)
    for (size_t j = 0; j < n; j++) {
      double OO[9], OU[9], bb = b[i] * b[j];
      rotation_blocks(a, walls, xt + 3 * i, xt + 3 * j, xm + 3 * i, xm + 3 * j, i == j, OO, OU);
      for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++) {
          size_t oi = 3 * i + (size_t)p, oj = 3 * j + (size_t)q; /* Omega rows/cols */
          size_t ui = d + oi, uj = d + oj;                       /* U rows/cols */
          /* column-major: G[row + col * ld] */
          G[oi + oj * ld] = bb * OO[3 * p + q];
          G[oi + uj * ld] = bb * OU[3 * p + q]; /* Omega_i from F_j */
          G[uj + oi * ld] = bb * OU[3 * p + q]; /* U_j from T_i: (M^OF_ij)^T */
          G[ui + uj * ld] = Muu[oi * d + oj];
        }
    }
}

void fib_lub_far_wall_self(double a, const double x[3], double b, int top, double M6[36]) {
  const double mu0 = 1.0 / (6.0 * a), mur = 1.0 / (8.0 * a * a * a), mtr = mur * a, bb = b * b;
  double UF[9], OF[9], OT[9];
  fib_wall_uf(x, x, a, UF);
  fib_lub_wall_of(x, x, a, OF);
  fib_lub_wall_ot(x, x, a, OT);
  for (int k = 0; k < 9; k++) {
    int z1 = one_z(k);
    double uf = top && z1 ? -UF[k] : UF[k];  /* P M P */
    double ot = top && z1 ? -OT[k] : OT[k];  /* P M P */
    double of = top ? (z1 ? OF[k] : -OF[k]) : OF[k]; /* -P M P */
    int p = k / 3, q = k % 3;
    double id = p == q ? 1.0 : 0.0;
    M6[6 * p + q] = bb * mur * (id + ot);
    M6[6 * p + 3 + q] = bb * mtr * of;       /* Omega from F */
    M6[6 * (3 + q) + p] = bb * mtr * of;     /* U from T: transpose */
    M6[6 * (3 + p) + 3 + q] = bb * mu0 * (id + uf);
  }
}
