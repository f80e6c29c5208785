/* wall_kernels.h -- internal: hydrodynamic kernels for one no-slip wall, the
 * building blocks of the wall rungs (rpy-wall1, rpy-wall2).  Not installed, not API.
 *
 * Geometry.  The wall is the plane z = 0 with the fluid above it; the top-wall
 * helpers at the end mirror it to z = h (h = channel width, doc/model.md 5).
 * Positions are x[3] = (x, y, z) in the length unit of the bead radius a (the
 * project uses d, a = 1/2).  Bead i (at xi) is the target, bead j (at xj) the
 * source; xi == xj gives the self term.  With the image point xj* = (xj, yj, -zj),
 *     R = xi - xj* = (xi - xj, yi - yj, zi + zj),
 * and every kernel depends only on R and the source height zj.  Precondition:
 * zi + zj > 0 (so |R| > 0); nothing is checked in these hot paths.  The kernels are
 * the undamped ones: for a bead centre below z = a the rung evaluates them at
 * z~ = max(z, a) and damps them (doc/hydrodynamics.md 2.5, doc/model.md 5).
 *
 * Kernels (doc/hydrodynamics.md 2.1-2.6; Blake, Proc. Camb. Phil. Soc. 70, 303, 1971;
 * Swan & Brady, Phys. Fluids 19, 113306, 2007), Gw = Blake's image tensor:
 *   dM^UF_ij = (1 + a^2/6 lap_xi)(1 + a^2/6 lap_xj) Gw(xi, xj)
 *       the reflected part of the translational RPY block, added to the free-space
 *       M^RPY_ij of rpy_kernels.h (Swan & Brady Eqs. 8-17; self term: hydro-ref 2.3,
 *       pair: 2.4).  Not symmetric by itself; dM_ij = dM_ji^T.
 *   dU_i = (1 + a^2/6 lap_xi)(1 + a^2/10 lap_xj) [image flow of the stresslet
 *       S = (20/3) pi eta a^3 E_j of torque- and force-free bead j in the local
 *       strain E_j] -- the wall image of the bead-stresslet coupling of
 *       doc/model.md 4 (Swan & Brady's M^US at RPY level, one reflection).  For
 *       xi == xj in shear gdot z x^ it is the lag dU_x/(gdot z) = -(5/16)(a/z)^3
 *       + (1/4)(a/z)^5 - (5/48)(a/z)^7 (doc/model.md 4, doc/hydrodynamics.md 2.6).
 * The derivatives with respect to the source point act through R AND through zj
 * (Swan & Brady's point: without the latter dM_ij != dM_ji^T).
 *
 * Derivation.  scripts/derive/wall_kernels.py derives both with sympy, asserts the
 * checks listed at the top of lib/wall_kernels_gen.c (no slip, doc/hydrodynamics.md
 * 2.3/2.4, the free-space limit of the stresslet operator = rpy_kernels.h, the
 * shear lag above) and writes the raw polynomials into lib/wall_kernels_gen.c.
 * Do not edit that file by hand; `... wall_kernels.py --check` tells whether it is
 * stale.
 *
 * Units and layouts: 3 x 3 matrices row-major, M[3*row + col]; mobilities are
 * dimensionless multiples of mu0 = 1/(6 pi eta a); strains E[9] row-major (any
 * rate unit) and the velocities they induce in (rate unit) x (length unit).
 * Outputs are overwritten.  Nothing allocates; no pow(); one sqrt and one
 * division a call, then about 130 (UF) and 460 (stresslet) floating-point
 * operations (Horner form, shared subexpressions): ~40 ns and ~85 ns at -O2.
 */
#ifndef FIB_WALL_KERNELS_H
#define FIB_WALL_KERNELS_H

/* ---- raw generated kernels (lib/wall_kernels_gen.c) ----
 * Arguments: e = R/|R| (unit vector ex, ey, ez), q = zj/|R|, s = a/|R|; all three
 * follow from the geometry above and are computed by the wrappers below. */

/* M[9] = dM^UF_ij / mu0 (U_i = mu0 M F_j, F_j the force on bead j). */
void fib_wall_uf_raw(double ex, double ey, double ez, double q, double s, double M[9]);

/* dU[3] = (velocity of bead i) / a from the image of bead j's stresslet in the
 * symmetric traceless strain E5 = {Exx, Eyy, Exy, Exz, Eyz} (Ezz = -Exx - Eyy). */
void fib_wall_stresslet_raw(double ex, double ey, double ez, double q, double s,
                            const double E5[5], double dU[3]);

/* dU[3] = dU_i / (a Exz) for the unit strain Exz = Ezx = 1 (other components 0). */
void fib_wall_stresslet_xz_raw(double ex, double ey, double ez, double q, double s, double dU[3]);

/* Both directions of the pair at once (sharing its geometry): dU[0..2] as above for
 * target i, source j; dU[3..5] for target j, source i (image vector (-ex, -ey, ez),
 * qi = zi/|R|). */
void fib_wall_stresslet_xz2_raw(double ex, double ey, double ez, double q, double qi, double s,
                                double dU[6]);

/* dO[3] = rotation rate of bead i from the image of bead j's stresslet in E5, and
 * its unit-Exz form (dO / Exz). */
void fib_wall_stresslet_rot_raw(double ex, double ey, double ez, double q, double s,
                                const double E5[5], double dO[3]);
void fib_wall_stresslet_rot_xz_raw(double ex, double ey, double ez, double q, double s, double dO[3]);

/* ---- wall at z = 0 (lib/wall_kernels.c) ---- */

/* M[9] = dM^UF_ij / mu0: the wall correction to the translational mobility, so
 * that U_i = mu0 (M^RPY_ij + M) F_j.  xi[3], xj[3] bead centres (zi + zj > 0),
 * a > 0 bead radius in the same length unit.  Valid for i != j (any distance; the
 * rungs add it unmodified to the overlap-regularised free RPY, hydro-ref 2.4) and
 * for xi == xj (self term). */
void fib_wall_uf(const double xi[3], const double xj[3], double a, double M[9]);

/* dU[3] = velocity of free bead i induced by the wall image of the stresslet of
 * bead j in the local ambient strain E[9] (E_j = E0(xj), row-major); units of E's
 * rate times the length unit.  Only the symmetric traceless part of E is used
 * (the trace drives no flow at all; an antisymmetric part is a rotation, no
 * strain).  xi == xj gives the self term (the near-wall lag of a free bead). */
void fib_wall_stresslet(const double xi[3], const double xj[3], const double E[9], double a,
                        double dU[3]);

/* dO[3] = rotation rate of free bead i induced by the wall image of the stresslet
 * of bead j in the ambient strain E[9] (units of E's rate): Faxen's second law
 * (1/2) curl at xi of the image flow, the source Faxen-averaged (1 + a^2/10 lap_xj):
 * the rotational counterpart of fib_wall_stresslet, used by the lub rung for the
 * spin of torque-free beads (Swan & Brady 2007's M^OmegaS at RPY level, one
 * reflection).  xi == xj: the self term, dOmega_y = (gdot/2) [-(5/16)(a/z)^3 +
 * (1/4)(a/z)^5] in shear gdot z x^ (leading term: Goldman, Cox & Brenner 1967). */
void fib_wall_stresslet_rot(const double xi[3], const double xj[3], const double E[9], double a,
                            double dO[3]);
void fib_wall_stresslet_rot_xz(const double xi[3], const double xj[3], double Exz, double a,
                               double dO[3]);

/* ---- top wall at z = h, by mirroring (doc/hydrodynamics.md 3.1; doc/model.md 5) ----
 * x~ = (x, y, h - z), P = diag(1, 1, -1).  Velocities, forces and strains are true
 * tensors (no det P sign):
 *     dM_top(xi, xj)    = P dM_bot(x~i, x~j) P
 *     dU_top(xi, xj; E) = P dU_bot(x~i, x~j; P E P).
 * h is the channel width (same length unit); precondition (h - zi) + (h - zj) > 0.
 * Superposing bottom and top corrections is the seed's two-wall model (rpy-wall2);
 * its errors and narrow-slit breakdown are in doc/hydrodynamics.md 3.1-3.3. */
void fib_wall_uf_top(const double xi[3], const double xj[3], double a, double h,
                     double M[9]);
void fib_wall_stresslet_top(const double xi[3], const double xj[3], const double E[9],
                            double a, double h, double dU[3]);
/* Rotations are pseudovectors: dO_top(xi, xj; E) = -P dO_bot(x~i, x~j; P E P). */
void fib_wall_stresslet_rot_top(const double xi[3], const double xj[3], const double E[9],
                                double a, double h, double dO[3]);

#endif
