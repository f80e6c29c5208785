/* flow.c -- ambient flows (fib_flow.h, doc/model.md section 2).
 *
 * Every flow here is unidirectional, v0 = v0_x(z) x^, so the only non-zero
 * gradient entry is grad[0*3 + 2] = d v0_x / dz and the Laplacian is
 * d^2 v0_x / dz^2 x^.  The helpers below fill that shape once.
 */
#include <stddef.h>
#include <string.h>
#include "fib_flow.h"

/* Write a unidirectional flow v0 = vx x^ with d vx/dz = dvx and
 * d^2 vx/dz^2 = d2vx into whichever outputs are requested. */
static void put_unidirectional(double vx, double dvx, double d2vx, double v[3],
                               double grad[9], double lap[3]) {
  if (v) {
    v[0] = vx;
    v[1] = v[2] = 0.0;
  }
  if (grad) {
    for (int i = 0; i < 9; i++) grad[i] = 0.0;
    grad[0 * 3 + 2] = dvx;
  }
  if (lap) {
    lap[0] = d2vx;
    lap[1] = lap[2] = 0.0;
  }
}

static void eval_none(const fib_flow *f, const double r[3], double v[3], double grad[9],
                      double lap[3]) {
  (void)f; (void)r;
  put_unidirectional(0.0, 0.0, 0.0, v, grad, lap);
}

/* Simple shear v0 = gamma z x^ (doc/model.md section 2). */
static void eval_shear(const fib_flow *f, const double r[3], double v[3], double grad[9],
                       double lap[3]) {
  const double g = f->shear_rate;
  put_unidirectional(g * r[2], g, 0.0, v, grad, lap);
}

/* Plane Poiseuille v0 = 4 v_m z (h - z)/h^2 x^, so d v0_x/dz = 4 v_m (h - 2z)/h^2
 * and Laplacian -8 v_m/h^2 x^ (doc/model.md section 2). */
static void eval_poiseuille(const fib_flow *f, const double r[3], double v[3], double grad[9],
                            double lap[3]) {
  const double z = r[2], h = f->h, c = 4.0 * f->vm / (h * h);
  put_unidirectional(c * z * (h - z), c * (h - 2.0 * z), -2.0 * c, v, grad, lap);
}

const fib_flow_type fib_flow_none = {
    .name = "none",
    .description = "no ambient flow, v0 = 0",
    .eval = eval_none,
};

const fib_flow_type fib_flow_shear = {
    .name = "shear",
    .description = "simple shear v0 = shear_rate z x^ (Couette between two walls)",
    .eval = eval_shear,
};

const fib_flow_type fib_flow_poiseuille = {
    .name = "poiseuille",
    .description = "plane Poiseuille v0 = 4 vm z (h - z) / h^2 x^, walls at z = 0 and h",
    .eval = eval_poiseuille,
};

const fib_flow_type *const fib_flow_types[] = {&fib_flow_none, &fib_flow_shear,
                                               &fib_flow_poiseuille, NULL};

const fib_flow_type *fib_flow_lookup(const char *name) {
  if (!name) return NULL;
  for (size_t i = 0; fib_flow_types[i]; i++)
    if (strcmp(fib_flow_types[i]->name, name) == 0) return fib_flow_types[i];
  return NULL;
}

void fib_flow_eval(const fib_flow *f, const double r[3], double v[3], double grad[9],
                   double lap[3]) {
  /* A flow without a type is treated as no flow rather than dereferencing NULL. */
  const fib_flow_type *t = (f && f->type) ? f->type : &fib_flow_none;
  t->eval(f, r, v, grad, lap);
}

void fib_flow_strain(const fib_flow *f, const double r[3], double E[9]) {
  double g[9];
  fib_flow_eval(f, r, NULL, g, NULL);
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) E[3 * a + b] = 0.5 * (g[3 * a + b] + g[3 * b + a]);
}

void fib_flow_vorticity(const fib_flow *f, const double r[3], double w[3]) {
  /* omega_a = eps_abc d v_c / d x_b with grad[3c + b] = d v_c / d x_b. */
  double g[9];
  fib_flow_eval(f, r, NULL, g, NULL);
  w[0] = g[3 * 2 + 1] - g[3 * 1 + 2];
  w[1] = g[3 * 0 + 2] - g[3 * 2 + 0];
  w[2] = g[3 * 1 + 0] - g[3 * 0 + 1];
}
