/* check_flow.c -- ambient flows (fib_flow.h).
 *
 * Oracles: the closed forms of doc/model.md section 2 at sample points, and, for
 * every registered flow, central finite differences of the velocity itself for
 * the gradient, the Laplacian and the vorticity (independent of the analytic
 * derivatives the flow types return).
 */
#include <string.h>
#include "fibtest.h"
#include "fib_flow.h"

static size_t n_types(void) {
  size_t n = 0;
  while (fib_flow_types[n]) n++;
  return n;
}

/* A flow instance of type t with generic (non-unit) amplitudes. */
static fib_flow make_flow(const fib_flow_type *t) {
  fib_flow f;
  f.type = t;
  f.vm = 1.3;
  f.shear_rate = 0.7;
  f.h = 50.0;
  return f;
}

static void rand_point(unsigned long long *s, double h, double r[3]) {
  r[0] = 20.0 * fib_test_uniform(s) - 10.0;
  r[1] = 20.0 * fib_test_uniform(s) - 10.0;
  r[2] = h * fib_test_uniform(s);
}

static double vx_at(const fib_flow *f, double x, double y, double z) {
  double r[3] = {x, y, z}, v[3];
  fib_flow_eval(f, r, v, NULL, NULL);
  return v[0];
}

/* Velocities against the formulas of doc/model.md section 2. */
START_TEST(test_velocity_formulas) {
  fib_flow none = make_flow(&fib_flow_none), sh = make_flow(&fib_flow_shear),
           po = make_flow(&fib_flow_poiseuille);
  const double pts[][3] = {{0, 0, 0}, {1.5, -2, 3.25}, {-7, 4, 25}, {3, 3, 49.5}, {0, 0, 50}};
  for (size_t k = 0; k < sizeof pts / sizeof *pts; k++) {
    const double *r = pts[k];
    double v[3];
    fib_flow_eval(&none, r, v, NULL, NULL);
    ck_assert(v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0);
    fib_flow_eval(&sh, r, v, NULL, NULL);
    fib_ck_rel(v[0], 0.7 * r[2], 1e-15);
    ck_assert(v[1] == 0.0 && v[2] == 0.0);
    fib_flow_eval(&po, r, v, NULL, NULL);
    ck_assert_msg(fabs(v[0] - 4.0 * 1.3 * r[2] * (50.0 - r[2]) / 2500.0) <= 1e-15,
                  "z = %g: v_x %.17g", r[2], v[0]);
    ck_assert(v[1] == 0.0 && v[2] == 0.0);
  }
}
END_TEST

/* Poiseuille: no slip at both walls, maximum v_m at the midplane only. */
START_TEST(test_poiseuille_profile) {
  fib_flow po = make_flow(&fib_flow_poiseuille);
  ck_assert(fabs(vx_at(&po, 1, 2, 0.0)) <= 1e-15);
  ck_assert(fabs(vx_at(&po, 1, 2, 50.0)) <= 1e-15);
  fib_ck_rel(vx_at(&po, -3, 5, 25.0), 1.3, 1e-15);
  ck_assert(vx_at(&po, 0, 0, 24.9) < 1.3 && vx_at(&po, 0, 0, 25.1) < 1.3);
  /* at the midplane the profile is flat: zero shear, hence zero strain */
  double r[3] = {0, 0, 25.0}, E[9], w[3];
  fib_flow_strain(&po, r, E);
  for (int i = 0; i < 9; i++) ck_assert(fabs(E[i]) <= 1e-16);
  fib_flow_vorticity(&po, r, w);
  ck_assert(fabs(w[1]) <= 1e-16);
}
END_TEST

/* Poiseuille rate of strain E0_xz = E0_zx = 2 v_m (h - 2z)/h^2, vorticity
 * omega0 = 4 v_m (h - 2z)/h^2 y^, Laplacian -8 v_m/h^2 x^ (doc/model.md sec. 2). */
START_TEST(test_poiseuille_derivatives) {
  fib_flow po = make_flow(&fib_flow_poiseuille);
  const double zs[] = {0.0, 0.5, 7.0, 25.0, 40.0, 50.0};
  for (size_t k = 0; k < sizeof zs / sizeof *zs; k++) {
    double r[3] = {2.0, -1.0, zs[k]}, E[9], w[3], lap[3];
    double s = 2.0 * 1.3 * (50.0 - 2.0 * zs[k]) / 2500.0;
    fib_flow_strain(&po, r, E);
    for (int i = 0; i < 9; i++) {
      double want = (i == 2 || i == 6) ? s : 0.0;
      ck_assert_msg(fabs(E[i] - want) <= 1e-16, "z %g E[%d] = %.17g, want %.17g", zs[k], i, E[i],
                    want);
    }
    fib_flow_vorticity(&po, r, w);
    ck_assert(fabs(w[0]) == 0.0 && fabs(w[2]) == 0.0);
    ck_assert(fabs(w[1] - 2.0 * s) <= 1e-16);
    fib_flow_eval(&po, r, NULL, NULL, lap);
    fib_ck_rel(lap[0], -8.0 * 1.3 / 2500.0, 1e-15);
    ck_assert(lap[1] == 0.0 && lap[2] == 0.0);
  }
}
END_TEST

/* Every flow: the gradient equals central differences of the velocity
 * (step 1e-4; exact for these polynomials up to round-off ~eps |v| / step). */
START_TEST(test_gradient_fd) {
  fib_flow f = make_flow(fib_flow_types[_i]);
  unsigned long long s = 31 + (unsigned long long)_i;
  const double hs = 1e-4;
  for (int rep = 0; rep < 20; rep++) {
    double r[3], v[3], G[9], Gfd[9], vmax = 0.0;
    rand_point(&s, f.h, r);
    fib_flow_eval(&f, r, v, G, NULL);
    for (int b = 0; b < 3; b++) {
      double rp[3], rm[3], vp[3], vm[3];
      memcpy(rp, r, sizeof rp);
      memcpy(rm, r, sizeof rm);
      rp[b] += hs;
      rm[b] -= hs;
      fib_flow_eval(&f, rp, vp, NULL, NULL);
      fib_flow_eval(&f, rm, vm, NULL, NULL);
      for (int a = 0; a < 3; a++) {
        Gfd[3 * a + b] = (vp[a] - vm[a]) / (2.0 * hs);
        vmax = fmax(vmax, fmax(fabs(vp[a]), fabs(vm[a])));
      }
    }
    for (int i = 0; i < 9; i++)
      ck_assert_msg(fabs(G[i] - Gfd[i]) <= 1e-7 * fabs(Gfd[i]) + 16 * 2.2e-16 * vmax / hs,
                    "%s at z=%g: grad[%d] = %.17g, fd %.17g", f.type->name, r[2], i, G[i],
                    Gfd[i]);
  }
}
END_TEST

/* Every flow: the Laplacian equals the sum of central second differences of the
 * velocity (step 0.01; round-off ~eps |v| / step^2), and the vorticity equals
 * the curl of the finite-difference gradient. */
START_TEST(test_laplacian_vorticity_fd) {
  fib_flow f = make_flow(fib_flow_types[_i]);
  unsigned long long s = 77 + (unsigned long long)_i;
  const double hs = 1e-2;
  for (int rep = 0; rep < 20; rep++) {
    double r[3], v0[3], lap[3], lfd[3] = {0, 0, 0}, G[9], w[3], vmax = 0.0;
    rand_point(&s, f.h, r);
    fib_flow_eval(&f, r, v0, G, lap);
    for (int b = 0; b < 3; b++) {
      double rp[3], rm[3], vp[3], vm[3];
      memcpy(rp, r, sizeof rp);
      memcpy(rm, r, sizeof rm);
      rp[b] += hs;
      rm[b] -= hs;
      fib_flow_eval(&f, rp, vp, NULL, NULL);
      fib_flow_eval(&f, rm, vm, NULL, NULL);
      for (int a = 0; a < 3; a++) {
        lfd[a] += (vp[a] - 2.0 * v0[a] + vm[a]) / (hs * hs);
        vmax = fmax(vmax, fmax(fabs(vp[a]), fabs(vm[a])));
      }
    }
    for (int a = 0; a < 3; a++)
      ck_assert_msg(fabs(lap[a] - lfd[a]) <= 1e-6 * fabs(lfd[a]) + 64 * 2.2e-16 * vmax / (hs * hs),
                    "%s at z=%g: lap[%d] = %.17g, fd %.17g", f.type->name, r[2], a, lap[a], lfd[a]);
    /* curl from the gradient just checked against finite differences */
    fib_flow_vorticity(&f, r, w);
    ck_assert(w[0] == G[7] - G[5]);
    ck_assert(w[1] == G[2] - G[6]);
    ck_assert(w[2] == G[3] - G[1]);
  }
}
END_TEST

/* Every flow: the rate of strain is the symmetric part of the gradient,
 * symmetric and traceless (incompressible flows). */
START_TEST(test_strain) {
  fib_flow f = make_flow(fib_flow_types[_i]);
  unsigned long long s = 5 + (unsigned long long)_i;
  for (int rep = 0; rep < 10; rep++) {
    double r[3], G[9], E[9];
    rand_point(&s, f.h, r);
    fib_flow_eval(&f, r, NULL, G, NULL);
    fib_flow_strain(&f, r, E);
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++) {
        ck_assert(E[3 * a + b] == E[3 * b + a]);
        ck_assert(fabs(E[3 * a + b] - 0.5 * (G[3 * a + b] + G[3 * b + a])) <= 1e-16);
      }
    ck_assert(fabs(E[0] + E[4] + E[8]) <= 1e-16);
    ck_assert(fabs(G[0] + G[4] + G[8]) <= 1e-16); /* div v0 = 0 */
  }
}
END_TEST

/* Every flow: any output may be NULL, and what is returned does not depend on
 * which others were requested. */
START_TEST(test_null_outputs) {
  fib_flow f = make_flow(fib_flow_types[_i]);
  const double r[3] = {1.0, 2.0, 13.0};
  double v[3], G[9], L[3], v2[3], G2[9], L2[3];
  fib_flow_eval(&f, r, v, G, L);
  fib_flow_eval(&f, r, NULL, NULL, NULL);
  fib_flow_eval(&f, r, v2, NULL, NULL);
  fib_flow_eval(&f, r, NULL, G2, NULL);
  fib_flow_eval(&f, r, NULL, NULL, L2);
  ck_assert(memcmp(v, v2, sizeof v) == 0);
  ck_assert(memcmp(G, G2, sizeof G) == 0);
  ck_assert(memcmp(L, L2, sizeof L) == 0);
  /* the type's own eval is what fib_flow_eval dispatches to */
  f.type->eval(&f, r, v2, G2, L2);
  ck_assert(memcmp(v, v2, sizeof v) == 0 && memcmp(G, G2, sizeof G) == 0);
}
END_TEST

/* Registry: NULL-terminated, the three documented names, each found by name,
 * unknown names and NULL give NULL. */
START_TEST(test_registry) {
  ck_assert_uint_eq(n_types(), 3);
  ck_assert_ptr_eq(fib_flow_lookup("none"), &fib_flow_none);
  ck_assert_ptr_eq(fib_flow_lookup("shear"), &fib_flow_shear);
  ck_assert_ptr_eq(fib_flow_lookup("poiseuille"), &fib_flow_poiseuille);
  for (size_t i = 0; fib_flow_types[i]; i++) {
    ck_assert_ptr_eq(fib_flow_lookup(fib_flow_types[i]->name), fib_flow_types[i]);
    ck_assert(fib_flow_types[i]->description && fib_flow_types[i]->description[0]);
    ck_assert(fib_flow_types[i]->eval != NULL);
  }
  ck_assert_ptr_null(fib_flow_lookup("swirl"));
  ck_assert_ptr_null(fib_flow_lookup("Poiseuille"));
  ck_assert_ptr_null(fib_flow_lookup(""));
  ck_assert_ptr_null(fib_flow_lookup(NULL));
}
END_TEST

static Suite *flow_suite(void) {
  Suite *s = suite_create("flow");
  TCase *tc = tcase_create("formulas");
  tcase_add_test(tc, test_velocity_formulas);
  tcase_add_test(tc, test_poiseuille_profile);
  tcase_add_test(tc, test_poiseuille_derivatives);
  tcase_add_test(tc, test_registry);
  suite_add_tcase(s, tc);
  TCase *tt = tcase_create("every-type");
  int nt = (int)n_types();
  tcase_add_loop_test(tt, test_gradient_fd, 0, nt);
  tcase_add_loop_test(tt, test_laplacian_vorticity_fd, 0, nt);
  tcase_add_loop_test(tt, test_strain, 0, nt);
  tcase_add_loop_test(tt, test_null_outputs, 0, nt);
  suite_add_tcase(s, tt);
  return s;
}

FIB_CHECK_MAIN(flow_suite)
