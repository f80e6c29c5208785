/* multipole.c -- the induced-force multipole method: blocks, rotations, two spheres
 * (lib/multipole.h; doc/hydrodynamics.md 7).
 *
 * Why rotations: the pair series is tabulated for the pair axis along z, where it is
 * sparse (1824 entries at L = 5 instead of 15 x 105^2); each pair's block is rotated to the
 * lab frame with the real Wigner matrices D^l_m'm(Q) = int Y_lm'(n) Y_lm(Q^T n) dn, Q e_z =
 * d^, computed by a quadrature exact for degree 2L (the basis kinds t = 0, 1, 2 are built
 * covariantly from Y_lm, so all three rotate with D^l):  B_lab = D B_aligned D^T. */
#include <lapacke.h>
#include <math.h>
#include <string.h>
#include "fib_status.h"
#include "multipole.h"

static int moment_index(int ex, int ey, int ez) {
  for (int q = 0; q < 10; q++)
    if (fib_mp_moment_exp[q][0] == ex && fib_mp_moment_exp[q][1] == ey && fib_mp_moment_exp[q][2] == ez)
      return q;
  return -1;
}

void fib_mp_sh(int L, const double x[3], double *Y) {
  double px[FIB_MP_LMAX + 1], py[FIB_MP_LMAX + 1], pz[FIB_MP_LMAX + 1];
  px[0] = py[0] = pz[0] = 1.0;
  for (int p = 1; p <= L; p++) {
    px[p] = px[p - 1] * x[0];
    py[p] = py[p - 1] * x[1];
    pz[p] = pz[p - 1] * x[2];
  }
  int n = (L + 1) * (L + 1);
  for (int s = 0; s < n; s++) {
    double acc = 0.0;
    for (int t = fib_mp_sh_start[s]; t < fib_mp_sh_start[s + 1]; t++) {
      const fib_mp_mono *q = &fib_mp_sh_terms[t];
      acc += q->c * px[q->e[0]] * py[q->e[1]] * pz[q->e[2]];
    }
    Y[s] = acc;
  }
}

int fib_mp_init(fib_mp *c, int L, double a, double eta) {
  if (!c || L < 1 || L > FIB_MP_LMAX || !(a > 0.0) || !(eta > 0.0)) return FIB_ERANGE;
  memset(c, 0, sizeof *c);
  c->L = L;
  c->nb = FIB_MP_NB(L);
  c->a = a;
  c->c8 = 1.0 / (8.0 * FIB_MP_PI * eta * a);
  /* Gauss-Legendre nodes by Newton on P_(L+1) (L + 1 <= 5 nodes: converges in a few steps) */
  const int ng = L + 1, nphi = 2 * L + 1;
  double z[FIB_MP_LMAX + 1], w[FIB_MP_LMAX + 1];
  for (int i = 0; i < ng; i++) {
    double x = cos(FIB_MP_PI * (i + 0.75) / (ng + 0.5)), dp = 1.0;
    for (int it = 0; it < 100; it++) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= ng; k++) {
        double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = ng * (x * p1 - p0) / (x * x - 1.0);
      double dx = p1 / dp;
      x -= dx;
      if (fabs(dx) < 1e-16) break;
    }
    z[i] = x;
    w[i] = 2.0 / ((1.0 - x * x) * dp * dp);
  }
  c->nq = ng * nphi;
  for (int i = 0, q = 0; i < ng; i++)
    for (int j = 0; j < nphi; j++, q++) {
      double st = sqrt(1.0 - z[i] * z[i]), ph = 2.0 * FIB_MP_PI * j / nphi;
      c->qx[q][0] = st * cos(ph);
      c->qx[q][1] = st * sin(ph);
      c->qx[q][2] = z[i];
      c->qw[q] = w[i] * 2.0 * FIB_MP_PI / nphi;
      fib_mp_sh(L, c->qx[q], c->qY[q]);
    }
  const int nb = c->nb;
  for (int e = 0; e < fib_mp_self_n; e++) {
    const fib_mp_entry *t = &fib_mp_self[e];
    if (t->k < nb && t->j < nb) c->S[t->k * nb + t->j] = c->c8 * t->c;
  }
  const int m0 = moment_index(0, 0, 0), mz2 = moment_index(0, 0, 2);
  const int m1[3] = {moment_index(1, 0, 0), moment_index(0, 1, 0), moment_index(0, 0, 1)};
  for (int k = 0; k < nb; k++)
    for (int b = 0; b < 3; b++) {
      c->K[6 * k + b] = fib_mp_moment[k][b][m0];
      /* (Omega x a n)_b = a eps_bcd Omega_c n_d */
      for (int d = 0; d < 3; d++) {
        int cc = 3 - b - d; /* the third index when b != d */
        if (b == d) continue;
        double eps = ((b + 1) % 3 == cc) ? 1.0 : -1.0; /* eps_b,cc,d */
        c->K[6 * k + 3 + cc] += a * eps * fib_mp_moment[k][b][m1[d]];
        c->E[9 * k + 3 * b + d] = a * fib_mp_moment[k][b][m1[d]];
      }
      c->E[9 * k + 4 * b] = a * fib_mp_moment[k][b][m1[b]];
      c->H[3 * k + b] = 0.5 * a * a * fib_mp_moment[k][b][mz2];
    }
  return FIB_SUCCESS;
}

void fib_mp_pair_aligned(const fib_mp *c, double r, double *Ba) {
  const int nb = c->nb;
  double pw[2 * FIB_MP_LMAX + 6];
  const double x = c->a / r;
  pw[0] = x * c->c8;
  for (int N = 1; N < 2 * FIB_MP_LMAX + 6; N++) pw[N] = pw[N - 1] * x;
  memset(Ba, 0, (size_t)nb * (size_t)nb * sizeof *Ba);
  for (int e = 0; e < fib_mp_pair_n; e++) {
    const fib_mp_entry *t = &fib_mp_pair[e];
    if (t->k < nb && t->j < nb) Ba[t->k * nb + t->j] += t->c * pw[t->N];
  }
}

/* D[FIB_MP_NROT] = the real Wigner matrices D^l (l = 1 .. L, each (2l+1)^2 row-major,
 * D^l[m' + l][m + l]) of the rotation Q with columns (e1, e2, dh), Q e_z = dh. */
static void rotation(const fib_mp *c, const double dh[3], double *D) {
  double e1[3], e2[3];
  /* e1 = the unit vector perpendicular to dh in the plane of dh and the axis least aligned with it */
  int ax = fabs(dh[0]) < fabs(dh[1]) ? (fabs(dh[0]) < fabs(dh[2]) ? 0 : 2) : (fabs(dh[1]) < fabs(dh[2]) ? 1 : 2);
  double u[3] = {0.0, 0.0, 0.0};
  u[ax] = 1.0;
  double ud = u[0] * dh[0] + u[1] * dh[1] + u[2] * dh[2];
  for (int p = 0; p < 3; p++) e1[p] = u[p] - ud * dh[p];
  double nn = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
  for (int p = 0; p < 3; p++) e1[p] /= nn;
  e2[0] = dh[1] * e1[2] - dh[2] * e1[1];
  e2[1] = dh[2] * e1[0] - dh[0] * e1[2];
  e2[2] = dh[0] * e1[1] - dh[1] * e1[0];
  const int L = c->L;
  memset(D, 0, FIB_MP_NROT * sizeof *D);
  for (int q = 0; q < c->nq; q++) {
    const double *n = c->qx[q];
    double y[3] = {e1[0] * n[0] + e1[1] * n[1] + e1[2] * n[2], e2[0] * n[0] + e2[1] * n[1] + e2[2] * n[2],
                   dh[0] * n[0] + dh[1] * n[1] + dh[2] * n[2]}; /* Q^T n */
    double Yr[FIB_MP_NSH];
    fib_mp_sh(L, y, Yr);
    for (int l = 1, off = 0; l <= L; off += (2 * l + 1) * (2 * l + 1), l++) {
      const int w = 2 * l + 1, s0 = l * l;
      for (int mp = 0; mp < w; mp++) {
        double a = c->qw[q] * c->qY[q][s0 + mp];
        for (int m = 0; m < w; m++) D[off + w * mp + m] += a * Yr[s0 + m];
      }
    }
  }
}

/* Offsets of the (l, t) blocks in the basis and of D^l in the rotation array. */
static int block_of(int l, int t) { return 3 * (l * l - 1) + t * (2 * l + 1); }
static int rot_of(int l) {
  int off = 0;
  for (int q = 1; q < l; q++) off += (2 * q + 1) * (2 * q + 1);
  return off;
}

void fib_mp_pair_block(const fib_mp *c, const double d[3], double *B, double *work) {
  const int nb = c->nb, L = c->L;
  double *Ba = work, *T = work + nb * nb, *D = work + 2 * nb * nb;
  const double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const double dh[3] = {d[0] / r, d[1] / r, d[2] / r};
  fib_mp_pair_aligned(c, r, Ba);
  rotation(c, dh, D);
  /* T = Ba D^T (column blocks), B = D T (row blocks) */
  for (int l2 = 1; l2 <= L; l2++) {
    const int w2 = 2 * l2 + 1;
    const double *D2 = D + rot_of(l2);
    for (int t2 = 0; t2 < 3; t2++) {
      const int c0 = block_of(l2, t2);
      for (int k = 0; k < nb; k++) {
        const double *row = Ba + k * nb + c0;
        double *out = T + k * nb + c0;
        for (int mp = 0; mp < w2; mp++) {
          double acc = 0.0;
          for (int m = 0; m < w2; m++) acc += row[m] * D2[w2 * mp + m];
          out[mp] = acc;
        }
      }
    }
  }
  for (int l1 = 1; l1 <= L; l1++) {
    const int w1 = 2 * l1 + 1;
    const double *D1 = D + rot_of(l1);
    for (int t1 = 0; t1 < 3; t1++) {
      const int r0 = block_of(l1, t1);
      for (int mp = 0; mp < w1; mp++) {
        double *out = B + (r0 + mp) * nb;
        for (int j = 0; j < nb; j++) out[j] = 0.0;
        for (int m = 0; m < w1; m++) {
          const double f = D1[w1 * mp + m];
          if (f == 0.0) continue;
          const double *in = T + (r0 + m) * nb;
          for (int j = 0; j < nb; j++) out[j] += f * in[j];
        }
      }
    }
  }
}

size_t fib_mp_two_work(int nb) { return (size_t)(4 * nb * nb + 2 * nb * 14 + nb * nb); }

int fib_mp_two_sphere(const fib_mp *c, double r, double X[10], double g[3], double *work) {
  const int nb = c->nb, n2 = 2 * nb;
  double *B2 = work, *Z = work + 4 * nb * nb, *Ba = Z + n2 * 14;
  /* sphere 1 at 0, sphere 2 at r z^: B_21 has R_2 - R_1 = r z^ (the aligned block), B_12 = B_21^T;
   * column-major 2nb x 2nb, both triangles */
  fib_mp_pair_aligned(c, r, Ba);
  for (int p = 0; p < nb; p++)
    for (int q = 0; q < nb; q++) {
      B2[p + q * n2] = B2[(nb + p) + (nb + q) * n2] = c->S[p * nb + q];
      B2[(nb + p) + q * n2] = Ba[p * nb + q];
      B2[q + (nb + p) * n2] = Ba[p * nb + q];
    }
  /* right-hand sides: the 12 rigid motions (U1, Omega1, U2, Omega2), then the projections of
   * the strains E1 = diag(-1/2, -1/2, 1) and E2 = x^z^ + z^x^ about each centre */
  memset(Z, 0, (size_t)n2 * 14 * sizeof *Z);
  for (int s = 0; s < 2; s++)
    for (int k = 0; k < nb; k++) {
      for (int v = 0; v < 6; v++) Z[s * nb + k + (6 * s + v) * n2] = c->K[6 * k + v];
      const double *E = c->E + 9 * k;
      Z[s * nb + k + 12 * n2] = -0.5 * E[0] - 0.5 * E[4] + E[8];
      Z[s * nb + k + 13 * n2] = E[2] + E[6];
    }
  double Kz[2 * FIB_MP_NBMAX * 12];
  memcpy(Kz, Z, (size_t)n2 * 12 * sizeof *Z);
  if (LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', n2, B2, n2) != 0) return FIB_ESOLVER;
  if (LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'L', n2, 14, B2, n2, Z, n2) != 0) return FIB_ESOLVER;
  /* R2 = K^T B^-1 K (force and torque on the fluid from the motion: the resistance of
   * lub_functions.h), Phi = K^T B^-1 c_E (hydrodynamic force and torque in the strain) */
  double R2[12][14];
  for (int P = 0; P < 12; P++)
    for (int Q = 0; Q < 14; Q++) {
      double acc = 0.0;
      for (int p = 0; p < n2; p++) acc += Kz[p + P * n2] * Z[p + Q * n2];
      R2[P][Q] = acc;
    }
  const double a = c->a, eta = 1.0 / (8.0 * FIB_MP_PI * a * c->c8);
  const double cA = 6.0 * FIB_MP_PI * eta * a, cB = 4.0 * FIB_MP_PI * eta * a * a, cC = 8.0 * FIB_MP_PI * eta * a * a * a;
  X[0] = R2[2][2] / cA;  /* X^A_11 */
  X[1] = R2[2][8] / cA;  /* X^A_12 */
  X[2] = R2[0][0] / cA;  /* Y^A_11 */
  X[3] = R2[0][6] / cA;  /* Y^A_12 */
  X[4] = R2[3][1] / cB;  /* Y^B_11: T_1x = 4 pi eta a^2 Y^B_11 (eps.d)_xy U_1y, d = z^ */
  X[5] = R2[3][7] / cB;  /* Y^B_12 */
  X[6] = R2[5][5] / cC;  /* X^C_11 */
  X[7] = R2[5][11] / cC; /* X^C_12 */
  X[8] = R2[3][3] / cC;  /* Y^C_11 */
  X[9] = R2[3][9] / cC;  /* Y^C_12 */
  g[0] = R2[2][12] / cB;                /* F_1z = 4 pi eta a^2 gx in E1 */
  g[1] = R2[0][13] / (2.0 * cB);        /* F_1x = 4 pi eta a^2 2 gy in E2 */
  g[2] = R2[4][13] / (2.0 * cC);        /* T_1y = 8 pi eta a^3 2 hy in E2 */
  return FIB_SUCCESS;
}
