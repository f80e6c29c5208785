/* mobility_free.c -- the `free` rung: free draining, no hydrodynamic interaction.
 *   U_i = v0(r_i) + (a^2/6) lap v0(r_i) + mu0 F_i,   mu0 = 1/(6 pi eta a) = 1/3
 * (doc/model.md section 3; doc/hydrodynamics.md section 6.1).  The cheapest rung and
 * the baseline of the ladder: without pair terms a straight aligned fiber never
 * starts to tumble. */
#include <string.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "mobility_internal.h"

/* mu0 in seed units: 1/(6 pi eta a) with eta = 1/pi, a = 1/2. */
static double mu0(const fib_mobility *m) { return 1.0 / (6.0 * m->a); }

static int free_apply(const fib_mobility *m, const double *r, const double *F, double *U) {
  (void)r;
  double mu = mu0(m);
  for (size_t i = 0; i < 3 * m->n; i++) U[i] = mu * F[i];
  return FIB_SUCCESS;
}

static int free_ambient(const fib_mobility *m, const double *r, double *U) {
  fib_mobility_faxen(m, r, U);
  return FIB_SUCCESS;
}

static int free_assemble(const fib_mobility *m, const double *r, double *M) {
  (void)r;
  size_t d = 3 * m->n;
  memset(M, 0, d * d * sizeof *M);
  for (size_t i = 0; i < d; i++) M[i * d + i] = mu0(m);
  return FIB_SUCCESS;
}

const fib_mobility_type fib_mobility_free_draining = {
    .name = "free",
    .description = "free draining: U = v0 + Faxen + F/(6 pi eta a); no interactions",
    .reference = "Kim & Karrila, Microhydrodynamics (1991), ch. 3 (Faxen laws)",
    .caps = FIB_MOB_DENSE,
    .work_size = NULL,
    .accepts = NULL,
    .apply = free_apply,
    .ambient = free_ambient,
    .assemble = free_assemble,
};
