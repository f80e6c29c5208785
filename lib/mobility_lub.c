/* mobility_lub.c -- the `lub` rung: FT-level Stokesian dynamics, i.e. the far-field
 * hydrodynamics corrected by the exact two-sphere and sphere-wall near fields
 * (doc/accuracy.md "Why lub matters for fibers"; after Durlofsky, Brady & Bossis, J. Fluid Mech.
 * 180, 21, 1987; walls: Swan & Brady, Phys. Fluids 19, 113306, 2007, Eq. 19).
 *
 * Resistance (torques and rotations included; lib/lub_farfield.h for M^far):
 *   R = (M^far)^-1 + sum_pairs w(r/a) (R^2B - R^2B,far) + sum_beads,walls w(z/a) (R^W - R^W,far)
 *   M^far     6n x 6n FT grand mobility of the rung auto picks for the walls (rpy,
 *             rpy-wall1, rpy-wall2: doc/model.md 3), its translational block taken from
 *             that rung itself, damped and clamped as it is;
 *   R^2B      exact 12 x 12 two-sphere resistance from the JO functions (lub_functions.h;
 *             Jeffrey & Onishi 1984: A = 6 pi eta a [X^A dd + Y^A (I - dd)],
 *             B = 4 pi eta a^2 Y^B eps.d, C = 8 pi eta a^3 [X^C dd + Y^C (I - dd)]);
 *   R^2B,far  inverse of the two-body restriction of the SAME far-field model for the
 *             problem R^2B solves -- two spheres in unbounded fluid, i.e. RPY (inverted
 *             mode by mode, fib_lub_pair_invert), so nothing is counted twice;
 *   R^W       exact 6 x 6 sphere-wall resistance (Brenner; O'Neill / Dean-O'Neill
 *             corrected; Jeffery: lub_functions.h), per modelled wall;
 *   R^W,far   inverse of the one-bead one-wall restriction of M^far (the RPY-Blake self
 *             block of that wall, damped as in M^far: fib_lub_far_wall_self);
 *   w         the C^1 tapers of lib/lub_rung.h (pair 6a, wall 4a by default).
 * Gaps below FIB_LUB_GAP_MIN are evaluated at it (pairs overlapping or touching,
 * beads touching a wall), the far parts at the true geometry.
 *
 * Equations of motion (Durlofsky, Brady & Bossis 1987; doc/model.md section 8).  Torque-free beads
 * under the forces F in the ambient flow v0.  The far-field part resists motion
 * relative to what the far-field model gives a free bead, V^f = (Omega^f, U^f):
 *   U^f = v0 + Faxen + the one-step stresslet couplings with their wall images (the
 *         far-field rung's own ambient term);
 *   Omega^f = omega0/2 + the rotlets of the other beads' stresslets and, with walls,
 *         the images of every stresslet (rpy_kernels.h, wall_kernels.h: far_spin).
 * The near-field correction of a close pair c acts on the beads' motion relative to
 * the ambient flow at their centres, V_inf = (omega0/2, v0 + Faxen) (Batchelor & Green 1972),
 * and carries the strain drive of the exact two-sphere problem less the far field's
 * own (pair_strain: Phi^2B from X^G, Y^G, Y^H in the strain E_c at the pair's
 * midpoint, minus R^2B,far W^far with the far field's own strains at the beads and
 * its wall damping b_i b_j), so that an isolated pair inside the cutoff is exactly
 * the two-sphere problem in a linear flow (Batchelor & Green 1972;
 * tests/check_lub_flow.c).  In Poiseuille flow the strain varies across a pair by
 * O(r/h): E_c and the per-bead strains differ by that much, a model choice.
 *   (M^far)^-1 (V - V^f) + sum_c [dR_c (V - V_inf) - dG_c] = (F, 0),
 *   dG_c = w (Phi^2B_c - b_i b_j R^2B,far W^far_c);
 * a bead-wall gap resists the bead's motion relative to the wall (v0 on the wall
 * plane, no spin; the sphere-in-shear wall functions are not modelled, see below).
 * With b = sum_c (dR_c delta_c - dG_c), delta_c = V^f - V_inf:
 *   R (V - V^f) = (F, 0) - b,
 * and, ordering the unknowns (Omega, U) and eliminating Omega (Schur complement):
 *   U = U^f + M_eff F - [R^-1 b]_U,   M_eff = S^-1,   S = R_UU - R_UO R_OO^-1 R_OU,
 * M_eff being the UU block of R^-1 (the torque-free translational mobility): apply
 * gives M_eff F, ambient U^f - [R^-1 b]_U.  The far field is FT with one-step
 * stresslets (not a self-consistent FTS far field): its stresslets are those of
 * isolated spheres, corrected pair by pair inside the cutoff.  Measured consequence
 * (doc/accuracy.md, "lub against a multipole solution"): exact for two spheres; for a straight 20-bead chain aligned with a
 * shear flow, 25 % faster rotation than HYDROLIB's multipole solution, where an FTS
 * far field (tests/lubmodel_fts.py) is still 14 % off.
 * Walls: the bead-wall correction is exact for the bead's own motion (squeeze,
 * shear, rolling) and holds a bead fixed at a wall in shear with 2-3 % of Goldman,
 * Cox & Brenner's force (tests/check_lub.c), but the sphere-in-shear wall functions
 * (the strain drive near a wall) are not modelled: the seed's fibers stay more than
 * 4a from the walls, where the correction is off.
 * The test-only switch fib_lub_set_strain_coupling(m, 0) restores the earlier
 * coupling (near field on the rigid part of the flow about the pair's mean U^f, no
 * strain drive, Omega^f = omega0/2), so tests can show what the coupling does.
 *
 * Linear algebra (LAPACK, column-major, nothing allocated per call): dpotrf + dpotri
 * invert M^far, the corrections are added (both triangles), one dpotrf of R
 * leaves the Cholesky factor of S in its trailing 3n x 3n block, dpotri of that block
 * gives M_eff; the ambient term reuses L (dtrtrs with L11, a product with L21).  The
 * factorisation is cached for the last positions (apply, ambient, assemble and
 * repeated calls at one configuration reuse it), which makes an instance unsafe to
 * share between threads.  Cost ~ 300 n^3 flops; with no gap inside the cutoffs the
 * rung calls its far-field rung directly (and equals it exactly). */
#include <lapacke.h>
#include <math.h>
#include <string.h>
#include "fib_mobility.h"
#include "fib_status.h"
#include "lub_farfield.h"
#include "lub_functions.h"
#include "lub_rung.h"
#include "mobility_internal.h"
#include "rpy_kernels.h"
#include "wall_kernels.h"

extern const fib_mobility_type fib_mobility_rpy, fib_mobility_rpy_wall1, fib_mobility_rpy_wall2;

const fib_mobility_type *fib_lub_far_type(long walls) {
  switch (walls) {
    case 0: return &fib_mobility_rpy;
    case 1: return &fib_mobility_rpy_wall1;
    case 2: return &fib_mobility_rpy_wall2;
    default: return NULL;
  }
}

/* ---- workspace ----
 * [far-field rung's workspace][lub_state][G 36n^2][Me 9n^2][rc 3n][xt 3n][xm 3n][b n]
 * [om 3n][bv 6n][y 3n][pc 10 PAIR_CACHE_PER_BEAD n][E 9n][Ui 3n][Oi 3n]
 * The far-field rung's own operations run on this instance, so its workspace comes
 * first (m->work is what they use). */
typedef struct lub_state {
  int configured;                             /* 0: the defaults of lub_rung.h */
  int strain_off;                             /* test-only: no strain coupling */
  double pair_cut, pair_taper, wall_cut, wall_taper;
  int cached;   /* rc holds the positions of the result below */
  int far_only; /* no gap inside the cutoffs: the far-field rung answers */
  int pc_ok;    /* pc holds w dX of every pair inside the cutoff, in loop order */
} lub_state;

/* Pairs whose coefficients are kept between the resistance and the ambient term
 * (beyond it the ambient term evaluates the series again). */
#define PAIR_CACHE_PER_BEAD 16

static size_t round64(size_t x) { return (x + 63u) & ~(size_t)63u; }

static size_t far_bytes(size_t n) {
  size_t w = 0;
  for (long k = 0; k <= 2; k++) {
    const fib_mobility_type *T = fib_lub_far_type(k);
    size_t s = T->work_size ? T->work_size(n) : 0;
    if (s > w) w = s;
  }
  return round64(w);
}

static size_t lub_work_size(size_t n) {
  return far_bytes(n) + round64(sizeof(lub_state)) +
         (45 * n * n + (37 + FIB_LUB_PAIR_N * PAIR_CACHE_PER_BEAD) * n) * sizeof(double);
}

typedef struct lub_view {
  lub_state *st;
  double *G, *Me, *rc, *xt, *xm, *b, *om, *bv, *y, *pc, *E, *Ui, *Oi;
} lub_view;

static lub_view view(const fib_mobility *m) {
  size_t n = m->n;
  char *w = m->work;
  lub_view v;
  v.st = (lub_state *)(void *)(w + far_bytes(n));
  v.G = (double *)(void *)(w + far_bytes(n) + round64(sizeof(lub_state)));
  v.Me = v.G + 36 * n * n;
  v.rc = v.Me + 9 * n * n;
  v.xt = v.rc + 3 * n;
  v.xm = v.xt + 3 * n;
  v.b = v.xm + 3 * n;
  v.om = v.b + n;
  v.bv = v.om + 3 * n;
  v.y = v.bv + 6 * n;
  v.pc = v.y + 3 * n;
  v.E = v.pc + FIB_LUB_PAIR_N * PAIR_CACHE_PER_BEAD * n;
  v.Ui = v.E + 9 * n;
  v.Oi = v.Ui + 3 * n;
  if (!v.st->configured) {
    v.st->configured = 1;
    v.st->pair_cut = FIB_LUB_PAIR_CUTOFF;
    v.st->pair_taper = FIB_LUB_PAIR_TAPER;
    v.st->wall_cut = FIB_LUB_WALL_CUTOFF;
    v.st->wall_taper = FIB_LUB_WALL_TAPER;
  }
  return v;
}

int fib_lub_set_cutoffs(fib_mobility *m, double pair_cut, double pair_taper, double wall_cut,
                        double wall_taper) {
  if (!m || m->type != &fib_mobility_lub) return FIB_EINVAL;
  if (!(pair_taper >= 0.0) || !(wall_taper >= 0.0) || !(pair_cut - pair_taper >= 2.0) ||
      !(wall_cut - wall_taper >= 1.0) || !(wall_cut <= 1.0 + FIB_LUB_WALL_EPS_MAX) || !isfinite(pair_cut))
    return FIB_ERANGE;
  lub_view v = view(m);
  v.st->pair_cut = pair_cut;
  v.st->pair_taper = pair_taper;
  v.st->wall_cut = wall_cut;
  v.st->wall_taper = wall_taper;
  v.st->cached = 0;
  return FIB_SUCCESS;
}

int fib_lub_set_strain_coupling(fib_mobility *m, int on) {
  if (!m || m->type != &fib_mobility_lub) return FIB_EINVAL;
  lub_view v = view(m);
  v.st->strain_off = !on;
  v.st->cached = 0;
  return FIB_SUCCESS;
}

/* Height of bead i over wall k (0: z = 0, 1: z = h), in units of a. */
static double wall_height(const fib_mobility *m, const double *r, size_t i, int k) {
  return (k ? m->h - r[3 * i + 2] : r[3 * i + 2]) / m->a;
}

static double pair_distance(const double *xt, size_t i, size_t j, double d[3]) {
  for (int p = 0; p < 3; p++) d[p] = xt[3 * j + p] - xt[3 * i + p];
  return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

/* Does any pair or bead-wall gap lie inside its cutoff? */
static int any_close(const fib_mobility *m, const double *r, const lub_view *v) {
  size_t n = m->n;
  for (int k = 0; k < (int)m->walls; k++)
    for (size_t i = 0; i < n; i++)
      if (wall_height(m, r, i, k) < v->st->wall_cut) return 1;
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      double d[3];
      if (pair_distance(v->xt, i, j, d) < v->st->pair_cut * m->a) return 1;
    }
  return 0;
}

/* G(gi[P], gi[Q]) += D[P][Q] for the k x k block D (both triangles of G: the
 * symmetry of R is then a property of the blocks, which tests/check_lub.c checks). */
static void scatter(double *G, size_t ld, const size_t *gi, int k, const double *D) {
  for (int P = 0; P < k; P++)
    for (int Q = 0; Q < k; Q++) G[gi[P] + gi[Q] * ld] += D[k * P + Q];
}

/* In-place inverse of the k x k matrix A (row-major; Gauss-Jordan, partial pivoting). */
static int small_inverse(int k, double *A) {
  int piv[12];
  for (int c = 0; c < k; c++) {
    int p = c;
    for (int i = c + 1; i < k; i++)
      if (fabs(A[k * i + c]) > fabs(A[k * p + c])) p = i;
    if (!(fabs(A[k * p + c]) > 0.0)) return FIB_ESOLVER;
    piv[c] = p;
    if (p != c)
      for (int j = 0; j < k; j++) {
        double t = A[k * c + j];
        A[k * c + j] = A[k * p + j];
        A[k * p + j] = t;
      }
    double inv = 1.0 / A[k * c + c];
    A[k * c + c] = 1.0;
    for (int j = 0; j < k; j++) A[k * c + j] *= inv;
    for (int i = 0; i < k; i++) {
      if (i == c) continue;
      double f = A[k * i + c];
      A[k * i + c] = 0.0;
      for (int j = 0; j < k; j++) A[k * i + j] -= f * A[k * c + j];
    }
  }
  for (int c = k - 1; c >= 0; c--)
    if (piv[c] != c)
      for (int i = 0; i < k; i++) {
        double t = A[k * i + c];
        A[k * i + c] = A[k * i + piv[c]];
        A[k * i + piv[c]] = t;
      }
  return FIB_SUCCESS;
}

/* Xf[10] = the resistance functions of the far-field model's two-body restriction
 * (RPY inverted mode by mode) at s = r/a. */
static int pair_far(double s, double Xf[FIB_LUB_PAIR_N]) {
  double x[FIB_LUB_PAIR_N];
  fib_lub_pair_rpy(s, x);
  return fib_lub_pair_invert(x, Xf, 1) ? -FIB_ESOLVER : FIB_SUCCESS;
}

/* The correction block of pair (i, j), D[144] = w (R^2B - R^2B,far) in the local
 * order (Omega_i, Omega_j, U_i, U_j), and its global indices gi[12]; dX[10] = the
 * scalar coefficients w (X - X^far), computed unless `have`.  Returns 1 if the pair is
 * inside the cutoff, 0 if not, -FIB_ESOLVER if the far-field two-body matrix cannot
 * be inverted. */
static int pair_block(const fib_mobility *m, const lub_view *v, size_t i, size_t j, double D[144],
                      size_t gi[12], double dX[FIB_LUB_PAIR_N], int have) {
  const size_t n = m->n;
  const double a = m->a;
  double d[3], r = pair_distance(v->xt, i, j, d), s = r / a;
  double w = fib_lub_taper(s, v->st->pair_cut, v->st->pair_taper);
  if (w == 0.0) return 0;
  if (!(r > 0.0)) return -FIB_ESOLVER;
  if (!have) {
    double X[FIB_LUB_PAIR_N], Xf[FIB_LUB_PAIR_N];
    fib_lub_pair_exact(s - 2.0, X);
    if (pair_far(s, Xf)) return -FIB_ESOLVER;
    for (int k = 0; k < FIB_LUB_PAIR_N; k++) dX[k] = w * (X[k] - Xf[k]);
  }
  for (int p = 0; p < 3; p++) d[p] /= r; /* unit vector from bead i (1) to j (2) */
  fib_lub_pair_matrix(a, dX, d, D);
  for (int p = 0; p < 3; p++) {
    gi[p] = 3 * i + (size_t)p;
    gi[3 + p] = 3 * j + (size_t)p;
    gi[6 + p] = 3 * n + 3 * i + (size_t)p;
    gi[9 + p] = 3 * n + 3 * j + (size_t)p;
  }
  return 1;
}

/* The strain drive of pair (i, j) at centre distance s = r/a, d the unit vector
 * from i to j: G[12] = w (Phi^2B - R^2B,far W^far), local order (T_i, T_j, F_i, F_j),
 * where
 *   Phi^2B  = the exact hydrodynamic torques and forces on the two spheres held
 *     fixed in the pure strain Ec about their midpoint, beyond those of the ambient
 *     velocity at their centres (Kim & Karrila 1991 section 11.3; the G-tilde, H-tilde
 *     blocks with X^G, Y^G, Y^H: lub_functions.h):
 *       F_i = 4 pi eta a^2 [(X11G - X12G)(d.E.d) d + 2 (Y11G - Y12G)(E.d - (d.E.d) d)],
 *       F_j = -F_i,   T_i = T_j = 8 pi eta a^3 2 (Y11H + Y12H) d x (E.d);
 *   W^far   = the far field's own two-body disturbance (Omega_i, Omega_j, U_i, U_j):
 *     each bead's stresslet flow and rotlet at the other (rpy_kernels.h), with the
 *     strains Ei, Ej the far field gives the beads, so that R^2B,far W^far is exactly
 *     the strain drive the far-field model holds for this pair (ref 5.5, nothing
 *     counted twice);
 *   Xf[10]  = the far-field resistance functions (pair_far), bb = b_i b_j the wall
 *     damping of the far field's pair terms. */
static void pair_strain(double a, double s, double w, const double d[3], const double Xf[FIB_LUB_PAIR_N],
                        const double Ec[9], const double Ei[9], const double Ej[9], double bb,
                        double G[12]) {
  double Gx[FIB_LUB_STRAIN_N], Rf[144], W[12], nd[3], al, be;
  fib_lub_strain_exact(s - 2.0, Gx);
  fib_lub_strain_drive(a, Gx[FIB_LUB_XG11] - Gx[FIB_LUB_XG12], Gx[FIB_LUB_YG11] - Gx[FIB_LUB_YG12],
                       Gx[FIB_LUB_YH11] + Gx[FIB_LUB_YH12], d, Ec, G);
  /* The far field's two-body disturbance: on i from j (r^ = x_i - x_j = -d), on j
   * from i (r^ = d); the rotlet is even in r^, the stresslet flow odd. */
  const double r = s * a, mu = fib_rpy_stresslet_rot(r, a);
  fib_rpy_stresslet(r, a, &al, &be);
  for (int p = 0; p < 3; p++) nd[p] = -d[p];
  fib_rpy_stresslet_rot_apply(mu, nd, Ej, W);
  fib_rpy_stresslet_rot_apply(mu, d, Ei, W + 3);
  fib_rpy_stresslet_apply(al, be, nd, Ej, W + 6);
  fib_rpy_stresslet_apply(al, be, d, Ei, W + 9);
  fib_lub_pair_matrix(a, Xf, d, Rf);
  for (int P = 0; P < 12; P++) {
    double acc = 0.0;
    for (int Q = 0; Q < 12; Q++) acc += Rf[12 * P + Q] * W[Q];
    G[P] = w * (G[P] - bb * acc);
  }
}

/* The correction block of bead i and wall k (0: z = 0, 1: z = h), D[36] =
 * w (R^W - R^W,far) in the local order (Omega_i, U_i), global indices gi[6].  Returns
 * as pair_block. */
static int wall_block(const fib_mobility *m, const double *r, const lub_view *v, size_t i, int k,
                      double D[36], size_t gi[6]) {
  const size_t n = m->n;
  const double a = m->a, cA = 6.0 * a, cB = 4.0 * a * a, cC = 8.0 * a * a * a;
  double hh = wall_height(m, r, i, k), w = fib_lub_taper(hh, v->st->wall_cut, v->st->wall_taper);
  if (w == 0.0) return 0;
  double W[FIB_LUB_WALL_N], Rf[36];
  fib_lub_wall_exact(hh - 1.0, W);
  fib_lub_far_wall_self(a, k ? v->xm + 3 * i : v->xt + 3 * i, v->b[i], k, Rf);
  if (small_inverse(6, Rf)) return -FIB_ESOLVER;
  /* Exact R^W (lub_functions.h): F = 6 pi eta a [F* U_par + lambda_perp U_z]
   * + s 8 pi eta a^2 G* z^ x Omega, T = -s 8 pi eta a^2 G* z^ x U + 8 pi eta a^3
   * [G_r Omega_par + Z_r Omega_z], s = +1 for the wall below the bead, -1 above
   * (the mirror image, det P = -1, doc/hydrodynamics.md 3.1). */
  const double Z[9] = {0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0}; /* [z^ x] */
  const double cpl = (k ? -1.0 : 1.0) * 2.0 * cB * W[FIB_LUB_W_GSTAR];
  memset(D, 0, 36 * sizeof *D);
  for (int p = 0; p < 3; p++) {
    D[6 * p + p] = cC * (p < 2 ? W[FIB_LUB_W_GROT] : W[FIB_LUB_W_ZROT]);
    D[6 * (3 + p) + 3 + p] = cA * (p < 2 ? W[FIB_LUB_W_FSTAR] : W[FIB_LUB_W_PERP]);
    for (int q = 0; q < 3; q++) {
      D[6 * (3 + p) + q] = cpl * Z[3 * p + q]; /* F_p from Omega_q */
      D[6 * q + 3 + p] = cpl * Z[3 * p + q];   /* T_q from U_p */
    }
  }
  for (int e = 0; e < 36; e++) D[e] = w * (D[e] - Rf[e]);
  for (int p = 0; p < 3; p++) {
    gi[p] = 3 * i + (size_t)p;
    gi[3 + p] = 3 * n + 3 * i + (size_t)p;
  }
  return 1;
}

/* Every correction block added to G. */
static int add_corrections(const fib_mobility *m, const double *r, const lub_view *v) {
  const size_t n = m->n, ld = 6 * n, cap = PAIR_CACHE_PER_BEAD * n;
  double D[144], dX[FIB_LUB_PAIR_N];
  size_t gi[12], np = 0;
  v->st->pc_ok = 0;
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      int on = pair_block(m, v, i, j, D, gi, dX, 0);
      if (on < 0) return -on;
      if (!on) continue;
      scatter(v->G, ld, gi, 12, D);
      if (np < cap) memcpy(v->pc + FIB_LUB_PAIR_N * np, dX, sizeof dX);
      np++;
    }
  v->st->pc_ok = np <= cap;
  for (int k = 0; k < (int)m->walls; k++)
    for (size_t i = 0; i < n; i++) {
      int on = wall_block(m, r, v, i, k, D, gi);
      if (on < 0) return -on;
      if (on) scatter(v->G, ld, gi, 6, D);
    }
  return FIB_SUCCESS;
}

/* G (both triangles) = R at positions r, the geometry in v computed. */
static int build_resistance(const fib_mobility *m, const double *r, const lub_view *v) {
  const fib_mobility_type *far = fib_lub_far_type(m->walls);
  const size_t n = m->n;
  const lapack_int N6 = (lapack_int)(6 * n);
  int st = far->assemble(m, r, v->Me); /* the far-field rung's own translational block */
  if (st) return st;
  fib_lub_far_grand(n, m->a, m->walls, v->xt, v->xm, v->b, v->Me, v->G);
  if (LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', N6, v->G, N6) != 0) return FIB_ESOLVER;
  if (LAPACKE_dpotri_work(LAPACK_COL_MAJOR, 'L', N6, v->G, N6) != 0) return FIB_ESOLVER;
  const size_t ld = 6 * n;
  for (size_t j = 0; j < ld; j++) /* dpotri leaves the lower triangle: mirror it */
    for (size_t i = j + 1; i < ld; i++) v->G[j + i * ld] = v->G[i + j * ld];
  return add_corrections(m, r, v);
}

/* Make the cached result valid for positions r. */
static int prepare(const fib_mobility *m, const double *r, lub_view *v) {
  const size_t n = m->n, d = 3 * n, ld = 6 * n;
  if (!fib_lub_far_type(m->walls)) return FIB_EINVAL;
  if (v->st->cached && memcmp(v->rc, r, d * sizeof *r) == 0) return FIB_SUCCESS;
  v->st->cached = 0;
  fib_lub_far_geometry(n, m->a, m->walls, m->h, r, v->xt, v->xm, v->b);
  v->st->far_only = !any_close(m, r, v);
  if (!v->st->far_only) {
    int st = build_resistance(m, r, v);
    if (st) return st;
    /* Cholesky of R; its trailing block is the factor of S, whose inverse is M_eff. */
    double *S = v->G + d + d * ld;
    if (LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', (lapack_int)ld, v->G, (lapack_int)ld) != 0 ||
        LAPACKE_dpotri_work(LAPACK_COL_MAJOR, 'L', (lapack_int)d, S, (lapack_int)ld) != 0)
      return FIB_ESOLVER;
    for (size_t j = 0; j < d; j++)
      for (size_t i = j; i < d; i++) v->Me[i * d + j] = v->Me[j * d + i] = S[i + j * ld];
  }
  memcpy(v->rc, r, d * sizeof *r);
  v->st->cached = 1;
  return FIB_SUCCESS;
}

static int lub_apply(const fib_mobility *m, const double *r, const double *F, double *U) {
  lub_view v = view(m);
  int st = prepare(m, r, &v);
  if (st) return st;
  if (v.st->far_only) return fib_lub_far_type(m->walls)->apply(m, r, F, U);
  const size_t d = 3 * m->n;
  for (size_t i = 0; i < d; i++) {
    const double *row = v.Me + i * d;
    double acc = 0.0;
    for (size_t j = 0; j < d; j++) acc += row[j] * F[j];
    U[i] = acc;
  }
  return FIB_SUCCESS;
}

static int lub_assemble(const fib_mobility *m, const double *r, double *M) {
  lub_view v = view(m);
  int st = prepare(m, r, &v);
  if (st) return st;
  if (v.st->far_only) return fib_lub_far_type(m->walls)->assemble(m, r, M);
  memcpy(M, v.Me, 9 * m->n * m->n * sizeof *M);
  return FIB_SUCCESS;
}

/* Om[3n] = the far field's spin of every free bead (Omega^f of the header): omega0/2
 * plus the rotlets of the other beads' stresslets (rpy_kernels.h) and, with walls,
 * the images of every bead's stresslet, its own included (wall_kernels.h), evaluated
 * at the clamped centres and damped by b_i b_j like the far field's translational
 * stresslet terms (lib/mobility_wall.c).  E[9n] receives the strains E0(r_i). */
static void far_spin(const fib_mobility *m, const double *r, const lub_view *v, double *Om, double *E) {
  const size_t n = m->n;
  const double a = m->a, *xt = v->xt, *b = v->b;
  for (size_t i = 0; i < n; i++) {
    double w[3];
    fib_flow_vorticity(&m->flow, r + 3 * i, w);
    fib_flow_strain(&m->flow, r + 3 * i, E + 9 * i);
    for (int p = 0; p < 3; p++) Om[3 * i + p] = 0.5 * w[p];
  }
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      double e[3], rij = pair_distance(xt, j, i, e), bb = b[i] * b[j], dO[3];
      if (!(rij > 0.0) || bb == 0.0) continue;
      for (int p = 0; p < 3; p++) e[p] /= rij; /* (x_i - x_j)/r: the rotlet is even in it */
      double mu = bb * fib_rpy_stresslet_rot(rij, a);
      fib_rpy_stresslet_rot_apply(mu, e, E + 9 * j, dO);
      for (int p = 0; p < 3; p++) Om[3 * i + p] += dO[p];
      fib_rpy_stresslet_rot_apply(mu, e, E + 9 * i, dO);
      for (int p = 0; p < 3; p++) Om[3 * j + p] += dO[p];
    }
  if (m->walls < 1) return;
  int xz_only = 1; /* the unidirectional flows v0_x(z): only Exz, a fifth of the kernel's work */
  for (size_t i = 0; i < n; i++) {
    const double *Ei = E + 9 * i;
    xz_only &= Ei[0] == 0.0 && Ei[1] == 0.0 && Ei[3] == 0.0 && Ei[4] == 0.0 && Ei[5] == 0.0 &&
               Ei[7] == 0.0 && Ei[8] == 0.0 && Ei[2] == Ei[6];
  }
  for (size_t i = 0; i < n; i++)
    for (size_t j = 0; j < n; j++) {
      double bb = b[i] * b[j], dO[3], mi[3], mj[3];
      if (bb == 0.0) continue;
      const double *Ej = E + 9 * j;
      if (xz_only) fib_wall_stresslet_rot_xz(xt + 3 * i, xt + 3 * j, Ej[2], a, dO);
      else fib_wall_stresslet_rot(xt + 3 * i, xt + 3 * j, Ej, a, dO);
      for (int p = 0; p < 3; p++) Om[3 * i + p] += bb * dO[p];
      if (m->walls != 2) continue;
      if (xz_only) { /* the top wall: -P dO(x~i, x~j; P E P), P E P flips Exz */
        for (int p = 0; p < 3; p++) {
          mi[p] = xt[3 * i + p];
          mj[p] = xt[3 * j + p];
        }
        mi[2] = m->h - mi[2];
        mj[2] = m->h - mj[2];
        fib_wall_stresslet_rot_xz(mi, mj, -Ej[2], a, dO);
        dO[0] = -dO[0];
        dO[1] = -dO[1];
      } else {
        fib_wall_stresslet_rot_top(xt + 3 * i, xt + 3 * j, Ej, a, m->h, dO);
      }
      for (int p = 0; p < 3; p++) Om[3 * i + p] += bb * dO[p];
    }
}

/* U_amb = U^f - [R^-1 b]_U (header comment): with the Cholesky factor L of R cached
 * by prepare, [R^-1 b]_U = M_eff (b_U - L21 L11^-1 b_O). */
static int lub_ambient(const fib_mobility *m, const double *r, double *U) {
  const fib_mobility_type *far = fib_lub_far_type(m->walls);
  if (!far) return FIB_EINVAL;
  lub_view v = view(m);
  int st = prepare(m, r, &v);
  if (st) return st;
  st = far->ambient(m, r, U); /* U^f */
  if (st || v.st->far_only || m->flow.type == &fib_flow_none) return st;
  const size_t n = m->n, d = 3 * n, ld = 6 * n;
  const int legacy = v.st->strain_off; /* test switch: the rigid reference of the old rung */
  double *Om = v.om, *bv = v.bv, *y = v.y, *E = v.E, D[144], dl[12], w[3];
  size_t gi[12], np = 0;
  far_spin(m, r, &v, Om, E);
  for (size_t i = 0; i < n; i++) { /* the ambient flow at each bead: v0 + Faxen, omega0/2 */
    double lap[3];
    fib_flow_eval(&m->flow, r + 3 * i, v.Ui + 3 * i, NULL, lap);
    fib_flow_vorticity(&m->flow, r + 3 * i, w);
    for (int p = 0; p < 3; p++) {
      v.Ui[3 * i + p] += m->a * m->a / 6.0 * lap[p];
      v.Oi[3 * i + p] = 0.5 * w[p];
    }
  }
  if (legacy)
    for (size_t i = 0; i < n; i++) {
      fib_flow_vorticity(&m->flow, r + 3 * i, w);
      for (int p = 0; p < 3; p++) Om[3 * i + p] = 0.5 * w[p];
    }
  memset(bv, 0, ld * sizeof *bv);
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      double *dX = v.pc + FIB_LUB_PAIR_N * (v.st->pc_ok ? np : 0);
      int on = pair_block(m, &v, i, j, D, gi, dX, v.st->pc_ok);
      if (on < 0) return -on;
      if (!on) continue;
      np++;
      /* The reference motion: the ambient flow at each bead, U_inf = v0 + Faxen and
       * Omega_inf = omega0/2 at its centre (legacy: the rigid part of the flow about
       * the pair's midpoint c moving with the pair's mean U^f). */
      double c[3], Ec[9];
      for (int p = 0; p < 3; p++) c[p] = 0.5 * (r[3 * i + p] + r[3 * j + p]);
      fib_flow_strain(&m->flow, c, Ec);
      if (legacy) {
        double Oref[3], Ubar[3], xc[2][3];
        fib_flow_vorticity(&m->flow, c, w);
        for (int p = 0; p < 3; p++) {
          Oref[p] = 0.5 * w[p];
          Ubar[p] = 0.5 * (U[3 * i + p] + U[3 * j + p]);
          xc[0][p] = r[3 * i + p] - c[p];
          xc[1][p] = r[3 * j + p] - c[p];
        }
        for (int bq = 0; bq < 2; bq++) {
          size_t k = bq ? j : i;
          for (int p = 0; p < 3; p++) {
            int p1 = (p + 1) % 3, p2 = (p + 2) % 3;
            double rot = Oref[p1] * xc[bq][p2] - Oref[p2] * xc[bq][p1]; /* (Omega_ref x (x_k - c))_p */
            dl[3 * bq + p] = Om[3 * k + p] - Oref[p];
            dl[6 + 3 * bq + p] = U[3 * k + p] - (Ubar[p] + rot);
          }
        }
      } else {
        for (int bq = 0; bq < 2; bq++) {
          size_t k = bq ? j : i;
          for (int p = 0; p < 3; p++) {
            dl[3 * bq + p] = Om[3 * k + p] - v.Oi[3 * k + p];
            dl[6 + 3 * bq + p] = U[3 * k + p] - v.Ui[3 * k + p];
          }
        }
      }
      for (int P = 0; P < 12; P++) {
        double acc = 0.0;
        for (int Q = 0; Q < 12; Q++) acc += D[12 * P + Q] * dl[Q];
        bv[gi[P]] += acc;
      }
      if (!legacy) { /* minus the strain drive w (Phi^2B - R^2B,far W^far) */
        double dd[3], Xf[FIB_LUB_PAIR_N], G[12];
        double rr = pair_distance(v.xt, i, j, dd), s = rr / m->a;
        for (int p = 0; p < 3; p++) dd[p] /= rr;
        if (pair_far(s, Xf)) return FIB_ESOLVER;
        pair_strain(m->a, s, fib_lub_taper(s, v.st->pair_cut, v.st->pair_taper), dd, Xf, Ec, E + 9 * i,
                    E + 9 * j, v.b[i] * v.b[j], G);
        for (int P = 0; P < 12; P++) bv[gi[P]] -= G[P];
      }
    }
  for (int k = 0; k < (int)m->walls; k++)
    for (size_t i = 0; i < n; i++) {
      int on = wall_block(m, r, &v, i, k, D, gi);
      if (on < 0) return -on;
      if (!on) continue;
      /* The wall's motion: v0 on the wall plane (Couette's moving wall), no rotation. */
      double pw[3] = {r[3 * i], r[3 * i + 1], k ? m->h : 0.0}, uw[3];
      fib_flow_eval(&m->flow, pw, uw, NULL, NULL);
      for (int p = 0; p < 3; p++) {
        dl[p] = Om[3 * i + p];
        dl[3 + p] = U[3 * i + p] - uw[p];
      }
      for (int P = 0; P < 6; P++) {
        double acc = 0.0;
        for (int Q = 0; Q < 6; Q++) acc += D[6 * P + Q] * dl[Q];
        bv[gi[P]] += acc;
      }
    }
  memcpy(y, bv, d * sizeof *y);
  if (LAPACKE_dtrtrs_work(LAPACK_COL_MAJOR, 'L', 'N', 'N', (lapack_int)d, 1, v.G, (lapack_int)ld, y,
                          (lapack_int)d) != 0)
    return FIB_ESOLVER;
  for (size_t i = 0; i < d; i++) { /* bv_U <- b_U - L21 y */
    double acc = bv[d + i];
    for (size_t j = 0; j < d; j++) acc -= v.G[(d + i) + j * ld] * y[j];
    bv[d + i] = acc;
  }
  for (size_t i = 0; i < d; i++) {
    const double *row = v.Me + i * d;
    double acc = 0.0;
    for (size_t j = 0; j < d; j++) acc += row[j] * bv[d + j];
    U[i] -= acc;
  }
  return FIB_SUCCESS;
}

int fib_lub_resistance(const fib_mobility *m, const double *r, double *R) {
  if (!m || m->type != &fib_mobility_lub || !fib_lub_far_type(m->walls)) return FIB_EINVAL;
  lub_view v = view(m);
  const size_t n = m->n, ld = 6 * n;
  v.st->cached = 0;
  fib_lub_far_geometry(n, m->a, m->walls, m->h, r, v.xt, v.xm, v.b);
  int st = build_resistance(m, r, &v);
  if (st) return st;
  memcpy(R, v.G, ld * ld * sizeof *R);
  return FIB_SUCCESS;
}

/* lub accepts what its far-field rung accepts (doc/model.md 3). */
static int lub_accepts(const fib_scene *s, char *msg, size_t len) {
  const fib_mobility_type *far = fib_lub_far_type(s->walls);
  if (!far)
    return fib_error_raise(FIB_EREFUSED, msg, len, "lub needs channel.walls = 0, 1 or 2 (got %ld)",
                           s->walls);
  char why[256] = "";
  if (far->accepts && far->accepts(s, why, sizeof why) != FIB_SUCCESS)
    return fib_error_raise(FIB_EREFUSED, msg, len, "lub uses %s as its far field, which refuses the scene: %s",
                           far->name, why);
  return FIB_SUCCESS;
}

/* lub's scene keys.  The ranges keep every value valid for fib_lub_set_cutoffs
 * with the default tapers of 1a: pair >= 2 + 1 (contact always fully corrected),
 * wall >= 1 + 1 and <= 1 + FIB_LUB_WALL_EPS_MAX (the table's range); the defaults
 * are FIB_LUB_PAIR_CUTOFF and FIB_LUB_WALL_CUTOFF (lub_rung.h says why). */
static const fib_rung_key lub_keys[] = {
    {.key = "model.lub_cutoff", .kind = FIB_VALUE_REAL, .def = "6", .range = FIB_RANGE_GE,
     .lo = 3, .valid = ">= 3", .unit = "a",
     .meaning = "lub: pairs with centre distance below this (bead radii) get the near-field correction"},
    {.key = "model.lub_wall_cutoff", .kind = FIB_VALUE_REAL, .def = "4",
     .range = FIB_RANGE_GE | FIB_RANGE_LE, .lo = 2, .hi = 5, .valid = "in [2, 5]", .unit = "a",
     .meaning = "lub: beads with centre height below this (bead radii) get the wall correction"},
    {.key = NULL},
};
typedef char lub_keys_fit_[sizeof lub_keys / sizeof lub_keys[0] - 1 <= FIB_RUNG_KEYS_MAX ? 1 : -1];

/* The cutoffs from the scene's lub keys, with the default tapers. */
static int lub_configure(fib_mobility *m, const fib_scene *s, char *msg, size_t len) {
  fib_scene_value pair, wall;
  if (fib_scene_get(s, lub_keys[0].key, &pair) || fib_scene_get(s, lub_keys[1].key, &wall))
    return fib_error_raise(FIB_EINTERNAL, msg, len, "%s, %s: not in the scene", lub_keys[0].key,
                           lub_keys[1].key);
  int st = fib_lub_set_cutoffs(m, pair.x, FIB_LUB_PAIR_TAPER, wall.x, FIB_LUB_WALL_TAPER);
  if (st)
    return fib_error_raise(st, msg, len, "%s = %g, %s = %g: refused by lub", lub_keys[0].key,
                           pair.x, lub_keys[1].key, wall.x);
  return FIB_SUCCESS;
}

/* caps: no wall flag -- lub models exactly the walls of the scene it runs (its far
 * field is auto's choice for them), so the contract battery of tests/check_mobility.c
 * builds it unbounded; its wall physics is tested in tests/check_lub.c. */
const fib_mobility_type fib_mobility_lub = {
    .name = "lub",
    .description = "FT Stokesian dynamics: far-field rung of the scene's walls (rpy / rpy-wall1 / "
                   "rpy-wall2, with rotations and stresslet rotlets) + exact two-sphere (strain "
                   "included) and sphere-wall lubrication",
    .reference = "Durlofsky, Brady & Bossis, J. Fluid Mech. 180, 21 (1987); Jeffrey & Onishi, "
                 "J. Fluid Mech. 139, 261 (1984); Jeffrey, Phys. Fluids A 4, 16 (1992); "
                 "Townsend, Phys. Fluids 35, 127126 (2023); "
                 "Brenner, Chem. Eng. Sci. 16, 242 (1961); O'Neill, Mathematika 11, 67 (1964); "
                 "Swan & Brady, Phys. Fluids 19, 113306 (2007)",
    .caps = FIB_MOB_PAIR | FIB_MOB_STRESSLET | FIB_MOB_DENSE,
    .work_size = lub_work_size,
    .accepts = lub_accepts,
    .apply = lub_apply,
    .ambient = lub_ambient,
    .assemble = lub_assemble,
    .keys = lub_keys,
    .configure = lub_configure,
};
