#!/usr/bin/env python3
"""Derive the one-wall (z = 0) hydrodynamic kernels of fibflow with sympy and emit C.

    python3 scripts/derive/wall_kernels.py            # derive, check, write lib/wall_kernels_gen.c
    python3 scripts/derive/wall_kernels.py --check    # derive, check, compare with the committed file

A developer tool only: the generated C is committed and the build never runs this
script (CI needs no sympy).  Runtime under a minute (sympy 1.14).

What it derives (doc/hydrodynamics.md sections 2.1-2.6, 6; doc/model.md sections 4-5):

  Blake's image tensor (Blake 1971) for a point force at y, height h = y3 > 0, above
  the no-slip wall z = 0, in units of 1/(8 pi eta), with y* = (y1, y2, -y3),
  R = x - y*, P = diag(1, 1, -1):
      Gw_ab = -(d_ab/R + R_a R_b/R^3)
              + 2 h P_bc d/dR_c [ h R_a/R^3 - (d_a3/R + R_a R_3/R^3) ]    (h fixed in d/dR)

  (a) the reflected translational RPY block (Swan & Brady 2007, Eqs. 8-17):
      dM^UF(x, y) = (1 + a^2/6 lap_x)(1 + a^2/6 lap_y) Gw(x, y),
      the derivatives in y acting on y through R = x - y* AND through h = y3
      (by the chain rule d/dy3 = d/dR3 + d/dh, checked against sympy's own
      differentiation of Gw written out in the six coordinates, assertion 4);
  (b) the wall image of the bead-stresslet coupling: bead j (at y) in the local
      strain E carries the stresslet S = (20/3) pi eta a^3 E (Batchelor's sign), whose
      flow is u_a(x) = -S_bc d/dy_c G_ab(x, y) (derivative at the source: a force
      dipole); the velocity of free bead i (at x) from the image part is
      dU = (1 + a^2/6 lap_x)(1 + a^2/10 lap_y) [ -S_bc d/dy_c Gw_ab(x, y) ]
      (Swan & Brady 2007's M^US at RPY level).  The sign and normalisation are
      fixed by the free-space analogue, asserted below.

Each kernel is a homogeneous function of (R, h, a); it is emitted as a polynomial in
    e = R/|R| (unit vector), q = h/|R|, s = a/|R|,
reduced with e.e = 1 to first degree in e_z, rewritten in Horner form in s, q, e_z and
with common subexpressions shared (sympy cse).  Only small integer powers occur; they
are printed as products (no pow()).
The same formula with x = y gives the self terms (Gw is smooth there: R = 2h z^).

Assertions (the script exits non-zero and writes nothing if any fails):
  1. J + Gw = 0 on the wall z = 0 (no slip), symbolically.
  2. Gw is divergence-free in its field index (incompressible flow) and in its
     source index (so the isotropic part of E drives no image flow), symbolically.
  3. Lorentz reciprocity Gw_ab(x, y) = Gw_ba(y, x) at random points (30 digits).
  4. The chain-rule differentiation used for speed (working variables R, h = y3,
     rho = 1/|R|) equals sympy's own d/dx, d/dy of the explicit Gw(x1..y3), for
     dM^UF and for the stresslet flow, at random points (1e-20).
  5. dM^UF self term = doc/hydrodynamics.md section 2.3 closed forms, symbolically.
  6. dM^UF pair term = section 2.4 (f1..f5, implemented here independently) at random
     points, and the pair relation dM(x, y) = dM(y, x)^T, to 1e-20 (30 digits).
  7. Free-space analogue: the operator of (b) applied to the Oseen tensor J instead of
     Gw equals the free-space kernel of doc/model.md section 4 / lib/rpy_kernels.h for
     r >= 2a, alpha = -8a^5/(3r^4), beta = -5a^3/(2r^2) + 20a^5/(3r^4), symbolically.
  8. Stresslet self term in simple shear u = gdot z x^ at height h (doc/model.md 4,
     doc/hydrodynamics.md 2.6): dU_x/(gdot h) = -(5/16)(a/h)^3 + (1/4)(a/h)^5 - (5/48)(a/h)^7,
     dU_y = dU_z = 0, symbolically.
  9. The emitted polynomials (reduced, e-q-s form) and their Horner evaluation form
     equal the unreduced expressions at random points (30 digits, 1e-20).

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
# Working variables of the derivation: R = (X1, X2, X3) (x - y* for the image, x - y
# in free space), h = y3 and rho = 1/|R|, so that every kernel is a polynomial.
X1, X2, X3, h, rho = sp.symbols("X1 X2 X3 h rho", real=True)
XV = (X1, X2, X3)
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


# ------------------------------------------------- chain-rule differentiation
#
# How each coordinate enters the working variables.  For the image, R = x - y*
# with y* = (y1, y2, -y3) and h = y3, so d/dy3 acts through R3 AND through h
# (Swan & Brady 2007's point: dropping the h-dependence breaks the pair relation
# dM(x, y) = dM(y, x)^T, and it even changes the self term: assertions 5, 6 fail).
IMAGE = {x1: ((X1, 1),), x2: ((X2, 1),), x3: ((X3, 1),),
         y1: ((X1, -1),), y2: ((X2, -1),), y3: ((X3, 1), (h, 1))}
FREE = {x1: ((X1, 1),), x2: ((X2, 1),), x3: ((X3, 1),),
        y1: ((X1, -1),), y2: ((X2, -1),), y3: ((X3, -1),)}


def dvar(p, v):
    """Partial derivative in a working variable, with d rho/dX_k = -X_k rho^3."""
    r = sp.diff(p, v)
    if v in XV:
        r += sp.diff(p, rho) * (-v * rho ** 3)
    return r


def D(p, coord, chain):
    """d p / d coord (a coordinate of x or y), by the chain rule."""
    return sp.expand(sum(k * dvar(p, v) for v, k in chain[coord]))


def lap(p, coords, chain):
    return sp.expand(sum(D(D(p, c, chain), c, chain) for c in coords))


def literal(p, image=True):
    """A working-variable expression as an explicit function of x, y."""
    if image:
        Rv = (x1 - y1, x2 - y2, x3 + y3)
    else:
        Rv = (x1 - y1, x2 - y2, x3 - y3)
    sub = {XV[k]: Rv[k] for k in range(3)}
    sub[h] = y3
    sub[rho] = 1 / sp.sqrt(sum(c ** 2 for c in Rv))
    return p.subs(sub)


# ---------------------------------------------------------------- Blake 1971

def oseen():
    """J(r) in units of 1/(8 pi eta): I/r + r r^T/r^3, r = (X1, X2, X3)."""
    return sp.Matrix(3, 3, lambda i, j: delta(i, j) * rho + XV[i] * XV[j] * rho ** 3)


def blake_image():
    """Gw in units of 1/(8 pi eta) (doc/hydrodynamics.md 2.1): the bracket is
    differentiated with respect to R at fixed h."""
    P = (1, 1, -1)

    def bracket(al):
        return h * XV[al] * rho ** 3 - (delta(al, 2) * rho + XV[al] * X3 * rho ** 3)

    return sp.Matrix(3, 3, lambda al, be: sp.expand(
        -(delta(al, be) * rho + XV[al] * XV[be] * rho ** 3)
        + 2 * h * P[be] * dvar(bracket(al), XV[be])))


# ------------------------------------------------ rewriting into e, q, s form

def reduce_sphere(p):
    """Remainder of the polynomial p modulo e.e - 1, of degree <= 1 in e_z."""
    r = sp.rem(sp.Poly(p, ez), sp.Poly(ez ** 2 - (1 - ex ** 2 - ey ** 2), ez))
    return sp.expand(r.as_expr())


def scaled(p, power):
    """p = L**power * (polynomial in e, q, s) under R = L e, h = L q, rho = 1/L,
    a = L s; return that polynomial reduced with e.e = 1."""
    e = sp.expand(p.subs({X1: L * ex, X2: L * ey, X3: L * ez, h: L * q, rho: 1 / L, a: L * s})
                  / L ** power)
    assert L not in e.free_symbols, "not homogeneous of degree %d" % power
    return reduce_sphere(e)


# ----------------------------------------------------------------- kernels

def derive_uf(Gw):
    """dM^UF in units of mu0 = 1/(6 pi eta a): (3a/4) times the operator on Gw."""
    M = Gw.applyfunc(lambda g: sp.expand(g + a ** 2 / 6 * lap(g, YS, IMAGE)))
    return M.applyfunc(lambda g: sp.expand(3 * a / 4 * (g + a ** 2 / 6 * lap(g, XS, IMAGE))))


def stresslet_flow(G, chain):
    """-(S_bc d/dy_c G_ab) with S = (20/3) pi eta a^3 E, G in units of 1/(8 pi eta):
    the flow of the stresslet at y, 3-vector, velocity units (E rate x length)."""
    pref = -sp.Rational(20, 3) * sp.pi * a ** 3 / (8 * sp.pi)  # = -(5/6) a^3
    return sp.Matrix([sp.expand(pref * sum(D(G[al, be], YS[ga], chain) * EMAT[be, ga]
                                           for be in range(3) for ga in range(3)))
                      for al in range(3)])


def rot_stresslet(V, chain):
    """(1/2) curl_x (1 + a^2/10 lap_y) V: the rotation of a free bead at x (Faxen's
    second law, exact for Stokes flow: no Laplacian at the target) in the flow V of
    the stresslet at y, with the source's Faxen average."""
    W = V.applyfunc(lambda g: sp.expand(g + a ** 2 / 10 * lap(g, YS, chain)))
    return sp.Matrix([sp.expand((D(W[(k + 2) % 3], XS[(k + 1) % 3], chain)
                                 - D(W[(k + 1) % 3], XS[(k + 2) % 3], chain)) / 2)
                      for k in range(3)])


def faxen_stresslet(V, chain):
    """(1 + a^2/6 lap_x)(1 + a^2/10 lap_y) applied to the 3-vector V."""
    V = V.applyfunc(lambda g: sp.expand(g + a ** 2 / 10 * lap(g, YS, chain)))
    return V.applyfunc(lambda g: sp.expand(g + a ** 2 / 6 * lap(g, XS, chain)))


# ------------------------------------------------------------------ checks

def check_blake(Gw):
    G = literal(Gw)
    J = literal(oseen(), image=False)
    u, v = sp.symbols("u v", real=True)
    wall = (J + G).subs(x3, 0).subs({x1: y1 + u, x2: y2 + v})
    check(all(sp.simplify(c) == 0 for c in wall), "J + Gw = 0 on z = 0 (no slip, Blake 1971)")
    div_x = [sp.simplify(sum(sp.diff(G[al, be], XS[al]) for al in range(3))) for be in range(3)]
    div_y = [sp.simplify(sum(sp.diff(G[al, be], YS[be]) for be in range(3))) for al in range(3)]
    check(all(d == 0 for d in div_x), "div_x Gw = 0 (incompressible image flow)")
    check(all(d == 0 for d in div_y), "div_y Gw = 0 (isotropic strain drives no image flow)")
    f = sp.lambdify(XS + YS, G, "mpmath")
    rng = random.Random(7)
    worst = 0
    for _ in range(20):
        p = [mpmath.mpf(rng.uniform(-3, 3)), mpmath.mpf(rng.uniform(-3, 3)), mpmath.mpf(rng.uniform(0.2, 4))]
        r = [mpmath.mpf(rng.uniform(-3, 3)), mpmath.mpf(rng.uniform(-3, 3)), mpmath.mpf(rng.uniform(0.2, 4))]
        A, B = f(*(p + r)), f(*(r + p))
        worst = max(worst, max(abs(A[i, j] - B[j, i]) for i in range(3) for j in range(3)))
    check(worst < 1e-25, "Gw(x, y) = Gw(y, x)^T at 20 random points (Lorentz reciprocity), max %.1e"
          % float(worst))


def random_pair(rng):
    """Two bead centres (a = 1) with heights in [1, 6] and distance >= 2."""
    while True:
        xi = [mpmath.mpf(rng.uniform(-4, 4)), mpmath.mpf(rng.uniform(-4, 4)), mpmath.mpf(rng.uniform(1, 6))]
        xj = [mpmath.mpf(rng.uniform(-4, 4)), mpmath.mpf(rng.uniform(-4, 4)), mpmath.mpf(rng.uniform(1, 6))]
        if sum((u - v) ** 2 for u, v in zip(xi, xj)) >= 4:
            return xi, xj


def eqs_point(xi, xj, av):
    """Emission variables (e, q, s) of the pair (xi target, xj source)."""
    Rv = [xi[0] - xj[0], xi[1] - xj[1], xi[2] + xj[2]]
    R = mpmath.sqrt(sum(c * c for c in Rv))
    return [Rv[0] / R, Rv[1] / R, Rv[2] / R, xj[2] / R, av / R]


def check_chain_rule(Gw, M, V):
    """The chain-rule engine against sympy's own differentiation of the explicit
    x, y expressions (the h = y3 dependence included), at random points."""
    G = literal(Gw)
    Ml = G.applyfunc(lambda g: g + a ** 2 / 6 * sum(sp.diff(g, c, 2) for c in YS))
    Ml = Ml.applyfunc(lambda g: 3 * a / 4 * (g + a ** 2 / 6 * sum(sp.diff(g, c, 2) for c in XS)))
    pref = -sp.Rational(5, 6) * a ** 3
    Vl = sp.Matrix([pref * sum(sp.diff(G[al, be], YS[ga]) * EMAT[be, ga]
                               for be in range(3) for ga in range(3)) for al in range(3)])
    args = XS + YS + (a,) + E5
    fl = sp.lambdify(args, Ml, "mpmath"), sp.lambdify(args, Vl, "mpmath")
    fe = sp.lambdify(args, literal(M), "mpmath"), sp.lambdify(args, literal(V), "mpmath")
    rng = random.Random(5)
    worst = 0
    for _ in range(10):
        xi, xj = random_pair(rng)
        pt = xi + xj + [mpmath.mpf(rng.uniform(0.5, 1.5))] + [mpmath.mpf(rng.uniform(-1, 1)) for _ in E5]
        for lit, eng in zip(fl, fe):
            A, B = lit(*pt), eng(*pt)
            worst = max(worst, max(abs(A[i, j] - B[i, j])
                                   for i in range(A.rows) for j in range(A.cols)))
    check(worst < 1e-20, "chain rule (through R and h) = sympy's d/dx, d/dy of the explicit "
                         "Gw(x, y): dM^UF and the stresslet flow, max %.1e" % float(worst))


def ref_uf_self(hs):
    """doc/hydrodynamics.md 2.3, units of mu0; hs = z/a."""
    par = -sp.Rational(1, 16) * (9 / hs - 2 / hs ** 3 + 1 / hs ** 5)
    perp = -sp.Rational(1, 8) * (9 / hs - 4 / hs ** 3 + 1 / hs ** 5)
    return sp.diag(par, par, perp)


def ref_uf_pair(xi, xj):
    """doc/hydrodynamics.md 2.4 (f1..f5), converted to units of mu0 (x 3/4); a = 1."""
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


def check_uf(M, Mred):
    H = sp.Symbol("H", positive=True)  # centre height in units of a
    self_sub = {X1: 0, X2: 0, X3: 2 * H * a, h: H * a, rho: 1 / (2 * H * a)}
    diff = (M.subs(self_sub) - ref_uf_self(H)).applyfunc(sp.simplify)
    check(diff == sp.zeros(3, 3), "dM^UF self term (x = y) = doc/hydrodynamics.md 2.3 (symbolic)")

    fr = sp.lambdify((ex, ey, ez, q, s), sp.Matrix(3, 3, Mred), "mpmath")
    rng = random.Random(11)
    w_ref = w_rec = 0
    for _ in range(40):
        xi, xj = random_pair(rng)
        A = fr(*eqs_point(xi, xj, 1))
        B = fr(*eqs_point(xj, xi, 1))
        ref = ref_uf_pair(xi, xj)
        for i in range(3):
            for j in range(3):
                w_ref = max(w_ref, abs(A[i, j] - ref[i][j]))
                w_rec = max(w_rec, abs(A[i, j] - B[j, i]))
    check(w_ref < 1e-20, "dM^UF pair = doc/hydrodynamics.md 2.4 f1..f5 at 40 random pairs, max %.1e"
          % float(w_ref))
    check(w_rec < 1e-20, "dM^UF(x, y) = dM^UF(y, x)^T at 40 random pairs, max %.1e" % float(w_rec))


def check_stresslet_free():
    """Assertion 6: the operator of (b) on J reproduces lib/rpy_kernels.h (r >= 2a)."""
    U = faxen_stresslet(stresslet_flow(oseen(), FREE), FREE)
    ev = sp.Matrix([ex, ey, ez])
    Ee = EMAT * ev
    eEe = (ev.T * EMAT * ev)[0, 0]
    # r = L, a = L s: alpha = -8a^5/(3r^4) = -(8/3) L s^5, beta = L(-(5/2)s^3 + (20/3)s^5).
    alpha = -sp.Rational(8, 3) * s ** 5
    beta = -sp.Rational(5, 2) * s ** 3 + sp.Rational(20, 3) * s ** 5
    ok = all(sp.expand(scaled(U[k], 1) - reduce_sphere(sp.expand(alpha * Ee[k] + beta * ev[k] * eEe)))
             == 0 for k in range(3))
    check(ok, "free-space analogue: the operator on J = alpha E.r^ + beta r^(r^.E.r^) of "
              "doc/model.md 4, r >= 2a (symbolic)")


def check_emitted(V, Vred, seed, what):
    """The emitted e-q-s polynomials Vred of a strain kernel against its unreduced form V
    (working variables) at 40 random pairs and strains (30 digits)."""
    fu = sp.lambdify((X1, X2, X3, h, rho, a) + E5, V, "mpmath")
    fr = sp.lambdify((ex, ey, ez, q, s) + E5, sp.Matrix(Vred), "mpmath")
    rng = random.Random(seed)
    worst = 0
    for _ in range(40):
        xi, xj = random_pair(rng)
        Ev = [mpmath.mpf(rng.uniform(-1, 1)) for _ in range(5)]
        Rv = [xi[0] - xj[0], xi[1] - xj[1], xi[2] + xj[2]]
        A = fu(*(Rv + [xj[2], 1 / mpmath.sqrt(sum(c * c for c in Rv)), 1] + Ev))
        C = fr(*(eqs_point(xi, xj, 1) + Ev))
        worst = max(worst, max(abs(A[k] - C[k]) for k in range(3)))
    check(worst < 1e-20, "emitted e-q-s form of the %s = unreduced form, max %.1e" % (what, float(worst)))


QI = sp.Symbol("qi")


def check_pair_directions(Uxz, Urev):
    """The two-direction kernel's second half = the unit-Exz kernel evaluated for the
    reversed pair (target j, source i), at 40 random pairs (30 digits)."""
    f = sp.lambdify((ex, ey, ez, q, s), sp.Matrix(Uxz), "mpmath")
    g = sp.lambdify((ex, ey, ez, q, QI, s), sp.Matrix(Urev), "mpmath")
    rng = random.Random(23)
    worst = 0
    for _ in range(40):
        xi, xj = random_pair(rng)
        e_ij = eqs_point(xi, xj, 1)
        qi = xi[2] / mpmath.sqrt(sum(c * c for c in (xi[0] - xj[0], xi[1] - xj[1], xi[2] + xj[2])))
        A = f(*eqs_point(xj, xi, 1))
        B = g(e_ij[0], e_ij[1], e_ij[2], e_ij[3], qi, e_ij[4])
        worst = max(worst, max(abs(A[k] - B[k]) for k in range(3)))
    check(worst < 1e-20, "two-direction unit-Exz kernel: reversed half = the kernel of the reversed "
                         "pair, max %.1e" % float(worst))


def check_rot_free():
    """The rotation operator on J reproduces the free-space rotlet of a neighbour's
    stresslet, dOmega = (5/2)(a/r)^3 r^ x (E.r^) for r >= 2a (lib/rpy_kernels.h)."""
    W = rot_stresslet(stresslet_flow(oseen(), FREE), FREE)
    ev = sp.Matrix([ex, ey, ez])
    ref = ev.cross(EMAT * ev) * sp.Rational(5, 2) * s ** 3
    ok = all(sp.expand(scaled(W[k], 0) - reduce_sphere(sp.expand(ref[k]))) == 0 for k in range(3))
    check(ok, "free-space analogue: the rotation operator on J = (5/2)(a/r)^3 r^ x (E.r^), "
              "r >= 2a (symbolic)")


def check_rot_self(W, Wred):
    """Self term in shear gdot z x^: the image of a free sphere's own stresslet slows
    its spin, Omega_y/(gdot/2) = 1 - (5/16)(a/h)^3 + ... (Goldman, Cox & Brenner,
    Chem. Eng. Sci. 22, 653, 1967, far-field form; the full one-reflection form is
    printed), Omega_x = Omega_z = 0."""
    H, gd = sp.symbols("H gdot", positive=True)
    shear = {Exx: 0, Eyy: 0, Exy: 0, Eyz: 0, Exz: gd / 2}
    Ws = W.subs({X1: 0, X2: 0, X3: 2 * H * a, h: H * a, rho: 1 / (2 * H * a)}).subs(shear)
    rel = sp.expand(sp.simplify(Ws[1] / (gd / 2)))
    print("  note  stresslet self rotation in shear: dOmega_y/(gdot/2) = %s" % rel, file=sys.stderr)
    lead = sp.limit(rel * H ** 3, H, sp.oo)
    check(lead == -sp.Rational(5, 16) and sp.simplify(Ws[0]) == 0 and sp.simplify(Ws[2]) == 0,
          "stresslet self rotation in shear: leading term -(5/16)(a/h)^3 (GCB 1967), "
          "Omega_x = Omega_z = 0 (symbolic)")
    check_emitted(W, Wred, 19, "stresslet rotation image")


def check_stresslet_self(U, Ured):
    H, gd = sp.symbols("H gdot", positive=True)  # height in units of a, shear rate
    shear = {Exx: 0, Eyy: 0, Exy: 0, Eyz: 0, Exz: gd / 2}
    Us = U.subs({X1: 0, X2: 0, X3: 2 * H * a, h: H * a, rho: 1 / (2 * H * a)}).subs(shear)
    t = 1 / H
    lag = -sp.Rational(5, 16) * t ** 3 + sp.Rational(1, 4) * t ** 5 - sp.Rational(5, 48) * t ** 7
    ok = (sp.simplify(Us[0] / (gd * H * a) - lag) == 0 and sp.simplify(Us[1]) == 0
          and sp.simplify(Us[2]) == 0)
    check(ok, "stresslet self term in shear: dU_x/(gdot h) = -(5/16)(a/h)^3 + (1/4)(a/h)^5 "
              "- (5/48)(a/h)^7, dU_y = dU_z = 0 (symbolic)")
    # The emitted polynomials (dU/a) against the unreduced expression.
    check_emitted(U, Ured, 13, "stresslet image")


def check_same(A, B):
    args = (ex, ey, ez, q, s) + E5
    fa, fb = sp.lambdify(args, A, "mpmath"), sp.lambdify(args, B, "mpmath")
    rng = random.Random(17)
    worst = 0
    for _ in range(20):
        xi, xj = random_pair(rng)
        pt = eqs_point(xi, xj, 1) + [mpmath.mpf(rng.uniform(-1, 1)) for _ in E5]
        worst = max(worst, max(abs(u - v) for u, v in zip(fa(*pt), fb(*pt))))
    check(worst < 1e-20, "Horner evaluation form = emitted polynomials, max %.1e" % float(worst))


# ------------------------------------------------------------------ emission

class Printer(C99CodePrinter):
    """C99 printer: rationals as exact double quotients (folded by the compiler)."""

    def _print_Rational(self, expr):
        return "%d.0/%d.0" % (expr.p, expr.q) if expr.q != 1 else "%d.0" % expr.p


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
 * & J. F. Brady, Phys. Fluids 19, 113306, 2007; doc/hydrodynamics.md 2.1-2.6):
 *   dM^UF = (3a/4) (1 + a^2/6 lap_x)(1 + a^2/6 lap_y) Gw          [units mu0]
 *   dU    = (1 + a^2/6 lap_x)(1 + a^2/10 lap_y) [-(5/6) a^3 E_bc d/dy_c Gw_ab]
 * (Gw in units 1/(8 pi eta); the y-derivatives act through R = x - y* and h = y3).
 * Inputs: e = R/|R| with R = (xi - xj, yi - yj, zi + zj), q = z_j/|R|, s = a/|R|;
 * polynomials reduced with e.e = 1 to first degree in e_z, no pow().
 *
 * Checks made by the script before writing this file (all passed):
 *   - J + Gw = 0 on z = 0; div_x Gw = 0 and div_y Gw = 0 (symbolic);
 *   - Lorentz reciprocity Gw(x, y) = Gw(y, x)^T (random points, 30 digits);
 *   - its chain-rule derivatives = sympy's d/dx, d/dy of the explicit Gw(x, y);
 *   - dM^UF self term = doc/hydrodynamics.md 2.3 closed forms (symbolic);
 *   - dM^UF pair term = doc/hydrodynamics.md 2.4 f1..f5 and dM(x, y) = dM(y, x)^T at
 *     random pairs (30 digits, 1e-20);
 *   - the stresslet operator applied to the Oseen tensor instead of Gw gives exactly
 *     the free-space kernel of lib/rpy_kernels.h (r >= 2a) (symbolic);
 *   - stresslet self term in shear gdot z x^: dU_x/(gdot h) = -(5/16)(a/h)^3
 *     + (1/4)(a/h)^5 - (5/48)(a/h)^7 (symbolic);
 *   - the code below (Horner form in s, q, e_z, shared subexpressions) = the
 *     unreduced expressions (random points, 30 digits, 1e-20);
 *   - the unit-Exz kernel = the general one at E = Exz (symbolic); its two-direction
 *     form's reversed half = the kernel of the reversed pair (random pairs);
 *   - the rotation operator (1/2) curl_x (1 + a^2/10 lap_y) on the Oseen tensor's
 *     stresslet flow = (5/2)(a/r)^3 r^ x (E.r^) (symbolic), its self term in shear
 *     leads with -(5/16)(a/h)^3 gdot/2 (Goldman, Cox & Brenner 1967), its emitted form
 *     = the unreduced expression (random points), its unit-Exz form = the general one.
 */
#include "wall_kernels.h"

/* FIB_WK_API is empty here; lib/pair_kernels.c includes this file with it set to
 * static inline, so that its vectorised pair loops inline the kernels. */
#ifndef FIB_WK_API
#define FIB_WK_API
#endif

/* dM^UF_ij / mu0, row-major M[3*row + col], U_i = mu0 M F_j. */
FIB_WK_API void fib_wall_uf_raw(double ex, double ey, double ez, double q, double s, double M[9]) {{
{uf}
}}

/* dU_i / a (strain-rate units) from the image of bead j's stresslet in the strain
 * E = [[Exx, Exy, Exz], [Exy, Eyy, Eyz], [Exz, Eyz, -Exx - Eyy]],
 * E5 = {{Exx, Eyy, Exy, Exz, Eyz}}. */
FIB_WK_API void fib_wall_stresslet_raw(double ex, double ey, double ez, double q, double s,
                            const double E5[5], double dU[3]) {{
  const double Exx = E5[0], Eyy = E5[1], Exy = E5[2], Exz = E5[3], Eyz = E5[4];
{st}
}}

/* The same for the unit strain Exz = Ezx = 1 (every other component 0): the only
 * strain of the unidirectional flows v0_x(z), a fifth of the general kernel's
 * work.  dU[3] = dU_i / (a Exz). */
FIB_WK_API void fib_wall_stresslet_xz_raw(double ex, double ey, double ez, double q, double s, double dU[3]) {{
{stxz}
}}

/* Both directions of a pair at once, sharing the geometry: dU[0..2] = the unit-Exz
 * kernel above for target i, source j (e, q = zj/|R|, s); dU[3..5] = the same for
 * target j, source i, whose image vector is (-ex, -ey, ez) with qi = zi/|R|. */
FIB_WK_API void fib_wall_stresslet_xz2_raw(double ex, double ey, double ez, double q, double qi, double s,
                                           double dU[6]) {{
{stxz2}
}}

/* dO[3] = rotation rate of free bead i (strain-rate units) from the image of bead
 * j's stresslet in the strain E5 (layout above):
 *   dOmega = (1/2) curl_x (1 + a^2/10 lap_y) [-(5/6) a^3 E_bc d/dy_c Gw_ab]. */
FIB_WK_API void fib_wall_stresslet_rot_raw(double ex, double ey, double ez, double q, double s,
                                const double E5[5], double dO[3]) {{
  const double Exx = E5[0], Eyy = E5[1], Exy = E5[2], Exz = E5[3], Eyz = E5[4];
{rot}
}}

/* The same for the unit strain Exz = Ezx = 1: dO[3] = dOmega_i / Exz. */
FIB_WK_API void fib_wall_stresslet_rot_xz_raw(double ex, double ey, double ez, double q, double s, double dO[3]) {{
{rotxz}
}}
"""


def generate():
    print("Blake's image tensor ...", file=sys.stderr)
    Gw = blake_image()
    check_blake(Gw)

    print("dM^UF and the stresslet image ...", file=sys.stderr)
    M = derive_uf(Gw)
    V = stresslet_flow(Gw, IMAGE)
    check_chain_rule(Gw, M, V)
    Mred = [scaled(M[i, j], 0) for i in range(3) for j in range(3)]
    check_uf(M, Mred)

    check_stresslet_free()
    U = faxen_stresslet(V, IMAGE)
    # dU has units of E x length; emit dU/a = (dU/L)/s (every term has s^2 or higher).
    Ured = [reduce_sphere(sp.expand(scaled(U[k], 1) / s)) for k in range(3)]
    assert all(min(m[0] for m in sp.Poly(u, s).monoms()) >= 1 for u in Ured)
    check_stresslet_self(U, Ured)

    # Evaluation form: Horner in s, q, e_z (exact rewrite, about half the flops of
    # the expanded polynomials); the stresslet collected by strain component first.
    gens = (s, q, ez)
    Mh = [sp.horner(m, *gens) for m in Mred]
    Uh = [sp.Add(*[sp.horner(sp.Poly(u, *E5).coeff_monomial(Ec), *gens) * Ec for Ec in E5])
          for u in Ured]
    check_same(Mred + Ured, Mh + Uh)
    # The unit-Exz kernel: the Exz coefficient of each component, checked against
    # the general form at E5 = (0, 0, 0, 1, 0).
    Uxz = [sp.horner(sp.Poly(u, *E5).coeff_monomial(Exz), *gens) for u in Ured]
    unit = {Exx: 0, Eyy: 0, Exy: 0, Exz: 1, Eyz: 0}
    check(all(sp.expand(Uxz[k] - Uh[k].subs(unit)) == 0 for k in range(3)),
          "unit-Exz stresslet kernel = general kernel at E = Exz (symbolic)")

    print("rotation of a free bead by the stresslet image ...", file=sys.stderr)
    check_rot_free()
    W = rot_stresslet(V, IMAGE)
    Wred = [reduce_sphere(sp.expand(scaled(W[k], 0))) for k in range(3)]
    check_rot_self(W, Wred)
    Wh = [sp.Add(*[sp.horner(sp.Poly(w, *E5).coeff_monomial(Ec), *gens) * Ec for Ec in E5])
          for w in Wred]
    check_same(Wred, Wh)
    Wxz = [sp.horner(sp.Poly(w, *E5).coeff_monomial(Exz), *gens) for w in Wred]
    check(all(sp.expand(Wxz[k] - Wh[k].subs(unit)) == 0 for k in range(3)),
          "unit-Exz rotation kernel = general kernel at E = Exz (symbolic)")

    if failures:
        return None
    bases = (ex, ey, ez, q, s)
    uf = c_body(Mh, "M", bases)
    st = c_body(Uh, "dU", bases)
    stxz = c_body(Uxz, "dU", bases)
    # Both directions of a pair in one body (the fused pass of lib/pair_kernels.c):
    # target j, source i has the image vector (-ex, -ey, ez) and height ratio qi.
    Urev = [u.xreplace({ex: -ex, ey: -ey, q: QI}) for u in Uxz]
    check_pair_directions(Uxz, Urev)
    stxz2 = c_body(Uxz + Urev, "dU", bases + (QI,))
    rot = c_body(Wh, "dO", bases)
    rotxz = c_body(Wxz, "dO", bases)
    return HEADER.format(ver=sp.__version__, uf=uf, st=st, stxz=stxz, stxz2=stxz2, rot=rot, rotxz=rotxz)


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
