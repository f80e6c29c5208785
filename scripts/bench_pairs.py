#!/usr/bin/env python3
"""Pair-kernel throughput: N^2 bead pairs per second of M.F and of the full
velocity evaluation for every pair rung, instruction-set variant and thread
count, medians of interleaved repeats measured in one run (part of `make bench`).

    bench_pairs.py BENCH_PAIRS [--repeats 5] [--seconds 0.2] [--out FILE.md]
                   [--base OLD_BENCH_PAIRS] [--peer RIGIDMULTIBLOBSWALL_DIR]

BENCH_PAIRS is this build's tests/bench_pairs.c program.  --base adds another
build of the same program (e.g. the commit before a change, built from a git
worktree); --peer adds RigidMultiblobsWall's numba single-wall product
(single_wall_mobility_trans_times_force_numba, stochasticHydroTools/
RigidMultiblobsWall, mobility/mobility_numba.py; numba from pip, one thread) on
the same clouds, after checking that it returns fibflow's rpy-wall1 M.F.
Every repeat runs every configuration once, in the same order, so slow phases
of a shared machine hit all of them alike; the table gives the medians.
"""
import argparse
import importlib.util
import os
import platform
import statistics
import subprocess
import sys
import time

NS = (20, 100, 400, 2000)
RUNGS = ("rpy", "rpy-wall1", "rpy-wall2")


def cpu_model():
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def run_bench(prog, cases, seconds, env_extra):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", **env_extra)
    out = subprocess.run([prog, str(seconds)] + ["%s:%d" % c for c in cases], env=env,
                         check=True, capture_output=True, text=True).stdout
    res = {}
    for line in out.splitlines()[1:]:
        rung, n, op, sec, _ = line.split(",")
        res[(rung, int(n), op)] = float(sec)
    return res


def supported(prog, isa):
    env = dict(os.environ, FIBFLOW_ISA=isa)
    return subprocess.run([prog, "0.001", "rpy:2"], env=env, capture_output=True).returncode == 0


def load_peer(path):
    os.environ["NUMBA_NUM_THREADS"] = "1"
    src = os.path.join(path, "mobility", "mobility_numba.py")
    spec = importlib.util.spec_from_file_location("rmw_mobility_numba", src)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.single_wall_mobility_trans_times_force_numba


def peer_check_and_time(fn, prog, n, seconds):
    import numpy as np
    out = subprocess.run([prog, "--dump", "rpy-wall1:%d" % n], check=True, capture_output=True,
                         text=True).stdout
    data = np.loadtxt(out.splitlines())
    r, f, u = data[:, 0:3].copy(), data[:, 3:6].copy(), data[:, 6:9]
    eta, a, L = 1.0 / np.pi, 0.5, np.zeros(3)  # fibflow's units: mu0 = 1/(6 pi eta a) = 1/3
    got = fn(r.ravel(), f.ravel(), eta, a, L).reshape(n, 3)
    err = float(np.max(np.abs(got - u)) / np.max(np.abs(u)))
    reps, t0 = 0, time.perf_counter()
    while True:
        fn(r.ravel(), f.ravel(), eta, a, L)
        reps += 1
        t1 = time.perf_counter()
        if t1 - t0 >= seconds and reps >= 3:
            return err, (t1 - t0) / reps


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bench")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=0.2)
    ap.add_argument("--base")
    ap.add_argument("--peer")
    ap.add_argument("--out", default="out/bench/pairs.md")
    args = ap.parse_args()

    cases = [(rg, n) for rg in RUNGS for n in NS]
    configs = [("this build, " + isa, args.bench, {"FIBFLOW_ISA": isa, "BENCH_THREADS": "1"})
               for isa in ("scalar", "avx2", "avx512") if supported(args.bench, isa)]
    if (os.cpu_count() or 1) >= 2:
        configs.append(("this build, auto ISA, 2 threads", args.bench,
                        {"FIBFLOW_ISA": "auto", "BENCH_THREADS": "2"}))
    if args.base:
        configs.insert(0, ("base build", args.base, {}))
    peer = load_peer(args.peer) if args.peer else None
    times = {c[0]: {} for c in configs}
    peer_t, peer_err = {}, {}
    if peer:
        for n in NS:  # compile once, check agreement
            peer_err[n], _ = peer_check_and_time(peer, args.bench, n, 0.0)
    for rep in range(args.repeats):
        for name, prog, env in configs:
            for k, v in run_bench(prog, cases, args.seconds, env).items():
                times[name].setdefault(k, []).append(v)
        if peer:
            for n in NS:
                peer_t.setdefault(n, []).append(peer_check_and_time(peer, args.bench, n, args.seconds)[1])
        print("repeat %d/%d done" % (rep + 1, args.repeats), file=sys.stderr)

    med = {name: {k: statistics.median(v) for k, v in d.items()} for name, d in times.items()}
    lines = ["# Pair kernels: N^2 pairs per second (median of %d interleaved repeats)" % args.repeats, "",
             "machine: %s, %d cores; %s; command: %s" % (cpu_model(), os.cpu_count() or 1,
                                                         time.strftime("%Y-%m-%d"), " ".join(sys.argv)),
             "", "Random non-overlapping clouds, a = 1/2, z in [1, 25], number density 0.05 "
             "(tests/bench_pairs.c). N^2 / (seconds per product).", ""]
    ops = [("mf", "M.F"), ("velocity", "full velocity evaluation U = M F + U_amb"),
           ("assemble", "dense assembly of M (the implicit steppers' Jacobian), N <= 400")]
    present = {k[2] for d in med.values() for k in d}
    ops = [o for o in ops if o[0] in present]
    for op, title in ops:
        lines += ["## " + title, "", "| rung | N | " + " | ".join(c[0] for c in configs) +
                  (" | RigidMultiblobsWall numba, 1 thread |" if peer and op == "mf" else " |"),
                  "|---|---:|" + "---:|" * (len(configs) + (1 if peer and op == "mf" else 0))]
        for rg, n in cases:
            row = ["%s" % rg, "%d" % n]
            for name, _, _ in configs:
                t = med[name].get((rg, n, op))
                row.append("%.3g/s (%.3g ms)" % (n * n / t, 1e3 * t) if t else "-")
            if peer and op == "mf":
                row.append("%.3g/s (%.3g ms)" % (n * n / statistics.median(peer_t[n]),
                                                 1e3 * statistics.median(peer_t[n]))
                           if rg == "rpy-wall1" else "")
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")
    if args.base:
        lines += ["## Speed-up over the base build (median time ratios)", "",
                  "| rung | N | op | " + " | ".join(c[0] for c in configs[1:]) + " |",
                  "|---|---:|---|" + "---:|" * (len(configs) - 1)]
        for rg, n in cases:
            for op in (o[0] for o in ops):
                if (rg, n, op) not in med["base build"]:
                    continue
                b = med["base build"][(rg, n, op)]
                lines.append("| %s | %d | %s | " % (rg, n, op) + " | ".join(
                    "%.2f" % (b / med[c[0]][(rg, n, op)]) for c in configs[1:]) + " |")
        lines.append("")
    if peer:
        best = configs[-2][0] if len(configs) > 1 and "2 threads" in configs[-1][0] else configs[-1][0]
        lines += ["## rpy-wall1 M.F against RigidMultiblobsWall (1 thread each)", "",
                  "| N | max rel. difference of U | peer pairs/s | fibflow (%s) pairs/s | fibflow / peer |" % best,
                  "|---:|---:|---:|---:|---:|"]
        for n in NS:
            tp, tf = statistics.median(peer_t[n]), med[best][("rpy-wall1", n, "mf")]
            lines.append("| %d | %.1e | %.3g | %.3g | %.2f |" % (n, peer_err[n], n * n / tp, n * n / tf, tp / tf))
        lines.append("")
    text = "\n".join(lines)
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w", encoding="utf-8") as fh:
        fh.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
