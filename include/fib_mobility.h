/* fib_mobility.h -- the ladder of hydrodynamic models ("rungs").
 *
 * A rung maps bead positions r[3n], elastic forces F[3n] and the ambient flow to
 * bead velocities U[3n] of torque-free beads:
 *     U = M(r) F + U_amb(r),
 * where M is the 3n x 3n translational mobility (U from F) and U_amb holds every
 * ambient-flow term of the model: v0 at the bead centre, its Faxen correction
 * (a^2/6) lap v0, and the bead-stresslet coupling (doc/model.md sections 2-4).
 * Units: d, v_m, f0; eta = 1/pi so mu0 = 1/(6 pi eta a) = 1/3.  Arrays are
 * interleaved (r[3i + c]); dense matrices are row-major, M[(3i+a)*3n + 3j+b].
 *
 * Following GSL and libxc, each rung is a constant table of function pointers
 * (fib_mobility_type) with a stable name, capability flags and references,
 * registered once in lib/mobility.c; an instance (fib_mobility) holds the
 * bead count, geometry, flow and a workspace sized once at allocation.  None of
 * the operations below allocates.
 */
#ifndef FIB_MOBILITY_H
#define FIB_MOBILITY_H

#include <stddef.h>
#include "fib_flow.h"
#include "fib_scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Capability flags (fib_mobility_type.caps). */
#define FIB_MOB_PAIR      0x01u /* has bead-bead (pair) terms */
#define FIB_MOB_STRESSLET 0x02u /* includes the bead-stresslet coupling */
#define FIB_MOB_WALL1     0x04u /* models the wall at z = 0 */
#define FIB_MOB_WALL2     0x08u /* models the wall at z = h */
#define FIB_MOB_DENSE     0x10u /* has its own dense assembly (else generic) */

/* Narrowest channel (d) rpy-wall2 accepts: below it single-wall superposition
 * is not positive definite for one or two beads somewhere in [a, h - a]
 * (found by the scan in tests/check_wall_rungs.c: the worst case is two beads
 * touching opposite walls, one above the other, which loses definiteness below
 * h = 5.69; one bead alone below h = 2.70). */
#define FIB_RPY_WALL2_H_MIN 6.0

typedef struct fib_mobility fib_mobility;

typedef struct fib_mobility_type {
  const char *name;        /* registry name, e.g. "rpy" */
  const char *description; /* one line for the README table */
  const char *reference;   /* literature, author year journal */
  unsigned caps;           /* FIB_MOB_* */
  /* Bytes of workspace for n beads (0 if none); allocated by fib_mobility_alloc. */
  size_t (*work_size)(size_t n);
  /* FIB_SUCCESS if this rung can run the scene, else FIB_EREFUSED with a
   * one-line reason in msg.  NULL: accepts every scene. */
  int (*accepts)(const fib_scene *s, char *msg, size_t len);
  /* U[3n] = M(r) F (overwritten).  Required. */
  int (*apply)(const fib_mobility *m, const double *r, const double *F, double *U);
  /* U[3n] = ambient terms U_amb(r) (overwritten).  Required. */
  int (*ambient)(const fib_mobility *m, const double *r, double *U);
  /* M[9n^2] dense (overwritten).  NULL: generic assembly by applying unit forces. */
  int (*assemble)(const fib_mobility *m, const double *r, double *M);
  /* The scene keys this rung owns (fib_scene.h, fib_rung_key), terminated by
   * key == NULL; NULL: none.  The scene layer reads them, nothing else. */
  const fib_rung_key *keys;
  /* Read this rung's keys from a validated scene (fib_scene_get) and apply them
   * to the instance m (of this type).  FIB_SUCCESS, or a status and a one-line
   * msg naming key and value (FIB_ERANGE: values the instance refuses).  Does
   * not allocate.  NULL: the rung has nothing to configure. */
  int (*configure)(fib_mobility *m, const fib_scene *s, char *msg, size_t len);
  /* Fill the fresh workspace for the instance's geometry (m->h, m->a), once:
   * fib_mobility_alloc calls it after allocating, so it may be slow and may
   * allocate (and free) temporaries, unlike every operation above.  FIB_SUCCESS,
   * else a status and fib_mobility_alloc returns NULL.  NULL: nothing to fill
   * (rpy-slit tabulates its two-wall correction here). */
  int (*init)(fib_mobility *m);
} fib_mobility_type;

/* Most threads an instance splits its pair passes over. */
#define FIB_THREADS_MAX 64
/* Below this many beads the automatic thread count (0) is 1.  Measured on the
 * 2-core development VM (doc/performance.md, "Threads"): two threads make a
 * velocity evaluation 1.2x (rpy) to 1.6x (rpy-wall2) faster at 100 beads and
 * gain little or lose below 50 for rpy. */
#define FIB_THREADS_AUTO_MIN_BEADS 100

/* A rung instance: plain data, readable by rung implementations. */
struct fib_mobility {
  const fib_mobility_type *type;
  size_t n;       /* beads */
  long walls;     /* 0, 1, 2 (channel.walls) */
  double h;       /* channel width, d */
  double a;       /* bead radius, d (1/2) */
  fib_flow flow;  /* ambient flow (copied) */
  void *work;     /* type->work_size(n) bytes, owned */
  double *scratch; /* 6n doubles for the generic assembly, owned */
  int threads;    /* threads of the pair passes (fib_mobility_set_threads; 1 at alloc) */
  size_t split[FIB_THREADS_MAX + 1]; /* thread t takes rows [split[t], split[t+1]) */
  double *tbuf;   /* (threads - 1) x 3n doubles: the other threads' partial sums, owned */
};

/* NULL-terminated registry of every rung, cheapest first. */
extern const fib_mobility_type *const fib_mobility_registry[];

/* The rung named `name`, or NULL. */
const fib_mobility_type *fib_mobility_lookup(const char *name);

/* Resolve model.rung = auto for a scene: the far-field rung modelling its walls
 * among those registered (doc/model.md section 10). Never NULL. */
const fib_mobility_type *fib_mobility_auto(const fib_scene *s);

/* Allocate an instance for n beads with channel (walls, h) and a copy of *flow,
 * and run the type's init.  NULL when out of memory or when init fails (rpy-slit:
 * h <= 2a). */
fib_mobility *fib_mobility_alloc(const fib_mobility_type *T, size_t n, long walls,
                                 double h, const fib_flow *flow);

/* Free an instance; NULL does nothing. */
void fib_mobility_free(fib_mobility *m);

/* Apply the scene's values of the rung's own keys (fib_mobility_type.keys) to
 * the instance m through its type's configure operation; a run calls it once
 * after fib_mobility_alloc.  s is borrowed and should be validated.  Statuses:
 * FIB_SUCCESS (also when the type has no configure), FIB_EINVAL (m or s NULL),
 * else the rung's status with a one-line msg naming key and value.  Does not
 * allocate. */
int fib_mobility_configure(fib_mobility *m, const fib_scene *s, char *msg, size_t len);

/* Split the pair passes of m (rpy, rpy-wall1, rpy-wall2 and their ambient
 * terms) over `threads` OpenMP threads; 0 = automatic: 1 below
 * FIB_THREADS_AUTO_MIN_BEADS beads, else omp_get_max_threads() (OMP_NUM_THREADS
 * or the cores), at most FIB_THREADS_MAX.  Rows are split into chunks of equal
 * pair counts, each thread sums into its own buffer (allocated here, never in
 * the passes), and the buffers are added in thread order: results depend on the
 * thread count only through that summation order (1e-13 relative, tested) and
 * are deterministic for a given count.  Other rungs ignore the setting.
 * FIB_SUCCESS, FIB_EINVAL (m NULL), FIB_ERANGE (threads < 0), FIB_ENOMEM (the
 * instance keeps its previous setting). */
int fib_mobility_set_threads(fib_mobility *m, int threads);

/* The resolved thread count of m (>= 1). */
int fib_mobility_threads(const fib_mobility *m);

/* U = M F, U = U_amb, U = M F + U_amb: U[3n] overwritten; r, F borrowed. */
int fib_mobility_apply(const fib_mobility *m, const double *r, const double *F, double *U);
int fib_mobility_ambient(const fib_mobility *m, const double *r, double *U);
int fib_mobility_velocity(const fib_mobility *m, const double *r, const double *F,
                          double *U);

/* Dense M[9 n^2] (row-major, overwritten), by the rung's own assembly or, when
 * it has none, column by column from apply (which then uses the workspace
 * scratch of 6n doubles that fib_mobility_alloc reserves). */
int fib_mobility_assemble(const fib_mobility *m, const double *r, double *M);

/* FIB_SUCCESS when the rung accepts the scene, else FIB_EREFUSED and msg. */
int fib_mobility_accepts(const fib_mobility_type *T, const fib_scene *s, char *msg,
                         size_t len);

/* The ambient flow of scene s (flow.type, flow.vm, flow.shear_rate and the
 * channel width channel.h, doc/model.md section 2) into *flow.  s is borrowed
 * and should be validated.  FIB_SUCCESS, FIB_EINVAL (NULL argument), FIB_ENAME
 * (an unknown flow type) with a one-line msg. */
int fib_scene_flow(const fib_scene *s, fib_flow *flow, char *msg, size_t len);

/* The mobility of a validated scene in one call: its rung (model.rung as
 * resolved by fib_scene_validate), for all fib_scene_beads(s) beads, with the
 * scene's channel and ambient flow (fib_scene_flow; the instance holds a copy,
 * m->flow), the rung's own keys applied (fib_mobility_configure) and
 * run.threads (fib_mobility_set_threads).  Beads are ordered fiber by fiber
 * (fib_scene_first_bead).  Newly allocated: free it with fib_mobility_free.
 * NULL on failure with *status (may be NULL) and a one-line msg: FIB_EINVAL
 * (s NULL or not validated), FIB_EREFUSED (the rung refuses the scene),
 * FIB_ENAME, FIB_ENOMEM, or the rung's status for its keys' values. */
fib_mobility *fib_scene_mobility(const fib_scene *s, int *status, char *msg, size_t len);

#ifdef __cplusplus
}
#endif

#endif
