/* check_fiber.c -- elastic energy, forces and Jacobian of one fiber (fib_fiber.h).
 *
 * Oracles: central finite differences of the energy (forces) and of the forces
 * (Jacobian), the two-body Hooke spring written out here independently, the
 * geometry of a 3-bead fiber bent by an angle theta, and the exact conservation
 * laws sum F = 0, sum r x F = 0 (translation and rotation invariance of E).
 */
#include <gsl/gsl_math.h>
#include <string.h>
#include "fibtest.h"
#include "fib_fiber.h"
#include "fib_status.h"

#define NMAX 20

/* The sizes the random cases cover (tcase_add_loop_test index). */
static const size_t sizes[] = {2, 3, 5, 20};
#define NSIZES (sizeof sizes / sizeof sizes[0])

/* A random bent and stretched 3D fiber: bond lengths uniform in [0.8, 1.3],
 * bond directions uniform on the sphere (so angles up to ~pi occur), first
 * bead at a random offset so that torques about the origin are non-trivial. */
static void random_fiber(unsigned long long *seed, size_t n, double *r) {
  for (int c = 0; c < 3; c++) r[c] = 4.0 * fib_test_uniform(seed) - 2.0;
  for (size_t i = 1; i < n; i++) {
    double l = 0.8 + 0.5 * fib_test_uniform(seed);
    double cz = 2.0 * fib_test_uniform(seed) - 1.0, ph = 2.0 * M_PI * fib_test_uniform(seed);
    double sz = sqrt(1.0 - cz * cz);
    double t[3] = {sz * cos(ph), sz * sin(ph), cz};
    for (int c = 0; c < 3; c++) r[3 * i + c] = r[3 * (i - 1) + c] + l * t[c];
  }
}

static fib_fiber params(size_t n, double k, double l0, double A) {
  fib_fiber f;
  f.n = n; f.k = k; f.l0 = l0; f.A_bend = A;
  return f;
}

static double maxabs(const double *x, size_t m) {
  double s = 0.0;
  for (size_t i = 0; i < m; i++) s = fmax(s, fabs(x[i]));
  return s;
}

/* Oracle: F = -grad E by central differences, step hs (error O(hs^2)). */
static void fd_forces(const fib_fiber *f, const double *r, double *F, double hs) {
  double x[3 * NMAX];
  memcpy(x, r, 3 * f->n * sizeof *x);
  for (size_t a = 0; a < 3 * f->n; a++) {
    x[a] = r[a] + hs;
    double Ep = fib_fiber_energy(f, x);
    x[a] = r[a] - hs;
    double Em = fib_fiber_energy(f, x);
    x[a] = r[a];
    F[a] = -(Ep - Em) / (2.0 * hs);
  }
}

/* Oracle: J[a][b] = dF_a/dr_b by central differences of the analytic forces. */
static void fd_jacobian(const fib_fiber *f, const double *r, double *J, double hs) {
  const size_t m = 3 * f->n;
  double x[3 * NMAX], Fp[3 * NMAX], Fm[3 * NMAX];
  memcpy(x, r, m * sizeof *x);
  for (size_t b = 0; b < m; b++) {
    x[b] = r[b] + hs;
    ck_assert_int_eq(fib_fiber_forces(f, x, Fp), FIB_SUCCESS);
    x[b] = r[b] - hs;
    ck_assert_int_eq(fib_fiber_forces(f, x, Fm), FIB_SUCCESS);
    x[b] = r[b];
    for (size_t a = 0; a < m; a++) J[a * m + b] = (Fp[a] - Fm[a]) / (2.0 * hs);
  }
}

/* Forces match -grad E (central differences, h = 1e-5) in the max norm relative
 * to the largest force component, for several random fibers of each size. */
START_TEST(test_forces_fd) {
  const size_t n = sizes[_i];
  unsigned long long seed = 0x9e3779b97f4a7c15ULL + n;
  for (int rep = 0; rep < 5; rep++) {
    double r[3 * NMAX], F[3 * NMAX], Ffd[3 * NMAX], d[3 * NMAX];
    random_fiber(&seed, n, r);
    fib_fiber f = params(n, 10.0 * (0.5 + fib_test_uniform(&seed)), 1.05,
                         0.5 + 2.0 * fib_test_uniform(&seed));
    ck_assert_int_eq(fib_fiber_forces(&f, r, F), FIB_SUCCESS);
    fd_forces(&f, r, Ffd, 1e-5);
    for (size_t a = 0; a < 3 * n; a++) d[a] = F[a] - Ffd[a];
    double scale = maxabs(Ffd, 3 * n);
    ck_assert(scale > 0.0);
    ck_assert_msg(maxabs(d, 3 * n) <= 1e-6 * scale, "N=%zu rep %d: |F - F_fd| = %.3g, scale %.3g",
                  n, rep, maxabs(d, 3 * n), scale);
  }
}
END_TEST

/* Bending alone (k = 0) against finite differences: the stretching part would
 * otherwise dominate the force scale and could hide a bending error. */
START_TEST(test_bend_forces_fd) {
  const size_t n = sizes[_i];
  unsigned long long seed = 0x1234567ULL + 7 * n;
  for (int rep = 0; rep < 5; rep++) {
    double r[3 * NMAX], F[3 * NMAX], Ffd[3 * NMAX], d[3 * NMAX];
    random_fiber(&seed, n, r);
    fib_fiber f = params(n, 0.0, 1.05, 0.7);
    ck_assert_int_eq(fib_fiber_forces(&f, r, F), FIB_SUCCESS);
    fd_forces(&f, r, Ffd, 1e-5);
    for (size_t a = 0; a < 3 * n; a++) d[a] = F[a] - Ffd[a];
    double scale = maxabs(Ffd, 3 * n);
    if (n == 2) {
      ck_assert(maxabs(F, 3 * n) == 0.0); /* no bending term for two beads */
      continue;
    }
    ck_assert_msg(maxabs(d, 3 * n) <= 1e-6 * scale, "N=%zu: |F - F_fd| = %.3g, scale %.3g", n,
                  maxabs(d, 3 * n), scale);
  }
}
END_TEST

/* sum F = 0 and sum r x F = 0 (about the origin, away from the fiber), relative
 * to sum |F| and sum |r||F| respectively. */
START_TEST(test_force_torque_free) {
  const size_t n = sizes[_i];
  unsigned long long seed = 0xabcdefULL + n;
  for (int rep = 0; rep < 5; rep++) {
    double r[3 * NMAX], F[3 * NMAX];
    random_fiber(&seed, n, r);
    for (size_t i = 0; i < n; i++) r[3 * i] += 7.0; /* a lever arm for the torque */
    fib_fiber f = params(n, 10.0, 1.05, 1.5);
    ck_assert_int_eq(fib_fiber_forces(&f, r, F), FIB_SUCCESS);
    double S[3] = {0, 0, 0}, T[3] = {0, 0, 0}, sF = 0.0, sT = 0.0;
    for (size_t i = 0; i < n; i++) {
      const double *x = r + 3 * i, *y = F + 3 * i;
      for (int c = 0; c < 3; c++) S[c] += y[c];
      T[0] += x[1] * y[2] - x[2] * y[1];
      T[1] += x[2] * y[0] - x[0] * y[2];
      T[2] += x[0] * y[1] - x[1] * y[0];
      double nF = sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
      sF += nF;
      sT += sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) * nF;
    }
    ck_assert(sF > 0.0);
    for (int c = 0; c < 3; c++) {
      ck_assert_msg(fabs(S[c]) <= 1e-12 * sF, "sum F_%d = %.3g (scale %.3g)", c, S[c], sF);
      ck_assert_msg(fabs(T[c]) <= 1e-12 * sT, "sum (r x F)_%d = %.3g (scale %.3g)", c, T[c], sT);
    }
  }
}
END_TEST

/* The analytic Jacobian matches central differences of the analytic forces
 * (h = 1e-6) relative to its largest entry, and is symmetric to round-off. */
START_TEST(test_jacobian_fd) {
  const size_t n = sizes[_i], m = 3 * n;
  unsigned long long seed = 0x5151ULL + 3 * n;
  static double J[9 * NMAX * NMAX], Jfd[9 * NMAX * NMAX];
  for (int rep = 0; rep < 4; rep++) {
    double r[3 * NMAX];
    random_fiber(&seed, n, r);
    /* rep 0: bending only, so it is not drowned by stretching. */
    fib_fiber f = params(n, rep == 0 ? 0.0 : 10.0, 1.05, 0.3 + fib_test_uniform(&seed));
    ck_assert_int_eq(fib_fiber_jacobian(&f, r, J, m), FIB_SUCCESS);
    fd_jacobian(&f, r, Jfd, 1e-6);
    double scale = maxabs(Jfd, m * m), err = 0.0, asym = 0.0;
    ck_assert(scale > 0.0 || n == 2);
    for (size_t a = 0; a < m; a++)
      for (size_t b = 0; b < m; b++) {
        err = fmax(err, fabs(J[a * m + b] - Jfd[a * m + b]));
        asym = fmax(asym, fabs(J[a * m + b] - J[b * m + a]));
      }
    ck_assert_msg(err <= 1e-6 * scale, "N=%zu rep %d: |J - J_fd| = %.3g, scale %.3g", n, rep, err,
                  scale);
    ck_assert_msg(asym <= 1e-13 * scale, "N=%zu: asymmetry %.3g, scale %.3g", n, asym, scale);
  }
}
END_TEST

/* The block is overwritten inside a larger matrix (ld > 3n), entries outside it
 * are untouched, and the result equals the compact (ld = 3n) one. */
START_TEST(test_jacobian_ld) {
  const size_t n = 5, m = 3 * n, ld = m + 4, rows = m + 2;
  unsigned long long seed = 77;
  double r[3 * NMAX], Jc[225], Jb[17 * 19];
  random_fiber(&seed, n, r);
  fib_fiber f = params(n, 10.0, 1.05, 0.8);
  for (size_t a = 0; a < rows * ld; a++) Jb[a] = 12345.0; /* garbage inside and out */
  ck_assert_int_eq(fib_fiber_jacobian(&f, r, Jc, m), FIB_SUCCESS);
  ck_assert_int_eq(fib_fiber_jacobian(&f, r, Jb, ld), FIB_SUCCESS);
  for (size_t a = 0; a < rows; a++)
    for (size_t b = 0; b < ld; b++) {
      if (a < m && b < m)
        ck_assert(Jb[a * ld + b] == Jc[a * m + b]);
      else
        ck_assert(Jb[a * ld + b] == 12345.0);
    }
  /* Beads three apart are not coupled (block-tridiagonal-plus-one). */
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) ck_assert(Jc[a * m + 3 * 3 + b] == 0.0);
}
END_TEST

/* A straight fiber at rest length has zero energy and zero forces.  Along x
 * with l0 = 1.25 (exact in binary) everything is exactly zero; along a generic
 * direction only round-off remains. */
START_TEST(test_rest_state) {
  const size_t n = 20;
  double r[3 * NMAX], F[3 * NMAX];
  fib_fiber f = params(n, 10.0, 1.25, 2.0);
  for (size_t i = 0; i < n; i++) {
    r[3 * i] = 1.25 * (double)i - 3.0;
    r[3 * i + 1] = 0.5;
    r[3 * i + 2] = 15.0;
  }
  ck_assert(fib_fiber_stretch_energy(&f, r) == 0.0);
  ck_assert(fib_fiber_bend_energy(&f, r) == 0.0);
  ck_assert(fib_fiber_energy(&f, r) == 0.0);
  ck_assert_int_eq(fib_fiber_forces(&f, r, F), FIB_SUCCESS);
  ck_assert(maxabs(F, 3 * n) == 0.0);

  f.l0 = 1.05;
  const double e[3] = {0.36, -0.48, 0.8}; /* unit vector */
  for (size_t i = 0; i < n; i++)
    for (int c = 0; c < 3; c++) r[3 * i + c] = 1.0 + 1.05 * (double)i * e[c];
  ck_assert(fib_fiber_energy(&f, r) < 1e-24);
  ck_assert_int_eq(fib_fiber_forces(&f, r, F), FIB_SUCCESS);
  ck_assert_msg(maxabs(F, 3 * n) < 1e-12, "rest-state force %.3g", maxabs(F, 3 * n));
}
END_TEST

/* A = 0: the energy is the stretching energy and the forces are the sum of
 * two-body Hooke springs, written out here from scratch. */
START_TEST(test_pure_stretching) {
  const size_t n = sizes[_i];
  unsigned long long seed = 4242ULL + n;
  double r[3 * NMAX], F[3 * NMAX], G[3 * NMAX];
  random_fiber(&seed, n, r);
  fib_fiber f = params(n, 7.0, 1.05, 0.0);
  double E = 0.0;
  memset(G, 0, sizeof G);
  for (size_t i = 1; i < n; i++) {
    double d[3], l;
    for (int c = 0; c < 3; c++) d[c] = r[3 * i + c] - r[3 * i - 3 + c];
    l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    E += 0.5 * 7.0 * (l - 1.05) * (l - 1.05);
    for (int c = 0; c < 3; c++) { /* spring pulls bead i back toward i-1 when l > l0 */
      G[3 * i + c] -= 7.0 * (l - 1.05) * d[c] / l;
      G[3 * i - 3 + c] += 7.0 * (l - 1.05) * d[c] / l;
    }
  }
  ck_assert(fib_fiber_bend_energy(&f, r) == 0.0);
  fib_ck_rel(fib_fiber_energy(&f, r), E, 1e-14);
  ck_assert_int_eq(fib_fiber_forces(&f, r, F), FIB_SUCCESS);
  double scale = maxabs(G, 3 * n);
  for (size_t a = 0; a < 3 * n; a++) ck_assert(fabs(F[a] - G[a]) <= 1e-14 * scale);
}
END_TEST

/* Geometry: three beads with bonds l1, l2 at angle theta have
 * E_b = (A/l0)(1 - cos theta) whatever the bond lengths.  With equal bonds l
 * the bending force on an end bead is the torque dE/dtheta = (A/l0) sin theta
 * over the lever arm l, perpendicular to its bond, in the plane of the fiber,
 * and turning it so as to straighten the fiber. */
START_TEST(test_three_bead_angle) {
  const double A = 0.9, l0 = 1.05;
  fib_fiber f = params(3, 10.0, l0, A);
  const double thetas[] = {0.0, 0.1, 0.5, 1.0, M_PI / 2, 2.5, 3.0};
  for (size_t k = 0; k < sizeof thetas / sizeof *thetas; k++) {
    double th = thetas[k];
    for (int lens = 0; lens < 2; lens++) {
      double l1 = lens ? 0.9 : 1.1, l2 = lens ? 1.25 : 1.1;
      /* bead 1 at the origin, bond 1 along x, bond 2 turned by theta in x-z */
      double r[9] = {0, 0, 0, l1, 0, 0, l1 + l2 * cos(th), 0, l2 * sin(th)};
      double Eb = fib_fiber_bend_energy(&f, r), Eref = A / l0 * (1.0 - cos(th));
      ck_assert_msg(fabs(Eb - Eref) <= 1e-14 * A / l0, "theta %g: E_b %.17g vs %.17g", th, Eb,
                    Eref);
      if (lens) continue;
      fib_fiber fb = params(3, 0.0, l0, A); /* bending forces only */
      double F[9];
      ck_assert_int_eq(fib_fiber_forces(&fb, r, F), FIB_SUCCESS);
      double mag = A / l0 * sin(th) / l1;
      /* bead 1: perpendicular to bond 1 (x); straightening turns bond 1 toward
       * bond 2, which points to +z, so bead 1 is pushed to -z */
      ck_assert(fabs(F[0]) < 1e-14 && fabs(F[1]) < 1e-14);
      ck_assert_msg(fabs(F[2] + mag) <= 1e-13 * fmax(mag, 1.0), "theta %g: F1z %.17g vs %.17g",
                    th, F[2], -mag);
      /* bead 3: perpendicular to bond 2, rotating it back toward +x */
      double n2[3] = {sin(th), 0.0, -cos(th)}; /* in-plane normal of bond 2 */
      for (int c = 0; c < 3; c++)
        ck_assert_msg(fabs(F[6 + c] - mag * n2[c]) <= 1e-13 * fmax(mag, 1.0),
                      "theta %g: F3_%d %.17g vs %.17g", th, c, F[6 + c], mag * n2[c]);
    }
  }
}
END_TEST

static int handler_calls, handler_status;
static void count_handler(int status, const char *msg, void *ctx) {
  (void)msg; (void)ctx;
  handler_calls++;
  handler_status = status;
}

/* A zero-length bond: forces and Jacobian refuse with FIB_ENONFINITE through
 * fib_error_raise (the handler sees it), forces are zeroed, and a NaN position
 * is refused the same way. */
START_TEST(test_zero_bond) {
  const size_t n = 5, m = 15;
  double r[15], F[15], J[225];
  unsigned long long seed = 99;
  random_fiber(&seed, n, r);
  for (int c = 0; c < 3; c++) r[9 + c] = r[6 + c]; /* bead 4 on bead 3 */
  fib_fiber f = params(n, 10.0, 1.05, 0.5);
  fib_error_handler *old = fib_set_error_handler(count_handler, NULL);
  handler_calls = 0;
  for (size_t a = 0; a < m; a++) F[a] = 1.0;
  ck_assert_int_eq(fib_fiber_forces(&f, r, F), FIB_ENONFINITE);
  ck_assert_int_eq(handler_calls, 1);
  ck_assert_int_eq(handler_status, FIB_ENONFINITE);
  ck_assert(maxabs(F, m) == 0.0);
  ck_assert_int_eq(fib_fiber_jacobian(&f, r, J, m), FIB_ENONFINITE);
  ck_assert_int_eq(handler_calls, 2);
  /* the same for the first bond of a 2-bead fiber, and for a NaN position */
  fib_fiber f2 = params(2, 10.0, 1.05, 0.5);
  double r2[6] = {1, 2, 3, 1, 2, 3};
  ck_assert_int_eq(fib_fiber_forces(&f2, r2, F), FIB_ENONFINITE);
  random_fiber(&seed, n, r);
  r[4] = NAN;
  ck_assert_int_eq(fib_fiber_forces(&f, r, F), FIB_ENONFINITE);
  fib_set_error_handler(old, NULL);
}
END_TEST

static Suite *fiber_suite(void) {
  Suite *s = suite_create("fiber");
  TCase *tc = tcase_create("random");
  tcase_add_loop_test(tc, test_forces_fd, 0, (int)NSIZES);
  tcase_add_loop_test(tc, test_bend_forces_fd, 0, (int)NSIZES);
  tcase_add_loop_test(tc, test_force_torque_free, 0, (int)NSIZES);
  tcase_add_loop_test(tc, test_jacobian_fd, 0, (int)NSIZES);
  tcase_add_loop_test(tc, test_pure_stretching, 0, (int)NSIZES);
  suite_add_tcase(s, tc);
  TCase *tg = tcase_create("geometry");
  tcase_add_test(tg, test_jacobian_ld);
  tcase_add_test(tg, test_rest_state);
  tcase_add_test(tg, test_three_bead_angle);
  tcase_add_test(tg, test_zero_bond);
  suite_add_tcase(s, tg);
  return s;
}

FIB_CHECK_MAIN(fiber_suite)
