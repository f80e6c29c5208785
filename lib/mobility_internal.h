/* mobility_internal.h -- internal helpers shared by the rung files (not API). */
#ifndef FIB_MOBILITY_INTERNAL_H
#define FIB_MOBILITY_INTERNAL_H

#include "fib_mobility.h"

/* U[3n] = v0(r_i) + (a^2/6) lap v0(r_i): the ambient velocity of a free sphere
 * by Faxen's first law (Faxen 1922; doc/hydrodynamics.md section 6), overwritten. */
void fib_mobility_faxen(const fib_mobility *m, const double *r, double *U);

/* 1 when the strain E[9] has the form Exz (x^z^ + z^x^) (every unidirectional
 * flow v0_x(z)): the fused stresslet pass of lib/pair_kernels.h handles it. */
int fib_strain_is_xz(const double E[9]);

/* The unbounded RPY rung's parts, reused by the rungs built on it
 * (lib/mobility_rpy.c): the dense M^RPY (overwritten); U += the bead-stresslet
 * pair terms for general strains E[9n] (the fused pass covers Exz strains). */
int fib_rpy_assemble(const fib_mobility *m, const double *r, double *M);
void fib_rpy_stresslet_pairs(const fib_mobility *m, const double *r, const double *E, double *U);

/* Wall rungs (lib/mobility_wall.c): one wall at z = 0 (top = 0) or both
 * walls by single-wall superposition (top = 1).  Same contracts as the rung
 * operations; the workspace holds fib_wall_work_size(n) bytes. */
size_t fib_wall_work_size(size_t n);
int fib_wall_apply(const fib_mobility *m, int top, const double *r, const double *F, double *U);
int fib_wall_ambient(const fib_mobility *m, int top, const double *r, double *U);
int fib_wall_assemble(const fib_mobility *m, int top, const double *r, double *M);

#endif
