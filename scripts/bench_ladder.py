#!/usr/bin/env python3
"""The measured ladder: every rung on the same scenes, its model error against `lub`.

    python3 scripts/bench_ladder.py --fibflow build/release/fibflow --out-dir out/bench

Runs `fibflow` on three scenes (the embedded default scene; the same at z0 = 5; N = 10 at
z0 = 10), each with run.max_flips = 5, for every rung that accepts them, at the default
tolerances (rtol 1e-7, atol 1e-9) and ten times tighter (rtol 1e-8, atol 1e-10), two runs
at a time.  From each output file: tau1, tau2, the mean dz_mid per tau (flips 2 ... 5, so
three values: doc/model.md section 6), the final lag x_M - v0(z_M) t, CPU seconds and RHS calls.

Written: out/bench/ladder.csv (one row per run) and out/bench/ladder.md (the tables
doc/accuracy.md quotes, "The measured ladder", and the README summarises).  The model error of a rung is its tight-tolerance value against `lub`'s
tight-tolerance value on the same scene; the numerical error is the difference between a
rung's two tolerances, shown so that the model errors can be read as model errors.
"""

import argparse
import concurrent.futures as cf
import csv
import math
import os
import subprocess
import sys
import tempfile

import h5py

SCENES = [
    ("default", []),
    ("z0=5", ["fiber.z0=5"]),
    ("N=10,z0=10", ["fiber.N=10", "fiber.z0=10"]),
]
TOLS = [("1e-7", "1e-9"), ("1e-8", "1e-10")]
REFERENCE = "lub"
QUANTITIES = ("tau1", "tau2", "dz_per_tau", "lag_rate")


def registered_rungs(fibflow):
    """Rung names in registry order, from `fibflow --help`'s rung list."""
    out = subprocess.run([fibflow, "--help"], capture_output=True, text=True, check=True).stdout
    names, inside = [], False
    for line in out.splitlines():
        if line.startswith("Rungs"):
            inside = True
            continue
        if inside:
            if not line.startswith("  "):
                if names:
                    break
                continue
            names.append(line.split()[0])
    return names


def read_run(path):
    with h5py.File(path, "r") as f:
        g = f["fibflow"]
        fb = g["fibers/1"]
        tau = list(fb["tau"][()]) if "tau" in fb else []
        lag = f["observables/lag/value"][()]
        return {
            "status": g.attrs["status"].decode() if isinstance(g.attrs["status"], bytes) else str(g.attrs["status"]),
            "flips": len(fb["flips"][()]) if "flips" in fb else 0,
            "tau1": tau[0] if len(tau) > 0 else math.nan,
            "tau2": tau[1] if len(tau) > 1 else math.nan,
            "dz_per_tau": float(fb.attrs["dz_per_tau"]),
            "lag": float(lag[-1, 0]),
            "lag_rate": float(fb.attrs["lag_rate"]),
            "t_final": float(g.attrs["t_final"]),
            "cpu_s": float(g.attrs["cpu_s"]),
            "n_rhs": int(g.attrs["n_rhs"]),
        }


def one_run(fibflow, tmp, scene, sets, rung, rtol, atol):
    out = os.path.join(tmp, "%s_%s_%s.h5" % (scene.replace("=", "").replace(",", "_"), rung, rtol))
    cmd = [fibflow, "--set", "model.rung=" + rung, "--set", "run.max_flips=5",
           "--set", "run.rtol=" + rtol, "--set", "run.atol=" + atol, "-o", out]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    row = {"scene": scene, "rung": rung, "rtol": rtol}
    if p.returncode == 2 and "model.rung" in p.stderr:
        row["status"] = "refused"
        return row
    if p.returncode not in (0, 1) or not os.path.exists(out):
        row["status"] = "error: " + p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "error"
        return row
    row.update(read_run(out))
    return row


def rel(x, ref):
    """x/ref - 1: for a negative quantity (a lag rate) -50 % means half its size."""
    if not (math.isfinite(x) and math.isfinite(ref)) or ref == 0.0:
        return math.nan
    return x / ref - 1.0


def fmt(x, spec):
    return "–" if not math.isfinite(x) else format(x, spec)


def pct(x):
    return "–" if not math.isfinite(x) else "%+.1f %%" % (100.0 * x)


def tables(rows, rungs):
    by = {(r["scene"], r["rung"], r["rtol"]): r for r in rows}
    loose, tight = TOLS[0][0], TOLS[1][0]
    lines = []
    for scene, _ in SCENES:
        ref = by.get((scene, REFERENCE, tight))
        lines.append("**%s** (model error against `%s` at rtol %s)\n" % (scene, REFERENCE, tight))
        lines.append("| rung | τ1 | τ2 | Δz_mid per τ | lag rate | final lag (at t) | CPU s | RHS calls | "
                     "error τ1 | error τ2 | error Δz/τ | error lag rate | τ1 change at rtol %s |" % tight)
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        refused = []
        for rung in rungs:
            a, b = by.get((scene, rung, loose)), by.get((scene, rung, tight))
            if (b or {}).get("status") == "refused":
                refused.append(rung)
                continue
            if not a or not b or "tau1" not in b:
                why = (b or a or {}).get("status", "not run")
                lines.append("| `%s` | %s |  |  |  |  |  |  |  |  |  |  |  |" % (rung, why))
                continue
            errs = [rel(b[q], ref[q]) if ref and "tau1" in ref else math.nan for q in QUANTITIES]
            lines.append("| `%s` | %s | %s | %s | %s | %s (%.0f) | %.2f | %d | %s | %s | %s | %s | %s |" % (
                rung, fmt(b["tau1"], ".1f"), fmt(b["tau2"], ".1f"), fmt(b["dz_per_tau"], ".4f"),
                fmt(b["lag_rate"], ".2e"), fmt(b["lag"], ".1f"), b["t_final"], b["cpu_s"], b["n_rhs"],
                pct(errs[0]), pct(errs[1]), pct(errs[2]), pct(errs[3]),
                fmt(abs(rel(a["tau1"], b["tau1"])), ".1e")))
        if refused:
            lines.append("\n(refused the scene: %s)" % ", ".join("`%s`" % r for r in refused))
        lines.append("")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fibflow", default="build/release/fibflow")
    ap.add_argument("--out-dir", default="out/bench")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    rungs = registered_rungs(args.fibflow)
    os.makedirs(args.out_dir, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(args.jobs) as ex:
        futs = [ex.submit(one_run, args.fibflow, tmp, sc, sets, rung, rt, at)
                for sc, sets in SCENES for rung in rungs for rt, at in TOLS]
        rows = [f.result() for f in futs]
    keys = ["scene", "rung", "rtol", "status", "flips", "t_final", "lag"] + list(QUANTITIES) + ["cpu_s", "n_rhs"]
    with open(os.path.join(args.out_dir, "ladder.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    text = tables(rows, rungs)
    with open(os.path.join(args.out_dir, "ladder.md"), "w") as fh:
        fh.write(text + "\n")
    print(text)
    bad = [r for r in rows if r.get("status", "").startswith("error")]
    for r in bad:
        print("bench_ladder: %s %s %s: %s" % (r["scene"], r["rung"], r["rtol"], r["status"]), file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
