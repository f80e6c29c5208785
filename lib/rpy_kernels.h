/* rpy_kernels.h -- internal: scalar kernels of the unbounded RPY rung, shared by
 * the rungs built on it and by the tests.  Not installed, not API.
 *
 * Translational RPY pair mobility for equal spheres of radius a, target minus
 * source r (Rotne & Prager, J. Chem. Phys. 50, 4831, 1969; overlap branch:
 * Wajnryb, Mizerski, Zuk & Szymczak, J. Fluid Mech. 731, R3, 2013;
 * doc/hydrodynamics.md section 1):  M_ij = f(r) I + g(r) r^r^, in units of mu0:
 *   r >= 2a:  f = (3a/4r)(1 + 2a^2/(3r^2)),  g = (3a/4r)(1 - 2a^2/r^2)
 *   r <  2a:  f = 1 - 9r/(32a),              g = 3r/(32a)
 * Bead-stresslet coupling (doc/model.md section 4): the velocity of free bead i
 * from torque-free bead j in the local strain E_j is the Faxen average of the
 * exact disturbance of a sphere in pure strain,
 *   dU_i = alpha(r) E_j.r^ + beta(r) r^ (r^.E_j.r^),
 *   r >= 2a:  alpha = -8a^5/(3r^4),        beta = -5a^3/(2r^2) + 20a^5/(3r^4)
 *   r <  2a:  alpha = (5r^2 - 12ar)/(24a), beta = -5r^2/(96a)
 * Both pairs of branches are continuous at r = 2a.
 * Rotlet of the same stresslet (the spin of torque-free bead i, Faxen's second law
 * Omega_i = (1/2) curl u at x_i, only the stresslet part of the disturbance is
 * rotational):
 *   dOmega_i = mu(r) r^ x (E_j.r^),
 *   r >= 2a:  mu = (5/2)(a/r)^3
 *   r <  2a:  mu = (15/32)(r/a) - (5/64)(r/a)^3
 * The overlap branch is the RPY-type surface average (Wajnryb et al. 2013's
 * construction): mu(r) = (15a/pi) int_0^inf j1(ka)^2 j2(kr) dk, the Fourier form of
 * (3/2a) <n x u>_{S_i} for the surface traction -5 eta E.n of sphere j; evaluated
 * numerically it is the polynomial above to 1e-9 and (5/2)(a/r)^3 for r >= 2a;
 * continuous at r = 2a (5/16).  tests/check_wall_kernels.c checks the far branch against
 * a finite-difference curl of the exact disturbance of a sphere in pure strain (Batchelor 1970). */
#ifndef FIB_RPY_KERNELS_H
#define FIB_RPY_KERNELS_H

/* f, g of M_ij = mu0 (f I + g r^r^) at centre distance r. */
static inline void fib_rpy_tt(double r, double a, double *f, double *g) {
  if (r >= 2.0 * a) {
    double s = 0.75 * a / r, q = a * a / (r * r);
    *f = s * (1.0 + 2.0 * q / 3.0);
    *g = s * (1.0 - 2.0 * q);
  } else {
    *f = 1.0 - 9.0 * r / (32.0 * a);
    *g = 3.0 * r / (32.0 * a);
  }
}

/* alpha, beta of the stresslet coupling at centre distance r (units of length). */
static inline void fib_rpy_stresslet(double r, double a, double *alpha, double *beta) {
  if (r >= 2.0 * a) {
    double a2 = a * a, r2 = r * r, a5r4 = a2 * a2 * a / (r2 * r2);
    *alpha = -8.0 * a5r4 / 3.0;
    *beta = -2.5 * a2 * a / r2 + 20.0 * a5r4 / 3.0;
  } else {
    *alpha = (5.0 * r * r - 12.0 * a * r) / (24.0 * a);
    *beta = -5.0 * r * r / (96.0 * a);
  }
}

/* dU[3] = alpha E.n + beta n (n.E.n) for unit n[3] and E[9] row-major. */
static inline void fib_rpy_stresslet_apply(double alpha, double beta, const double n[3],
                                           const double E[9], double dU[3]) {
  double En[3], nEn = 0.0;
  for (int p = 0; p < 3; p++) {
    En[p] = E[3 * p] * n[0] + E[3 * p + 1] * n[1] + E[3 * p + 2] * n[2];
    nEn += n[p] * En[p];
  }
  for (int p = 0; p < 3; p++) dU[p] = alpha * En[p] + beta * n[p] * nEn;
}

/* mu of the stresslet rotlet dOmega_i = mu r^ x (E_j.r^) at centre distance r. */
static inline double fib_rpy_stresslet_rot(double r, double a) {
  if (r >= 2.0 * a) {
    double q = a / r;
    return 2.5 * q * q * q;
  }
  double x = r / a;
  return x * (15.0 / 32.0 - 5.0 / 64.0 * x * x);
}

/* dO[3] = mu n x (E.n) for unit n[3] and E[9] row-major. */
static inline void fib_rpy_stresslet_rot_apply(double mu, const double n[3], const double E[9],
                                               double dO[3]) {
  double En[3];
  for (int p = 0; p < 3; p++) En[p] = E[3 * p] * n[0] + E[3 * p + 1] * n[1] + E[3 * p + 2] * n[2];
  dO[0] = mu * (n[1] * En[2] - n[2] * En[1]);
  dO[1] = mu * (n[2] * En[0] - n[0] * En[2]);
  dO[2] = mu * (n[0] * En[1] - n[1] * En[0]);
}

#endif
