/* mobility_rpy_wall2.c -- the `rpy-wall2` rung: two no-slip walls at z = 0 and
 * z = h by superposition of single-wall Rotne-Prager-Blake images (as the seed
 * did; Blawzdziewicz & Wajnryb; doc/hydrodynamics.md 3.1), for the mobility and
 * the stresslet coupling, with the overlap damping of lib/mobility_wall.c.
 *
 * Superposition of the truncated single-wall tensors loses positive
 * definiteness in narrow slits (a bead in mid-slit gets a negative
 * perpendicular mobility for gaps of order a), so the rung refuses channels
 * narrower than FIB_RPY_WALL2_H_MIN: the width found by the scan in
 * tests/check_wall_rungs.c (one or two beads anywhere in [a, h - a]). */
#include <stdio.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "mobility_internal.h"

static int accepts(const fib_scene *s, char *msg, size_t len) {
  if (s->walls != 2)
    return fib_error_raise(FIB_EREFUSED, msg, len,
                           "rpy-wall2 models two walls (z = 0 and z = h), but channel.walls = %ld "
                           "(use rpy-wall1 for one wall, rpy for none)",
                           s->walls);
  if (s->h < FIB_RPY_WALL2_H_MIN)
    return fib_error_raise(FIB_EREFUSED, msg, len,
                           "rpy-wall2 needs channel.h >= %g: in narrower channels the superposed "
                           "wall mobility is not positive definite (channel.h = %g)",
                           FIB_RPY_WALL2_H_MIN, s->h);
  return FIB_SUCCESS;
}

static int apply(const fib_mobility *m, const double *r, const double *F, double *U) {
  return fib_wall_apply(m, 1, r, F, U);
}
static int ambient(const fib_mobility *m, const double *r, double *U) { return fib_wall_ambient(m, 1, r, U); }
static int assemble(const fib_mobility *m, const double *r, double *M) {
  return fib_wall_assemble(m, 1, r, M);
}

const fib_mobility_type fib_mobility_rpy_wall2 = {
    .name = "rpy-wall2",
    .description = "rpy + superposed Rotne-Prager-Blake images of the walls z = 0 and z = h",
    .reference = "Swan & Brady, Phys. Fluids 19, 113306 (2007); Swan & Brady, Phys. Fluids 22, 103301 "
                 "(2010) (superposition error); Balboa Usabiaga, Delmotte & Donev (2017)",
    .caps = FIB_MOB_PAIR | FIB_MOB_STRESSLET | FIB_MOB_WALL1 | FIB_MOB_WALL2 | FIB_MOB_DENSE,
    .work_size = fib_wall_work_size,
    .accepts = accepts,
    .apply = apply,
    .ambient = ambient,
    .assemble = assemble,
};
