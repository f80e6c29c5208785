/* check_rpy.c -- the bead-stresslet coupling of the rpy rung (doc/model.md section 4).
 *
 * Oracle, built here independently of lib/rpy_kernels.h: the exact disturbance
 * of a rigid, force- and torque-free sphere of radius a in the pure strain E,
 *   u'(x) = -(5a^3/2)(x.E.x) x/r^5 - (a^5/2)[2 E.x/r^5 - 5 (x.E.x) x/r^7]
 * (Batchelor & Green 1972; Kim & Karrila 1991, ch. 4), checked below to cancel
 * E.x on |x| = a (no slip on the sphere in its own frame), and its Faxen average
 * (1 + a^2/6 lap) u' at the receiving bead (Faxen 1922), computed two ways:
 *   - central second differences of u' (steps 2e-3 r and 1e-3 r, Richardson-
 *     extrapolated; error ~1e-10 relative);
 *   - the mean of u' over the receiving sphere's surface (Gauss-Legendre in
 *     cos theta times the trapezoidal rule in phi), which equals the Faxen
 *     average exactly because u' is biharmonic outside the source sphere
 *     (mean-value expansion u + a^2/6 lap u + a^4/120 lap^2 u + ...).
 * The overlap branch r < 2a (Wajnryb, Mizerski, Zuk & Szymczak 2013) is held to
 * the closed form quoted in doc/model.md section 4, its continuity at r = 2a and
 * its limit r -> 0.  Units: a = 0.5, eta = 1/pi (doc/model.md section 1).
 */
#include <gsl/gsl_integration.h>
#include <gsl/gsl_math.h>
#include <string.h>
#include "fibtest.h"
#include "fib_mobility.h"
#include "fib_status.h"
#include "rpy_kernels.h"

static const double A_BEAD = 0.5;
static const double H_CHAN = 50.0;

/* ---- the independent oracle ---- */

static double dot3(const double *x, const double *y) {
  return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
}

static void matvec3(const double E[9], const double x[3], double y[3]) {
  for (int p = 0; p < 3; p++) y[p] = E[3 * p] * x[0] + E[3 * p + 1] * x[1] + E[3 * p + 2] * x[2];
}

/* u'(x) of a sphere of radius a at the origin in the strain E (above). */
static void u_dist(double a, const double E[9], const double x[3], double u[3]) {
  double Ex[3];
  matvec3(E, x, Ex);
  double r2 = dot3(x, x), r = sqrt(r2), r5 = r2 * r2 * r, r7 = r5 * r2;
  double xEx = dot3(x, Ex), a3 = a * a * a, a5 = a3 * a * a;
  for (int p = 0; p < 3; p++)
    u[p] = -2.5 * a3 * xEx * x[p] / r5 - 0.5 * a5 * (2.0 * Ex[p] / r5 - 5.0 * xEx * x[p] / r7);
}

/* lap u' at x by central second differences with step hs (error O(hs^2)). */
static void lap_fd(double a, const double E[9], const double x[3], double hs, double lap[3]) {
  double u0[3], up[3], um[3], y[3];
  u_dist(a, E, x, u0);
  lap[0] = lap[1] = lap[2] = 0.0;
  for (int k = 0; k < 3; k++) {
    memcpy(y, x, sizeof y);
    y[k] = x[k] + hs;
    u_dist(a, E, y, up);
    y[k] = x[k] - hs;
    u_dist(a, E, y, um);
    for (int p = 0; p < 3; p++) lap[p] += (up[p] - 2.0 * u0[p] + um[p]) / (hs * hs);
  }
}

/* (1 + a^2/6 lap) u' at |x| = r, lap by second differences at steps 2e-3 r and
 * 1e-3 r combined by Richardson extrapolation, (4 L(h/2) - L(h))/3, which removes
 * the O(h^2) error.  Measured against the closed form: the plain 1e-3 r
 * differences are good to ~1e-6 relative only (too close to a 1e-6 test), the
 * extrapolated ones to ~1e-9 (truncation O(h^4) and rounding eps/h^2 balance). */
static void faxen_fd(double a, const double E[9], const double x[3], double U[3]) {
  double r = sqrt(dot3(x, x)), u0[3], L1[3], L2[3];
  u_dist(a, E, x, u0);
  lap_fd(a, E, x, 2e-3 * r, L1);
  lap_fd(a, E, x, 1e-3 * r, L2);
  for (int p = 0; p < 3; p++) U[p] = u0[p] + a * a / 6.0 * (4.0 * L2[p] - L1[p]) / 3.0;
}

/* Mean of u' over the sphere |y - x| = a: nq Gauss-Legendre nodes in cos theta,
 * 2 nq trapezoidal nodes in phi (spectrally accurate for a smooth periodic
 * integrand). */
static void faxen_surface(double a, const double E[9], const double x[3], size_t nq,
                          double U[3]) {
  gsl_integration_glfixed_table *t = gsl_integration_glfixed_table_alloc(nq);
  ck_assert(t != NULL);
  size_t nphi = 2 * nq;
  double acc[3] = {0, 0, 0};
  for (size_t i = 0; i < nq; i++) {
    double c, w;
    gsl_integration_glfixed_point(-1.0, 1.0, i, &c, &w, t);
    double s = sqrt(1.0 - c * c);
    for (size_t j = 0; j < nphi; j++) {
      double ph = 2.0 * M_PI * (double)j / (double)nphi, y[3], u[3];
      y[0] = x[0] + a * s * cos(ph);
      y[1] = x[1] + a * s * sin(ph);
      y[2] = x[2] + a * c;
      u_dist(a, E, y, u);
      for (int p = 0; p < 3; p++) acc[p] += w * u[p];
    }
  }
  gsl_integration_glfixed_table_free(t);
  /* (1/4 pi) int dcos int dphi, with dphi = 2 pi / nphi */
  for (int p = 0; p < 3; p++) U[p] = acc[p] / (2.0 * (double)nphi);
}

/* ---- helpers ---- */

/* A random traceless symmetric strain, entries O(1). */
static void random_strain(unsigned long long *seed, double E[9]) {
  for (int p = 0; p < 3; p++)
    for (int q = p; q < 3; q++) E[3 * p + q] = E[3 * q + p] = 2.0 * fib_test_uniform(seed) - 1.0;
  double tr = (E[0] + E[4] + E[8]) / 3.0;
  E[0] -= tr;
  E[4] -= tr;
  E[8] -= tr;
}

static void random_unit(unsigned long long *seed, double e[3]) {
  double cz = 2.0 * fib_test_uniform(seed) - 1.0, ph = 2.0 * M_PI * fib_test_uniform(seed);
  double sz = sqrt(1.0 - cz * cz);
  e[0] = sz * cos(ph);
  e[1] = sz * sin(ph);
  e[2] = cz;
}

static double norm3(const double *x) { return sqrt(dot3(x, x)); }

/* The kernel under test: dU on the bead at x from the bead at the origin. */
static void kernel(double a, const double E[9], const double x[3], double dU[3]) {
  double r = norm3(x), n[3] = {x[0] / r, x[1] / r, x[2] / r}, al, be;
  fib_rpy_stresslet(r, a, &al, &be);
  fib_rpy_stresslet_apply(al, be, n, E, dU);
}

static fib_flow shear(double rate) {
  fib_flow f;
  memset(&f, 0, sizeof f);
  f.type = &fib_flow_shear;
  f.shear_rate = rate;
  f.h = H_CHAN;
  return f;
}

static fib_flow poiseuille(double vm) {
  fib_flow f;
  memset(&f, 0, sizeof f);
  f.type = &fib_flow_poiseuille;
  f.vm = vm;
  f.h = H_CHAN;
  return f;
}

static const fib_mobility_type *rung(const char *name) {
  const fib_mobility_type *T = fib_mobility_lookup(name);
  ck_assert_msg(T != NULL, "rung %s not registered", name);
  return T;
}

/* The distances of the comparisons, in units of a (r >= 2a branch). */
static const double far_s[] = {2.0, 2.1, 3.0, 10.0};
#define NFAR (sizeof far_s / sizeof far_s[0])

/* ---- the oracle itself ---- */

/* Oracle check: u' + E.x = 0 on |x| = a -- the sphere's surface moves rigidly
 * (at rest in its own frame), the boundary condition that defines u'. */
START_TEST(test_disturbance_no_slip) {
  unsigned long long seed = 11;
  const double a = A_BEAD;
  for (int rep = 0; rep < 50; rep++) {
    double E[9], e[3], x[3], u[3], Ex[3];
    random_strain(&seed, E);
    random_unit(&seed, e);
    for (int p = 0; p < 3; p++) x[p] = a * e[p];
    u_dist(a, E, x, u);
    matvec3(E, x, Ex);
    double En = 0.0;
    for (int p = 0; p < 9; p++) En += E[p] * E[p];
    /* to rounding: the terms cancelling here are ~2.5 a |E| */
    for (int p = 0; p < 3; p++) ck_assert(fabs(u[p] + Ex[p]) <= 1e-14 * a * sqrt(En));
    /* far away u' is the Batchelor-sign stresslet -(3/(8 pi eta)) x (x.S.x)/r^5
     * of S = (20/3) pi eta a^3 E (doc/hydrodynamics.md section 6), up to the
     * quadrupole, bounded by (7/2) a^5 |E|/r^4 = 1.4 (a/r)^2 of (5/2) a^3 |E|/r^2 */
    const double eta = 1.0 / M_PI, R = 1e4 * a;
    for (int p = 0; p < 3; p++) x[p] = R * e[p];
    u_dist(a, E, x, u);
    matvec3(E, x, Ex);
    double xSx = 20.0 / 3.0 * M_PI * eta * a * a * a * dot3(x, Ex);
    for (int p = 0; p < 3; p++) {
      double st = -3.0 / (8.0 * M_PI * eta) * x[p] * xSx / pow(R, 5);
      ck_assert(fabs(u[p] - st) <= 1.5 * (a * a / (R * R)) * 2.5 * pow(a, 3) * sqrt(En) / (R * R));
    }
  }
}
END_TEST

/* The two Faxen oracles agree with each other (so neither hides a slip), to
 * the accuracy of the finite differences (1e-8, see faxen_fd). */
START_TEST(test_oracles_agree) {
  unsigned long long seed = 12;
  const double a = A_BEAD;
  for (size_t k = 0; k < NFAR; k++)
    for (int rep = 0; rep < 5; rep++) {
      double E[9], e[3], x[3], Ufd[3], Usf[3];
      random_strain(&seed, E);
      random_unit(&seed, e);
      double r = far_s[k] * a;
      for (int p = 0; p < 3; p++) x[p] = r * e[p];
      faxen_fd(a, E, x, Ufd);
      faxen_surface(a, E, x, 64, Usf);
      double d[3] = {Ufd[0] - Usf[0], Ufd[1] - Usf[1], Ufd[2] - Usf[2]};
      ck_assert_msg(norm3(d) <= 1e-8 * norm3(Usf), "r/a=%g: FD %.12g surface %.12g", far_s[k],
                    norm3(Ufd), norm3(Usf));
    }
}
END_TEST

/* ---- (a) the kernel, r >= 2a ---- */

/* Oracle: Faxen average of u' by extrapolated finite differences (tolerance
 * 1e-8; measured worst 1e-10, at r = 2a) and by the surface mean (1e-12; the
 * quadrature converges geometrically, measured worst 8e-15 at 64 nodes, at
 * contact where the receiving sphere touches the source sphere). */
START_TEST(test_kernel_vs_faxen) {
  unsigned long long seed = 13;
  const double a = A_BEAD;
  for (size_t k = 0; k < NFAR; k++)
    for (int rep = 0; rep < 8; rep++) {
      double E[9], e[3], x[3], U[3], Ufd[3], Usf[3];
      random_strain(&seed, E);
      random_unit(&seed, e);
      double r = far_s[k] * a;
      for (int p = 0; p < 3; p++) x[p] = r * e[p];
      kernel(a, E, x, U);
      faxen_fd(a, E, x, Ufd);
      faxen_surface(a, E, x, 64, Usf);
      double dfd[3], dsf[3];
      for (int p = 0; p < 3; p++) {
        dfd[p] = U[p] - Ufd[p];
        dsf[p] = U[p] - Usf[p];
      }
      double efd = norm3(dfd) / norm3(Ufd), esf = norm3(dsf) / norm3(Usf);
      ck_assert_msg(efd <= 1e-8, "r/a=%g rep %d: kernel (%.12g %.12g %.12g) FD (%.12g %.12g %.12g)",
                    far_s[k], rep, U[0], U[1], U[2], Ufd[0], Ufd[1], Ufd[2]);
      ck_assert_msg(esf <= 1e-12, "r/a=%g rep %d: kernel vs surface mean, rel err %.3g",
                    far_s[k], rep, esf);
    }
}
END_TEST

/* Oracle: leaving out the Faxen average (the receiving bead sees u' itself)
 * is a different model, wrong by ~25 % at r = 2a (doc/model.md section 4): the
 * test above would catch it.  Shown here so the check is known to be able to fail. */
START_TEST(test_kernel_not_bare_disturbance) {
  unsigned long long seed = 14;
  const double a = A_BEAD;
  double E[9], e[3], x[3], U[3], u[3];
  random_strain(&seed, E);
  random_unit(&seed, e);
  for (int p = 0; p < 3; p++) x[p] = 2.1 * a * e[p];
  kernel(a, E, x, U);
  u_dist(a, E, x, u);
  double d[3] = {U[0] - u[0], U[1] - u[1], U[2] - u[2]};
  ck_assert(norm3(d) > 1e-2 * norm3(U));
}
END_TEST

/* ---- (b) the full rung in simple shear ---- */

/* Oracle: for two beads in v0 = gamma z x^, the rpy ambient velocity of bead i
 * minus Faxen's v0(r_i) (lap v0 = 0 in shear) is the Faxen average of bead j's
 * disturbance u'(r_i - r_j) in E0 = gamma/2 (x^z^ + z^x^), and vice versa. */
START_TEST(test_rung_shear_pair) {
  const fib_mobility_type *T = rung("rpy");
  const double a = A_BEAD, g = 0.7;
  fib_flow fl = shear(g);
  fib_mobility *m = fib_mobility_alloc(T, 2, 0, H_CHAN, &fl);
  ck_assert(m != NULL);
  double E0[9] = {0, 0, 0.5 * g, 0, 0, 0, 0.5 * g, 0, 0};
  unsigned long long seed = 15;
  for (size_t k = 0; k < NFAR; k++)
    for (int rep = 0; rep < 6; rep++) {
      double e[3], r[6], U[6];
      random_unit(&seed, e);
      for (int p = 0; p < 3; p++) r[p] = 2.0 * fib_test_uniform(&seed) - 1.0;
      for (int p = 0; p < 3; p++) r[3 + p] = r[p] + far_s[k] * a * e[p];
      ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
      for (int i = 0; i < 2; i++) {
        const double *ri = r + 3 * i, *rj = r + 3 * (1 - i);
        double x[3] = {ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2]}, Uo[3], dU[3];
        faxen_fd(a, E0, x, Uo);
        dU[0] = U[3 * i] - g * ri[2];
        dU[1] = U[3 * i + 1];
        dU[2] = U[3 * i + 2];
        double d[3] = {dU[0] - Uo[0], dU[1] - Uo[1], dU[2] - Uo[2]};
        ck_assert_msg(norm3(d) <= 1e-8 * norm3(Uo),
                      "r/a=%g bead %d: rung dU (%.12g %.12g %.12g), oracle (%.12g %.12g %.12g)",
                      far_s[k], i, dU[0], dU[1], dU[2], Uo[0], Uo[1], Uo[2]);
      }
    }
  fib_mobility_free(m);
}
END_TEST

/* Oracle: the same in plane Poiseuille flow, where E0 differs between the two
 * beads (E0_xz = 2 vm (h - 2z)/h^2, doc/model.md section 2): bead i responds to
 * E0(r_j) of the bead whose stresslet it feels, not to its own, and v0 + Faxen
 * is 4 vm z(h - z)/h^2 - (4/3) vm a^2/h^2. */
START_TEST(test_rung_poiseuille_pair) {
  const fib_mobility_type *T = rung("rpy");
  const double a = A_BEAD, vm = 1.0, h = H_CHAN;
  fib_flow fl = poiseuille(vm);
  fib_mobility *m = fib_mobility_alloc(T, 2, 2, h, &fl);
  ck_assert(m != NULL);
  unsigned long long seed = 16;
  for (size_t k = 0; k < NFAR; k++)
    for (int rep = 0; rep < 4; rep++) {
      double e[3], r[6], U[6];
      random_unit(&seed, e);
      r[0] = 0.3;
      r[1] = -0.2;
      r[2] = 3.0 + 40.0 * fib_test_uniform(&seed);
      for (int p = 0; p < 3; p++) r[3 + p] = r[p] + far_s[k] * a * e[p];
      ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
      for (int i = 0; i < 2; i++) {
        const double *ri = r + 3 * i, *rj = r + 3 * (1 - i);
        double exz = 2.0 * vm * (h - 2.0 * rj[2]) / (h * h);
        double Ej[9] = {0, 0, exz, 0, 0, 0, exz, 0, 0};
        double x[3] = {ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2]}, Uo[3], dU[3];
        faxen_fd(a, Ej, x, Uo);
        double z = ri[2];
        dU[0] = U[3 * i] - (4.0 * vm * z * (h - z) / (h * h) - 4.0 / 3.0 * vm * a * a / (h * h));
        dU[1] = U[3 * i + 1];
        dU[2] = U[3 * i + 2];
        double d[3] = {dU[0] - Uo[0], dU[1] - Uo[1], dU[2] - Uo[2]};
        /* dU is ~1e-3 of v0 here: allow the rounding of the subtraction of v0 */
        ck_assert_msg(norm3(d) <= 1e-8 * norm3(Uo) + 1e-15,
                      "r/a=%g z=%g bead %d: rung dU (%.12g %.12g %.12g) oracle (%.12g %.12g %.12g)",
                      far_s[k], ri[2], i, dU[0], dU[1], dU[2], Uo[0], Uo[1], Uo[2]);
      }
    }
  fib_mobility_free(m);
}
END_TEST

/* ---- the overlap branch r < 2a ---- */

/* Oracle: doc/model.md section 4 -- both branches give alpha = -a/6,
 * beta = -5a/24 at r = 2a, and the scalars are continuous across it. */
START_TEST(test_branches_meet_at_contact) {
  const double a = A_BEAD, c = 2.0 * a;
  double al, be, alm, bem, alp, bep;
  fib_rpy_stresslet(c, a, &al, &be); /* r >= 2a branch */
  fib_ck_rel(al, -a / 6.0, 1e-15);
  fib_ck_rel(be, -5.0 * a / 24.0, 1e-15);
  fib_rpy_stresslet(nextafter(c, 0.0), a, &al, &be); /* r < 2a branch */
  fib_ck_rel(al, -a / 6.0, 1e-15);
  fib_ck_rel(be, -5.0 * a / 24.0, 1e-15);
  fib_rpy_stresslet(c * (1.0 - 1e-10), a, &alm, &bem);
  fib_rpy_stresslet(c * (1.0 + 1e-10), a, &alp, &bep);
  fib_ck_rel(alm, alp, 1e-9);
  fib_ck_rel(bem, bep, 1e-9);
}
END_TEST

/* Oracle: the closed form r < 2a of doc/model.md section 4,
 * alpha = (5r^2 - 12ar)/(24a), beta = -5r^2/(96a), and its vanishing as r -> 0
 * (linearly: alpha ~ -r/2): coincident beads exert no stresslet on each other. */
START_TEST(test_overlap_branch) {
  const double a = A_BEAD;
  const double s[] = {1e-12, 1e-6, 0.1, 0.5, 1.0, 1.5, 1.9, 1.999};
  for (size_t k = 0; k < sizeof s / sizeof *s; k++) {
    double r = s[k] * a, al, be;
    fib_rpy_stresslet(r, a, &al, &be);
    fib_ck_rel(al, (5.0 * r * r - 12.0 * a * r) / (24.0 * a), 1e-14);
    fib_ck_rel(be, -5.0 * r * r / (96.0 * a), 1e-14);
    ck_assert(fabs(al) <= 0.5 * r * (1.0 + 1e-12) && fabs(be) <= r);
  }
  double al, be;
  fib_rpy_stresslet(0.0, a, &al, &be);
  ck_assert(al == 0.0 && be == 0.0);
  /* the rung: two coincident beads in shear see v0 + Faxen only */
  const fib_mobility_type *T = rung("rpy");
  fib_flow fl = shear(0.9);
  fib_mobility *m = fib_mobility_alloc(T, 2, 0, H_CHAN, &fl);
  double r[6] = {0.1, 0.2, 1.3, 0.1, 0.2, 1.3}, U[6];
  ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
  for (int i = 0; i < 2; i++) {
    ck_assert(U[3 * i] == 0.9 * 1.3);
    ck_assert(U[3 * i + 1] == 0.0 && U[3 * i + 2] == 0.0);
  }
  fib_mobility_free(m);
}
END_TEST

/* ---- no strain, no coupling ---- */

/* Oracle: u' is linear in E, so E = 0 gives nothing, at every distance and in
 * either branch; and with no ambient flow the rpy ambient term is v0 + Faxen = 0. */
START_TEST(test_no_strain_no_coupling) {
  const double a = A_BEAD, Z[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  const double s[] = {0.0, 0.3, 1.0, 1.99, 2.0, 2.1, 3.0, 10.0, 1e4};
  unsigned long long seed = 17;
  for (size_t k = 0; k < sizeof s / sizeof *s; k++) {
    double e[3], al, be, dU[3];
    random_unit(&seed, e);
    fib_rpy_stresslet(s[k] * a, a, &al, &be);
    fib_rpy_stresslet_apply(al, be, e, Z, dU);
    ck_assert(dU[0] == 0.0 && dU[1] == 0.0 && dU[2] == 0.0);
  }
  const fib_mobility_type *T = rung("rpy");
  fib_flow none;
  memset(&none, 0, sizeof none);
  none.type = &fib_flow_none;
  const size_t n = 6;
  double r[18], U[18];
  for (size_t i = 0; i < n; i++) {
    r[3 * i] = 1.05 * (double)i;
    r[3 * i + 1] = 0.3 * fib_test_uniform(&seed);
    r[3 * i + 2] = 10.0 + 0.3 * fib_test_uniform(&seed);
  }
  fib_mobility *m = fib_mobility_alloc(T, n, 0, H_CHAN, &none);
  ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
  for (size_t i = 0; i < 3 * n; i++) ck_assert(U[i] == 0.0);
  fib_mobility_free(m);
}
END_TEST

/* ---- sign and physics ---- */

/* Oracle: doc/model.md section 4 / doc/hydrodynamics.md section 6 -- two beads
 * along x at r = 2.1a in shear gamma > 0: E0.x^ = E_xz z^ and x^.E0.x^ = 0, so
 * dU = alpha E_xz z^ with alpha = -8a^5/(3r^4): the bead at larger x moves down
 * by 0.137 a E_xz, its partner up.  That is the sense of the vorticity
 * omega0 = gamma y^ (a rod spins like Omega = omega0/2, Jeffery 1922): the pair
 * rotates with Omega_y = -(U_z(right) - U_z(left))/dx > 0. */
START_TEST(test_sign_shear_pair) {
  const fib_mobility_type *T = rung("rpy");
  const double a = A_BEAD, g = 0.25, exz = 0.5 * g, dx = 2.1 * a;
  fib_flow fl = shear(g);
  fib_mobility *m = fib_mobility_alloc(T, 2, 0, H_CHAN, &fl);
  double r[6] = {-0.4, 0.0, 3.0, -0.4 + dx, 0.0, 3.0}, U[6];
  ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
  double uz_right = U[5], uz_left = U[2];
  ck_assert(uz_right < 0.0 && uz_left > 0.0);
  fib_ck_rel(uz_right / (a * exz), -8.0 / (3.0 * pow(2.1, 4)), 1e-13);
  ck_assert(fabs(uz_right / (a * exz) + 0.137) < 5e-4); /* the quoted 0.137 */
  fib_ck_rel(uz_left, -uz_right, 1e-15);
  /* x velocities: v0 only (r^.E.r^ = 0 and E.r^ has no x part); y: none */
  ck_assert(U[0] == g * 3.0 && U[3] == g * 3.0);
  ck_assert(U[1] == 0.0 && U[4] == 0.0);
  double w[3];
  fib_flow_vorticity(&fl, r, w);
  double Omega_y = -(uz_right - uz_left) / dx;
  ck_assert(w[1] > 0.0 && Omega_y > 0.0);
  fib_mobility_free(m);
}
END_TEST

/* Oracle: doc/model.md section 3 -- a straight fiber aligned with Poiseuille flow
 * (zero elastic forces) is a fixed point of every force-only model: under free
 * all z-velocities are exactly 0.  Under rpy the stresslet coupling gives its
 * ends opposite z-velocities (mirror symmetry x -> -x of the fiber), the end at
 * larger x moving down where E0_xz > 0 (z0 < h/2): U_z = -E0_xz sum_k
 * 8a^5/(3 (k l0)^4), k = 1..N-1, as all neighbours lie on one side. */
START_TEST(test_aligned_fiber_poiseuille) {
  enum { N = 20 };
  const double a = A_BEAD, l0 = 1.05, z0 = 10.0, vm = 1.0, h = H_CHAN;
  double r[3 * N], F[3 * N], U[3 * N];
  for (int i = 0; i < N; i++) {
    r[3 * i] = ((double)i - 0.5 * (N - 1)) * l0;
    r[3 * i + 1] = 0.0;
    r[3 * i + 2] = z0;
  }
  memset(F, 0, sizeof F);
  fib_flow fl = poiseuille(vm);
  const double exz = 2.0 * vm * (h - 2.0 * z0) / (h * h);

  fib_mobility *m = fib_mobility_alloc(rung("free"), N, 2, h, &fl);
  ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
  for (int i = 0; i < N; i++) {
    ck_assert_msg(U[3 * i + 2] == 0.0, "free: bead %d U_z = %.17g", i, U[3 * i + 2]);
    ck_assert(U[3 * i] == U[0]); /* pure translation */
  }
  fib_mobility_free(m);

  m = fib_mobility_alloc(rung("rpy"), N, 2, h, &fl);
  ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
  double uz_first = U[2], uz_last = U[3 * (N - 1) + 2];
  ck_assert(exz > 0.0);
  ck_assert_msg(uz_last < 0.0 && uz_first > 0.0, "ends: %.6g %.6g", uz_first, uz_last);
  fib_ck_rel(uz_first, -uz_last, 1e-13);
  double sum = 0.0;
  for (int k = 1; k < N; k++) sum += 8.0 * pow(a, 5) / (3.0 * pow(k * l0, 4));
  fib_ck_rel(uz_last, -exz * sum, 1e-12);
  /* the whole profile is odd about the middle: the fiber starts to rotate */
  for (int i = 0; i < N; i++) {
    fib_ck_rel(U[3 * i + 2], -U[3 * (N - 1 - i) + 2], 1e-12);
    ck_assert(U[3 * i + 1] == 0.0);
  }
  fib_mobility_free(m);
}
END_TEST

static Suite *rpy_suite(void) {
  Suite *s = suite_create("rpy");
  TCase *to = tcase_create("oracle");
  tcase_add_test(to, test_disturbance_no_slip);
  tcase_add_test(to, test_oracles_agree);
  suite_add_tcase(s, to);
  TCase *tk = tcase_create("stresslet");
  tcase_add_test(tk, test_kernel_vs_faxen);
  tcase_add_test(tk, test_kernel_not_bare_disturbance);
  tcase_add_test(tk, test_rung_shear_pair);
  tcase_add_test(tk, test_rung_poiseuille_pair);
  tcase_add_test(tk, test_branches_meet_at_contact);
  tcase_add_test(tk, test_overlap_branch);
  tcase_add_test(tk, test_no_strain_no_coupling);
  suite_add_tcase(s, tk);
  TCase *tp = tcase_create("physics");
  tcase_add_test(tp, test_sign_shear_pair);
  tcase_add_test(tp, test_aligned_fiber_poiseuille);
  suite_add_tcase(s, tp);
  return s;
}

FIB_CHECK_MAIN(rpy_suite)
