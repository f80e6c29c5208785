/* check_mobility.c -- the contract every rung of the ladder meets (fib_mobility.h).
 *
 * One battery runs over every entry of fib_mobility_registry (tcase_add_loop_test)
 * and skips what a rung's caps exclude.  Oracles, test by test:
 *   - symmetry M_ij = M_ji^T and positive definiteness (Cholesky, LAPACK dpotrf,
 *     and the smallest eigenvalue, dsyev): the mobility is the Gram matrix of a
 *     dissipative Stokes problem (doc/hydrodynamics.md section 1; doc/model.md 9);
 *   - linearity of apply, dense = matrix-free, own assembly = generic assembly:
 *     the header's definitions (fib_mobility.h);
 *   - one isolated bead: mu0 = 1/(6 pi eta a) = 1/3 (Stokes 1851; doc/model.md 1);
 *   - pair rungs in unbounded fluid: the Oseen tensor (1/(8 pi eta r))(I + r^r^)
 *     with the RPY correction (2a^2/(3r^2))(I - 3r^r^) (Rotne & Prager 1969),
 *     continuity at r = 2a; the rpy rung against doc/hydrodynamics.md section 1
 *     written out here, and its positive semi-definiteness for every
 *     configuration (Fourier/Gram form, ibid.);
 *   - ambient terms: Faxen's first law in plane Poiseuille flow,
 *     U = v0 + (a^2/6) lap v0 = 4 vm z(h - z)/h^2 - (4/3) vm a^2/h^2 in x
 *     (Faxen 1922; doc/model.md section 2, doc/hydrodynamics.md section 6).
 * Units: a = 0.5, eta = 1/pi, mu0 = 1/3 (doc/model.md section 1).
 */
#include <float.h>
#include <gsl/gsl_math.h>
#include <lapacke.h>
#include <string.h>
#include "fibtest.h"
#include "fib_mobility.h"
#include "fib_status.h"

#define NMAX 20
#define DMAX (3 * NMAX)

static const double A_BEAD = 0.5;   /* a, d */
static const double H_CHAN = 50.0;  /* channel width h, d */
static const double ETA = 1.0 / M_PI; /* viscosity in f0 units */

/* Bead counts of the random configurations (loop index = rung * NSIZES + size). */
static const size_t sizes[] = {2, 5, 20};
#define NSIZES (sizeof sizes / sizeof sizes[0])

static size_t n_rungs(void) {
  size_t n = 0;
  while (fib_mobility_registry[n]) n++;
  return n;
}

/* The walls a rung's instance is built with: the ones it models (a wall rung
 * refuses a scene without them, doc/model.md section 3), else none. */
static long rung_walls(const fib_mobility_type *T) {
  if (T->caps & FIB_MOB_WALL2) return 2;
  if (T->caps & FIB_MOB_WALL1) return 1;
  return 0;
}

static int models_walls(const fib_mobility_type *T) {
  return (T->caps & (FIB_MOB_WALL1 | FIB_MOB_WALL2)) != 0;
}

static fib_flow poiseuille(double vm) {
  fib_flow f;
  memset(&f, 0, sizeof f);
  f.type = &fib_flow_poiseuille;
  f.vm = vm;
  f.h = H_CHAN;
  return f;
}

static fib_mobility *make(const fib_mobility_type *T, size_t n, const fib_flow *flow) {
  fib_mobility *m = fib_mobility_alloc(T, n, rung_walls(T), H_CHAN, flow);
  ck_assert_msg(m != NULL, "%s: alloc of %zu beads failed", T->name, n);
  return m;
}

/* n bead centres in a box of side L = 2 n^(1/3) + 1.5 (so that neighbours at
 * 2a..3a, where the near-field branches matter, are common), no two closer than
 * dmin, heights in [5, 5 + L] (inside the channel, away from its walls).
 * Rejection sampling with the deterministic generator of fibtest.h. */
static void random_config(unsigned long long *seed, size_t n, double dmin, double *r) {
  double L = 2.0 * cbrt((double)n) + 1.5;
  for (size_t i = 0; i < n; i++) {
    int ok = 0;
    for (int tries = 0; tries < 100000 && !ok; tries++) {
      r[3 * i + 0] = L * (fib_test_uniform(seed) - 0.5);
      r[3 * i + 1] = L * (fib_test_uniform(seed) - 0.5);
      r[3 * i + 2] = 5.0 + L * fib_test_uniform(seed);
      ok = 1;
      for (size_t j = 0; j < i && ok; j++) {
        double d0 = r[3 * i] - r[3 * j], d1 = r[3 * i + 1] - r[3 * j + 1],
               d2 = r[3 * i + 2] - r[3 * j + 2];
        if (sqrt(d0 * d0 + d1 * d1 + d2 * d2) < dmin) ok = 0;
      }
    }
    ck_assert_msg(ok, "could not place bead %zu of %zu", i, n);
  }
}

static void random_vector(unsigned long long *seed, size_t m, double *x) {
  for (size_t i = 0; i < m; i++) x[i] = 2.0 * fib_test_uniform(seed) - 1.0;
}

static void random_unit(unsigned long long *seed, double e[3]) {
  double cz = 2.0 * fib_test_uniform(seed) - 1.0, ph = 2.0 * M_PI * fib_test_uniform(seed);
  double sz = sqrt(1.0 - cz * cz);
  e[0] = sz * cos(ph);
  e[1] = sz * sin(ph);
  e[2] = cz;
}

static double maxabs(const double *x, size_t m) {
  double s = 0.0;
  for (size_t i = 0; i < m; i++) s = fmax(s, fabs(x[i]));
  return s;
}

/* y = M x for the dense row-major d x d matrix; s[i] = sum_j |M_ij x_j|, the
 * rounding scale of component i. */
static void dense_mv(const double *M, size_t d, const double *x, double *y, double *s) {
  for (size_t i = 0; i < d; i++) {
    double acc = 0.0, sc = 0.0;
    for (size_t j = 0; j < d; j++) {
      acc += M[i * d + j] * x[j];
      sc += fabs(M[i * d + j] * x[j]);
    }
    y[i] = acc;
    if (s) s[i] = sc;
  }
}

/* Smallest eigenvalue of the symmetric d x d matrix M (LAPACK dsyev on a copy;
 * column-major, as the symmetric matrix is its own transpose: style.md). */
static double min_eigenvalue(const double *M, size_t d, double *max_ev) {
  static double C[DMAX * DMAX], w[DMAX];
  memcpy(C, M, d * d * sizeof *C);
  lapack_int info = LAPACKE_dsyev(LAPACK_COL_MAJOR, 'N', 'U', (lapack_int)d, C,
                                  (lapack_int)d, w);
  ck_assert_msg(info == 0, "dsyev info %d", (int)info);
  if (max_ev) *max_ev = w[d - 1];
  return w[0]; /* ascending order */
}

/* Decode the loop index and assemble M for a random non-overlapping configuration. */
static const fib_mobility_type *setup(int idx, size_t *n, double *r, double *M,
                                      unsigned long long *seed) {
  const fib_mobility_type *T = fib_mobility_registry[(size_t)idx / NSIZES];
  *n = sizes[(size_t)idx % NSIZES];
  *seed = 0x9E3779B97F4A7C15ULL ^ (unsigned long long)(idx + 1) * 1315423911ULL;
  random_config(seed, *n, 2.0 * A_BEAD, r);
  if (M) {
    fib_flow fl = poiseuille(1.0);
    fib_mobility *m = make(T, *n, &fl);
    ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
    fib_mobility_free(m);
  }
  return T;
}

/* ---- contract over every rung and every size ---- */

/* Oracle: reciprocal theorem (Lorentz), M_ij = M_ji^T, i.e. M symmetric. */
START_TEST(test_symmetric) {
  static double r[3 * NMAX], M[DMAX * DMAX];
  size_t n;
  unsigned long long seed;
  const fib_mobility_type *T = setup(_i, &n, r, M, &seed);
  size_t d = 3 * n;
  double sc = maxabs(M, d * d);
  ck_assert(sc > 0.0);
  for (size_t i = 0; i < d; i++)
    for (size_t j = i + 1; j < d; j++)
      ck_assert_msg(fabs(M[i * d + j] - M[j * d + i]) <= 1e-13 * sc,
                    "%s n=%zu: M[%zu][%zu]=%.17g, M[%zu][%zu]=%.17g", T->name, n, i, j,
                    M[i * d + j], j, i, M[j * d + i]);
}
END_TEST

/* Oracle: positive dissipation F.M.F > 0 (doc/hydrodynamics.md section 1):
 * Cholesky succeeds and the smallest eigenvalue is positive. */
START_TEST(test_positive_definite) {
  static double r[3 * NMAX], M[DMAX * DMAX], C[DMAX * DMAX];
  size_t n;
  unsigned long long seed;
  const fib_mobility_type *T = setup(_i, &n, r, M, &seed);
  size_t d = 3 * n;
  memcpy(C, M, d * d * sizeof *C);
  lapack_int info = LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)d, C, (lapack_int)d);
  ck_assert_msg(info == 0, "%s n=%zu: dpotrf info %d", T->name, n, (int)info);
  double lmax, lmin = min_eigenvalue(M, d, &lmax);
  ck_assert_msg(lmin > 0.0, "%s n=%zu: smallest eigenvalue %.6g (largest %.6g)", T->name, n,
                lmin, lmax);
}
END_TEST

/* Oracle: the header's U = M F is linear, M(alpha F + beta G) = alpha M F + beta M G. */
START_TEST(test_apply_linear) {
  static double r[3 * NMAX], F[DMAX], G[DMAX], H[DMAX], UF[DMAX], UG[DMAX], UH[DMAX];
  size_t n;
  unsigned long long seed;
  const fib_mobility_type *T = setup(_i, &n, r, NULL, &seed);
  size_t d = 3 * n;
  fib_flow fl = poiseuille(1.0);
  fib_mobility *m = make(T, n, &fl);
  random_vector(&seed, d, F);
  random_vector(&seed, d, G);
  const double al = 1.7, be = -0.35;
  for (size_t i = 0; i < d; i++) H[i] = al * F[i] + be * G[i];
  ck_assert_int_eq(fib_mobility_apply(m, r, F, UF), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_apply(m, r, G, UG), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_apply(m, r, H, UH), FIB_SUCCESS);
  double sc = fabs(al) * maxabs(UF, d) + fabs(be) * maxabs(UG, d);
  for (size_t i = 0; i < d; i++)
    ck_assert_msg(fabs(UH[i] - (al * UF[i] + be * UG[i])) <= 1e-13 * sc,
                  "%s n=%zu: component %zu: %.17g vs %.17g", T->name, n, i, UH[i],
                  al * UF[i] + be * UG[i]);
  fib_mobility_free(m);
}
END_TEST

/* Oracle: the dense matrix is the matrix of apply (fib_mobility.h). */
START_TEST(test_dense_matrix_free) {
  static double r[3 * NMAX], M[DMAX * DMAX], F[DMAX], U[DMAX], MF[DMAX], s[DMAX];
  size_t n;
  unsigned long long seed;
  const fib_mobility_type *T = setup(_i, &n, r, M, &seed);
  size_t d = 3 * n;
  fib_flow fl = poiseuille(1.0);
  fib_mobility *m = make(T, n, &fl);
  for (int rep = 0; rep < 3; rep++) {
    random_vector(&seed, d, F);
    ck_assert_int_eq(fib_mobility_apply(m, r, F, U), FIB_SUCCESS);
    dense_mv(M, d, F, MF, s);
    double sc = maxabs(s, d);
    for (size_t i = 0; i < d; i++)
      ck_assert_msg(fabs(U[i] - MF[i]) <= 1e-13 * sc, "%s n=%zu: U[%zu]=%.17g, (MF)=%.17g",
                    T->name, n, i, U[i], MF[i]);
  }
  fib_mobility_free(m);
}
END_TEST

/* Oracle: the generic column-by-column assembly of fib_mobility.c applied to a
 * copy of the type table without its own assembly (SUNDIALS-style fallback). */
START_TEST(test_generic_assembly) {
  static double r[3 * NMAX], M[DMAX * DMAX], Mg[DMAX * DMAX];
  size_t n;
  unsigned long long seed;
  const fib_mobility_type *T = setup(_i, &n, r, M, &seed);
  size_t d = 3 * n;
  fib_mobility_type G = *T;
  G.assemble = NULL;
  G.caps &= ~FIB_MOB_DENSE;
  fib_flow fl = poiseuille(1.0);
  fib_mobility *m = make(&G, n, &fl);
  ck_assert_int_eq(fib_mobility_assemble(m, r, Mg), FIB_SUCCESS);
  double sc = maxabs(M, d * d);
  for (size_t k = 0; k < d * d; k++)
    ck_assert_msg(fabs(Mg[k] - M[k]) <= 1e-13 * sc, "%s n=%zu: entry (%zu,%zu): %.17g vs %.17g",
                  T->name, n, k / d, k % d, Mg[k], M[k]);
  fib_mobility_free(m);
}
END_TEST

/* ---- contract over every rung ---- */

/* Oracle: Stokes drag of one sphere, U = F/(6 pi eta a) = F/3 in seed units
 * (equal up to the rounding of one product).  Wall rungs have no isolated
 * bead at finite height (their wall-receding limit is a ladder test). */
START_TEST(test_single_bead) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  if (models_walls(T)) return;
  const double mu0 = 1.0 / (6.0 * M_PI * ETA * A_BEAD);
  fib_ck_rel(mu0, 1.0 / 3.0, 4 * DBL_EPSILON);
  fib_flow fl = poiseuille(1.0);
  fib_mobility *m = make(T, 1, &fl);
  double r[3] = {0.3, -1.2, 17.0}, F[3] = {1.25, -0.7, 3.1}, U[3], M[9];
  /* multipole reaches Stokes's law through the Cholesky factors of its self block and of
   * the 6 x 6 resistance: the rounding of two solves, not of one product */
  const int solves = strcmp(T->name, "multipole") == 0;
  const double tol = solves ? 16 * DBL_EPSILON : 2 * DBL_EPSILON;
  ck_assert_int_eq(fib_mobility_apply(m, r, F, U), FIB_SUCCESS);
  for (int p = 0; p < 3; p++) fib_ck_rel(U[p], F[p] / 3.0, tol);
  ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
  for (int p = 0; p < 9; p++) {
    if (p % 4 == 0) fib_ck_rel(M[p], 1.0 / 3.0, tol);
    else ck_assert(solves ? fabs(M[p]) <= tol / 3.0 : M[p] == 0.0);
  }
  fib_mobility_free(m);
}
END_TEST

/* Oracle: definition U = M F + U_amb (fib_mobility.h): the same sums, so equal
 * bit for bit. */
START_TEST(test_velocity_is_apply_plus_ambient) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  unsigned long long seed = 77 + (unsigned long long)_i;
  const size_t n = 5;
  double r[3 * NMAX], F[DMAX], U[DMAX], MF[DMAX], amb[DMAX];
  random_config(&seed, n, 2.0 * A_BEAD, r);
  random_vector(&seed, 3 * n, F);
  fib_flow fl = poiseuille(1.0);
  fib_mobility *m = make(T, n, &fl);
  ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_apply(m, r, F, MF), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_ambient(m, r, amb), FIB_SUCCESS);
  for (size_t i = 0; i < 3 * n; i++)
    ck_assert_msg(U[i] == MF[i] + amb[i], "%s: U[%zu]=%.17g, MF+amb=%.17g", T->name, i, U[i],
                  MF[i] + amb[i]);
  fib_mobility_free(m);
}
END_TEST

/* Oracle: Faxen's first law for one free bead in plane Poiseuille flow,
 * U = 4 vm z (h - z)/h^2 - (4/3) vm a^2/h^2 in x, 0 in y and z (doc/model.md
 * section 2; doc/hydrodynamics.md section 6), to rounding.  Rungs that model a
 * wall's stresslet image add the wall lag of doc/model.md section 4: skipped. */
START_TEST(test_ambient_poiseuille_single_bead) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  if (models_walls(T) && (T->caps & FIB_MOB_STRESSLET)) return;
  const double vms[] = {1.0, 0.37};
  const double zs[] = {0.5, 3.0, 10.0, 17.3, 25.0, 32.0, 49.5};
  const double h = H_CHAN, a = A_BEAD;
  for (size_t k = 0; k < sizeof vms / sizeof *vms; k++) {
    fib_flow fl = poiseuille(vms[k]);
    fib_mobility *m = make(T, 1, &fl);
    for (size_t q = 0; q < sizeof zs / sizeof *zs; q++) {
      const double z = zs[q], vm = vms[k];
      double r[3] = {-4.0, 2.5, z}, U[3];
      ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
      double ux = 4.0 * vm * z * (h - z) / (h * h) - (4.0 / 3.0) * vm * a * a / (h * h);
      ck_assert_msg(fabs(U[0] - ux) <= 1e-14 * fabs(ux), "%s vm=%g z=%g: U_x=%.17g, Faxen %.17g",
                    T->name, vm, z, U[0], ux);
      ck_assert(U[1] == 0.0 && U[2] == 0.0);
    }
    fib_mobility_free(m);
  }
  /* the seed's number: the Faxen shift at the midplane is -1.333e-4 (doc/model.md 2) */
  fib_flow fl = poiseuille(1.0);
  fib_mobility *m = make(T, 1, &fl);
  double r[3] = {0.0, 0.0, 25.0}, U[3];
  ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
  ck_assert(fabs(U[0] - 1.0 + 1.3333e-4) < 1e-8);
  fib_mobility_free(m);
}
END_TEST

/* Oracle: without ambient flow there is no ambient term of any kind (v0 = 0,
 * so its Faxen correction and the strain the stresslets respond to vanish). */
START_TEST(test_ambient_none_zero) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  for (size_t k = 0; k < NSIZES; k++) {
    size_t n = sizes[k];
    unsigned long long seed = 1234 + 17 * (unsigned long long)k;
    double r[3 * NMAX], U[DMAX];
    random_config(&seed, n, 2.0 * A_BEAD, r);
    fib_flow none;
    memset(&none, 0, sizeof none);
    none.type = &fib_flow_none;
    fib_mobility *m = make(T, n, &none);
    for (size_t i = 0; i < 3 * n; i++) U[i] = 99.0; /* outputs are overwritten */
    ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
    for (size_t i = 0; i < 3 * n; i++)
      ck_assert_msg(U[i] == 0.0, "%s n=%zu: U_amb[%zu]=%.17g", T->name, n, i, U[i]);
    fib_mobility_free(m);
    /* the same with no flow given at all (fib_mobility_alloc: NULL means none) */
    m = fib_mobility_alloc(T, n, rung_walls(T), H_CHAN, NULL);
    ck_assert(m != NULL);
    ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
    for (size_t i = 0; i < 3 * n; i++) ck_assert(U[i] == 0.0);
    fib_mobility_free(m);
  }
}
END_TEST

/* Oracle: doc/model.md section 3 -- a rung accepts the scenes of the walls it
 * models, and every rung has a name, description and reference (libxc). */
START_TEST(test_type_table) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  ck_assert(T->name && T->name[0] && T->description && T->description[0] && T->reference &&
            T->reference[0]);
  ck_assert(T->apply != NULL && T->ambient != NULL);
  ck_assert(!(T->caps & FIB_MOB_DENSE) == !T->assemble);
  fib_fiber_spec fs;
  memset(&fs, 0, sizeof fs);
  fs.N = 20; fs.k = 10.0; fs.l0 = 1.05; fs.z0 = 10.0;
  fib_scene s;
  memset(&s, 0, sizeof s);
  s.n_fibers = 1; s.fiber = &fs; s.h = H_CHAN; s.walls = rung_walls(T); s.vm = 1.0;
  strcpy(s.flow_type, "poiseuille");
  strcpy(s.rung, T->name);
  char msg[256] = "";
  ck_assert_msg(fib_mobility_accepts(T, &s, msg, sizeof msg) == FIB_SUCCESS, "%s: %s", T->name,
                msg);
}
END_TEST

/* Oracle: fib_mobility.h / fib_scene.h (fib_rung_key) -- a rung's scene keys
 * are well-formed (section model, a number kind, every text, a default inside
 * its own range, no name another rung uses), the scene lists them, and
 * configuring an instance from a default scene leaves it as it was allocated
 * (the keys' defaults are the rung's own defaults), bit for bit. */
START_TEST(test_rung_keys) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  fib_scene *s = fib_scene_alloc();
  ck_assert_ptr_nonnull(s);
  for (const fib_rung_key *q = T->keys; q && q->key; q++) {
    ck_assert_msg(strncmp(q->key, "model.", 6) == 0 && q->key[6] && !strchr(q->key + 6, '.'),
                  "%s: key %s", T->name, q->key);
    ck_assert(q->kind == FIB_VALUE_REAL || q->kind == FIB_VALUE_INT);
    ck_assert(q->def && q->def[0] && q->valid && q->valid[0] && q->unit && q->meaning &&
              q->meaning[0]);
    double x = strtod(q->def, NULL);
    if (q->range & FIB_RANGE_GE) ck_assert_double_ge(x, q->lo);
    if (q->range & FIB_RANGE_GT) ck_assert_double_gt(x, q->lo);
    if (q->range & FIB_RANGE_LE) ck_assert_double_le(x, q->hi);
    if (q->range & FIB_RANGE_LT) ck_assert_double_lt(x, q->hi);
    for (size_t u = 0; fib_mobility_registry[u]; u++)
      for (const fib_rung_key *o = fib_mobility_registry[u]->keys; o && o->key; o++)
        ck_assert(o == q || strcmp(o->key, q->key) != 0);
    fib_scene_value v;
    ck_assert_int_eq(fib_scene_get(s, q->key, &v), FIB_SUCCESS);
    ck_assert_double_eq(v.x, x);
  }
  enum { n = 5 };
  double r[3 * n], M0[9 * n * n], M1[9 * n * n];
  unsigned long long seed = 7 + (unsigned long long)_i;
  random_config(&seed, n, 2.2 * A_BEAD, r);
  fib_flow fl = poiseuille(1.0);
  fib_mobility *m = make(T, n, &fl);
  ck_assert_int_eq(fib_mobility_assemble(m, r, M0), FIB_SUCCESS);
  char msg[256] = "";
  ck_assert_msg(fib_mobility_configure(m, s, msg, sizeof msg) == FIB_SUCCESS, "%s: %s", T->name,
                msg);
  ck_assert_int_eq(fib_mobility_assemble(m, r, M1), FIB_SUCCESS);
  ck_assert_int_eq(memcmp(M0, M1, sizeof M0), 0);
  fib_mobility_free(m);
  fib_scene_free(s);
}
END_TEST

/* ---- pair rungs ---- */

/* The pair block M_01 (U_0 from F_1) of two beads at r0 and r0 + dist e. */
static void pair_block(const fib_mobility_type *T, double dist, const double e[3], double B[9]) {
  double r[6] = {0.4, -0.3, 20.0, 0, 0, 0}, M[36];
  for (int p = 0; p < 3; p++) r[3 + p] = r[p] + dist * e[p];
  fib_flow fl = poiseuille(1.0);
  fib_mobility *m = make(T, 2, &fl);
  ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) B[3 * p + q] = M[p * 6 + 3 + q];
  fib_mobility_free(m);
}

static double frob(const double *A, int k) {
  double s = 0.0;
  for (int i = 0; i < k; i++) s += A[i] * A[i];
  return sqrt(s);
}

/* Oracle: Oseen far field.  The RPY correction to (1/(8 pi eta r))(I + r^r^) is
 * (1/(8 pi eta r))(2a^2/(3r^2))(I - 3r^r^); both tensors have Frobenius norm
 * sqrt 6, so the relative Frobenius error times r^2/a^2 is 2/3 + O(a^2/r^2)
 * for any unbounded rung whose far field is exact to O(r^-3) (Rotne & Prager
 * 1969; the exact two-sphere x12a, y12a agree to O(r^-7): doc/hydrodynamics.md 5). */
START_TEST(test_oseen_far_field) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  if (!(T->caps & FIB_MOB_PAIR) || models_walls(T)) return;
  unsigned long long seed = 4242 + (unsigned long long)_i;
  const double dists[] = {1e3, 1e4};
  double c[2];
  for (int rep = 0; rep < 3; rep++) {
    double e[3], B[9], O[9], D[9];
    random_unit(&seed, e);
    for (int k = 0; k < 2; k++) {
      double r = dists[k];
      pair_block(T, r, e, B);
      for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++) {
          O[3 * p + q] = ((p == q) + e[p] * e[q]) / (8.0 * M_PI * ETA * r);
          D[3 * p + q] = B[3 * p + q] - O[3 * p + q];
        }
      c[k] = frob(D, 9) / frob(O, 9) * r * r / (A_BEAD * A_BEAD);
      ck_assert_msg(fabs(c[k] - 2.0 / 3.0) <= 1e-6, "%s r=%g: error r^2/a^2 = %.10g, not 2/3",
                    T->name, r, c[k]);
    }
    /* bounded, and the error itself falls like r^-2: a factor 100 per decade */
    ck_assert(c[0] < 1.0 && c[1] < 1.0);
    double err_ratio = c[0] / (dists[0] * dists[0]) / (c[1] / (dists[1] * dists[1]));
    ck_assert_msg(fabs(err_ratio / 100.0 - 1.0) < 1e-5, "error ratio per decade %.10g", err_ratio);
  }
}
END_TEST

/* Oracle: the pair block is continuous where the overlap branch takes over
 * (doc/hydrodynamics.md section 1: "all three blocks are continuous at r = 2a").
 * A step of 2e-10 relative moves a smooth block by ~1e-10 relative. */
START_TEST(test_pair_continuous_at_contact) {
  const fib_mobility_type *T = fib_mobility_registry[_i];
  if (!(T->caps & FIB_MOB_PAIR) || models_walls(T)) return;
  unsigned long long seed = 99 + (unsigned long long)_i;
  {
    /* a rung without an overlap branch (multipole: its pair series needs r > 2a) must refuse
     * overlapping beads with FIB_ESOLVER rather than return numbers */
    double r[6] = {0.4, -0.3, 20.0, 0.4, -0.3, 20.0 + 2.0 * A_BEAD * (1.0 - 1e-10)}, M[36];
    fib_flow fl = poiseuille(1.0);
    fib_mobility *m = make(T, 2, &fl);
    int st = fib_mobility_assemble(m, r, M);
    fib_mobility_free(m);
    if (st == FIB_ESOLVER && strcmp(T->name, "multipole") == 0) return;
    ck_assert_int_eq(st, FIB_SUCCESS);
  }
  for (int rep = 0; rep < 4; rep++) {
    double e[3], Bm[9], Bp[9];
    random_unit(&seed, e);
    pair_block(T, 2.0 * A_BEAD * (1.0 - 1e-10), e, Bm);
    pair_block(T, 2.0 * A_BEAD * (1.0 + 1e-10), e, Bp);
    double sc = maxabs(Bp, 9);
    for (int p = 0; p < 9; p++)
      ck_assert_msg(fabs(Bm[p] - Bp[p]) <= 1e-9 * sc, "%s: entry %d jumps %.17g -> %.17g",
                    T->name, p, Bm[p], Bp[p]);
  }
}
END_TEST

/* ---- the rpy rung against its closed form ---- */

/* doc/hydrodynamics.md section 1, written out independently of rpy_kernels.h:
 *   r >= 2a: (1/(8 pi eta r)) [(1 + 2a^2/(3r^2)) I + (1 - 2a^2/r^2) r^r^]
 *   r <  2a: (1/(6 pi eta a)) [(1 - 9r/(32a)) I + (3r/(32a)) r^r^]. */
static void rpy_closed_form(double r, const double e[3], double B[9]) {
  const double a = A_BEAD;
  double cI, cR;
  if (r >= 2.0 * a) {
    cI = (1.0 + 2.0 * a * a / (3.0 * r * r)) / (8.0 * M_PI * ETA * r);
    cR = (1.0 - 2.0 * a * a / (r * r)) / (8.0 * M_PI * ETA * r);
  } else {
    cI = (1.0 - 9.0 * r / (32.0 * a)) / (6.0 * M_PI * ETA * a);
    cR = (3.0 * r / (32.0 * a)) / (6.0 * M_PI * ETA * a);
  }
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) B[3 * p + q] = cI * (p == q) + cR * e[p] * e[q];
}

/* Oracle: doc/hydrodynamics.md section 1 (RPY; overlap branch of Wajnryb et al.
 * 2013) at the distances its Fourier-integral check used, r/a = 0.3 ... 5. */
START_TEST(test_rpy_closed_form) {
  const fib_mobility_type *T = fib_mobility_lookup("rpy");
  ck_assert(T != NULL);
  const double s[] = {0.01, 0.3, 1.0, 1.5, 1.99, 2.0, 2.01, 2.1, 3.0, 5.0, 10.0};
  unsigned long long seed = 31337;
  for (size_t k = 0; k < sizeof s / sizeof *s; k++) {
    double e[3], B[9], R[9];
    random_unit(&seed, e);
    pair_block(T, s[k] * A_BEAD, e, B);
    rpy_closed_form(s[k] * A_BEAD, e, R);
    double sc = maxabs(R, 9);
    for (int p = 0; p < 9; p++)
      ck_assert_msg(fabs(B[p] - R[p]) <= 1e-14 * sc, "r/a=%g entry %d: %.17g vs %.17g", s[k], p,
                    B[p], R[p]);
  }
  /* coincident centres: the overlap branch at r = 0 is mu0 I (the bead's own) */
  double r[6] = {1, 2, 3, 1, 2, 3}, M[36];
  fib_mobility *m = fib_mobility_alloc(T, 2, 0, H_CHAN, NULL);
  ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) ck_assert(M[p * 6 + 3 + q] == (p == q ? M[0] : 0.0));
  fib_mobility_free(m);
}
END_TEST

/* Oracle: the RPY matrix is a Gram matrix (the Stokeslet averaged over both
 * sphere surfaces, doc/hydrodynamics.md section 1), hence positive semi-definite
 * for every configuration, overlapping or not.  Tolerance: rounding of an
 * eigenvalue computation, 1e-13 of the largest eigenvalue. */
START_TEST(test_rpy_psd_overlapping) {
  const fib_mobility_type *T = fib_mobility_lookup("rpy");
  ck_assert(T != NULL);
  static double r[3 * NMAX], M[DMAX * DMAX];
  unsigned long long seed = 2718281828ULL;
  for (int rep = 0; rep < 12; rep++) {
    size_t n = sizes[rep % NSIZES];
    /* dense clusters: box of side 0.6..1.5, so most pairs overlap */
    double L = 0.6 + 0.3 * (rep % 4);
    for (size_t i = 0; i < 3 * n; i++) r[i] = L * fib_test_uniform(&seed);
    if (rep == 0) memcpy(r + 3, r, 3 * sizeof *r); /* two coincident beads */
    fib_mobility *m = fib_mobility_alloc(T, n, 0, H_CHAN, NULL);
    ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
    double lmax, lmin = min_eigenvalue(M, 3 * n, &lmax);
    ck_assert_msg(lmin >= -1e-13 * lmax, "n=%zu L=%g: smallest eigenvalue %.6g of %.6g", n, L,
                  lmin, lmax);
    fib_mobility_free(m);
  }
}
END_TEST

/* ---- registry, auto, error paths ---- */

/* Oracle: libxc-style registry -- every name is found, unknown names are not. */
START_TEST(test_lookup) {
  size_t nr = n_rungs();
  ck_assert(nr >= 2);
  for (size_t i = 0; i < nr; i++) {
    ck_assert(fib_mobility_lookup(fib_mobility_registry[i]->name) == fib_mobility_registry[i]);
    for (size_t j = 0; j < i; j++)
      ck_assert_str_ne(fib_mobility_registry[i]->name, fib_mobility_registry[j]->name);
  }
  ck_assert(fib_mobility_lookup("nope") == NULL);
  ck_assert(fib_mobility_lookup("") == NULL);
  ck_assert(fib_mobility_lookup("RPY") == NULL);
  ck_assert(fib_mobility_lookup(NULL) == NULL);
  /* the contract names of doc/model.md section 3 that are registered today */
  ck_assert(fib_mobility_lookup("free") != NULL);
  ck_assert(fib_mobility_lookup("rpy") != NULL);
}
END_TEST

static int registered(const fib_mobility_type *T) {
  for (size_t i = 0; fib_mobility_registry[i]; i++)
    if (fib_mobility_registry[i] == T) return 1;
  return 0;
}

/* Oracle: doc/model.md sections 3 and 10 -- auto picks a registered far-field rung
 * that accepts the scene and models its walls when such a rung is registered;
 * with no wall rung registered, that is rpy. */
START_TEST(test_auto) {
  fib_fiber_spec fs;
  memset(&fs, 0, sizeof fs);
  fs.N = 20; fs.k = 10.0; fs.l0 = 1.05; fs.z0 = 10.0;
  int any_wall_rung = 0;
  for (size_t i = 0; fib_mobility_registry[i]; i++)
    any_wall_rung |= models_walls(fib_mobility_registry[i]);
  for (long w = 0; w <= 2; w++) {
    fib_scene s;
    memset(&s, 0, sizeof s);
    s.n_fibers = 1; s.fiber = &fs; s.h = H_CHAN; s.walls = w; s.vm = 1.0;
    strcpy(s.flow_type, w == 2 ? "poiseuille" : "shear");
    s.shear_rate = 0.1;
    strcpy(s.rung, "auto");
    const fib_mobility_type *T = fib_mobility_auto(&s);
    ck_assert(T != NULL);
    ck_assert_msg(registered(T), "walls=%ld: auto gave an unregistered rung", w);
    char msg[256] = "";
    ck_assert_msg(fib_mobility_accepts(T, &s, msg, sizeof msg) == FIB_SUCCESS, "walls=%ld %s: %s",
                  w, T->name, msg);
    ck_assert(T->caps & FIB_MOB_PAIR); /* a far-field rung, never free draining */
    if (!any_wall_rung) ck_assert_str_eq(T->name, "rpy");
  }
  ck_assert(fib_mobility_auto(NULL) != NULL);
}
END_TEST

/* Oracle: fib_mobility.h / style.md "Errors and ownership": free(NULL) does
 * nothing, alloc refuses nonsense with NULL, accepts(NULL) names the error. */
START_TEST(test_error_paths) {
  fib_mobility_free(NULL);
  ck_assert(fib_mobility_alloc(NULL, 3, 0, H_CHAN, NULL) == NULL);
  ck_assert(fib_mobility_alloc(fib_mobility_registry[0], 0, 0, H_CHAN, NULL) == NULL);
  char msg[128] = "";
  ck_assert_int_eq(fib_mobility_accepts(NULL, NULL, msg, sizeof msg), FIB_ENAME);
  ck_assert(msg[0] != '\0');
  msg[0] = '\0';
  ck_assert_int_eq(fib_mobility_configure(NULL, NULL, msg, sizeof msg), FIB_EINVAL);
  ck_assert(msg[0] != '\0');
}
END_TEST

/* fib_scene_mobility: the scene's rung, beads and flow in one call.  Oracles:
 * the free-draining rung's ambient velocity is the Faxen law of plane
 * Poiseuille flow, v0 + (a^2/6) lap v0 = 4 vm z (h - z)/h^2 - vm/(3 h^2) at
 * a = 1/2, and its mobility is mu0 = 1/3 on the diagonal (doc/model.md 3). */
START_TEST(test_scene_mobility) {
  char msg[256], bad[64];
  int st = -1;
  fib_scene *s = fib_scene_alloc();
  ck_assert_ptr_nonnull(s);
  ck_assert_ptr_null(fib_scene_mobility(s, &st, msg, sizeof msg)); /* not validated */
  ck_assert_int_eq(st, FIB_EINVAL);
  ck_assert_ptr_null(fib_scene_mobility(NULL, &st, msg, sizeof msg));
  ck_assert_int_eq(st, FIB_EINVAL);
  ck_assert_int_eq(fib_scene_set(s, "fiber.N", "4", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(s, "fiber.z0", "12", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(s, "flow.vm", "2", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(s, "model.rung", "free", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg), FIB_SUCCESS);
  fib_mobility *m = fib_scene_mobility(s, &st, msg, sizeof msg);
  ck_assert_msg(m != NULL, "%s", msg);
  ck_assert_int_eq(st, FIB_SUCCESS);
  ck_assert_str_eq(m->type->name, "free");
  ck_assert_uint_eq(m->n, 4);
  double r[12], U[12], M[144], h = s->h, vm = 2.0;
  fib_scene_initial_positions(s, r);
  ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
  for (size_t i = 0; i < 4; i++) {
    double z = r[3 * i + 2], want = 4.0 * vm * z * (h - z) / (h * h) - vm / (3.0 * h * h);
    ck_assert_double_eq_tol(U[3 * i], want, 1e-14);
    ck_assert_double_eq_tol(U[3 * i + 1], 0.0, 1e-15);
  }
  ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
  for (size_t i = 0; i < 12; i++)
    for (size_t j = 0; j < 12; j++) ck_assert_double_eq_tol(M[12 * i + j], i == j ? 1.0 / 3.0 : 0.0, 1e-15);
  fib_mobility_free(m);
  /* auto resolves to the far-field rung of the walls (two walls by default). */
  ck_assert_int_eq(fib_scene_set(s, "model.rung", "auto", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg), FIB_SUCCESS);
  m = fib_scene_mobility(s, &st, msg, sizeof msg);
  ck_assert_msg(m != NULL, "%s", msg);
  ck_assert_str_eq(m->type->name, "rpy-wall2");
  fib_mobility_free(m);
  fib_scene_free(s);
}
END_TEST

static Suite *mobility_suite(void) {
  Suite *s = suite_create("mobility");
  int nr = (int)n_rungs();
  TCase *tc = tcase_create("contract");
  tcase_add_loop_test(tc, test_symmetric, 0, nr * (int)NSIZES);
  tcase_add_loop_test(tc, test_positive_definite, 0, nr * (int)NSIZES);
  tcase_add_loop_test(tc, test_apply_linear, 0, nr * (int)NSIZES);
  tcase_add_loop_test(tc, test_dense_matrix_free, 0, nr * (int)NSIZES);
  tcase_add_loop_test(tc, test_generic_assembly, 0, nr * (int)NSIZES);
  tcase_add_loop_test(tc, test_single_bead, 0, nr);
  tcase_add_loop_test(tc, test_velocity_is_apply_plus_ambient, 0, nr);
  tcase_add_loop_test(tc, test_ambient_poiseuille_single_bead, 0, nr);
  tcase_add_loop_test(tc, test_ambient_none_zero, 0, nr);
  tcase_add_loop_test(tc, test_type_table, 0, nr);
  tcase_add_loop_test(tc, test_rung_keys, 0, nr);
  tcase_add_loop_test(tc, test_oseen_far_field, 0, nr);
  tcase_add_loop_test(tc, test_pair_continuous_at_contact, 0, nr);
  suite_add_tcase(s, tc);
  TCase *tr = tcase_create("rpy");
  tcase_add_test(tr, test_rpy_closed_form);
  tcase_add_test(tr, test_rpy_psd_overlapping);
  suite_add_tcase(s, tr);
  TCase *tg = tcase_create("registry");
  tcase_add_test(tg, test_lookup);
  tcase_add_test(tg, test_auto);
  tcase_add_test(tg, test_error_paths);
  tcase_add_test(tg, test_scene_mobility);
  suite_add_tcase(s, tg);
  return s;
}

FIB_CHECK_MAIN(mobility_suite)
