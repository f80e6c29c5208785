/* fib_run.h -- one simulation of a validated scene.
 *
 * Data flow: scene -> fibers + flow + rung -> ODE right-hand side -> stepper
 * (fib_ode) -> diagnostics (fib_diag) -> output sink (e.g. fib_h5).  The state
 * vector is y = (r, q[n_fibers]): the bead positions and, per fiber, the
 * integral q_f = int v0_x(z_M,f) dt used by the lag_path diagnostic.  The
 * positions are r[3B] interleaved (x, y, z), or, for a planar scene with
 * model.planar = auto (fib_scene_is_planar), r[2B] interleaved (x, z): the
 * y = 0 plane is invariant (y -> -y symmetry) so y and U_y are not integrated.
 * Positions are held in a frame moving with a constant speed c along x (every
 * rung and flow is translation invariant along x): see fib_run_positions.
 */
#ifndef FIB_RUN_H
#define FIB_RUN_H

#include <signal.h>
#include <stddef.h>
#include "fib_scene.h"
#include "fib_flow.h"
#include "fib_mobility.h"
#include "fib_fiber.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One output frame, borrowed by the sink for the duration of the call. */
typedef struct fib_frame {
  long step;             /* accepted steps so far */
  double t;              /* d/v_m */
  size_t n_beads, n_fibers;
  const double *r;       /* [3 n_beads] */
  const double *obs;     /* [FIB_OBS_COUNT * n_fibers], see fib_diag.h */
} fib_frame;

/* Flip record of one fiber (arrays owned by the run). */
typedef struct fib_fiber_result {
  size_t n_flips;
  double *flips;         /* [n_flips] times of the zeros of dx, d/v_m */
  double *z_mid_flip;    /* [n_flips] z_mid at each flip */
  double *tau;           /* [n_flips - 1] tau_k = flip_{k+1} - flip_k */
  double *dz_mid;        /* [n_flips - 1] z_mid(flip_{k+1}) - z_mid(flip_k) */
  double dz_per_tau;     /* mean of dz_mid for k >= 2 (NaN if < 2 points) */
  double migration_rate; /* LSQ slope of z_mid at flips k >= 2 (NaN if < 2) */
  double lag_rate;       /* LSQ slope of lag(t) at outputs after flip 1 (NaN if < 2) */
} fib_fiber_result;

/* What a run needs to go on where it stopped (fib_run_get_state,
 * fib_run_resume; stored in the output file's /fibflow/continuation, README
 * "Continuing and replaying runs").  Units: d, d/v_m. */
typedef struct fib_run_state {
  double t;              /* time of the state */
  double h;              /* the step the integrator would have tried next */
  double frame_velocity; /* cx of the co-moving frame: x_lab = x_state + cx t (origin: t = 0) */
  size_t dim;            /* fib_run_dim */
  double *y;             /* [dim] the integrated state (see the top of this header) */
  size_t n_fibers;
  double *xM0;           /* [n_fibers] x_M at t = 0 (lag_path's origin) */
  int *side;             /* [n_fibers] last non-zero sign of dx (flip detection) */
  /* [6 n_fibers] the lag_rate fit, per fiber: samples n, sum s, sum lag, sum s^2,
   * sum s lag with s = t - t0, and t0 (the first output after flip 1, the
   * fit's time origin; the sums are 0 before it). */
  double *lag_fit;
  unsigned long n_steps, n_rhs, n_jac;
  double cpu_s, wall_s;
  /* [n_fibers] flips so far: n_flips, flips and z_mid_flip are read (tau and the
   * rates are recomputed). */
  fib_fiber_result *fiber;
  int owned;             /* 1: made by fib_run_state_alloc (fib_run_state_free frees it) */
} fib_run_state;

/* A state for dim unknowns and n_fibers fibers, every array zeroed and flip
 * arrays of capacity n_flips_max[f] (NULL: none); NULL when out of memory. */
fib_run_state *fib_run_state_alloc(size_t dim, size_t n_fibers, const size_t *n_flips_max);

/* Free a state from fib_run_state_alloc; NULL (or a run's own) does nothing. */
void fib_run_state_free(fib_run_state *st);

/* Summary of a finished run. */
typedef struct fib_run_summary {
  int end;               /* FIB_END_* */
  char detail[256];
  double t_final;
  unsigned long n_steps, n_rhs, n_jac;
  double cpu_s, wall_s;
  size_t n_fibers;
  const fib_fiber_result *fiber; /* [n_fibers] */
  /* Where the run stopped (the last frame's state), owned by the run; NULL
   * when it cannot go on (a summary received from elsewhere). */
  const fib_run_state *state;
} fib_run_summary;

/* Callbacks of a run (each may be NULL). */
typedef struct fib_run_hooks {
  /* Every output frame; a non-zero return stops the run, which then returns FIB_EIO
   * (its summary still says how far it got). */
  int (*frame)(void *ctx, const fib_frame *fr);
  /* Progress at every output frame: time t and run.t_end (d/v_m), accepted steps
   * so far, and flips[n_fibers], each fiber's flips so far in fiber order
   * (owned by the run, valid for the duration of the call). */
  void (*progress)(void *ctx, double t, double t_end, unsigned long steps, const size_t *flips,
                   size_t n_fibers);
  void *ctx;
  volatile sig_atomic_t *interrupt; /* set by a signal handler: ends as interrupted */
} fib_run_hooks;

typedef struct fib_run fib_run;

/* At most this many output frames (run.t_end / run.dt_out + 1) per run. */
#define FIB_RUN_FRAMES_MAX 10000000L

/* Prepare a run of scene s, which must have passed fib_scene_validate (it is
 * copied).  Allocates all workspaces and gives the rung its own scene keys
 * (fib_mobility_configure).  NULL on failure with *status and msg (FIB_ENOMEM,
 * FIB_ENAME, or the rung's status when it refuses its keys' values).
 * Refused up front with FIB_ERANGE, before anything is allocated: more than
 * FIB_RUN_FRAMES_MAX frames, or an estimated memory (the dense matrices of
 * the stepper and rung at this N) beyond the machine's physical memory; the
 * message names the estimate. */
fib_run *fib_run_alloc(const fib_scene *s, int *status, char *msg, size_t len);

/* Free a run; NULL does nothing. */
void fib_run_free(fib_run *run);

/* The rung, flow and dimension used by the run (borrowed). */
const fib_mobility *fib_run_mobility(const fib_run *run);
size_t fib_run_dim(const fib_run *run);

/* Initial state y0[fib_run_dim] (positions from the scene, q = 0). */
void fib_run_initial_state(const fib_run *run, double *y);

/* 1 when the run integrates the planar (x, z) state. */
int fib_run_planar(const fib_run *run);

/* Lab-frame bead positions r[3B] (overwritten) of a state y[fib_run_dim] at
 * time t.  The state holds positions in a frame moving along x with the
 * ambient speed at the fibers' initial centres (so that tolerances act on
 * the shape, not on the distance travelled); x = x_state + c t. */
void fib_run_positions(const fib_run *run, double t, const double *y, double *r);

/* Right-hand side dy/dt at state y (no allocation); returns 0 or FIB_ENONFINITE. */
int fib_run_rhs(fib_run *run, double t, const double *y, double *dydt);

/* The "frozen mobility" Jacobian J[dim^2] (row-major, overwritten) of the
 * right-hand side at y: M(r) dF/dr + grad v0 for the positions (the analytic
 * force Jacobian of fib_fiber.h through the dense mobility, with dM/dr F and the
 * stresslet terms' derivatives left out), and grad v0_x(z_M)/N for the path
 * integrals.  Only for runs with an implicit stepper and run.jacobian = frozen
 * (else FIB_EINVAL).  No allocation. */
int fib_run_jacobian(fib_run *run, double t, const double *y, double *J);

/* Non-hydrodynamic forces F[3B] at full positions r[3B] (overwritten): the
 * elastic forces of every fiber plus, when channel.repulsion > 0, the soft
 * bead-wall repulsion F_z = eps (1 - g/delta)^2 for surface gaps g < delta. */
int fib_run_forces(const fib_run *run, const double *r, double *F);

/* Integrate the scene from t = 0.  Returns FIB_SUCCESS when the run ended
 * with a recorded end code (fib_run_get_summary says which), FIB_EIO when the
 * frame hook failed, FIB_ENOMEM.  The final state is always delivered as a frame.
 * Under a rung with superposed wall images (rpy-wall2) the run also ends as
 * FIB_END_SOLVER_FAILURE when its dense mobility stops being positive definite
 * (checked at most once per dt_out while beads are near both walls). */
int fib_run_execute(fib_run *run, const fib_run_hooks *hooks, char *msg, size_t len);

/* Make the next fib_run_execute go on from state st (copied) instead of
 * starting at t = 0: the state of an earlier run of the same scene (its
 * run.t_end, run.max_flips and budgets may differ), e.g. read back with
 * fib_h5_read_state.  Frames are delivered for the output times after st->t
 * only (the earlier frames are the caller's); flips, counters and the lag
 * fit go on from st.  With a one-step stepper resumed where it stopped at an
 * output time with run.output_at = steps the trajectory is the uninterrupted
 * one bit for bit; otherwise it differs at the level of the tolerances
 * (fib_ode_opts.resume).  FIB_EINVAL (msg says why) when st does not fit
 * the run (dimension, fibers, t not below run.t_end, non-finite values),
 * FIB_ENOMEM. */
int fib_run_resume(fib_run *run, const fib_run_state *st, char *msg, size_t len);

/* The summary (valid after fib_run_execute, owned by the run). */
const fib_run_summary *fib_run_get_summary(const fib_run *run);

#ifdef __cplusplus
}
#endif

#endif
