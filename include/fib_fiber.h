/* fib_fiber.h -- elastic energy, forces and force Jacobian of one bead-spring fiber.
 *
 * Units (doc/model.md section 1): lengths in bead diameters d, forces in
 * f0 = pi eta d v_m, energies in f0 d.  Positions are interleaved,
 * r[3*i + c] for bead i = 0..n-1 and component c = x, y, z.  Dense matrices are
 * row-major.
 *
 * Model (Slowicka et al., J. Chem. Phys. 136, 044904, 2012, Sec. II.B; doc/model.md
 * section 1; Gauger & Stark, PRE 74,
 * 021907, 2006):
 *   stretching  E_e = (k/2) sum_{i=2..N} (l_i - l0)^2,
 *   bending     E_b = (A/l0) sum_{i=2..N-1} (1 - t^_i . t^_{i+1}),
 * with bonds t_i = r_i - r_{i-1}, l_i = |t_i|, t^_i = t_i / l_i (1-based as in
 * the paper).  Forces are F_i = -dE/dr_i, written analytically; sum F = 0 and
 * sum r x F = 0 hold exactly because E depends only on bond vectors and is
 * rotation invariant.
 */
#ifndef FIB_FIBER_H
#define FIB_FIBER_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Elastic parameters of one fiber (caller-owned plain data). */
typedef struct fib_fiber {
  size_t n;      /* number of beads N >= 2 */
  double k;      /* stretching constant, f0/d */
  double l0;     /* rest bond length, d */
  double A_bend; /* bending stiffness A, f0 d^2 (A/l0 multiplies the cosine sum) */
} fib_fiber;

/* Stretching energy E_e of the n beads at r[3n].  Returns the energy (f0 d). */
double fib_fiber_stretch_energy(const fib_fiber *f, const double *r);

/* Bending energy E_b (f0 d); zero for n = 2. */
double fib_fiber_bend_energy(const fib_fiber *f, const double *r);

/* Total elastic energy E_e + E_b (f0 d). */
double fib_fiber_energy(const fib_fiber *f, const double *r);

/* Bead forces F[3n] = -grad(E_e + E_b) at r[3n] (f0).  F is overwritten.
 * Returns FIB_SUCCESS, or FIB_ENONFINITE when a bond has zero length (the
 * direction t^ is undefined); then F holds zeros.  Does not allocate. */
int fib_fiber_forces(const fib_fiber *f, const double *r, double *F);

/* Analytic force Jacobian J = dF/dr (f0/d): the 3n x 3n block
 * J[(3i+a)*ld + 3j+b] = dF_{i,a}/dr_{j,b} is overwritten inside a larger
 * row-major matrix of leading dimension ld >= 3n (entries outside the block
 * are untouched).  J is symmetric (it is minus the Hessian of E) and
 * block-tridiagonal-plus-one (bending couples beads two apart).
 * Returns FIB_SUCCESS or FIB_ENONFINITE (zero-length bond).  Does not allocate. */
int fib_fiber_jacobian(const fib_fiber *f, const double *r, double *J, size_t ld);

#ifdef __cplusplus
}
#endif

#endif
