#!/usr/bin/env python3
"""The seed fiber's tumbling time in unbounded shear with HYDROLIB's velocities: an independent
reference for fibflow's `multipole` rung (the tau the README quotes from issue 17).

    python3 scripts/derive/hydrolib_tau.py --hydrolib DIR [--lmax 2 1 3] [--out PATH]
    python3 scripts/derive/hydrolib_tau.py --rpy          (the integrator on fibflow's rpy rung)
    python3 scripts/derive/hydrolib_tau.py --hydrolib DIR --check   (server vs hydrolib_strain.txt)

DIR is an unpacked HYDROLIB checkout (K. Hinsen, https://github.com/khinsen/HYDROLIB, commit
c0e7834a17c7046a6e4c0a27b980aaf5919aecd5, BSD licence; the directory holding hydrolib/), e.g.
`git -C MIRROR archive HEAD | tar -x -C DIR`.  HYDROLIB implements the multipole method of
B. Cichocki, B. U. Felderhof, K. Hinsen, E. Wajnryb and J. Blawzdziewicz, J. Chem. Phys. 100,
3780 (1994), as described in K. Hinsen, Comput. Phys. Commun. 88, 327 (1995).  Needs gfortran,
LAPACK, numpy, scipy (else a Dormand-Prince 5(4) of our own) and fibflow built (`make`):
build/release/libfibflow.so (bead forces, exact two-sphere strain functions, the rpy rung).

Nothing of HYDROLIB is copied into this repository and its sources are not patched: its library
objects are compiled in a temporary directory exactly as scripts/derive/hydrolib_reference.py
does, and linked with SERVER below, a Fortran program of ours (the STRAIN_DRIVER of
scripts/derive/hydrolib_strain.py made persistent).  The server loops over requests on stdin:
N positions, N external forces, a 6N strain lubrication correction dPhi and gdot (HYDROLIB units,
radius 1); it calls HYDROLIB's eval (friction zeta, with its FT lubrication when LUBRICATION is
compiled in), forms the strain drive Phi with HYDROLIB's own Cholesky factor (as STRAIN_DRIVER),
solves zeta x = (F, 0) + Phi + dPhi (LAPACK dgesv) and writes U = x_U + gdot z x^, Omega = x_Omega
+ (0, gdot/2, 0) and Phi.  Two servers run: N = 20 with LUBRICATION (the fiber) and N = 2 without
(HYDROLIB's order-L strain drive of an isolated pair).  The strain lubrication is the one of
hydrolib_strain.py ('lub 1'): for pairs with |r| <= 4, 3.8, 3, 2.6 (l_max 0..3, lubrication_dp.f's
cutoffs) dPhi = exact pair drive (fibflow's fib_lub_strain_exact through ctypes, evaluated per
call at the pair's distance; nothing tabulated) - the N = 2 server's Phi for that pair; it is
formed in Python and passed in per call.

Dynamics: torque-free beads, dr/dt = U(r), fibflow units (bead diameter 1; HYDROLIB positions and
velocities = 2 x fibflow's, forces unchanged, the same time unit 1/gdot scale), F = fibflow's
spring + bending forces (python Scene(keys).forces(r)), shear v0 = gdot z x^, gdot = 0.032, from
fibflow's initial straight fiber (Scene(keys).initial_positions()).  Integrator: scipy's
solve_ivp, rtol 1e-8, atol 1e-10, LSODA by default (--method): the springs make the system stiff,
and an explicit method (DOP853, RK45) needs ~36000 evaluations on the rpy rung at these
tolerances against LSODA's ~2200; the implicit steps' Newton iterations use approx_jacobian
(a fibflow rung's mobility x the force Jacobian + the shear: the lub rung's for HYDROLIB, rpy's
for the rpy check), which changes the work, not the solution.  Flips = sign changes of dx = x_N - x_1 located by solve_ivp's event search on the
dense output; tau_k = flip_{k+1} - flip_k.  Before the HYDROLIB runs, the script checks the
server against tests/data/hydrolib_strain.txt (seed frame, lub 1) and the integrator and flip
search on fibflow's rpy rung (against fibflow's tau_1, a DOP853 run at rtol 1e-11 and the
fibflow CLI's own run at its default and at tight tolerances).
Without scipy a Dormand-Prince 5(4) of ours is used (explicit: slow here).
"""

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import hydrolib_reference as href  # noqa: E402  (HYDROLIB build recipe)
import hydrolib_strain as hstr     # noqa: E402  (exact strain drive, cutoffs, pair distance)

REPO = os.path.dirname(os.path.dirname(HERE))
OUT = os.path.join(REPO, "tests", "data", "hydrolib_tau.txt")
LIBFIB = os.path.join(REPO, "build", "release", "libfibflow.so")
STRAIN_TXT = os.path.join(REPO, "tests", "data", "hydrolib_strain.txt")
GDOT = 0.032
KEYS = {"channel.walls": "0", "flow.type": "shear", "flow.shear_rate": "%g" % GDOT,
        "run.max_flips": "3", "model.rung": "rpy"}
N_FLIPS = 3

# --- our server (the extension; HYDROLIB's objects unmodified) ------------------------------
SERVER = ("""\
c     fibflow scripts/derive/hydrolib_tau.py: a persistent HYDROLIB velocity server.
c     stdin, per request: ncfg (<= 0 ends), then per configuration N lines x y z, N lines
c     Fx Fy Fz, 6N numbers dPhi, gdot.  stdout per configuration: 3N numbers U, 3N Omega,
c     6N Phi (one a line), then the line 'END'.  Anything else on stdout (HYDROLIB's or
c     LAPACK's messages) is an error for the client.
#include "config.h"
#include <subr.f>

      program fserve
""" + hstr.F_DECLS + """\
      double precision f(3,n),dphi(6*n),rhs(6*n),a(6*n,6*n),gd
      integer i,j,k,m,ic,ncfg,info,i0,i2,p,ios
      integer idx(3),ipiv(6*n)

      call init
""" + hstr.F_SLOTS + """\
100   continue
      read(5,*,iostat=ios) ncfg
      if (ios .ne. 0 .or. ncfg .le. 0) goto 900
      do 500 ic = 1,ncfg
      do 10 j = 1,n
         read(5,*) c(0,j),c(1,j),c(2,j)
10    continue
      do 11 j = 1,n
         read(5,*) f(1,j),f(2,j),f(3,j)
11    continue
      read(5,*) (dphi(j), j=1,6*n)
      read(5,*) gd
c     simple shear v0 = gd z x^: E_xz = E_zx = gd/2
      do 12 i = 1,3
         do 13 j = 1,3
            e(i,j) = 0.d0
13       continue
12    continue
      e(1,3) = 0.5d0*gd
      e(3,1) = 0.5d0*gd
c     HYDROLIB's own evaluation: friction in /frict/ (+ its FT lubrication if compiled in),
c     the Cholesky factor of T = I + S M^1/2 G M^1/2 S in the blank common t
      call eval
      do 40 j = 1,n*dims
         w(j) = 0.d0
40    continue
      if (lm .ge. 1) then
""" + hstr.F_STRAIN + """\
c     torque-free spheres under F: zeta (U - U_inf, Omega - Omega_inf) = (F, 0) + Phi + dPhi
      do 90 j = 0,n-1
         do 91 k = 1,3
            rhs(6*j+k) = f(k,j+1) + phi(6*j+k) + dphi(6*j+k)
            rhs(6*j+3+k) = phi(6*j+3+k) + dphi(6*j+3+k)
91       continue
90    continue
      do 92 i = 1,6*n
         do 93 j = 1,6*n
            a(i,j) = fr(i,j)
93       continue
92    continue
      call dgesv(6*n,1,a,6*n,ipiv,rhs,6*n,info)
      if (info .ne. 0) print *,'Error during velocity solution',info
      do 94 j = 0,n-1
         write(6,'(ES26.17E3)') rhs(6*j+1) + gd*c(2,j+1)
         write(6,'(ES26.17E3)') rhs(6*j+2)
         write(6,'(ES26.17E3)') rhs(6*j+3)
94    continue
      do 95 j = 0,n-1
         write(6,'(ES26.17E3)') rhs(6*j+4)
         write(6,'(ES26.17E3)') rhs(6*j+5) + 0.5d0*gd
         write(6,'(ES26.17E3)') rhs(6*j+6)
95    continue
      do 96 j = 1,6*n
         write(6,'(ES26.17E3)') phi(j)
96    continue
500   continue
      write(6,'(A)') 'END'
      flush(6)
      goto 100
900   continue
      end
""")


class Server:
    """One persistent HYDROLIB process (N spheres, l_max lm, FT lubrication on or off)."""

    def __init__(self, lib, tmp, np_, lm, lub):
        self.n = np_
        d = os.path.join(tmp, "serve_n%d_l%d_u%d" % (np_, lm, lub))
        os.mkdir(d)
        with open(os.path.join(d, "config.h"), "w") as fh:
            fh.write(href.CONFIG_TEMPLATE.format(np=np_, lm=lm, rigid="undef",
                                                 lub="define" if lub else "undef"))
        with open(os.path.join(d, "fserve.f"), "w") as fh:
            fh.write(SERVER)
        href.run(["gfortran"] + href.FFLAGS + ["-I" + lib, "-I.", "-DDPSOURCE", "fserve.f",
                                               os.path.join(lib, "gcalc%d.o" % lm),
                                               os.path.join(lib, "lubrication.o")]
                 + href.LINK + ["-o", "fserve"], d)
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
        self.p = subprocess.Popen(["./fserve"], cwd=d, stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True, bufsize=1 << 16, env=env)

    def solve(self, confs, gdot):
        """confs: list of (pos (n,3), F (n,3), dPhi (6n)); returns [(U, Omega, Phi)]."""
        g = lambda v: "%.17g" % v  # noqa: E731
        out = ["%d" % len(confs)]
        for pos, F, dphi in confs:
            out += ["%s %s %s" % tuple(map(g, p)) for p in pos]
            out += ["%s %s %s" % tuple(map(g, f)) for f in F]
            out.append(" ".join(map(g, dphi)))
            out.append(g(gdot))
        self.p.stdin.write("\n".join(out) + "\n")
        self.p.stdin.flush()
        n = self.n
        m = 12 * n * len(confs)
        vals = []
        while True:
            line = self.p.stdout.readline()
            if not line:
                sys.exit("HYDROLIB server ended")
            s = line.strip()
            if s == "END":
                break
            try:
                vals.append(float(s))
            except ValueError:
                sys.exit("HYDROLIB server printed: " + s)
        if len(vals) != m:
            sys.exit("HYDROLIB server: %d numbers, %d expected" % (len(vals), m))
        v = np.array(vals).reshape(len(confs), 12 * n)
        return [(b[:3 * n].reshape(n, 3), b[3 * n:6 * n].reshape(n, 3), b[6 * n:]) for b in v]

    def close(self):
        try:
            self.p.stdin.write("0\n")
            self.p.stdin.close()
            self.p.wait(10)
        except Exception:
            self.p.kill()


class Build:
    """HYDROLIB's library objects, compiled once in a temporary directory."""

    def __init__(self, src):
        self.tmp = tempfile.mkdtemp(prefix="hltau")
        self.lib = href.build_library(src, self.tmp)

    def close(self):
        shutil.rmtree(self.tmp)


class HydrolibVelocity:
    """U, Omega (HYDROLIB units) of torque-free spheres under F in shear, 'lub 1' of
    hydrolib_strain.py: HYDROLIB's friction with its FT lubrication, its strain drive, and the
    strain lubrication patch (exact - HYDROLIB's isolated pair) for pairs within the cutoff."""

    def __init__(self, build, lm, n):
        self.tmp = tempfile.mkdtemp(prefix="srv", dir=build.tmp)
        self.lm = lm
        self.main = Server(build.lib, self.tmp, n, lm, 1)
        self.pair = Server(build.lib, self.tmp, 2, lm, 0)
        self.ex = hstr.Exact(LIBFIB)
        self.calls = 0

    def close(self):
        self.main.close()
        self.pair.close()

    def __call__(self, pos, F, gdot):
        self.calls += 1
        n = len(pos)
        E = hstr.shear(gdot)
        where = [(i, j) for i in range(n) for j in range(i + 1, n)
                 if hstr.pair_distance(pos[i], pos[j]) <= hstr.LUB_CUTOFF[self.lm]]
        dphi = np.zeros(6 * n)
        if where:
            z2 = np.zeros((2, 3))
            own = self.pair.solve([(np.array([pos[i], pos[j]]), z2, np.zeros(12))
                                   for i, j in where], gdot)
            for (i, j), (_, _, phi2) in zip(where, own):
                corr = self.ex.drive(pos[i], pos[j], E) - phi2
                dphi[6 * i:6 * i + 6] += corr[:6]
                dphi[6 * j:6 * j + 6] += corr[6:]
        (U, Om, _), = self.main.solve([(pos, F, dphi)], gdot)
        return U, Om


# --- fibflow --------------------------------------------------------------------------------
def scene(rung="rpy", **extra):
    os.environ.setdefault("FIBFLOW_LIB", LIBFIB)
    sys.path.insert(0, os.path.join(REPO, "python"))
    from fibflow.lib import Scene
    keys = dict(KEYS, **{"model.rung": rung})
    keys.update(extra)
    return Scene(keys)


# --- integration and flips ------------------------------------------------------------------
def approx_jacobian(sc, gdot):
    """J ~ M(r) dF/dr + dv0/dr: the mobility of the scene sc's rung (fibflow's `lub` here: its
    near-field lubrication makes it close to HYDROLIB's relative mobility of nearly touching
    beads; rpy's overestimates the bond-stretching rates, and the Newton iterations then cost
    2.5 x more evaluations) times the force Jacobian (central differences of Scene.forces) plus
    the shear.  Only the implicit steps' Newton iterations use it (the stage equations are
    converged with the true right-hand side), so it need not be HYDROLIB's: it changes the work,
    not the solution beyond the tolerances."""
    def jac(t, y):
        r = y.reshape(-1, 3)
        m = y.size
        dF = np.empty((m, m))
        h = 1e-6
        for k in range(m):
            rp, rm = y.copy(), y.copy()
            rp[k] += h
            rm[k] -= h
            dF[:, k] = (sc.forces(rp.reshape(-1, 3)).ravel()
                        - sc.forces(rm.reshape(-1, 3)).ravel()) / (2 * h)
        J = sc.mobility_matrix(r) @ dF
        for i in range(m // 3):
            J[3 * i, 3 * i + 2] += gdot
        return J
    return jac


def integrate(vel, r0, method="DOP853", rtol=1e-8, atol=1e-10, t_max=2e4, log=None, jac=None,
              n_flips=N_FLIPS):
    """dr/dt = vel(r) (r flat, fibflow units) until N_FLIPS zeros of x_N - x_1."""
    n = np.asarray(r0).size // 3
    state = {"nfev": 0, "t0": time.time()}

    def fun(t, y):
        state["nfev"] += 1
        if log and state["nfev"] % 200 == 0:
            log("  t %.1f  evaluations %d  dx %.4f  %.0f s" % (t, state["nfev"],
                                                               y[3 * (n - 1)] - y[0],
                                                               time.time() - state["t0"]))
        return vel(y.reshape(n, 3)).ravel()

    seen = []

    def dx(t, y):
        v = y[3 * (n - 1)] - y[0]
        # progress for a run cut short: the root search's last iterates lie on the flip
        if log and abs(v) < 1e-9 and not any(abs(t - s) < 1e-3 for s in seen):
            seen.append(t)
            log("  flip near t = %.9f (|dx| %.1e)" % (t, abs(v)))
        return v
    dx.terminal = n_flips

    try:
        from scipy.integrate import solve_ivp
    except ImportError:
        solve_ivp = None
    cpu0 = time.process_time()
    if solve_ivp is not None:
        opts = {"jac": jac} if (jac is not None and method in ("BDF", "Radau", "LSODA")) else {}
        sol = solve_ivp(fun, (0.0, t_max), np.asarray(r0, float).ravel(), method=method,
                        rtol=rtol, atol=atol, events=dx, **opts)
        state["njev"] = getattr(sol, "njev", 0)
        flips = list(sol.t_events[0])
        how = "scipy %s solve_ivp" % method
    else:
        flips = own_rk45(fun, dx, np.asarray(r0, float).ravel(), t_max, rtol, atol, n_flips)
        how = "own Dormand-Prince 5(4)"
    return flips, state["nfev"], time.process_time() - cpu0, how


def own_rk45(fun, ev, y, t_max, rtol, atol, n_flips):
    """Dormand-Prince 5(4) with standard step control; zeros of ev by bisection on the
    cubic Hermite interpolant of the step (only used without scipy)."""
    c = [0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1]
    A = [[], [1 / 5], [3 / 40, 9 / 40], [44 / 45, -56 / 15, 32 / 9],
         [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
         [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
         [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]]
    b = np.array(A[6] + [0])
    bs = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
    t, h, flips = 0.0, 1.0, []
    k0 = fun(t, y)
    while t < t_max and len(flips) < n_flips:
        K = [k0]
        for s in range(1, 7):
            K.append(fun(t + c[s] * h, y + h * sum(a * k for a, k in zip(A[s], K))))
        y5 = y + h * sum(bi * k for bi, k in zip(b, K))
        err = h * sum((bi - bsi) * k for bi, bsi, k in zip(b, bs, K))
        sc = atol + rtol * np.maximum(np.abs(y), np.abs(y5))
        en = math.sqrt(np.mean((err / sc) ** 2))
        if en <= 1:
            g0, g1 = ev(t, y), ev(t + h, y5)
            if g0 * g1 < 0:
                y0, f0, f1 = y.copy(), K[0], K[6]
                herm = lambda th: ((1 - th) * y0 + th * y5 + th * (th - 1) * (  # noqa: E731
                    (1 - 2 * th) * (y5 - y0) + (th - 1) * h * f0 + th * h * f1))
                lo, hi = 0.0, 1.0
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if ev(0, herm(mid)) * g0 > 0:
                        lo = mid
                    else:
                        hi = mid
                flips.append(t + 0.5 * (lo + hi) * h)
            t, y, k0 = t + h, y5, K[6]
        h *= min(5.0, max(0.2, 0.9 * en ** -0.2)) if en > 0 else 5.0
    return flips


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hydrolib")
    ap.add_argument("--lmax", type=int, nargs="*", default=[2, 1, 3])
    ap.add_argument("--rpy", action="store_true", help="the integrator on fibflow's rpy rung")
    ap.add_argument("--check", action="store_true", help="server vs hydrolib_strain.txt, seed")
    ap.add_argument("--method", default="LSODA")
    ap.add_argument("--methods", nargs="*", default=["LSODA"])
    ap.add_argument("--rpy-note", default="not given")
    ap.add_argument("--flips", type=int, default=N_FLIPS,
                    help="stop after this many flips (2: tau_1 only)")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-10)
    ap.add_argument("--out", default=OUT)
    args = ap.parse_args()
    sc = scene("rpy")
    r0 = sc.initial_positions()
    n = len(r0)
    log = lambda s: print(s, flush=True)  # noqa: E731
    if args.rpy:
        for meth in args.methods:
            flips, nfev, cpu, how = integrate(lambda r: sc.velocities(r), r0, meth,
                                              rtol=args.rtol, atol=args.atol,
                                              jac=approx_jacobian(sc, GDOT))
            tau = np.diff(flips)
            print("rpy (%s, rtol %g atol %g): flips %s tau %s evaluations %d cpu %.1f s"
                  % (how, args.rtol, args.atol, [float(f) for f in flips],
                     [float(x) for x in tau], nfev, cpu), flush=True)
        return
    src = os.path.abspath(args.hydrolib)
    build = Build(src)
    try:
        run_all(args, build, src, sc, r0, n, log)
    finally:
        build.close()


def run_all(args, build, src, sc, r0, n, log):
    worst = check(build)
    args.check_worst = worst
    if args.check:
        return
    if worst > 1e-12:
        sys.exit("server does not reproduce hydrolib_strain.txt (%.2e)" % worst)
    args.rpy_note = rpy_validation(sc, r0, args, log)
    for lm in args.lmax:
        hv = HydrolibVelocity(build, lm, n)
        ch0 = child_cpu()
        try:
            def vel(r):
                U, _ = hv(2.0 * r, sc.forces(r), GDOT)
                return 0.5 * U
            log("l_max %d: integrating (%s)" % (lm, args.method))
            w0 = time.time()
            flips, nfev, cpu, how = integrate(vel, r0, args.method, rtol=args.rtol,
                                              atol=args.atol, log=log,
                                              jac=approx_jacobian(scene("lub"), GDOT),
                                              n_flips=args.flips)
            wall = time.time() - w0
        finally:
            hv.close()
        cpu_srv = child_cpu() - ch0
        tau = np.diff(flips)
        log("l_max %d: flips %s tau %s evaluations %d (HYDROLIB calls %d) cpu python %.1f s"
            " servers %.1f s wall %.1f s" % (lm, [float(f) for f in flips], [float(x) for x in tau],
                                            nfev, hv.calls, cpu, cpu_srv, wall))
        if len(flips) < args.flips:
            sys.exit("fewer than %d flips" % args.flips)
        append(args.out, src, lm, flips, nfev, hv.calls, cpu, cpu_srv, wall, how, args)


RPY_TAU1 = 2195.4   # fibflow's rpy run of the same keys (README's table; its rtol 1e-7, atol 1e-9)


def rpy_validation(sc, r0, args, log):
    """The same integrator and flip search on fibflow's rpy velocities, against fibflow's own tau_1
    and a tight explicit reference (DOP853, rtol 1e-11, atol 1e-13)."""
    # the Jacobian of the rung integrated (rpy's here): lub's mobility, which suits HYDROLIB's
    # lubricated velocities, makes LSODA take 31000 evaluations on rpy (tau_1 2195.4153)
    jac = approx_jacobian(sc, GDOT)
    f1, n1, _, how = integrate(lambda r: sc.velocities(r), r0, args.method, rtol=args.rtol,
                               atol=args.atol, jac=jac)
    f2, n2, _, how2 = integrate(lambda r: sc.velocities(r), r0, "DOP853", rtol=1e-11, atol=1e-13)
    t1, t2 = np.diff(f1), np.diff(f2)
    cli = [fibflow_tau({}), fibflow_tau({"run.rtol": "1e-10", "run.atol": "1e-12"})]
    note = ("tau_1 %.6f, tau_2 %.6f (%d evaluations); %s at rtol 1e-11 atol 1e-13: %.6f, %.6f (%d);"
            " fibflow's rpy tau_1 %s (README): |diff| %.1e; the fibflow CLI run itself (msbdf):"
            " tau_1, tau_2 %.6f, %.6f at its defaults rtol 1e-7 atol 1e-9, %.6f, %.6f at rtol 1e-10"
            " atol 1e-12" % (t1[0], t1[1], n1, how2, t2[0], t2[1], n2, RPY_TAU1,
                             abs(t1[0] - RPY_TAU1), cli[0][0], cli[0][1], cli[1][0], cli[1][1]))
    log("rpy validation: " + note)
    if abs(t1[0] - RPY_TAU1) > 0.05 or abs(t1[0] - t2[0]) > 1e-3:
        sys.exit("rpy validation failed")
    return note


def fibflow_tau(extra):
    """tau of fibflow's own rpy run of KEYS (build/release/fibflow, its /fibflow/tau)."""
    import h5py
    tmp = tempfile.mkdtemp(prefix="hltau_ff")
    try:
        out = os.path.join(tmp, "rpy.h5")
        keys = dict(KEYS, **extra)
        subprocess.run([os.path.join(REPO, "build", "release", "fibflow")]
                       + sum((["--set", "%s=%s" % kv] for kv in keys.items()), []) + ["-o", out],
                       check=True, capture_output=True, cwd=tmp)
        with h5py.File(out, "r") as f:
            return [float(x) for x in f["/fibflow/tau"][:]]
    finally:
        shutil.rmtree(tmp)


def child_cpu():
    import resource
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def check(build):
    """The server against tests/data/hydrolib_strain.txt's 'case seed ... lub 1' velocities."""
    blocks = {}
    with open(STRAIN_TXT) as fh:
        lines = [l for l in fh if not l.startswith("#")]
    k = 0
    while k < len(lines):
        w = lines[k].split()
        if w[0] == "case" and w[1] == "seed" and w[w.index("lub") + 1] == "1":
            lm = int(w[w.index("lmax") + 1])
            rows = [lines[k + 1 + i].split() for i in range(20)]
            a = np.array([[float(x) for x in r[2:5] + r[6:9] + r[10:13] + r[14:17]] for r in rows])
            blocks[lm] = (w, a)
            k += 21
        else:
            k += 1
    worst = 0.0
    for lm, (w, a) in sorted(blocks.items()):
        hv = HydrolibVelocity(build, lm, 20)
        try:
            U, Om = hv(a[:, 0:3], a[:, 3:6], GDOT)
        finally:
            hv.close()
        dU, dO = np.abs(U - a[:, 6:9]).max(), np.abs(Om - a[:, 9:12]).max()
        worst = max(worst, dU, dO)
        print("check %s: max |U - file| %.2e, max |Omega - file| %.2e (max |U| %.3g)"
              % (" ".join(w[1:8]), dU, dO, np.abs(a[:, 6:9]).max()))
    return worst


def header(src, args):
    fc, lapack = href.toolchain()
    h = [
        "The seed fiber's tumbling time in unbounded shear with HYDROLIB's velocities: a reference for",
        "fibflow's multipole rung (not a build or test input).",
        "Generator: scripts/derive/hydrolib_tau.py --hydrolib DIR (rebuilds this file from a HYDROLIB",
        "checkout and fibflow's build; nothing of HYDROLIB is stored here).",
        "Code: HYDROLIB, K. Hinsen, %s, commit %s (BSD licence); the multipole" % (
            href.HYDROLIB_URL, href.HYDROLIB_COMMIT),
        "  method of Cichocki et al., J. Chem. Phys. 100, 3780 (1994), Hinsen, Comput. Phys. Commun. 88,",
        "  327 (1995).  Library objects unmodified, built as scripts/derive/hydrolib_reference.py does;",
        "  sha256[:16] " + ", ".join("%s %s" % (f, href.sha256(os.path.join(src, "hydrolib", f)))
                                     for f in ("gcalc_dp.f", "lubrication_dp.f", "subr_dp.f", "z2cl1",
                                               "z2cl2", "z2cl3")) + ".",
        "  Compiler %s, flags %s; %s." % (fc, " ".join(href.FFLAGS), lapack),
        "Velocities: hydrolib_strain.py's 'lub 1' (see tests/data/hydrolib_strain.txt's header), from a",
        "  persistent server of ours (the script's SERVER, linked with those objects): HYDROLIB's friction",
        "  zeta with its FT lubrication (LUBRICATION), its strain drive Phi, the strain lubrication patch",
        "  (pairs with |r| <= 4, 3.8, 3, 2.6 radii at l_max 0..3: exact pair drive from fibflow's",
        "  fib_lub_strain_exact, evaluated per call - HYDROLIB's order-L drive of the isolated pair, from a",
        "  second server with N = 2 and no lubrication); torque-free beads under F:",
        "  (U - U_inf, Omega - Omega_inf) = zeta^-1 ((F, 0) + Phi).  The server reproduces hydrolib_strain.txt's",
        "  'case seed frame 90 ... lub 1' U and Omega to %.1e (l_max 1, 2, 3)." % args.check_worst,
        "Dynamics: dr/dt = U(r), fibflow units (bead diameter d = 1, time d/v_m; HYDROLIB's radius 1: its",
        "  positions and velocities = 2 x fibflow's, forces unchanged), F = fibflow's spring + bending",
        "  forces (python Scene(keys).forces), fibflow's initial straight fiber (N = 20, k = 10, A = 0.5,",
        "  l0 = 1.05, centre (0, 0, 15), tilt 0), keys %s," % " ".join("%s=%s" % kv for kv in KEYS.items()),
        "  shear v0 = gdot z x^, gdot = %g." % GDOT,
        "Integrator: scipy %s solve_ivp, rtol %g, atol %g (the system is stiff: explicit DOP853 needs"
        % (args.method, args.rtol, args.atol),
        "  ~36000 evaluations on rpy); the Newton iterations use an approximate Jacobian, fibflow's lub",
        "  rung's mobility x the force Jacobian (central differences) + the shear, which changes the work, not",
        "  the solution.  Flips: zeros of dx = x_N - x_1 (the end-to-end vector's x component), located",
        "  by solve_ivp's event root search on the dense output; tau_k = flip_(k+1) - flip_k (time d/v_m).",
    ]
    h += textwrap.wrap("Integrator validation on fibflow's rpy rung (python Scene.velocities, the "
                       "Jacobian with rpy's mobility): " + args.rpy_note, 98,
                       initial_indent="  ", subsequent_indent="    ")
    h += [
        "Format: one section per run ('# ---- HYDROLIB l_max ... ----', its integrator and tolerances),",
        "  then 'lmax l' flips (3), tau_1, tau_2, evaluations (right-hand sides = HYDROLIB velocity",
        "  calls; the Jacobians are fibflow's), CPU seconds (python incl. forces + the two HYDROLIB",
        "  servers), wall seconds (2-core VM shared with another job).  Default run: --lmax 2 1 3 at",
        "  rtol 1e-8; sections at other tolerances come from --rtol/--atol (integration error check).",
    ]
    return "".join("# " + l + "\n" for l in h)


def append(path, src, lm, flips, nfev, calls, cpu, cpu_srv, wall, how, args):
    g = lambda v: "%.17g" % v  # noqa: E731
    new = not os.path.exists(path)
    with open(path, "a") as fh:
        if new:
            fh.write(header(src, args))
        tau = np.diff(flips)
        fh.write("# ---- HYDROLIB l_max %d (L = %d), lubrication on, %s rtol %g atol %g ----\n"
                 % (lm, lm + 1, how, args.rtol, args.atol))
        fh.write("lmax %d flips %s tau_1 %s tau_2 %s evaluations %d cpu_s %.1f (python %.1f, "
                 "hydrolib %.1f) wall_s %.1f\n" % (lm, " ".join(g(f) for f in flips), g(tau[0]),
                                                   g(tau[1]) if len(tau) > 1 else "not-run",
                                                   nfev, cpu + cpu_srv, cpu, cpu_srv, wall))


if __name__ == "__main__":
    main()
