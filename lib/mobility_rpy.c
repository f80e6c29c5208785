/* mobility_rpy.c -- the `rpy` rung: unbounded Rotne-Prager-Yamakawa mobility with
 * overlap regularisation plus the bead-stresslet coupling of torque-free beads.
 *   U_i = v0(r_i) + (a^2/6) lap v0(r_i) + mu0 F_i
 *         + sum_{j != i} [ M^RPY(r_i - r_j) F_j + dU^S(r_i - r_j; E0(r_j)) ]
 * Kernels and references in rpy_kernels.h (Rotne & Prager 1969; Wajnryb et al.
 * 2013; doc/model.md section 4).  Walls are ignored hydrodynamically (they still
 * bound the channel): the crude, cheap end of the wall trade (doc/model.md 3).
 *
 * Both pair terms are evaluated once per unordered pair: the mobility block is
 * even in r (M_ij = M_ji) and the stresslet kernel is odd in r^. */
#include <math.h>
#include <string.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "mobility_internal.h"
#include "pair_dispatch.h"
#include "rpy_kernels.h"

static double mu0(const fib_mobility *m) { return 1.0 / (6.0 * m->a); }

/* Unit vector and distance of d = r_i - r_j; n = 0 for coincident centres (where
 * every kernel's r^ part has a vanishing coefficient). */
static double pair_geometry(const double *ri, const double *rj, double n[3]) {
  double d[3] = {ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2]};
  double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  double inv = r > 0.0 ? 1.0 / r : 0.0;
  for (int p = 0; p < 3; p++) n[p] = d[p] * inv;
  return r;
}

/* U = M^RPY F through the fused pass (lib/pair_kernels.h) on the workspace's
 * structure-of-arrays copy. */
static int rpy_apply(const fib_mobility *m, const double *r, const double *F, double *U) {
  size_t n = m->n;
  double mu = mu0(m);
  fib_soa v = fib_soa_view((double *)m->work + 9 * n, n, NULL);
  double *x = (double *)v.x, *y = (double *)v.y, *z = (double *)v.z;
  double *fx = (double *)v.fx, *fy = (double *)v.fy, *fz = (double *)v.fz;
  for (size_t i = 0; i < n; i++) {
    x[i] = r[3 * i];
    y[i] = r[3 * i + 1];
    z[i] = r[3 * i + 2];
    fx[i] = F[3 * i];
    fy[i] = F[3 * i + 1];
    fz[i] = F[3 * i + 2];
  }
  fib_pair_mf(m, &v, 0);
  for (size_t i = 0; i < n; i++) {
    U[3 * i] = mu * v.ux[i];
    U[3 * i + 1] = mu * v.uy[i];
    U[3 * i + 2] = mu * v.uz[i];
  }
  return FIB_SUCCESS;
}

/* Workspace: the ambient strain E0(r_j) of every bead (9n doubles), then the
 * structure-of-arrays block of the fused passes. */
static size_t rpy_work_size(size_t n) { return (9 * n + FIB_SOA_DOUBLES(n)) * sizeof(double); }

static int rpy_ambient(const fib_mobility *m, const double *r, double *U) {
  double *E = m->work;
  fib_mobility_faxen(m, r, U);
  if (m->flow.type == &fib_flow_none) return FIB_SUCCESS; /* no strain anywhere */
  size_t n = m->n;
  int xz_only = 1; /* the strain of every unidirectional flow v0_x(z) */
  for (size_t i = 0; i < n; i++) {
    fib_flow_strain(&m->flow, r + 3 * i, E + 9 * i);
    xz_only &= fib_strain_is_xz(E + 9 * i);
  }
  if (!xz_only) {
    fib_rpy_stresslet_pairs(m, r, E, U);
    return FIB_SUCCESS;
  }
  double *exz;
  fib_soa v = fib_soa_view(E + 9 * n, n, &exz);
  double *x = (double *)v.x, *y = (double *)v.y, *z = (double *)v.z;
  for (size_t i = 0; i < n; i++) {
    x[i] = r[3 * i];
    y[i] = r[3 * i + 1];
    z[i] = r[3 * i + 2];
    exz[i] = E[9 * i + 2];
  }
  fib_pair_stresslet_xz(m, &v, exz, 0);
  for (size_t i = 0; i < n; i++) {
    U[3 * i] += v.ux[i];
    U[3 * i + 1] += v.uy[i];
    U[3 * i + 2] += v.uz[i];
  }
  return FIB_SUCCESS;
}

void fib_rpy_stresslet_pairs(const fib_mobility *m, const double *r, const double *E, double *U) {
  size_t n = m->n;
  for (size_t i = 0; i < n; i++) {
    for (size_t j = i + 1; j < n; j++) {
      double e[3], al, be, dUi[3], dUj[3];
      double rij = pair_geometry(r + 3 * i, r + 3 * j, e);
      fib_rpy_stresslet(rij, m->a, &al, &be);
      fib_rpy_stresslet_apply(al, be, e, E + 9 * j, dUi); /* on i from j's stresslet */
      fib_rpy_stresslet_apply(al, be, e, E + 9 * i, dUj); /* on j from i's: kernel odd in e */
      for (int p = 0; p < 3; p++) {
        U[3 * i + p] += dUi[p];
        U[3 * j + p] -= dUj[p];
      }
    }
  }
}

/* The dense M^RPY through the fused assembly pass (pair_dispatch.h). */
int fib_rpy_assemble(const fib_mobility *m, const double *r, double *M) {
  size_t n = m->n;
  fib_soa v = fib_soa_view((double *)m->work + 9 * n, n, NULL);
  double *x = (double *)v.x, *y = (double *)v.y, *z = (double *)v.z;
  for (size_t i = 0; i < n; i++) {
    x[i] = r[3 * i];
    y[i] = r[3 * i + 1];
    z[i] = r[3 * i + 2];
  }
  fib_pair_dense(m, &v, NULL, mu0(m), 0, M);
  return FIB_SUCCESS;
}

const fib_mobility_type fib_mobility_rpy = {
    .name = "rpy",
    .description = "unbounded RPY (overlap-regularised) + bead-stresslet coupling + Faxen",
    .reference = "Rotne & Prager, J. Chem. Phys. 50, 4831 (1969); Wajnryb, Mizerski, Zuk & "
                 "Szymczak, J. Fluid Mech. 731, R3 (2013)",
    .caps = FIB_MOB_PAIR | FIB_MOB_STRESSLET | FIB_MOB_DENSE,
    .work_size = rpy_work_size,
    .accepts = NULL,
    .apply = rpy_apply,
    .ambient = rpy_ambient,
    .assemble = fib_rpy_assemble,
};
