#!/usr/bin/env python3
"""Derive the tables of fibflow's `multipole` rung and emit lib/multipole_tables.c.

    python3 scripts/derive/multipole.py            # derive, check, write lib/multipole_tables.c
    python3 scripts/derive/multipole.py --check    # derive, check, compare with the committed file
    python3 scripts/derive/multipole.py --out F    # derive, check, write F (tests/test_multipole_tables.py)

A developer tool only: the generated C is committed and the build never runs this script.
Runtime about a minute (numpy).

The method (doc/hydrodynamics.md section 7) is the induced-force multipole method of
Cichocki, Felderhof, Hinsen, Wajnryb & Blawzdziewicz, J. Chem. Phys. 100, 3780 (1994),
written as a Galerkin method on the sphere surfaces:

  * the force density each sphere exerts on the fluid is f(n) = sum_k c_k phi_k(n) per unit
    solid angle, with phi_k the real vector spherical harmonics of total angular momentum
    1 <= l <= L (three kinds for each l, m):
        t = 0: n Y_lm,   t = 1: (grad Y_lm - l n Y_lm)/sqrt(l(l+1)),
        t = 2: n x grad Y_lm / sqrt(l(l+1)),
    Y_lm the orthonormal real spherical harmonics written as harmonic polynomials (so grad Y
    is their Cartesian gradient), each phi_k orthonormal on the unit sphere.  These span the
    3 L (L + 2) induced multipoles of order l <= L of the paper (l = 1: force, torque and the
    degenerate quadrupole; l = 2 adds the stresslet ...); the l = 0 density n (a uniform
    pressure) drives no flow and is left out;
  * the no-slip condition u(x) = U + Omega x a n on the surface of every sphere is projected
    on the same phi_k (Galerkin), so the system matrix is symmetric positive definite:
        B_(ik),(jk') = int int phi_k(n) . G(R_i - R_j + a (n - n')) . phi_k'(n') dn dn'
    with G the Oseen tensor; the self blocks (i = j) are the single-layer operator of one
    sphere.

Why the pair blocks are finite sums: G is biharmonic, so the Taylor series of
G(d + a (n - n')) in n, n', integrated against harmonics of degree <= L + 1 in each, stops at
total degree 2 L + 4 (higher terms carry lap^2 G = 0); with d = r z^ the block is
        B(r) = (1 / (8 pi eta a)) sum_{N=0}^{2L+4} (a/r)^(N+1) C^(N),
        C^(N)_kk' = sum_{|alpha|+|beta|=N} binom(alpha+beta, alpha) (-1)^|beta|
                      M_k,a[alpha] T_ab[alpha+beta] M_k',b[beta],
M_k,a[alpha] = int phi_k,a n^alpha dn the moments (exact monomial integrals) and T[gamma]
the Taylor coefficients of G(z^ + h) in units of 1/(8 pi eta).  The runtime rotates C(r)
to the pair axis (real Wigner matrices by quadrature, lib/mobility_multipole.c).
The self block follows from the same series about a point of the surface (the single
layer is continuous across it), integrated by Gauss quadrature exact for its degree.

Checks (the script exits non-zero and writes nothing if one fails):
  1. the basis is orthonormal (1e-13);
  2. one sphere: the Stokes drag 6 pi eta a and rotational drag 8 pi eta a^3 from the self
     block (1e-13); the toroidal self eigenvalues a / ((2l + 1) eta) (Lamb's solution); the
     self block symmetric to rounding (1e-12; it is stored symmetrised);
  3. the Taylor series of G stops: C^(N) = 0 for N = 2L+5, 2L+6 up to rounding (their
     contribution at contact, (a/r)^(N+1) = 2^-(N+1), below 1e-13 of max |C|);
  4. the pair series against a direct quadrature of the double surface integral for spheres
     far apart (r = 8a: 1e-10);
  5. order L = 1, two spheres: the cross mobility equals RPY's exactly (1e-13), the self
     mobility differs by -(1/5)(a/r)^6 (along the axis) and -(1/20)(a/r)^6 (across).
"""
import argparse
import math
import os
import sys

import numpy as np

LMAX = 5                 # highest multipole order tabulated (HYDROLIB stops at l_max = 3, L = 4)
PMAX = LMAX + 1          # polynomial degree of the basis
NMAX = 2 * LMAX + 4      # last nonzero order of the pair series
HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "..", "lib", "multipole_tables.c")


# ---------- polynomials in (x, y, z) as {(i, j, k): coefficient} ----------
def padd(p, q, s=1.0):
    r = dict(p)
    for e, c in q.items():
        r[e] = r.get(e, 0.0) + s * c
    return {e: c for e, c in r.items() if c != 0.0}


def pmul(p, q, cap=None):
    r = {}
    for e1, c1 in p.items():
        for e2, c2 in q.items():
            e = (e1[0] + e2[0], e1[1] + e2[1], e1[2] + e2[2])
            if cap is not None and sum(e) > cap:
                continue
            r[e] = r.get(e, 0.0) + c1 * c2
    return r


def pscale(p, s):
    return {e: s * c for e, c in p.items()}


def pderiv(p, axis):
    r = {}
    for e, c in p.items():
        if e[axis] == 0:
            continue
        f = list(e)
        f[axis] -= 1
        r[tuple(f)] = r.get(tuple(f), 0.0) + c * e[axis]
    return r


def peval(p, X):
    """p at points X[:, 3]."""
    out = np.zeros(len(X))
    for (i, j, k), c in p.items():
        out += c * X[:, 0] ** i * X[:, 1] ** j * X[:, 2] ** k
    return out


def sphere_monomial(e):
    """int over the unit sphere of x^i y^j z^k (exact: Folland, Amer. Math. Monthly 108, 446)."""
    if any(v % 2 for v in e):
        return 0.0
    b = [(v + 1) / 2.0 for v in e]
    return 2.0 * math.exp(sum(math.lgamma(v) for v in b) - math.lgamma(sum(b)))


def pint(p):
    return sum(c * sphere_monomial(e) for e, c in p.items())


X_ = {(1, 0, 0): 1.0}
Y_ = {(0, 1, 0): 1.0}
Z_ = {(0, 0, 1): 1.0}
NVEC = [X_, Y_, Z_]
R2 = {(2, 0, 0): 1.0, (0, 2, 0): 1.0, (0, 0, 2): 1.0}


def ppow(p, k):
    r = {(0, 0, 0): 1.0}
    for _ in range(k):
        r = pmul(r, p)
    return r


# ---------- real spherical harmonics as harmonic polynomials ----------
def real_sh(l):
    """[Y_l,-l .. Y_l,l]: sin-type for m < 0, cos-type for m > 0, orthonormal on the sphere."""
    from numpy.polynomial import legendre as L_, polynomial as P_
    out = []
    for m in range(-l, l + 1):
        am = abs(m)
        # r^(l-m) P_l^(m)(z/r): the m-th derivative of Legendre's P_l, homogenised with r^2
        dp = P_.Polynomial(L_.leg2poly([0] * l + [1])).deriv(am).coef if l >= am else [0]
        q = {}
        for k, c in enumerate(dp):
            if abs(c) < 1e-300 or (l - am - k) % 2:
                continue
            q = padd(q, pmul(ppow(Z_, k), ppow(R2, (l - am - k) // 2)), c)
        # Re / Im of (x + i y)^|m|
        re, im = {}, {}
        for j in range(am + 1):
            c = math.comb(am, j)
            term = {(am - j, j, 0): float(c)}
            ph = j % 4            # i^j
            if ph == 0:
                re = padd(re, term)
            elif ph == 1:
                im = padd(im, term)
            elif ph == 2:
                re = padd(re, term, -1.0)
            else:
                im = padd(im, term, -1.0)
        p = pmul(q, im if m < 0 else re)
        nrm = math.sqrt(pint(pmul(p, p)))
        out.append(pscale(p, 1.0 / nrm))
    return out


def basis(Lmax):
    """The vector basis phi_k, k ordered by (l, t, m): list of (l, t, m, [px, py, pz])."""
    B = []
    for l in range(1, Lmax + 1):
        Ys = real_sh(l)
        for t in range(3):
            for m, Y in zip(range(-l, l + 1), Ys):
                g = [pderiv(Y, a) for a in range(3)]
                if t == 0:
                    v = [pmul(NVEC[a], Y) for a in range(3)]
                elif t == 1:
                    s = 1.0 / math.sqrt(l * (l + 1))
                    v = [pscale(padd(g[a], pmul(NVEC[a], Y), -float(l)), s) for a in range(3)]
                else:
                    s = 1.0 / math.sqrt(l * (l + 1))
                    v = [pscale(padd(pmul(NVEC[(a + 1) % 3], g[(a + 2) % 3]),
                                     pmul(NVEC[(a + 2) % 3], g[(a + 1) % 3]), -1.0), s)
                         for a in range(3)]
                B.append((l, t, m, v))
    return B


def multi_indices(deg):
    return [(i, j, deg - i - j) for i in range(deg + 1) for j in range(deg + 1 - i)]


# ---------- Taylor coefficients of the Oseen tensor (units 1/(8 pi eta)) ----------
def oseen_taylor(x0, cap):
    """T[a][b] = {gamma: coefficient arrays over the points x0[:, 3] (|x0| = 1)} of
    G_ab(x0 + h) = delta_ab/|x| + x_a x_b/|x|^3 as a polynomial in h to total degree cap."""
    npt = len(x0)
    one = {(0, 0, 0): np.ones(npt)}

    def mul(p, q):
        r = {}
        for e1, c1 in p.items():
            for e2, c2 in q.items():
                e = (e1[0] + e2[0], e1[1] + e2[1], e1[2] + e2[2])
                if sum(e) > cap:
                    continue
                r[e] = r.get(e, 0.0) + c1 * c2
        return r

    def add(p, q, s=1.0):
        r = dict(p)
        for e, c in q.items():
            r[e] = r.get(e, 0.0) + s * c
        return r

    s = {(1, 0, 0): 2 * x0[:, 0], (0, 1, 0): 2 * x0[:, 1], (0, 0, 1): 2 * x0[:, 2],
         (2, 0, 0): np.ones(npt), (0, 2, 0): np.ones(npt), (0, 0, 2): np.ones(npt)}
    P1, P3, sk = dict(one), dict(one), dict(one)
    c1 = c3 = 1.0
    for k in range(1, cap + 1):
        sk = mul(sk, s)
        c1 *= (-0.5 - (k - 1)) / k
        c3 *= (-1.5 - (k - 1)) / k
        P1 = add(P1, {e: c1 * v for e, v in sk.items()})
        P3 = add(P3, {e: c3 * v for e, v in sk.items()})
    xh = [{(0, 0, 0): x0[:, a], tuple(1 if q == a else 0 for q in range(3)): np.ones(npt)}
          for a in range(3)]
    T = [[None] * 3 for _ in range(3)]
    for a in range(3):
        for b in range(3):
            t = mul(mul(xh[a], xh[b]), P3)
            if a == b:
                t = add(t, P1)
            T[a][b] = t
    return T


def moments(Bas, deg):
    """M[k, a, alpha] for |alpha| <= deg, monomial list mono."""
    mono = [e for d in range(deg + 1) for e in multi_indices(d)]
    M = np.zeros((len(Bas), 3, len(mono)))
    for k, (_, _, _, v) in enumerate(Bas):
        for a in range(3):
            for q, e in enumerate(mono):
                M[k, a, q] = pint(pmul(v[a], {e: 1.0}))
    return M, mono


def binom_mi(g, a):
    return math.comb(g[0], a[0]) * math.comb(g[1], a[1]) * math.comb(g[2], a[2])


def pair_series(Bas, M, mono, Nmax):
    """C[N] (nb x nb) for N = 0 .. Nmax (pair axis z^, R_i - R_j = r z^)."""
    T = oseen_taylor(np.array([[0.0, 0.0, 1.0]]), Nmax)
    idx = {e: q for q, e in enumerate(mono)}
    nb = len(Bas)
    C = np.zeros((Nmax + 1, nb, nb))
    degmax = max(sum(e) for e in mono)
    for A in range(degmax + 1):
        ea = multi_indices(A)
        for Bd in range(degmax + 1):
            if A + Bd > Nmax:
                continue
            eb = multi_indices(Bd)
            K = np.zeros((3 * len(ea), 3 * len(eb)))
            for i, al in enumerate(ea):
                for j, be in enumerate(eb):
                    g = (al[0] + be[0], al[1] + be[1], al[2] + be[2])
                    f = binom_mi(g, al) * (-1.0) ** Bd
                    for a in range(3):
                        for b in range(3):
                            c = T[a][b].get(g)
                            if c is not None:
                                K[3 * i + a, 3 * j + b] = f * c[0]
            MA = np.concatenate([M[:, :, idx[e]] for e in ea], axis=1)  # nb x 3|ea| (alpha-major)
            MB = np.concatenate([M[:, :, idx[e]] for e in eb], axis=1)
            C[A + Bd] += MA @ K @ MB.T
    return C


def gauss_sphere(nt, nphi):
    z, w = np.polynomial.legendre.leggauss(nt)
    ph = 2 * np.pi * np.arange(nphi) / nphi
    Z, P = np.meshgrid(z, ph, indexing="ij")
    W = np.outer(w, np.full(nphi, 2 * np.pi / nphi))
    st = np.sqrt(1 - Z ** 2)
    X = np.stack([st * np.cos(P), st * np.sin(P), Z], axis=-1).reshape(-1, 3)
    return X, W.reshape(-1)


def self_block(Bas, M, mono):
    """S_kk' = int phi_k(n) . u_k'(n) dn, u_k' the single-layer flow of phi_k' (a = 1)."""
    cap = max(sum(e) for e in mono)
    X, W = gauss_sphere(PMAX + cap + 6, 2 * (PMAX + cap) + 12)
    T = oseen_taylor(X, cap)
    nb = len(Bas)
    U = np.zeros((nb, 3, len(X)))     # u_k'(x_q)
    for q, e in enumerate(mono):
        sg = (-1.0) ** sum(e)
        for a in range(3):
            for b in range(3):
                c = T[a][b].get(e)
                if c is None:
                    continue
                U[:, a, :] += sg * np.outer(M[:, b, q], c)
    Phi = np.array([[peval(v[a], X) for a in range(3)] for (_, _, _, v) in Bas])
    return sum((Phi[:, a, :] * W) @ U[:, a, :].T for a in range(3)), (X, W, Phi)


def rigid_map(M, mono):
    """K[k, 6]: projections of the unit translations U_x..U_z and rotations Om_x..Om_z (a = 1)."""
    idx = {e: q for q, e in enumerate(mono)}
    K = np.zeros((M.shape[0], 6))
    for b in range(3):
        K[:, b] = M[:, b, idx[(0, 0, 0)]]
    eps = np.zeros((3, 3, 3))
    for a, b, c in [(0, 1, 2), (1, 2, 0), (2, 0, 1)]:
        eps[a, b, c], eps[a, c, b] = 1, -1
    for c in range(3):
        for b in range(3):
            for d in range(3):
                if eps[b, c, d] != 0:
                    e = tuple(1 if q == d else 0 for q in range(3))
                    K[:, 3 + c] += eps[b, c, d] * M[:, b, idx[e]]
    return K


def direct_pair(Bas, r, nt=24):
    """The pair block at d = r z^ by brute-force quadrature of the double integral (a = 1)."""
    X, W = gauss_sphere(nt, 2 * nt)
    Phi = np.array([[peval(v[a], X) for a in range(3)] for (_, _, _, v) in Bas])
    D = np.array([0, 0, r])[None, None, :] + X[:, None, :] - X[None, :, :]
    rr = np.linalg.norm(D, axis=-1)
    nb = len(Bas)
    out = np.zeros((nb, nb))
    for a in range(3):
        for b in range(3):
            G = (a == b) / rr + D[..., a] * D[..., b] / rr ** 3
            out += (Phi[:, a, :] * W) @ G @ (Phi[:, b, :] * W).T
    return out


def two_sphere_mobility(C, S, K, r, nb):
    """6x6-per-sphere mobility (units 8 pi eta = 1, a = 1) of two spheres at d = r z^."""
    Bp = sum(C[N] / r ** (N + 1) for N in range(C.shape[0]))
    Bm = np.block([[S, Bp], [Bp.T, S]])
    KK = np.zeros((2 * nb, 12))
    KK[:nb, :6] = K
    KK[nb:, 6:] = K
    R = KK.T @ np.linalg.solve(Bm, KK)
    return np.linalg.inv(R)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--out", default=OUT, help="where to write the C tables (default lib/multipole_tables.c)")
    args = ap.parse_args()
    fail = []

    Bas = basis(LMAX)
    nb = len(Bas)
    assert nb == 3 * LMAX * (LMAX + 2)
    # 1. orthonormality
    G = np.array([[sum(pint(pmul(u[a], v[a])) for a in range(3)) for (_, _, _, v) in Bas]
                  for (_, _, _, u) in Bas])
    e1 = np.abs(G - np.eye(nb)).max()
    print(f"1. orthonormality: max |G - I| = {e1:.2e}")
    if e1 > 1e-13:
        fail.append("orthonormality")

    M, mono = moments(Bas, PMAX + 2)
    S, _ = self_block(Bas, M, mono)
    K = rigid_map(M, mono)
    # 2. one sphere: R = K^T S^-1 K = diag(6 pi eta, 8 pi eta) in units 8 pi eta = 1
    R1 = K.T @ np.linalg.solve(S, K)
    e2 = np.abs(R1 - np.diag([0.75] * 3 + [1.0] * 3)).max()
    tor = [S[k, k] for k, (l, t, m, _) in enumerate(Bas) if t == 2 and m == 0]
    e2t = max(abs(tor[l - 1] - 8 * math.pi / (2 * l + 1)) for l in range(1, LMAX + 1))
    asym = np.abs(S - S.T).max()
    print(f"2. one sphere: drag error {e2:.2e}, toroidal eigenvalues error {e2t:.2e}, "
          f"self block asymmetry {asym:.2e}")
    if e2 > 1e-13 or e2t > 1e-13 or asym > 1e-12:
        fail.append("one sphere")

    C = pair_series(Bas, M, mono, NMAX + 2)
    cmax = np.abs(C).max()
    # the terms past 2L + 4 vanish up to rounding, which grows with the order (the Taylor
    # coefficients of G of degree 2L + 6 cancel in the contraction): weighted by their factor
    # (a/r)^(N+1) at contact, r = 2a, they must not reach 1e-13 of the largest entry
    tail = max(np.abs(C[N]).max() * 2.0 ** -(N + 1) for N in (NMAX + 1, NMAX + 2)) / cmax
    print(f"3. series tail max |C^(N)| 2^-(N+1) / max|C|, N = 2L+5, 2L+6: {tail:.2e} "
          f"(unweighted {np.abs(C[NMAX + 1:]).max() / cmax:.1e})")
    if tail > 1e-13:
        fail.append("series tail")
    C = C[:NMAX + 1]
    # selection rule: along the pair axis the block commutes with rotations about z, so it
    # couples only |m| = |m'|; those entries vanish exactly (here they are rounding, 1e-10 of
    # max |C| at the highest orders), the rest below 1e-14 of max |C| are rounding too
    am = np.array([abs(m) for (_, _, m, _) in Bas])
    forbidden = am[:, None] != am[None, :]
    noise = np.abs(C[:, forbidden]).max() / cmax
    print(f"   selection rule |m| = |m'|: largest forbidden entry {noise:.1e} of max |C|")
    if noise > 1e-9:
        fail.append("selection rule")
    C[:, forbidden] = 0.0
    C[np.abs(C) < 1e-14 * cmax] = 0.0

    r = 8.0
    Bs = sum(C[N] / r ** (N + 1) for N in range(NMAX + 1))
    Bd = direct_pair(Bas, r)
    e4 = np.abs(Bs - Bd).max() / np.abs(Bd).max()
    print(f"4. pair series vs direct quadrature at r = 8a: {e4:.2e}")
    if e4 > 1e-10:
        fail.append("pair quadrature")

    # 5. order 1 against RPY (x12a = 3/(2s) - 1/s^3, y12a = 3/(4s) + 1/(2s^3) in 6 pi eta a):
    # the cross terms agree exactly, the self terms differ by the degenerate quadrupole's
    # reflection, -1/(5 s^6) along the axis and -1/(20 s^6) across it.
    n1 = 9
    ecross, eself = 0.0, 0.0
    for s in (2.1, 3.0, 5.0, 10.0, 20.0):
        Mu = two_sphere_mobility(C[:, :n1, :n1], S[:n1, :n1], K[:n1], s, n1) * 0.75
        ecross = max(ecross, abs(Mu[2, 8] - (1.5 / s - 1 / s ** 3)),
                     abs(Mu[0, 6] - (0.75 / s + 0.5 / s ** 3)))
        if s >= 10.0:
            eself = max(eself, abs((Mu[2, 2] - 1) * s ** 6 + 0.2), abs((Mu[0, 0] - 1) * s ** 6 + 0.05))
    print(f"5. L = 1 vs RPY: cross terms {ecross:.2e}; self terms + (1/5, 1/20)/s^6 at s >= 10: "
          f"{eself:.2e} (of order 1/s^2)")
    if ecross > 1e-13 or eself > 5e-3:
        fail.append("RPY limit")
    if fail:
        print("FAILED:", ", ".join(fail))
        return 1

    text = emit(Bas, C, S, M, mono)
    if args.check:
        with open(OUT) as f:
            same = f.read() == text
        print("lib/multipole_tables.c", "is current" if same else "DIFFERS")
        return 0 if same else 1
    with open(args.out, "w") as f:
        f.write(text)
    print("wrote", os.path.relpath(args.out))
    return 0


def emit(Bas, C, S, M, mono):
    nb = len(Bas)
    out = []
    w = out.append
    w("/* multipole_tables.c -- GENERATED by scripts/derive/multipole.py; do not edit.\n"
      " * Tables of the multipole rung (lib/multipole.h, doc/hydrodynamics.md 7). */\n")
    w('#include "multipole.h"\n\n')
    # spherical harmonics as polynomials
    terms = []
    start = [0]
    for l in range(0, LMAX + 1):
        for Y in real_sh(l) if l > 0 else [{(0, 0, 0): 1.0 / math.sqrt(4 * math.pi)}]:
            for e, c in sorted(Y.items()):
                if abs(c) > 1e-15:
                    terms.append((e, c))
            start.append(len(terms))
    w(f"const int fib_mp_sh_start[{len(start)}] = {{" + ", ".join(map(str, start)) + "};\n")
    w(f"const fib_mp_mono fib_mp_sh_terms[{len(terms)}] = {{\n")
    for e, c in terms:
        w(f"  {{{{{e[0]}, {e[1]}, {e[2]}}}, {float(c)!r}}},\n")
    w("};\n\n")
    # pair series, sparse: entries (k, k', N, c) sorted by k, k', N
    ent = [(k, j, N, C[N, k, j]) for k in range(nb) for j in range(nb)
           for N in range(C.shape[0]) if C[N, k, j] != 0.0]
    w(f"const fib_mp_entry fib_mp_pair[{len(ent)}] = {{\n")
    for k, j, N, c in ent:
        w(f"  {{{k}, {j}, {N}, {float(c)!r}}},\n")
    w("};\n")
    w(f"const int fib_mp_pair_n = {len(ent)};\n\n")
    Sm = 0.5 * (S + S.T)      # symmetric to rounding (check 2); stored exactly symmetric
    Sm[np.abs(Sm) < 1e-14 * np.abs(Sm).max()] = 0.0
    ents = [(k, j, 0, Sm[k, j]) for k in range(nb) for j in range(nb) if Sm[k, j] != 0.0]
    w(f"const fib_mp_entry fib_mp_self[{len(ents)}] = {{\n")
    for k, j, N, c in ents:
        w(f"  {{{k}, {j}, 0, {float(c)!r}}},\n")
    w("};\n")
    w(f"const int fib_mp_self_n = {len(ents)};\n\n")
    # moments of degree <= 2
    m2 = [e for e in mono if sum(e) <= 2]
    w(f"const unsigned char fib_mp_moment_exp[{len(m2)}][3] = {{"
      + ", ".join("{%d, %d, %d}" % e for e in m2) + "};\n")
    w(f"const double fib_mp_moment[{nb}][3][{len(m2)}] = {{\n")
    for k in range(nb):
        rows = []
        for a in range(3):
            rows.append("{" + ", ".join(repr(float(M[k, a, mono.index(e)])) for e in m2) + "}")
        w("  {" + ", ".join(rows) + "},\n")
    w("};\n")
    return "".join(out)


if __name__ == "__main__":
    sys.exit(main())
