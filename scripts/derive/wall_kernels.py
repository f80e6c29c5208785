#!/usr/bin/env python3
"""Derive the one-wall (z = 0) hydrodynamic kernels of fibflow with sympy and emit C.

    python3 scripts/derive/wall_kernels.py            # derive, check, write lib/wall_kernels_gen.c
    python3 scripts/derive/wall_kernels.py --check    # derive, check, compare with the committed file

A developer tool only: the generated C is committed and the build never runs this
script (CI needs no sympy).  Runtime about a minute.

What it derives (hydro-reference.md sections 2.1-2.6, 6; physics.md sections 4-5):

  Blake's image tensor (Blake 1971) for a point force at y, height h = y3 > 0, above
  the no-slip wall z = 0, in units of 1/(8 pi eta), with y* = (y1, y2, -y3),
  R = x - y*, P = diag(1, 1, -1):
      Gw_ab = -(d_ab/R + R_a R_b/R^3)
              + 2 h P_bc d/dR_c [ h R_a/R^3 - (d_a3/R + R_a R_3/R^3) ]    (h fixed in d/dR)

  (a) the reflected translational RPY block (Swan & Brady 2007, Eqs. 8-17):
      dM^UF(x, y) = (1 + a^2/6 lap_x)(1 + a^2/6 lap_y) Gw(x, y),
      the derivatives in y acting on y through R = x - y* AND through h = y3
      (done here literally: Gw is written as a function of the six coordinates);
  (b) the wall image of the bead-stresslet coupling: bead j (at y) in the local
      strain E carries the stresslet S = (20/3) pi eta a^3 E (Batchelor's sign), whose
      flow is u_a(x) = -S_bc d/dy_c G_ab(x, y) (derivative at the source: a force
      dipole); the velocity of free bead i (at x) from the image part is
      dU = (1 + a^2/6 lap_x)(1 + a^2/10 lap_y) [ -S_bc d/dy_c Gw_ab(x, y) ]
      (Swan & Brady 2007's M^US at RPY level).  The sign and normalisation are
      fixed by the free-space analogue, asserted below.

Each kernel is a homogeneous function of (R, h, a); it is emitted as a polynomial in
    e = R/|R| (unit vector), q = h/|R|, s = a/|R|,
reduced with e.e = 1 to first degree in e_z, and common subexpressions shared (sympy
cse).  Only small integer powers occur; they are printed as products (no pow()).
The same formula with x = y gives the self terms (Gw is smooth there: R = 2h z^).

Assertions (the script exits non-zero if any fails):
  1. J + Gw = 0 on the wall z = 0 (no slip), symbolically.
  2. Gw is divergence-free in its field index (incompressible flow) and in its
     source index (so the isotropic part of E drives no image flow), symbolically.
  3. Lorentz reciprocity Gw_ab(x, y) = Gw_ba(y, x) at random points (30 digits).
  4. dM^UF self term = hydro-reference section 2.3 closed forms, symbolically.
  5. dM^UF pair term = section 2.4 (f1..f5, implemented here independently) at random
     points, and the pair relation dM(x, y) = dM(y, x)^T, to 1e-20 (30 digits).
  6. Free-space analogue: the operator of (b) applied to the Oseen tensor J instead of
     Gw equals the free-space kernel of physics.md section 4 / lib/rpy_kernels.h for
     r >= 2a, alpha = -8a^5/(3r^4), beta = -5a^3/(2r^2) + 20a^5/(3r^4), symbolically.
  7. Stresslet self term in simple shear u = gdot z x^ at height h (physics.md 4,
     hydro-reference 2.6): dU_x/(gdot h) = -(5/16)(a/h)^3 + (1/4)(a/h)^5 - (5/48)(a/h)^7,
     dU_y = dU_z = 0, symbolically.
  8. The emitted (reduced, e-q-s) polynomials equal the x-y expressions at random
     points (30 digits, 1e-20).

References: J. R. Blake, Proc. Camb. Phil. Soc. 70, 303 (1971); J. W. Swan & J. F. Brady,
Phys. Fluids 19, 113306 (2007); G. K. Batchelor, J. Fluid Mech. 41, 545 (1970) (stresslet).
"""

import os
import sys

# sympy's cse and printing follow the iteration order of sets of symbols, which
# depends on Python's per-process string hashing.  Pin it so that two runs write
# byte-identical files (re-executing once before anything is hashed).
if os.environ.get("PYTHONHASHSEED") != "0":
    os.environ["PYTHONHASHSEED"] = "0"
    os.execv(sys.executable, [sys.executable] + sys.argv)

import argparse
import difflib
import random

import mpmath
import sympy as sp
from sympy.printing.c import C99CodePrinter

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
OUT = os.path.join(ROOT, "lib", "wall_kernels_gen.c")

x1, x2, x3, y1, y2, y3 = sp.symbols("x1 x2 x3 y1 y2 y3", real=True)
XS, YS = (x1, x2, x3), (y1, y2, y3)
a = sp.Symbol("a", positive=True)
# Symmetric traceless strain, E_zz = -E_xx - E_yy (the trace drives no flow: check 2).
Exx, Eyy, Exy, Exz, Eyz = sp.symbols("Exx Eyy Exy Exz Eyz", real=True)
E5 = (Exx, Eyy, Exy, Exz, Eyz)
EMAT = sp.Matrix([[Exx, Exy, Exz], [Exy, Eyy, Eyz], [Exz, Eyz, -Exx - Eyy]])
# Emission variables.
ex, ey, ez, q, s = sp.symbols("ex ey ez q s", real=True)
L = sp.Symbol("L", positive=True)  # |R|, scaled out of the homogeneous kernels

failures = []
mpmath.mp.dps = 30  # numeric checks at 30 digits (tolerances 1e-20..1e-25)


def check(ok, what):
    print(("  ok    " if ok else "  FAIL  ") + what, file=sys.stderr)
    if not ok:
        failures.append(what)


def delta(i, j):
    return sp.Integer(1) if i == j else sp.Integer(0)


def lap(f, v):
    return sum(sp.diff(f, c, 2) for c in v)


# ---------------------------------------------------------------- Blake 1971

def oseen(r):
    """J(r) in units of 1/(8 pi eta): I/r + r r^T/r^3."""
    rn = sp.sqrt(sum(c ** 2 for c in r))
    return sp.Matrix(3, 3, lambda i, j: delta(i, j) / rn + r[i] * r[j] / rn ** 3)


def blake_image():
    """Gw(x, y) in units of 1/(8 pi eta) (hydro-reference.md 2.1).  The bracket is
    differentiated with respect to R at fixed h, then R = x - y* and h = y3 are
    substituted, so that Gw is an explicit function of all six coordinates."""
    Rv = sp.symbols("R1:4", real=True)
    hh = sp.Symbol("hh", positive=True)
    Rn = sp.sqrt(sum(c ** 2 for c in Rv))
    P = (1, 1, -1)

    def bracket(al):
        return hh * Rv[al] / Rn ** 3 - (delta(al, 2) / Rn + Rv[al] * Rv[2] / Rn ** 3)

    G = sp.Matrix(3, 3, lambda al, be: -(delta(al, be) / Rn + Rv[al] * Rv[be] / Rn ** 3)
                  + 2 * hh * P[be] * sp.diff(bracket(al), Rv[be]))
    return G.subs({Rv[0]: x1 - y1, Rv[1]: x2 - y2, Rv[2]: x3 + y3, hh: y3})


# ------------------------------------------------ rewriting into e, q, s form

NRM = ex ** 2 + ey ** 2 + ez ** 2


def to_eqs(expr, image=True):
    """Rewrite a homogeneous expression in (x, y, a) into (e, q, s) times a power
    of L = |R|: x - y* = L e (image) or x - y = L e (free space), y3 = L q, a = L s."""
    if image:
        sub = {x1: y1 + L * ex, x2: y2 + L * ey, x3: L * ez - y3}
    else:
        sub = {x1: y1 + L * ex, x2: y2 + L * ey, x3: y3 + L * ez}
    e = expr.subs(sub).subs({y3: L * q, a: L * s})
    e = e.replace(lambda z: z.is_Pow and sp.expand(z.base - L ** 2 * NRM) == 0,
                  lambda z: (L ** 2) ** z.exp)
    e = e.replace(lambda z: z.is_Pow and sp.expand(z.base - NRM) == 0,
                  lambda z: sp.Integer(1))
    return sp.expand(e)


def reduce_sphere(p):
    """Remainder of the polynomial p modulo e.e - 1, of degree <= 1 in e_z."""
    r = sp.rem(sp.Poly(p, ez), sp.Poly(ez ** 2 - (1 - ex ** 2 - ey ** 2), ez))
    return sp.expand(r.as_expr())


def scaled(expr, power, image=True):
    """expr = L**power * (polynomial in e, q, s); return the reduced polynomial."""
    e = sp.expand(to_eqs(expr, image) / L ** power)
    assert L not in e.free_symbols, "not homogeneous of degree %d" % power
    return reduce_sphere(e)


# ----------------------------------------------------------------- kernels

def derive_uf(Gw):
    """dM^UF in units of mu0 = 1/(6 pi eta a): (3a/4) times the operator on Gw."""
    M = Gw.applyfunc(lambda g: g + a ** 2 / 6 * lap(g, YS))
    M = M.applyfunc(lambda g: g + a ** 2 / 6 * lap(g, XS))
    return M * (3 * a / 4)


def stresslet_flow(G):
    """-(S_bc d/dy_c G_ab) with S = (20/3) pi eta a^3 E, G in units of 1/(8 pi eta):
    the flow of the stresslet at y, 3-vector, velocity units (E rate x length)."""
    pref = -sp.Rational(20, 3) * sp.pi * a ** 3 / (8 * sp.pi)  # = -(5/6) a^3
    return sp.Matrix([pref * sum(sp.diff(G[al, be], YS[ga]) * EMAT[be, ga]
                                 for be in range(3) for ga in range(3))
                      for al in range(3)])


def faxen_stresslet(V):
    """(1 + a^2/6 lap_x)(1 + a^2/10 lap_y) applied to the 3-vector V."""
    V = V.applyfunc(lambda g: g + a ** 2 / 10 * lap(g, YS))
    return V.applyfunc(lambda g: g + a ** 2 / 6 * lap(g, XS))


# ------------------------------------------------------------------ checks

def check_blake(Gw):
    J = oseen([x1 - y1, x2 - y2, x3 - y3])
    u, v = sp.symbols("u v", real=True)
    wall = (J + Gw).subs(x3, 0).subs({x1: y1 + u, x2: y2 + v})
    check(all(sp.simplify(c) == 0 for c in wall), "J + Gw = 0 on z = 0 (no slip, Blake 1971)")
    div_x = [sp.simplify(sum(sp.diff(Gw[al, be], XS[al]) for al in range(3))) for be in range(3)]
    div_y = [sp.simplify(sum(sp.diff(Gw[al, be], YS[be]) for be in range(3))) for al in range(3)]
    check(all(d == 0 for d in div_x), "div_x Gw = 0 (incompressible image flow)")
    check(all(d == 0 for d in div_y), "div_y Gw = 0 (isotropic strain drives no image flow)")
    f = sp.lambdify(XS + YS, Gw, "mpmath")
    rng = random.Random(7)
    worst = 0
    for _ in range(20):
        p = [mpmath.mpf(rng.uniform(-3, 3)), mpmath.mpf(rng.uniform(-3, 3)), mpmath.mpf(rng.uniform(0.2, 4))]
        r = [mpmath.mpf(rng.uniform(-3, 3)), mpmath.mpf(rng.uniform(-3, 3)), mpmath.mpf(rng.uniform(0.2, 4))]
        A, B = f(*(p + r)), f(*(r + p))
        worst = max(worst, max(abs(A[i, j] - B[j, i]) for i in range(3) for j in range(3)))
    check(worst < 1e-25, "Gw(x, y) = Gw(y, x)^T at 20 random points (Lorentz reciprocity), max %.1e"
          % float(worst))


def ref_uf_self(hs):
    """hydro-reference.md 2.3, units of mu0; hs = z/a."""
    par = -sp.Rational(1, 16) * (9 / hs - 2 / hs ** 3 + 1 / hs ** 5)
    perp = -sp.Rational(1, 8) * (9 / hs - 4 / hs ** 3 + 1 / hs ** 5)
    return sp.diag(par, par, perp)


def ref_uf_pair(xi, xj):
    """hydro-reference.md 2.4 (f1..f5), converted to units of mu0 (x 3/4); a = 1."""
    Rv = [xi[0] - xj[0], xi[1] - xj[1], xi[2] + xj[2]]
    R = mpmath.sqrt(sum(c * c for c in Rv))
    e = [c / R for c in Rv]
    ez_ = e[2]
    hh = xj[2] / Rv[2]
    f1 = -(3 * (1 + 2 * hh * (1 - hh) * ez_ ** 2) / R + 2 * (1 - 3 * ez_ ** 2) / R ** 3
           - 2 * (1 - 5 * ez_ ** 2) / R ** 5) / 3
    f2 = -(3 * (1 - 6 * hh * (1 - hh) * ez_ ** 2) / R - 6 * (1 - 5 * ez_ ** 2) / R ** 3
           + 10 * (1 - 7 * ez_ ** 2) / R ** 5) / 3
    f3 = 2 * ez_ * (3 * hh * (1 - 6 * (1 - hh) * ez_ ** 2) / R - 6 * (1 - 5 * ez_ ** 2) / R ** 3
                    + 10 * (2 - 7 * ez_ ** 2) / R ** 5) / 3
    f4 = 2 * ez_ * (3 * hh / R - 10 / R ** 5) / 3
    f5 = -4 * (3 * hh ** 2 * ez_ ** 2 / R + 3 * ez_ ** 2 / R ** 3 + (2 - 15 * ez_ ** 2) / R ** 5) / 3
    zh = [0, 0, 1]
    return [[mpmath.mpf(3) / 4 * (f1 * (i == j) + f2 * e[i] * e[j] + f3 * e[i] * zh[j]
                                  + f4 * zh[i] * e[j] + f5 * zh[i] * zh[j])
             for j in range(3)] for i in range(3)]


def random_pair(rng):
    """Two bead centres (a = 1) with heights >= 1 and pair distance >= 2, or the same
    point twice (self term) now and then."""
    while True:
        xi = [mpmath.mpf(rng.uniform(-4, 4)), mpmath.mpf(rng.uniform(-4, 4)), mpmath.mpf(rng.uniform(1, 6))]
        xj = [mpmath.mpf(rng.uniform(-4, 4)), mpmath.mpf(rng.uniform(-4, 4)), mpmath.mpf(rng.uniform(1, 6))]
        if sum((u - v) ** 2 for u, v in zip(xi, xj)) >= 4:
            return xi, xj


def eqs_point(xi, xj, av):
    Rv = [xi[0] - xj[0], xi[1] - xj[1], xi[2] + xj[2]]
    R = mpmath.sqrt(sum(c * c for c in Rv))
    return {ex: Rv[0] / R, ey: Rv[1] / R, ez: Rv[2] / R, q: xj[2] / R, s: av / R}


def check_uf(M, Mred):
    hh = sp.Symbol("hh", positive=True)
    Ms = M.subs({x1: 0, y1: 0, x2: 0, y2: 0, x3: hh * a, y3: hh * a})
    diff = (Ms - ref_uf_self(hh)).applyfunc(sp.simplify)
    check(diff == sp.zeros(3, 3), "dM^UF self term = hydro-reference 2.3 (symbolic)")

    f = sp.lambdify(XS + YS + (a,), M, "mpmath")
    fr = sp.lambdify((ex, ey, ez, q, s), sp.Matrix(3, 3, Mred), "mpmath")
    rng = random.Random(11)
    w_ref = w_rec = w_red = 0
    for _ in range(40):
        xi, xj = random_pair(rng)
        A = f(*(xi + xj + [1]))
        B = f(*(xj + xi + [1]))
        ref = ref_uf_pair(xi, xj)
        pt = eqs_point(xi, xj, 1)
        C = fr(pt[ex], pt[ey], pt[ez], pt[q], pt[s])
        for i in range(3):
            for j in range(3):
                w_ref = max(w_ref, abs(A[i, j] - ref[i][j]))
                w_rec = max(w_rec, abs(A[i, j] - B[j, i]))
                w_red = max(w_red, abs(A[i, j] - C[i, j]))
    check(w_ref < 1e-20, "dM^UF pair = hydro-reference 2.4 f1..f5 at 40 random pairs, max %.1e"
          % float(w_ref))
    check(w_rec < 1e-20, "dM^UF(x, y) = dM^UF(y, x)^T at 40 random pairs, max %.1e" % float(w_rec))
    check(w_red < 1e-20, "emitted e-q-s form of dM^UF = x-y form, max %.1e" % float(w_red))


def check_stresslet_free():
    """Assertion 6: the operator of (b) on J reproduces lib/rpy_kernels.h (r >= 2a)."""
    J = oseen([x1 - y1, x2 - y2, x3 - y3])
    U = faxen_stresslet(stresslet_flow(J))
    ev = sp.Matrix([ex, ey, ez])
    Ee = EMAT * ev
    eEe = (ev.T * EMAT * ev)[0, 0]
    # r = L, a = L s: alpha = -8a^5/(3r^4) = -(8/3) L s^5, beta = L(-(5/2)s^3 + (20/3)s^5).
    alpha = -sp.Rational(8, 3) * s ** 5
    beta = -sp.Rational(5, 2) * s ** 3 + sp.Rational(20, 3) * s ** 5
    ok = True
    for k in range(3):
        d = scaled(U[k], 1, image=False) - reduce_sphere(sp.expand(alpha * Ee[k] + beta * ev[k] * eEe))
        ok = ok and sp.expand(d) == 0
    check(ok, "free-space analogue: operator on J = alpha E.r^ + beta r^(r^.E.r^) of physics.md 4 "
              "(symbolic)")


def check_stresslet_self(U, Ured):
    hh, gd = sp.symbols("hh gdot", positive=True)
    shear = {Exx: 0, Eyy: 0, Exy: 0, Eyz: 0, Exz: gd / 2}
    Us = U.subs({x1: 0, y1: 0, x2: 0, y2: 0, x3: hh, y3: hh}).subs(shear)
    t = a / hh
    lag = -sp.Rational(5, 16) * t ** 3 + sp.Rational(1, 4) * t ** 5 - sp.Rational(5, 48) * t ** 7
    ok = sp.simplify(Us[0] / (gd * hh) - lag) == 0 and sp.simplify(Us[1]) == 0 and sp.simplify(Us[2]) == 0
    check(ok, "stresslet self term in shear: dU_x/(gdot h) = -(5/16)(a/h)^3 + (1/4)(a/h)^5 "
              "- (5/48)(a/h)^7, dU_y = dU_z = 0 (symbolic)")

    f = sp.lambdify(XS + YS + (a,) + E5, U, "mpmath")
    fr = sp.lambdify((ex, ey, ez, q, s) + E5, sp.Matrix(Ured), "mpmath")
    rng = random.Random(13)
    worst = 0
    for _ in range(40):
        xi, xj = random_pair(rng)
        Ev = [mpmath.mpf(rng.uniform(-1, 1)) for _ in range(5)]
        A = f(*(xi + xj + [1] + Ev))
        pt = eqs_point(xi, xj, 1)
        C = fr(pt[ex], pt[ey], pt[ez], pt[q], pt[s], *Ev)
        worst = max(worst, max(abs(A[k] - C[k]) for k in range(3)))  # dU/a with a = 1
    check(worst < 1e-20, "emitted e-q-s form of the stresslet image = x-y form, max %.1e" % float(worst))


# ------------------------------------------------------------------ emission

class Printer(C99CodePrinter):
    """C99 printer: rationals as exact double quotients (folded by the compiler)."""

    def _print_Rational(self, expr):
        return "(%d.0/%d.0)" % (expr.p, expr.q) if expr.q != 1 else "%d.0" % expr.p


def powers_to_symbols(exprs, bases):
    """Replace b**k (k >= 2) by symbols b<k>; return new exprs and the definitions."""
    defs = []
    out = list(exprs)
    for b in bases:
        ks = sorted({int(p.exp) for e in out for p in e.atoms(sp.Pow) if p.base == b})
        assert all(k >= 2 for k in ks)
        if not ks:
            continue
        table = {b ** k: sp.Symbol("%s%d" % (b.name, k)) for k in range(2, ks[-1] + 1)}
        out = [e.xreplace(table) for e in out]
        used = set().union(*(e.free_symbols for e in out))
        top = max(k for k in range(2, ks[-1] + 1) if table[b ** k] in used)
        prev = b
        for k in range(2, top + 1):
            defs.append((table[b ** k], (prev, b)))
            prev = table[b ** k]
    return out, defs


def c_body(exprs, outname, bases):
    exprs, defs = powers_to_symbols(exprs, bases)
    tmp = sp.numbered_symbols("t")
    rep, red = sp.cse(exprs, symbols=tmp, optimizations="basic", order="canonical")
    pr = Printer()
    used = set().union(*(e.free_symbols for e in red), *(r.free_symbols for _, r in rep))
    lines = []
    for sym, (prev, b) in defs:
        if sym in used or any(sym in (p, bb) for _, (p, bb) in defs):
            lines.append("  const double %s = %s * %s;" % (sym, prev.name, b.name))
    for sym, val in rep:
        lines.append("  const double %s = %s;" % (sym, pr.doprint(val)))
    for k, e in enumerate(red):
        lines.append("  %s[%d] = %s;" % (outname, k, pr.doprint(e)))
    return "\n".join(lines)


HEADER = """\
/* wall_kernels_gen.c -- GENERATED by scripts/derive/wall_kernels.py (sympy {ver}).
 * DO NOT EDIT BY HAND: change the script and run
 *     python3 scripts/derive/wall_kernels.py
 * `python3 scripts/derive/wall_kernels.py --check` re-derives and exits 1 if this
 * file is stale.  Geometry and units are in lib/wall_kernels.h; the wrappers with
 * physical arguments are in lib/wall_kernels.c.
 *
 * Raw one-wall (z = 0) kernels from Blake's image tensor Gw (J. R. Blake, Proc.
 * Camb. Phil. Soc. 70, 303, 1971) with the Faxen operators on both beads (J. W. Swan
 * & J. F. Brady, Phys. Fluids 19, 113306, 2007; hydro-reference.md 2.1-2.6):
 *   dM^UF = (3a/4) (1 + a^2/6 lap_x)(1 + a^2/6 lap_y) Gw          [units mu0]
 *   dU    = (1 + a^2/6 lap_x)(1 + a^2/10 lap_y) [-(5/6) a^3 E_bc d/dy_c Gw_ab]
 * (Gw in units 1/(8 pi eta); the y-derivatives act through R = x - y* and h = y3).
 * Inputs: e = R/|R| with R = (xi - xj, yi - yj, zi + zj), q = z_j/|R|, s = a/|R|;
 * polynomials reduced with e.e = 1 to first degree in e_z.
 *
 * Checks made by the script before writing this file (all passed):
 *   - J + Gw = 0 on z = 0; div_x Gw = 0 and div_y Gw = 0 (symbolic);
 *   - Lorentz reciprocity Gw(x, y) = Gw(y, x)^T (random points, 30 digits);
 *   - dM^UF self term = hydro-reference 2.3 closed forms (symbolic);
 *   - dM^UF pair term = hydro-reference 2.4 f1..f5 and dM(x, y) = dM(y, x)^T at
 *     random pairs (30 digits, 1e-20);
 *   - the stresslet operator applied to the Oseen tensor instead of Gw gives exactly
 *     the free-space kernel of lib/rpy_kernels.h (r >= 2a) (symbolic);
 *   - stresslet self term in shear gdot z x^: dU_x/(gdot h) = -(5/16)(a/h)^3
 *     + (1/4)(a/h)^5 - (5/48)(a/h)^7 (symbolic);
 *   - these emitted polynomials = the unreduced expressions (random points, 1e-20).
 */
#include "wall_kernels.h"

/* dM^UF_ij / mu0, row-major M[3*row + col], U_i = mu0 M F_j. */
void fib_wall_uf_raw(double ex, double ey, double ez, double q, double s, double M[9]) {{
{uf}
}}

/* dU_i / a (strain-rate units) from the image of bead j's stresslet in the strain
 * E = [[Exx, Exy, Exz], [Exy, Eyy, Eyz], [Exz, Eyz, -Exx - Eyy]],
 * E5 = {{Exx, Eyy, Exy, Exz, Eyz}}. */
void fib_wall_stresslet_raw(double ex, double ey, double ez, double q, double s,
                            const double E5[5], double dU[3]) {{
  const double Exx = E5[0], Eyy = E5[1], Exy = E5[2], Exz = E5[3], Eyz = E5[4];
{st}
}}
"""


def generate():
    print("deriving Blake's image tensor ...", file=sys.stderr)
    Gw = blake_image()
    check_blake(Gw)

    print("deriving dM^UF ...", file=sys.stderr)
    M = derive_uf(Gw)
    Mred = [scaled(M[i, j], 0) for i in range(3) for j in range(3)]
    check_uf(M, Mred)

    print("deriving the stresslet image ...", file=sys.stderr)
    check_stresslet_free()
    U = faxen_stresslet(stresslet_flow(Gw))
    # dU has units of E x length; emit dU/a = (dU/L)/s.
    Ured = [reduce_sphere(sp.expand(scaled(U[k], 1) / s)) for k in range(3)]
    assert all(sp.Poly(u, s).monoms()[-1][0] >= 1 for u in Ured)
    check_stresslet_self(U, Ured)

    if failures:
        return None
    bases = (ex, ey, ez, q, s)
    uf = c_body(Mred, "M", bases)
    st = c_body(Ured, "dU", bases)
    return HEADER.format(ver=sp.__version__, uf=uf, st=st)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="compare with the committed file; exit 1 if it is stale")
    ap.add_argument("--output", default=OUT, help="generated C file (default %(default)s)")
    args = ap.parse_args()
    text = generate()
    if text is None:
        print("wall_kernels.py: %d check(s) failed; nothing written" % len(failures), file=sys.stderr)
        return 1
    if args.check:
        try:
            with open(args.output, encoding="utf-8") as fh:
                old = fh.read()
        except OSError as err:
            print("wall_kernels.py: cannot read %s: %s" % (args.output, err), file=sys.stderr)
            return 1
        if old != text:
            sys.stderr.writelines(difflib.unified_diff(
                old.splitlines(True), text.splitlines(True), args.output, "re-derived", n=1))
            print("wall_kernels.py: %s is stale (or was written by another sympy version "
                  "than %s); regenerate it" % (args.output, sp.__version__), file=sys.stderr)
            return 1
        print("wall_kernels.py: %s is up to date" % args.output, file=sys.stderr)
        return 0
    with open(args.output, "w", encoding="utf-8") as fh:
        fh.write(text)
    print("wall_kernels.py: wrote %s" % args.output, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
