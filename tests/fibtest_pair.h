/* fibtest_pair.h -- test helpers for two spheres in a linear flow (Batchelor & Green's A, B)
 * and doublet runs, shared by tests/check_lub_flow.c and tests/check_multipole.c. */
#ifndef FIBTEST_PAIR_H
#define FIBTEST_PAIR_H

#include <math.h>
#include "fibtest.h"
#include "fibflow.h"
#include "lub_functions.h"

/* Batchelor & Green (J. Fluid Mech. 56, 375, 1972): two force- and torque-free equal spheres
 * in a linear flow separate at U_2 - U_1 = Omega x r + E.r - [A r^r^ + B (I - r^r^)].E.r.  By
 * symmetry the problem splits into the along-the-line mode and the transverse mode; solving each
 * with the two-sphere resistance functions (Jeffrey & Onishi 1984; Kim & Karrila 1991 section
 * 11.3; lib/lub_functions.h) gives, with s = r/a,
 *   A = (4/(3s)) (X11G - X12G)/(X11A - X12A),
 *   B = (8/s) [(Y11G - Y12G)(Y11C + Y12C) + (Y11B - Y12B)(Y11H + Y12H)]
 *             / [3 (Y11A - Y12A)(Y11C + Y12C) - (Y11B - Y12B)^2]. */
static inline void fib_test_exact_AB(double s, double *A, double *B) {
  double X[FIB_LUB_PAIR_N], G[FIB_LUB_STRAIN_N];
  fib_lub_pair_exact(s - 2.0, X);
  fib_lub_strain_exact(s - 2.0, G);
  *A = 4.0 / (3.0 * s) * (G[FIB_LUB_XG11] - G[FIB_LUB_XG12]) / (X[FIB_LUB_XA11] - X[FIB_LUB_XA12]);
  double ya = X[FIB_LUB_YA11] - X[FIB_LUB_YA12], yb = X[FIB_LUB_YB11] - X[FIB_LUB_YB12];
  double yc = X[FIB_LUB_YC11] + X[FIB_LUB_YC12];
  double yg = G[FIB_LUB_YG11] - G[FIB_LUB_YG12], yh = G[FIB_LUB_YH11] + G[FIB_LUB_YH12];
  *B = 8.0 / s * (yg * yc + yb * yh) / (3.0 * ya * yc - yb * yb);
}

/* A and B from the ambient velocities of a force-free pair (radius a, s = r/a) under the
 * two-bead instance m, whose flow is unbounded simple shear gdot z x^ with gdot = 1 (E_xz = 1/2,
 * Omega = y^/2): along r^ = (x^ + z^)/sqrt 2 the strain is purely radial, (U_2 - U_1).r^ =
 * (r/2)(1 - A); along r^ = x^ it is purely transverse, (U_2 - U_1)_z = -(r/2) B (the rotation
 * -r/2 plus E.r = r/2 z^ times 1 - B). */
static inline void fib_test_ambient_AB(const fib_mobility *m, double a, double s, double *A, double *B) {
  const double r = s * a, c = r / (2.0 * sqrt(2.0));
  double x1[6] = {-c, 0.3, 10.0 - c, c, 0.3, 10.0 + c}, U[6];
  ck_assert_int_eq(fib_mobility_ambient(m, x1, U), FIB_SUCCESS);
  *A = 1.0 - ((U[3] - U[0]) + (U[5] - U[2])) / sqrt(2.0) / (0.5 * r);
  double x2[6] = {-0.5 * r, 0.3, 10.0, 0.5 * r, 0.3, 10.0};
  ck_assert_int_eq(fib_mobility_ambient(m, x2, U), FIB_SUCCESS);
  *B = -(U[5] - U[2]) / (0.5 * r);
}

/* The mean bond length of a doublet run, summed frame by frame (a fib_run_hooks frame hook). */
typedef struct fib_test_bonds {
  double sum;
  size_t frames;
} fib_test_bonds;

static inline int fib_test_bond_frame(void *ctx, const fib_frame *fr) {
  fib_test_bonds *b = ctx;
  b->sum += fr->obs[FIB_OBS_LENGTH * fr->n_fibers] - 1.0; /* N = 2: length = l + 1 */
  b->frames++;
  return 0;
}

#endif
