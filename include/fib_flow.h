/* fib_flow.h -- ambient (undisturbed) flows, doc/model.md section 2.
 *
 * Units: lengths d, velocities v_m, rates v_m/d.  All flows here are
 * unidirectional, v0 = v0_x(z) x^, but the interface is general: a flow type
 * gives the velocity, the velocity gradient and the Laplacian at a point.
 *
 *   none        v0 = 0
 *   shear       v0 = gamma z x^                      (gamma = flow.shear_rate)
 *   poiseuille  v0 = 4 v_m z (h - z) / h^2 x^        (walls at z = 0 and z = h)
 *
 * A flow type is a small table of function pointers (GSL style); a flow
 * instance is plain data owned by the caller.
 */
#ifndef FIB_FLOW_H
#define FIB_FLOW_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fib_flow fib_flow;

/* One family of ambient flows. */
typedef struct fib_flow_type {
  const char *name;        /* scene word: "none", "shear", "poiseuille" */
  const char *description; /* one line for --help and the README */
  /* Evaluate at the point r[3]: velocity v[3] (v_m), gradient
   * grad[9] with grad[3a+b] = d v_a / d x_b (v_m/d), Laplacian lap[3]
   * (v_m/d^2).  Any output may be NULL. */
  void (*eval)(const fib_flow *f, const double r[3], double v[3], double grad[9],
               double lap[3]);
} fib_flow_type;

/* An ambient flow: its type and amplitudes (unused ones are ignored). */
struct fib_flow {
  const fib_flow_type *type;
  double vm;         /* Poiseuille maximum velocity v_m (flow.vm) */
  double shear_rate; /* simple-shear rate gamma (flow.shear_rate), v_m/d */
  double h;          /* channel width (channel.h), d: Poiseuille profile */
};

extern const fib_flow_type fib_flow_none, fib_flow_shear, fib_flow_poiseuille;

/* NULL-terminated list of every flow type. */
extern const fib_flow_type *const fib_flow_types[];

/* The flow type named `name`, or NULL. */
const fib_flow_type *fib_flow_lookup(const char *name);

/* v0, grad v0 and Laplacian of v0 at r[3]; any output may be NULL. */
void fib_flow_eval(const fib_flow *f, const double r[3], double v[3], double grad[9],
                   double lap[3]);

/* Rate of strain E0 = (grad v0 + grad v0^T)/2 at r[3], E[9] row-major (v_m/d). */
void fib_flow_strain(const fib_flow *f, const double r[3], double E[9]);

/* Vorticity omega0 = curl v0 at r[3] (v_m/d). */
void fib_flow_vorticity(const fib_flow *f, const double r[3], double w[3]);

#ifdef __cplusplus
}
#endif

#endif
