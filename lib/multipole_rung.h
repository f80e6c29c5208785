/* multipole_rung.h -- internal: what the `multipole` rung (lib/mobility_multipole.c) offers
 * beyond fib_mobility.h -- its order and cutoff, its grand resistance and a test-only switch,
 * for the tests.  Not installed, not API.
 *
 * Defaults and why:
 *   order L = 3 (HYDROLIB's l_max = 2, the order its guide recommends): on the seed fiber in
 *     unbounded shear the flip-to-flip time at L = 3 is within 1.4 % of L = 4 and 1.2 % of
 *     L = 5 (README, rung table) at a third and a seventh of their cost;
 *   lubrication cutoff 6a, taper 1a: the two-sphere remainder exact - order L (the FT functions,
 *     largest |X_L - X| / max(|X|, 1)) is 2.7e-5 at 5a and 5.9e-6 at 6a for L = 3 (1.5e-6 and
 *     2.3e-7 for L = 4, 4.5e-4 and 1.4e-4 for L = 2; fib_mp_two_sphere against
 *     fib_lub_pair_exact), so pairs beyond the cutoff lose little, and the C^1 taper keeps the
 *     velocities smooth for the
 *     implicit steppers.  HYDROLIB applies its correction without taper up to 4, 3.8, 3,
 *     2.6 radii for L = 1 .. 4 (lubrication_dp.f); the tests reproduce it with those cutoffs
 *     and taper 0. */
#ifndef FIB_MULTIPOLE_RUNG_H
#define FIB_MULTIPOLE_RUNG_H

#include "fib_mobility.h"

#define FIB_MP_ORDER_DEFAULT 3
#define FIB_MP_LUB_CUTOFF 6.0
#define FIB_MP_LUB_TAPER 1.0

extern const fib_mobility_type fib_mobility_multipole;

/* Set an instance's order (1 .. FIB_MP_LMAX = 5), lubrication cutoff (r/a) and taper width (a);
 * valid: taper >= 0, cut - taper >= 2.  FIB_SUCCESS; FIB_EINVAL if m is not a multipole
 * instance; FIB_ERANGE otherwise (the instance unchanged).  Does not allocate. */
int fib_multipole_set(fib_mobility *m, int order, double cut, double taper);

/* Test-only switch (not a scene key): on = 0 drops the response to the ambient strain (the
 * projections of the strain and curvature on the induced multipoles and the lubrication strain
 * drive), so tests can show what it does.  FIB_SUCCESS or FIB_EINVAL. */
int fib_multipole_set_strain_coupling(fib_mobility *m, int on);

/* R[36 N^2] (column-major, both triangles, overwritten) = the rung's FT grand resistance at
 * positions r[3N], forces and torques on the fluid from (U - U_inf, Omega - Omega_inf), unknowns
 * ordered (U_1 .. U_N, Omega_1 .. Omega_N) (units f0, d, v_m); phi[6N] (may be NULL) = the
 * strain drive, the hydrodynamic forces and torques on beads moving with the ambient flow's
 * rigid part.  FIB_SUCCESS, FIB_EINVAL, FIB_ESOLVER.  Uses and replaces the cached
 * factorisation; does not allocate. */
int fib_multipole_resistance(const fib_mobility *m, const double *r, double *R, double *phi);

#endif
