/* lub_rung.h -- internal: what the `lub` rung (lib/mobility_lub.c) offers beyond
 * fib_mobility.h -- its cutoffs and its grand resistance, for the scene layer and
 * the tests.  Not installed, not API.
 *
 * Cutoffs (dimensionless, in bead radii a).  A pair at centre distance r adds its
 * near-field correction with weight w(r/a), a bead at height z over a modelled wall
 * with weight w(z/a), where w = 1 up to cutoff - taper, w = 0 from the cutoff on and
 * w = 1 - 3u^2 + 2u^3 in between (u the position in the taper; C^1, so the velocity
 * field stays smooth for the implicit steppers).  Beyond every cutoff the rung IS its
 * far-field rung (same code path, bit for bit).
 *
 * Defaults and why (measured in tests/check_lub.c):
 *   pair: 6a, taper 1a.  The far field's own two-body error (RPY vs the exact
 *     functions of doc/hydrodynamics.md 5.3; worst x11a = 1 - 15/(4 s^4) + ...) is 0.6 % at
 *     r = 5a, 0.29 % at 6a, so with full correction to 5a the rung stays within 0.5 %
 *     of the exact two-body mobility at every distance.
 *   wall: centre height 4a, taper 1a.  The far field's own error of the one-wall
 *     self mobility (RPY-Blake against Brenner / O'Neill, doc/hydrodynamics.md 4.3) is 0.90 %
 *     perpendicular (0.24 % parallel) at 3a, 0.46 % at 3.5a and 0.26 % (0.08 %) at 4a,
 *     so the rung is within 1 % of the exact sphere-wall mobility at every height (the
 *     table covers gaps up to FIB_LUB_WALL_EPS_MAX = 4, i.e. cutoffs <= 5a).
 *   The default scene's tumbling times change by 0.4 % between pair cutoffs 4a and 8a.
 * Scene keys: the rung owns model.lub_cutoff (r/a, default 6) and
 * model.lub_wall_cutoff (z/a, default 4) -- its key table and configure operation
 * at the end of lib/mobility_lub.c pass them to fib_lub_set_cutoffs. */
#ifndef FIB_LUB_RUNG_H
#define FIB_LUB_RUNG_H

#include "fib_mobility.h"

#define FIB_LUB_PAIR_CUTOFF 6.0
#define FIB_LUB_PAIR_TAPER 1.0
#define FIB_LUB_WALL_CUTOFF 4.0
#define FIB_LUB_WALL_TAPER 1.0

extern const fib_mobility_type fib_mobility_lub;

/* Set an instance's cutoffs (r/a and z/a) and taper widths (a).  Valid:
 * 0 <= taper, pair_cut - pair_taper >= 2 (contact is always fully corrected),
 * wall_cut - wall_taper >= 1, wall_cut <= 1 + FIB_LUB_WALL_EPS_MAX (the table's
 * range).  FIB_SUCCESS; FIB_EINVAL if m is not a lub instance; FIB_ERANGE otherwise
 * (the instance unchanged).  Does not allocate. */
int fib_lub_set_cutoffs(fib_mobility *m, double pair_cut, double pair_taper, double wall_cut,
                        double wall_taper);

/* Test-only switch (not a scene key): on = 1 (the default) couples the near field to
 * the ambient rate of strain (the strain drive of the X^G, Y^G, Y^H functions and the
 * far field's stresslet rotlets, lib/mobility_lub.c); on = 0 leaves them out, so that
 * tests can show they fail without them.  FIB_SUCCESS; FIB_EINVAL if m is not a lub
 * instance.  Does not allocate. */
int fib_lub_set_strain_coupling(fib_mobility *m, int on);

/* R[36 n^2] = the rung's grand resistance (F, T) = R (U - U_inf, Omega - Omega_inf)
 * at positions r[3n]: column-major, leading dimension 6n, unknowns ordered
 * (Omega_1 .. Omega_n, U_1 .. U_n), both triangles (overwritten; units f0, d, v_m).
 * With no gap inside the cutoffs it is (M^far)^-1.  FIB_SUCCESS, FIB_EINVAL (not a lub
 * instance), FIB_ESOLVER (a far-field factorisation failed).  Uses and invalidates the
 * instance's cached factorisation; does not allocate. */
int fib_lub_resistance(const fib_mobility *m, const double *r, double *R);

/* The far-field rung of a channel with `walls` walls (0 rpy, 1 rpy-wall1, 2 rpy-wall2;
 * doc/model.md 3), or NULL. */
const fib_mobility_type *fib_lub_far_type(long walls);

#endif
