#!/usr/bin/env python3
"""How a run's cost grows with the bead count, and where explicit steppers
overtake msbdf's dense Jacobian: CPU seconds of short runs of several fibers in
the seed's channel for every (N, stepper), medians of interleaved repeats.

    bench_growth.py --fibflow PATH [--ns 10,20,...] [--fibers 4] [--t-end 20]
                    [--steppers msbdf,rkf45,rk8pd] [--rung rpy] [--repeats 3] [--out FILE.md]

The scene: `--fibers` straight fibers of N / fibers beads each (N is the total),
5 d apart around the midplane, tilted 0.01 rad, in the default Poiseuille flow
between two walls, rung `--rung` (default rpy: rpy-wall2's superposed images are
not positive definite for fibers of 100 beads even on the midplane of the 50 d
channel, and its guard ends those runs as solver-failure; doc/accuracy.md,
"Narrow channels"), run.t_end = T (--t-end), one thread, output every
dt_out = T / 4.  msbdf is GSL's implicit multistep stepper with the frozen
Jacobian M dF/dr + grad v0 (a dense 3N x 3N LU per Jacobian, O(N^3)); rkf45 and
rk8pd are explicit (O(N^2) per right-hand side, but more of them as the fiber's
stiffest mode, k mu0, limits their step).  The CPU time is the output's cpu_s.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile

import h5py


def z0(k, fibers, h):
    """Fiber k's height: 5 d apart around the midplane."""
    return h / 2 + 5.0 * (k - (fibers + 1) / 2.0)


def run(fibflow, n_total, fibers, stepper, t_end, path, rung="rpy"):
    per = n_total // fibers
    h = 50.0
    sets = ["fiber.N=%d" % per, "fiber.tilt=0.01", "run.stepper=%s" % stepper, "run.t_end=%g" % t_end,
            "run.dt_out=%g" % (t_end / 4), "run.threads=1", "run.max_steps=0",
            "fiber.z0=%g" % z0(1, fibers, h), "model.rung=%s" % rung]
    for k in range(2, fibers + 1):
        sets.append("fiber.%d.z0=%g" % (k, z0(k, fibers, h)))
    cmd = [fibflow, "--quiet", "--force", "-o", path]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    with h5py.File(path, "r") as f:
        a = f["fibflow"].attrs
        status = a["status"]
        if isinstance(status, bytes):
            status = status.decode()
        return float(a["cpu_s"]), int(a["n_rhs"]), int(a["n_jac"]), str(status)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fibflow", required=True)
    ap.add_argument("--ns", default="20,40,100,200,400,800")
    ap.add_argument("--fibers", type=int, default=4)
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--steppers", default="msbdf,rkf45,rk8pd")
    ap.add_argument("--rung", default="rpy")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="out/bench/growth.md")
    args = ap.parse_args()
    ns = [int(x) for x in args.ns.split(",")]
    steppers = args.steppers.split(",")
    res = {}
    with tempfile.TemporaryDirectory() as d:
        for rep in range(args.repeats):
            for n in ns:
                for st in steppers:
                    res.setdefault((n, st), []).append(
                        run(args.fibflow, n, args.fibers, st, args.t_end, os.path.join(d, "g.h5"), args.rung))
            print("repeat %d/%d done" % (rep + 1, args.repeats), file=sys.stderr)
    lines = ["# Run cost against bead count (%d fibers, t_end = %g, %s, one thread)" % (args.fibers, args.t_end,
                                                                                    args.rung),
             "", "command: %s" % " ".join(sys.argv), "",
             "| N (total) | " + " | ".join("%s CPU s (RHS calls, Jacobians)" % s for s in steppers) +
             " | cheapest |", "|---:|" + "---:|" * (len(steppers) + 1)]
    for n in ns:
        row, best = ["%d" % n], None
        for st in steppers:
            v = res[(n, st)]
            cpu = statistics.median(x[0] for x in v)
            row.append("%.3g (%d, %d)%s" % (cpu, v[0][1], v[0][2], "" if v[0][3] == "t-end" else " " + v[0][3]))
            if best is None or cpu < best[1]:
                best = (st, cpu)
        row.append(best[0])
        lines.append("| " + " | ".join(row) + " |")
    text = "\n".join(lines) + "\n"
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w", encoding="utf-8") as fh:
        fh.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
