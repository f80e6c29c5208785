/* pair_kernels.h -- internal: the fused pair passes of the RPY rungs (rpy,
 * rpy-wall1, rpy-wall2), compiled once per instruction-set variant and chosen
 * at run time (lib/isa.c).  Not installed, not API.
 *
 * Why one fused pass: every unordered pair (i < j) is visited once and adds, in
 * the same loop iteration, the free-space RPY block, the wall image block(s) and
 * their transposes, so the pair geometry is computed once and the loop over j
 * vectorises (structure-of-arrays positions and forces, branch-free selects for
 * the overlap branch, `omp simd` reductions for the target's sums).
 *
 * Equations (units of mu0 = 1/(6 pi eta a); x~ the clamped centres):
 *   U_i = sum_j [ M^RPY(x~_i - x~_j) + dM^wall(x~_i, x~_j) ] F_j,
 *   M^RPY = f I + g r^r^ (Rotne & Prager 1969; overlap branch Wajnryb et al.,
 *     J. Fluid Mech. 731, R3, 2013; the coefficients of lib/rpy_kernels.h), and
 *     M^RPY_ii = I;
 *   dM^wall_ij = F1 I + F2 e e^T + F3 e z^T + F4 z e^T + F5 z z^T, the reflected
 *     part of the Rotne-Prager-Blake mobility for the wall z = 0 (Swan & Brady,
 *     Phys. Fluids 19, 113306, 2007, Eq. C2; Blake 1971), with R = x_i - x_j*
 *     (x_j* the image of the source), e = R/|R|, s = a/|R|, q = z_j/|R|,
 *     w = e_z - q:
 *       F1 = -(1/4)[3(1 + 2qw) s + 2(1 - 3e_z^2) s^3 - 2(1 - 5e_z^2) s^5]
 *       F2 = -(1/4)[3(1 - 6qw) s - 6(1 - 5e_z^2) s^3 + 10(1 - 7e_z^2) s^5]
 *       F3 =  (1/2)[3q(1 - 6e_z w) s - 6e_z(1 - 5e_z^2) s^3 + 10e_z(2 - 7e_z^2) s^5]
 *       F4 =  (1/2)[3q s - 10e_z s^5]
 *       F5 = -[3q^2 s + 3e_z^2 s^3 + (2 - 15e_z^2) s^5]
 *     valid for i = j too (e = z^, q = 1/2: the self term).  The same form in
 *     the mirrored coordinates (x, y, h - z) with P = diag(1, 1, -1) on both
 *     sides is the top wall (single-wall superposition, rpy-wall2).
 *   scripts/derive/wall_kernels.py checks F1..F5 against its sympy derivation
 *   from Blake's tensor (40 random pairs, 1e-20) and tests/check_pair_kernels.c
 *   checks this pass against the generated kernels of lib/wall_kernels.h.
 *
 * The stresslet pass adds the bead-stresslet coupling of torque-free beads in
 * a strain of the unidirectional form E = Exz (x^z^ + z^x^) (every ambient flow
 * v0_x(z); other strains take the general path in lib/mobility_wall.c):
 *   U_i += sum_{j != i} [alpha E_j.r^ + beta r^(r^.E_j.r^)]   (lib/rpy_kernels.h)
 *        + sum_j dU^wall(x~_i, x~_j; Exz_j)                   (lib/wall_kernels.h)
 * with the free part over j != i only (a bead's own stresslet does not move it
 * in free space) and the image part including j = i (the near-wall lag).
 *
 * Arrays: n beads, then at least 7 padding beads (zero force and strain, finite
 * position: pair_dispatch.h) that the vector variants' loops run into; x, y, z
 * (clamped centres, d), zm = h - z (mirrored heights, walls == 2 only, else
 * unused), fx, fy, fz (forces, already damped); outputs ux, uy, uz overwritten (U / mu0 for the mobility pass, velocities for the
 * stresslet pass).  walls = 0, 1 or 2.  Nothing allocates; no status (the
 * inputs are the rung's own workspace). */
#ifndef FIB_PAIR_KERNELS_H
#define FIB_PAIR_KERNELS_H
#include <stddef.h>

typedef struct fib_soa {
  size_t n;
  const double *x, *y, *z, *zm;
  const double *fx, *fy, *fz;
  double *ux, *uy, *uz;
} fib_soa;

typedef struct fib_pair_kernels {
  const char *isa; /* "scalar", "avx2", "avx512" */
  /* Pairs i < j of rows [i0, i1) (all rows: 0, n); outputs accumulated, not
   * overwritten (the caller zeroes them), so that threads can split rows. */
  void (*mf)(const fib_soa *v, double a, double h, int walls, size_t i0, size_t i1);
  /* Stresslet pass for per-bead Exz[n] (already multiplied by the source's
   * damping), accumulated into ux..uz; same row split. */
  void (*stresslet_xz)(const fib_soa *v, const double *exz, double a, double h, int walls,
                       size_t i0, size_t i1);
  /* Dense mobility blocks (i, j), j >= i, of rows [i0, i1) written into the
   * row-major 3n x 3n matrix M (the lower triangle is left to the caller):
   * M_ij = scale damp_i damp_j [mu0-unit free RPY block + wall images], damp
   * NULL meaning 1; fx..fz and ux..uz are not used. */
  void (*dense)(const fib_soa *v, const double *damp, double a, double scale, int walls, size_t i0,
                size_t i1, double *M);
} fib_pair_kernels;

/* One table per compiled variant (lib/pair_kernels.c built three times). */
extern const fib_pair_kernels fib_pair_kernels_scalar;
extern const fib_pair_kernels fib_pair_kernels_avx2;
extern const fib_pair_kernels fib_pair_kernels_avx512;

#endif
