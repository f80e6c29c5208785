/* fibtest_pair.h -- test helpers for two spheres in a linear flow (Batchelor & Green's A, B)
 * and doublet runs, shared by tests/check_lub_flow.c and tests/check_multipole.c. */
#ifndef FIBTEST_PAIR_H
#define FIBTEST_PAIR_H

#include <math.h>
#include <stdio.h>
#include <string.h>
#include "fibtest.h"
#include "fibtest_scene.h"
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

/* Half period (first flip to second) of a stiff doublet (k = 1e4, tilt 0.1) with rest length
 * l0 in unbounded shear gdot = 1 under `rung`, INFINITY if it does not flip 3 times by t = 400,
 * and its mean bond length; `setup` (may be NULL) is applied to the run's mobility with `arg`
 * first (the rungs' test-only switches). */
static inline double fib_test_doublet_tau(const char *rung, double l0, int (*setup)(fib_mobility *, int), int arg,
                                          double *mean_bond) {
  char kl[64], kr[64];
  snprintf(kl, sizeof kl, "fiber.l0=%.17g", l0);
  snprintf(kr, sizeof kr, "model.rung=%s", rung);
  const char *kv[] = {"fiber.N=2", "fiber.k=1e4", "fiber.A=0", "fiber.tilt=0.1", kl, "channel.walls=0",
                      "flow.type=shear", "flow.shear_rate=1", kr, "run.max_flips=3",
                      "run.t_end=400", "run.dt_out=0.05", "run.rtol=1e-9", "run.atol=1e-11", NULL};
  fib_scene *s = fib_test_scene(kv);
  int st = 0;
  char msg[256];
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s", msg);
  if (setup) ck_assert_int_eq(setup((fib_mobility *)fib_run_mobility(run), arg), FIB_SUCCESS);
  fib_test_bonds b = {0.0, 0};
  fib_run_hooks h = {fib_test_bond_frame, NULL, &b, NULL};
  ck_assert_msg(fib_run_execute(run, &h, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  const fib_run_summary *sum = fib_run_get_summary(run);
  double tau = strcmp(fib_end_word(sum->end), "max-flips") == 0 ? sum->fiber[0].tau[0] : INFINITY;
  *mean_bond = b.sum / (double)b.frames;
  fib_run_free(run);
  fib_scene_free(s);
  return tau;
}

#endif
