/* multipole.h -- internal: the induced-force multipole method of the `multipole` rung
 * (lib/mobility_multipole.c).  Not installed, not API.
 *
 * Method (Cichocki, Felderhof, Hinsen, Wajnryb & Blawzdziewicz, J. Chem. Phys. 100, 3780
 * (1994); doc/hydrodynamics.md 7), written as a Galerkin method: each sphere i (radius a)
 * exerts on the fluid the force density sum_k c_ik phi_k(n) per unit solid angle, phi_k the
 * orthonormal real vector spherical harmonics of total angular momentum 1 <= l <= L, three
 * kinds t per (l, m), index k = 3 (l^2 - 1) + t (2l + 1) + (m + l):
 *     t = 0: n Y_lm,   t = 1: (grad Y_lm - l n Y_lm) / sqrt(l(l+1)),
 *     t = 2: n x grad Y_lm / sqrt(l(l+1)),
 * FIB_MP_NB(L) = 3 L (L + 2) unknowns per sphere (9/24/45/72/105; HYDROLIB's 9/24/45/72 for its
 * l_max = L - 1 = 0..3).  The no-slip condition u = U_i + Omega_i x a n is projected on the
 * same phi_k, so the system B c = K V - c_amb is symmetric positive definite:
 *   B_(ik),(jk') = int int phi_k(n) . G(R_i - R_j + a (n - n')) . phi_k'(n') dn dn',
 *   G the Oseen tensor 1/(8 pi eta) (I/r + r r/r^3);
 *   K_(ik),V = the projections of the rigid motions (U, Omega) of sphere i;
 *   c_amb = the projection of the ambient flow v0(R_i + a n).
 * Then the forces and torques the spheres exert on the fluid are K^T c, and the FT grand
 * resistance of the truncated problem is R = K^T B^-1 K.
 *
 * Tables (lib/multipole_tables.c, generated and checked by scripts/derive/multipole.py):
 *   the real spherical harmonics Y_lm, l <= FIB_MP_LMAX, as harmonic polynomials in the
 *     unit vector (terms fib_mp_sh_terms[fib_mp_sh_start[l^2 + l + m] ..]);
 *   the pair series: for R_i - R_j = r z^ (the pair axis along z),
 *     B_ij(r) = 1/(8 pi eta a) sum_N (a/r)^(N+1) C^(N),  N = 0 .. 2 L + 4 (exact: G is
 *     biharmonic, so the double Taylor series stops there), nonzero entries
 *     fib_mp_pair[] = {k, k', N, C^(N)_kk'} sorted by k, then k';
 *   the self block (single-layer operator of one sphere) 1/(8 pi eta a) S, fib_mp_self[];
 *   the moments int phi_k,b n^e dn for |e| <= 2 (rigid motions and ambient projections).
 * The tables of order FIB_MP_LMAX serve every L <= FIB_MP_LMAX (the basis is nested:
 * restrict to k, k' < FIB_MP_NB(L)). */
#ifndef FIB_MULTIPOLE_H
#define FIB_MULTIPOLE_H

#include <stddef.h>

#define FIB_MP_LMAX 5
#define FIB_MP_NB(L) (3 * (L) * ((L) + 2))
#define FIB_MP_NBMAX FIB_MP_NB(FIB_MP_LMAX)
#define FIB_MP_NSH ((FIB_MP_LMAX + 1) * (FIB_MP_LMAX + 1))
/* Quadrature nodes of the rotation matrices: Gauss-Legendre (L + 1) x uniform (2L + 1). */
#define FIB_MP_NQ ((FIB_MP_LMAX + 1) * (2 * FIB_MP_LMAX + 1))
/* Entries of the block-diagonal rotation, sum over l = 1 .. FIB_MP_LMAX of (2l + 1)^2. */
#define FIB_MP_NROT 285
/* pi (C99 has no M_PI). */
#define FIB_MP_PI 3.14159265358979323846

typedef struct fib_mp_mono {
  unsigned char e[3]; /* exponents of n_x, n_y, n_z */
  double c;
} fib_mp_mono;

typedef struct fib_mp_entry {
  unsigned short k, j; /* row (test function), column (density) */
  unsigned char N;     /* power: (a/r)^(N+1) */
  double c;
} fib_mp_entry;

extern const int fib_mp_sh_start[FIB_MP_NSH + 1];
extern const fib_mp_mono fib_mp_sh_terms[];
extern const fib_mp_entry fib_mp_pair[];
extern const int fib_mp_pair_n;
extern const fib_mp_entry fib_mp_self[];
extern const int fib_mp_self_n;
extern const unsigned char fib_mp_moment_exp[10][3];
extern const double fib_mp_moment[FIB_MP_NBMAX][3][10];

/* What an order-L instance keeps between evaluations (plain data, filled once by
 * fib_mp_init). */
typedef struct fib_mp {
  int L, nb;          /* order, unknowns per sphere */
  double a, c8;       /* sphere radius; 1/(8 pi eta a) */
  int nq;             /* rotation quadrature nodes */
  double qx[FIB_MP_NQ][3], qw[FIB_MP_NQ], qY[FIB_MP_NQ][FIB_MP_NSH];
  double S[FIB_MP_NBMAX * FIB_MP_NBMAX]; /* self block, row-major nb x nb (scaled) */
  double K[FIB_MP_NBMAX * 6];            /* rigid map, row-major nb x 6: (U_xyz, Omega_xyz) */
  double E[FIB_MP_NBMAX * 9];            /* strain map: c_k = sum_bd E[9k + 3b + d] e_bd */
  double H[FIB_MP_NBMAX * 3];            /* curvature map: c_k += sum_b H[3k + b] d2v_b/dz2 */
} fib_mp;

/* Fill *c for order L (1 .. FIB_MP_LMAX), sphere radius a and viscosity eta (units of the
 * caller).  FIB_SUCCESS or FIB_ERANGE.  No allocation. */
int fib_mp_init(fib_mp *c, int L, double a, double eta);

/* Y[l^2 + l + m] = the real spherical harmonics at the unit vector x[3], l = 0 .. L. */
void fib_mp_sh(int L, const double x[3], double *Y);

/* B[nb * nb] (row-major, overwritten) = the pair block B_ij for d = R_i - R_j (|d| > 2a
 * for the series to hold), work[2 nb^2 + FIB_MP_NROT] scratch. */
void fib_mp_pair_block(const fib_mp *c, const double d[3], double *B, double *work);

/* Ba[nb * nb] (row-major, overwritten) = the pair block for R_i - R_j = r z^. */
void fib_mp_pair_aligned(const fib_mp *c, double r, double *Ba);

/* The truncated two-sphere problem at centre distance r (sphere 2 at r z^ from sphere 1) in
 * the normalisation of lib/lub_functions.h: X[10] = its FT resistance functions X^A_11 ..
 * Y^C_12 (fib_lub_pair_index) and g[3] = its strain functions X^G_11 - X^G_12,
 * Y^G_11 - Y^G_12, Y^H_11 + Y^H_12 (fib_lub_strain_drive).  work: fib_mp_two_work(nb)
 * doubles.  FIB_SUCCESS or FIB_ESOLVER. */
size_t fib_mp_two_work(int nb);
int fib_mp_two_sphere(const fib_mp *c, double r, double X[10], double g[3], double *work);

#endif
