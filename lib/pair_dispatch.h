/* pair_dispatch.h -- internal: how the rungs call the fused pair passes of
 * pair_kernels.h (the variant chosen in lib/isa.c).  Not installed, not API. */
#ifndef FIB_PAIR_DISPATCH_H
#define FIB_PAIR_DISPATCH_H
#include "fib_mobility.h"
#include "pair_kernels.h"

/* The variant in use (never NULL). */
const fib_pair_kernels *fib_pair_kernels_current(void);

/* Each structure-of-arrays column holds n beads and FIB_SOA_PAD padding beads
 * (zero force and strain, a finite position) so that the vector variants run
 * every row's pair loop to a whole number of vectors (pair_kernels.c), never
 * into a scalar remainder. */
#define FIB_SOA_PAD 8
#define FIB_SOA_STRIDE(n) ((n) + FIB_SOA_PAD)

/* Doubles of structure-of-arrays workspace for n beads: x y z zm fx fy fz ux uy
 * uz exz, FIB_SOA_STRIDE(n) each. */
#define FIB_SOA_DOUBLES(n) (11 * FIB_SOA_STRIDE(n))

/* The view of that workspace w (FIB_SOA_DOUBLES(n) doubles), its padding beads
 * set; *exz its last column.  The caller fills beads 0 .. n-1. */
fib_soa fib_soa_view(double *w, size_t n, double **exz);

/* v->ux..uz = the mobility pass over all pairs (overwritten; units of mu0). */
void fib_pair_mf(const fib_mobility *m, const fib_soa *v, int walls);

/* v->ux..uz = the stresslet pass for per-bead exz[n] (overwritten). */
void fib_pair_stresslet_xz(const fib_mobility *m, const fib_soa *v, const double *exz, int walls);

/* The dense mobility M[9 n^2] (row-major, overwritten) of the positions in v:
 * M_ij = scale damp_i damp_j (free RPY block + wall images) in units where the
 * pair kernels' mu0 is 1 (scale = mu0 gives the rung's matrix); damp[n] the
 * damping factors, NULL for none.  Upper block triangle by the fused kernel,
 * split over m's threads, then mirrored. */
void fib_pair_dense(const fib_mobility *m, const fib_soa *v, const double *damp, double scale, int walls,
                    double *M);

#endif
