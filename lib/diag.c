/* diag.c -- per-fiber diagnostics (fib_diag.h, doc/model.md section 6).
 *
 * Observables follow the seed's definitions (Slowicka et al. 2012 Sec. III.B):
 * middle-bead and mean-bead coordinates, the end-to-end vector (whose x
 * component is the flip event function), the lag behind the ambient flow, the
 * chain length, and the closest approaches to other beads and to the walls.
 * Bead layout: fiber f's beads are contiguous in r, after those of fibers
 * 0..f-1.  Nothing here allocates.
 */
#include <math.h>
#include <stddef.h>
#include "fib_diag.h"

static const struct { const char *name, *meaning; } obs_info[] = {
#define FIB_OBS_ROW_(id, name, meaning) {name, meaning},
    FIB_OBS_LIST(FIB_OBS_ROW_)
#undef FIB_OBS_ROW_
};

const char *fib_obs_name(int o) {
  return (o >= 0 && o < FIB_OBS_COUNT) ? obs_info[o].name : NULL;
}

const char *fib_obs_meaning(int o) {
  return (o >= 0 && o < FIB_OBS_COUNT) ? obs_info[o].meaning : NULL;
}

/* First global bead index of fiber f and its bead count.  Computed here from
 * s->fiber[].N (same rule as fib_scene_first_bead) so that diagnostics do not
 * depend on the scene module. */
static size_t first_bead(const fib_scene *s, size_t f) {
  size_t b = 0;
  for (size_t g = 0; g < f; g++) b += (size_t)s->fiber[g].N;
  return b;
}

static size_t nbeads(const fib_scene *s, size_t f) { return (size_t)s->fiber[f].N; }

double fib_diag_dx(const fib_scene *s, size_t f, const double *r) {
  const double *p = r + 3 * first_bead(s, f);
  return nbeads(s, f) ? p[3 * (nbeads(s, f) - 1)] - p[0] : NAN;
}

/* Smallest distance of bead centre height z to the scene's walls
 * (walls = 1: z = 0; walls = 2: z = 0 and z = h). */
static double wall_distance(const fib_scene *s, double z) {
  if (s->walls == 1) return z;
  if (s->walls == 2) return fmin(z, s->h - z);
  return INFINITY;
}

void fib_diag_eval(const fib_scene *s, const fib_flow *flow, double t, const double *r,
                   const double *path, const double *xM0, double *obs) {
  const size_t nf = s->n_fibers;
#define OBS(o, f) obs[(size_t)FIB_OBS_##o * nf + (f)]
  size_t b0 = 0;
  for (size_t f = 0; f < nf; f++) {
    const size_t n = nbeads(s, f);
    const double *p = r + 3 * b0;
    if (n == 0) { /* cannot come from a validated scene; say so rather than read r[-3] */
      for (int o = 0; o < FIB_OBS_COUNT; o++) obs[(size_t)o * nf + f] = NAN;
      OBS(MIN_GAP, f) = INFINITY;
      continue;
    }
    /* Middle bead: 0-based n/2 for odd n; beads n/2 and n/2+1 (1-based), i.e.
     * n/2 - 1 and n/2 (0-based), averaged for even n. */
    if (n % 2) {
      OBS(X_MID, f) = p[3 * (n / 2)];
      OBS(Z_MID, f) = p[3 * (n / 2) + 2];
    } else {
      OBS(X_MID, f) = 0.5 * (p[3 * (n / 2 - 1)] + p[3 * (n / 2)]);
      OBS(Z_MID, f) = 0.5 * (p[3 * (n / 2 - 1) + 2] + p[3 * (n / 2) + 2]);
    }
    double c[3] = {0.0, 0.0, 0.0}, len = 0.0, wall = INFINITY;
    for (size_t i = 0; i < n; i++) {
      for (int k = 0; k < 3; k++) c[k] += p[3 * i + k];
      wall = fmin(wall, wall_distance(s, p[3 * i + 2]));
      if (i > 0) {
        double d0 = p[3 * i] - p[3 * i - 3], d1 = p[3 * i + 1] - p[3 * i - 2],
               d2 = p[3 * i + 2] - p[3 * i - 1];
        len += sqrt(d0 * d0 + d1 * d1 + d2 * d2);
      }
    }
    for (int k = 0; k < 3; k++) c[k] /= (double)n;
    OBS(X_M, f) = c[0];
    OBS(Z_M, f) = c[2];
    OBS(DX, f) = p[3 * (n - 1)] - p[0];
    OBS(DZ, f) = p[3 * (n - 1) + 2] - p[2];
    /* The seed's lag uses the ambient velocity at the instantaneous centre
     * (doc/model.md section 6); v0 is evaluated at (x_M, y_M, z_M). */
    double v[3] = {0.0, 0.0, 0.0};
    if (flow) fib_flow_eval(flow, c, v, NULL, NULL);
    OBS(LAG, f) = c[0] - v[0] * t;
    OBS(LAG_PATH, f) = (path && xM0) ? c[0] - xM0[f] - path[f] : NAN;
    /* Surface to surface: bond lengths plus one bead diameter (two radii). */
    OBS(LENGTH, f) = len + 2.0 * FIB_BEAD_RADIUS;
    OBS(MIN_WALL, f) = wall;
    OBS(MIN_GAP, f) = INFINITY;
    b0 += n;
  }
  /* min_gap: one pass over all bead pairs i < j, crediting both fibers, so the
   * cost is B(B-1)/2 distances whatever the number of fibers. */
  size_t fi = 0, bi = 0; /* fiber of bead i and that fiber's first bead */
  const size_t B = b0;
  for (size_t i = 0; i < B; i++) {
    while (i >= bi + nbeads(s, fi)) bi += nbeads(s, fi++);
    size_t fj = fi, bj = bi;
    for (size_t j = i + 1; j < B; j++) {
      while (j >= bj + nbeads(s, fj)) bj += nbeads(s, fj++);
      double d0 = r[3 * i] - r[3 * j], d1 = r[3 * i + 1] - r[3 * j + 1],
             d2 = r[3 * i + 2] - r[3 * j + 2];
      double gap = sqrt(d0 * d0 + d1 * d1 + d2 * d2) - 2.0 * FIB_BEAD_RADIUS;
      if (gap < OBS(MIN_GAP, fi)) OBS(MIN_GAP, fi) = gap;
      if (gap < OBS(MIN_GAP, fj)) OBS(MIN_GAP, fj) = gap;
    }
  }
#undef OBS
}

double fib_diag_slope(const double *x, const double *y, size_t n) {
  if (n < 2) return NAN;
  /* All x equal is tested exactly: the mean of equal values need not round back
   * to them, which would leave a spurious tiny sxx. */
  size_t k = 1;
  while (k < n && x[k] == x[0]) k++;
  if (k == n) return NAN;
  /* Two passes (means first) to avoid the cancellation of the one-pass sums
   * when x is a time far from zero. */
  double mx = 0.0, my = 0.0;
  for (size_t i = 0; i < n; i++) {
    mx += x[i];
    my += y[i];
  }
  mx /= (double)n;
  my /= (double)n;
  double sxx = 0.0, sxy = 0.0;
  for (size_t i = 0; i < n; i++) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  return sxx > 0.0 ? sxy / sxx : NAN;
}

const char *fib_diag_dz_per_tau_note(size_t n_flips) {
  if (n_flips >= FIB_DZ_PER_TAU_MIN_FLIPS) return "";
  return "needs at least 4 flips (the mean of dz_mid over the tumbles after the first; "
         "set run.max_flips >= 4 or a longer run.t_end)";
}
