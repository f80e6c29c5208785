/* fib_diag.h -- per-fiber diagnostics (doc/model.md section 6, Slowicka et al. 2012 Sec. III.B).
 *
 * Observables are evaluated for every fiber at every output step and stored as
 * obs[o * n_fibers + f] for observable o (FIB_OBS_*) and fiber f (0-based).
 * Units: d (positions, lengths), d/v_m (time).
 */
#ifndef FIB_DIAG_H
#define FIB_DIAG_H

#include <stddef.h>
#include "fib_flow.h"
#include "fib_scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* X(enum suffix, output name, meaning) */
#define FIB_OBS_LIST(X)                                                          \
  X(Z_MID, "z_mid", "z of the middle bead (mean of beads N/2, N/2+1 for even N)") \
  X(X_MID, "x_mid", "x of the middle bead (as z_mid)")                            \
  X(X_M, "x_M", "x of the arithmetic mean of the beads")                          \
  X(Z_M, "z_M", "z of the arithmetic mean of the beads")                          \
  X(DX, "dx", "x of the last bead minus the first")                               \
  X(DZ, "dz", "z of the last bead minus the first")                               \
  X(LAG, "lag", "x_M(t) - v0_x(z_M(t)) t")                                        \
  X(LAG_PATH, "lag_path", "x_M(t) - x_M(0) - integral of v0_x(z_M(s)) ds")        \
  X(LENGTH, "length", "sum of bond lengths + 1 (surface to surface)")             \
  X(MIN_GAP, "min_gap", "smallest surface gap from a bead of this fiber to any other bead") \
  X(MIN_WALL, "min_wall", "smallest distance from a bead centre of this fiber to a wall")

enum fib_obs {
#define FIB_OBS_ENUM_(id, name, meaning) FIB_OBS_##id,
  FIB_OBS_LIST(FIB_OBS_ENUM_)
#undef FIB_OBS_ENUM_
  FIB_OBS_COUNT
};

/* Output name ("z_mid", ...) and meaning of observable o; NULL out of range. */
const char *fib_obs_name(int o);
const char *fib_obs_meaning(int o);

/* Evaluate every observable of every fiber of scene s at time t.
 * r[3B] all bead positions; path[n_fibers] the running integrals
 * q_f(t) = int_0^t v0_x(z_M,f(s)) ds; xM0[n_fibers] the x_M at t = 0;
 * obs[FIB_OBS_COUNT * n_fibers] overwritten.  min_wall is +inf without walls,
 * min_gap +inf for a lone fiber of 1 bead.  Does not allocate. */
void fib_diag_eval(const fib_scene *s, const fib_flow *flow, double t, const double *r,
                   const double *path, const double *xM0, double *obs);

/* dx (last bead minus first) of fiber f, the flip event function. */
double fib_diag_dx(const fib_scene *s, size_t f, const double *r);

/* Least-squares slope of y against x over n points; NaN when n < 2 or all x equal. */
double fib_diag_slope(const double *x, const double *y, size_t n);

/* Flips a fiber needs for dz_per_tau: its mean of dz_mid over the tumbles after the
 * first (the start-up transient, doc/model.md section 6) takes two of them, i.e. four flips. */
#define FIB_DZ_PER_TAU_MIN_FLIPS 4

/* Why a fiber with n_flips flips has no dz_per_tau: a one-line text naming the flips
 * it needs and how to get them (run.max_flips), or "" when it has one.  Static
 * storage; does not allocate. */
const char *fib_diag_dz_per_tau_note(size_t n_flips);

#ifdef __cplusplus
}
#endif

#endif
