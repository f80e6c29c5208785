#!/usr/bin/env python3
"""HYDROLIB's multipole system driven by an ambient rate of strain: an independent oracle for the
strain (FTS) response of fibflow's `multipole` rung.

    python3 scripts/derive/hydrolib_strain.py --hydrolib DIR [--seed SEED.h5] [--out PATH]

DIR is an unpacked HYDROLIB checkout (github.com/khinsen/HYDROLIB, commit c0e7834; the directory
holding hydrolib/), e.g. `git -C MIRROR archive HEAD | tar -x -C DIR`.  Needs gfortran, LAPACK,
numpy, h5py, and fibflow built (`make`): build/release/libfibflow.so (exact two-sphere strain
functions, bead forces) and build/release/fibflow (the seed run of case d, unless --seed).

HYDROLIB computes FT friction only.  What this script adds, in a temporary copy (nothing of
HYDROLIB is copied into this repository and HYDROLIB's own sources are not patched: the
extension is one driver program of ours, STRAIN_DRIVER below, linked with HYDROLIB's unmodified
library objects, built exactly as scripts/derive/hydrolib_reference.py builds them):

  * the strain right-hand side.  HYDROLIB (subr_dp.f: initts, vfmat, evalf; gcalc_dp.f: comp,
    gcalcs) solves the symmetrised system T y = S M^1/2 c0, T = I + S M^1/2 G M^1/2 S, with
    c0 the velocity multipoles of the incident flow (ambient minus rigid motion) about each
    centre, S = Z0^1/2 (common /zm/ zs: the square root of the single-sphere friction, which
    mixes sigma = 0 and sigma = 2 at each rank), M the metric of the traceless Cartesian tensors
    stored by their independent components (those with fewer than two z indices, in the order of
    common /tdf/ dx, dy, dz; trms = M^1/2, the identity at rank 1).  Its rigid-motion right-hand
    side (vfmat) is c0 = -U at rank 1 sigma 0 and c0 = -2 Omega at rank 1 sigma 1, and
    (F, T) = (S y at rank 1 sigma 0 and 2, 2 zs(0,2) y at sigma 1), which reproduces its friction
    matrix (evalf).  So the rank-1 sigma-0 velocity multipole of a flow is U itself and the
    single-sphere coefficients are z(0,1) = -3/2 = -6 pi eta a and z(1,1) = -5/3 = -(20/3) pi
    eta a^3, the Stokes drag and the Einstein stresslet: the rank-2 (l = 2) sigma-0 multipole of
    u = E.(r - R_i) on sphere i's surface is E itself (independent components E_yz, E_yy, E_xz,
    E_xy, E_xx, read from dx, dy, dz at run time), its sigma-2 multipole is zero (linear flow).
    The driver puts zs(1,1) M^1/2 c0 and zs(1,4) M^1/2 c0 into the rank-2 sigma-0 and sigma-2
    slots of every sphere and solves with the Cholesky factor evalf leaves in blank common
    (dpptrs): Phi = the hydrodynamic forces and torques on the spheres held fixed (translating
    with the ambient velocity at their centres, not rotating) in the pure strain E.
    Validation: Batchelor & Green's far field at s = 20 (validate(); numbers in the file).
  * the strain lubrication patch, as HYDROLIB's lubrication_dp.f does for FT (same cutoffs 4,
    3.8, 3, 2.6 radii at l_max 0..3, pairs with |r| <= cutoff): Phi += (exact two-sphere strain
    drive) - (HYDROLIB's own order-L strain drive of the isolated pair, i.e. the driver run on the
    two spheres alone without lubrication).  The exact drive is fibflow's fib_lub_strain_exact
    (X^G, Y^G, Y^H) in fib_lub_strain_drive's formula (lib/lub_functions.h).  The friction zeta is
    HYDROLIB's with its own FT lubrication (LUBRICATION on).
  * a diagnostic variant, lub 2: the FT patch too from exact functions (fibflow's
    fib_lub_pair_matrix, exact - HYDROLIB's isolated pair, the same pairs), which removes the
    interpolation error of HYDROLIB's FT tables (z2cl*) from the comparison with the rung.
  * velocities: HYDROLIB's convention (F, T) = zeta (v0 - U, rot(v0)/2 - Omega) for the
    hydrodynamic force, plus Phi from the strain; with external forces F_ext on torque-free
    beads, F_ext + hydrodynamic = 0 gives
        (U - U_inf, Omega - Omega_inf) = zeta^-1 ((F_ext, 0) + Phi),
    U_inf = v0(centres), Omega_inf = rot(v0)/2.  Shear v0 = gdot z x^: E_xz = E_zx = gdot/2,
    Omega_inf = (0, gdot/2, 0).

Units: HYDROLIB's, radius a = 1, viscosity eta = 1/(4 pi).  fibflow's are a = 1/2 (bead
diameter 1), eta = 1/pi.  Same gdot (same time unit): positions and velocities x2 from fibflow to
HYDROLIB, forces unchanged (eta L U: 1/4 * 2 * 2 = 1), torques x2, rates unchanged.
"""

import argparse
import ctypes
import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import hydrolib_reference as href  # noqa: E402  (build recipe, shared with the FT oracle)

REPO = os.path.dirname(os.path.dirname(HERE))
OUT = os.path.join(REPO, "tests", "data", "hydrolib_strain.txt")
LIBFIB = os.path.join(REPO, "build", "release", "libfibflow.so")
FIBFLOW = os.path.join(REPO, "build", "release", "fibflow")
LUB_CUTOFF = (4.0, 3.8, 3.0, 2.6)      # lubrication_dp.f, data cutoff /4,3.8,3,2.6/
SEED_KEYS = {"channel.walls": "0", "flow.type": "shear", "flow.shear_rate": "0.032",
             "run.max_flips": "1", "model.rung": "rpy"}
# The brief asked for frame 300 "mid-flip"; this run (dt_out 10) has 91 frames, 0..90, the last at
# the flip event t = 894.69 (end-to-end vector perpendicular to the flow, the middle of the
# tumble, never interpolated).  That last frame is the one used (--frame to choose another).
SEED_FRAME = -1

# --- our driver (the extension) -------------------------------------------------------------
# Fortran pieces shared with scripts/derive/hydrolib_tau.py's server: the declarations of
# HYDROLIB's common blocks the drivers read, the offsets of its rank-2 slots, and the strain
# right-hand side solved with its Cholesky factor (phi from the strain e).
F_DECLS = """\
      implicit none
      integer n,lm,im,nc,dims
      parameter (n = _NP_, lm = _LM_, im = lm+1, nc = 2*im+1)
      parameter (dims = 3*(lm+1)*(lm+3))
      double precision c(0:2,n)
      common /conf/ c
      double precision fr(6*n,6*n)
      common /frict/ fr
      double precision t(n*dims*(n*dims+1)/2)
      common t
      integer dx(2*im,4*im+1),dy(2*im,4*im+1),dz(2*im,4*im+1)
      double precision trm(im,nc,nc),trms(im,nc,nc)
      common /tdf/ dx,dy,dz,trm,trms
      double precision z(0:lm,4),zs(0:lm,4)
      common /zm/ z,zs
      integer ttype(3*lm+3),trank(3*lm+3),tindex(3*lm+3)
      common /tens/ ttype,trank,tindex
      double precision e(3,3),c0(5),u(5),w(n*dims),phi(6*n)
"""

F_SLOTS = """\
c     offsets of the rank-2 slots, sigma = 0 (type 0) and sigma = 2 (type 2)
      i0 = -1
      i2 = -1
      do 30 k = 1,3*lm+3
         if (trank(k).eq.2 .and. ttype(k).eq.0) i0 = tindex(k)
         if (trank(k).eq.2 .and. ttype(k).eq.2) i2 = tindex(k)
30    continue
"""

F_STRAIN = """\
         do 50 m = 1,5
            p = 0
            do 51 k = 1,dx(2,m)
               p = p+1
               idx(p) = 1
51          continue
            do 52 k = 1,dy(2,m)
               p = p+1
               idx(p) = 2
52          continue
            do 53 k = 1,dz(2,m)
               p = p+1
               idx(p) = 3
53          continue
            if (p .ne. 2) stop 'rank 2 component?'
            c0(m) = e(idx(1),idx(2))
50       continue
c        symmetrised right-hand side: M^1/2 (trms), then Z0^1/2 (zs(1,1) to sigma 0, zs(1,4)
c        to sigma 2), the same on every sphere (the flow about each centre is E.(r - R_i))
         do 60 m = 1,5
            u(m) = 0.d0
            do 61 k = 1,5
               u(m) = u(m) + trms(2,m,k)*c0(k)
61          continue
60       continue
         do 70 j = 0,n-1
            do 71 m = 1,5
               w(j*dims+i0+m) = zs(1,1)*u(m)
               w(j*dims+i2+m) = zs(1,4)*u(m)
71          continue
70       continue
         call dpptrs('U',dims*n,1,t,w,dims*n,info)
         if (info .ne. 0) print *,'Error during strain solution',info
      endif
c     forces and torques as evalf forms them (rank-1 slots in the order z, y, x)
      do 80 j = 0,n-1
         phi(6*j+1) = zs(0,1)*w(j*dims+3)+zs(0,4)*w(j*dims+9)
         phi(6*j+2) = zs(0,1)*w(j*dims+2)+zs(0,4)*w(j*dims+8)
         phi(6*j+3) = zs(0,1)*w(j*dims+1)+zs(0,4)*w(j*dims+7)
         phi(6*j+4) = 2.d0*zs(0,2)*w(j*dims+6)
         phi(6*j+5) = 2.d0*zs(0,2)*w(j*dims+5)
         phi(6*j+6) = 2.d0*zs(0,2)*w(j*dims+4)
80    continue
"""

STRAIN_DRIVER = ("""\
c     fibflow scripts/derive/hydrolib_strain.py: HYDROLIB's friction and the strain drive Phi.
c     reads conf.in: nconf, then per configuration N lines x y z and one line with the ambient
c     rate of strain E11 E12 E13 E21 ... E33 (traceless symmetric); writes out.txt: per
c     configuration the 6N x 6N friction matrix (row by row, one number a line), then the 6N
c     numbers Phi (F x y z, T x y z per sphere) on the spheres held fixed in the strain.
#include "config.h"
#include <subr.f>

      program fstrain
""" + F_DECLS + """\
      integer i,j,k,m,ic,nconf,info,i0,i2,p
      integer idx(3)

      call init
      open(10, file='conf.in', status='old')
      open(11, file='out.txt', status='replace')
      read(10,*) nconf
      do 500 ic = 1,nconf
      do 10 j = 1,n
         read(10,*) c(0,j),c(1,j),c(2,j)
10    continue
      read(10,*) ((e(i,j), j=1,3), i=1,3)
c     HYDROLIB's own evaluation: T = I + S M^1/2 G M^1/2 S, its Cholesky factor left in the
c     blank common t (PACKED, POSDEF), the friction in /frict/ (+ FT lubrication if compiled in)
      call eval
      do 20 i = 1,6*n
         do 21 j = 1,6*n
            write(11,'(ES26.17E3)') fr(i,j)
21       continue
20    continue
""" + F_SLOTS + """\
      do 40 j = 1,n*dims
         w(j) = 0.d0
40    continue
      if (lm .ge. 1) then
c        c0 = the independent components of E in HYDROLIB's order (powers dx, dy, dz)
""" + F_STRAIN + """\
      do 90 j = 1,6*n
         write(11,'(ES26.17E3)') phi(j)
90    continue
500   continue
      close(10)
      close(11)
      end
""")


class Hydrolib:
    """Compiled library objects in a temporary directory, one driver executable per (N, lm, lub)."""

    def __init__(self, src):
        self.tmp = tempfile.mkdtemp(prefix="hlstrain")
        self.lib = href.build_library(src, self.tmp)
        self.exe = {}

    def close(self):
        shutil.rmtree(self.tmp)

    def _exe(self, np_, lm, lub):
        key = (np_, lm, lub)
        if key not in self.exe:
            d = os.path.join(self.tmp, "strain_n%d_l%d_u%d" % key)
            os.mkdir(d)
            with open(os.path.join(d, "config.h"), "w") as fh:
                fh.write(href.CONFIG_TEMPLATE.format(np=np_, lm=lm, rigid="undef",
                                                     lub="define" if lub else "undef"))
            with open(os.path.join(d, "fstrain.f"), "w") as fh:
                fh.write(STRAIN_DRIVER)
            href.run(["gfortran"] + href.FFLAGS + ["-I" + self.lib, "-I.", "-DDPSOURCE",
                                                   "fstrain.f",
                                                   os.path.join(self.lib, "gcalc%d.o" % lm),
                                                   os.path.join(self.lib, "lubrication.o")]
                     + href.LINK + ["-o", "fstrain"], d)
            self.exe[key] = d
        return self.exe[key]

    def solve(self, confs, lm, lub):
        """confs: list of (positions (N,3), E (3,3)), all with the same N.
        Returns [(zeta (6N,6N), Phi (6N))] straight from HYDROLIB + the driver."""
        np_ = len(confs[0][0])
        d = self._exe(np_, lm, lub)
        with open(os.path.join(d, "conf.in"), "w") as fh:
            fh.write("%d\n" % len(confs))
            for pos, E in confs:
                for p in pos:
                    fh.write("%.17g %.17g %.17g\n" % tuple(p))
                fh.write(" ".join("%.17g" % v for v in np.asarray(E).ravel()) + "\n")
        out = href.run(["./fstrain"], d)
        if out.strip():
            sys.exit("HYDROLIB printed (n=%d lmax=%d lub=%d): %s" % (np_, lm, lub, out))
        vals = np.loadtxt(os.path.join(d, "out.txt"))
        nd = 6 * np_
        res = []
        for k in range(len(confs)):
            blk = vals[k * (nd * nd + nd):(k + 1) * (nd * nd + nd)]
            res.append((blk[:nd * nd].reshape(nd, nd), blk[nd * nd:].copy()))
        return res


# --- fibflow's exact two-sphere functions -----------------------------------------------------
class Exact:
    def __init__(self, path=LIBFIB):
        self.lib = ctypes.CDLL(path)
        for f in (self.lib.fib_lub_strain_exact, self.lib.fib_lub_pair_exact):
            f.argtypes = [ctypes.c_double, ctypes.POINTER(ctypes.c_double)]
            f.restype = None

    def strain(self, s):
        G = (ctypes.c_double * 6)()
        self.lib.fib_lub_strain_exact(s - 2.0, G)
        return np.array(G[:])

    def pair(self, s):
        X = (ctypes.c_double * 10)()
        self.lib.fib_lub_pair_exact(s - 2.0, X)
        return np.array(X[:])

    def drive(self, ri, rj, E):
        """Exact hydrodynamic (F_i, T_i, F_j, T_j) on the fixed pair in the strain E, HYDROLIB
        units (a = 1, eta = 1/(4 pi): 4 pi eta a^2 = 1, 8 pi eta a^3 = 2), fib_lub_strain_drive's
        formula with d from i to j."""
        r = rj - ri
        s = np.linalg.norm(r)
        d = r / s
        G = self.strain(s)
        gx, gy, hy = G[0] - G[1], G[2] - G[3], G[4] + G[5]
        Ed = E @ d
        dEd = d @ Ed
        F = gx * dEd * d + 2.0 * gy * (Ed - dEd * d)
        T = 2.0 * 2.0 * hy * np.cross(d, Ed)
        return np.concatenate([F, T, -F, T])

    def pair_friction(self, ri, rj):
        """Exact 12 x 12 FT two-sphere friction in HYDROLIB's units and ordering (U_i, Omega_i,
        U_j, Omega_j): fib_lub_pair_matrix (eta = 1/pi, order Omega_i, Omega_j, U_i, U_j) at
        a = 1, divided by 4 (eta = 1/(4 pi))."""
        r = np.asarray(rj, float) - np.asarray(ri, float)
        d = r / np.linalg.norm(r)
        X = (ctypes.c_double * 10)(*self.pair(np.linalg.norm(r)))
        D = (ctypes.c_double * 144)()
        self.lib.fib_lub_pair_matrix(ctypes.c_double(1.0), X, (ctypes.c_double * 3)(*d), D)
        D = np.array(D[:]).reshape(12, 12) / 4.0
        perm = [6, 7, 8, 0, 1, 2, 9, 10, 11, 3, 4, 5]   # HYDROLIB index -> fibflow local index
        return D[np.ix_(perm, perm)]

    def AB(self, s):
        """Batchelor & Green's A, B from the exact functions (tests/check_lub_flow.c exact_AB)."""
        X, G = self.pair(s), self.strain(s)
        A = 4.0 / (3.0 * s) * (G[0] - G[1]) / (X[0] - X[1])
        ya, yb, yc = X[2] - X[3], X[4] - X[5], X[8] + X[9]
        yg, yh = G[2] - G[3], G[4] + G[5]
        B = 8.0 / s * (yg * yc + yb * yh) / (3.0 * ya * yc - yb * yb)
        return A, B


def bg_A_far(s):   # tests/check_lub_flow.c
    u = 1.0 / s
    u3 = u ** 3
    return u3 * (5.0 + u * u * (-8.0 + u * (25.0 + u * (0.0 + u * (-35.0 + u * (125.0 + u * (
        -102.0 + u * (12.5 + u * 467.5))))))))


def bg_B_far(s):
    u = 1.0 / s
    return u ** 5 * (16.0 + u ** 3 * (10.0 + u * u * (-36.0 + u * (-25.0 + u * -36.0)))) / 3.0


# --- the FTS response -------------------------------------------------------------------------
def shear(gdot):
    E = np.zeros((3, 3))
    E[0, 2] = E[2, 0] = 0.5 * gdot
    return E


def pair_distance(ri, rj):
    """|rj - ri| with the operations of lubrication_dp.f (dsqrt of the sum of squares), so that a
    pair at a cutoff gets the strain patch exactly when HYDROLIB gives it the FT patch."""
    r = [rj[0] - ri[0], rj[1] - ri[1], rj[2] - ri[2]]
    return math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])


class Response:
    def __init__(self, hl, ex):
        self.hl, self.ex = hl, ex

    def phi_zeta(self, pos_list, E, lm, lub):
        """zeta and Phi per configuration.  lub 0: HYDROLIB's multipoles alone; lub 1: HYDROLIB's
        friction with its own (tabulated) FT lubrication, Phi with the strain patch; lub 2
        (diagnostic): the FT patch, too, from the exact functions, exact - HYDROLIB's isolated
        pair, for the same pairs, instead of HYDROLIB's interpolated tables."""
        res = self.hl.solve([(p, E) for p in pos_list], lm, 1 if lub == 1 else 0)
        if not lub:
            return res
        pairs, where = [], []
        for c, pos in enumerate(pos_list):
            for i in range(len(pos)):
                for j in range(i + 1, len(pos)):
                    if pair_distance(pos[i], pos[j]) <= LUB_CUTOFF[lm]:
                        pairs.append((np.array([pos[i], pos[j]]), E))
                        where.append((c, i, j))
        own = self.hl.solve(pairs, lm, 0) if pairs else []
        out = []
        for c, (z, phi) in enumerate(res):
            out.append((z.copy(), phi.copy()))
        for (c, i, j), (pr, E_), (z2, phi2) in zip(where, pairs, own):
            corr = self.ex.drive(pr[0], pr[1], E) - phi2
            out[c][1][6 * i:6 * i + 6] += corr[:6]
            out[c][1][6 * j:6 * j + 6] += corr[6:]
            if lub == 2:
                dz = self.ex.pair_friction(pr[0], pr[1]) - z2
                ix = list(range(6 * i, 6 * i + 6)) + list(range(6 * j, 6 * j + 6))
                out[c][0][np.ix_(ix, ix)] += dz
        return out

    def velocities(self, pos_list, gdot, lm, lub, F_list=None):
        """U, Omega (N,3) each of torque-free beads under external forces F in shear gdot z x^."""
        E = shear(gdot)
        out = []
        for k, (z, phi) in enumerate(self.phi_zeta(pos_list, E, lm, lub)):
            pos = pos_list[k]
            n = len(pos)
            rhs = phi.copy()
            if F_list is not None:
                for i in range(n):
                    rhs[6 * i:6 * i + 3] += F_list[k][i]
            x = np.linalg.solve(z, rhs).reshape(n, 6)
            U = x[:, :3] + np.array([[gdot * p[2], 0.0, 0.0] for p in pos])
            Om = x[:, 3:] + np.array([0.0, 0.5 * gdot, 0.0])
            out.append((U, Om))
        return out


def pair_AB(resp, s, lm, lub):
    """(A, B) force-free pair in shear gdot = 1, from the two orientations of check_lub_flow.c."""
    c = s / math.sqrt(2.0)
    pd = np.array([[0.0, 0.0, 0.0], [c, 0.0, c]])
    px = np.array([[0.0, 0.0, 0.0], [s, 0.0, 0.0]])
    (Ud, Od), (Ux, Ox) = resp.velocities([pd, px], 1.0, lm, lub)
    dU = Ud[1] - Ud[0]
    A = 1.0 - (dU[0] + dU[2]) / math.sqrt(2.0) / (0.5 * s)
    B = -(Ux[1, 2] - Ux[0, 2]) / (0.5 * s)
    return A, B, (Ud, Od), (Ux, Ox)


def chain(n, bond, tilt_deg):
    t = math.radians(tilt_deg)
    e = np.array([math.cos(t), 0.0, math.sin(t)])
    return np.array([bond * i * e for i in range(n)])


def end_rates(pos, U):
    R, dR = pos[-1] - pos[0], U[-1] - U[0]
    R2 = R @ R
    return (R[0] * dR[2] - R[2] * dR[0]) / R2, (R @ dR) / R2


# --- validation (item 1) ------------------------------------------------------------------------
def validate(resp):
    """Far pair s = 20, no lubrication: A, B against Batchelor & Green's series, and the pair
    along a generic direction (orientation independence of the rank-2 components)."""
    rows = []
    for lm in (1, 2, 3):
        s = 20.0
        A, B, _, _ = pair_AB(resp, s, lm, 0)
        # generic orientation: rotate the pair and the strain; the relative velocity must follow
        rng = np.random.default_rng(1)
        Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        d = Q @ np.array([1.0, 0.0, 0.0])
        E = Q @ shear(1.0) @ Q.T
        pos = np.array([[0.3, -0.2, 0.1], [0.3, -0.2, 0.1] + s * d])
        (z, phi), = resp.phi_zeta([pos], E, lm, 0)
        x = np.linalg.solve(z, phi).reshape(2, 6)
        rel = x[1, :3] - x[0, :3]                       # (U - U_inf)_2 - (U - U_inf)_1
        Er = E @ (s * d)
        # BG: U2 - U1 = Omega x r + E.r - [A dd + B(I - dd)].E.r, so the disturbance part is
        # -[A dd + B (I - dd)].E.r
        dd = np.outer(d, d)
        pred = -(bg_A_far(s) * dd + bg_B_far(s) * (np.eye(3) - dd)) @ Er
        rows.append((lm, s, A, B, bg_A_far(s), bg_B_far(s),
                     np.abs(rel - pred).max() / np.abs(Er).max()))
    return rows


def check_pair_friction(hl, ex):
    """fib_lub_pair_matrix mapped to HYDROLIB's units/ordering against HYDROLIB's own pair friction
    (lmax 3, no lubrication, s = 5, generic direction): confirms the mapping of lub 2."""
    d = np.array([0.48, 0.6, 0.64])
    pos = np.array([[0.0, 0.0, 0.0], 5.0 * d])
    (z, _), = hl.solve([(pos, np.zeros((3, 3)))], 3, 0)
    zx = ex.pair_friction(pos[0], pos[1])
    return np.abs(z - zx).max() / np.abs(zx).max()


def pair_functions(hl, ex):
    """HYDROLIB's order-L strain drive of an isolated pair along x (no lubrication) in the three
    combinations gx = X^G_11 - X^G_12, gy = Y^G_11 - Y^G_12, hy = Y^H_11 + Y^H_12 (lib/
    lub_functions.h): E = diag(1, -1/2, -1/2) gives F_0x = gx; E_xz = E_zx = 1/2 gives F_0z = gy,
    T_0y = -2 hy.  Also the largest violation of F_1 = -F_0, T_1 = T_0."""
    rows = []
    E1 = np.diag([1.0, -0.5, -0.5])
    for s in (2.1, 3.0, 5.0):
        G = ex.strain(s)
        exact = (G[0] - G[1], G[2] - G[3], G[4] + G[5])
        pos = np.array([[0.0, 0.0, 0.0], [s, 0.0, 0.0]])
        for lm in (1, 2, 3):
            (_, p1), (_, p2) = hl.solve([(pos, E1), (pos, shear(1.0))], lm, 0)
            sym = max(np.abs(p1[0:3] + p1[6:9]).max(), np.abs(p1[3:6] - p1[9:12]).max(),
                      np.abs(p2[0:3] + p2[6:9]).max(), np.abs(p2[3:6] - p2[9:12]).max())
            rows.append((s, lm, (p1[0], p2[2], -0.5 * p2[4]), exact, sym))
    return rows


def seed_frame(path, frame):
    import h5py
    with h5py.File(path, "r") as f:
        v = f["/particles/fiber/position/value"]
        k = frame if frame >= 0 else v.shape[0] + frame
        return np.array(v[k]), float(f["/particles/fiber/position/time"][k]), k, v.shape[0]


def seed_forces(r_ff):
    os.environ.setdefault("FIBFLOW_LIB", LIBFIB)
    sys.path.insert(0, os.path.join(REPO, "python"))
    from fibflow.lib import Scene
    return np.array(Scene(SEED_KEYS).forces(r_ff))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hydrolib", required=True)
    ap.add_argument("--seed", help="seed run (default: run build/release/fibflow in a temp dir)")
    ap.add_argument("--frame", type=int, default=SEED_FRAME,
                    help="frame of the seed run for case seed (default -1: the flip, the last)")
    ap.add_argument("--out", default=OUT)
    args = ap.parse_args()
    src = os.path.abspath(args.hydrolib)
    hl = Hydrolib(src)
    try:
        ex = Exact()
        resp = Response(hl, ex)
        lines = []
        val = validate(resp)
        pfc = check_pair_friction(hl, ex)
        print("exact pair friction (lub 2 mapping) vs HYDROLIB lmax 3 at s = 5: %.2e" % pfc)
        if pfc > 1e-3:
            sys.exit("pair friction mapping wrong")
        pf = pair_functions(hl, ex)
        for srow, lm, got, exact, sym in pf:
            print("pair functions s %g lmax %d: rel err gx %.3e gy %.3e hy %.3e, symmetry %.1e"
                  % ((srow, lm) + tuple(a / b - 1 for a, b in zip(got, exact)) + (sym,)))
        for lm, s, A, B, Ab, Bb, orel in val:
            print("validate lmax %d s %g: A %.12g (BG %.12g, rel %.2e) B %.12g (BG %.12g, rel %.2e)"
                  " generic-direction |dU - BG|/|E.r| %.2e"
                  % (lm, s, A, Ab, A / Ab - 1, B, Bb, B / Bb - 1, orel))
        # (a) pairs
        res_a = []
        for s in (2.1, 3.0, 5.0):
            Ae, Be = ex.AB(s)
            for lm in (1, 2, 3):
                A, B, Ud, Ux = pair_AB(resp, s, lm, 1)
                A0, B0, _, _ = pair_AB(resp, s, lm, 0)
                res_a.append((s, lm, A, B, Ae, Be, Ud, Ux, A0, B0))
                print("pair s %g lmax %d: A %.10g (exact %.10g, no lub %.10g) B %.10g (exact %.10g,"
                      " no lub %.10g)" % (s, lm, A, Ae, A0, B, Be, B0))
        # (b), (c) chains
        res_bc = []
        for tilt in (0.0, 30.0):
            pos = chain(20, 2.1, tilt)
            for lm in (1, 2, 3):
                for lub in (1, 0, 2):
                    (U, Om), = resp.velocities([pos], 1.0, lm, lub)
                    w, st = end_rates(pos, U)
                    res_bc.append((tilt, lm, lub, pos, w, st, U, Om))
                    print("chain tilt %g lmax %d lub %d: rotation %.10g stretch %.10g"
                          % (tilt, lm, lub, w, st))
        # (d) seed frame
        if args.seed:
            r_ff, t300, kframe, nframes = seed_frame(args.seed, args.frame)
        else:
            tmp = tempfile.mkdtemp(prefix="hlseed")
            try:
                seed = os.path.join(tmp, "seed.h5")
                cmd = [FIBFLOW] + sum((["--set", "%s=%s" % kv] for kv in SEED_KEYS.items()),
                                      []) + ["-o", seed]
                subprocess.run(cmd, check=True, capture_output=True, cwd=tmp)
                r_ff, t300, kframe, nframes = seed_frame(seed, args.frame)
            finally:
                shutil.rmtree(tmp)
        F = seed_forces(r_ff)
        pos = 2.0 * r_ff
        gd = float(SEED_KEYS["flow.shear_rate"])
        res_d = []
        for lm in (1, 2, 3):
            for lub in (1, 0, 2):
                (U, Om), = resp.velocities([pos], gd, lm, lub, [F])
                res_d.append((lm, lub, U, Om))
                print("seed frame lmax %d lub %d: rotation %.10g stretch %.10g"
                      % ((lm, lub) + end_rates(pos, U)))
        write(args.out, src, val, pfc, pf, res_a, res_bc, (r_ff, t300, kframe, nframes, F, pos, res_d))
    finally:
        hl.close()


def write(path, src, val, pfc, pf, res_a, res_bc, dcase):
    fc, lapack = href.toolchain()
    g = lambda v: "%.17g" % v  # noqa: E731
    h = [
        "HYDROLIB's multipole system driven by an ambient rate of strain (FTS): an oracle for the strain",
        "response of fibflow's multipole rung (not a build or test input).",
        "Generator: scripts/derive/hydrolib_strain.py --hydrolib DIR (rebuilds this file from a HYDROLIB",
        "checkout and fibflow's build; nothing of HYDROLIB is stored here).",
        "Code: HYDROLIB, K. Hinsen, %s, commit %s (BSD licence), library objects" % (href.HYDROLIB_URL,
                                                                                   href.HYDROLIB_COMMIT),
        "  unmodified, built as scripts/derive/hydrolib_reference.py does; sha256[:16] " + ", ".join(
            "%s %s" % (f, href.sha256(os.path.join(src, "hydrolib", f)))
            for f in ("gcalc_dp.f", "lubrication_dp.f", "subr_dp.f", "z2cl1", "z2cl2", "z2cl3")) + ".",
        "  Compiler %s; %s." % (fc, lapack),
        "Added (a driver of ours, the script's STRAIN_DRIVER, linked with those objects): the strain",
        "  right-hand side.  HYDROLIB solves T y = S M^1/2 c0 (T = I + S M^1/2 G M^1/2 S, S = Z0^1/2 the",
        "  single-sphere friction root /zm/ zs, M^1/2 = /tdf/ trms the traceless-tensor metric root),",
        "  c0 the incident velocity multipoles (ambient minus rigid motion); its rigid-motion columns use",
        "  c0 = -U (rank 1, sigma 0) and -2 Omega (rank 1, sigma 1) and give its friction matrix.  The",
        "  rank-2 sigma-0 multipole of u = E.(r - R_i) is E (z(1,1) = -5/3 = -(20/3) pi eta a^3, the",
        "  Einstein stresslet, as z(0,1) = -3/2 is the Stokes drag), sigma 2 zero; the driver puts",
        "  zs(1,1) M^1/2 E, zs(1,4) M^1/2 E into every sphere's rank-2 sigma-0, sigma-2 slots and solves",
        "  with HYDROLIB's own Cholesky factor: Phi = hydrodynamic (F, T) on the spheres held fixed",
        "  (translating with v0 at their centres, not rotating) in the pure strain E.",
        "  Strain lubrication, as HYDROLIB's lubrication_dp.f for FT: for pairs with |r| <= 4, 3.8, 3, 2.6",
        "  (lmax 0..3) Phi += exact pair drive - HYDROLIB's order-L drive of the isolated pair (the driver",
        "  on the two spheres, no lubrication); exact = fibflow's fib_lub_strain_exact (X^G, Y^G, Y^H) in",
        "  fib_lub_strain_drive's formula, with 4 pi eta a^2 = 1, 8 pi eta a^3 = 2 here.  zeta = HYDROLIB's",
        "  friction with its FT lubrication (LUBRICATION on) in every 'lub 1' case; 'lub 0' = neither;",
        "  'lub 2' (diagnostic) = Phi as lub 1, zeta = lub 0's + for the same pairs (exact FT pair friction,",
        "  fibflow's fib_lub_pair_matrix / 4, minus HYDROLIB's isolated pair): HYDROLIB's patch without its",
        "  interpolated tables (which alone move the lub 1 velocities by up to 1e-4 of the disturbance).",
        "  Mapping check: that exact pair friction equals HYDROLIB's at s = 5, lmax 3, no lub, to %.1e." % pfc,
        "Units: HYDROLIB's, radius a = 1, eta = 1/(4 pi).  fibflow (a = 1/2, eta = 1/pi) at the same gdot:",
        "  positions and velocities x2 (fibflow -> here), forces unchanged, torques x2, rates unchanged.",
        "Conventions: (F, T)_hydro = zeta (v0 - U, rot(v0)/2 - Omega) + Phi; torque-free beads under",
        "  external forces F: (U - U_inf, Omega - Omega_inf) = zeta^-1 ((F, 0) + Phi), U_inf = v0(centres),",
        "  Omega_inf = rot(v0)/2.  Flow: simple shear v0 = gdot z x^ (E_xz = E_zx = gdot/2,",
        "  Omega_inf = (0, gdot/2, 0)).  lmax = HYDROLIB's l_max, L = lmax + 1; lmax 0 has no rank-2",
        "  unknowns (no strain response beyond lubrication), not tabulated.",
        "Validation (no lubrication, s = r/a = 20, shear gdot = 1): A, B against Batchelor & Green's",
        "  far-field series (tests/check_lub_flow.c bg_A_far, bg_B_far); 'generic' = max |(U2 - U1) -",
        "  BG's -[A dd + B (I - dd)].E.r| / max|E.r| for the pair along a random direction in the rotated",
        "  shear (orientation independence of the rank-2 components):",
    ]
    for lm, s, A, B, Ab, Bb, orel in val:
        h.append("  lmax %d: A %s (BG %s, rel %.2e)  B %s (BG %s, rel %.2e)  generic %.2e"
                 % (lm, g(A), g(Ab), A / Ab - 1, g(B), g(Bb), B / Bb - 1, orel))
    h += [
        "Two spheres along x without lubrication, HYDROLIB's order-L strain drive in the combinations",
        "  gx = X^G_11 - X^G_12, gy = Y^G_11 - Y^G_12, hy = Y^H_11 + Y^H_12 (from F_0x in E = diag(1, -1/2,",
        "  -1/2) and F_0z, -T_0y/2 in the shear) against fibflow's exact functions; 'sym' = the largest",
        "  |F_1 + F_0|, |T_1 - T_0| (point reflection):",
    ]
    for srow, lm, got, exact, sym in pf:
        h.append("  s %s lmax %d: gx %s gy %s hy %s (exact %s %s %s; rel %.2e %.2e %.2e) sym %.1e"
                 % ((g(srow), lm) + tuple(g(v) for v in got) + tuple(g(v) for v in exact)
                    + tuple(a / b - 1 for a, b in zip(got, exact)) + (sym,)))
    r_ff, t300, kframe, nframes, F, pos, res_d = dcase
    h += [
        "Cases (pairs: lub 1, with the lub 0 A, B on the case line; chains and seed: lub 1, 0 and 2):",
        "  pair: sphere 0 at the origin, sphere 1 at (s, 0, s)/sqrt2 ('diag') or (s, 0, 0) ('x'), shear",
        "    gdot = 1, force-free: A = 1 - (U1 - U0).r^/(s/2) from diag, B = -(U1 - U0)_z/(s/2) from x",
        "    (tests/check_lub_flow.c rung_AB); exact A, B from fibflow's exact functions (exact_AB);",
        "    nolub_A, nolub_B the same without any lubrication (HYDROLIB's multipoles alone).  float64",
        "    distances of diag (as lubrication_dp.f computes them): " + ", ".join(
            "%s %s" % (g(s), g(pair_distance([0.0, 0.0, 0.0], [s / math.sqrt(2.0), 0.0, s / math.sqrt(2.0)])))
            for s in (2.1, 3.0, 5.0)) + "; s = 3 is inside lmax 2's cutoff 3 in both",
        "    orientations (patched), outside lmax 3's 2.6 (multipoles alone: A off by 2.5e-3 there).",
        "    Lines: U and Omega of both spheres in each orientation.",
        "  chain20 tilt 0 / 30: 20 spheres at 2.1 i (cos t, 0, sin t), i = 0..19, shear gdot = 1,",
        "    force-free: rot = (R_x dR_z - R_z dR_x)/|R|^2, stretch = (R.dR)/|R|^2, R = r_19 - r_0,",
        "    dR = U_19 - U_0; then U, Omega per sphere.",
        "  seed: frame %d of %d (t = %s) of `fibflow --set channel.walls=0 --set flow.type=shear" % (kframe, nframes, g(t300)),
        "    --set flow.shear_rate=0.032 --set run.max_flips=1 --set model.rung=rpy` (/particles/fiber/",
        "    position/value[%d]): the run ends at the flip (end-to-end vector perpendicular to the flow," % kframe,
        "    mid-tumble; dt_out 10 gives 91 frames, so there is no frame 300); positions here = 2 x",
        "    fibflow's (fibflow's = r/2 of the lines below); F = fibflow's spring + bending forces",
        "    (python Scene(keys).forces(r), f0 = the force unit here), shear gdot = 0.032; per sphere:",
        "    position, F, U, Omega (HYDROLIB units; fibflow's velocity = U/2).",
        "Format: 'case NAME lmax l ...' lines, then the numbers named on that line (%.17g).",
    ]
    with open(path, "w") as fh:
        fh.write("".join("# " + l + "\n" for l in h))
        for s, lm, A, B, Ae, Be, Ud, Ux, A0, B0 in res_a:
            fh.write("case pair s %s lmax %d A %s B %s exact_A %s exact_B %s nolub_A %s nolub_B %s\n"
                     % (g(s), lm, g(A), g(B), g(Ae), g(Be), g(A0), g(B0)))
            for tag, (U, Om) in (("diag", Ud), ("x", Ux)):
                for i in range(2):
                    fh.write("%s %d U %s Omega %s\n" % (tag, i, " ".join(g(v) for v in U[i]),
                                                        " ".join(g(v) for v in Om[i])))
        for tilt, lm, lub, p, w, st, U, Om in res_bc:
            fh.write("case chain20 tilt %s lmax %d lub %d rot %s stretch %s\n"
                     % (g(tilt), lm, lub, g(w), g(st)))
            for i in range(len(p)):
                fh.write("%d r %s U %s Omega %s\n" % (i, " ".join(g(v) for v in p[i]),
                                                     " ".join(g(v) for v in U[i]),
                                                     " ".join(g(v) for v in Om[i])))
        for lm, lub, U, Om in res_d:
            w, st = end_rates(pos, U)
            fh.write("case seed frame %d lmax %d lub %d rot %s stretch %s\n"
                     % (kframe, lm, lub, g(w), g(st)))
            for i in range(len(pos)):
                fh.write("%d r %s F %s U %s Omega %s\n" % (
                    i, " ".join(g(v) for v in pos[i]), " ".join(g(v) for v in F[i]),
                    " ".join(g(v) for v in U[i]), " ".join(g(v) for v in Om[i])))


if __name__ == "__main__":
    main()
