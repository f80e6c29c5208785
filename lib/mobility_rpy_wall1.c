/* mobility_rpy_wall1.c -- the `rpy-wall1` rung: RPY near one no-slip wall at
 * z = 0 (Rotne-Prager-Blake, Swan & Brady, Phys. Fluids 19, 113306, 2007: self
 * and pair terms), including the wall image of the bead-stresslet coupling
 * (a free bead in shear near the wall lags the fluid; its neighbours feel the
 * image of its stresslet), with the overlap damping of Balboa Usabiaga et al.
 * 2017 (lib/mobility_wall.c). */
#include <stdio.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "mobility_internal.h"

static int accepts(const fib_scene *s, char *msg, size_t len) {
  if (s->walls != 1)
    return fib_error_raise(FIB_EREFUSED, msg, len,
                           "rpy-wall1 models exactly one wall at z = 0, but channel.walls = %ld "
                           "(use rpy-wall2 for two walls, rpy for none)",
                           s->walls);
  return FIB_SUCCESS;
}

static int apply(const fib_mobility *m, const double *r, const double *F, double *U) {
  return fib_wall_apply(m, 0, r, F, U);
}
static int ambient(const fib_mobility *m, const double *r, double *U) { return fib_wall_ambient(m, 0, r, U); }
static int assemble(const fib_mobility *m, const double *r, double *M) {
  return fib_wall_assemble(m, 0, r, M);
}

const fib_mobility_type fib_mobility_rpy_wall1 = {
    .name = "rpy-wall1",
    .description = "rpy + Rotne-Prager-Blake images of one wall at z = 0 (force and stresslet terms)",
    .reference = "Blake, Proc. Camb. Phil. Soc. 70, 303 (1971); Swan & Brady, Phys. Fluids 19, 113306 "
                 "(2007); Balboa Usabiaga, Delmotte & Donev, J. Chem. Phys. 146, 134104 (2017)",
    .caps = FIB_MOB_PAIR | FIB_MOB_STRESSLET | FIB_MOB_WALL1 | FIB_MOB_DENSE,
    .work_size = fib_wall_work_size,
    .accepts = accepts,
    .apply = apply,
    .ambient = ambient,
    .assemble = assemble,
};
