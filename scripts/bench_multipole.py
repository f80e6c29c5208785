#!/usr/bin/env python3
"""The multipole rung's trade in unbounded shear: tumbling time and CPU per order L.

    python3 scripts/bench_multipole.py --fibflow build/release/fibflow --out-dir out/bench

Runs `fibflow` on the seed fiber (N = 20, k = 10, A = 0.5, l0 = 1.05, straight along the flow)
in unbounded simple shear at the default scene's local shear rate (channel.walls = 0,
flow.type = shear, flow.shear_rate = 0.032) to 3 flips, under `rpy`, `lub` and `multipole` at
orders L = 1 .. 5 (L = 5 alone takes ~11 min), two runs at a time, and reports the flip-to-flip times tau1, tau2, CPU
seconds and RHS calls.  The reference is HYDROLIB (K. Hinsen's multipole + lubrication code,
github.com/khinsen/HYDROLIB; Hinsen, Comput. Phys. Commun. 88, 327, 1995) as run for issue 17
of this project by its author, with HYDROLIB's strain response added through its own multipole
system and its lubrication cutoffs: tau = 2310.8, 2265.9, 2297.8 at L = 2, 3, 4 (its l_max =
1, 2, 3).  Those three tumbling times are quoted, not rebuilt here (no time integrator was put
around HYDROLIB); what was rebuilt is HYDROLIB's friction (scripts/derive/hydrolib_reference.py)
and its strain response (scripts/derive/hydrolib_strain.py): the rung's velocities equal
HYDROLIB's on chains and on the seed fiber's flip frame to 3e-9 at every order without
lubrication (tests/check_multipole.c).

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
HYDROLIB_TAU = {2: 2310.8, 3: 2265.9, 4: 2297.8}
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
