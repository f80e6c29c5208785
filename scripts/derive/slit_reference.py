#!/usr/bin/env python3
"""Reference values of the exact slit (two no-slip walls) translational mobility at RPY level.

    python3 scripts/derive/slit_reference.py --check    # run the oracles, exit 1 on a failure
    python3 scripts/derive/slit_reference.py --write    # the oracles, then tests/data/slit_reference.txt
    python3 scripts/derive/slit_reference.py --self H Z # one bead: mu_par/mu0, mu_perp/mu0

A developer tool only (numpy, scipy, mpmath): the fixtures it writes are committed, the C build
and the C tests never run it; tests/test_slit_reference.py re-evaluates a few entries with it.

Units are fibflow's (doc/model.md 1): bead radius a = 1/2, eta = 1/pi, mu0 = 1/(6 pi eta a) = 1/3;
walls at z = 0 and z = H (the scene's channel.h).

Method (Liron & Mochon, J. Eng. Math. 10, 287, 1976, the point force between two plane walls by a
Fourier transform parallel to them; Swan & Brady, Phys. Fluids 22, 103301, 2010, the RPY level
with Faxen operators; doc/hydrodynamics.md 3.2).  The slit Green's function is the free Stokeslet
plus a reflected field that is regular in the slit.  For an in-plane wavevector k (magnitude k,
direction e; t = z x e) the reflected field solves the homogeneous Stokes equations in z:
  - the transverse velocity v_t (along t) obeys (d_z^2 - k^2) v = 0: v = A e^{-kz} + B e^{-k(H-z)};
  - the poloidal part follows from w = u_z with (d_z^2 - k^2)^2 w = 0 and u_e = (i/k) w'
    (continuity): w = A e^{-kz} + B kz e^{-kz} + C e^{-k(H-z)} + D k(H-z) e^{-k(H-z)},
and cancels the free Stokeslet on both walls (u = 0 there: w = 0 and w' = 0).  The free
Stokeslet's 2D transform (from (I - qq/q^2)/(eta q^2) integrated over q_z), s = z - z0, d = |s|:
    T = e^{-kd}/(2 eta k),  L = (1 - kd) e^{-kd}/(4 eta k),  Z = (1 + kd) e^{-kd}/(4 eta k),
    G_ez = G_ze = i X,  X = -s e^{-kd}/(4 eta)
(T transverse, L along e, Z along z).  Finite size at RPY level: the Faxen operator
1 + (a^2/6) lap at the source (on the wall data, lap = d_z0^2 - k^2) and at the target (on the
reflected field, lap = d_z^2 - k^2).  Back to real space with the Hankel transforms, rho the
in-plane separation target - source, rho^ its direction:
    M_ab = 1/(2 pi) int k dk [ (T+L)/2 J0 delta_ab - (L-T) J2 (rho^_a rho^_b - delta_ab/2) ]
    M_az = -1/(2 pi) int k X J1 dk rho^_a,   M_za = -1/(2 pi) int k Y J1 dk rho^_a,
    M_zz =  1/(2 pi) int k Z J0 dk
(Y the ze coupling of the reflected field).  Only the reflected part is transformed: it decays
like e^{-k c}, c = min(z + z0, 2H - z - z0), and it is smooth at k = 0, where it cancels the free
part's 1/k (the kH -> 0 cancellation: the condition number of the 4 x 4 boundary system grows like 0.024 (kH)^-3).  The
free part is added in real space: mu0 I for the self block, the RPY tensor for a pair.

Quadrature: Gauss-Legendre panels (NODES per panel) on [0, K_MAX/c], the panel width at most
1/c, 1/H and pi/rho (the oscillation of J(k rho)); the integrand beyond K_MAX/c is below 1e-20 of
its scale (e^{-60} k^4).  Panels with kH < KH_MP are solved in mpmath at MP_DPS digits (the
cancellation), the rest in float64.  Estimated accuracy: the difference to a run with twice the
nodes per panel and 1.5 K_MAX, printed by --check (<= 1e-12 relative on the self terms).

Oracles run by --check (each prints its agreement; any failure exits 1):
  1. the self mobilities of the issue-16 table (h = 3, 6, 10 d; z = a, 2a, H/4, H/2), 1e-6;
  1b. doc/hydrodynamics.md 3.3's exact two-wall column (h = 50 d, z = 0.55 ... 25 d), 1e-7;
  2. Faxen's midplane series without its a^4 term, with the RPY-level odd coefficients 1.00412,
     0.41796, 0.16916 (doc/hydrodynamics.md 3.2), h = 6 d: 0.834560 (2e-6, the coefficients'
     rounding); the full series (0.834742) exceeds it by its 0.21 (a/l)^4;
  3. one wall (the same code with the bottom wall's reflection alone, H -> infinity) against
     Blake's image at RPY level, i.e. fibflow's rpy-wall1 (`fibflow mobility`, walls = 1),
     self and pair blocks, 1e-9 relative to mu0 (skipped, and said so, without build/release/fibflow);
  4. the sum of the two single-wall reflections (bottom, top) against fibflow's rpy-wall2, the
     superposition, 1e-9 (same condition);
  5. the pair far field at rho = 6H against Hele-Shaw's
     M_ab = 3 w_i w_j (2 rho^_a rho^_b - delta_ab)/(2 pi eta H^3 rho^2), w = z(H - z) - a^2/3,
     1e-6 relative (the slit's evanescent modes decay like e^{-pi rho/H});
  6. reciprocity M_ij = M_ji^T and the mirror z -> H - z (P M P, P = diag(1, 1, -1)), 1e-12;
  7. a convergence estimate (nodes doubled, K_MAX 1.5 times) on the self terms, 1e-11;
  8. the stresslet coupling: a free force-free bead's lag dU_x/(gdot a) in simple shear, one wall
     against the closed form of scripts/derive/wall_kernels.py (8.), 1e-12, and the slit against
     issue 16's -0.042834 (h = 3 d, z = 2a), -0.037296 (5 d, 2.5a), -0.010401 (10 d, 5a), 0 on
     the midplane (6 d), 1e-6.
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile

import mpmath as mp
import numpy as np
from scipy import special

ETA = 1.0 / math.pi
A = 0.5
MU0 = 1.0 / (6.0 * math.pi * ETA * A)
FA = A * A / 6.0  # the Faxen coefficient a^2/6

NODES = 16    # Gauss-Legendre nodes per panel
K_MAX = 60.0  # in units of 1/c: e^{-60} (60)^4 ~ 1e-19
KH_MP = 3.0   # below this kH the boundary system is solved in mpmath
MP_DPS = 34

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OUT = os.path.join(ROOT, "tests", "data", "slit_reference.txt")


# ---- the wall data: the free Stokeslet (Faxen at the source) on a wall --------------------

def wall_data(k, s, ex, src=(FA, 0)):
    """The free field (with the source's Faxen operator) at a wall at offset s = z_wall - z0 from
    the source, wavenumber k: (T, L, Z, X).  ex is numpy or mpmath (exp).  src = (f, n): the
    source's Faxen coefficient (a^2/6 for a force, a^2/10 for a stresslet) and n = 1 for the
    derivative in the source height z0 (= -d/ds; the force dipole of a stresslet)."""
    fs, deriv = src
    d = abs(s)
    E = ex.exp(-k * d)
    sg = 1 if s > 0 else -1
    if deriv == 0:
        T = E / (2 * ETA * k)
        # (d_s^2 - k^2) of L, Z, X: k e^{-kd}/(2 eta) times 1, -1, sgn s (the transform of lap G)
        L = (1 - k * d) * E / (4 * ETA * k) + fs * k * E / (2 * ETA)
        Z = (1 + k * d) * E / (4 * ETA * k) - fs * k * E / (2 * ETA)
        X = -s * E / (4 * ETA) + fs * k * sg * E / (2 * ETA)
        return T, L, Z, X
    # d/dz0 = -d/ds of the above
    T = sg * E / (2 * ETA)
    L = sg * (2 - k * d) * E / (4 * ETA) + sg * fs * k * k * E / (2 * ETA)
    Z = sg * k * d * E / (4 * ETA) - sg * fs * k * k * E / (2 * ETA)
    X = (1 - k * d) * E / (4 * ETA) + fs * k * k * E / (2 * ETA)
    return T, L, Z, X


def basis(k, z, H, ex):
    """The poloidal basis phi_1..4 at z and its derivatives d^n/dz^n / k^n, n = 0..3:
    phi = e^{-kz}, kz e^{-kz}, e^{-k(H-z)}, k(H-z) e^{-k(H-z)}."""
    q, p = k * z, k * (H - z)
    e1, e3 = ex.exp(-q), ex.exp(-p)
    return [
        [e1, q * e1, e3, p * e3],
        [-e1, (1 - q) * e1, e3, -(1 - p) * e3],
        [e1, (q - 2) * e1, e3, (p - 2) * e3],
        [-e1, (3 - q) * e1, e3, -(3 - p) * e3],
    ]


def target(c, B, k):
    """Reflected (w, w'/k) with the target's Faxen operator, from coefficients c and basis B."""
    w = sum(ci * bi for ci, bi in zip(c, B[0]))
    w1 = sum(ci * bi for ci, bi in zip(c, B[1]))
    w2 = sum(ci * bi for ci, bi in zip(c, B[2]))
    w3 = sum(ci * bi for ci, bi in zip(c, B[3]))
    k2 = FA * k * k
    return w + k2 * (w2 - w), w1 + k2 * (w3 - w1)


def bc_rows(k, H, ex):
    """Rows w(0), w'(0)/k, w(H), w'(H)/k of the basis."""
    b0, bH = basis(k, 0 * k, H, ex), basis(k, H + 0 * k, H, ex)
    return [b0[0], b0[1], bH[0], bH[1]]


def _poloidal_rhs(k, H, z0, ex, src):
    """Right-hand sides (w, w'/k at z = 0, H) cancelling the free field: z force, e force."""
    Tb, Lb, Zb, Xb = wall_data(k, -z0, ex, src)
    Tt, Lt, Zt, Xt = wall_data(k, H - z0, ex, src)
    rz = [-Zb, -Xb, -Zt, -Xt]  # z force: w = -Z, w' = -k X  (u_e = (i/k) w' = -i X)
    re = [-Xb, Lb, -Xt, Lt]    # e force, w = i omega: omega = -X, omega' = k L
    return (Tb, Tt), rz, re


def scalars_mp(k, H, z, z0, walls, src):
    """(T, L, X, Y, Z) of the reflected field at one k, in mpmath (the small-kH panels)."""
    k, H, z, z0 = mp.mpf(k), mp.mpf(H), mp.mpf(z), mp.mpf(z0)
    (Tb, Tt), rz, re = _poloidal_rhs(k, H, z0, mp, src)
    B = basis(k, z, H, mp)
    eb, et = mp.exp(-k * z), mp.exp(-k * (H - z))
    if walls == "slit":
        E = mp.exp(-k * H)
        al, be = mp.lu_solve(mp.matrix([[1, E], [E, 1]]), mp.matrix([-Tb, -Tt]))
        Mx = mp.matrix(bc_rows(k, H, mp))
        cz = list(mp.lu_solve(Mx, mp.matrix(rz)))
        ce = list(mp.lu_solve(Mx, mp.matrix(re)))
    else:
        al, be, cz, ce = _one_wall(walls, (Tb, Tt), rz, re)
    T = al * eb + be * et
    Zr, Xr = target(cz, B, k)
    Yr, Lr = target(ce, B, k)
    return [float(T), float(-Lr), float(Xr), float(Yr), float(Zr)]


def _one_wall(walls, Tw, rz, re):
    """Coefficients of one wall's reflection alone (closed form: the 2 x 2 systems are triangular).
    bottom: w = A phi1 + B phi2 with w(0) = A, w'(0)/k = B - A; top: w = C phi3 + D phi4 with
    w(H) = C, w'(H)/k = C - D."""
    if walls == "bottom":
        return -Tw[0], 0, [rz[0], rz[1] + rz[0], 0, 0], [re[0], re[1] + re[0], 0, 0]
    return 0, -Tw[1], [0, 0, rz[2], rz[2] - rz[3]], [0, 0, re[2], re[2] - re[3]]


def scalars_np(k, H, z, z0, walls, src):
    """The same for an array k (kH >= KH_MP, float64; the 4 x 4 systems stacked)."""
    (Tb, Tt), rz, re = _poloidal_rhs(k, H, z0, np, src)
    B = basis(k, z, H, np)
    eb, et = np.exp(-k * z), np.exp(-k * (H - z))
    if walls == "slit":
        E = np.exp(-k * H)
        det = 1 - E * E
        al, be = (-Tb + E * Tt) / det, (-Tt + E * Tb) / det
        R = bc_rows(k, H, np)
        Mx = np.empty((len(k), 4, 4))
        for i in range(4):
            for j in range(4):
                Mx[:, i, j] = np.broadcast_to(R[i][j], k.shape)
        rhs = np.stack([np.stack(rz, -1), np.stack(re, -1)], -1)
        sol = np.linalg.solve(Mx, rhs)
        cz, ce = [sol[:, i, 0] for i in range(4)], [sol[:, i, 1] for i in range(4)]
    else:
        al, be, cz, ce = _one_wall(walls, (Tb, Tt), rz, re)
    T = al * eb + be * et
    Zr, Xr = target(cz, B, k)
    Yr, Lr = target(ce, B, k)
    return np.array([T, -Lr, Xr, Yr, Zr]) * np.ones_like(k)


# ---- quadrature and real space ------------------------------------------------------------

def nodes(H, z, z0, rho_max, walls, nodes_per=NODES, kmax=K_MAX, src=(FA, 0)):
    """Gauss-Legendre panels on [0, kmax/c] and the reflected scalars there (5 x n)."""
    if walls == "bottom":
        c = z + z0
    elif walls == "top":
        c = 2 * H - z - z0
    else:
        c = min(z + z0, 2 * H - z - z0)
    # the slit's scalars vary on the scale 1/H at small k; one wall's do not
    w = min(1.0 / c, 1.0 / H if walls == "slit" else 1e300, math.pi / rho_max if rho_max > 0 else 1e300)
    kend = kmax / c
    npan = int(math.ceil(kend / w))
    edges = np.linspace(0.0, npan * w, npan + 1)
    x, wx = np.polynomial.legendre.leggauss(nodes_per)
    lo, hi = edges[:-1, None], edges[1:, None]
    k = (0.5 * (hi - lo) * x + 0.5 * (hi + lo)).ravel()
    wk = (0.5 * (hi - lo) * wx).ravel()
    S = np.empty((5, len(k)))
    small = (k * H < KH_MP) & (walls == "slit")  # one wall's closed form has no cancellation
    with mp.workdps(MP_DPS):
        for i in np.nonzero(small)[0]:
            S[:, i] = scalars_mp(k[i], H, z, z0, walls, src)
    if np.any(~small):
        S[:, ~small] = scalars_np(k[~small], H, z, z0, walls, src)
    return k, wk, S


def reflected_blocks(H, rt, rs, walls="slit", rhos=None, **kw):
    """3 x 3 reflected blocks (Faxen at both ends) for targets rt[n] (x, y, z) over one source rs,
    all targets at the same height."""
    rt = np.atleast_2d(np.asarray(rt, float))
    rs = np.asarray(rs, float)
    z, z0 = rt[0, 2], rs[2]
    d = rt[:, :2] - rs[:2]
    rho = np.hypot(d[:, 0], d[:, 1])
    k, wk, (T, L, X, Y, Z) = nodes(H, z, z0, rho.max(), walls, **kw)
    out = []
    for i in range(len(rt)):
        kr = k * rho[i]
        j0, j1, j2 = special.j0(kr), special.j1(kr), special.jv(2, kr)
        f = wk * k / (2 * math.pi)
        Ia = np.sum(f * 0.5 * (T + L) * j0)
        Ib = np.sum(f * (L - T) * j2)
        Ix, Iy, Iz = np.sum(f * X * j1), np.sum(f * Y * j1), np.sum(f * Z * j0)
        e = d[i] / rho[i] if rho[i] > 0 else np.zeros(2)
        M = np.zeros((3, 3))
        M[:2, :2] = Ia * np.eye(2) - Ib * (np.outer(e, e) - 0.5 * np.eye(2))
        M[:2, 2] = -Ix * e
        M[2, :2] = -Iy * e
        M[2, 2] = Iz
        out.append(M)
    return out


def rpy_free(r):
    """The free RPY pair block for separation r (|r| >= 2a)."""
    rr = np.linalg.norm(r)
    e = r / rr
    return (1.0 / (8 * math.pi * ETA * rr)) * ((1 + 2 * A * A / (3 * rr * rr)) * np.eye(3)
                                               + (1 - 2 * A * A / (rr * rr)) * np.outer(e, e))


def block(H, rt, rs, walls="slit", **kw):
    """The full RPY-level block M(rt <- rs): free part plus reflection."""
    rt, rs = np.asarray(rt, float), np.asarray(rs, float)
    R = reflected_blocks(H, [rt], rs, walls, **kw)[0]
    if np.allclose(rt, rs):
        return MU0 * np.eye(3) + R
    return rpy_free(rt - rs) + R


def self_mobility(H, z, walls="slit", **kw):
    """(mu_par, mu_perp)/mu0 of one bead at height z."""
    M = block(H, [0, 0, z], [0, 0, z], walls, **kw)
    return M[0, 0] / MU0, M[2, 2] / MU0


def stresslet_lag(H, z, walls="slit", **kw):
    """Delta U_x/(gdot a) of a free force-free bead at height z in a simple shear gdot z x^ (any
    uniform shear: only its strain E_xz = gdot/2 acts): the reflected flow of its stresslet
    S = (20/3) pi eta a^3 E (Batchelor 1970's rigid sphere), u_a = -S_bc d/dy_c G_ab (the force
    dipole; the same sign convention as scripts/derive/wall_kernels.py (b)), with the Faxen
    operators 1 + (a^2/10) lap at the source and 1 + (a^2/6) lap at the target (Swan & Brady 2007's
    M^US at RPY level).  At rho = 0 the x row needs
        -S_xz [d_z0 G_xx + d_yx G_xz] = -S_xz 1/(2 pi) int k dk [d_z0 (T + L)/2 + k X/2]
    (d_yx of e^{ik.(x - y)} is -i k_x; the angular mean of k^_x^2 is 1/2)."""
    src = A * A / 10.0
    k, wk, (T1, L1, _, _, _) = nodes(H, z, z, 0.0, walls, src=(src, 1), **kw)
    k2, wk2, (_, _, X, _, _) = nodes(H, z, z, 0.0, walls, src=(src, 0), **kw)
    I = np.sum(wk * k / (2 * math.pi) * (0.5 * (T1 + L1) + 0.5 * k * X))
    Sxz = (20.0 / 3.0) * math.pi * ETA * A ** 3 * 0.5
    return -Sxz * I / A


# ---- oracles -----------------------------------------------------------------------------

TABLE = {  # issue 16: mu/mu0 (parallel, perpendicular); heights a, 2a, H/4, H/2
    3.0: [(0.472314, 0.246762), (0.651269, 0.469548), (0.600136, 0.370993), (0.680077, 0.544522)],
    6.0: [(0.495307, 0.249856), (0.716719, 0.494795), (0.787656, 0.637869), (0.834560, 0.761704)],
    10.0: [(0.498850, 0.249987), (0.728316, 0.495971), (0.870634, 0.775905), (0.900004, 0.855632)],
}


LAG = [(3.0, 1.0, -0.042834), (5.0, 1.25, -0.037296), (10.0, 2.5, -0.010401), (6.0, 3.0, 0.0)]

DOC_H50 = [  # doc/hydrodynamics.md 3.3: z (d), mu_par/mu0, mu_perp/mu0 at h = 50 d
    (0.55, 0.5437301, 0.2753150), (0.60, 0.5784552, 0.3016171), (1.0, 0.7323799, 0.4960937),
    (2.0, 0.8611082, 0.7264397), (5.0, 0.9430336, 0.8879766), (10.0, 0.9692910, 0.9435353),
    (15.0, 0.9766229, 0.9613750), (25.0, 0.9799209, 0.9709750)]


def table_heights(H):
    return [A, 2 * A, H / 4, H / 2]


class Report:
    def __init__(self):
        self.failed = 0

    def __call__(self, ok, what):
        print("%s %s" % ("ok  " if ok else "FAIL", what))
        self.failed += 0 if ok else 1


def fibflow_matrix(keys, positions):
    """The dense mobility of fibflow's `mobility` subcommand at given bead positions (a fiber
    read from a text file, fiber.initial), or None without the program."""
    prog = os.environ.get("FIBFLOW", os.path.join(ROOT, "build", "release", "fibflow"))
    if not os.path.exists(prog):
        return None
    tmp = tempfile.mkdtemp()
    beadfile = os.path.join(tmp, "beads.txt")
    with open(beadfile, "w") as fh:
        fh.writelines("%.17g %.17g %.17g\n" % tuple(p) for p in positions)
    lines = ["[fiber]", "N = %d" % len(positions), "initial = %s" % beadfile]
    for sec, kv in keys.items():
        lines.append("[%s]" % sec)
        lines += ["%s = %s" % kv_ for kv_ in kv.items()]
    path = os.path.join(tmp, "scene.ini")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    try:
        out = subprocess.run([prog, "mobility", path], capture_output=True, text=True, check=True).stdout
    finally:
        os.unlink(path)
        os.unlink(beadfile)
        os.rmdir(tmp)
    L = out.splitlines()
    beads = [list(map(float, l.split()[2:5])) for l in L if l.startswith("bead ")]
    i = [j for j, l in enumerate(L) if l.startswith("matrix")][0]
    m = int(L[i].split()[1])
    M = np.array([[float(x) for x in L[i + 1 + r].split()] for r in range(m)])
    return np.array(beads), M


def check(rep, quick=False):
    # 1. the table
    worst = 0.0
    for H, vals in TABLE.items():
        for z, (p, q) in zip(table_heights(H), vals):
            mp_, mq = self_mobility(H, z)
            err = max(abs(mp_ - p), abs(mq - q))
            worst = max(worst, err)
            rep(err < 1e-6, "self h = %g z = %g: %.6f %.6f (table %.6f %.6f, |diff| %.1e)"
                % (H, z, mp_, mq, p, q, err))
    print("     table: largest |diff| %.2e (the table has 6 decimals)" % worst)
    worst = 0.0
    for z, p, q in DOC_H50:
        mp_, mq = self_mobility(50.0, z)
        worst = max(worst, abs(mp_ - p), abs(mq - q))
    rep(worst < 1e-7, "doc/hydrodynamics.md 3.3, h = 50, 8 heights: largest |diff| %.1e (7 decimals)" % worst)
    # 2. Faxen's midplane series, h = 6 d
    x = A / 3.0
    rpy_series = 1 - 1.00412 * x + 0.41796 * x ** 3 - 0.16916 * x ** 5
    faxen = 1 - 1.004 * x + 0.418 * x ** 3 + 0.21 * x ** 4 - 0.169 * x ** 5
    mp_, _ = self_mobility(6.0, 3.0)
    rep(abs(mp_ - rpy_series) < 2e-6 and abs(faxen - 0.834742) < 2e-6,
        "midplane h = 6: %.6f; Faxen's series %.6f exceeds it by %.2e (its 0.21 (a/l)^4 = %.2e); "
        "odd RPY coefficients alone %.6f" % (mp_, faxen, faxen - mp_, 0.21 * x ** 4, rpy_series))
    # 3, 4. fibflow's wall rungs
    pos = np.array([[0.0, 0.0, 0.9], [1.3, -0.7, 2.2], [4.0, 3.0, 1.1]])
    got = fibflow_matrix({"channel": {"walls": 1}, "flow": {"type": "shear"},
                          "model": {"rung": "rpy-wall1"}}, pos)
    if got is None:
        print("skip rpy-wall1 / rpy-wall2 comparisons: no fibflow program (make; or set FIBFLOW)")
    else:
        beads, M1 = got
        e = _compare_blocks(beads, M1, 1e300, ["bottom"])
        rep(e < 1e-9, "one wall (H -> infinity) against fibflow rpy-wall1 (self and pairs): "
            "max |diff| %.1e mu0" % e)
        H = 7.0
        pos2 = np.array([[0.0, 0.0, 0.9], [1.3, -0.7, 5.2], [4.0, 3.0, 3.5]])
        beads, M2 = fibflow_matrix({"channel": {"walls": 2, "h": H}, "model": {"rung": "rpy-wall2"}}, pos2)
        e = _compare_blocks(beads, M2, H, ["bottom", "top"])
        rep(e < 1e-9, "bottom + top reflections against fibflow rpy-wall2 (h = 7): max |diff| %.1e mu0" % e)
        e_sl = _compare_blocks(beads, M2, H, ["slit"])
        print("     (the exact slit differs from rpy-wall2 there by up to %.3f mu0)" % e_sl)
    # 5. Hele-Shaw far field
    for H, z, z0 in ((3.0, 1.0, 1.7), (6.0, 3.0, 1.2)):
        rho = 6 * H
        phi = 0.6
        e2 = np.array([math.cos(phi), math.sin(phi)])
        rt = np.array([rho * e2[0], rho * e2[1], z])
        M = block(H, rt, [0, 0, z0])
        wi, wj = z * (H - z) - A * A / 3, z0 * (H - z0) - A * A / 3
        hs = 3 * wi * wj * (2 * np.outer(e2, e2) - np.eye(2)) / (2 * math.pi * ETA * H ** 3 * rho ** 2)
        scale = np.abs(hs).max()
        err = max(np.abs(M[:2, :2] - hs).max(), np.abs(M[:2, 2]).max(), np.abs(M[2, :]).max()) / scale
        rep(err < 1e-6, "Hele-Shaw far field h = %g, rho = 6H, z = %g, z0 = %g: relative |diff| %.1e"
            % (H, z, z0, err))
    # 6. reciprocity and the mirror
    H = 5.0
    r1, r2 = np.array([0.3, 0.1, 1.1]), np.array([2.1, -1.4, 3.7])
    M12, M21 = block(H, r1, r2), block(H, r2, r1)
    P = np.diag([1.0, 1.0, -1.0])
    m1, m2 = r1 * [1, 1, -1] + [0, 0, H], r2 * [1, 1, -1] + [0, 0, H]
    Mm = block(H, m1, m2)
    e_rec = np.abs(M12 - M21.T).max() / MU0
    e_mir = np.abs(Mm - P @ M12 @ P).max() / MU0
    rep(e_rec < 1e-12, "reciprocity M_12 = M_21^T (h = 5): max |diff| %.1e mu0" % e_rec)
    rep(e_mir < 1e-12, "mirror z -> H - z (h = 5): max |diff| %.1e mu0" % e_mir)
    # 8. the stresslet coupling
    worst = 0.0
    for z in (0.6, 1.0, 2.5):
        x = A / z
        sb = (z / A) * (-(5 / 16) * x ** 3 + 0.25 * x ** 5 - (5 / 48) * x ** 7)
        worst = max(worst, abs(stresslet_lag(1e300, z, "bottom") - sb))
    rep(worst < 1e-12, "stresslet, one wall: lag against wall_kernels.py's closed form "
        "-(5/16)(a/h)^3 + (1/4)(a/h)^5 - (5/48)(a/h)^7, z = 0.6, 1, 2.5: max |diff| %.1e" % worst)
    for H, z, want in LAG:
        got = stresslet_lag(H, z)
        rep(abs(got - want) < 1e-6, "stresslet lag h = %g z = %g: dU_x/(gdot a) = %.6f (issue 16: %.6f)"
            % (H, z, got, want))
    # 7. convergence
    if not quick:
        worst = 0.0
        for H, z in ((2.5, A), (3.0, 1.5), (10.0, 1.0), (50.0, 25.0), (50.0, A)):
            a0 = np.array(self_mobility(H, z))
            a1 = np.array(self_mobility(H, z, nodes_per=2 * NODES, kmax=1.5 * K_MAX))
            worst = max(worst, np.abs(a1 - a0).max())
        rep(worst < 1e-11, "convergence (nodes x2, K_MAX x1.5) on five self terms: max |diff| %.1e" % worst)


def _compare_blocks(beads, M, H, walls):
    worst = 0.0
    n = len(beads)
    for i in range(n):
        for j in range(n):
            R = sum(reflected_blocks(H, [beads[i]], beads[j], w)[0] for w in walls)
            F = MU0 * np.eye(3) if i == j else rpy_free(beads[i] - beads[j])
            worst = max(worst, np.abs(F + R - M[3 * i:3 * i + 3, 3 * j:3 * j + 3]).max() / MU0)
    return worst


SELF_HEIGHTS = (0.5, 0.55, 0.6, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 5.0, 10.0, 15.0, 25.0)
SELF_H = (2.5, 3.0, 5.0, 6.0, 10.0, 50.0)
PAIRS = [  # H, target (x, y, z), source (x, y, z)
    (3.0, (1.2, 0.0, 1.0), (0.0, 0.0, 1.7)),
    (3.0, (18.0 * math.cos(0.6), 18.0 * math.sin(0.6), 1.0), (0.0, 0.0, 1.7)),
    (5.0, (0.7, -1.1, 0.6), (0.0, 0.0, 2.5)),
    (6.0, (2.0, 0.0, 3.0), (0.0, 0.0, 3.0)),
    (6.0, (36.0, 0.0, 3.0), (0.0, 0.0, 1.2)),
    (10.0, (3.0, 4.0, 0.5), (0.0, 0.0, 9.5)),
    (50.0, (10.0, 0.0, 5.0), (0.0, 0.0, 15.0)),
]


def self_grid():
    """(H, z) of the fixtures' self entries: z in SELF_HEIGHTS up to H/2, and H/4, H/2."""
    out = []
    for H in SELF_H:
        zs = sorted(set([z for z in SELF_HEIGHTS if z <= H / 2] + [H / 4, H / 2]))
        out += [(H, z) for z in zs if z >= A]
    return out


def write_fixtures(path):
    rows = ["%-5g %-6g %.15f %.15f" % ((H, z) + self_mobility(H, z)) for H, z in self_grid()]
    prs = []
    for H, rt, rs in PAIRS:
        M = block(H, rt, rs) / MU0
        prs.append("pair %g  %.12g %.12g %.12g  %.12g %.12g %.12g  " % ((H,) + tuple(rt) + tuple(rs))
                   + " ".join("%.15e" % v for v in M.ravel()))
    lags = ["lag %-5g %-6g %.15f" % (H, z, stresslet_lag(H, z)) for H, z in self_grid()]
    head = """\
# Exact slit (no-slip walls at z = 0 and z = H) translational mobility at RPY level, mu/mu0.
# Generator: scripts/derive/slit_reference.py --write (numpy, scipy, mpmath); its --check runs the
# oracles (issue 16's table to 5e-7, doc/hydrodynamics.md 3.3 at h = 50 to 1e-7, one wall = fibflow
# rpy-wall1 and bottom + top = rpy-wall2 to 2e-16 mu0, Hele-Shaw far field at rho = 6H to 6e-7,
# reciprocity, the mirror z -> H - z, issue 16's stresslet lags to 4e-7).
# Method: point force between two walls by a 2D Fourier transform in (x, y) (Liron & Mochon,
# J. Eng. Math. 10, 287, 1976): free Stokeslet plus the reflected field solving the homogeneous
# Stokes equations in z for each wavenumber k; Faxen operators 1 + (a^2/6) lap at source and target
# (Swan & Brady, Phys. Fluids 22, 103301, 2010); Hankel transforms (J0, J1, J2) of the reflected
# part only, the free part (mu0 I, or the free RPY tensor) added in real space.
# Nodes: Gauss-Legendre, %d per panel, panels at most min(1/c, 1/H, pi/rho) wide on [0, %g/c],
# c = min(z + z0, 2H - z - z0); the boundary system in mpmath (%d digits) below kH = %g.
# Estimated accuracy: 1e-15 on the self terms (twice the nodes, 1.5 times the range: <= 2e-16),
# 1e-11 relative on the far pairs (float64 instead of mpmath below kH = 3 moves them by 8e-12).
# Units: a = 1/2 (lengths in bead diameters d), eta = 1/pi, mu0 = 1/(6 pi eta a) = 1/3.
# Self lines: H z mu_par/mu0 mu_perp/mu0 (one bead at height z; by symmetry the same at H - z).
# Pair lines: "pair" H  xt yt zt  xs ys zs  then M/mu0 (3 x 3, row-major: row = target velocity
#   x, y, z; column = source force x, y, z), free RPY block plus reflection, |r_t - r_s| >= 2a.
# Lag lines: "lag" H z dU_x/(gdot a): a free force-free bead in simple shear gdot (its stresslet's
#   reflection, Faxen a^2/10 at the source and a^2/6 at the target; by symmetry minus that at H - z).
""" % (NODES, K_MAX, MP_DPS, KH_MP)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(head + "# columns: H z mu_par mu_perp\n" + "\n".join(rows) + "\n" + "\n".join(prs) + "\n"
                 + "\n".join(lags) + "\n")
    print("slit_reference.py: wrote %s (%d self, %d pair, %d lag entries)" % (path, len(rows), len(prs), len(lags)))


def read_fixtures(path=OUT):
    """(self rows [(H, z, par, perp)], pair rows [(H, rt, rs, M/mu0)], lag rows [(H, z, lag)])
    of the fixtures file."""
    selfs, pairs, lags = [], [], []
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if line.startswith("#") or not line.strip():
                continue
            f = line.split()
            if f[0] == "pair":
                v = list(map(float, f[1:]))
                pairs.append((v[0], np.array(v[1:4]), np.array(v[4:7]), np.array(v[7:16]).reshape(3, 3)))
            elif f[0] == "lag":
                lags.append(tuple(map(float, f[1:])))
            else:
                selfs.append(tuple(map(float, f)))
    return selfs, pairs, lags


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="run the oracles; exit 1 on a failure")
    ap.add_argument("--write", action="store_true", help="the oracles, then write the fixtures")
    ap.add_argument("--self", nargs=2, type=float, metavar=("H", "Z"), help="one bead's mu/mu0")
    args = ap.parse_args()
    if args.self:
        p, q = self_mobility(*args.self)
        print("%.12f %.12f" % (p, q))
        return 0
    rep = Report()
    check(rep)
    if rep.failed:
        print("slit_reference.py: %d check(s) failed%s" % (rep.failed, "; nothing written" if args.write else ""))
        return 1
    print("slit_reference.py: all checks passed")
    if args.write:
        write_fixtures(OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
