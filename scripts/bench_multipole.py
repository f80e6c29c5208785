#!/usr/bin/env python3
"""The multipole rung's trade in unbounded shear: tumbling time and CPU per order L.

    python3 scripts/bench_multipole.py --fibflow build/release/fibflow --out-dir out/bench

Runs `fibflow` on the seed fiber (N = 20, k = 10, A = 0.5, l0 = 1.05, straight along the flow)
in unbounded simple shear at the default scene's local shear rate (channel.walls = 0,
flow.type = shear, flow.shear_rate = 0.032) to 3 flips, under `rpy`, `lub` and `multipole` at
orders L = 1 .. 5 (L = 5 alone takes ~11 min), two runs at a time, and reports the flip-to-flip times tau1, tau2, CPU
seconds and RHS calls.  The reference is HYDROLIB (K. Hinsen's multipole + lubrication code,
github.com/khinsen/HYDROLIB; Hinsen, Comput. Phys. Commun. 88, 327, 1995) with its strain
response driven through its own multipole system and its lubrication cutoffs, integrated by
scripts/derive/hydrolib_tau.py (scipy LSODA, rtol 1e-8): the tau_1 of tests/data/hydrolib_tau.txt
at L = 2, 3, 4 (its l_max = 1, 2, 3), read here; issue 17's author found the same (2310.8, 2265.9,
2297.8).  The rung's velocities themselves equal HYDROLIB's on chains and on this fiber's flip
frame to 3e-9 at every order without lubrication (tests/check_multipole.c).

Written: out/bench/multipole.csv and out/bench/multipole.md (the table the README and
doc/accuracy.md quote).
"""

import argparse
import concurrent.futures as cf
import csv
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_ladder  # noqa: E402  (its run reader)

SCENE = ["channel.walls=0", "flow.type=shear", "flow.shear_rate=0.032", "run.max_flips=3"]
HERE = os.path.dirname(os.path.abspath(__file__))
TAU_FILE = os.path.join(HERE, "..", "tests", "data", "hydrolib_tau.txt")


def hydrolib_tau(path=TAU_FILE):
    """{L: tau_1} of HYDROLIB's runs at the file's standard tolerance (rtol 1e-08; the file also
    holds a tighter rerun, marked in its section line)."""
    out, rtol = {}, None
    with open(path) as fh:
        for line in fh:
            if line.startswith("# ----"):
                rtol = line.split("rtol")[1].split()[0] if "rtol" in line else None
            elif line.startswith("lmax") and rtol == "1e-08":
                t = line.split()
                out[int(t[1]) + 1] = float(t[t.index("tau_1") + 1])
    return out


HYDROLIB_TAU = hydrolib_tau()
CASES = [("rpy", None), ("lub", None)] + [("multipole", L) for L in (1, 2, 3, 4, 5)]


def one(fibflow, tmp, rung, L):
    name = rung if L is None else "%s-L%d" % (rung, L)
    out = os.path.join(tmp, name + ".h5")
    sets = SCENE + ["model.rung=" + rung] + ([] if L is None else ["model.multipole_order=%d" % L])
    cmd = [fibflow, "-o", out]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    row = {"rung": name, "L": "" if L is None else L}
    if p.returncode != 0 or not os.path.exists(out):
        row["status"] = "error: " + (p.stderr.strip().splitlines() or ["?"])[-1]
        return row
    row.update(bench_ladder.read_run(out))
    return row


def table(rows):
    """The Markdown table of the runs and the count of runs that did not reach 3 flips.  The
    difference is tau1 against HYDROLIB's tau at the same order (x/ref - 1)."""
    lines = ["| rung | τ1 (flip 1 → 2) | τ2 | HYDROLIB τ, same order | difference | CPU s | RHS calls |",
             "|---|---|---|---|---|---|---|"]
    bad = 0
    for r in rows:
        if r.get("status") != "max-flips":
            bad += 1
        L = r["L"]
        ref = HYDROLIB_TAU.get(L, math.nan) if L != "" else math.nan
        t1 = r.get("tau1", math.nan)
        diff = "–" if not (math.isfinite(ref) and math.isfinite(t1)) else "%+.2f %%" % (100.0 * (t1 / ref - 1.0))
        lines.append("| `%s` | %s | %s | %s | %s | %s | %s |" % (
            r["rung"], bench_ladder.fmt(t1, ".1f"), bench_ladder.fmt(r.get("tau2", math.nan), ".1f"),
            bench_ladder.fmt(ref, ".1f"), diff, bench_ladder.fmt(r.get("cpu_s", math.nan), ".1f"),
            r.get("n_rhs", "–")))
    return "\n".join(lines) + "\n", bad


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fibflow", default="build/release/fibflow")
    ap.add_argument("--out-dir", default="out/bench")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    os.makedirs(args.out_dir, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(args.jobs) as ex:
        # the slowest first, so two workers finish together
        order = sorted(CASES, key=lambda c: -(c[1] or 0))
        rows = {r["rung"]: r for r in ex.map(lambda c: one(args.fibflow, tmp, *c), order)}
    rows = [rows[c[0] if c[1] is None else "%s-L%d" % c] for c in CASES]
    keys = ["rung", "L", "status", "flips", "tau1", "tau2", "cpu_s", "n_rhs"]
    with open(os.path.join(args.out_dir, "multipole.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    text, bad = table(rows)
    with open(os.path.join(args.out_dir, "multipole.md"), "w") as fh:
        fh.write(text)
    print(text)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
