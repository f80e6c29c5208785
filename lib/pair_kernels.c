/* pair_kernels.c -- the fused pair passes of lib/pair_kernels.h.
 *
 * Compiled three times (Makefile): plain (the scalar reference, generic x86-64,
 * no FMA contraction), with FIB_ISA_AVX2 (-mavx2 -mfma) and with FIB_ISA_AVX512
 * (-mavx512f, 512-bit vectors); lib/isa.c picks one at run time.  The source is
 * the same: variants differ only in vector width and FMA rounding (tests compare
 * them with the scalar one at 1e-13).
 *
 * Loop shape: for each target row i, one `omp simd` loop over j > i that reduces
 * the target's sums (U_i += M_ij F_j) and updates the source's entries
 * (U_j += M_ij^T F_i, contiguous in j, so they vectorise as plain loads and
 * stores).  The overlap branch of the free RPY block and the coincident-centre
 * guard are selects, not branches. */
#include <math.h>
#include "pair_kernels.h"
#include "wall_kernels.h"

/* The generated stresslet image kernels, inlined (see wall_kernels_gen.c). */
#define FIB_WK_API static inline __attribute__((always_inline))
#define fib_wall_uf_raw pk_uf_raw_unused
#define fib_wall_stresslet_raw pk_stresslet_raw_unused
#define fib_wall_stresslet_rot_raw pk_rot_raw_unused
#define fib_wall_stresslet_rot_xz_raw pk_rot_xz_raw_unused
#define fib_wall_stresslet_xz_raw pk_stresslet_xz_raw
#define fib_wall_stresslet_xz2_raw pk_stresslet_xz2_raw
#include "wall_kernels_gen.c"
#undef fib_wall_uf_raw
#undef fib_wall_stresslet_raw
#undef fib_wall_stresslet_rot_raw
#undef fib_wall_stresslet_rot_xz_raw
#undef fib_wall_stresslet_xz_raw
#undef fib_wall_stresslet_xz2_raw

#include "isa_variant.h"

#define INLINE static inline __attribute__((always_inline))

/* Lanes of a vector of doubles: each row's pair loop runs to the next whole
 * number of vectors past n (into the padding beads of pair_dispatch.h, whose
 * pairs add exact zeros), so the vectorised loop never ends in a scalar
 * remainder, which at 100 beads would be a third of the work. */
#if defined(FIB_ISA_AVX512)
#define LANES 8
#elif defined(FIB_ISA_AVX2)
#define LANES 4
#else
#define LANES 1
#endif
/* One past the last source of row i. */
#define ROW_END(i, n) ((i) + 1 + (((n) - (i)-1 + LANES - 1) / LANES) * LANES)

/* The vector variants reduce the target's sums in vector lanes (a different
 * summation order); the scalar reference keeps the sequential one. */
#if defined(FIB_ISA_AVX2) || defined(FIB_ISA_AVX512)
#define SIMD_REDUCE _Pragma("omp simd reduction(+ : uix, uiy, uiz)")
#else
#define SIMD_REDUCE
#endif

/* Free-space RPY coefficients f, g' (g' = g/r^2, so that g r^r^ F = g' d (d.F))
 * for the separation d, r2 = |d|^2, in units of mu0 (lib/rpy_kernels.h). */
INLINE void rpy_fg(double r2, double a, double inva, double *f, double *gp) {
  /* Selects as arithmetic masks (0.0 or 1.0): GCC if-converts ternaries whose
   * arms it sank a division into only with AVX-512 masking, so the AVX2 and
   * scalar variants would not vectorise. */
  const double r = sqrt(r2);
  const double far = (double)(r >= 2.0 * a), ok = (double)(r > 0.0);
  const double inv = 1.0 / (r + (1.0 - ok)); /* r = 0: coincident, g r^r^ = 0 */
  const double inv2 = inv * inv, s = 0.75 * a * inv, q = a * a * inv2;
  const double ff = s * (1.0 + (2.0 / 3.0) * q), gf = s * (1.0 - 2.0 * q);
  const double fn = 1.0 - (9.0 / 32.0) * r * inva, gn = (3.0 / 32.0) * r * inva; /* no division in the loop */
  *f = far * ff + (1.0 - far) * fn;
  *gp = ok * (far * gf + (1.0 - far) * gn) * inv2;
}

/* The image unit vector e = R/|R| and the five coefficients F1..F5 of the
 * Rotne-Prager-Blake wall block (pair_kernels.h) for the image vector (Rx, Ry,
 * Rz = z_i + z_j) and source height zj: the one body behind the mobility pass
 * (wall_pair) and the dense assembly (wall_block9). */
INLINE void wall_coeffs(double Rx, double Ry, double Rz, double zj, double a, double e[3], double F[5]) {
  const double inv = 1.0 / sqrt(Rx * Rx + Ry * Ry + Rz * Rz);
  const double ex = Rx * inv, ey = Ry * inv, ez = Rz * inv;
  const double s = a * inv, q = zj * inv, w = ez - q;
  const double s2 = s * s, s3 = s2 * s, s5 = s3 * s2, ez2 = ez * ez;
  const double a3 = 1.0 - 5.0 * ez2; /* shared by F1..F3 */
  const double F1 = -0.25 * (3.0 * (1.0 + 2.0 * q * w) * s + 2.0 * (1.0 - 3.0 * ez2) * s3 - 2.0 * a3 * s5);
  const double F2 = -0.25 * (3.0 * (1.0 - 6.0 * q * w) * s - 6.0 * a3 * s3 + 10.0 * (1.0 - 7.0 * ez2) * s5);
  const double F3 = 0.5 * (3.0 * q * (1.0 - 6.0 * ez * w) * s - 6.0 * ez * a3 * s3 +
                           10.0 * ez * (2.0 - 7.0 * ez2) * s5);
  const double F4 = 0.5 * (3.0 * q * s - 10.0 * ez * s5);
  const double F5 = -(3.0 * q * q * s + 3.0 * ez2 * s3 + (2.0 - 15.0 * ez2) * s5);
  e[0] = ex;
  e[1] = ey;
  e[2] = ez;
  F[0] = F1;
  F[1] = F2;
  F[2] = F3;
  F[3] = F4;
  F[4] = F5;
}

/* The wall block F1..F5 (pair_kernels.h) for the image vector (Rx, Ry, Rz =
 * z_i + z_j) and source height zj, applied to both directions:
 * (ui) += dM_ij Fj, (uj) += dM_ij^T Fi. */
INLINE void wall_pair(double Rx, double Ry, double Rz, double zj, double a, double fjx, double fjy,
                      double fjz, double fix, double fiy, double fiz, double *uix, double *uiy,
                      double *uiz, double *ujx, double *ujy, double *ujz) {
  double e[3], F[5];
  wall_coeffs(Rx, Ry, Rz, zj, a, e, F);
  const double ex = e[0], ey = e[1], ez = e[2];
  const double F1 = F[0], F2 = F[1], F3 = F[2], F4 = F[3], F5 = F[4];
  const double eFj = ex * fjx + ey * fjy + ez * fjz, eFi = ex * fix + ey * fiy + ez * fiz;
  const double ci = F2 * eFj + F3 * fjz, cj = F2 * eFi + F4 * fiz;
  *uix += F1 * fjx + ex * ci;
  *uiy += F1 * fjy + ey * ci;
  *uiz += F1 * fjz + ez * ci + F4 * eFj + F5 * fjz;
  *ujx += F1 * fix + ex * cj;
  *ujy += F1 * fiy + ey * cj;
  *ujz += F1 * fiz + ez * cj + F3 * eFi + F5 * fiz;
}

/* The pass for a compile-time wall count (the three callers below), so that the
 * loop carries no wall branches. */
INLINE void mf_rows(const fib_soa *v, double a, double h, const int walls, size_t i0, size_t i1) {
  const double *x = v->x, *y = v->y, *z = v->z, *zm = v->zm;
  const double *fx = v->fx, *fy = v->fy, *fz = v->fz;
  double *ux = v->ux, *uy = v->uy, *uz = v->uz;
  const size_t n = v->n;
  const double inva = 1.0 / a;
  (void)h;
  /* The diagonal blocks, mu0 I plus the wall self terms, in one vector loop
   * over the rows: inside each row they would be a scalar chain of a square
   * root and a division, a fifth of the time at 100 beads. */
#pragma omp simd
  for (size_t i = i0; i < i1; i++) {
    const double fix = fx[i], fiy = fy[i], fiz = fz[i];
    double uix = fix, uiy = fiy, uiz = fiz;
    if (walls >= 1) {
      double sx = 0.0, sy = 0.0, sz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
      wall_pair(0.0, 0.0, 2.0 * z[i], z[i], a, fix, fiy, fiz, 0.0, 0.0, 0.0, &sx, &sy, &sz, &tx, &ty, &tz);
      uix += sx;
      uiy += sy;
      uiz += sz;
      if (walls == 2) {
        sx = sy = sz = 0.0;
        wall_pair(0.0, 0.0, 2.0 * zm[i], zm[i], a, fix, fiy, -fiz, 0.0, 0.0, 0.0, &sx, &sy, &sz, &tx, &ty, &tz);
        uix += sx;
        uiy += sy;
        uiz -= sz;
      }
    }
    ux[i] += uix;
    uy[i] += uiy;
    uz[i] += uiz;
  }
  for (size_t i = i0; i < i1; i++) {
    const double xi = x[i], yi = y[i], zi = z[i], fix = fx[i], fiy = fy[i], fiz = fz[i];
    const double zmi = walls == 2 ? zm[i] : 0.0;
    double uix = 0.0, uiy = 0.0, uiz = 0.0;
    const size_t jend = ROW_END(i, n);
SIMD_REDUCE
    for (size_t j = i + 1; j < jend; j++) {
      const double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j];
      const double fjx = fx[j], fjy = fy[j], fjz = fz[j];
      const double dxy2 = dx * dx + dy * dy;
      double f, gp;
      rpy_fg(dxy2 + dz * dz, a, inva, &f, &gp);
      const double dFj = dx * fjx + dy * fjy + dz * fjz, dFi = dx * fix + dy * fiy + dz * fiz;
      double ui0 = f * fjx + gp * dx * dFj, ui1 = f * fjy + gp * dy * dFj, ui2 = f * fjz + gp * dz * dFj;
      double uj0 = f * fix + gp * dx * dFi, uj1 = f * fiy + gp * dy * dFi, uj2 = f * fiz + gp * dz * dFi;
      if (walls >= 1)
        wall_pair(dx, dy, zi + z[j], z[j], a, fjx, fjy, fjz, fix, fiy, fiz, &ui0, &ui1, &ui2, &uj0, &uj1, &uj2);
      if (walls == 2) {
        /* top wall: the bottom form in mirrored coordinates, P on both sides */
        double ti0 = 0.0, ti1 = 0.0, ti2 = 0.0, tj0 = 0.0, tj1 = 0.0, tj2 = 0.0;
        wall_pair(dx, dy, zmi + zm[j], zm[j], a, fjx, fjy, -fjz, fix, fiy, -fiz, &ti0, &ti1, &ti2, &tj0, &tj1,
                  &tj2);
        ui0 += ti0;
        ui1 += ti1;
        ui2 -= ti2;
        uj0 += tj0;
        uj1 += tj1;
        uj2 -= tj2;
      }
      uix += ui0;
      uiy += ui1;
      uiz += ui2;
      ux[j] += uj0;
      uy[j] += uj1;
      uz[j] += uj2;
    }
    ux[i] += uix;
    uy[i] += uiy;
    uz[i] += uiz;
  }
}

static void ISA(mf)(const fib_soa *v, double a, double h, int walls, size_t i0, size_t i1) {
  if (walls == 0) mf_rows(v, a, h, 0, i0, i1);
  else if (walls == 1) mf_rows(v, a, h, 1, i0, i1);
  else mf_rows(v, a, h, 2, i0, i1);
}

/* Free-space stresslet coefficients (lib/rpy_kernels.h) divided by the powers of
 * r that turn r^ into d: dU = alpha' E.d + beta' d (d.E.d), alpha' = alpha/r,
 * beta' = beta/r^3; zero for coincident centres. */
INLINE void stresslet_ab(double r2, double a, double inva, double *al, double *be) {
  const double r = sqrt(r2);
  const double far = (double)(r >= 2.0 * a), ok = (double)(r > 0.0); /* masks, as in rpy_fg */
  const double inv = 1.0 / (r + (1.0 - ok)), inv2 = inv * inv;
  const double a2 = a * a, a5r4 = a2 * a2 * a * inv2 * inv2;
  const double alf = -(8.0 / 3.0) * a5r4, bef = -2.5 * a2 * a * inv2 + (20.0 / 3.0) * a5r4;
  const double aln = (5.0 * r2 - 12.0 * a * r) * (inva / 24.0), ben = -5.0 * r2 * (inva / 96.0);
  *al = ok * (far * alf + (1.0 - far) * aln) * inv;
  *be = ok * (far * bef + (1.0 - far) * ben) * inv * inv2;
}

/* Image velocities both ways for the image vector R = (Rx, Ry, Rz) of target i,
 * source j (heights zi, zj): (ui) += cj raw_ij, (uj) += ci raw_ji, where cj, ci =
 * a Exz of the sources (wall_kernels.h: U = a Exz * raw).  One square root and
 * division for both directions. */
INLINE void wall_xz2(double Rx, double Ry, double Rz, double zi, double zj, double a, double cj, double ci,
                     double *ui0, double *ui1, double *ui2, double *uj0, double *uj1, double *uj2) {
  const double inv = 1.0 / sqrt(Rx * Rx + Ry * Ry + Rz * Rz);
  double d[6];
  pk_stresslet_xz2_raw(Rx * inv, Ry * inv, Rz * inv, zj * inv, zi * inv, a * inv, d);
  *ui0 += cj * d[0];
  *ui1 += cj * d[1];
  *ui2 += cj * d[2];
  *uj0 += ci * d[3];
  *uj1 += ci * d[4];
  *uj2 += ci * d[5];
}

/* The diagonal image term (target = source): the unit-Exz kernel at e = z^,
 * q = 1/2, s = a/(2 z). */
INLINE void wall_xz_self(double z, double a, double c, double *u0, double *u1, double *u2) {
  double d[3];
  pk_stresslet_xz_raw(0.0, 0.0, 1.0, 0.5, 0.5 * a / z, d);
  *u0 += c * d[0];
  *u1 += c * d[1];
  *u2 += c * d[2];
}

INLINE void st_rows(const fib_soa *v, const double *exz, double a, double h, const int walls, size_t i0,
                    size_t i1) {
  const double *x = v->x, *y = v->y, *z = v->z, *zm = v->zm;
  double *ux = v->ux, *uy = v->uy, *uz = v->uz;
  const size_t n = v->n;
  const double inva = 1.0 / a;
  (void)h;
  /* the image of a bead's own stresslet (the near-wall lag), as in mf_rows */
  if (walls >= 1) {
#pragma omp simd
    for (size_t i = i0; i < i1; i++) {
      double uix = 0.0, uiy = 0.0, uiz = 0.0;
      wall_xz_self(z[i], a, a * exz[i], &uix, &uiy, &uiz);
      if (walls == 2) {
        double t0 = 0.0, t1 = 0.0, t2 = 0.0;
        wall_xz_self(zm[i], a, -a * exz[i], &t0, &t1, &t2);
        uix += t0;
        uiy += t1;
        uiz -= t2;
      }
      ux[i] += uix;
      uy[i] += uiy;
      uz[i] += uiz;
    }
  }
  for (size_t i = i0; i < i1; i++) {
    const double xi = x[i], yi = y[i], zi = z[i], ei = exz[i];
    const double zmi = walls == 2 ? zm[i] : 0.0;
    double uix = 0.0, uiy = 0.0, uiz = 0.0;
    const size_t jend = ROW_END(i, n);
SIMD_REDUCE
    for (size_t j = i + 1; j < jend; j++) {
      const double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j], ej = exz[j];
      double al, be;
      stresslet_ab(dx * dx + dy * dy + dz * dz, a, inva, &al, &be);
      /* E = Exz (x^z^ + z^x^): E.d = Exz (dz, 0, dx), d.E.d = 2 Exz dx dz.  On i from
       * j's stresslet with d = x_i - x_j; on j from i's with -d (kernel odd in d). */
      const double ddz = 2.0 * dx * dz;
      double ui0 = ej * (al * dz + be * dx * ddz), ui1 = ej * be * dy * ddz, ui2 = ej * (al * dx + be * dz * ddz);
      double uj0 = -ei * (al * dz + be * dx * ddz), uj1 = -ei * be * dy * ddz,
             uj2 = -ei * (al * dx + be * dz * ddz);
      if (walls >= 1) wall_xz2(dx, dy, zi + z[j], zi, z[j], a, a * ej, a * ei, &ui0, &ui1, &ui2, &uj0, &uj1, &uj2);
      if (walls == 2) {
        /* top wall: mirrored coordinates, strain P E P = -Exz, velocity P dU */
        double ti0 = 0.0, ti1 = 0.0, ti2 = 0.0, tj0 = 0.0, tj1 = 0.0, tj2 = 0.0;
        wall_xz2(dx, dy, zmi + zm[j], zmi, zm[j], a, -a * ej, -a * ei, &ti0, &ti1, &ti2, &tj0, &tj1, &tj2);
        ui0 += ti0;
        ui1 += ti1;
        ui2 -= ti2;
        uj0 += tj0;
        uj1 += tj1;
        uj2 -= tj2;
      }
      uix += ui0;
      uiy += ui1;
      uiz += ui2;
      ux[j] += uj0;
      uy[j] += uj1;
      uz[j] += uj2;
    }
    ux[i] += uix;
    uy[i] += uiy;
    uz[i] += uiz;
  }
}

static void ISA(st)(const fib_soa *v, const double *exz, double a, double h, int walls, size_t i0,
                    size_t i1) {
  if (walls == 0) st_rows(v, exz, a, h, 0, i0, i1);
  else if (walls == 1) st_rows(v, exz, a, h, 1, i0, i1);
  else st_rows(v, exz, a, h, 2, i0, i1);
}

/* ---- the dense assembly ---------------------------------------------------- */

/* The wall block F1..F5 of wall_pair as a matrix, B[3p + q] += s_p s_q (F1 d_pq +
 * F2 e_p e_q + F3 e_p d_qz + F4 d_pz e_q + F5 d_pz d_qz), with s_z = sz (1 for the
 * bottom wall, -1 for the mirrored top wall: P B P) and s_x = s_y = 1. */
INLINE void wall_block9(double Rx, double Ry, double Rz, double zj, double a, double sz, double *b00,
                        double *b01, double *b02, double *b10, double *b11, double *b12, double *b20,
                        double *b21, double *b22) {
  double e[3], F[5];
  wall_coeffs(Rx, Ry, Rz, zj, a, e, F);
  const double ex = e[0], ey = e[1], ez = e[2], ez2 = ez * ez;
  const double F1 = F[0], F2 = F[1], F3 = F[2], F4 = F[3], F5 = F[4];
  const double gx = F2 * ex, gy = F2 * ey;
  *b00 += F1 + gx * ex;
  *b01 += gx * ey;
  *b02 += sz * (gx * ez + F3 * ex);
  *b10 += gy * ex;
  *b11 += F1 + gy * ey;
  *b12 += sz * (gy * ez + F3 * ey);
  *b20 += sz * (F2 * ez * ex + F4 * ex);
  *b21 += sz * (F2 * ez * ey + F4 * ey);
  *b22 += F1 + F2 * ez2 + F3 * ez + F4 * ez + F5;
}

/* Pairs per vector chunk of a dense row: the nine block entries of a chunk of
 * sources are computed in one vectorised loop into stack arrays (no scatter in
 * the loop), then copied into the row-major matrix. */
#define DENSE_CHUNK 64

INLINE void dense_rows(const fib_soa *v, const double *damp, double a, double scale, const int walls,
                       size_t i0, size_t i1, double *M) {
  const double *x = v->x, *y = v->y, *z = v->z, *zm = v->zm;
  const size_t n = v->n, d = 3 * n;
  const double inva = 1.0 / a;
  double B[9][DENSE_CHUNK];
  for (size_t i = i0; i < i1; i++) {
    const double xi = x[i], yi = y[i], zi = z[i], zmi = walls == 2 ? zm[i] : 0.0;
    const double bi = damp ? damp[i] : 1.0;
    double *row0 = M + 3 * i * d, *row1 = row0 + d, *row2 = row1 + d;
    /* the diagonal block: mu0 I plus the wall self terms */
    {
      double s9[9] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
      if (walls >= 1)
        wall_block9(0.0, 0.0, 2.0 * zi, zi, a, 1.0, s9, s9 + 1, s9 + 2, s9 + 3, s9 + 4, s9 + 5, s9 + 6, s9 + 7,
                    s9 + 8);
      if (walls == 2)
        wall_block9(0.0, 0.0, 2.0 * zmi, zmi, a, -1.0, s9, s9 + 1, s9 + 2, s9 + 3, s9 + 4, s9 + 5, s9 + 6,
                    s9 + 7, s9 + 8);
      const double c = scale * bi * bi;
      for (int q = 0; q < 3; q++) {
        row0[3 * i + q] = c * s9[q];
        row1[3 * i + q] = c * s9[3 + q];
        row2[3 * i + q] = c * s9[6 + q];
      }
    }
    for (size_t j0 = i + 1; j0 < n; j0 += DENSE_CHUNK) {
      const size_t nc = n - j0 < DENSE_CHUNK ? n - j0 : DENSE_CHUNK;
#pragma omp simd
      for (size_t c = 0; c < nc; c++) {
        const size_t j = j0 + c;
        const double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j];
        double f, gp;
        rpy_fg(dx * dx + dy * dy + dz * dz, a, inva, &f, &gp);
        double b00 = f + gp * dx * dx, b01 = gp * dx * dy, b02 = gp * dx * dz;
        double b11 = f + gp * dy * dy, b12 = gp * dy * dz, b22 = f + gp * dz * dz;
        double b10 = b01, b20 = b02, b21 = b12;
        if (walls >= 1)
          wall_block9(dx, dy, zi + z[j], z[j], a, 1.0, &b00, &b01, &b02, &b10, &b11, &b12, &b20, &b21, &b22);
        if (walls == 2)
          wall_block9(dx, dy, zmi + zm[j], zm[j], a, -1.0, &b00, &b01, &b02, &b10, &b11, &b12, &b20, &b21,
                      &b22);
        B[0][c] = b00;
        B[1][c] = b01;
        B[2][c] = b02;
        B[3][c] = b10;
        B[4][c] = b11;
        B[5][c] = b12;
        B[6][c] = b20;
        B[7][c] = b21;
        B[8][c] = b22;
      }
      for (size_t c = 0; c < nc; c++) {
        const size_t j = j0 + c;
        const double s = scale * bi * (damp ? damp[j] : 1.0);
        double *p0 = row0 + 3 * j, *p1 = row1 + 3 * j, *p2 = row2 + 3 * j;
        p0[0] = s * B[0][c];
        p0[1] = s * B[1][c];
        p0[2] = s * B[2][c];
        p1[0] = s * B[3][c];
        p1[1] = s * B[4][c];
        p1[2] = s * B[5][c];
        p2[0] = s * B[6][c];
        p2[1] = s * B[7][c];
        p2[2] = s * B[8][c];
      }
    }
  }
}

static void ISA(dense)(const fib_soa *v, const double *damp, double a, double scale, int walls, size_t i0,
                       size_t i1, double *M) {
  if (walls == 0) dense_rows(v, damp, a, scale, 0, i0, i1, M);
  else if (walls == 1) dense_rows(v, damp, a, scale, 1, i0, i1, M);
  else dense_rows(v, damp, a, scale, 2, i0, i1, M);
}

const fib_pair_kernels ISA(fib_pair_kernels) = {ISA_NAME, ISA(mf), ISA(st), ISA(dense)};
