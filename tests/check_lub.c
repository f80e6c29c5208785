/* check_lub.c -- the lubrication-corrected rung `lub` (lib/mobility_lub.c) and its
 * parts: the exact two-sphere and sphere-wall resistance functions
 * (lib/lub_functions.c, data lib/lub_tables.c), the far-field FT grand mobility
 * with rotations (lib/lub_farfield.c) and the rung itself.  Each test names its
 * oracle.  Units: a = 0.5, eta = 1/pi, so 6 pi eta a = 3, 4 pi eta a^2 = 1,
 * 8 pi eta a^3 = 1 (doc/model.md 1). */
#include <lapacke.h>
#include <string.h>
#include "fibtest.h"
#include "fibtest_scene.h"
#include "fibflow.h"
#include "lub_farfield.h"
#include "lub_functions.h"
#include "lub_rung.h"
#include "rpy_kernels.h"
#include "wall_kernels.h"

static const double a = FIB_BEAD_RADIUS;
static const double cA = 3.0, cB = 1.0, cC = 1.0; /* 6 pi eta a, 4 pi eta a^2, 8 pi eta a^3 */

#define NMAX 12
#define GMAX (6 * NMAX)

/* ---- helpers ---- */

static fib_mobility *lub(size_t n, long walls, double h, const fib_flow *fl) {
  fib_flow none = {&fib_flow_none, 0, 0, h};
  fib_mobility *m = fib_mobility_alloc(&fib_mobility_lub, n, walls, h, fl ? fl : &none);
  ck_assert_ptr_nonnull(m);
  return m;
}

static fib_mobility *far_rung(size_t n, long walls, double h, const fib_flow *fl) {
  fib_flow none = {&fib_flow_none, 0, 0, h};
  fib_mobility *m = fib_mobility_alloc(fib_lub_far_type(walls), n, walls, h, fl ? fl : &none);
  ck_assert_ptr_nonnull(m);
  return m;
}

static double maxabs(const double *x, size_t k) {
  double s = 0.0;
  for (size_t i = 0; i < k; i++) s = fmax(s, fabs(x[i]));
  return s;
}

/* In-place inverse of the symmetric positive definite d x d matrix A (Cholesky,
 * LAPACK column-major), both triangles filled. */
static void spd_inverse(double *A, size_t d) {
  ck_assert_int_eq(LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)d, A, (lapack_int)d), 0);
  ck_assert_int_eq(LAPACKE_dpotri(LAPACK_COL_MAJOR, 'L', (lapack_int)d, A, (lapack_int)d), 0);
  for (size_t j = 0; j < d; j++)
    for (size_t i = j + 1; i < d; i++) A[j + i * d] = A[i + j * d];
}

/* Grand mobility G = R^-1 of the rung at r (6n x 6n, order Omega, U). */
static void grand_mobility(const fib_mobility *m, const double *r, double *G) {
  ck_assert_int_eq(fib_lub_resistance(m, r, G), FIB_SUCCESS);
  spd_inverse(G, 6 * m->n);
}

/* Index of Omega_i (rot = 1) or U_i (rot = 0), component p, in the grand matrices. */
static size_t gidx(size_t n, size_t i, int rot, int p) { return (rot ? 0 : 3 * n) + 3 * i + (size_t)p; }

/* Smallest eigenvalue of the symmetric d x d matrix A (column-major). */
static double min_eigenvalue(const double *A, size_t d) {
  static double C[GMAX * GMAX], w[GMAX];
  memcpy(C, A, d * d * sizeof *C);
  ck_assert_int_eq(LAPACKE_dsyev(LAPACK_COL_MAJOR, 'N', 'L', (lapack_int)d, C, (lapack_int)d, w), 0);
  return w[0];
}

/* ---- independent series (oracles for the tabulated functions) ---- */

/* X11A +- X12A: Stimson & Jeffery (1926) spheres moving together and Brenner's
 * (1961) free-surface problem = spheres approaching (doc/hydrodynamics.md 5.2). */
static void bispherical_xa(double s, double *x11, double *x12) {
  double al = acosh(s / 2.0), sj = 0.0, fs = 0.0, sa = sinh(al), s2a = sinh(2.0 * al);
  int N = (int)(40.0 / al) + 20;
  for (int n = 1; n <= N; n++) {
    double k = 2.0 * n + 1.0, c = n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0));
    double sh = sinh(k * al / 2.0), ch = cosh(k * al / 2.0);
    sj += c * (1.0 - (4.0 * sh * sh - k * k * sa * sa) / (2.0 * sinh(k * al) + k * s2a));
    fs += c * ((4.0 * ch * ch + k * k * sa * sa) / (2.0 * sinh(k * al) - k * s2a) - 1.0);
  }
  double lsj = 4.0 / 3.0 * sa * sj, lfs = 4.0 / 3.0 * sa * fs;
  *x11 = 0.5 * (lsj + lfs);
  *x12 = 0.5 * (lsj - lfs);
}

/* Jeffery (1915): X11C -+ X12C = sinh^3 alpha sum_n (+-1)^(n+1) csch^3(n alpha). */
static void jeffery_xc(double s, double *x11, double *x12) {
  double al = acosh(s / 2.0), co = 0.0, alt = 0.0;
  int N = (int)(40.0 / al) + 20;
  for (int n = 1; n <= N; n++) {
    double c = 1.0 / sinh(n * al);
    c = c * c * c;
    co += c;
    alt += (n % 2 ? c : -c);
  }
  double s3 = pow(sinh(al), 3.0);
  *x11 = 0.5 * s3 * (co + alt);
  *x12 = 0.5 * s3 * (alt - co);
}

/* Brenner (1961) perpendicular drag factor at centre height h/a (doc/hydrodynamics.md
 * 4.1), the bracket written as (num - den)/den without cancellation. */
static double brenner_perp(double h) {
  double al = acosh(h), sa = sinh(al), sum = 0.0;
  int N = (int)(30.0 / al) + 20;
  for (int n = 1; n <= N; n++) {
    double k = 2.0 * n + 1.0, sh = sinh(k * al / 2.0);
    double nmd = 2.0 * (1.0 - exp(-k * al)) + k * sinh(2.0 * al) + k * k * sa * sa;
    double den = (2.0 * sh - k * sa) * (2.0 * sh + k * sa);
    sum += n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0)) * nmd / den;
  }
  return 4.0 / 3.0 * sa * sum;
}

/* ---- the functions ---- */

/* doc/hydrodynamics.md 5.3, resistance functions (X11A X12A Y11A Y12A Y11B Y12B X11C X12C
 * Y11C Y12C), and mobility functions (x11a ... y12c) of equal spheres; their
 * uncertainty is <= 2e-5 at s <= 2.01 for the y and c functions, <= 1e-7 otherwise. */
static const double S_TAB[] = {2.001, 2.01, 2.1, 2.5, 3, 4, 6, 10};
#define N_TAB (sizeof S_TAB / sizeof S_TAB[0])
static const double RES_TAB[N_TAB][10] = {
    {252.549916, -251.904716, 2.14973, -1.42498, -1.48913, 1.72628, 1.051013, -0.149366, 2.08595, 0.31836},
    {27.034008, -26.388286, 1.766961, -1.041439, -0.920981, 1.156777, 1.046775, -0.144195, 1.635064, 0.205549},
    {4.032099, -3.381199, 1.393006, -0.659875, -0.394506, 0.617144, 1.028307, -0.116830, 1.233028, 0.101740},
    {1.722667, -1.049752, 1.164865, -0.401079, -0.124149, 0.297031, 1.007016, -0.064847, 1.052738, 0.041715},
    {1.368480, -0.670175, 1.092102, -0.297176, -0.056746, 0.185388, 1.001959, -0.037145, 1.017986, 0.021665},
    {1.169470, -0.427212, 1.043303, -0.204477, -0.020331, 0.098152, 1.000296, -0.015631, 1.004226, 0.008458},
    {1.067438, -0.262716, 1.017109, -0.129573, -0.005517, 0.042399, 1.000023, -0.004630, 1.000681, 0.002392},
    {1.023101, -0.152500, 1.005810, -0.075945, -0.001147, 0.015088, 1.000001, -0.001000, 1.000080, 0.000506},
};
static const double MOB_TAB[N_TAB][10] = {
    {0.7759452, 0.7739629, 0.93364, 0.46664, 0.07278, -0.13540, 0.9710762, 0.1380055, 0.63424, 0.06009},
    {0.7836863, 0.7649675, 0.948419, 0.454977, 0.054255, -0.131418, 0.9737937, 0.1341416, 0.732579, 0.020313},
    {0.8356134, 0.7007206, 0.9740645, 0.4176736, 0.0246345, -0.1159325, 0.9851886, 0.1119307, 0.8788242, -0.0230914},
    {0.9233833, 0.5626874, 0.9938963, 0.3324838, 0.0046209, -0.0802232, 0.9971682, 0.0642127, 0.9741872, -0.0278383},
    {0.9612797, 0.4707602, 0.9982367, 0.2685653, 0.0010625, -0.0555843, 0.9994183, 0.0370512, 0.9928935, -0.0178387},
    {0.9867694, 0.3604706, 0.9997163, 0.1953140, 0.0001202, -0.0312514, 0.9999478, 0.0156252, 0.9989144, -0.0077688},
    {0.9972292, 0.2454363, 0.9999764, 0.1273148, 6.3e-6, -0.0138889, 0.9999981, 0.0046296, 0.9999135, -0.0023138},
    {0.9996306, 0.1490019, 0.9999989, 0.0755000, 2e-7, -0.0050000, 1.0000000, 0.0010000, 0.9999962, -0.0005000},
};
static const char *const FN[10] = {"x11a/A", "x12a/A", "y11a/A", "y12a/A", "y11b/B", "y12b/B",
                                   "x11c/C", "x12c/C", "y11c/C", "y12c/C"};

/* Oracle: the table of doc/hydrodynamics.md 5.3 (cross-validated there by bispherical
 * series and Wilson's independent code): resistance functions within the table's
 * uncertainty plus the series truncation, 2e-5 at s <= 2.01, 1e-6 beyond. */
START_TEST(test_pair_functions_table) {
  for (size_t k = 0; k < N_TAB; k++) {
    double X[FIB_LUB_PAIR_N], x[FIB_LUB_PAIR_N];
    fib_lub_pair_exact(S_TAB[k] - 2.0, X);
    double tol = S_TAB[k] <= 2.01 ? 2e-5 : 1e-6;
    for (int f = 0; f < 10; f++)
      ck_assert_msg(fabs(X[f] - RES_TAB[k][f]) <= tol, "s=%g X%s = %.8f, table %.8f", S_TAB[k], FN[f],
                    X[f], RES_TAB[k][f]);
    /* and the FT two-body inversion (doc/hydrodynamics.md 5.1) gives the mobility table */
    ck_assert_int_eq(fib_lub_pair_invert(X, x, 0), FIB_SUCCESS);
    for (int f = 0; f < 10; f++)
      ck_assert_msg(fabs(x[f] - MOB_TAB[k][f]) <= tol, "s=%g x%s = %.8f, table %.8f", S_TAB[k], FN[f],
                    x[f], MOB_TAB[k][f]);
  }
}
END_TEST

/* Oracle: the exact bispherical X^A (Stimson & Jeffery 1926, Brenner 1961) and
 * Jeffery's X^C sums, evaluated here independently of the tables. */
START_TEST(test_pair_functions_exact_series) {
  const double s[] = {2.01, 2.05, 2.1, 2.3, 2.5, 3.0, 4.0, 6.0, 10.0, 15.0};
  for (size_t k = 0; k < sizeof s / sizeof *s; k++) {
    double X[FIB_LUB_PAIR_N], x11, x12;
    fib_lub_pair_exact(s[k] - 2.0, X);
    bispherical_xa(s[k], &x11, &x12);
    fib_ck_rel(X[FIB_LUB_XA11], x11, 1e-7);
    ck_assert_double_le(fabs(X[FIB_LUB_XA12] - x12), 1e-7 * x11);
    jeffery_xc(s[k], &x11, &x12);
    double tol = s[k] < 2.05 ? 1e-6 : (s[k] < 2.1 ? 1e-8 : 1e-10);
    ck_assert_double_le(fabs(X[FIB_LUB_XC11] - x11), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_XC12] - x12), tol);
  }
}
END_TEST

/* Oracle: the near-contact forms of doc/hydrodynamics.md 5.4 (Jeffrey & Onishi 1984;
 * constants re-derived there): squeeze ~ 1/(4 xi) per function, i.e.
 * X11A - X12A ~ 1/(2 xi), shear and rotation ~ ln(1/xi); checked with the
 * constants at xi = 1e-5 ... 1e-3, where the dropped O(xi) terms are < 1e-3. */
START_TEST(test_pair_lubrication_asymptotes) {
  const double xis[] = {1e-5, 1e-4, 1e-3};
  for (size_t k = 0; k < 3; k++) {
    double xi = xis[k], L = log(1.0 / xi), X[FIB_LUB_PAIR_N];
    fib_lub_pair_exact(xi, X);
    double tol = 3e-3 * (xi / 1e-3) + 2e-4;
    ck_assert_double_le(fabs(X[FIB_LUB_XA11] - (0.25 / xi + 0.225 * L + 0.99536 + 3.0 / 112.0 * xi * L)), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_XA12] + (0.25 / xi + 0.225 * L + 0.35021 + 3.0 / 112.0 * xi * L)), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_YA11] - (L / 6.0 + 0.99833)), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_YA12] + (L / 6.0 + 0.27366)), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_YB11] - (-0.25 * L + 0.23896 - 0.125 * xi * L)), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_YB12] - (0.25 * L - 0.00166 + 0.125 * xi * L)), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_XC11] - (1.05180 - 0.125 * xi * L)), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_XC12] - (-0.150257 + 0.125 * xi * L)), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_YC11] - (0.2 * L + 0.70285 + 0.188 * xi * L)), tol);
    ck_assert_double_le(fabs(X[FIB_LUB_YC12] - (0.05 * L - 0.02744 + 0.062 * xi * L)), tol);
  }
  /* the leading orders themselves: xi (X11A - X12A) -> 1/2, Y11A / ln(1/xi) -> 1/6 */
  double X[FIB_LUB_PAIR_N];
  fib_lub_pair_exact(1e-6, X);
  ck_assert_double_le(fabs(1e-6 * (X[FIB_LUB_XA11] - X[FIB_LUB_XA12]) - 0.5), 1e-5);
  ck_assert_double_le(fabs(X[FIB_LUB_YA11] / log(1e6) - 1.0 / 6.0), 0.08);
  /* below the gap floor the functions are those at the floor (no division by 0) */
  double Y[FIB_LUB_PAIR_N];
  fib_lub_pair_exact(-0.3, Y);
  for (int f = 0; f < 10; f++) ck_assert(Y[f] == X[f]);
}
END_TEST

/* ---- the strain (FTS) functions X^G, Y^G, Y^H (lub_functions.h) ---- */

/* Rows of a whitespace-separated table under tests/data (next to this file), '#' comments
 * skipped; returns the number of rows read (at most maxrows) of ncol columns. */
static size_t read_data(const char *name, double *out, size_t ncol, size_t maxrows) {
  char path[512];
  const char *file = __FILE__, *slash = strrchr(file, '/');
  int dir = slash ? (int)(slash - file) : 1;
  snprintf(path, sizeof path, "%.*s/data/%s", dir, slash ? file : ".", name);
  FILE *fh = fopen(path, "r");
  ck_assert_msg(fh != NULL, "cannot open %s", path);
  char line[2048];
  size_t n = 0;
  while (n < maxrows && fgets(line, sizeof line, fh)) {
    if (line[0] == '#' || line[0] == '\n') continue;
    char *p = line, *end;
    for (size_t c = 0; c < ncol; c++, p = end) {
      out[n * ncol + c] = strtod(p, &end);
      ck_assert_msg(end != p, "%s: short row %zu", path, n);
    }
    n++;
  }
  fclose(fh);
  return n;
}

/* Oracle: the lambda = 1 rows of Pecnut/stokesian-dynamics' resistance table
 * (tests/data/pecnut_resistance_lambda1.txt; provenance there): H. Wilson's independent
 * Lamb's-method values for s >= 2.025, within 2e-5 (s < 2.07), 3e-6 (s < 2.15), 1e-6 of
 * max(|value|, 0.01) -- his code's convergence -- for the G/H and the FT functions; the
 * near-field rows s <= 2.02 (Townsend's corrected JO/Jeffrey forms, which drop O(xi)) within
 * 0.8 xi + 2e-4.  This also pins the index convention: "11"/"12" = the table's gamma = 0/1. */
START_TEST(test_strain_functions_pecnut) {
  static double T[64 * 17];
  size_t n = read_data("pecnut_resistance_lambda1.txt", T, 17, 64);
  ck_assert_uint_ge(n, 38);
  for (size_t k = 0; k < n; k++) {
    const double *r = T + 17 * k, s = r[0], xi = s - 2.0;
    double X[FIB_LUB_PAIR_N], G[FIB_LUB_STRAIN_N];
    fib_lub_pair_exact(xi, X);
    fib_lub_strain_exact(xi, G);
    if (s >= 2.024) {
      double tol = s < 2.07 ? 2e-5 : (s < 2.15 ? 3e-6 : 1e-6);
      for (int f = 0; f < FIB_LUB_PAIR_N; f++)
        ck_assert_msg(fabs(X[f] - r[1 + f]) <= tol * fmax(fabs(r[1 + f]), 0.01), "s=%g FT %d: %.9g vs %.9g",
                      s, f, X[f], r[1 + f]);
      for (int f = 0; f < FIB_LUB_STRAIN_N; f++)
        ck_assert_msg(fabs(G[f] - r[11 + f]) <= tol * fmax(fabs(r[11 + f]), 0.01),
                      "s=%g G/H %d: %.9g vs %.9g", s, f, G[f], r[11 + f]);
    } else {
      for (int f = 0; f < FIB_LUB_STRAIN_N; f++)
        ck_assert_msg(fabs(G[f] - r[11 + f]) <= 0.8 * xi + 2e-4, "s=%g G/H %d: %.9g vs %.9g", s, f, G[f],
                      r[11 + f]);
    }
  }
}
END_TEST

/* Oracle: the near-contact forms (Jeffrey 1992 singular coefficients as corrected by
 * Townsend 2023; lub_functions.h), F = sign [g1/xi + g2 ln(1/xi) + g3 xi ln(1/xi)] + A0,
 * with the contact constants A0 of Townsend's near-field forms (read back from the Pecnut
 * table at xi = 1e-5: -0.469236, 0.195536, -0.141157, 0.102501, -0.074012, -0.029290), at
 * xi = 1e-4 ... 1e-3 within 2e-4 (the truncation of their N = 100 and our t^200 series)
 * plus 2 xi (the dropped O(xi) terms); and the leading orders at the gap floor. */
START_TEST(test_strain_asymptotes) {
  static const double g1[6] = {0.375, -0.375, 0, 0, 0, 0};
  static const double g2[6] = {27.0 / 80, -27.0 / 80, 0.125, -0.125, 0.025, 0.1};
  static const double g3[6] = {117.0 / 560, -117.0 / 560, 0.0625, -0.0625, 137.0 / 2000, 113.0 / 2000};
  static const double A0[6] = {-0.469236, 0.195536, -0.141157, 0.102501, -0.074012, -0.029290};
  const double xis[] = {1e-4, 3e-4, 1e-3};
  for (size_t k = 0; k < 3; k++) {
    double xi = xis[k], L = log(1.0 / xi), G[FIB_LUB_STRAIN_N];
    fib_lub_strain_exact(xi, G);
    for (int f = 0; f < FIB_LUB_STRAIN_N; f++) {
      double asym = g1[f] / xi + g2[f] * L + A0[f] + g3[f] * xi * L;
      ck_assert_msg(fabs(G[f] - asym) <= 2e-4 + 2.0 * xi, "xi=%g f=%d: %.8f vs %.8f", xi, f, G[f], asym);
    }
  }
  double G[FIB_LUB_STRAIN_N], H[FIB_LUB_STRAIN_N];
  fib_lub_strain_exact(1e-6, G);
  ck_assert_double_le(fabs(1e-6 * G[FIB_LUB_XG11] - 0.375), 1e-5);
  ck_assert_double_le(fabs(1e-6 * G[FIB_LUB_XG12] + 0.375), 1e-5);
  ck_assert_double_le(fabs(G[FIB_LUB_YG11] / log(1e6) - 0.125), 0.02);
  ck_assert_double_le(fabs(G[FIB_LUB_YH12] / log(1e6) - 0.1), 0.01);
  fib_lub_strain_exact(-1.0, H); /* below the floor: the floor's values */
  for (int f = 0; f < FIB_LUB_STRAIN_N; f++) ck_assert(H[f] == G[f]);
}
END_TEST

/* Oracle: the raw far-field series sum_m c_m t^m of the JO/Jeffrey recurrences, all 200
 * terms summed at 30 digits by scripts/derive/lub_tables.py (it printed these values), to
 * 1e-12 relative at s = 3, 4, 5, 8 (the stored form is singularity-subtracted, so this checks
 * the subtraction and the C evaluation); and the leading far-field terms at s = 50:
 * X12G ~ -15/(4 s^2) (stresslet of the partner in the strain: A -> 5/s^3), Y12G ~ -2/s^4,
 * Y12H ~ 5/(4 s^3) (rotlet of the partner), and the self terms X11G ~ 45/(8 s^3),
 * Y11G ~ 27/(8 s^5), Y11H ~ -3/(2 s^6) (the exact leading c_m of the recurrences). */
START_TEST(test_strain_series_far) {
  static const double S[4] = {3.0, 4.0, 5.0, 8.0};
  static const double REF[4][6] = {
      {0.32593828773043915, -0.5302781735890536, 0.01620442668735185, -0.02899825222826297,
       -0.0015623572183016655, 0.048155848093413584},
      {0.11002753957244192, -0.25539183044595998, 0.0035641901404604112, -0.0084855027893827751,
       -0.00033123975473787419, 0.019700613555848276},
      {0.051695788959283152, -0.15662823928995157, 0.0011344868642969182, -0.0033699505362280013,
       -9.1145306073549029e-05, 0.010029771591345363},
      {0.011579688857511228, -0.059336220634539978, 0.00010498765376114456, -0.0004980996861446694,
       -5.6325779335846776e-06, 0.0024423197212536871},
  };
  for (int k = 0; k < 4; k++) {
    double G[FIB_LUB_STRAIN_N];
    fib_lub_strain_exact(S[k] - 2.0, G);
    for (int f = 0; f < FIB_LUB_STRAIN_N; f++)
      ck_assert_msg(fabs(G[f] - REF[k][f]) <= 1e-12 * fabs(REF[k][f]), "s=%g f=%d: %.17g vs %.17g", S[k], f,
                    G[f], REF[k][f]);
  }
  /* s = 50: far enough for the leading terms (next orders within 5/s), near enough that the
   * subtracted form's absolute rounding (~1e-13 from its 2/t cancellation) is below 1e-3 of
   * the smallest, Y11H ~ 1e-10 */
  double G[FIB_LUB_STRAIN_N], s = 50.0;
  fib_lub_strain_exact(s - 2.0, G);
  fib_ck_rel(G[FIB_LUB_XG12], -15.0 / (4.0 * s * s), 5.0 / s);
  fib_ck_rel(G[FIB_LUB_YG12], -2.0 / pow(s, 4), 5.0 / s);
  fib_ck_rel(G[FIB_LUB_YH12], 1.25 / pow(s, 3), 5.0 / s);
  fib_ck_rel(G[FIB_LUB_XG11], 45.0 / (8.0 * pow(s, 3)), 5.0 / s); /* self terms: reflections */
  fib_ck_rel(G[FIB_LUB_YG11], 27.0 / (8.0 * pow(s, 5)), 5.0 / s);
  fib_ck_rel(G[FIB_LUB_YH11], -1.5 / pow(s, 6), 5.0 / s);
}
END_TEST

/* The 12 x 12 FT resistance (rows F1 F2 T1 T2, columns U1 U2 Omega1 Omega2, pi eta = a = 1;
 * hydrodynamic force = -R.(U, Omega) at rest fluid) and the force/torque from a strain E of two
 * equal spheres at gap xi along the unit vector d, built from the K&K tensors of
 * lub_functions.h with the equal-sphere relations stated there. */
static void pair_fts(double xi, const double d[3], const double E[3][3], double R[12][12], double drive[12]) {
  double X[FIB_LUB_PAIR_N], G[FIB_LUB_STRAIN_N];
  fib_lub_pair_exact(xi, X);
  fib_lub_strain_exact(xi, G);
  double xa[2][2] = {{X[FIB_LUB_XA11], X[FIB_LUB_XA12]}, {X[FIB_LUB_XA12], X[FIB_LUB_XA11]}};
  double ya[2][2] = {{X[FIB_LUB_YA11], X[FIB_LUB_YA12]}, {X[FIB_LUB_YA12], X[FIB_LUB_YA11]}};
  double yb[2][2] = {{X[FIB_LUB_YB11], X[FIB_LUB_YB12]}, {-X[FIB_LUB_YB12], -X[FIB_LUB_YB11]}};
  double xc[2][2] = {{X[FIB_LUB_XC11], X[FIB_LUB_XC12]}, {X[FIB_LUB_XC12], X[FIB_LUB_XC11]}};
  double yc[2][2] = {{X[FIB_LUB_YC11], X[FIB_LUB_YC12]}, {X[FIB_LUB_YC12], X[FIB_LUB_YC11]}};
  double xg[2][2] = {{G[FIB_LUB_XG11], G[FIB_LUB_XG12]}, {-G[FIB_LUB_XG12], -G[FIB_LUB_XG11]}};
  double yg[2][2] = {{G[FIB_LUB_YG11], G[FIB_LUB_YG12]}, {-G[FIB_LUB_YG12], -G[FIB_LUB_YG11]}};
  double yh[2][2] = {{G[FIB_LUB_YH11], G[FIB_LUB_YH12]}, {G[FIB_LUB_YH12], G[FIB_LUB_YH11]}};
  static const int eps3[3][3][3] = {{{0, 0, 0}, {0, 0, 1}, {0, -1, 0}},
                                    {{0, 0, -1}, {0, 0, 0}, {1, 0, 0}},
                                    {{0, 1, 0}, {-1, 0, 0}, {0, 0, 0}}};
  double Ed[3], dEd = 0.0;
  for (int i = 0; i < 3; i++) {
    Ed[i] = 0.0;
    for (int j = 0; j < 3; j++) Ed[i] += E[i][j] * d[j];
    dEd += d[i] * Ed[i];
  }
  memset(R, 0, 144 * sizeof(double));
  for (int al = 0; al < 2; al++)
    for (int be = 0; be < 2; be++)
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
          double dd = d[i] * d[j], id = (i == j) - dd, ed = 0.0, edt = 0.0;
          for (int k = 0; k < 3; k++) ed += eps3[i][j][k] * d[k], edt += eps3[j][i][k] * d[k];
          R[3 * al + i][3 * be + j] = 6.0 * (xa[al][be] * dd + ya[al][be] * id);
          R[6 + 3 * al + i][6 + 3 * be + j] = 8.0 * (xc[al][be] * dd + yc[al][be] * id);
          R[6 + 3 * al + i][3 * be + j] = 4.0 * yb[al][be] * ed;    /* torque on al from U_be */
          R[3 * al + i][6 + 3 * be + j] = 4.0 * yb[be][al] * edt;   /* force on al from Omega_be */
        }
  /* force on al: sum_be G^(be al)_ijk E_ij = 4 [X (dEd) d_k + 2 Y (Ed - (dEd) d)_k];
   * torque: sum_be H^(be al)_ijl E_ij = 8 Y^H 2 eps_ilk d_k (E.d)_i = 16 Y^H (d x E.d)_l */
  for (int al = 0; al < 2; al++)
    for (int k = 0; k < 3; k++) {
      double F = 0.0, T = 0.0, dxEd = 0.0;
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) dxEd += eps3[k][i][j] * d[i] * Ed[j];
      for (int be = 0; be < 2; be++) {
        F += 4.0 * (xg[be][al] * dEd * d[k] + 2.0 * yg[be][al] * (Ed[k] - dEd * d[k]));
        T += 16.0 * yh[be][al] * dxEd;
      }
      drive[3 * al + k] = F;
      drive[6 + 3 * al + k] = T;
    }
}

/* Batchelor & Green's A, B at gap xi from the force- and torque-free pair in pure strain:
 * R.(U - U_inf, Omega - Omega_inf) = drive, U_2 - U_1 = E.r - [A dd + B (I - dd)].E.r. */
static void bg_pair(double xi, double *A, double *B, double *parity_defect) {
  const double d[3] = {0.36, -0.48, 0.8};
  const double E[3][3] = {{0.3, 0.2, -0.1}, {0.2, -0.5, 0.4}, {-0.1, 0.4, 0.2}};
  double R[12][12], rhs[12];
  pair_fts(xi, d, E, R, rhs);
  *parity_defect = 0.0;
  for (int k = 0; k < 3; k++)
    *parity_defect = fmax(*parity_defect, fmax(fabs(rhs[k] + rhs[3 + k]), fabs(rhs[6 + k] - rhs[9 + k])));
  double M[144];
  lapack_int piv[12];
  for (int i = 0; i < 12; i++)
    for (int j = 0; j < 12; j++) M[i + 12 * j] = R[i][j];
  ck_assert_int_eq(LAPACKE_dgesv(LAPACK_COL_MAJOR, 12, 1, M, 12, piv, rhs, 12), 0);
  double rel[3], Ed[3], par = 0.0, relpar = 0.0, s = 2.0 + xi;
  for (int i = 0; i < 3; i++) {
    rel[i] = rhs[3 + i] - rhs[i];
    Ed[i] = s * (E[i][0] * d[0] + E[i][1] * d[1] + E[i][2] * d[2]);
    par += d[i] * Ed[i];
    relpar += d[i] * rel[i];
  }
  double num = 0.0, den = 0.0;
  for (int i = 0; i < 3; i++) {
    double pe = Ed[i] - par * d[i], pr = rel[i] - relpar * d[i];
    num += pr * pe;
    den += pe * pe;
  }
  *A = -relpar / par;
  *B = -num / den;
}

/* Oracles: (1) tests/data/batchelor_green_AB.txt, Batchelor & Green's A, B derived from
 * Wilson's independent mobility scalars x^g, y^g (derivation in its header), within 1e-5 of
 * max(|value|, 0.01): this tests the FT and G/H functions together with the stated index
 * conventions and the equal-sphere relations (X^G_21 = +X^G_12 would give A ~ 0 at contact,
 * the other eps order in H a spurious 10/s^6 in B); (2) their exact far-field series,
 * A = 5/s^3 - 8/s^5 + 25/s^6 - 35/s^8 + 125/s^9 - 102/s^10 + 25/(2 s^11) + 935/(2 s^12) and
 * B = (16/s^5 + 10/s^8 - 36/s^10 - 25/s^11 - 36/s^12)/3 (as derived from the recurrences by
 * scripts/derive/lub_tables.py; B as Batchelor & Green's), to 2e3/s^13 at s = 6 ... 12;
 * (3) near contact A -> 1 with 1 - A ~ 4.07 xi and B rising slowly towards 0.406 (Batchelor &
 * Green); (4) parity: the pair held fixed in a strain feels F_2 = -F_1, T_2 = T_1; (5) the
 * contact constants reproduce Batchelor & Green's 1 - A ~ 4.077 xi and B(contact) = 0.406. */
START_TEST(test_strain_batchelor_green) {
  static double T[64 * 7];
  size_t n = read_data("batchelor_green_AB.txt", T, 7, 64);
  ck_assert_uint_ge(n, 20);
  double A, B, par;
  for (size_t k = 0; k < n; k++) {
    const double *r = T + 7 * k;
    bg_pair(r[0] - 2.0, &A, &B, &par);
    ck_assert_msg(fabs(A - r[1]) <= 1e-5 * fmax(fabs(r[1]), 0.01), "s=%g A %.9f vs %.9f", r[0], A, r[1]);
    ck_assert_msg(fabs(B - r[2]) <= 1e-5 * fmax(fabs(r[2]), 0.01), "s=%g B %.9f vs %.9f", r[0], B, r[2]);
    ck_assert_double_le(par, 1e-12 * (1.0 + 1.0 / (r[0] - 2.0)));
  }
  for (double s = 6.0; s <= 12.0; s += 2.0) {
    bg_pair(s - 2.0, &A, &B, &par);
    double u = 1.0 / s, u2 = u * u, u3 = u2 * u;
    double Af = u3 * (5.0 + u2 * (-8.0 + u * (25.0 + u2 * (-35.0 + u * (125.0 + u * (-102.0 + u * (12.5 + u * 467.5)))))));
    double Bf = (16.0 * pow(u, 5) + 10.0 * pow(u, 8) - 36.0 * pow(u, 10) - 25.0 * pow(u, 11) - 36.0 * pow(u, 12)) / 3.0;
    ck_assert_msg(fabs(A - Af) <= 2e3 * pow(u, 13), "s=%g A %.12g series %.12g", s, A, Af);
    ck_assert_msg(fabs(B - Bf) <= 2e3 * pow(u, 13), "s=%g B %.12g series %.12g", s, B, Bf);
  }
  double A3, B3, A4, B4;
  bg_pair(1e-3, &A3, &B3, &par);
  bg_pair(1e-4, &A4, &B4, &par);
  bg_pair(1e-6, &A, &B, &par);
  ck_assert_double_le(fabs(1.0 - A), 1e-5);
  ck_assert_double_le(fabs((1.0 - A4) / 1e-4 - 4.07), 0.05);
  ck_assert(B3 < B4 && B4 < B && B < 0.406 && B > 0.3);
  /* (5) the contact limits from the regular parts at contact alone (derivation in
   * scripts/derive/lub_tables.py, S7): 1 - A ~ [1/2 + 2 dXA - (4/3) dXG] xi and
   * B(contact) = 4 (c0/4 + g0/4 - h0/2 + b0/8) / (c0 + 3 a0/4 + b0); Batchelor & Green:
   * 4.077 and 0.406.  Regular parts = values at the gap floor minus the singular terms. */
  double X[FIB_LUB_PAIR_N], G[FIB_LUB_STRAIN_N], xi = FIB_LUB_GAP_MIN, L = log(1.0 / xi);
  fib_lub_pair_exact(xi, X);
  fib_lub_strain_exact(xi, G);
  double dXA = X[FIB_LUB_XA11] - X[FIB_LUB_XA12] - (0.5 / xi + 0.45 * L);
  double dXG = G[FIB_LUB_XG11] - G[FIB_LUB_XG12] - (0.75 / xi + 0.675 * L);
  double a0 = X[FIB_LUB_YA11] - X[FIB_LUB_YA12] - L / 3.0, b0 = X[FIB_LUB_YB11] - X[FIB_LUB_YB12] + 0.5 * L;
  double c0 = X[FIB_LUB_YC11] + X[FIB_LUB_YC12] - 0.25 * L, g0 = G[FIB_LUB_YG11] - G[FIB_LUB_YG12] - 0.25 * L;
  double h0 = G[FIB_LUB_YH11] + G[FIB_LUB_YH12] - 0.125 * L;
  ck_assert_double_le(fabs(0.5 + 2.0 * dXA - 4.0 / 3.0 * dXG - 4.077), 2e-3);
  ck_assert_double_le(fabs(4.0 * (c0 / 4 + g0 / 4 - h0 / 2 + b0 / 8) / (c0 + 0.75 * a0 + b0) - 0.406), 1e-3);
}
END_TEST

/* Oracle: doc/hydrodynamics.md 1, "RPY expressed as JO-type mobility functions", and
 * the continuity of the overlap branches at s = 2; the inversion is an involution. */
START_TEST(test_pair_rpy_functions) {
  const double s[] = {0.5, 1.0, 1.9999999999, 2.0, 2.5, 4.0, 20.0};
  for (size_t k = 0; k < sizeof s / sizeof *s; k++) {
    double x[FIB_LUB_PAIR_N], X[FIB_LUB_PAIR_N], y[FIB_LUB_PAIR_N], q = s[k];
    fib_lub_pair_rpy(q, x);
    if (q >= 2.0) {
      ck_assert_double_eq_tol(x[FIB_LUB_XA12], 1.5 / q - 1.0 / (q * q * q), 1e-15);
      ck_assert_double_eq_tol(x[FIB_LUB_YA12], 0.75 / q + 0.5 / (q * q * q), 1e-15);
      ck_assert_double_eq_tol(x[FIB_LUB_YB12], -0.5 / (q * q), 1e-15);
      ck_assert_double_eq_tol(x[FIB_LUB_XC12], 1.0 / (q * q * q), 1e-15);
      ck_assert_double_eq_tol(x[FIB_LUB_YC12], -0.5 / (q * q * q), 1e-15);
    } else if (q > 1.99) { /* continuous at contact */
      ck_assert_double_eq_tol(x[FIB_LUB_XA12], 0.75 - 0.125, 1e-9);
      ck_assert_double_eq_tol(x[FIB_LUB_YB12], -0.125, 1e-9);
      ck_assert_double_eq_tol(x[FIB_LUB_XC12], 0.125, 1e-9);
      ck_assert_double_eq_tol(x[FIB_LUB_YC12], -0.0625, 1e-9);
    }
    ck_assert_int_eq(fib_lub_pair_invert(x, X, 1), FIB_SUCCESS);
    ck_assert_int_eq(fib_lub_pair_invert(X, y, 0), FIB_SUCCESS);
    for (int f = 0; f < 10; f++) ck_assert_double_eq_tol(y[f], x[f], 1e-12);
  }
}
END_TEST

/* Oracle: doc/hydrodynamics.md 4.3 (exact columns: torque-free mu_par, Brenner's
 * mu_perp, Omega_y/F_x, mu^rr_par, mu^rr_perp), Brenner's series evaluated here,
 * O'Neill's printed F*, G* and the corrected G_r of 4.2, and the 4.4 constants. */
START_TEST(test_wall_functions) {
  static const double tab[][6] = {
      /* h/a, mu_par, mu_perp, Omega_y/F_x 6 pi eta a^2, mu^rr_par, mu^rr_perp */
      {1.01, 0.296118, 0.009814, -1, -1, -1},
      {1.1, 0.443050, 0.087266, 2.703e-2, 0.689554, 0.895203},
      {1.5, 0.626811, 0.311974, 9.355e-3, 0.900685, 0.962367},
      {2, 0.723212, 0.470470, 3.488e-3, 0.959915, 0.984323},
      {3, 0.814894, 0.637265, 8.217e-4, 0.988343, 0.995368},
      {5, 0.888209, 0.778158, 1.227e-4, 0.997496, 0.999000},
  };
  for (size_t k = 0; k < sizeof tab / sizeof tab[0]; k++) {
    double W[FIB_LUB_WALL_N], h = tab[k][0];
    fib_lub_wall_exact(h - 1.0, W);
    double det = W[FIB_LUB_W_FSTAR] * W[FIB_LUB_W_GROT] - 4.0 / 3.0 * W[FIB_LUB_W_GSTAR] * W[FIB_LUB_W_GSTAR];
    ck_assert_double_eq_tol(W[FIB_LUB_W_GROT] / det, tab[k][1], 1e-6);
    ck_assert_double_eq_tol(1.0 / W[FIB_LUB_W_PERP], tab[k][2], 1e-6);
    fib_ck_rel(W[FIB_LUB_W_PERP], brenner_perp(h), 1e-9);
    if (tab[k][3] < 0) continue;
    fib_ck_rel(W[FIB_LUB_W_GSTAR] / det, tab[k][3], 5e-4);
    ck_assert_double_eq_tol(W[FIB_LUB_W_FSTAR] / det, tab[k][4], 1e-6);
    ck_assert_double_eq_tol(1.0 / W[FIB_LUB_W_ZROT], tab[k][5], 1e-6);
  }
  /* O'Neill 1964 (d/a = cosh alpha, alpha = 2, 1, 0.5, 0.1) and corrected G_r (ref 4.2) */
  const double al[] = {2.0, 1.0, 0.5, 0.1}, F[] = {1.1738, 1.5675, 2.1515, 3.7863},
               G[] = {0.00042, 0.01465, 0.07372, 0.34187}, Gr[] = {1.00592, 1.09980, 1.38766, 2.50562};
  for (int k = 0; k < 4; k++) {
    double W[FIB_LUB_WALL_N];
    fib_lub_wall_exact(cosh(al[k]) - 1.0, W);
    ck_assert_double_eq_tol(W[FIB_LUB_W_FSTAR], F[k], 5e-5);
    ck_assert_double_eq_tol(W[FIB_LUB_W_GSTAR], G[k], 5e-6);
    ck_assert_double_eq_tol(W[FIB_LUB_W_GROT], Gr[k], 5e-6);
  }
  /* doc/hydrodynamics.md 4.4 at eps = 1e-5 and the Jeffery rotation at contact, zeta(3) */
  double W[FIB_LUB_WALL_N], eps = 1e-5, L = log(1.0 / eps);
  fib_lub_wall_exact(eps, W);
  ck_assert_double_eq_tol(W[FIB_LUB_W_PERP] - 1.0 / eps - 0.2 * L, 0.9713, 2e-4);
  ck_assert_double_eq_tol(W[FIB_LUB_W_FSTAR] - 8.0 / 15.0 * L, 0.9543, 2e-4);
  ck_assert_double_eq_tol(W[FIB_LUB_W_GSTAR] - 0.1 * L, -0.1930, 2e-4);
  ck_assert_double_eq_tol(W[FIB_LUB_W_GROT] - 0.4 * L, 0.3710, 2e-4);
  ck_assert_double_eq_tol(W[FIB_LUB_W_ZROT], 1.2020569 - 0.5 * eps * L, 1e-4);
}
END_TEST

/* ---- far field with rotations ---- */

/* Central-difference curl of a 3x3-valued field f(x) on its row (target, c = 0) or
 * column (source, c = 1) index: out_ab = (1/2) eps_agd d_g f_db (row) or
 * (1/2) eps_bgd d_g f_ad (column). */
typedef void (*field3)(const double x[3], const void *ctx, double M[9]);
static void half_curl(field3 f, const void *ctx, const double x[3], int col, double out[9]) {
  double D[3][9], hstep = 1e-5 * a;
  for (int g = 0; g < 3; g++) {
    double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]}, Mp[9], Mm[9];
    xp[g] += hstep;
    xm[g] -= hstep;
    f(xp, ctx, Mp);
    f(xm, ctx, Mm);
    for (int k = 0; k < 9; k++) D[g][k] = (Mp[k] - Mm[k]) / (2.0 * hstep);
  }
  static const int eps3[3][3][3] = {{{0, 0, 0}, {0, 0, 1}, {0, -1, 0}},
                                    {{0, 0, -1}, {0, 0, 0}, {1, 0, 0}},
                                    {{0, 1, 0}, {-1, 0, 0}, {0, 0, 0}}};
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) {
      double s = 0.0;
      for (int g = 0; g < 3; g++)
        for (int d = 0; d < 3; d++) {
          if (!col) s += eps3[p][g][d] * D[g][3 * d + q];
          else s += eps3[q][g][d] * D[g][3 * p + d];
        }
      out[3 * p + q] = 0.5 * s;
    }
}

typedef struct pair_ctx { const double *other; } pair_ctx;
/* dM^UF(x, other) (physical units) as a function of the target x */
static void uf_of_target(const double x[3], const void *c, double M[9]) {
  fib_wall_uf(x, ((const pair_ctx *)c)->other, a, M);
  for (int k = 0; k < 9; k++) M[k] /= 6.0 * a;
}
/* dM^OF(other, x) (physical units) as a function of the source x */
static void of_of_source(const double x[3], const void *c, double M[9]) {
  fib_lub_wall_of(((const pair_ctx *)c)->other, x, a, M);
  for (int k = 0; k < 9; k++) M[k] /= 8.0 * a * a;
}
/* free RPY M^UF(x - other) (physical) and the rung kernel's M^OF */
static void rpy_uf_of_target(const double x[3], const void *c, double M[9]) {
  const double *o = ((const pair_ctx *)c)->other;
  double d[3] = {x[0] - o[0], x[1] - o[1], x[2] - o[2]}, r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), f, g;
  fib_rpy_tt(r, a, &f, &g);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) M[3 * p + q] = ((p == q) * f + g * d[p] * d[q] / (r * r)) / (6.0 * a);
}

/* Oracle: the rotation blocks are curls of the translational ones (Omega = (1/2)
 * curl u; Swan & Brady 2007 Eqs. 8-17, doc/hydrodynamics.md 2.2):
 *   dM^OF_ij = (1/2) curl_{x_i} dM^UF_ij,  dM^OT_ij = (1/2) curl_{x_j} dM^OF_ij (force index),
 * the Faxen Laplacians dropping out because Stokes vorticity is harmonic; dM^UF is
 * the sympy-derived kernel of lib/wall_kernels_gen.c.  The same for the free RPY
 * coupling (r > 2a).  Finite differences, step 1e-5 a: agreement to 1e-7. */
START_TEST(test_rotation_kernels_are_curls) {
  unsigned long long seed = 20240607;
  for (int rep = 0; rep < 40; rep++) {
    double xi[3], xj[3];
    for (int p = 0; p < 2; p++) {
      xi[p] = 6.0 * a * (fib_test_uniform(&seed) - 0.5);
      xj[p] = 6.0 * a * (fib_test_uniform(&seed) - 0.5);
    }
    xi[2] = a * (1.0 + 5.0 * fib_test_uniform(&seed));
    xj[2] = a * (1.0 + 5.0 * fib_test_uniform(&seed));
    if (rep % 8 == 0) memcpy(xj, xi, sizeof xi); /* self terms */
    double C[9], W[9];
    pair_ctx ctx = {xj};
    half_curl(uf_of_target, &ctx, xi, 0, C);
    fib_lub_wall_of(xi, xj, a, W);
    double sc = 1.0 / (8.0 * a * a);
    for (int k = 0; k < 9; k++)
      ck_assert_msg(fabs(W[k] * sc - C[k]) <= 1e-7 * sc, "OF rep %d entry %d: %.10g vs curl %.10g", rep, k,
                    W[k] * sc, C[k]);
    if (rep % 8 == 0) continue; /* OT by the source curl needs distinct points */
    pair_ctx ci = {xi};
    half_curl(of_of_source, &ci, xj, 1, C);
    fib_lub_wall_ot(xi, xj, a, W);
    sc = 1.0 / (8.0 * a * a * a);
    for (int k = 0; k < 9; k++)
      ck_assert_msg(fabs(W[k] * sc - C[k]) <= 1e-7 * sc, "OT rep %d entry %d: %.10g vs curl %.10g", rep, k,
                    W[k] * sc, C[k]);
  }
  /* free RPY: Omega_i = F_j x r^ /(8 pi eta r^2) is the curl of the RPY block */
  double xi[3] = {0.3, -0.2, 5.0}, xj[3] = {1.4, 0.5, 5.9}, C[9], G[GMAX * GMAX], b[2] = {1, 1};
  pair_ctx ctx = {xj};
  half_curl(rpy_uf_of_target, &ctx, xi, 0, C);
  double xs[6] = {xi[0], xi[1], xi[2], xj[0], xj[1], xj[2]}, Muu[36] = {0};
  fib_lub_far_grand(2, a, 0, xs, xs, b, Muu, G);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++)
      ck_assert_double_eq_tol(G[gidx(2, 0, 1, p) + gidx(2, 1, 0, q) * 12], C[3 * p + q], 1e-9);
}
END_TEST

/* Oracle: reciprocity (Lorentz) -- the far-field grand mobility is symmetric, and
 * it is positive definite (doc/hydrodynamics.md 2.4: 20 000 random configurations in the
 * note stayed SPD); its UU block is the far-field rung's own matrix, bit for bit. */
START_TEST(test_far_grand_symmetric_pd) {
  static double r[3 * NMAX], xt[3 * NMAX], xm[3 * NMAX], b[NMAX], Muu[9 * NMAX * NMAX], G[GMAX * GMAX];
  unsigned long long seed = 777;
  const double h = 12.0;
  for (int rep = 0; rep < 30; rep++) {
    long walls = rep % 3;
    size_t n = 2 + (size_t)rep % 7, d6 = 6 * n, d3 = 3 * n;
    for (size_t i = 0; i < n; i++) {
      int ok = 0;
      while (!ok) {
        r[3 * i] = 3.0 * (fib_test_uniform(&seed) - 0.5);
        r[3 * i + 1] = 3.0 * (fib_test_uniform(&seed) - 0.5);
        r[3 * i + 2] = a + 3.0 * fib_test_uniform(&seed);
        if (walls == 2 && rep % 2) r[3 * i + 2] = h - r[3 * i + 2];
        ok = 1;
        for (size_t j = 0; j < i; j++) {
          double dx = r[3 * i] - r[3 * j], dy = r[3 * i + 1] - r[3 * j + 1], dz = r[3 * i + 2] - r[3 * j + 2];
          if (dx * dx + dy * dy + dz * dz < 4.0 * a * a) ok = 0;
        }
      }
    }
    fib_mobility *f = far_rung(n, walls, h, NULL);
    ck_assert_int_eq(fib_mobility_assemble(f, r, Muu), FIB_SUCCESS);
    fib_mobility_free(f);
    fib_lub_far_geometry(n, a, walls, h, r, xt, xm, b);
    fib_lub_far_grand(n, a, walls, xt, xm, b, Muu, G);
    double sc = maxabs(G, d6 * d6);
    for (size_t i = 0; i < d6; i++)
      for (size_t j = 0; j < d6; j++)
        ck_assert_msg(fabs(G[i + j * d6] - G[j + i * d6]) <= 1e-14 * sc, "walls %ld n %zu: G(%zu,%zu) %.17g vs %.17g",
                      walls, n, i, j, G[i + j * d6], G[j + i * d6]);
    for (size_t i = 0; i < d3; i++)
      for (size_t j = 0; j < d3; j++) ck_assert(G[(d3 + i) + (d3 + j) * d6] == Muu[i * d3 + j]);
    ck_assert_msg(min_eigenvalue(G, d6) > 0.0, "walls %ld n %zu: not positive definite", walls, n);
  }
}
END_TEST

/* Oracle: doc/hydrodynamics.md 2.3 self terms and table 4.3's RPY-Blake columns:
 * (3/32)(a/h)^4 rolling coupling, 1 - (5/16)(a/h)^3 and 1 - (1/8)(a/h)^3 rotations,
 * mirrored for the top wall (Omega-F coupling changes sign, det P = -1). */
START_TEST(test_far_wall_self) {
  const double hs[] = {1.1, 2.0, 5.0};
  for (int k = 0; k < 3; k++) {
    double x[3] = {0.1, 0.2, hs[k] * a}, M[36], T[36];
    fib_lub_far_wall_self(a, x, 1.0, 0, M);
    fib_lub_far_wall_self(a, x, 1.0, 1, T); /* the same distance to the top wall */
    double ih = 1.0 / hs[k];
    ck_assert_double_eq_tol(M[6 * 1 + 3] * 6.0 * a * a, 3.0 / 32.0 * pow(ih, 4), 1e-14); /* Omega_y from F_x */
    ck_assert_double_eq_tol(M[6 * 0 + 4] * 6.0 * a * a, -3.0 / 32.0 * pow(ih, 4), 1e-14);
    ck_assert_double_eq_tol(M[0] * 8.0 * a * a * a, 1.0 - 5.0 / 16.0 * pow(ih, 3), 1e-14);
    ck_assert_double_eq_tol(M[14] * 8.0 * a * a * a, 1.0 - 1.0 / 8.0 * pow(ih, 3), 1e-14);
    ck_assert_double_eq_tol(M[21] * 6.0 * a, 1.0 - 9.0 / 16.0 * ih + 1.0 / 8.0 * pow(ih, 3) - 1.0 / 16.0 * pow(ih, 5),
                            1e-14);
    ck_assert_double_eq_tol(M[35] * 6.0 * a, 1.0 - 9.0 / 8.0 * ih + 0.5 * pow(ih, 3) - 1.0 / 8.0 * pow(ih, 5), 1e-14);
    for (int e = 0; e < 36; e++) {
      int p = e / 6, q = e % 6, mixed = (p < 3) != (q < 3);
      ck_assert_double_eq_tol(T[e], mixed ? -M[e] : M[e], 1e-15);
      ck_assert(M[e] == M[6 * q + p]);
    }
  }
}
END_TEST

/* ---- the rung: two spheres ---- */

/* JO mobility functions of beads 1 (at 0) and 2 (at s a x^) from the rung's grand
 * mobility (doc/hydrodynamics.md 5.1: y11b = -4 pi eta a^2 dOmega_1z/dF_1y, ...). */
static void rung_mobility_functions(fib_mobility *m, double s, double x[10], double Me[36]) {
  double r[6] = {0.2, -0.1, 20.0, 0.2 + s * a, -0.1, 20.0}, G[144];
  grand_mobility(m, r, G);
  const size_t n = 2, ld = 12;
#define GM(i, ri, p, j, rj, q) G[gidx(n, i, ri, p) + gidx(n, j, rj, q) * ld]
  x[0] = cA * GM(0, 0, 0, 0, 0, 0);
  x[1] = cA * GM(0, 0, 0, 1, 0, 0);
  x[2] = cA * GM(0, 0, 1, 0, 0, 1);
  x[3] = cA * GM(0, 0, 1, 1, 0, 1);
  x[4] = -cB * GM(0, 1, 2, 0, 0, 1);
  x[5] = -cB * GM(0, 1, 2, 1, 0, 1);
  x[6] = cC * GM(0, 1, 0, 0, 1, 0);
  x[7] = cC * GM(0, 1, 0, 1, 1, 0);
  x[8] = cC * GM(0, 1, 1, 0, 1, 1);
  x[9] = cC * GM(0, 1, 1, 1, 1, 1);
  /* the torque-free translational mobility the rung applies = the UU block */
  if (Me) {
    ck_assert_int_eq(fib_mobility_assemble(m, r, Me), FIB_SUCCESS);
    for (size_t i = 0; i < 6; i++)
      for (size_t j = 0; j < 6; j++) {
        double g = G[(6 + i) + (6 + j) * ld];
        ck_assert_msg(fabs(Me[6 * i + j] - g) <= 1e-10 * fabs(G[6 + 6 * ld]), "s=%g M_eff(%zu,%zu)", s, i, j);
      }
  }
#undef GM
}

/* Oracle: doc/hydrodynamics.md 5.3 mobility table.  With the pair cutoff beyond 10a the
 * rung's two-sphere mobility functions -- all ten, from its grand resistance, and
 * x11a ... y12a also from the torque-free mobility it applies -- are the exact ones
 * within 0.5 % or 1e-5 (the tolerance); in fact within the table's own
 * uncertainty, 5e-5 (for two beads R = R^2B: the far field cancels exactly). */
START_TEST(test_two_spheres_exact) {
  fib_mobility *m = lub(2, 0, 50.0, NULL);
  ck_assert_int_eq(fib_lub_set_cutoffs(m, 12.0, 1.0, FIB_LUB_WALL_CUTOFF, FIB_LUB_WALL_TAPER), FIB_SUCCESS);
  for (size_t k = 0; k < N_TAB; k++) {
    double x[10], Me[36];
    rung_mobility_functions(m, S_TAB[k], x, Me);
    for (int f = 0; f < 10; f++) {
      double ref = MOB_TAB[k][f], err = fabs(x[f] - ref);
      ck_assert_msg(err <= fmax(5e-3 * fabs(ref), 1e-5), "s=%g x%s = %.8f, table %.8f", S_TAB[k], FN[f], x[f], ref);
      ck_assert_msg(err <= 5e-5, "s=%g x%s = %.8f, table %.8f", S_TAB[k], FN[f], x[f], ref);
    }
  }
  fib_mobility_free(m);
}
END_TEST

/* Oracle: the same table and the rpy rung.  With the default cutoff (6a, taper
 * from 5a) the rung is exact (as above) inside 5a, equal to rpy bit for bit from 6a
 * on, and within 0.5 % of the exact functions everywhere (the far field's own
 * two-body error at 6a is 0.28 %, x11a); between 5a and 6a the taper blends. */
START_TEST(test_two_spheres_default_cutoff) {
  fib_mobility *m = lub(2, 0, 50.0, NULL), *x12 = lub(2, 0, 50.0, NULL), *rpy = far_rung(2, 0, 50.0, NULL);
  ck_assert_int_eq(fib_lub_set_cutoffs(x12, 12.0, 1.0, 4.0, 1.0), FIB_SUCCESS);
  for (size_t k = 0; k < N_TAB; k++) {
    double x[10];
    rung_mobility_functions(m, S_TAB[k], x, NULL);
    for (int f = 0; f < 10; f++) {
      double ref = MOB_TAB[k][f], err = fabs(x[f] - ref);
      if (S_TAB[k] < 5.0) ck_assert_msg(err <= 5e-5, "s=%g x%s", S_TAB[k], FN[f]);
      ck_assert_msg(err <= fmax(5e-3 * fabs(ref), 1e-5), "s=%g x%s = %.8f, table %.8f", S_TAB[k], FN[f], x[f], ref);
    }
  }
  for (double s = 2.05; s < 9.0; s += 0.25) {
    double r[6] = {0.2, -0.1, 20.0, 0.2 + s * a, -0.1, 20.0}, M[36], E[36], R[36];
    ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(x12, r, E), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(rpy, r, R), FIB_SUCCESS);
    for (int e = 0; e < 36; e++) {
      if (s >= 6.0) ck_assert(M[e] == R[e]);
      if (s <= 5.0) ck_assert_double_le(fabs(M[e] - E[e]), 1e-12);
      ck_assert_double_le(fabs(M[e] - E[e]), 5e-3 * fabs(E[0]) * 0.5 + 5e-3 * fabs(E[e]));
    }
  }
  fib_mobility_free(m);
  fib_mobility_free(x12);
  fib_mobility_free(rpy);
}
END_TEST

/* Oracle: lubrication theory (Reynolds; doc/hydrodynamics.md 5.4) through the rung.
 * Squeeze: the pair's relative axial resistance 6 pi eta a (X11A - X12A) ~
 * 3 pi eta a/xi, so the torque-free relative mobility x11a - x12a ~ 2 xi -> 0;
 * shear: Y11A - Y12A ~ (1/3) ln(1/xi).  A pair translating together feels no
 * squeeze: its common-mode mobility x11a + x12a stays finite (1.5499 at contact,
 * table 5.3 at s = 2.001). */
START_TEST(test_two_spheres_lubrication_limits) {
  fib_mobility *m = lub(2, 0, 50.0, NULL);
  double prev_rel = 0.0, prev_com = 0.0;
  const double xis[] = {1e-3, 1e-4, 1e-5};
  for (int k = 0; k < 3; k++) {
    double xi = xis[k], s = 2.0 + xi, r[6] = {0, 0, 20, s * a, 0, 20}, M[36], R[144];
    ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
    double rel = cA * (M[0] - M[3]), com = cA * (M[0] + M[3]); /* x11a - x12a, x11a + x12a */
    double L = log(1.0 / xi);
    double XAd = 0.5 / xi + 0.45 * L + 1.34557; /* X11A - X12A, ref 5.4 */
    ck_assert_double_le(fabs(rel * XAd - 1.0), 5e-3);
    ck_assert(com > 1.5 && com < 1.6);
    if (k) {
      ck_assert_double_le(fabs(prev_rel / rel / 10.0 - 1.0), 0.02); /* ~ xi */
      ck_assert_double_le(fabs(prev_com / com - 1.0), 1e-3);        /* finite */
    }
    prev_rel = rel;
    prev_com = com;
    ck_assert_int_eq(fib_lub_resistance(m, r, R), FIB_SUCCESS);
    double Ydiff = (R[gidx(2, 0, 0, 1) + gidx(2, 0, 0, 1) * 12] - R[gidx(2, 0, 0, 1) + gidx(2, 1, 0, 1) * 12]) / cA;
    ck_assert_double_le(fabs(Ydiff - (L / 3.0 + 0.99833 + 0.27366)), 2e-3);
  }
  fib_mobility_free(m);
}
END_TEST

/* ---- the rung: one sphere and walls ---- */

/* Torque-free mobilities of one bead at centre height z over the wall z = 0
 * (walls = 1) or under z = h (top = 1, walls = 2), in units of mu0. */
static void one_bead(fib_mobility *m, double z, int top, double *par, double *perp, double *omf) {
  double r[3] = {0.3, -0.4, top ? m->h - z : z}, M[9], G[36];
  ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
  *par = M[0] * cA;
  *perp = M[8] * cA;
  ck_assert_double_le(fabs(M[0] - M[4]), 1e-14 * M[0]);
  grand_mobility(m, r, G);
  *omf = G[gidx(1, 0, 1, 1) + gidx(1, 0, 0, 0) * 6] * 6.0 * a * a; /* Omega_y/F_x 6 pi eta a^2 */
}

/* Oracle: doc/hydrodynamics.md 4.3 (exact columns), the lubrication forms of 4.4 at
 * eps = 1e-3 (mu_par 0.220547 quoted exact; Brenner's series here for mu_perp),
 * Faxen's series at h = 4a (its error is < 0.03 % there): the rung's one-bead
 * mobilities are within 1 % from gap 1e-3 a to the wall cutoff and beyond; the
 * rolling coupling Omega_y/F_x within 1 % inside the cutoff.  A bead under the top
 * wall of a channel is the mirror image (Omega-F changes sign). */
START_TEST(test_one_wall_exact) {
  static const double tab[][4] = {
      /* h/a, mu_par, mu_perp (0: Brenner here), Omega_y/F_x (0: none) */
      {1.001, 0.220547, 0, 0},     {1.01, 0.296118, 0.009814, 0},     {1.1, 0.443050, 0.087266, 2.703e-2},
      {1.5, 0.626811, 0.311974, 9.355e-3}, {2, 0.723212, 0.470470, 3.488e-3}, {3, 0.814894, 0.637265, 8.217e-4},
      {3.5, 0, 0, 0}, {4, 0, 0, 0}, {5, 0.888209, 0.778158, 0}, {10, 0.943857, 0.887947, 0},
  };
  fib_mobility *m1 = lub(1, 1, 50.0, NULL), *m2 = lub(1, 2, 50.0, NULL);
  for (size_t k = 0; k < sizeof tab / sizeof tab[0]; k++) {
    double h = tab[k][0], x = 1.0 / h, par, perp, omf, par2, perp2, omf2;
    double epar = tab[k][1] > 0 ? tab[k][1] : 1.0 - 9.0 / 16.0 * x + x * x * x / 8.0 - 45.0 / 256.0 * pow(x, 4) - pow(x, 5) / 16.0;
    double eperp = tab[k][2] > 0 ? tab[k][2] : 1.0 / brenner_perp(h);
    one_bead(m1, h * a, 0, &par, &perp, &omf);
    ck_assert_msg(fabs(par - epar) <= 0.01 * epar, "h/a=%g mu_par %.6f exact %.6f", h, par, epar);
    ck_assert_msg(fabs(perp - eperp) <= 0.01 * eperp, "h/a=%g mu_perp %.6f exact %.6f", h, perp, eperp);
    if (h < 3.0) { /* fully corrected: the exact values to their printed digits */
      ck_assert_msg(fabs(par - epar) <= 2e-6 + 1e-5 * epar, "h/a=%g mu_par %.7f exact %.7f", h, par, epar);
      ck_assert_msg(fabs(perp - eperp) <= 2e-6 + 1e-5 * eperp, "h/a=%g mu_perp %.7f exact %.7f", h, perp, eperp);
    }
    if (tab[k][3] > 0) fib_ck_rel(omf, tab[k][3], 0.01);
    /* top wall of the channel: the mirror image */
    one_bead(m2, h * a, 1, &par2, &perp2, &omf2);
    one_bead(m2, h * a, 0, &par, &perp, &omf);
    fib_ck_rel(par2, par, 1e-10);
    fib_ck_rel(perp2, perp, 1e-10);
    ck_assert_double_le(fabs(omf2 + omf), 1e-10 * fabs(omf) + 1e-17);
  }
  fib_mobility_free(m1);
  fib_mobility_free(m2);
}
END_TEST

/* Oracle: the sphere-wall squeeze, F = 6 pi eta a U/eps at leading order
 * (Cox & Brenner 1967; doc/hydrodynamics.md 4.4): mu_perp eps -> 1, and the parallel
 * mobility falls only logarithmically, 2(L + 0.9275)/(L^2 + 3.155 L + 1.522). */
START_TEST(test_one_wall_lubrication_limits) {
  fib_mobility *m = lub(1, 1, 50.0, NULL);
  const double eps[] = {1e-5, 1e-4, 1e-3};
  for (int k = 0; k < 3; k++) {
    double par, perp, omf, L = log(1.0 / eps[k]);
    one_bead(m, (1.0 + eps[k]) * a, 0, &par, &perp, &omf);
    ck_assert_double_le(fabs(perp * (1.0 / eps[k] + 0.2 * L + 0.9713) - 1.0), 1e-5);
    ck_assert_double_le(fabs(par / (2.0 * (L + 0.9275) / (L * L + 3.155 * L + 1.522)) - 1.0), 1e-3);
  }
  fib_mobility_free(m);
}
END_TEST

/* ---- the rung against its neighbours on the ladder ---- */

/* n beads on a jittered line, spacing sp (in a), at height z0 (in d). */
static void chain(size_t n, double sp, double z0, unsigned long long *seed, double *r) {
  for (size_t i = 0; i < n; i++) {
    r[3 * i] = sp * a * (double)i + 0.05 * a * (fib_test_uniform(seed) - 0.5);
    r[3 * i + 1] = 0.05 * a * (fib_test_uniform(seed) - 0.5);
    r[3 * i + 2] = z0 + 0.2 * a * (fib_test_uniform(seed) - 0.5);
  }
}

/* Oracle: doc/model.md 3 and lub_rung.h -- with every pair beyond the pair cutoff
 * and every bead beyond the wall cutoff, lub IS its far-field rung (rpy,
 * rpy-wall1, rpy-wall2): matrix, velocities and ambient terms bit for bit. */
START_TEST(test_equals_far_field_beyond_cutoffs) {
  fib_flow pois = {&fib_flow_poiseuille, 1.0, 0.0, 50.0};
  unsigned long long seed = 99;
  for (long walls = 0; walls <= 2; walls++) {
    size_t n = 6;
    double r[18], F[18], U1[18], U2[18], M1[324], M2[324];
    chain(n, 6.3, 4.0 * a + 0.3, &seed, r); /* spacing > 6a, z > 4a */
    for (size_t i = 0; i < 3 * n; i++) F[i] = sin(1.0 + (double)i);
    fib_mobility *l = lub(n, walls, 50.0, &pois), *f = far_rung(n, walls, 50.0, &pois);
    ck_assert_int_eq(fib_mobility_assemble(l, r, M1), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(f, r, M2), FIB_SUCCESS);
    for (size_t e = 0; e < 9 * n * n; e++) ck_assert(M1[e] == M2[e]);
    ck_assert_int_eq(fib_mobility_velocity(l, r, F, U1), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_velocity(f, r, F, U2), FIB_SUCCESS);
    for (size_t i = 0; i < 3 * n; i++) ck_assert(U1[i] == U2[i]);
    fib_mobility_free(l);
    fib_mobility_free(f);
  }
}
END_TEST

/* Oracle: doc/model.md 9 -- as the walls recede lub approaches its unbounded
 * version, the difference falling like a/z (the leading wall reflection), for a
 * chain with close pairs (bond gap 0.1a). */
START_TEST(test_walls_far_away) {
  size_t n = 5;
  double r[15], M0[225], M1[225], M2[225];
  unsigned long long seed = 4;
  chain(n, 2.1, 0.0, &seed, r);
  fib_mobility *l0 = lub(n, 0, 50.0, NULL);
  ck_assert_int_eq(fib_mobility_assemble(l0, r, M0), FIB_SUCCESS);
  double sc = maxabs(M0, 225), prev1 = 0, prev2 = 0;
  for (double Z = 1e3; Z <= 1e5; Z *= 10.0) {
    double rz[15];
    memcpy(rz, r, sizeof r);
    for (size_t i = 0; i < n; i++) rz[3 * i + 2] += Z * a;
    fib_mobility *l1 = lub(n, 1, 2.0 * Z * a, NULL), *l2 = lub(n, 2, 2.0 * Z * a, NULL);
    ck_assert_int_eq(fib_mobility_assemble(l1, rz, M1), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(l2, rz, M2), FIB_SUCCESS);
    double d1 = 0, d2 = 0;
    for (int e = 0; e < 225; e++) {
      d1 = fmax(d1, fabs(M1[e] - M0[e]) / sc);
      d2 = fmax(d2, fabs(M2[e] - M0[e]) / sc);
    }
    ck_assert_double_le(d1, 2.0 / Z);
    ck_assert_double_le(d2, 4.0 / Z);
    if (Z > 1e3) {
      ck_assert_double_le(fabs(prev1 / d1 / 10.0 - 1.0), 0.05);
      ck_assert_double_le(fabs(prev2 / d2 / 10.0 - 1.0), 0.05);
    }
    prev1 = d1;
    prev2 = d2;
    fib_mobility_free(l1);
    fib_mobility_free(l2);
  }
  fib_mobility_free(l0);
}
END_TEST

/* Oracle: lub_rung.h -- the tapers are continuous, so the mobility is continuous
 * where a pair or a bead crosses a cutoff (outer edge: the switch to the far-field
 * rung itself) or where the taper starts. */
START_TEST(test_cutoffs_continuous) {
  const double edges[] = {5.0, 6.0};
  for (int k = 0; k < 2; k++) {
    fib_mobility *m = lub(3, 0, 50.0, NULL);
    double rm[9] = {0, 0, 20, 2.1 * a, 0, 20, 0, 0, 20}, rp[9], Mm[81], Mp[81];
    rm[6] = 2.1 * a + edges[k] * a * (1.0 - 1e-10); /* bead 3 at the edge from bead 2 */
    memcpy(rp, rm, sizeof rm);
    rp[6] = 2.1 * a + edges[k] * a * (1.0 + 1e-10);
    ck_assert_int_eq(fib_mobility_assemble(m, rm, Mm), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, rp, Mp), FIB_SUCCESS);
    double sc = maxabs(Mp, 81);
    for (int e = 0; e < 81; e++) ck_assert_double_le(fabs(Mm[e] - Mp[e]), 1e-8 * sc);
    fib_mobility_free(m);
  }
  /* two beads crossing 6a: from the corrected pipeline (weight ~ 1e-19) to rpy itself */
  {
    fib_mobility *m = lub(2, 0, 50.0, NULL);
    double rm[6] = {0, 0, 20, 6.0 * a * (1.0 - 1e-10), 0, 20}, rp[6] = {0, 0, 20, 6.0 * a * (1.0 + 1e-10), 0, 20};
    double Mm[36], Mp[36];
    ck_assert_int_eq(fib_mobility_assemble(m, rm, Mm), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, rp, Mp), FIB_SUCCESS);
    for (int e = 0; e < 36; e++) ck_assert_double_le(fabs(Mm[e] - Mp[e]), 1e-8 * Mp[0]);
    fib_mobility_free(m);
  }
  /* the wall cutoff (4a) and the start of its taper (3a) */
  const double zs[] = {3.0, 4.0};
  for (int k = 0; k < 2; k++) {
    fib_mobility *m = lub(1, 1, 50.0, NULL);
    double rm[3] = {0, 0, zs[k] * a * (1.0 - 1e-10)}, rp[3] = {0, 0, zs[k] * a * (1.0 + 1e-10)}, Mm[9], Mp[9];
    ck_assert_int_eq(fib_mobility_assemble(m, rm, Mm), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, rp, Mp), FIB_SUCCESS);
    for (int e = 0; e < 9; e++) ck_assert_double_le(fabs(Mm[e] - Mp[e]), 1e-8 * Mp[0]);
    fib_mobility_free(m);
  }
}
END_TEST

/* ---- contract properties with close pairs and close walls ---- */

/* n beads in a small box (so that gaps of 1e-3 a ... a are common), some near
 * the walls of a channel of width h. */
static void close_config(unsigned long long *seed, size_t n, long walls, double h, double *r) {
  double L = 1.2 * cbrt((double)n) + 1.0;
  for (size_t i = 0; i < n; i++) {
    int ok = 0;
    for (int t = 0; t < 100000 && !ok; t++) {
      r[3 * i] = L * fib_test_uniform(seed);
      r[3 * i + 1] = L * fib_test_uniform(seed);
      r[3 * i + 2] = (walls ? a * (1.0 + 1e-3) : 10.0) + L * fib_test_uniform(seed);
      if (walls == 2 && i % 2) r[3 * i + 2] = h - r[3 * i + 2];
      ok = 1;
      for (size_t j = 0; j < i && ok; j++) {
        double dx = r[3 * i] - r[3 * j], dy = r[3 * i + 1] - r[3 * j + 1], dz = r[3 * i + 2] - r[3 * j + 2];
        if (sqrt(dx * dx + dy * dy + dz * dz) < 2.0 * a * (1.0 + 1e-3)) ok = 0;
      }
    }
    ck_assert(ok);
  }
}

/* Oracle: reciprocity and positive dissipation (doc/hydrodynamics.md 5.5: every term of
 * R is a resistance, symmetric and the corrections are exact-minus-far of
 * positive definite two-body problems) -- on random configurations with close pairs
 * and close walls, for walls 0, 1, 2: R symmetric and positive definite; the
 * torque-free mobility the rung applies is symmetric, positive definite, equal to
 * the UU block of R^-1 computed here by LU (an independent route), and its apply
 * is its matrix. */
START_TEST(test_symmetric_positive_definite) {
  static double r[3 * NMAX], R[GMAX * GMAX], Ri[GMAX * GMAX], M[9 * NMAX * NMAX], F[3 * NMAX], U[3 * NMAX];
  static lapack_int ipiv[GMAX];
  unsigned long long seed = 0xC0FFEEULL + (unsigned long long)_i;
  long walls = _i % 3;
  /* (in narrow channels the superposed far field itself loses definiteness for
   * clusters touching both walls: 12 beads at h = 8 do, in rpy-wall2's own M) */
  const double h = 50.0;
  const size_t sizes[] = {2, 5, 12};
  for (int rep = 0; rep < 6; rep++) {
    size_t n = sizes[rep % 3], d6 = 6 * n, d3 = 3 * n;
    close_config(&seed, n, walls, h, r);
    fib_mobility *m = lub(n, walls, h, NULL);
    ck_assert_int_eq(fib_lub_resistance(m, r, R), FIB_SUCCESS);
    double sc = maxabs(R, d6 * d6);
    for (size_t i = 0; i < d6; i++)
      for (size_t j = 0; j < i; j++)
        ck_assert_msg(fabs(R[i + j * d6] - R[j + i * d6]) <= 1e-14 * sc, "walls %ld n %zu R(%zu,%zu)", walls, n, i, j);
    ck_assert_msg(min_eigenvalue(R, d6) > 0.0, "walls %ld n %zu: R not positive definite", walls, n);
    /* R^-1 by LU */
    memcpy(Ri, R, d6 * d6 * sizeof *R);
    ck_assert_int_eq(LAPACKE_dgetrf(LAPACK_COL_MAJOR, (lapack_int)d6, (lapack_int)d6, Ri, (lapack_int)d6, ipiv), 0);
    ck_assert_int_eq(LAPACKE_dgetri(LAPACK_COL_MAJOR, (lapack_int)d6, Ri, (lapack_int)d6, ipiv), 0);
    ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
    double ms = maxabs(M, d3 * d3);
    for (size_t i = 0; i < d3; i++)
      for (size_t j = 0; j < d3; j++) {
        ck_assert(M[i * d3 + j] == M[j * d3 + i]);
        ck_assert_msg(fabs(M[i * d3 + j] - Ri[(d3 + i) + (d3 + j) * d6]) <= 1e-9 * ms,
                      "walls %ld n %zu: M_eff(%zu,%zu) %.12g vs (R^-1)_UU %.12g", walls, n, i, j, M[i * d3 + j],
                      Ri[(d3 + i) + (d3 + j) * d6]);
      }
    double Mc[9 * NMAX * NMAX];
    for (size_t i = 0; i < d3; i++)
      for (size_t j = 0; j < d3; j++) Mc[i + j * d3] = M[i * d3 + j];
    ck_assert_msg(min_eigenvalue(Mc, d3) > 0.0, "walls %ld n %zu: M_eff not positive definite", walls, n);
    for (size_t i = 0; i < d3; i++) F[i] = cos(0.7 * (double)i);
    ck_assert_int_eq(fib_mobility_apply(m, r, F, U), FIB_SUCCESS);
    for (size_t i = 0; i < d3; i++) {
      double acc = 0.0;
      for (size_t j = 0; j < d3; j++) acc += M[i * d3 + j] * F[j];
      ck_assert(acc == U[i]);
    }
    fib_mobility_free(m);
  }
}
END_TEST

/* A rigid rotation about y through the origin, v0 = w y^ x r: no strain, no
 * Laplacian (a test flow, not a scene flow). */
static void rotation_eval(const fib_flow *f, const double r[3], double v[3], double grad[9], double lap[3]) {
  double w = f->shear_rate;
  if (v) {
    v[0] = w * r[2];
    v[1] = 0.0;
    v[2] = -w * r[0];
  }
  if (grad) {
    for (int k = 0; k < 9; k++) grad[k] = 0.0;
    grad[2] = w;
    grad[6] = -w;
  }
  if (lap) lap[0] = lap[1] = lap[2] = 0.0;
}
static const fib_flow_type rotation_flow = {"rotation", "rigid rotation about y", rotation_eval};

/* Oracle: the header's equations of motion, R (U - U_inf, Omega - Omega_inf) = (F, 0):
 * a close pair (gap 1e-3 a) in a pure rotation moves rigidly with the fluid --
 * U = w x r for each bead, whatever the lubrication (the correction acts on motion
 * relative to the far-field's free motion only); and in quiescent fluid, the
 * forces a rigid rotation of the same pair needs are those of its far-field rung
 * plus a correction bounded as the gap closes (no 1/xi squeeze in rigid motion). */
START_TEST(test_rigid_motion_no_lubrication) {
  fib_flow rot = {&rotation_flow, 0.0, 0.37, 50.0};
  double r[6] = {0.3, 0.1, 2.0, 0.3 + 2.001 * a * 0.6, 0.1, 2.0 + 2.001 * a * 0.8}, F[6] = {0}, U[6];
  fib_mobility *m = lub(2, 0, 50.0, &rot);
  ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
  for (size_t i = 0; i < 2; i++) {
    ck_assert_double_eq_tol(U[3 * i], 0.37 * r[3 * i + 2], 1e-15);
    ck_assert_double_eq_tol(U[3 * i + 1], 0.0, 1e-15);
    ck_assert_double_eq_tol(U[3 * i + 2], -0.37 * r[3 * i], 1e-15);
  }
  fib_mobility_free(m);
  /* Rigid rotation of a touching pair about its centre in quiescent fluid, beads
   * torque-free: U_i = W x (x_i - c).  The force it needs, F = M_eff^-1 U, is
   * tangential, so it meets Y^A/Y^B only: logarithmic, not 1/xi.  From gap 1e-3 to
   * 1e-5 it grows by less than 10 % while a squeeze force grows 100-fold. */
  double Fn[2];
  for (int k = 0; k < 2; k++) {
    double xi = k ? 1e-5 : 1e-3, rr[6] = {0, 0, 20, (2.0 + xi) * a, 0, 20}, M[36], Ur[6] = {0}, Ff[6];
    fib_mobility *p = lub(2, 0, 50.0, NULL);
    ck_assert_int_eq(fib_mobility_assemble(p, rr, M), FIB_SUCCESS);
    double c = 0.5 * rr[3];
    Ur[2] = -(rr[0] - c); /* W = y^: U = y^ x (x - c) = (z, 0, -x) */
    Ur[5] = -(rr[3] - c);
    /* F = M^-1 U by a small solve */
    double A[36];
    for (int i = 0; i < 6; i++)
      for (int j = 0; j < 6; j++) A[i + 6 * j] = M[6 * i + j];
    lapack_int piv[6];
    memcpy(Ff, Ur, sizeof Ur);
    ck_assert_int_eq(LAPACKE_dgesv(LAPACK_COL_MAJOR, 6, 1, A, 6, piv, Ff, 6), 0);
    Fn[k] = sqrt(Ff[2] * Ff[2] + Ff[5] * Ff[5]);
    ck_assert_double_le(fabs(Ff[0]) + fabs(Ff[3]), 1e-9 * Fn[k]); /* no normal force */
    fib_mobility_free(p);
  }
  ck_assert_double_le(Fn[1] / Fn[0], 1.1);
}
END_TEST

/* A pure strain, v0 = edot (x, 0, -z): extension along x, compression along z. */
static void strain_eval(const fib_flow *f, const double r[3], double v[3], double grad[9], double lap[3]) {
  double e = f->shear_rate;
  if (v) {
    v[0] = e * r[0];
    v[1] = 0.0;
    v[2] = -e * r[2];
  }
  if (grad) {
    for (int k = 0; k < 9; k++) grad[k] = 0.0;
    grad[0] = e;
    grad[8] = -e;
  }
  if (lap) lap[0] = lap[1] = lap[2] = 0.0;
}
static const fib_flow_type strain_flow = {"strain", "pure strain", strain_eval};

/* Oracle: two force-free spheres in a pure strain approach along their line of
 * centres at (1 - A) E:dd r with A -> 1 at contact, 1 - A = O(xi) (Batchelor & Green,
 * J. Fluid Mech. 56, 375, 1972): the gap's lubrication stops the flow from pressing
 * them together.  The far field alone keeps 1 - A(2a) = 5/8 (doc/hydrodynamics.md 6:
 * A = 5(a/r)^3 - 8(a/r)^5); lub gives Batchelor & Green's 1 - A ~ 4.077 xi
 * (tests/check_lub_flow.c holds it to that).  Beyond the cutoff its ambient term is
 * the far field's. */
START_TEST(test_pair_in_strain) {
  fib_flow fl = {&strain_flow, 0.0, 0.8, 50.0};
  double prev = 0.0;
  for (double xi = 1e-2; xi > 1e-5; xi /= 10.0) {
    double s = 2.0 + xi, r[6] = {0.1, 0.2, -0.5 * s * a, 0.1, 0.2, 0.5 * s * a}, U[6], Uf[6];
    fib_mobility *m = lub(2, 0, 50.0, &fl), *f = far_rung(2, 0, 50.0, &fl);
    ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_ambient(f, r, Uf), FIB_SUCCESS);
    double ref = -0.8 * s * a; /* the ambient's own relative velocity E:dd r */
    double oma = (U[5] - U[2]) / ref, oma_far = (Uf[5] - Uf[2]) / ref;
    double A2 = 5.0 / (s * s * s) - 8.0 / pow(s, 5); /* doc/hydrodynamics.md 6, RPY level */
    ck_assert_double_eq_tol(oma_far, 1.0 - A2, 1e-12);
    ck_assert_double_le(oma, 5.0 * xi);
    ck_assert_double_ge(oma, 2.0 * xi);
    if (prev > 0.0) ck_assert_double_le(fabs(prev / oma / 10.0 - 1.0), 0.1); /* ~ xi */
    prev = oma;
    /* the symmetric pair does not drift sideways or spin the flow's way */
    ck_assert_double_eq_tol(U[0] + U[3], 2.0 * 0.8 * 0.1, 1e-12);
    fib_mobility_free(m);
    fib_mobility_free(f);
  }
}
END_TEST

/* Oracle: a neutrally buoyant sphere in shear gdot z next to a wall (Goldman, Cox &
 * Brenner, Chem. Eng. Sci. 22, 653, 1967, part II, eq. 4.11, the near-contact
 * asymptote; not in doc/hydrodynamics.md): U/(gdot h) = 0.7431/(0.6376 - 0.2 ln eps),
 * h = (1 + eps) a the centre height, so the free bead slows down logarithmically
 * instead of lagging by (5/16)(a/z)^3 only (the far field: U/(gdot a) -> 5/6 at
 * contact), and the force that holds a bead fixed at the wall stays finite,
 * 1.7005 x 6 pi eta a gdot h (GCB's table value at contact).  Provenance: the
 * citation was checked against the paper's first page; the constants only
 * against two independent secondary transcriptions, one of which finds the
 * asymptote 6-8 % below GCB's own Table 3 at eps = 1e-3 ... 1e-4 (a misprint is
 * discussed by Chaoui & Feuillebois, Q. J. Mech. Appl. Math. 56, 381, 2003).  The
 * test therefore pins the rung to the quoted asymptote within 4 % (1 % at 1e-3 to
 * 3.5 % at 1e-5 below it: the singular resistances are exact, but the finite force
 * and torque on a fixed bead are the far field's, FT level, 2-3 % low) as a
 * regression guard; the exact one-wall tables of test_one_wall_exact are the
 * accuracy oracle. */
START_TEST(test_wall_shear) {
  fib_flow sh = {&fib_flow_shear, 0.0, 0.6, 50.0};
  fib_mobility *m = lub(1, 1, 50.0, &sh), *f = far_rung(1, 1, 50.0, &sh);
  for (double eps = 1e-3; eps > 5e-6; eps /= 10.0) {
    double r[3] = {0.2, 0.1, (1.0 + eps) * a}, U[3], Uf[3], M[9];
    ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_ambient(f, r, Uf), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_assemble(m, r, M), FIB_SUCCESS);
    double hc = (1.0 + eps) * a, u = U[0] / (0.6 * hc), gcb = 0.7431 / (0.6376 - 0.2 * log(eps));
    fib_ck_rel(u, gcb, 0.04);
    ck_assert_double_gt(Uf[0] / (0.6 * a), 0.8);
    double hold = U[0] / M[0] / (cA * 0.6 * hc); /* F = -M^-1 U_amb, x component */
    fib_ck_rel(hold, 1.7005, 0.04);
    ck_assert_double_eq_tol(U[1], 0.0, 1e-15);
    ck_assert_double_eq_tol(U[2], 0.0, 1e-15);
  }
  fib_mobility_free(m);
  fib_mobility_free(f);
}
END_TEST

/* Oracle: the rung's equations do not depend on the order of the beads.  The pair
 * coefficients are kept between the resistance and the ambient term in loop order
 * (up to 16 per bead; beyond that the ambient term evaluates them again): with the
 * pair cutoff at 30a about 490 of the 780 pairs of a 40-bead chain are inside it and
 * kept, at 80a all 780 are inside and none is kept.  Reversing the chain reverses the
 * loop order; velocities and ambient terms agree to rounding either way. */
START_TEST(test_bead_order) {
  enum { NB = 40 };
  static double r[3 * NB], rr[3 * NB], F[3 * NB], Fr[3 * NB], U[3 * NB], Ur[3 * NB];
  fib_flow pois = {&fib_flow_poiseuille, 1.0, 0.0, 50.0};
  unsigned long long seed = 31;
  chain(NB, 2.1, 10.0, &seed, r);
  for (size_t k = 0; k < NB; k++)
    for (int p = 0; p < 3; p++) {
      rr[3 * k + p] = r[3 * (NB - 1 - k) + p];
      F[3 * k + p] = sin(0.3 * (double)(3 * k + (size_t)p));
    }
  for (size_t k = 0; k < NB; k++)
    for (int p = 0; p < 3; p++) Fr[3 * k + p] = F[3 * (NB - 1 - k) + p];
  const double cuts[] = {30.0, 80.0};
  for (int c = 0; c < 2; c++) {
    fib_mobility *m = lub(NB, 2, 50.0, &pois);
    ck_assert_int_eq(fib_lub_set_cutoffs(m, cuts[c], 1.0, 4.0, 1.0), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_velocity(m, r, F, U), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_velocity(m, rr, Fr, Ur), FIB_SUCCESS);
    double sc = maxabs(U, 3 * NB);
    for (size_t k = 0; k < NB; k++)
      for (int p = 0; p < 3; p++)
        ck_assert_msg(fabs(Ur[3 * k + p] - U[3 * (NB - 1 - k) + p]) <= 1e-11 * sc,
                      "cutoff %g, bead %zu comp %d: %.15g vs %.15g", cuts[c], k, p, Ur[3 * k + p],
                      U[3 * (NB - 1 - k) + p]);
    /* the ambient term alone, too */
    ck_assert_int_eq(fib_mobility_ambient(m, r, U), FIB_SUCCESS);
    ck_assert_int_eq(fib_mobility_ambient(m, rr, Ur), FIB_SUCCESS);
    for (size_t k = 0; k < NB; k++)
      for (int p = 0; p < 3; p++) ck_assert_double_le(fabs(Ur[3 * k + p] - U[3 * (NB - 1 - k) + p]), 1e-11 * sc);
    fib_mobility_free(m);
  }
}
END_TEST

/* Oracle: lub_rung.h (valid cutoffs) and doc/model.md 3 (lub accepts what its
 * far-field rung accepts, with a one-line reason naming both). */
START_TEST(test_setter_and_accepts) {
  fib_mobility *m = lub(2, 0, 50.0, NULL), *f = far_rung(2, 0, 50.0, NULL);
  ck_assert_int_eq(fib_lub_set_cutoffs(m, 6.0, 1.0, 4.0, 1.0), FIB_SUCCESS);
  ck_assert_int_eq(fib_lub_set_cutoffs(m, 2.5, 1.0, 4.0, 1.0), FIB_ERANGE);
  ck_assert_int_eq(fib_lub_set_cutoffs(m, 6.0, -1.0, 4.0, 1.0), FIB_ERANGE);
  ck_assert_int_eq(fib_lub_set_cutoffs(m, 6.0, 1.0, 6.5, 1.0), FIB_ERANGE);
  ck_assert_int_eq(fib_lub_set_cutoffs(m, 6.0, 1.0, 1.5, 1.0), FIB_ERANGE);
  ck_assert_int_eq(fib_lub_set_cutoffs(m, NAN, 1.0, 4.0, 1.0), FIB_ERANGE);
  ck_assert_int_eq(fib_lub_set_cutoffs(f, 6.0, 1.0, 4.0, 1.0), FIB_EINVAL);
  ck_assert_int_eq(fib_lub_set_cutoffs(NULL, 6.0, 1.0, 4.0, 1.0), FIB_EINVAL);
  double r[6] = {0, 0, 1, 1, 0, 1}, R[144];
  ck_assert_int_eq(fib_lub_resistance(f, r, R), FIB_EINVAL);
  fib_mobility_free(m);
  fib_mobility_free(f);
  const char *kv_ok[] = {"model.rung=lub", NULL};
  fib_scene *s = fib_test_scene(kv_ok);
  char msg[512] = "";
  ck_assert_int_eq(fib_mobility_accepts(&fib_mobility_lub, s, msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_scene_set(s, "channel.h", "4", msg, sizeof msg), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_accepts(&fib_mobility_lub, s, msg, sizeof msg), FIB_EREFUSED);
  ck_assert_ptr_nonnull(strstr(msg, "lub"));
  ck_assert_ptr_nonnull(strstr(msg, "rpy-wall2"));
  ck_assert_ptr_null(strchr(msg, '\n'));
  fib_scene_free(s);
  for (long w = 0; w <= 2; w++) ck_assert_ptr_nonnull(fib_lub_far_type(w));
  ck_assert_ptr_null(fib_lub_far_type(3));
}
END_TEST

/* Oracle: lub_rung.h / fib_mobility.h (configure) -- the rung reads its own scene
 * keys: an instance configured from a scene with model.lub_cutoff = 3 and
 * model.lub_wall_cutoff = 2.5 is, bit for bit, one given those cutoffs by
 * fib_lub_set_cutoffs with the default tapers, and differs from the default one
 * (a pair at 4a and beads at height 3a: inside the default cutoffs, outside these).
 * Values the instance refuses (reachable only past the setter's ranges) give
 * FIB_ERANGE and a message naming both keys and values, the instance unchanged. */
START_TEST(test_configure_from_scene) {
  const char *kv[] = {"model.rung=lub",  "fiber.N=2",          "channel.walls=1",
                      "flow.type=shear", "model.lub_cutoff=3", "model.lub_wall_cutoff=2.5",
                      NULL};
  fib_scene *s = fib_test_scene(kv);
  enum { n = 2 };
  double r[3 * n] = {0.0, 0.0, 1.5, 2.0, 0.0, 1.5}, Mc[9 * n * n], Ms[9 * n * n], Md[9 * n * n];
  fib_mobility *mc = lub(n, 1, 50.0, NULL), *ms = lub(n, 1, 50.0, NULL),
               *md = lub(n, 1, 50.0, NULL);
  char msg[256] = "";
  ck_assert_msg(fib_mobility_configure(mc, s, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  ck_assert_int_eq(fib_lub_set_cutoffs(ms, 3.0, FIB_LUB_PAIR_TAPER, 2.5, FIB_LUB_WALL_TAPER),
                   FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_assemble(mc, r, Mc), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_assemble(ms, r, Ms), FIB_SUCCESS);
  ck_assert_int_eq(fib_mobility_assemble(md, r, Md), FIB_SUCCESS);
  ck_assert_int_eq(memcmp(Mc, Ms, sizeof Mc), 0);
  ck_assert_int_ne(memcmp(Mc, Md, sizeof Mc), 0);
  /* A fib_run configures its rung the same way. */
  int st = 0;
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s", msg);
  ck_assert_int_eq(fib_mobility_assemble(fib_run_mobility(run), r, Md), FIB_SUCCESS);
  ck_assert_int_eq(memcmp(Mc, Md, sizeof Mc), 0);
  fib_run_free(run);
  /* The refusal path: a value written past the setter (pair cutoff 2.5 < 2 + taper). */
  size_t k = 0;
  while (k < FIB_RUNG_KEYS_MAX && s->rung_value[k] != 3.0) k++;
  ck_assert_uint_lt(k, FIB_RUNG_KEYS_MAX);
  s->rung_value[k] = 2.5;
  ck_assert_int_eq(fib_mobility_configure(mc, s, msg, sizeof msg), FIB_ERANGE);
  ck_assert_str_eq(msg, "model.lub_cutoff = 2.5, model.lub_wall_cutoff = 2.5: refused by lub");
  ck_assert_int_eq(fib_mobility_assemble(mc, r, Mc), FIB_SUCCESS);
  ck_assert_int_eq(memcmp(Mc, Ms, sizeof Mc), 0);
  run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_ptr_null(run);
  ck_assert_int_eq(st, FIB_ERANGE);
  ck_assert_str_eq(msg, "model.lub_cutoff = 2.5, model.lub_wall_cutoff = 2.5: refused by lub");
  fib_mobility_free(mc);
  fib_mobility_free(ms);
  fib_mobility_free(md);
  fib_scene_free(s);
}
END_TEST

/* Oracle: doc/model.md 9 (fiber symmetries) on lub -- the seed's default scene (N = 20,
 * z0 = 15, rpy-wall2 far field) runs through its 3 flips and ends as max-flips,
 * with finite tumbling times. */
START_TEST(test_default_scene_three_flips) {
  const char *kv[] = {"model.rung=lub", "run.max_flips=3", NULL};
  fib_scene *s = fib_test_scene(kv);
  int st = 0;
  char msg[256];
  fib_run *run = fib_run_alloc(s, &st, msg, sizeof msg);
  ck_assert_msg(run != NULL, "%s", msg);
  fib_run_hooks hk = {NULL, NULL, NULL, NULL};
  ck_assert_msg(fib_run_execute(run, &hk, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  const fib_run_summary *sum = fib_run_get_summary(run);
  ck_assert_str_eq(fib_end_word(sum->end), "max-flips");
  ck_assert_uint_eq(sum->fiber[0].n_flips, 3);
  for (int k = 0; k < 2; k++) ck_assert(isfinite(sum->fiber[0].tau[k]) && sum->fiber[0].tau[k] > 0.0);
  fib_run_free(run);
  fib_scene_free(s);
}
END_TEST

static Suite *lub_suite(void) {
  Suite *s = suite_create("lub");
  TCase *tf = tcase_create("functions");
  tcase_add_test(tf, test_pair_functions_table);
  tcase_add_test(tf, test_pair_functions_exact_series);
  tcase_add_test(tf, test_pair_lubrication_asymptotes);
  tcase_add_test(tf, test_pair_rpy_functions);
  tcase_add_test(tf, test_wall_functions);
  tcase_add_test(tf, test_strain_functions_pecnut);
  tcase_add_test(tf, test_strain_asymptotes);
  tcase_add_test(tf, test_strain_series_far);
  tcase_add_test(tf, test_strain_batchelor_green);
  suite_add_tcase(s, tf);
  TCase *tk = tcase_create("far field");
  tcase_add_test(tk, test_rotation_kernels_are_curls);
  tcase_add_test(tk, test_far_grand_symmetric_pd);
  tcase_add_test(tk, test_far_wall_self);
  suite_add_tcase(s, tk);
  TCase *tr = tcase_create("rung");
  tcase_add_test(tr, test_two_spheres_exact);
  tcase_add_test(tr, test_two_spheres_default_cutoff);
  tcase_add_test(tr, test_two_spheres_lubrication_limits);
  tcase_add_test(tr, test_one_wall_exact);
  tcase_add_test(tr, test_one_wall_lubrication_limits);
  tcase_add_test(tr, test_equals_far_field_beyond_cutoffs);
  tcase_add_test(tr, test_walls_far_away);
  tcase_add_test(tr, test_cutoffs_continuous);
  tcase_add_loop_test(tr, test_symmetric_positive_definite, 0, 3);
  tcase_add_test(tr, test_rigid_motion_no_lubrication);
  tcase_add_test(tr, test_pair_in_strain);
  tcase_add_test(tr, test_wall_shear);
  tcase_add_test(tr, test_bead_order);
  tcase_add_test(tr, test_setter_and_accepts);
  tcase_add_test(tr, test_configure_from_scene);
  suite_add_tcase(s, tr);
  TCase *tl = tcase_create("run");
  tcase_set_tags(tl, "long");
  tcase_set_timeout(tl, 600);
  tcase_add_test(tl, test_default_scene_three_flips);
  suite_add_tcase(s, tl);
  return s;
}

FIB_CHECK_MAIN(lub_suite)
