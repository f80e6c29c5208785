#!/usr/bin/env python3
"""Tabulate the exact two-sphere and sphere-wall resistance functions of fibflow's `lub` rung.

    python3 scripts/derive/lub_tables.py            # compute, check, write lib/lub_tables.c
    python3 scripts/derive/lub_tables.py --check    # compute, check, compare with the committed file

A developer tool only: the generated C is committed and the build never runs this script
(numpy and mpmath needed; about 4 minutes, almost all of it the Jeffrey-Onishi recurrences, whose
coefficients are cached in build/derive-cache/ keyed by the source of the recurrence functions and
M, so that later runs take about 2 minutes; --no-cache recomputes).  Reads tests/data/
pecnut_resistance_lambda1.txt and batchelor_green_AB.txt (made by scripts/derive/pecnut_oracles.py).
Formulas: doc/hydrodynamics.md sections 4.1-4.4 and 5.1-5.4 (cited as "ref").

Two spheres (equal radii a, s = r/a, gap xi = s - 2, t = 2/s), JO normalisation (A-type by
6 pi eta a, B-type by 4 pi eta a^2, C-type by 8 pi eta a^3):

  * X^A, Y^A, Y^B, Y^C: the twin-multipole recurrences of Jeffrey & Onishi (J. Fluid Mech.
    139, 261, 1984) as corrected by Townsend (Phys. Fluids 35, 127126, 2023), written out in
    ref 5.2, give the far-field series sum_m c_m t^m (float64; P, Q, V are stored scaled by
    2^-(p+q) so that nothing overflows up to m = 300).
  * X^C: Jeffery's (1915) exact sums X11C -+ X12C = sinh^3(alpha) sum_n (+-1)^(n+1) csch^3(n alpha),
    cosh(alpha) = s/2 (ref 5.2), expanded exactly in t with integer arithmetic: with
    x = e^-alpha, t = 2x/(1 + x^2), sinh^3(alpha) csch^3(n alpha) = x^(3(n-1)) (1-x^2)^3/(1-x^(2n))^3,
    and x = sum_k Catalan_k (t/2)^(2k+1).
  * Each function is F = sign * S with S an even or odd series; it is stored in the
    singularity-subtracted form of ref 5.2 (JO's "arbitrary separation" trick),
        even: S = g1 t^2/(1-t^2) - g2 ln(1-t^2) - g3 ((1-t^2)/t^2) ln(1-t^2) + sum_m d_m t^m,
        odd:  S = g1 t/(1-t^2) + g2 L + g3 [((1-t^2)/t^2) L - 2/t] + sum_m d_m t^m,
    L = ln((1+t)/(1-t)), d_0 = c_0 - g3, d_m = c_m - g1 - 2 g2/m + 4 g3/(m(m+2)), with the
    near-contact constants (g1, g2, g3) of ref 5.2/5.4.  The closed forms carry the 1/xi,
    ln(1/xi) and xi ln(1/xi) singularities exactly, so the truncated series is accurate
    down to contact.

Two spheres in an ambient strain (FTS level; Kim & Karrila 11.3 normalisation, G by 4 pi eta a^2,
H by 8 pi eta a^3; convention and index meaning in lib/lub_functions.h and at STRAIN_SPEC below):

  * X^G_11, X^G_12, Y^G_11, Y^G_12, Y^H_11, Y^H_12 from the n = 2 (stresslet) coefficients of the same
    X^A, Y^A and Y^C recurrences (Jeffrey, Phys. Fluids A 4, 16, 1992; Townsend 2023), stored in the
    same singularity-subtracted form with Jeffrey's (1992) near-contact constants as corrected by
    Townsend.  Checks (assertions 7-12 below): the constants against the series (d_m -> 0, no
    xi ln xi left in the remainder), the truncation at contact, the subtracted form against the raw
    series, the lambda = 1 table of Pecnut/stokesian-dynamics (Wilson's values; Townsend's near-field
    forms and their contact constants), and Batchelor & Green's A(s), B(s) solved from the 12 x 12
    FT resistance with the strain drive, against the oracle table from Wilson's mobility scalars,
    the exact far-field series (derived here in rational arithmetic) and the near-contact limits.

One sphere above a no-slip plane (centre height h, gap eps = h/a - 1):

  * lambda_perp = F/(6 pi eta a U): Brenner's (Chem. Eng. Sci. 16, 242, 1961) series (ref 4.1),
    mpmath at 30 digits (its terms cancel for small n alpha);
  * F*, G*, G_r: O'Neill (Mathematika 11, 67, 1964) and Dean & O'Neill (Mathematika 10, 13,
    1963) bispherical solutions with the corrected rotation problem of ref 4.2
    (translation: drag 6 pi eta a U F*, torque 8 pi eta a^2 U G*; rotation about a parallel
    axis: torque 8 pi eta a^3 Omega G_r), float64 (checked against mpmath to 4e-10 at
    eps = 1e-6);
  * rotation about the normal (Jeffery 1915): sinh^3(alpha) sum_n csch^3(n alpha) with
    cosh(alpha) = h/a -- the same sum as X11C - X12C at s = 2h/a (counter-rotating spheres
    have a no-slip midplane), so the C code takes it from the X^C series.
  The first four are tabulated as regular parts (the near-contact singular terms of ref 4.4
  subtracted) on a grid uniform in u = ln(eps), 30 nodes a decade, eps = 1e-6 ... 8, with the
  second derivatives of the not-a-knot cubic spline through them; the rung uses eps <= 4.

Assertions (the script exits non-zero and writes nothing if any fails):
  1. X^A from the recurrence = the exact bispherical X11A +- X12A (Stimson & Jeffery 1926;
     Brenner 1961; ref 5.2) at s = 2.001 ... 10 (relative 1e-7 for s >= 2.01, 3e-7 at 2.001).
  2. X^C from the exact t-series = Jeffery's sums at the same s (2e-6 absolute for s <= 2.01,
     1e-8 at 2.05, 1e-10 for s >= 2.1: the truncation at t^200).
  3. All ten resistance functions = the table of ref 5.3 (2e-5 absolute for s <= 2.01, where
     the table itself is uncertain to 2e-5; 1e-6 for s >= 2.1).
  4. All ten mobility functions (the FT two-body inversion of ref 5.1) = the mobility table
     of ref 5.3 (same tolerances), and the RPY limits far out (x12a -> 3/(2s) - 1/s^3 ...).
  5. The near-contact constants of ref 5.4 (contact limits of the regular parts, 2e-4).
  6. Sphere-wall: O'Neill's printed F*, G* and the corrected G_r of ref 4.2; the exact
     columns of table 4.3 (mu_par torque-free, mu_perp, Omega_y/F_x, mu^rr_par, mu^rr_perp),
     1e-6; the constants of ref 4.4 at eps = 1e-5 (2e-4); reciprocity F_r = (4/3) G*; the
     spline = direct evaluation at every interval midpoint with eps <= 4 (2e-8 x max(|value|, 1)).
  7. Strain functions: |d_m| <= 3e-5 for m >= 150 (g1, g2), the fitted xi ln xi coefficient of the
     regular remainder on xi = 0.02 ... 0.3 below 1e-3 (g3).
  8. Their truncation at contact (spread of the last partial sums) <= 1e-4 absolute.
  9. Subtracted form = raw series sum c_m t^m at s = 2.5 ... 8, 1e-12 relative.
 10. Pecnut lambda = 1 table: Wilson's values (s >= 2.025; FT and G/H) to 2e-5 / 3e-6 / 1e-6 of
     max(|value|, 0.01) (s < 2.07 / < 2.15 / beyond); near-field forms (s <= 2.02) to 0.8 xi + 2e-4;
     contact constants to 2e-4.
 11. float64 recurrences = exact rational ones (m <= 13); A, B exact far-field series; the 12 x 12
     solve = the scalar closed forms; parity F_2 = -F_1, T_2 = T_1; far field through s^-13.
 12. A, B = tests/data/batchelor_green_AB.txt to 1e-5 of max(|value|, 0.01); A -> 1, 1 - A ~ 4.07 xi,
     B rising towards 0.406 near contact.
 13. The contact constants alone give Batchelor & Green's 1 - A ~ 4.077 xi (2e-3) and B(contact) =
     0.406 (1e-3): a literature check of the X^G and of the Y^G + Y^H contact constants.
"""
import argparse
import difflib
import math
import os
import sys
import time
from fractions import Fraction

import mpmath as mp
import numpy as np

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "lib", "lub_tables.c")
OUT = os.path.normpath(OUT)
CACHE = os.path.normpath(os.path.join(os.path.dirname(OUT), "..", "build", "derive-cache"))
M_TERMS = 200          # highest power of t kept in the two-sphere series
WALL_EPS_MIN = 1e-6    # table range (the rung clamps gaps below it) ...
WALL_EPS_MAX = 8.0     # ... to twice the largest gap the rung uses (4: centre height 5a),
WALL_EPS_USED = 4.0    # so that the spline's end intervals are never used
WALL_PER_DECADE = 30

failures = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what, file=sys.stderr)
    if not ok:
        failures.append(what)


# ---------------------------------------------------------------- two spheres

def jo_series(M):
    """c_m (m = 0..M) of the JO far-field series: returns dict XA, YA, YB, YC (ref 5.2)."""
    N = M + 2
    binom_n = np.zeros((N + 1, N + 1))   # C(n+s, n) 2^-(n+s)   (X^A)
    binom_n1 = np.zeros((N + 1, N + 1))  # C(n+s, n+1) 2^-(n+s) (Y^A, Y^C)
    for n in range(N + 1):
        for s in range(N + 1):
            binom_n[n, s] = math.comb(n + s, n) * 2.0 ** (-(n + s))
            binom_n1[n, s] = math.comb(n + s, n + 1) * 2.0 ** (-(n + s))
    # Scaled arrays Ph[n, p, q] = P_npq / 2^(p+q): a reference at total order k - j
    # carries the factor 2^-j (the binomial tables above hold 2^-(n+s)).
    # X^A
    P = np.zeros((N, M + 1, M + 1))
    V = np.zeros_like(P)
    P[1, 0, 0] = V[1, 0, 0] = 1.0
    # Y^A/Y^B (index 0) and Y^C (index 1) share the recurrence, not the start values.
    Py = np.zeros((N, M + 1, M + 1, 2))
    Qy = np.zeros_like(Py)
    Vy = np.zeros_like(Py)
    Py[1, 0, 0, 0] = Vy[1, 0, 0, 0] = 1.0
    Qy[1, 0, 0, 1] = 1.0
    for k in range(1, M + 1):
        for p in range(0, k + 1):
            q = k - p
            if q == 0:
                continue
            S = np.arange(1, q + 1)
            S1, S2 = S[:q - 1], S[:q - 2]
            for n in range(1, min(p + 1, M) + 1):
                # --- X^A (ref 5.2, "X^A analogue")
                cb = binom_n[n, 1:q + 1]
                acc, vs = 0.0, 0.0
                i3 = p - n + 1
                if i3 >= 0:
                    a1 = n * (2 * n + 1) * (2 * n * S - n - S + 2) / (2 * (n + 1) * (2 * S - 1) * (n + S))
                    acc += 2.0 * np.dot(cb * a1, P[S, q - S, i3])
                    if q >= 3:
                        acc -= 0.5 * np.dot(cb[:q - 2] * (n * (4 * n * n - 1) / (2 * (n + 1) * (2 * S2 + 1))),
                                            V[S2, q - S2 - 2, i3])
                i3m = p - n - 1
                if i3m >= 0:
                    acc -= 0.5 * n * (2 * n - 1) / (2 * (n + 1)) * np.dot(cb, P[S, q - S, i3m])
                    vs = 0.5 * np.dot(cb, P[S, q - S, i3m])
                P[n, p, q] = acc
                V[n, p, q] = acc - 2 * n / ((n + 1) * (2 * n + 3)) * vs
                # --- Y^A, Y^B, Y^C
                cb = binom_n1[n, 1:q + 1]
                acc = np.zeros(2)
                vs = np.zeros(2)
                if i3 >= 0:
                    a1 = ((2 * n + 1) / (2 * (n + 1)) * (3 * (n + S) - (n * S + 1) * (2 * n * S - S - n + 2))
                          / (S * (n + S) * (2 * S - 1)))
                    acc += 2.0 * np.dot(cb * a1, Py[S, q - S, i3])
                    if q >= 3:
                        acc += 0.5 * np.dot(cb[:q - 2] * (n * (4 * n * n - 1) / (2 * (n + 1) * (2 * S2 + 1))),
                                            Vy[S2, q - S2 - 2, i3])
                    if q >= 2:
                        acc -= np.dot(cb[:q - 1] * (2 * (4 * n * n - 1) / (3 * (n + 1))), Qy[S1, q - S1 - 1, i3])
                if i3m >= 0:
                    acc += 0.5 * n * (2 * n - 1) / (2 * (n + 1)) * np.dot(cb, Py[S, q - S, i3m])
                    vs = 0.5 * np.dot(cb, Py[S, q - S, i3m])
                Py[n, p, q] = acc
                Vy[n, p, q] = acc + 2 * n / ((n + 1) * (2 * n + 3)) * vs
                qa = np.zeros(2)
                i3q = p - n
                if i3q >= 0:
                    if q >= 2:
                        qa += 0.5 * np.dot(cb[:q - 1] * (S1 / (n + 1)), Qy[S1, q - S1 - 1, i3q])
                    qa -= np.dot(cb * (3 / (2 * n * S * (n + 1))), Py[S, q - S, i3q])
                Qy[n, p, q] = qa
    diag = lambda A, m, n=1: sum(A[n, m - j, j] for j in range(m + 1))
    return {
        "XA": np.array([diag(P, m) for m in range(M + 1)]),
        "YA": np.array([diag(Py[..., 0], m) for m in range(M + 1)]),
        "YB": np.array([2.0 * diag(Qy[..., 0], m) for m in range(M + 1)]),
        "YC": np.array([diag(Qy[..., 1], m) for m in range(M + 1)]),
        # The strain functions read the n = 2 (stresslet) coefficients of the same three
        # problems (Jeffrey 1992; Townsend 2023, who cites Ichiki et al. 2013 for the
        # normalisations): X^G from the X^A problem, Y^G from the Y^A one, Y^H from the Y^C one.
        "XG": np.array([0.75 * diag(P, m, 2) for m in range(M + 1)]),
        "YG": np.array([0.75 * diag(Py[..., 0], m, 2) for m in range(M + 1)]),
        "YH": np.array([-0.375 * diag(Py[..., 1], m, 2) for m in range(M + 1)]),
    }


def xc_series(M):
    """c_m of D(t) = X11C - X12C (so X11C = even part, X12C = -odd part), exact Fractions."""
    e = [0] * (M + 1)  # D as an integer series in x = e^-alpha
    for n in range(1, M // 3 + 2):
        base = 3 * (n - 1)
        if base > M:
            break
        ser = [0] * (M + 1 - base)  # (1 - x^2n)^-3
        j = 0
        while 2 * n * j <= M - base:
            ser[2 * n * j] = (j + 2) * (j + 1) // 2
            j += 1
        for i, v in enumerate(ser):  # times (1 - x^2)^3
            if v:
                for jj, w in ((0, 1), (2, -3), (4, 3), (6, -1)):
                    if base + i + jj <= M:
                        e[base + i + jj] += v * w
    xu = [0] * (M + 1)  # x as an integer series in u = t/2
    for j in range((M - 1) // 2 + 1):
        xu[2 * j + 1] = math.comb(2 * j, j) // (j + 1)
    D = [0] * (M + 1)
    powx = [1] + [0] * M
    for j in range(M + 1):
        if e[j]:
            for i in range(M + 1):
                D[i] += e[j] * powx[i]
        new = [0] * (M + 1)
        for i, v in enumerate(powx):
            if v:
                for l in range(1, M + 1 - i):
                    if xu[l]:
                        new[i + l] += v * xu[l]
        powx = new
    return [Fraction(D[m], 2 ** m) for m in range(M + 1)]


# name: (series, parity, sign, g1, g2, g3) -- F = sign * S (ref 5.2, constants ref 5.2/5.4)
SPEC = [
    ("X11A", "XA", 0, +1, 1 / 4, 9 / 40, 3 / 112),
    ("X12A", "XA", 1, -1, 1 / 4, 9 / 40, 3 / 112),
    ("Y11A", "YA", 0, +1, 0.0, 1 / 6, 0.0),
    ("Y12A", "YA", 1, -1, 0.0, 1 / 6, 0.0),
    ("Y11B", "YB", 1, +1, 0.0, -1 / 4, -1 / 8),
    ("Y12B", "YB", 0, -1, 0.0, -1 / 4, -1 / 8),
    ("X11C", "XC", 0, +1, 0.0, 0.0, -1 / 8),
    ("X12C", "XC", 1, -1, 0.0, 0.0, -1 / 8),
    ("Y11C", "YC", 0, +1, 0.0, 1 / 5, 47 / 250),
    ("Y12C", "YC", 1, +1, 0.0, 1 / 20, 31 / 500),
]
NAMES = [sp[0] for sp in SPEC]


def regular_coeffs(c, par, g1, g2, g3):
    d = []
    for m in range(par, len(c), 2):
        d.append(c[0] - g3 if m == 0 else c[m] - g1 - 2 * g2 / m + 4 * g3 / (m * (m + 2)))
    return d


def sing_part(xi, par, g1, g2, g3):
    """The closed-form singular part of ref 5.2, written in xi (as the C code does)."""
    s = xi + 2.0
    t = 2.0 / s
    w = xi * (xi + 4.0) / (s * s)  # 1 - t^2 without cancellation
    if par == 0:
        lw = math.log(w)
        return g1 * t * t / w - g2 * lw - g3 * (w / (t * t)) * lw
    L = math.log((xi + 4.0) / xi)
    return g1 * t / w + g2 * L + g3 * ((w / (t * t)) * L - 2.0 / t)


def pair_eval(tab, xi):
    """The ten resistance functions at gap xi, as the C code evaluates them."""
    t = 2.0 / (xi + 2.0)
    out = []
    for name, par, sign, g1, g2, g3, d in tab:
        acc = 0.0
        for dj in reversed(d):
            acc = acc * t * t + dj
        if par:
            acc *= t
        out.append(sign * (sing_part(xi, par, g1, g2, g3) + acc))
    return out


def invert_pair(f, to_resistance):
    """FT two-body inversion between mobility and resistance functions (ref 5.1):
    x11 +- x12 = 1/(X11 +- X12) for the axial A and C modes; for the transverse modes
    (u+, w-) and (u-, w+) the 2x2 blocks [[cA A, -cB B], [-cB B, cC C]] with
    A = Y11A +- Y12A, B = Y11B +- Y12B, C = Y11C -+ Y12C and cA, cB, cC = 6, 4, 8 (pi eta = a = 1);
    the mobility blocks have the same form with 1/cA, 1/cB, 1/cC."""
    XA11, XA12, YA11, YA12, YB11, YB12, XC11, XC12, YC11, YC12 = f
    cA, cB, cC = (6.0, 4.0, 8.0) if to_resistance else (1 / 6.0, 1 / 4.0, 1 / 8.0)
    dA, dB, dC = (1 / 6.0, 1 / 4.0, 1 / 8.0) if to_resistance else (6.0, 4.0, 8.0)
    out = [0.0] * 10
    sp, sm = 1.0 / (XA11 + XA12), 1.0 / (XA11 - XA12)
    out[0], out[1] = 0.5 * (sp + sm), 0.5 * (sp - sm)
    sp, sm = 1.0 / (XC11 + XC12), 1.0 / (XC11 - XC12)
    out[6], out[7] = 0.5 * (sp + sm), 0.5 * (sp - sm)
    res = []
    for sg in (+1, -1):
        A, B, C = YA11 + sg * YA12, YB11 + sg * YB12, YC11 - sg * YC12
        m = np.array([[dA * A, -dB * B], [-dB * B, dC * C]])
        k = np.linalg.inv(m)
        res.append((k[0, 0] / cA, -k[0, 1] / cB, k[1, 1] / cC))
    (Ap, Bp, Cm), (Am, Bm, Cp) = res  # Cm = Y11C - Y12C etc.
    out[2], out[3] = 0.5 * (Ap + Am), 0.5 * (Ap - Am)
    out[4], out[5] = 0.5 * (Bp + Bm), 0.5 * (Bp - Bm)
    out[8], out[9] = 0.5 * (Cp + Cm), 0.5 * (Cp - Cm)
    return out


REF_RES = {  # ref 5.3, resistance functions
    2.001: [252.549916, -251.904716, 2.14973, -1.42498, -1.48913, 1.72628, 1.051013, -0.149366, 2.08595, 0.31836],
    2.01: [27.034008, -26.388286, 1.766961, -1.041439, -0.920981, 1.156777, 1.046775, -0.144195, 1.635064, 0.205549],
    2.1: [4.032099, -3.381199, 1.393006, -0.659875, -0.394506, 0.617144, 1.028307, -0.116830, 1.233028, 0.101740],
    2.5: [1.722667, -1.049752, 1.164865, -0.401079, -0.124149, 0.297031, 1.007016, -0.064847, 1.052738, 0.041715],
    3: [1.368480, -0.670175, 1.092102, -0.297176, -0.056746, 0.185388, 1.001959, -0.037145, 1.017986, 0.021665],
    4: [1.169470, -0.427212, 1.043303, -0.204477, -0.020331, 0.098152, 1.000296, -0.015631, 1.004226, 0.008458],
    6: [1.067438, -0.262716, 1.017109, -0.129573, -0.005517, 0.042399, 1.000023, -0.004630, 1.000681, 0.002392],
    10: [1.023101, -0.152500, 1.005810, -0.075945, -0.001147, 0.015088, 1.000001, -0.001000, 1.000080, 0.000506],
}
REF_MOB = {  # ref 5.3, mobility functions x11a x12a y11a y12a y11b y12b x11c x12c y11c y12c
    2.001: [0.7759452, 0.7739629, 0.93364, 0.46664, 0.07278, -0.13540, 0.9710762, 0.1380055, 0.63424, 0.06009],
    2.01: [0.7836863, 0.7649675, 0.948419, 0.454977, 0.054255, -0.131418, 0.9737937, 0.1341416, 0.732579, 0.020313],
    2.1: [0.8356134, 0.7007206, 0.9740645, 0.4176736, 0.0246345, -0.1159325, 0.9851886, 0.1119307, 0.8788242, -0.0230914],
    2.5: [0.9233833, 0.5626874, 0.9938963, 0.3324838, 0.0046209, -0.0802232, 0.9971682, 0.0642127, 0.9741872, -0.0278383],
    3: [0.9612797, 0.4707602, 0.9982367, 0.2685653, 0.0010625, -0.0555843, 0.9994183, 0.0370512, 0.9928935, -0.0178387],
    4: [0.9867694, 0.3604706, 0.9997163, 0.1953140, 0.0001202, -0.0312514, 0.9999478, 0.0156252, 0.9989144, -0.0077688],
    6: [0.9972292, 0.2454363, 0.9999764, 0.1273148, 6.3e-6, -0.0138889, 0.9999981, 0.0046296, 0.9999135, -0.0023138],
    10: [0.9996306, 0.1490019, 0.9999989, 0.0755000, 2e-7, -0.0050000, 1.0000000, 0.0010000, 0.9999962, -0.0005000],
}
CONTACT = {"X11A": 0.99536, "X12A": -0.35021, "Y11A": 0.99833, "Y12A": -0.27366, "Y11B": 0.23896,
           "Y12B": -0.00166, "X11C": 1.05180, "X12C": -0.150257, "Y11C": 0.70285, "Y12C": -0.02744}


def bispherical_xa(s):
    """X11A +- X12A exactly (Stimson & Jeffery 1926; Brenner 1961; ref 5.2), mpmath."""
    with mp.workdps(30):
        al = mp.acosh(mp.mpf(s) / 2)
        N = int(40 / al) + 20
        sj = fs = mp.mpf(0)
        for n in range(1, N + 1):
            k = 2 * n + 1
            c = mp.mpf(n * (n + 1)) / ((2 * n - 1) * (2 * n + 3))
            sj += c * (1 - (4 * mp.sinh(k * al / 2) ** 2 - k * k * mp.sinh(al) ** 2)
                       / (2 * mp.sinh(k * al) + k * mp.sinh(2 * al)))
            fs += c * ((4 * mp.cosh(k * al / 2) ** 2 + k * k * mp.sinh(al) ** 2)
                       / (2 * mp.sinh(k * al) - k * mp.sinh(2 * al)) - 1)
        lsj = 4 * mp.sinh(al) / 3 * sj
        lfs = 4 * mp.sinh(al) / 3 * fs
        return float((lsj + lfs) / 2), float((lsj - lfs) / 2)


def jeffery_xc(s):
    with mp.workdps(30):
        al = mp.acosh(mp.mpf(s) / 2)
        D = mp.sinh(al) ** 3 * mp.nsum(lambda n: mp.csch(n * al) ** 3, [1, mp.inf])
        Dm = mp.sinh(al) ** 3 * mp.nsum(lambda n: (-1) ** (n + 1) * mp.csch(n * al) ** 3, [1, mp.inf])
        return float((D + Dm) / 2), float((Dm - D) / 2)


def cached_series(M, cache_dir):
    """jo_series(M) and xc_series(M), read from cache_dir if a file there was written by the
    same source of those two functions and the same M (the key is a SHA-256 of both), else
    computed and stored there.  cache_dir None: always compute."""
    import hashlib
    import inspect
    key = hashlib.sha256((inspect.getsource(jo_series) + inspect.getsource(xc_series) + str(M))
                         .encode()).hexdigest()[:16]
    path = os.path.join(cache_dir, "lub_tables_series_%s.npz" % key) if cache_dir else None
    if path and os.path.exists(path):
        with np.load(path) as z:
            print("      series read from the cache %s" % path, file=sys.stderr)
            return {k: z[k] for k in z.files}
    t0 = time.time()
    co = jo_series(M)
    co["XC"] = np.array([float(v) for v in xc_series(M)])
    print("      JO recurrences to m = %d: %.0f s" % (M, time.time() - t0), file=sys.stderr)
    if path:
        os.makedirs(cache_dir, exist_ok=True)
        np.savez(path + ".part.npz", **co)
        os.replace(path + ".part.npz", path)
    return co


def two_sphere(M, cache_dir=None):
    co = cached_series(M, cache_dir)
    tab = []
    for name, key, par, sign, g1, g2, g3 in SPEC:
        tab.append((name, par, sign, g1, g2, g3, regular_coeffs(co[key], par, g1, g2, g3)))
    # 1, 2: exact X^A and X^C
    worst_a = worst_c = 0.0
    for s in (2.001, 2.01, 2.05, 2.1, 2.5, 3.0, 4.0, 6.0, 10.0):
        f = pair_eval(tab, s - 2.0)
        xa11, xa12 = bispherical_xa(s)
        tol = 3e-7 if s < 2.005 else 1e-7
        e = max(abs(f[0] - xa11), abs(f[1] - xa12)) / abs(xa11)
        worst_a = max(worst_a, e / tol)
        xc11, xc12 = jeffery_xc(s)
        tol = 2e-6 if s <= 2.01 else (1e-8 if s < 2.1 else 1e-10)
        worst_c = max(worst_c, max(abs(f[6] - xc11), abs(f[7] - xc12)) / tol)
    check(worst_a <= 1.0, "X^A series = bispherical X11A +- X12A (worst %.2f of tolerance)" % worst_a)
    check(worst_c <= 1.0, "X^C series = Jeffery's sums (worst %.2f of tolerance)" % worst_c)
    # 3, 4: the tables of ref 5.3
    wr = wm = 0.0
    for s in REF_RES:
        f = pair_eval(tab, s - 2.0)
        tol = 2e-5 if s <= 2.01 else 1e-6
        wr = max(wr, max(abs(a - b) for a, b in zip(f, REF_RES[s])) / tol)
        mob = invert_pair(f, False)
        wm = max(wm, max(abs(a - b) for a, b in zip(mob, REF_MOB[s])) / tol)
        back = invert_pair(mob, True)
        check(max(abs(a - b) for a, b in zip(back, f)) < 1e-12 * max(abs(v) for v in f),
              "mobility -> resistance inversion undoes resistance -> mobility at s = %g" % s)
    check(wr <= 1.0, "resistance functions = ref 5.3 table (worst %.2f of tolerance)" % wr)
    check(wm <= 1.0, "mobility functions = ref 5.3 table (worst %.2f of tolerance)" % wm)
    s = 200.0
    mob = invert_pair(pair_eval(tab, s - 2.0), False)
    rpy = [1, 3 / (2 * s) - 1 / s ** 3, 1, 3 / (4 * s) + 1 / (2 * s ** 3), 0, -1 / (2 * s * s), 1, 1 / s ** 3, 1,
           -1 / (2 * s ** 3)]
    check(max(abs(a - b) for a, b in zip(mob, rpy)) < 1e-8, "far field s = 200: exact = RPY to O(s^-4)")
    # 5: contact constants (the regular part at t = 1, where the singular part of each
    # form reduces to its JO asymptote plus a known constant)
    worst = 0.0
    for name, par, sign, g1, g2, g3, d in tab:
        xi = 1e-7
        f = sign * (sing_part(xi, par, g1, g2, g3) + sum(d))
        L = math.log(1 / xi)
        A = sign * f - (g1 / xi + g2 * L + g3 * xi * L)
        worst = max(worst, abs(sign * A - CONTACT[name]) / 2e-4)
    check(worst <= 1.0, "contact constants of ref 5.4 (worst %.2f of 2e-4)" % worst)
    return tab, co


# ---------------------------------------------------------------- two spheres: strain (FTS) functions

# Kim & Karrila 11.3 (JO 1984; Jeffrey 1992), d from sphere 1 to 2, grand resistance
# (F, T, S) = R.(U_inf - U, Omega_inf - Omega, E_inf) with hydrodynamic F, T, S:
#   G^(ab)_ijk = 4 pi eta a^2 [X^G_ab (d_i d_j - delta_ij/3) d_k + Y^G_ab (d_i delta_jk + d_j delta_ik - 2 d_i d_j d_k)],
#   H^(ab)_ijl = 8 pi eta a^3 Y^H_ab (eps_ikl d_k d_j + eps_jkl d_k d_i),
#   force and torque from the strain: Gt^(ab)_kij = G^(ba)_ijk, Ht^(ab)_lij = H^(ba)_ijl.
# Equal spheres (relabelling reverses d; G is odd in d, H even): X^G_22 = -X^G_11, X^G_21 = -X^G_12,
# Y^G likewise, Y^H_22 = Y^H_11, Y^H_21 = Y^H_12.  Index "11"/"12" as Pecnut/stokesian-dynamics's
# gamma = 0/1 rows (checked against its table below).
# name: (series, parity, sign, g1, g2, g3): far field X11G = sum_odd c t^m, X12G = -sum_even c t^m,
# Y11G, Y12G likewise, Y11H = sum_even, Y12H = +sum_odd; with t = 2/s and lambda = 1:
#   c^XG_m = (3/4) sum_q P^XA_{2,m-q,q} / 2^m,  c^YG_m = (3/4) sum_q P^YA_{2,m-q,q} / 2^m,
#   c^YH_m = -(3/8) sum_q P^YC_{2,m-q,q} / 2^m
# (Townsend 2023 eqs. for F^XG, F^YG, F^YH after Ichiki et al. 2013), and near-contact constants of
# Jeffrey 1992 (19b), (27b), (35b) at lambda = 1, as corrected by Townsend 2023:
#   X^G: 3 l^2/(1+l)^3 = 3/8, (3/10)(l + 12 l^2 - 4 l^3)/(1+l)^3 = 27/80,
#        (5 + 181 l - 453 l^2 + 566 l^3 - 65 l^4)/(140 (1+l)^3) = 117/560;
#   Y^G: 0, (4 l - l^2 + 7 l^3)/(10 (1+l)^3) = 1/8, (32 - 179 l + 532 l^2 - 356 l^3 + 221 l^4)/(500 (1+l)^3) = 1/16;
#   Y11H: 0, (2 l - l^2)/(10 (1+l)^2) = 1/40, (16 - 61 l + 180 l^2 + 2 l^3)/(500 (1+l)^2) = 137/2000;
#   Y12H: 0, (l^2 + 7 l^3)/(20 (1+l)^2) = 1/10, (43 l + 147 l^2 - 185 l^3 + 221 l^4)/(1000 (1+l)^2) = 113/2000.
STRAIN_SPEC = [
    ("X11G", "XG", 1, +1, 3 / 8, 27 / 80, 117 / 560),
    ("X12G", "XG", 0, -1, 3 / 8, 27 / 80, 117 / 560),
    ("Y11G", "YG", 1, +1, 0.0, 1 / 8, 1 / 16),
    ("Y12G", "YG", 0, -1, 0.0, 1 / 8, 1 / 16),
    ("Y11H", "YH", 0, +1, 0.0, 1 / 40, 137 / 2000),
    ("Y12H", "YH", 1, +1, 0.0, 1 / 10, 113 / 2000),
]
STRAIN_NAMES = [sp[0] for sp in STRAIN_SPEC]
DATA_DIR = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "data"))


def jo_exact(M):
    """c_m (m <= M) of XA, YA, YB, YC, XG, YG, YH in exact rational arithmetic (the same recurrences
    as jo_series, ref 5.2, written out again unscaled) -- for the far-field series of A and B."""
    F = Fraction

    def run(x_family, start_q):
        P, Q, V = {}, {}, {}
        get = lambda D, n, p, q: D.get((n, p, q), F(0)) if p >= 0 and q >= 0 else F(0)
        if start_q:
            Q[(1, 0, 0)] = F(1)
        else:
            P[(1, 0, 0)] = V[(1, 0, 0)] = F(1)
        for k in range(1, M + 1):
            for p in range(0, k + 1):
                q = k - p
                if q == 0:
                    continue
                for n in range(1, p + 2):
                    acc, vs, qa = F(0), F(0), F(0)
                    for s_ in range(1, q + 1):
                        if x_family:
                            cb = F(math.comb(n + s_, n))
                            acc += cb * (F(n * (2 * n + 1) * (2 * n * s_ - n - s_ + 2), 2 * (n + 1) * (2 * s_ - 1) * (n + s_))
                                         * get(P, s_, q - s_, p - n + 1)
                                         - F(n * (2 * n - 1), 2 * (n + 1)) * get(P, s_, q - s_, p - n - 1)
                                         - F(n * (4 * n * n - 1), 2 * (n + 1) * (2 * s_ + 1)) * get(V, s_, q - s_ - 2, p - n + 1))
                            vs += cb * get(P, s_, q - s_, p - n - 1)
                        else:
                            cb = F(math.comb(n + s_, n + 1))
                            acc += cb * (F((2 * n + 1) * (3 * (n + s_) - (n * s_ + 1) * (2 * n * s_ - s_ - n + 2)),
                                           2 * (n + 1) * s_ * (n + s_) * (2 * s_ - 1)) * get(P, s_, q - s_, p - n + 1)
                                         + F(n * (2 * n - 1), 2 * (n + 1)) * get(P, s_, q - s_, p - n - 1)
                                         + F(n * (4 * n * n - 1), 2 * (n + 1) * (2 * s_ + 1)) * get(V, s_, q - s_ - 2, p - n + 1)
                                         - F(2 * (4 * n * n - 1), 3 * (n + 1)) * get(Q, s_, q - s_ - 1, p - n + 1))
                            vs += cb * get(P, s_, q - s_, p - n - 1)
                            qa += cb * (F(s_, n + 1) * get(Q, s_, q - s_ - 1, p - n)
                                        - F(3, 2 * n * s_ * (n + 1)) * get(P, s_, q - s_, p - n))
                    if acc:
                        P[(n, p, q)] = acc
                    v = acc + (-1 if x_family else 1) * F(2 * n, (n + 1) * (2 * n + 3)) * vs
                    if v:
                        V[(n, p, q)] = v
                    if qa:
                        Q[(n, p, q)] = qa
        dg = lambda D, n, m: sum((D.get((n, m - j, j), F(0)) for j in range(m + 1)), F(0)) / 2 ** m
        return P, Q, dg

    P, _, dg = run(True, False)
    out = {"XA": [dg(P, 1, m) for m in range(M + 1)], "XG": [F(3, 4) * dg(P, 2, m) for m in range(M + 1)]}
    P, Q, dg = run(False, False)
    out.update({"YA": [dg(P, 1, m) for m in range(M + 1)], "YB": [2 * dg(Q, 1, m) for m in range(M + 1)],
                "YG": [F(3, 4) * dg(P, 2, m) for m in range(M + 1)]})
    P, Q, dg = run(False, True)
    out.update({"YC": [dg(Q, 1, m) for m in range(M + 1)], "YH": [F(-3, 8) * dg(P, 2, m) for m in range(M + 1)]})
    return out


def ps_mul(a, b, n):
    return [sum((a[i] * b[k - i] for i in range(k + 1)), Fraction(0)) for k in range(n)]


def ps_div(a, b, n):
    q = []
    for k in range(n):
        q.append((a[k] - sum((q[i] * b[k - i] for i in range(k)), Fraction(0))) / b[0])
    return q


def bg_far_series(N=13):
    """Exact coefficients of A(s), B(s) in powers of u = 1/s up to u^N, from the exact c_m:
    with f = sum_m c_m t^m (all m, t = 2u) for XA, XG, YA, YB, YC, YG, YH (so f^XA = X11A - X12A,
    f^XG = X11G - X12G, f^YA = Y11A - Y12A, f^YB = Y11B - Y12B, f^YC = Y11C + Y12C, f^YG = Y11G - Y12G,
    f^YH = Y11H + Y12H), the pair solution of strain_pair below reduces to
        A = (4/3) u f^XG / f^XA,   B = 8 u (f^YG f^YC + f^YB f^YH) / (3 f^YA f^YC - (f^YB)^2)."""
    c = jo_exact(N)
    f = {k: [v * 2 ** m for m, v in enumerate(c[k])] for k in c}  # coefficients of u^m
    n = N + 1
    A = [Fraction(0)] + [Fraction(4, 3) * v for v in ps_div(f["XG"], f["XA"], n - 1)]
    num = [g + h for g, h in zip(ps_mul(f["YG"], f["YC"], n), ps_mul(f["YB"], f["YH"], n))]
    den = [3 * x - y for x, y in zip(ps_mul(f["YA"], f["YC"], n), ps_mul(f["YB"], f["YB"], n))]
    B = [Fraction(0)] + [8 * v for v in ps_div(num, den, n - 1)]
    return A, B, c


def kk_tensors(d, f, S):
    """Grand-resistance blocks (pi eta = a = 1) of two equal spheres from the 10 FT functions f and the
    6 strain functions S, d the unit vector 1 -> 2, with the equal-sphere relations of the header:
    returns R (12 x 12, rows F1 F2 T1 T2, columns U1 U2 Omega1 Omega2, hydrodynamic = -R.(U, Omega)
    for U_inf = Omega_inf = 0) and D (12 x 3 x 3: the force/torque rows driven by E)."""
    XA11, XA12, YA11, YA12, YB11, YB12, XC11, XC12, YC11, YC12 = f
    XG11, XG12, YG11, YG12, YH11, YH12 = S
    I = np.eye(3)
    dd = np.outer(d, d)
    eps = np.zeros((3, 3, 3))
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        eps[i, j, k], eps[j, i, k] = 1.0, -1.0
    ed = np.einsum("ijk,k->ij", eps, d)
    X = {"A": {(1, 1): XA11, (1, 2): XA12, (2, 1): XA12, (2, 2): XA11},
         "YA": {(1, 1): YA11, (1, 2): YA12, (2, 1): YA12, (2, 2): YA11},
         "YB": {(1, 1): YB11, (1, 2): YB12, (2, 1): -YB12, (2, 2): -YB11},
         "C": {(1, 1): XC11, (1, 2): XC12, (2, 1): XC12, (2, 2): XC11},
         "YC": {(1, 1): YC11, (1, 2): YC12, (2, 1): YC12, (2, 2): YC11},
         "XG": {(1, 1): XG11, (1, 2): XG12, (2, 1): -XG12, (2, 2): -XG11},
         "YG": {(1, 1): YG11, (1, 2): YG12, (2, 1): -YG12, (2, 2): -YG11},
         "YH": {(1, 1): YH11, (1, 2): YH12, (2, 1): YH12, (2, 2): YH11}}
    R = np.zeros((12, 12))
    D = np.zeros((12, 3, 3))
    for al in (1, 2):
        for be in (1, 2):
            A = 6 * (X["A"][al, be] * dd + X["YA"][al, be] * (I - dd))
            B = 4 * X["YB"][al, be] * ed                       # B_ab: torque on a from U_b
            Bt = 4 * X["YB"][be, al] * ed.T                    # Bt_ab = B_ba^T: force on a from Omega_b
            C = 8 * (X["C"][al, be] * dd + X["YC"][al, be] * (I - dd))
            ra, rb = 3 * (al - 1), 3 * (be - 1)
            R[ra:ra + 3, rb:rb + 3] = A
            R[ra:ra + 3, 6 + rb:9 + rb] = Bt
            R[6 + ra:9 + ra, rb:rb + 3] = B
            R[6 + ra:9 + ra, 6 + rb:9 + rb] = C
            # force on a from E (at b): Gt^(ab)_kij = G^(ba)_ijk; torque: Ht^(ab)_lij = H^(ba)_ijl
            G = 4 * (X["XG"][be, al] * np.einsum("ij,k->ijk", dd - I / 3, d)
                     + X["YG"][be, al] * (np.einsum("i,jk->ijk", d, I) + np.einsum("j,ik->ijk", d, I)
                                          - 2 * np.einsum("i,j,k->ijk", d, d, d)))
            H = 8 * X["YH"][be, al] * (np.einsum("ilk,k,j->ijl", eps, d, d) + np.einsum("jlk,k,i->ijl", eps, d, d))
            D[ra:ra + 3] += np.transpose(G, (2, 0, 1))
            D[6 + ra:9 + ra] += np.transpose(H, (2, 0, 1))
    return R, D


def strain_pair(s, f, S, rng=None):
    """Batchelor & Green's A, B at s from the 12 x 12 two-sphere resistance with the strain drive:
    force- and torque-free spheres in the pure strain E (U_inf = E.x, Omega_inf = 0):
    0 = R.(U_inf - U, -Omega) + D:E, solved for U - U_inf, Omega; then
    U_2 - U_1 = E.r - [A dd + B (I - dd)].E.r.  Also returns the parity defects of the fixed-sphere
    strain forces and torques (F_2 + F_1, T_2 - T_1) and the asymmetry of R."""
    rng = rng or np.random.default_rng(1)
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    R, D = kk_tensors(d, f, S)
    E = rng.normal(size=(3, 3))
    E = 0.5 * (E + E.T)
    E -= np.trace(E) / 3 * np.eye(3)
    drive = np.einsum("kij,ij->k", D, E)
    dev = np.linalg.solve(R, drive)       # (U - U_inf, Omega - Omega_inf) of both spheres
    rel = (dev[3:6] - dev[0:3])           # deviation of U_2 - U_1 from E.r
    Er = s * E @ d
    par = d @ Er
    perp = Er - par * d
    A = -(rel @ d) / par
    Bv = -(rel - (rel @ d) * d)
    B = (Bv @ perp) / (perp @ perp)
    resid = np.linalg.norm(Bv - B * perp) / np.linalg.norm(perp)
    defects = (np.linalg.norm(drive[0:3] + drive[3:6]), np.linalg.norm(drive[6:9] - drive[9:12]),
               np.abs(R - R.T).max(), resid)
    return A, B, defects


def strain_eval(tab, xi):
    return pair_eval(tab, xi)


def raw_series(c, par, sign, s):
    t = 2.0 / s
    with mp.workdps(30):
        tt = mp.mpf(2) / s
        return float(sign * mp.fsum(mp.mpf(float(c[m])) * tt ** m for m in range(par, len(c), 2)))


def read_table(name):
    rows = []
    with open(os.path.join(DATA_DIR, name), encoding="utf-8") as fh:
        for line in fh:
            if line.strip() and not line.startswith("#"):
                rows.append([float(w) for w in line.split()])
    return rows


def pecnut_mid_tol(s):
    """Tolerance (relative to max(|value|, 0.01)) against Wilson's mid-field values: his code's own
    convergence limits it near its lower end s = 2.014 (tests/data/pecnut_resistance_lambda1.txt)."""
    return 2e-5 if s < 2.07 else (3e-6 if s < 2.15 else 1e-6)


# X^G's regular coefficients d_m oscillate slowly in sign (as all of them do) with an amplitude
# ten times that of the other functions (1e-5 at m = 200), so the plain truncation at t^200 leaves
# 3.5e-5 at contact (2e-4 of X12G's regular part, measured against the same series to t^300).  For
# X^G alone the last TAPER stored coefficients are multiplied by a raised-cosine taper, which turns
# the truncated sum into a smooth average of its last partial sums (a Riesz-type mean): against the
# t^300 series this leaves <= 4e-6 at xi <= 1e-3 and 3.5e-6 at 1e-2 (t^300 itself is uncertain by
# ~5e-6 at contact).  The taper starts at t^121, so it changes nothing above 3e-7 for s >= 2.1.  (For
# the Y functions, and for the FT ones, which are left exactly as before, the taper does not help.)
STRAIN_TAPER = {"X11G": 40, "X12G": 40}


def taper_weights(n, K):
    """1 for the first n - K coefficients, then 0.5 (1 + cos(pi x)), x = 0 ... (K-1)/K."""
    return [1.0 if j < n - K else 0.5 * (1.0 + math.cos(math.pi * (j - (n - K)) / K)) for j in range(n)]


def strain_functions(co, pair_tab):
    tab = []
    for name, key, par, sign, g1, g2, g3 in STRAIN_SPEC:
        d = regular_coeffs(co[key], par, g1, g2, g3)
        if name in STRAIN_TAPER:
            d = [v * w for v, w in zip(d, taper_weights(len(d), STRAIN_TAPER[name]))]
        tab.append((name, par, sign, g1, g2, g3, d))
    # S1: the near-contact constants (g1, g2, g3) of Jeffrey 1992 as corrected by Townsend 2023
    # against the series.  The regular coefficients d_m = c_m - g1 - 2 g2/m + 4 g3/(m(m+2)) must
    # vanish as m -> inf: an error e in g1 leaves d_m -> e, one in g2 leaves 2e/m.  (The d_m
    # oscillate slowly in sign with an amplitude falling like m^-3 ... m^-4, as those of the FT
    # functions do.)  And g3: the regular remainder f - sign (g1/xi + g2 ln(1/xi) + g3 xi ln(1/xi)),
    # evaluated from the series at xi = 0.02 ... 0.3 (truncation < 1e-8 there), fitted by
    # 1, xi, xi ln xi, xi^2, xi^2 ln xi, xi^3, xi^3 ln xi, must have no xi ln xi term.
    worst = worst3 = 0.0
    xs = np.geomspace(0.02, 0.3, 40)
    for (name, key, par, sign, g1, g2, g3), (_, _, _, _, _, _, d) in zip(STRAIN_SPEC, tab):
        ms = np.arange(par, M_TERMS + 1, 2)
        raw = regular_coeffs(co[key], par, g1, g2, g3)
        tailmax = max(abs(v) for m, v in zip(ms, raw) if m >= 150)
        worst = max(worst, tailmax / 3e-5)
        one = [(name, par, sign, g1, g2, g3, d)]
        reg = np.array([pair_eval(one, x)[0] - sign * (g1 / x + (g2 + g3 * x) * math.log(1 / x)) for x in xs])
        lx = np.log(xs)
        basis = np.stack([xs ** 0, xs, xs * lx, xs ** 2, xs ** 2 * lx, xs ** 3, xs ** 3 * lx], axis=1)
        fit = np.linalg.lstsq(basis, reg, rcond=None)[0]
        worst3 = max(worst3, abs(fit[2]) / 1e-3)
        print("      %s: max |d_m| for m >= 150: %.1e; residual xi ln xi coefficient %+.1e (g3 = %.5f)"
              % (name, tailmax, fit[2], g3), file=sys.stderr)
    check(worst <= 1.0, "G/H: g1, g2 of Jeffrey 1992 / Townsend 2023: |d_m| <= 3e-5 for m >= 150 "
          "(worst %.2f)" % worst)
    check(worst3 <= 1.0, "G/H: g3 of Jeffrey 1992 / Townsend 2023: no xi ln xi left in the regular "
          "remainder (worst %.2f of 1e-3)" % worst3)
    # S2: truncation at t^200 near contact.  The partial sums of the regular series at t = 1
    # oscillate about their limit; the spread of the last ones (m = 170 ... 200) about the mean of
    # m = 140 ... 200 estimates the truncation error at contact.
    # For the tapered X^G the sum as stored is compared with that mean instead.
    worst = 0.0
    for (name, key, par, sign, g1, g2, g3), (_, _, _, _, _, _, d) in zip(STRAIN_SPEC, tab):
        raw = regular_coeffs(co[key], par, g1, g2, g3)
        ps = np.cumsum(raw)
        ms = np.arange(par, M_TERMS + 1, 2)
        mean = ps[ms >= 140].mean()
        spread = np.abs(ps[ms >= 170] - mean).max()
        est = abs(sum(d) - mean) if name in STRAIN_TAPER else spread
        worst = max(worst, est / 1e-4)
        print("      %s: truncation at contact ~ %.1e%s" % (name, est, " (tapered sum - mean of the partial "
              "sums; plain truncation: %.1e)" % spread if name in STRAIN_TAPER else ""), file=sys.stderr)
    check(worst <= 1.0, "G/H truncation estimate at contact <= 1e-4 absolute (worst %.2f)" % worst)
    # S3: the stored singularity-subtracted form = the raw far-field series (all 200 terms, 30 digits)
    worst = 0.0
    for s in (2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 8.0):
        f = pair_eval(tab, s - 2.0)
        for (name, key, par, sign, *_), v in zip(STRAIN_SPEC, f):
            ref = raw_series(co[key], par, sign, s)
            worst = max(worst, abs(v - ref) / max(abs(ref), 1e-3))
    check(worst <= 1e-12, "G/H subtracted form = raw series at s = 2.5 ... 8 (worst %.1e relative)" % worst)
    # S4: Pecnut/stokesian-dynamics lambda = 1 table (Wilson's Lamb's-method values for s >= 2.02,
    # Townsend's corrected near-field forms for s <= 2.01, whose O(xi) terms are dropped)
    rows = read_table("pecnut_resistance_lambda1.txt")
    wft = wmid = wnear = 0.0
    consts = {n: [] for n in STRAIN_NAMES}
    for r in rows:
        s = r[0]
        xi = s - 2.0
        f = pair_eval(pair_tab, xi)
        g = pair_eval(tab, xi)
        tabft, tabg = r[1:11], r[11:17]
        if s >= 2.024:   # Wilson's values
            tol = pecnut_mid_tol(s)
            wft = max(wft, max(abs(a - b) / (tol * max(abs(b), 0.01)) for a, b in zip(f, tabft)))
            wmid = max(wmid, max(abs(a - b) / (tol * max(abs(b), 0.01)) for a, b in zip(g, tabg)))
        else:            # near-field forms
            L = math.log(1.0 / xi)
            for (name, key, par, sign, g1, g2, g3), a, b in zip(STRAIN_SPEC, g, tabg):
                wnear = max(wnear, abs(a - b) / (0.8 * xi + 2e-4))
                if xi <= 1e-4:
                    consts[name].append(b - sign * (g1 / xi + g2 * L + g3 * xi * L))
    check(wft <= 1.0, "FT functions = Pecnut lambda = 1 table (Wilson), s >= 2.025 (worst %.2f of tolerance)" % wft)
    check(wmid <= 1.0, "G/H functions = Pecnut lambda = 1 table (Wilson), s >= 2.025 (worst %.2f of tolerance)" % wmid)
    check(wnear <= 1.0, "G/H functions = Pecnut near-field forms, s <= 2.02 (worst %.2f of 0.8 xi + 2e-4)" % wnear)
    # S5: the contact constants (regular part at contact) against Townsend's (read back from the
    # table's near-field rows at xi <= 1e-4, where its dropped O(xi) terms are below 1e-4)
    worst = 0.0
    contact = {}
    for name, par, sign, g1, g2, g3, d in tab:
        xi = 1e-8
        v = sign * (sing_part(xi, par, g1, g2, g3) + sum(d))
        A0 = v - sign * (g1 / xi + g2 * math.log(1 / xi) + g3 * xi * math.log(1 / xi))
        contact[name] = A0
        tw = consts[name][0]
        worst = max(worst, abs(A0 - tw) / 2e-4)
        print("      %s: contact constant %.6f (Townsend's near-field form %.6f)" % (name, A0, tw), file=sys.stderr)
    check(worst <= 1.0, "G/H contact constants = Townsend 2023 (worst %.2f of 2e-4)" % worst)
    # S6: Batchelor & Green's A, B from the 12 x 12 resistance problem; the oracle table from
    # Wilson's mobility scalars; the closed forms of bg_far_series; far-field series.
    Aser, Bser, cex = bg_far_series(13)
    okc = all(abs(float(cex[k][m]) - co[k][m]) <= 1e-13 * max(1.0, abs(float(cex[k][m])))
              for k in ("XA", "YA", "YB", "YC", "XG", "YG", "YH") for m in range(14))
    check(okc, "float64 recurrences = exact rational ones for m <= 13")
    print("      A(s) far field: " + " ".join("%s/s^%d" % (str(v), m) for m, v in enumerate(Aser) if v), file=sys.stderr)
    print("      B(s) far field: " + " ".join("%s/s^%d" % (str(v), m) for m, v in enumerate(Bser) if v), file=sys.stderr)
    bg_A = [0, 0, 0, 5, 0, -8, 25, 0, 0]  # Batchelor & Green's (1972) leading terms
    bg_B = [Fraction(0)] * 13
    for m, v in ((5, 16), (8, 10), (10, -36), (11, -25), (12, -36)):
        bg_B[m] = Fraction(v, 3)
    check(all(Aser[m] == bg_A[m] for m in range(7)), "A's exact far-field series starts 5/s^3 - 8/s^5 + 25/s^6")
    check(all(Bser[m] == bg_B[m] for m in range(13)),
          "B's exact far-field series = (16/s^5 + 10/s^8 - 36/s^10 - 25/s^11 - 36/s^12)/3 through s^-12")
    worst = [0.0] * 5
    for s in (2.001, 2.01, 2.1, 2.5, 3.0, 4.5, 7.0, 12.0):
        f = pair_eval(pair_tab, s - 2.0)
        g = pair_eval(tab, s - 2.0)
        A, B, dfx = strain_pair(s, f, g)
        # the scalar closed forms of bg_far_series at this s
        fa = f[0] - f[1]
        A2 = 4 / 3 * (g[0] - g[1]) / (s * fa)
        ya, yb, yc, yg, yh = f[2] - f[3], f[4] - f[5], f[8] + f[9], g[2] - g[3], g[4] + g[5]
        B2 = 8 / s * (yg * yc + yb * yh) / (3 * ya * yc - yb * yb)
        worst[0] = max(worst[0], abs(A - A2), abs(B - B2))
        worst[1] = max(worst[1], dfx[0], dfx[1], dfx[2], dfx[3])
        if s >= 5:
            Af = sum(float(v) / s ** m for m, v in enumerate(Aser))
            Bf = sum(float(v) / s ** m for m, v in enumerate(Bser))
            worst[2] = max(worst[2], abs(A - Af) / (2e3 / s ** 13), abs(B - Bf) / (2e3 / s ** 13))
    check(worst[0] <= 1e-12, "12 x 12 pair solve = scalar closed forms for A, B (worst %.1e)" % worst[0])
    check(worst[1] <= 1e-9, "fixed pair in strain: F_2 = -F_1, T_2 = T_1 (point reflection); R symmetric; "
          "relative velocity has only the A, B parts (worst %.1e)" % worst[1])
    check(worst[2] <= 1.0, "A, B = their far-field series through s^-13 at s = 7, 12 (worst %.2f of 2e3/s^13)" % worst[2])
    wb = 0.0
    report = []
    for s, Ao, Bo, *_ in read_table("batchelor_green_AB.txt"):
        A, B, _ = strain_pair(s, pair_eval(pair_tab, s - 2.0), pair_eval(tab, s - 2.0))
        wb = max(wb, abs(A - Ao) / max(abs(Ao), 0.01), abs(B - Bo) / max(abs(Bo), 0.01))
        report.append((s, A, Ao, B, Bo))
    for s, A, Ao, B, Bo in report[:3] + report[-2:]:
        print("      s = %.3f: A %.8f (table %.8f)  B %.8f (table %.8f)" % (s, A, Ao, B, Bo), file=sys.stderr)
    check(wb <= 1e-5, "A, B from our resistance functions = the oracle table from Wilson's mobility "
          "scalars (worst %.1e relative)" % wb)
    A, B, _ = strain_pair(2.0 + 1e-6, pair_eval(pair_tab, 1e-6), pair_eval(tab, 1e-6))
    A3, B3, _ = strain_pair(2.0 + 1e-3, pair_eval(pair_tab, 1e-3), pair_eval(tab, 1e-3))
    print("      near contact: A(2+1e-6) = %.6f, B(2+1e-6) = %.5f; (1 - A)/xi at xi = 1e-3: %.4f; B(2.001) %.5f"
          % (A, B, (1 - A3) / 1e-3, B3), file=sys.stderr)
    check(abs(A - 1) < 1e-4 and B3 < B < 0.406 and abs((1 - A3) / 1e-3 - 4.07) < 0.1,
          "near contact: A -> 1 with 1 - A ~ 4.07 xi; B rises towards ~0.406")
    # S7: the contact limits of A and B follow from the contact constants alone.  With
    # L = ln(1/xi) and the regular parts at contact (suffix 0):
    #   1 - A = [1/2 + 2 (X11A0 - X12A0) - (4/3) (X11G0 - X12G0)] xi + O(xi^2 ln xi)
    #   (the xi ln xi terms cancel because g2/g1 is 9/10 for both X^A and X^G), and in B both the
    #   L^2 terms of numerator and denominator cancel, leaving
    #   B(contact) = 4 [c0/4 + g0/4 - h0/2 + b0/8] / (c0 + (3/4) a0 + b0),
    #   a0 = Y11A0 - Y12A0, b0 = Y11B0 - Y12B0, c0 = Y11C0 + Y12C0, g0 = Y11G0 - Y12G0,
    #   h0 = Y11H0 + Y12H0.  Batchelor & Green (1972): 1 - A ~ 4.077 xi, B(contact) = 0.406.
    c0 = {}
    for name, par, sign, g1, g2, g3, d in pair_tab + tab:
        xi = 1e-8
        v = sign * (sing_part(xi, par, g1, g2, g3) + sum(d))
        c0[name] = v - sign * (g1 / xi + g2 * math.log(1 / xi) + g3 * xi * math.log(1 / xi))
    kA = 0.5 + 2 * (c0["X11A"] - c0["X12A"]) - 4 / 3 * (c0["X11G"] - c0["X12G"])
    a0, b0 = c0["Y11A"] - c0["Y12A"], c0["Y11B"] - c0["Y12B"]
    cc0, g0, h0 = c0["Y11C"] + c0["Y12C"], c0["Y11G"] - c0["Y12G"], c0["Y11H"] + c0["Y12H"]
    B0 = 4 * (cc0 / 4 + g0 / 4 - h0 / 2 + b0 / 8) / (cc0 + 0.75 * a0 + b0)
    print("      contact: 1 - A ~ %.4f xi, B -> %.4f (Batchelor & Green: 4.077, 0.406)" % (kA, B0), file=sys.stderr)
    check(abs(kA - 4.077) < 2e-3 and abs(B0 - 0.406) < 1e-3,
          "contact constants give Batchelor & Green's 1 - A ~ 4.077 xi and B(contact) = 0.406")
    return tab, contact


# ---------------------------------------------------------------- one sphere, one wall

def brenner_perp(h):
    """lambda_perp at centre height h/a (Brenner 1961, ref 4.1), mpmath 30 digits; the bracket
    is rewritten as (num - den)/den with num - den = 2(1 - e^-(2n+1)alpha) + (2n+1) sinh 2alpha
    + (2n+1)^2 sinh^2 alpha (4 sinh^2 y = 2 cosh 2y - 2)."""
    with mp.workdps(30):
        al = mp.acosh(mp.mpf(h))
        N = int(22 / al) + 20  # terms fall like e^(-2 n alpha)
        S = mp.mpf(0)
        for n in range(1, N + 1):
            k = 2 * n + 1
            nmd = 2 * (1 - mp.exp(-k * al)) + k * mp.sinh(2 * al) + k * k * mp.sinh(al) ** 2
            den = 4 * mp.sinh(k * al / 2) ** 2 - k * k * mp.sinh(al) ** 2
            S += mp.mpf(n * (n + 1)) / ((2 * n - 1) * (2 * n + 3)) * nmd / den
        return float(mp.mpf(4) / 3 * mp.sinh(al) * S)


def oneill(h):
    """F*, G*, G_r, F_r at centre height h/a (ref 4.2 algorithm, float64)."""
    al = math.acosh(h)
    N = int(80 / al) + 40
    coth = lambda x: math.cosh(x) / math.sinh(x)
    sq2 = math.sqrt(2.0)
    kk = [(n + 0.5) * coth((n + 0.5) * al) - coth(al) for n in range(N + 3)]

    def solve(rho):  # c0 A_{n-1} + c1 A_n + c2 A_{n+1} = rho_n, n = 1..N, A_0 = A_{N+1} = 0
        cp = [0.0] * (N + 2)
        dp = [0.0] * (N + 2)
        for n in range(1, N + 1):
            pn = (2 * n - 1) * kk[n - 1] - (2 * n - 3) * kk[n]
            qn = (2 * n + 5) * kk[n] - (2 * n + 3) * kk[n + 1]
            c0 = pn * (n - 1) / (2 * n - 1)
            c1 = -pn * n / (2 * n + 1) - qn * (n + 1) / (2 * n + 1)
            c2 = qn * (n + 2) / (2 * n + 3)
            den = c1 - c0 * cp[n - 1]
            cp[n] = c2 / den
            dp[n] = (rho(n) - c0 * dp[n - 1]) / den
        A = [0.0] * (N + 3)
        for n in range(N, 0, -1):
            A[n] = dp[n] - cp[n] * A[n + 1]
        return A

    def sums(A, rot):
        Fs = Gs = 0.0
        ca = coth(al)
        for n in range(0, N + 1):
            Am = A[n - 1] if n >= 1 else 0.0
            An, Ap = A[n], A[n + 1]
            y = (n + 0.5) * al
            Aterm = kk[n] * ((n - 1) * n / (2 * n - 1) * Am - (n + 1) * (n + 2) / (2 * n + 3) * Ap)
            Cn = -2 * kk[n] * ((n - 1) / (2 * n - 1) * Am - An + (n + 2) / (2 * n + 3) * Ap) if n >= 1 else 0.0
            if rot:
                Ln = -(1 / sq2) * (math.exp(-(n - 0.5) * al) / (2 * n - 1) - math.exp(-(n + 1.5) * al) / (2 * n + 3))
                En = (sq2 * (2 * n + 1) * math.exp(-y) - Ln / math.sinh(al)) / math.sinh(y) + Aterm
                if n >= 1:
                    Cn += 4 * Ln / (math.sinh(al) * math.sinh(y))
            else:
                En = 2 * sq2 * math.exp(-y) / math.sinh(y) + Aterm
            Bn = (n - 1) * Am - (2 * n + 1) * An + (n + 2) * Ap if n >= 1 else 0.0
            Dn = -0.5 * (n - 1) * n * Am + 0.5 * (n + 1) * (n + 2) * Ap
            Fs += En + n * (n + 1) * Cn
            ex = math.exp(-(2 * n + 1) * al)
            Gs += ((2 + ex) * (n * (n + 1) * (2 * An + Cn * ca) - (2 * n + 1 - ca) * En)
                   + (2 - ex) * (n * (n + 1) * Bn * ca - (2 * n + 1 - ca) * Dn))
        return Fs, Gs

    At = solve(lambda n: sq2 * (2 * coth((n + 0.5) * al) - coth((n - 0.5) * al) - coth((n + 1.5) * al)))
    Fs, Gs = sums(At, False)
    Fstar = sq2 / 6 * math.sinh(al) * Fs
    Gstar = math.sinh(al) ** 2 / (12 * sq2) * Gs

    def rho_r(n):
        return (-sq2 * math.exp(-(n + 0.5) * al) / ((2 * n + 1) * math.sinh(al))
                * ((2 * n + 1) ** 2 * (math.exp(al) / (2 * n - 1) + math.exp(-al) / (2 * n + 3))
                   / math.sinh((n + 0.5) * al) - (2 * n - 1) / math.sinh((n - 0.5) * al)
                   - (2 * n + 3) / math.sinh((n + 1.5) * al)))

    Ar = solve(rho_r)
    Fs, Gs = sums(Ar, True)
    Fr = -sq2 / 6 * math.sinh(al) ** 2 * Fs
    Gr = (1 - math.sinh(al) ** 3 / (4 * sq2) * Gs) / 3
    return Fstar, Gstar, Gr, Fr


# Regular parts: value minus the near-contact singular terms of ref 4.4.
WALL_SING = [  # (name, coefficient of 1/eps, coefficient of ln(1/eps))
    ("perp", 1.0, 1 / 5),   # lambda_perp
    ("Fstar", 0.0, 8 / 15),
    ("Gstar", 0.0, 1 / 10),
    ("Grot", 0.0, 2 / 5),
]


def wall_direct(eps):
    h = 1.0 + eps
    Fs, Gs, Gr, _ = oneill(h)
    return [brenner_perp(h), Fs, Gs, Gr]


def wall_regular(eps):
    L = math.log(1.0 / eps)
    return [v - (c1 / eps + cl * L) for v, (_, c1, cl) in zip(wall_direct(eps), WALL_SING)]


def spline_second_derivatives(y, du):
    """Second derivatives of the not-a-knot cubic spline through equally spaced y."""
    n = len(y)
    A = np.zeros((n, n))
    b = np.zeros(n)
    A[0, 0:3] = [1.0, -2.0, 1.0]  # third derivative continuous at nodes 1 and n-2
    A[-1, -3:] = [1.0, -2.0, 1.0]
    for i in range(1, n - 1):
        A[i, i - 1], A[i, i], A[i, i + 1] = 1.0, 4.0, 1.0
        b[i] = 6.0 * (y[i + 1] - 2 * y[i] + y[i - 1]) / (du * du)
    return list(np.linalg.solve(A, b))


def spline_eval(y, y2, u0, du, u):
    i = min(max(int((u - u0) / du), 0), len(y) - 2)
    B = (u - (u0 + i * du)) / du
    A = 1.0 - B
    return A * y[i] + B * y[i + 1] + ((A ** 3 - A) * y2[i] + (B ** 3 - B) * y2[i + 1]) * du * du / 6.0


def wall_eval(tab, eps):
    """lambda_perp, F*, G*, G_r from the table, as the C code evaluates them."""
    u0, du, cols = tab
    u = math.log(eps)
    L = -u
    return [spline_eval(y, y2, u0, du, u) + c1 / eps + cl * L for (y, y2), (_, c1, cl) in zip(cols, WALL_SING)]


def one_wall(xc_tab):
    # 6: O'Neill's table (alpha = 3, 2, 1, 0.5, 0.3, 0.1) and the corrected G_r (ref 4.2)
    F_ref = [1.0591, 1.1738, 1.5675, 2.1515, 2.6475, 3.7863]
    G_ref = [0.00001, 0.00042, 0.01465, 0.07372, 0.14552, 0.34187]
    Gr_ref = [1.00031, 1.00592, 1.09980, 1.38766, 1.69964, 2.50562]
    ok = True
    for al, f, g, gr in zip([3, 2, 1, 0.5, 0.3, 0.1], F_ref, G_ref, Gr_ref):
        Fs, Gs, Gr, Fr = oneill(math.cosh(al))
        ok &= abs(Fs - f) <= 5e-5 and abs(Gs - g) <= 5e-6 and abs(Gr - gr) <= 5e-6
        ok &= abs(Fr - 4 / 3 * Gs) <= 1e-9
    check(ok, "O'Neill 1964 F*, G*; corrected G_r (ref 4.2); reciprocity F_r = (4/3) G*")
    n_dec = math.log10(WALL_EPS_MAX / WALL_EPS_MIN)
    n = int(math.ceil(n_dec * WALL_PER_DECADE)) + 1
    u0 = math.log(WALL_EPS_MIN)
    du = (math.log(WALL_EPS_MAX) - u0) / (n - 1)
    t0 = time.time()
    vals = [wall_regular(math.exp(u0 + i * du)) for i in range(n)]
    cols = []
    for k in range(len(WALL_SING)):
        y = [v[k] for v in vals]
        cols.append((y, spline_second_derivatives(y, du)))
    tab = (u0, du, cols)
    worst = 0.0
    for i in range(n - 1):
        eps = math.exp(u0 + (i + 0.5) * du)
        if eps > WALL_EPS_USED:
            break
        ex = wall_direct(eps)
        ap = wall_eval(tab, eps)
        worst = max(worst, max(abs(a - b) / max(abs(b), 1.0) for a, b in zip(ap, ex)) / 2e-8)
    check(worst <= 1.0, "wall spline = direct series at every midpoint (error / max(|value|, 1): "
          "worst %.2f of 2e-8)" % worst)
    print("      wall table, %d nodes: %.0f s" % (n, time.time() - t0), file=sys.stderr)
    # table 4.3, exact columns, through the tabulated functions
    ref = {1.1: (0.443050, 0.087266, 2.703e-2, 0.689554, 0.895203),
           1.5: (0.626811, 0.311974, 9.355e-3, 0.900685, 0.962367),
           2.0: (0.723212, 0.470470, 3.488e-3, 0.959915, 0.984323),
           3.0: (0.814894, 0.637265, 8.217e-4, 0.988343, 0.995368),
           5.0: (0.888209, 0.778158, 1.227e-4, 0.997496, 0.999000),
           1.01: (0.296118, 0.009814, None, None, None)}
    ok = True
    for h, (mpar, mperp, omf, rpar, rperp) in ref.items():
        if h - 1.0 > WALL_EPS_MAX:
            continue
        lp, Fs, Gs, Gr = wall_eval(tab, h - 1.0)
        det = Fs * Gr - 4.0 / 3.0 * Gs * Gs
        ok &= abs(Gr / det - mpar) <= 1e-6 and abs(1.0 / lp - mperp) <= 1e-6
        if omf is not None:
            ok &= abs(Gs / det - omf) <= 5e-3 * omf and abs(Fs / det - rpar) <= 1e-6
            s = 2.0 * h
            f = pair_eval(xc_tab, s - 2.0)
            ok &= abs(1.0 / (f[6] - f[7]) - rperp) <= 1e-6
    check(ok, "table 4.3 exact columns (torque-free mu_par, mu_perp, Omega_y/F_x, mu^rr_par, mu^rr_perp)")
    eps = 1e-5
    L = math.log(1 / eps)
    lp, Fs, Gs, Gr = wall_eval(tab, eps)
    ok = (abs(lp - 1 / eps - L / 5 - 0.9713) < 2e-4 and abs(Fs - 8 / 15 * L - 0.9543) < 2e-4
          and abs(Gs - L / 10 + 0.1930) < 2e-4 and abs(Gr - 2 / 5 * L - 0.3710) < 2e-4)
    check(ok, "sphere-wall lubrication constants of ref 4.4 at eps = 1e-5")
    return tab


# ---------------------------------------------------------------- emission

HEADER = """\
/* lub_tables.c -- GENERATED by scripts/derive/lub_tables.py.  DO NOT EDIT BY HAND:
 * change the script and run `python3 scripts/derive/lub_tables.py`; with --check it
 * recomputes and exits 1 if this file is stale.  Layout and evaluation: lib/lub_functions.h.
 *
 * Sources (doc/hydrodynamics.md sections 4-5):
 *   two spheres: Jeffrey & Onishi, J. Fluid Mech. 139, 261 (1984) twin-multipole
 *     recurrences as corrected by Townsend, Phys. Fluids 35, 127126 (2023) (X^A, Y^A, Y^B,
 *     Y^C), and Jeffery's (1915) exact sums for X^C, expanded in t = 2/s to t^{M}, stored as
 *     the regular coefficients d_m of the singularity-subtracted series (ref 5.2);
 *   two spheres in strain (X^G, Y^G, Y^H, Kim & Karrila 11.3 normalisation): the stresslet
 *     (n = 2) coefficients of the same recurrences, Jeffrey, Phys. Fluids A 4, 16 (1992), with
 *     Townsend's (2023) corrected near-contact constants; same storage;
 *   one sphere and a plane wall: Brenner, Chem. Eng. Sci. 16, 242 (1961) (perpendicular);
 *     O'Neill, Mathematika 11, 67 (1964) and Dean & O'Neill, Mathematika 10, 13 (1963), with
 *     the corrected rotation problem of ref 4.2 (parallel translation and rotation); the
 *     regular parts (ref 4.4 singular terms subtracted) on {n} nodes uniform in ln(eps),
 *     eps = {emin:g} ... {emax:g}, with not-a-knot cubic-spline second derivatives.
 * Accuracy, as checked by the script against ref 5.3 and ref 4.3 (all passed):
 *   two-sphere resistance functions: <= 1e-6 absolute for s >= 2.1, <= 2e-5 at s = 2.001 ... 2.01
 *     (the reference table's own uncertainty there); X^A against the exact bispherical series:
 *     <= 1e-7 relative for s >= 2.01; near-contact constants of ref 5.4 to 2e-4;
 *   strain functions: Wilson's Lamb's-method values (Pecnut/stokesian-dynamics, lambda = 1) to
 *     1e-6 of max(|value|, 0.01) for s >= 2.2, 3e-6 at 2.1, 2e-5 at 2.025 ... 2.05; truncation of
 *     the regular remainder at contact (against the series to t^300) <= 4e-6 for X^G (its last 40
 *     coefficients tapered), 1e-6 for Y^G, 3e-6 for Y^H;
 *   sphere-wall functions: spline = series to 2e-8 x max(|value|, 1) at every interval midpoint
 *     up to eps = 4 (the rung's range);
 *     table 4.3's exact columns to 1e-6.
 */
#include "lub_functions.h"

"""


def fmt(v):
    return "%.17g" % v


def emit(pair_tab, strain_tab, wall_tab):
    u0, du, cols = wall_tab
    n = len(cols[0][0])
    out = [HEADER.replace("{M}", str(M_TERMS)).format(n=n, emin=WALL_EPS_MIN, emax=WALL_EPS_MAX)]
    nt = max(len(t[6]) for t in pair_tab)  # odd series: one term fewer, padded with 0
    out.append("/* Two-sphere functions, in the order of enum fib_lub_pair_index. */\n")
    out.append("const fib_lub_series fib_lub_pair_series[FIB_LUB_PAIR_N] = {\n")
    for name, par, sign, g1, g2, g3, d in pair_tab:
        d = list(d) + [0.0] * (nt - len(d))
        out.append("    {/* %s */ %d, %d, %s, %s, %s,\n     {" % (name, par, sign, fmt(g1), fmt(g2), fmt(g3)))
        for j, v in enumerate(d):
            out.append(fmt(v) + ("," if j + 1 < nt else ""))
            out.append("\n      " if j % 4 == 3 and j + 1 < nt else (" " if j + 1 < nt else ""))
        out.append("}},\n")
    out.append("};\n\n")
    out.append("/* Two-sphere strain functions, in the order of enum fib_lub_strain_index. */\n")
    out.append("const fib_lub_series fib_lub_strain_series[FIB_LUB_STRAIN_N] = {\n")
    for name, par, sign, g1, g2, g3, d in strain_tab:
        d = list(d) + [0.0] * (nt - len(d))
        out.append("    {/* %s */ %d, %d, %s, %s, %s,\n     {" % (name, par, sign, fmt(g1), fmt(g2), fmt(g3)))
        for j, v in enumerate(d):
            out.append(fmt(v) + ("," if j + 1 < nt else ""))
            out.append("\n      " if j % 4 == 3 and j + 1 < nt else (" " if j + 1 < nt else ""))
        out.append("}},\n")
    out.append("};\n\n")
    out.append("/* Sphere-wall regular parts: node i at u = ln(eps) = u0 + i du. */\n")
    out.append("const fib_lub_wall_table fib_lub_wall_tab = {\n    %s, %s,\n    {\n" % (fmt(u0), fmt(du)))
    for (y, y2), (name, _, _) in zip(cols, WALL_SING):
        out.append("        {/* %s: value, second derivative */\n" % name)
        for i in range(n):
            out.append("         {%s, %s}%s\n" % (fmt(y[i]), fmt(y2[i]), "," if i + 1 < n else ""))
        out.append("        },\n")
    out.append("    }};\n")
    return "".join(out), nt, n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="compare with the committed file; exit 1 if it is stale")
    ap.add_argument("--output", default=OUT, help="generated C file (default %(default)s)")
    ap.add_argument("--cache", default=CACHE,
                    help="directory caching the JO series, keyed by the source of the recurrences "
                         "(default %(default)s)")
    ap.add_argument("--no-cache", action="store_true", help="recompute the series, write no cache")
    args = ap.parse_args()
    pair_tab, co = two_sphere(M_TERMS, None if args.no_cache else args.cache)
    strain_tab, _ = strain_functions(co, pair_tab)
    wall_tab = one_wall(pair_tab)
    if failures:
        print("lub_tables.py: %d check(s) failed; nothing written" % len(failures), file=sys.stderr)
        return 1
    text, nt, nw = emit(pair_tab, strain_tab, wall_tab)
    print("lub_tables.py: %d series terms (FIB_LUB_PAIR_TERMS), %d wall nodes (FIB_LUB_WALL_NODES)"
          % (nt, nw), file=sys.stderr)
    if args.check:
        try:
            with open(args.output, encoding="utf-8") as fh:
                old = fh.read()
        except OSError as err:
            print("lub_tables.py: cannot read %s: %s" % (args.output, err), file=sys.stderr)
            return 1
        if old != text:
            sys.stderr.writelines(difflib.unified_diff(
                old.splitlines(True), text.splitlines(True), args.output, "recomputed", n=1))
            print("lub_tables.py: %s is stale; regenerate it" % args.output, file=sys.stderr)
            return 1
        print("lub_tables.py: %s is up to date" % args.output, file=sys.stderr)
        return 0
    with open(args.output, "w", encoding="utf-8") as fh:
        fh.write(text)
    print("lub_tables.py: wrote %s" % args.output, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
