#!/usr/bin/env python3
"""Where a fibflow run spends its CPU: perf samples split into velocity
evaluations, Jacobian assembly, stepper and linear algebra, output, and start-up
and kernel, for one or more fibflow builds run alternately on the same scene.

    profile_split.py FIBFLOW [FIBFLOW ...] [--repeats 5] [--set key=value ...]

Needs Linux perf (not a dependency of the build or of make check: a by-hand
measurement, e.g. this commit's build against the commit before a change built
from a git worktree).  Each repeat runs every build once (interleaved), with
perf record at 5 kHz; the samples of all repeats are classified by symbol and
shared object:
  velocity   the rungs' kernels (fib_mobility_*, fib_wall_*, fib_rpy_*, the
             fused pair passes mf_*/st_*, flows, bead forces);
  jacobian   the frozen Jacobian (fib_run_jacobian, dense assemblies);
  linalg     GSL (odeiv2 steppers, linalg) and OpenBLAS/LAPACK;
  output     HDF5, zlib and fibflow's writer (fib_h5_*);
  other      start-up (the dynamic loader), the kernel, everything else.
The CPU time of each part is its sample share times the run's CPU time
(/fibflow summary cpu_s is the library's own clock; this uses the process's
user + system time from getrusage, start-up included).
"""
import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile

RULES = (
    ("jacobian", re.compile(r"jacobian|assemble")),
    ("velocity", re.compile(r"^(fib_mobility|fib_wall|fib_rpy|fib_flow|fib_fiber_forces|fib_pair|"
                            r"mf_|st_|wall_geometry|pair_geometry|rpy_|lub_|fib_lub|bond|bend|"
                            r"prepare|soa_)")),
    ("output", re.compile(r"^(H5|fib_h5|deflate|inflate|adler|crc|fletcher)")),
)
LIBS = (("linalg", re.compile(r"libgsl|libopenblas|liblapack|libblas")),
        ("output", re.compile(r"libhdf5|libz\.")),
        ("other", re.compile(r"ld-linux|\[kernel|libc\.|libmpi|libopen-|libpmix|libevent|libhwloc")))


def classify(sym, dso):
    for part, rx in LIBS:
        if rx.search(dso):
            return part
    for part, rx in RULES:
        if rx.search(sym):
            return part
    if sym.startswith("fib_run") or sym.startswith("fib_ode") or sym.startswith("gsl_"):
        return "linalg"
    return "other"


def profile(prog, sets, outdir, k):
    data = os.path.join(outdir, "p%d.data" % k)
    h5 = os.path.join(outdir, "p%d.h5" % k)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    cmd = ["perf", "record", "-q", "-F", "5000", "-o", data, prog, "--quiet", "--force", "-o", h5]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"),
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    rep = subprocess.run(["perf", "report", "-i", data, "--stdio", "--no-children", "-F",
                          "overhead,dso,sym", "--percent-limit", "0"], check=True,
                         capture_output=True, text=True).stdout
    parts = {}
    for line in rep.splitlines():
        m = re.match(r"\s*([0-9.]+)%\s+(\S+)\s+\[[.k]\]\s+(\S+)", line)
        if m:
            p = classify(m.group(3), m.group(2))
            parts[p] = parts.get(p, 0.0) + float(m.group(1)) / 100.0
    return cpu, parts


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("builds", nargs="+")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args()
    order = ("velocity", "jacobian", "linalg", "output", "other")
    tot = {b: {"cpu": [], **{p: [] for p in order}} for b in args.builds}
    with tempfile.TemporaryDirectory() as d:
        for rep in range(args.repeats):
            for k, b in enumerate(args.builds):
                cpu, parts = profile(b, args.set, d, k)
                tot[b]["cpu"].append(cpu)
                for p in order:
                    tot[b][p].append(cpu * parts.get(p, 0.0))
    med = lambda v: sorted(v)[len(v) // 2]
    print("| build | CPU s (median of %d) | " % args.repeats + " | ".join(order) + " |")
    print("|---|---:|" + "---:|" * len(order))
    for b in args.builds:
        print("| %s | %.3f | " % (b, med(tot[b]["cpu"])) +
              " | ".join("%.3f" % med(tot[b][p]) for p in order) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
