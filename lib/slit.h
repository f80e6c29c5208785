/* slit.h -- internal: the exact two-wall (slit) reflection correction at RPY
 * level, the part of the rpy-slit rung that single-wall superposition misses.
 * Not installed, not API.
 *
 * Geometry and units: no-slip walls at z = 0 and z = h, bead radius a, lengths
 * in the unit of a (the project uses d, a = 1/2), eta = 1/pi; every block is a
 * multiple of mu0 = 1/(6 pi eta a).  Target at (x, y, z), source at
 * (x0, y0, z0), both heights in [a, h - a] (the rung's clamped centres),
 * rho = |(x - x0, y - y0)|, e = (x - x0, y - y0)/rho (0 at rho = 0).
 *
 * The correction R = M_slit - M_RPY - dM_bottom - dM_top, with M_slit the exact
 * slit mobility at RPY level (Faxen operators 1 + (a^2/6) lap at both ends) and
 * dM_bottom, dM_top the single-wall Rotne-Prager-Blake images of rpy-wall2
 * (lib/wall_kernels.h): the "images of images", regular in the slit (its
 * nearest singularities sit at distance 2h - |z - z0| >= h + 2a, outside the
 * fluid).  By rotation about z and reflection in the plane of e and z:
 *     R_ab = A delta_ab - B (e_a e_b - delta_ab/2),  R_az = -X e_a,
 *     R_za = -Y e_a,  R_zz = Z          (a, b in-plane)
 * with scalars A, B, X, Y, Z of (rho, z, z0).  Reciprocity R(i<-j) = R(j<-i)^T
 * gives A, B, Z symmetric in (z, z0) and Y(rho, z, z0) = -X(rho, z0, z); the
 * mirror z -> h - z (P R P, P = diag(1, 1, -1)) keeps A, B, Z and flips X.
 *
 * Method (scripts/derive/slit_reference.py is the specification; Liron &
 * Mochon, J. Eng. Math. 10, 287, 1976; Swan & Brady, Phys. Fluids 22, 103301,
 * 2010; doc/hydrodynamics.md 3.2): per in-plane wavenumber k the reflected
 * field of the slit (a 4 x 4 poloidal and a 2 x 2 transverse boundary system)
 * minus the two single-wall reflections (closed form), in long double (the
 * slit system's condition grows like 0.024 (kh)^-3), then Hankel transforms
 *     A = int k dk/(2 pi) (T + L)/2 J0,  B = int k dk/(2 pi) (L - T) J2,
 *     X = int k dk/(2 pi) X^ J1,  Y likewise,  Z = int k dk/(2 pi) Z^ J0
 * by Gauss-Legendre panels.  The subtraction leaves an integrand that decays
 * like e^{-k (2h - |z - z0|)}, so the range is [0, ~50/h].
 *
 * The table (these four scalars and the stresslet's P, Q, W below):
 * Chebyshev-Lobatto interpolation, FIB_SLIT_NZ nodes in z and in z0
 * over [a, h - a] and FIB_SLIT_NR nodes on each of FIB_SLIT_PANELS panels of
 * width h in rho, i.e. over [0, FIB_SLIT_RHO_MAX h].  Beyond that the exact
 * slit block is Hele-Shaw's to e^{-pi rho/h} (the slowest evanescent mode),
 * and the rung uses it there. */
#ifndef FIB_SLIT_H
#define FIB_SLIT_H
#include <stddef.h>

#define FIB_SLIT_NZ 14     /* Chebyshev-Lobatto nodes in z and in z0 */
#define FIB_SLIT_NR 18     /* Chebyshev-Lobatto nodes per rho panel */
#define FIB_SLIT_PANELS 8  /* rho panels, each h wide */
#define FIB_SLIT_RHO_MAX ((double)FIB_SLIT_PANELS) /* table range, in units of h */

/* The scalars of one table entry, in this order. */
/* (in the table; fib_slit_eval returns A, B, X, Y, Z; P, Q, W: the stresslet
 * coupling, fib_slit_direct_stresslet) */
enum {
  FIB_SLIT_A = 0, FIB_SLIT_B = 1, FIB_SLIT_X = 2, FIB_SLIT_Z = 3,
  FIB_SLIT_P = 4, FIB_SLIT_Q = 5, FIB_SLIT_W = 6, FIB_SLIT_NS = 7
};

/* Doubles of a table (independent of h): a 4-double header (h, a, and the
 * table's rho range) and the coefficients
 * c[s][panel][q][m][n], s < FIB_SLIT_NS. */
#define FIB_SLIT_COEFFS (FIB_SLIT_NS * FIB_SLIT_PANELS * FIB_SLIT_NR * FIB_SLIT_NZ * FIB_SLIT_NZ)
#define FIB_SLIT_TABLE_DOUBLES (4 + FIB_SLIT_COEFFS)

/* The direct evaluation (the table's oracle): S[5] = A, B, X, Y, Z at (rho,
 * z, z0) in units of mu0, by quadrature with `nodes` Gauss-Legendre nodes
 * (2..32) per panel, panels at most min(1/h, pi/rho) wide on [0, kfac/(2h -
 * |z - z0|)].  h > 2a, z and z0 in [a, h - a].  FIB_SUCCESS or FIB_EINVAL.
 * Nothing allocates; about nodes x kfac x max(1, rho/h) Bessel triples. */
int fib_slit_direct(double h, double a, double rho, double z, double z0, int nodes, double kfac,
                    double S[5]);

/* Fill tab[FIB_SLIT_TABLE_DOUBLES] (caller-owned) for channel width h > 2a
 * and bead radius a: the quadrature of fib_slit_direct on one wavenumber grid
 * shared by every table node (lib/slit.c, NODES_TABLE), then the Chebyshev coefficients, the
 * mirror parity imposed (A, B, Z, W even in (t_z, t_z0) jointly, X, P, Q odd)
 * and A, B, Z symmetrised in (z, z0); only the quarter (A, B, Z) or half (X,
 * P, Q, W) of the height grid that reciprocity and the mirror leave is
 * integrated.  Allocates and frees its temporaries (7 NZ^2 + 4 doubles per
 * wavenumber node, 680 nodes at h = 50: about 7.5 MB).  FIB_SUCCESS, FIB_EINVAL (h <= 2a), FIB_ENOMEM. */
int fib_slit_table_build(double h, double a, double *tab);

/* T[FIB_SLIT_NZ] = the Chebyshev polynomials T_m(t) at the table variable
 * t = (2z - h)/(h - 2a) of height z (clamped to [a, h - a]). */
void fib_slit_cheb_z(const double *tab, double z, double T[FIB_SLIT_NZ]);

/* S[5] = A, B, X, Y, Z at rho (0 <= rho < FIB_SLIT_RHO_MAX h; clamped to the
 * last panel beyond) for target and source heights given by their Chebyshev
 * vectors Ti, Tj (fib_slit_cheb_z), in units of mu0; Y from the X table by
 * reciprocity, Y(rho, zi, zj) = -X(rho, zj, zi).  About 4 NR NZ^2 + 3 NZ^2
 * multiply-adds (the rho contraction first, then the heights over the
 * nonzero parity); nothing allocates. */
void fib_slit_eval(const double *tab, double rho, const double *Ti, const double *Tj, double S[5]);

/* The same factored for the rung's pass, per target row i and rho panel p:
 * the table contracted once with the row's height vector T = T(z_i), then per
 * source the other height and rho (NR (NZ + 1) per scalar and pair instead of
 * fib_slit_eval's 4 NR NZ^2 for four; the result differs from fib_slit_eval by
 * rounding only).
 * fib_slit_panel: the rho panel of rho (clamped to the last).
 * fib_slit_contraction_tables: ct[FIB_SLIT_CT_DOUBLES] (caller-owned, 2.5 MB)
 * = the table reordered for the contractions: per scalar s, height slot
 * (over_source = 0: the target's, X and the stresslet of targets i; 1: the
 * source's, Y = -X(zj, zi) and the stresslet of source i on targets j; A, B, Z
 * share one) and panel p, the NZ x NR x NZ block c[j][q][k] whose first index
 * j is the contracted height; fib_slit_contraction: that block.
 * fib_slit_kernels (per instruction set, lib/slit_kernels.c; _current follows
 * fib_pair_kernels_current):
 *   contract: V_r[q][k] (NR x NZ each, caller-owned, distinct) = sum_j
 *     c[j][q][k] T_r[j] for the FIB_SLIT_ROWS height vectors T_r;
 *   chunk: out[s][l] (ns x FIB_SLIT_CHUNK, ns = 5 or 6, caller-owned) =
 *     sum_{q,k} V_s[q][k] T_q(t(rho_l)) T_k(z_l) for ns contractions V[ns][NR NZ]
 *     of panel p (table of width h) and FIB_SLIT_CHUNK pairs l, one a vector
 *     lane (rho[l] in panel p, T[k][l] their other bead's height vectors; every
 *     lane is computed, so the caller's unused lanes need finite inputs).
 * Nothing allocates. */
#define FIB_SLIT_CHUNK 8
#define FIB_SLIT_ROWS 4
#define FIB_SLIT_CT_DOUBLES (11 * FIB_SLIT_PANELS * FIB_SLIT_NZ * FIB_SLIT_NR * FIB_SLIT_NZ)
int fib_slit_panel(const double *tab, double rho);
int fib_slit_contraction_slot(int s, int over_source);
void fib_slit_contraction_tables(const double *tab, double *ct);
const double *fib_slit_contraction(const double *ct, int s, int p, int over_source);
typedef struct fib_slit_kernels {
  const char *isa;
  void (*contract)(const double *c, const double *const *T, double *const *V);
  void (*chunk)(double h, int p, int ns, const double *V, const double *rho, const double *T, double *out);
} fib_slit_kernels;
extern const fib_slit_kernels fib_slit_kernels_scalar, fib_slit_kernels_avx2, fib_slit_kernels_avx512;
const fib_slit_kernels *fib_slit_kernels_current(void);

/* The 3 x 3 block R (row-major, target row, source column) from the scalars
 * S[5] = A, B, X, Y, Z and the in-plane unit direction e[2] (target minus
 * source; the zero vector at rho = 0), slit.h's decomposition. */
void fib_slit_block(const double S[5], const double e[2], double R[9]);

/* ---- the stresslet coupling (the ambient term) ----
 * The velocity of free bead i (target) from the reflection of the stresslet
 * S = (20/3) pi eta a^3 E_j of torque-free bead j (source) in a strain of the
 * unidirectional form E_j = Exz (x^z^ + z^x^), Faxen a^2/10 at the source and
 * a^2/6 at the target (Swan & Brady 2007's M^US at RPY level; slit_reference.py's
 * stresslet_lag at rho = 0), u_a = -S_bc d/dz0_c G_ab, as
 *     dU_x = Exz [P - Q (e_x^2 - 1/2)],  dU_y = -Exz Q e_x e_y,  dU_z = Exz W e_x
 * (lengths as above; dU in rate x length) with, from the Fourier scalars of the
 * point force (X, Z) and of the force dipole d/dz0 (T1, L1, Y1),
 *     P = c int k dk/(2 pi) [(T1 + L1)/2 + k X/2] J0,  Q = c int [(L1 - T1) + k X] J2,
 *     W = c int [k Z - Y1] J1,  c = -(20/3) pi eta a^3
 * (the angular mean of e_a e_x e^{i k.rho} gives J0 delta/2 - J2 (e_a e_x - delta/2);
 * d/dx0 = -i k_x on the source).  The mirror makes P, Q odd and W even in
 * (t_z, t_z0) jointly; no reciprocity relates (z, z0) and (z0, z).
 * fib_slit_direct_stresslet: PQW[3] = P, Q, W of the correction (bottom_only = 0:
 * slit minus both single-wall images) or of the bottom wall's reflection alone
 * (bottom_only = 1, the oracle against lib/wall_kernels.h; panels then on the
 * decay z + z0); same contract as fib_slit_direct.  fib_slit_eval_stresslet:
 * the table's P, Q, W as fib_slit_eval (the rung's pass: fib_slit_kernels on
 * slots FIB_SLIT_P..FIB_SLIT_W). */
int fib_slit_direct_stresslet(double h, double a, double rho, double z, double z0, int nodes, double kfac,
                              int bottom_only, double PQW[3]);
void fib_slit_eval_stresslet(const double *tab, double rho, const double *Ti, const double *Tj, double PQW[3]);

#endif
