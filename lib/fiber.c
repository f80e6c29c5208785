/* fiber.c -- elastic energy, forces and force Jacobian of a bead-spring fiber
 * (fib_fiber.h).
 *
 * Stretching is Hooke's law per bond, bending the Gauger & Stark (PRE 74,
 * 021907, 2006) discretisation E_b = (A/l0) sum (1 - t^_i . t^_{i+1}) as in
 * Slowicka et al. (J. Chem. Phys. 136, 044904, 2012, Sec. II.B; doc/model.md
 * section 1).  The seed prints a closed form of
 * the bending force; we do not transcribe it but differentiate the cosine
 * c = u^.w^ of each bond pair (u = t_i, w = t_{i+1}) directly:
 *   dc/du = g_u = (w^ - c u^)/|u|,   dc/dw = g_w = (u^ - c w^)/|w|,
 * and, for the Jacobian, its second derivatives
 *   H_uu = -(u^ g_u^T + g_u u^T)/|u| - c (I - u^u^T)/|u|^2   (H_ww alike),
 *   H_uw = (I - u^u^T - w^w^T + c u^w^T) / (|u||w|),          H_wu = H_uw^T.
 * Everything is mapped to bead coordinates through u = r_i - r_{i-1},
 * w = r_{i+1} - r_i.  Because E depends on bond vectors only and is rotation
 * invariant, sum F = 0 and sum r x F = 0 hold to round-off (checked in tests).
 */
#include <math.h>
#include <string.h>
#include "fib_fiber.h"
#include "fib_status.h"

/* Bond i (0-based bead index i >= 1): t = r_i - r_{i-1}, its length and unit
 * vector.  Returns 0, or -1 when the length is zero or not finite (t^ is then
 * undefined and every derivative of E would be). */
static int bond(const double *r, size_t i, double t[3], double *l, double th[3]) {
  for (int c = 0; c < 3; c++) t[c] = r[3 * i + c] - r[3 * (i - 1) + c];
  *l = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  if (!(*l > 0.0) || !isfinite(*l)) return -1;
  for (int c = 0; c < 3; c++) th[c] = t[c] / *l;
  return 0;
}

static double dot3(const double *a, const double *b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

double fib_fiber_stretch_energy(const fib_fiber *f, const double *r) {
  double E = 0.0;
  for (size_t i = 1; i < f->n; i++) {
    double d[3];
    for (int c = 0; c < 3; c++) d[c] = r[3 * i + c] - r[3 * (i - 1) + c];
    double dl = sqrt(dot3(d, d)) - f->l0;
    E += dl * dl;
  }
  return 0.5 * f->k * E;
}

double fib_fiber_bend_energy(const fib_fiber *f, const double *r) {
  /* Summed as |t^_{i+1} - t^_i|^2 / 2, the seed's first form of the same sum
   * (Slowicka et al. 2012 Sec. II.B): equal to 1 - t^_i.t^_{i+1} for unit vectors but
   * free of the cancellation of 1 - cos theta for nearly straight fibers.
   * A zero-length bond makes t^ undefined and the energy NaN (0/0), which the
   * caller sees; fib_fiber_forces reports it as FIB_ENONFINITE. */
  double E = 0.0;
  for (size_t i = 1; i + 1 < f->n; i++) {
    double u[3], w[3], d[3];
    for (int c = 0; c < 3; c++) {
      u[c] = r[3 * i + c] - r[3 * (i - 1) + c];
      w[c] = r[3 * (i + 1) + c] - r[3 * i + c];
    }
    double lu = sqrt(dot3(u, u)), lw = sqrt(dot3(w, w));
    for (int c = 0; c < 3; c++) d[c] = w[c] / lw - u[c] / lu;
    E += 0.5 * dot3(d, d);
  }
  return f->A_bend / f->l0 * E;
}

double fib_fiber_energy(const fib_fiber *f, const double *r) {
  return fib_fiber_stretch_energy(f, r) + fib_fiber_bend_energy(f, r);
}

int fib_fiber_forces(const fib_fiber *f, const double *r, double *F) {
  const size_t n = f->n;
  const double Ab = f->A_bend / f->l0; /* prefactor of the cosine sum */
  double lu = 0.0, uh[3] = {0.0, 0.0, 0.0}; /* previous bond u (beads i-2 -> i-1) */
  memset(F, 0, 3 * n * sizeof *F);
  for (size_t i = 1; i < n; i++) {
    double tw[3], lw, wh[3]; /* current bond w (beads i-1 -> i, 0-based) */
    if (bond(r, i, tw, &lw, wh) != 0) {
      memset(F, 0, 3 * n * sizeof *F);
      return fib_error_raise(FIB_ENONFINITE, NULL, 0,
                             "fiber bond %zu-%zu has zero or non-finite length", i - 1, i);
    }
    /* Stretching: F_i = -k (l - l0) t^, F_{i-1} = +k (l - l0) t^. */
    double fs = f->k * (lw - f->l0);
    for (int c = 0; c < 3; c++) {
      F[3 * i + c] -= fs * wh[c];
      F[3 * (i - 1) + c] += fs * wh[c];
    }
    /* Bending term of the bond pair (u, w) around bead i-1:
     * F = (A/l0) grad c, giving -g_u on i-2, g_u - g_w on i-1, g_w on i. */
    if (i >= 2 && Ab != 0.0) {
      double cth = dot3(uh, wh);
      for (int c = 0; c < 3; c++) {
        double gu = (wh[c] - cth * uh[c]) / lu;
        double gw = (uh[c] - cth * wh[c]) / lw;
        F[3 * (i - 2) + c] -= Ab * gu;
        F[3 * (i - 1) + c] += Ab * (gu - gw);
        F[3 * i + c] += Ab * gw;
      }
    }
    memcpy(uh, wh, sizeof uh);
    lu = lw;
  }
  return FIB_SUCCESS;
}

/* J[(3i+a) ld + 3j+b] += s M[3a+b] for the bead pair (i, j). */
static void add_block(double *J, size_t ld, size_t i, size_t j, double s,
                      const double M[9]) {
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) J[(3 * i + a) * ld + 3 * j + b] += s * M[3 * a + b];
}

int fib_fiber_jacobian(const fib_fiber *f, const double *r, double *J, size_t ld) {
  const size_t n = f->n;
  const double Ab = f->A_bend / f->l0;
  double lu = 0.0, uh[3] = {0.0, 0.0, 0.0};
  for (size_t a = 0; a < 3 * n; a++) memset(J + a * ld, 0, 3 * n * sizeof *J);
  for (size_t i = 1; i < n; i++) {
    double tw[3], lw, wh[3];
    if (bond(r, i, tw, &lw, wh) != 0) {
      for (size_t a = 0; a < 3 * n; a++) memset(J + a * ld, 0, 3 * n * sizeof *J);
      return fib_error_raise(FIB_ENONFINITE, NULL, 0,
                             "fiber bond %zu-%zu has zero or non-finite length", i - 1, i);
    }
    /* Stretching: dF_i/dr_i = -K with K = k [t^t^T + (l - l0)/l (I - t^t^T)],
     * the derivative of k (l - l0) t^ with respect to t. */
    double K[9];
    double sl = (lw - f->l0) / lw;
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++)
        K[3 * a + b] = f->k * ((1.0 - sl) * wh[a] * wh[b] + (a == b ? sl : 0.0));
    add_block(J, ld, i, i, -1.0, K);
    add_block(J, ld, i - 1, i - 1, -1.0, K);
    add_block(J, ld, i, i - 1, 1.0, K);
    add_block(J, ld, i - 1, i, 1.0, K);

    if (i >= 2 && Ab != 0.0) {
      /* J = (A/l0) Hess_r(c) = (A/l0) D^T H D with D = [[-I, I, 0], [0, -I, I]]
       * acting on (r_{i-2}, r_{i-1}, r_i); H is the (u, w) Hessian above. */
      double cth = dot3(uh, wh), gu[3], gw[3];
      double Huu[9], Hww[9], Huw[9], Hwu[9];
      for (int c = 0; c < 3; c++) {
        gu[c] = (wh[c] - cth * uh[c]) / lu;
        gw[c] = (uh[c] - cth * wh[c]) / lw;
      }
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
          double d = (a == b) ? 1.0 : 0.0;
          Huu[3 * a + b] = -(uh[a] * gu[b] + gu[a] * uh[b]) / lu - cth * (d - uh[a] * uh[b]) / (lu * lu);
          Hww[3 * a + b] = -(wh[a] * gw[b] + gw[a] * wh[b]) / lw - cth * (d - wh[a] * wh[b]) / (lw * lw);
          Huw[3 * a + b] = (d - uh[a] * uh[b] - wh[a] * wh[b] + cth * uh[a] * wh[b]) / (lu * lw);
        }
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) Hwu[3 * a + b] = Huw[3 * b + a];
      const size_t p = i - 2, q = i - 1, s = i; /* r_{i-1}, r_i, r_{i+1} of the paper */
      /* (p,p) = Huu; (p,q) = Huw - Huu; (p,s) = -Huw; (q,q) = Huu - Huw - Hwu + Hww;
       * (q,s) = Huw - Hww; (s,s) = Hww; the lower blocks are the transposes. */
      add_block(J, ld, p, p, Ab, Huu);
      add_block(J, ld, p, q, Ab, Huw);
      add_block(J, ld, p, q, -Ab, Huu);
      add_block(J, ld, q, p, Ab, Hwu);
      add_block(J, ld, q, p, -Ab, Huu);
      add_block(J, ld, p, s, -Ab, Huw);
      add_block(J, ld, s, p, -Ab, Hwu);
      add_block(J, ld, q, q, Ab, Huu);
      add_block(J, ld, q, q, -Ab, Huw);
      add_block(J, ld, q, q, -Ab, Hwu);
      add_block(J, ld, q, q, Ab, Hww);
      add_block(J, ld, q, s, Ab, Huw);
      add_block(J, ld, q, s, -Ab, Hww);
      add_block(J, ld, s, q, Ab, Hwu);
      add_block(J, ld, s, q, -Ab, Hww);
      add_block(J, ld, s, s, Ab, Hww);
    }
    memcpy(uh, wh, sizeof uh);
    lu = lw;
  }
  return FIB_SUCCESS;
}
