/* mobility.c -- the rung registry and the generic parts of fib_mobility.h. */
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "mobility_internal.h"
#include "pair_dispatch.h"

extern const fib_mobility_type fib_mobility_free_draining, fib_mobility_rpy, fib_mobility_rpy_wall1,
    fib_mobility_rpy_wall2, fib_mobility_rpy_slit, fib_mobility_lub,
    fib_mobility_multipole;

/* Cheapest first; adding a rung adds one line here (style.md). */
const fib_mobility_type *const fib_mobility_registry[] = {
    &fib_mobility_free_draining,
    &fib_mobility_rpy,
    &fib_mobility_rpy_wall1,
    &fib_mobility_rpy_wall2,
    &fib_mobility_rpy_slit,
    &fib_mobility_lub,
    &fib_mobility_multipole,
    NULL,
};

const fib_mobility_type *fib_mobility_lookup(const char *name) {
  for (size_t i = 0; name && fib_mobility_registry[i]; i++)
    if (strcmp(fib_mobility_registry[i]->name, name) == 0) return fib_mobility_registry[i];
  return NULL;
}

/* doc/model.md section 10: auto is the far-field rung that models the scene's
 * walls: 0 -> rpy, 1 -> rpy-wall1, 2 -> rpy-wall2 (rpy if one is missing). */
const fib_mobility_type *fib_mobility_auto(const fib_scene *s) {
  static const char *const by_walls[3] = {"rpy", "rpy-wall1", "rpy-wall2"};
  const fib_mobility_type *T = NULL;
  if (s && s->walls >= 0 && s->walls <= 2) T = fib_mobility_lookup(by_walls[s->walls]);
  return T ? T : &fib_mobility_rpy;
}

fib_mobility *fib_mobility_alloc(const fib_mobility_type *T, size_t n, long walls, double h,
                                 const fib_flow *flow) {
  if (!T || n == 0) return NULL;
  fib_mobility *m = calloc(1, sizeof *m);
  if (!m) return NULL;
  m->type = T;
  m->n = n;
  m->walls = walls;
  m->h = h;
  m->a = FIB_BEAD_RADIUS;
  m->threads = 1;
  m->split[0] = 0;
  m->split[1] = n;
  if (flow) m->flow = *flow;
  else m->flow.type = &fib_flow_none;
  size_t ws = T->work_size ? T->work_size(n) : 0;
  m->work = ws ? calloc(1, ws) : NULL;
  m->scratch = malloc(6 * n * sizeof *m->scratch);
  if ((ws && !m->work) || !m->scratch || (T->init && T->init(m) != FIB_SUCCESS)) {
    fib_mobility_free(m);
    return NULL;
  }
  return m;
}

void fib_mobility_free(fib_mobility *m) {
  if (!m) return;
  free(m->work);
  free(m->scratch);
  free(m->tbuf);
  free(m);
}

int fib_mobility_set_threads(fib_mobility *m, int threads) {
  if (!m) return FIB_EINVAL;
  if (threads < 0) return FIB_ERANGE;
  int nt = threads;
  if (nt == 0) nt = m->n >= FIB_THREADS_AUTO_MIN_BEADS ? omp_get_max_threads() : 1;
  if (nt > FIB_THREADS_MAX) nt = FIB_THREADS_MAX;
  if ((size_t)nt > m->n) nt = (int)m->n;
  if (nt < 1) nt = 1;
  double *buf = NULL;
  /* one padded output block (pair_dispatch.h) per extra thread */
  const size_t tb = 3 * FIB_SOA_STRIDE(m->n);
  if (nt > 1 && !(buf = malloc((size_t)(nt - 1) * tb * sizeof *buf))) return FIB_ENOMEM;
  free(m->tbuf);
  m->tbuf = buf;
  m->threads = nt;
  /* Row i of the triangular pass has n - 1 - i pairs: cut where the running
   * count reaches t / nt of the total. */
  size_t n = m->n, total = n * (n - 1) / 2, acc = 0, i = 0;
  m->split[0] = 0;
  for (int t = 1; t < nt; t++) {
    size_t want = (size_t)((double)total * (double)t / (double)nt);
    while (i < n && acc < want) acc += n - 1 - i++;
    m->split[t] = i;
  }
  m->split[nt] = n;
  /* Start the thread pool now, not inside the first right-hand side (libgomp
   * allocates its threads at the first region of a size), and let each thread
   * touch its own buffer first. */
  if (nt > 1) {
#pragma omp parallel num_threads(nt)
    {
      int t = omp_get_thread_num();
      if (t > 0) memset(buf + (size_t)(t - 1) * tb, 0, tb * sizeof *buf);
    }
  }
  return FIB_SUCCESS;
}

int fib_mobility_threads(const fib_mobility *m) { return m ? m->threads : 1; }

int fib_mobility_configure(fib_mobility *m, const fib_scene *s, char *msg, size_t len) {
  if (!m || !s) return fib_error_raise(FIB_EINVAL, msg, len, "no rung instance or scene");
  return m->type->configure ? m->type->configure(m, s, msg, len) : FIB_SUCCESS;
}

int fib_mobility_apply(const fib_mobility *m, const double *r, const double *F, double *U) {
  return m->type->apply(m, r, F, U);
}

int fib_mobility_ambient(const fib_mobility *m, const double *r, double *U) {
  return m->type->ambient(m, r, U);
}

int fib_mobility_velocity(const fib_mobility *m, const double *r, const double *F,
                          double *U) {
  int st = m->type->apply(m, r, F, U);
  if (st) return st;
  /* The ambient part goes through the scratch so U = M F + U_amb needs no
   * second caller array. */
  double *amb = m->scratch;
  st = m->type->ambient(m, r, amb);
  if (st) return st;
  for (size_t i = 0; i < 3 * m->n; i++) U[i] += amb[i];
  return FIB_SUCCESS;
}

int fib_mobility_assemble(const fib_mobility *m, const double *r, double *M) {
  if (m->type->assemble) return m->type->assemble(m, r, M);
  /* Generic fallback (SUNDIALS style): column j of M is M e_j. */
  size_t d = 3 * m->n;
  double *e = m->scratch, *col = m->scratch + d;
  memset(e, 0, d * sizeof *e);
  for (size_t j = 0; j < d; j++) {
    e[j] = 1.0;
    int st = m->type->apply(m, r, e, col);
    e[j] = 0.0;
    if (st) return st;
    for (size_t i = 0; i < d; i++) M[i * d + j] = col[i];
  }
  return FIB_SUCCESS;
}

int fib_mobility_accepts(const fib_mobility_type *T, const fib_scene *s, char *msg,
                         size_t len) {
  if (!T) return fib_error_raise(FIB_ENAME, msg, len, "no such rung");
  return T->accepts ? T->accepts(s, msg, len) : FIB_SUCCESS;
}

void fib_mobility_faxen(const fib_mobility *m, const double *r, double *U) {
  double c = m->a * m->a / 6.0, v[3], lap[3];
  for (size_t i = 0; i < m->n; i++) {
    fib_flow_eval(&m->flow, r + 3 * i, v, NULL, lap);
    for (int p = 0; p < 3; p++) U[3 * i + p] = v[p] + c * lap[p];
  }
}

int fib_strain_is_xz(const double E[9]) {
  return E[0] == 0.0 && E[1] == 0.0 && E[3] == 0.0 && E[4] == 0.0 && E[5] == 0.0 && E[7] == 0.0 &&
         E[8] == 0.0 && E[2] == E[6];
}

/* ---- a scene's flow and mobility ----------------------------------------- */

int fib_scene_flow(const fib_scene *s, fib_flow *flow, char *msg, size_t len) {
  if (!s || !flow) return fib_error_raise(FIB_EINVAL, msg, len, "fib_scene_flow: NULL scene or flow");
  const fib_flow_type *T = fib_flow_lookup(s->flow_type);
  if (!T) return fib_error_raise(FIB_ENAME, msg, len, "flow.type = %s: unknown flow", s->flow_type);
  memset(flow, 0, sizeof *flow);
  flow->type = T;
  flow->vm = s->vm;
  flow->shear_rate = s->shear_rate;
  flow->h = s->h;
  return FIB_SUCCESS;
}

fib_mobility *fib_scene_mobility(const fib_scene *s, int *status, char *msg, size_t len) {
  int st;
  fib_mobility *m = NULL;
  fib_flow flow;
  const fib_mobility_type *T = NULL;
  if (!s || !s->rung_resolved[0]) {
    st = fib_error_raise(FIB_EINVAL, msg, len, "fib_scene_mobility: %s",
                         s ? "the scene was not validated (fib_scene_validate)" : "NULL scene");
    goto done;
  }
  if (!(T = fib_mobility_lookup(s->rung_resolved))) {
    st = fib_error_raise(FIB_ENAME, msg, len, "model.rung = %s: not a registered rung", s->rung_resolved);
    goto done;
  }
  if ((st = fib_mobility_accepts(T, s, msg, len)) || (st = fib_scene_flow(s, &flow, msg, len))) goto done;
  if (!(m = fib_mobility_alloc(T, fib_scene_beads(s), s->walls, s->h, &flow))) {
    st = fib_error_raise(FIB_ENOMEM, msg, len, "out of memory for model.rung = %s", T->name);
    goto done;
  }
  if ((st = fib_mobility_configure(m, s, msg, len))) goto done;
  if ((st = fib_mobility_set_threads(m, (int)s->threads)))
    fib_error_raise(st, msg, len, "run.threads = %ld: cannot set up the threads", s->threads);
done:
  if (st) {
    fib_mobility_free(m);
    m = NULL;
  }
  if (status) *status = st;
  return m;
}
