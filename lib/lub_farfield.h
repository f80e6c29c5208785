/* lub_farfield.h -- internal: the far-field FT grand mobility of the `lub` rung
 * (translation AND rotation), i.e. the physics of the rung `auto` picks for the
 * scene's walls (rpy, rpy-wall1, rpy-wall2) extended to torques and rotations.
 * Not installed, not API.
 *
 * Units: fibflow's (eta = 1/pi, doc/model.md 1), so mu0 = 1/(6a), mu0^r = 1/(8a^3) and
 * 1/(8 pi eta a^2) = 1/(8a^2).  Target i, source j; r = x_i - x_j, r^ = r/|r|.
 *
 * Free space (RPY, Rotne & Prager 1969; rotation and overlap blocks: Wajnryb, Mizerski,
 * Zuk & Szymczak, J. Fluid Mech. 731, R3, 2013; doc/hydrodynamics.md 1), through the
 * JO-normalised mobility functions of fib_lub_pair_rpy (so the grand matrix and the
 * two-body far-field resistance the rung subtracts come from one formula):
 *   M^OO_ij = mu0^r (y12c I + (x12c - y12c) r^r^),
 *   M^OU_ij = -(y12b/(4 pi eta a^2)) eps.r^   (Omega_i = mu_tr F_j x r^),   M^UO_ij = M^OU_ij,
 *   self: M^OO_ii = mu0^r I, M^OU_ii = 0.  (M^UU comes from the far-field rung itself.)
 * One wall at z = 0 (Rotne-Prager-Blake rotation blocks, Swan & Brady, Phys. Fluids 19,
 * 113306, 2007; the explicit forms and the rolling sign of doc/hydrodynamics.md 2.3-2.4, whose
 * printed Swan-Brady sign is opposite): with R = (x_i - x_j, y_i - y_j, z_i + z_j)/a,
 * e = R/|R|, h^ = z_j/(z_i + z_j),
 *   dM^OF_ij in units 1/(8 pi eta a^2): g1 = R^-2, g2 = 2[6 h^ e_z^2 R^-2 + (1 - 10 e_z^2) R^-4],
 *     g3 = -2 e_z (3 h^ R^-2 - 5 R^-4), g4 = -2 e_z (h^ R^-2 - R^-4);
 *     rows x: (g3 ex ey, -g1 ez + g3 ey^2 - g4, (g1 + g2) ey + g3 ey ez)
 *          y: (g1 ez - g3 ex^2 + g4, -g3 ex ey, -(g1 + g2) ex - g3 ex ez)
 *          z: (-g1 ey, g1 ex, 0)
 *   dM^OT_ij in units 1/(8 pi eta a^3): q1 = (1 - 6 ez^2)/(2 R^3), q2 = -3/(2 R^3),
 *     q3 = 3 ez/R^3, q4 = 3/R^3;
 *     xx q1 + q2 ex^2 + q4 ey^2, xy = yx (q2 - q4) ex ey, xz q2 ex ez, yy q1 + q2 ey^2 + q4 ex^2,
 *     yz q2 ey ez, zx q2 ex ez + q3 ex, zy q2 ey ez + q3 ey, zz q1 + q2 ez^2 + q3 ez;
 *   dM^UT_ij = (dM^OF_ji)^T; i = j gives the self terms (e.g. Omega_y = (3/32)(a/z)^4
 *   F_x/(6 pi eta a^2): rolling).  Top wall z = h by mirroring x~ = (x, y, h - z),
 *   P = diag(1, 1, -1): dM^OT_top = P dM^OT P, dM^OF_top = -P dM^OF P (rotations are
 *   pseudovectors, doc/hydrodynamics.md 3.1).  Both kernels are checked against the curl of the
 *   generated translational kernel (lib/wall_kernels_gen.c) by finite differences in
 *   tests/check_lub.c.
 * Overlap damping (Balboa Usabiaga, Delmotte & Donev 2017; lib/mobility_wall.c): every
 * block is evaluated at the clamped centres x~ and scaled by b_i b_j, as the wall rungs
 * do for the translational block.
 *
 * Layout of the grand matrix: 6n x 6n, column-major with leading dimension 6n,
 * unknowns ordered (Omega_1 .. Omega_n, U_1 .. U_n): rotations first, so that the
 * trailing block of a Cholesky factor of the resistance is the factor of the
 * torque-free Schur complement (lib/mobility_lub.c).  Nothing allocates. */
#ifndef FIB_LUB_FARFIELD_H
#define FIB_LUB_FARFIELD_H

#include <stddef.h>

/* dM^OF_ij / (1/(8 pi eta a^2)) and dM^OT_ij / (1/(8 pi eta a^3)) for the wall z = 0:
 * W[9] row-major, xi, xj bead centres with zi + zj > 0, a the radius. */
void fib_lub_wall_of(const double xi[3], const double xj[3], double a, double W[9]);
void fib_lub_wall_ot(const double xi[3], const double xj[3], double a, double W[9]);

/* The geometry the far field is evaluated at (as lib/mobility_wall.c): xt[3n] the
 * centres clamped to at least a from every modelled wall, xm[3n] their mirror
 * images (x, y, h - z~) for the top wall, b[n] = min(1, distance to the nearest
 * modelled wall / a) clamped at 0.  walls = 0 copies r and sets b = 1. */
void fib_lub_far_geometry(size_t n, double a, long walls, double h, const double *r,
                          double *xt, double *xm, double *b);

/* G[36 n^2] (layout above, both triangles, overwritten) = the far-field grand
 * mobility, from the translational block Muu[9 n^2] of the far-field rung
 * (row-major, symmetric, damped) and the rotation blocks above. */
void fib_lub_far_grand(size_t n, double a, long walls, const double *xt, const double *xm,
                       const double *b, const double *Muu, double *G);

/* M6[36] (row-major, order Omega, U) = b^2 times the one-bead far-field self mobility
 * at the clamped centre x~ with one wall: the bottom one (top = 0, x = x~) or the top
 * one (top = 1, x = the mirrored centre), i.e. the bead-wall two-body restriction of
 * the far-field model that the rung subtracts (doc/hydrodynamics.md 5.5). */
void fib_lub_far_wall_self(double a, const double x[3], double b, int top, double M6[36]);

#endif
