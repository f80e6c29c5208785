#!/usr/bin/env python3
"""The Python package fibflow (python/fibflow, README "Python") on files made here.

  - `import fibflow` works from a fresh shell (PYTHONPATH unset, working
    directory outside the repository) and imports this checkout's package:
    the contract of `make deps` (.ci/deps installs python/ editable); the
    import loads no C library.
  - fibers are 1-based: on a run of two fibers (the scene says so) fiber 1
    and 2 are the file's columns 0 and 1, and fiber 0, 3, -1 and 1.0 raise
    ValueError in every per-fiber function.
  - a sweep made with `mpirun -n 2 fibflow-sweep` (two positions, two zipped
    (A, k) pairs, two rungs): every /summary dataset carries fibflow_unit with
    the unit of the README's scene-key table (swept keys) or of doc/output.md
    (result columns); `python3 -m fibflow summary` prints the swept values as
    the first columns, each row equal to its run's own /parameters (read
    with h5py), and a row of those units; the API table says the same.
  - `python3 -m fibflow summary` on a single-run file prints that run's summary.

Prints "pypkg: N passed, M failed"."""

import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from scripttest import Checks

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "python"))
import fibflow  # noqa: E402

BUILD = os.environ.get("BUILD", "build/release")
FIBFLOW = os.environ.get("FIBFLOW", os.path.join(ROOT, BUILD, "fibflow"))
SWEEP = os.environ.get("FIBFLOW_SWEEP", os.path.join(ROOT, BUILD, "fibflow-sweep"))
check = Checks("pypkg")

# Units of the swept keys: the README's scene-key table (the scene's own key
# table writes the same strings); of the result columns: doc/output.md.
UNITS = {"fiber.z0": "d", "fiber.A": "f0 d^2", "fiber.k": "f0/d", "model.rung": "",
         "id": "", "status": "", "n_flips": "1", "tau1": "d/v_m", "tau2": "d/v_m",
         "dz_per_tau": "d", "migration_rate": "v_m", "lag_rate": "v_m", "n_rhs": "1", "cpu_s": "s"}
SWEPT = ["fiber.z0", "fiber.A", "fiber.k", "model.rung"]
# The runs the sweep file below must hold: positions x zipped (A, k) x rungs.
EXPECTED = {(z0, a, k, rung) for z0 in (10.0, 15.0) for a, k in ((0.5, 10.0), (1.0, 20.0))
            for rung in ("free", "rpy")}


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    if p.returncode != 0:
        print("pypkg: command failed (%d): %s\n%s%s" % (p.returncode, " ".join(cmd), p.stdout, p.stderr))
    return p


def pkg_env():
    """The environment of a command that must find this checkout's package."""
    return dict(os.environ, PYTHONPATH=os.path.join(ROOT, "python"))


def check_fresh_import(tmp):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    code = ("import os, fibflow; print(os.path.abspath(fibflow.__file__)); "
            "print(any('libfibflow' in l for l in open('/proc/self/maps')))")
    p = run([sys.executable, "-c", code], cwd=tmp, env=env)
    out = p.stdout.split("\n")
    want = os.path.join(os.path.realpath(ROOT), "python", "fibflow", "__init__.py")
    check(p.returncode == 0, "import fibflow from a fresh shell in %s (run make deps): %s" % (tmp, p.stderr.strip()))
    check(len(out) > 1 and os.path.realpath(out[0]) == want,
          "the imported fibflow is this checkout's (%s), not %r" % (want, out[0]))
    check(len(out) > 1 and out[1] == "False", "import fibflow loads no libfibflow")
    p = run([sys.executable, "-m", "fibflow", "--help"], cwd=tmp, env=env)
    check(p.returncode == 0 and "summary" in p.stdout and "describe" in p.stdout,
          "python3 -m fibflow --help names summary and describe")


def check_fibers(path):
    with h5py.File(path, "r") as f:
        raw = f["observables/z_mid/value"][()]
        check(raw.shape[1] == 2, "the two-fiber run has 2 z_mid columns (%s)" % (raw.shape,))
        run_ = fibflow.open_run(f)
        check(fibflow.n_fibers(run_) == 2, "n_fibers = 2")
        for k in (1, 2):
            _, v = fibflow.observable(run_, "z_mid", fiber=k)
            check(np.array_equal(v, raw[:, k - 1]), "observable fiber=%d is column %d" % (k, k - 1))
            _, r = fibflow.fiber_positions(run_, fiber=k)
            check(r.shape[1] == 8 and np.allclose(r[0, :, 2], 10.0 if k == 1 else 35.0),
                  "fiber_positions(%d) is the fiber at z0 = %s" % (k, 10 if k == 1 else 35))
        for bad in (0, 3, -1, 1.0, True):
            for name, fn in (("observable", lambda b: fibflow.observable(run_, "z_mid", fiber=b)),
                             ("flips", lambda b: fibflow.flips(run_, b)),
                             ("tau", lambda b: fibflow.tau(run_, b)),
                             ("fiber_result", lambda b: fibflow.fiber_result(run_, b)),
                             ("fiber_positions", lambda b: fibflow.fiber_positions(run_, b))):
                try:
                    fn(bad)
                    check(False, "%s(fiber=%r) raises ValueError (it returned)" % (name, bad))
                except ValueError as e:
                    check("1" in str(e) and "2" in str(e),
                          "%s(fiber=%r): the message names the range 1..2: %s" % (name, bad, e))
                except Exception as e:  # noqa: BLE001 -- any other exception is a failure
                    check(False, "%s(fiber=%r) raises ValueError, not %r" % (name, bad, e))


def check_sweep(tmp):
    ini = os.path.join(tmp, "units.ini")
    with open(ini, "w") as f:
        f.write("[fiber]\nN = 6\n\n[run]\nt_end = 100\ndt_out = 10\n\n"
                "[sweep]\nfiber.z0 = 10, 15\nfiber.A = 0.5, 1\nfiber.k = 10, 20\nmodel.rung = free, rpy\n\n"
                "[sweep.zip]\nkeys = fiber.A, fiber.k\n")
    out = os.path.join(tmp, "units.h5")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OPENBLAS_NUM_THREADS="1")
    p = run(["mpirun", "--oversubscribe", "--timeout", "240", "-np", "2", SWEEP, ini, "-o", out, "--quiet"],
            env=env)
    check(p.returncode == 0 and os.path.exists(out), "mpirun -n 2 fibflow-sweep made the sweep file")
    if not os.path.exists(out):
        return
    runs = {}
    with h5py.File(out, "r") as f:
        g = f["summary"]
        check(set(g) == set(UNITS), "the /summary columns (%s)" % sorted(g))
        for c in g:
            u = g[c].attrs.get("fibflow_unit")
            u = u.decode() if isinstance(u, bytes) else u
            check(u == UNITS.get(c), "/summary/%s has fibflow_unit %r (%r)" % (c, UNITS.get(c), u))
        for rid in f["runs"]:
            p_ = f["runs"][rid]["parameters"].attrs
            runs[rid] = tuple(float(p_[k]) for k in SWEPT[:3]) + (p_["model.rung"].decode(),)
    check(set(runs.values()) == EXPECTED, "the runs are the product of the sweep: %s" % sorted(runs.values()))

    p = run([sys.executable, "-m", "fibflow", "summary", out], env=pkg_env(), cwd=tmp)
    lines = p.stdout.rstrip("\n").split("\n")
    check(p.returncode == 0 and len(lines) == 2 + len(EXPECTED),
          "summary prints a header, a units row and %d rows (%d lines)" % (len(EXPECTED), len(lines)))
    if len(lines) < 2:
        return
    head = re.split(r"\s{2,}", lines[0].strip())
    check(head[:4] == SWEPT, "the swept keys are the first columns: %s" % head[:4])
    check(head[-1] == "id", "the run id is a column")
    want_units = ["[%s]" % UNITS[c] for c in head if UNITS.get(c)]
    got_units = re.split(r"\s{2,}", lines[1].strip())
    check(got_units == want_units, "the units row: %s (want %s)" % (got_units, want_units))
    seen = set()
    for ln in lines[2:]:
        cells = ln.split()
        rid = cells[-1]
        if rid not in runs:
            check(False, "row of an unknown run id %r" % rid)
            continue
        row = (float(cells[0]), float(cells[1]), float(cells[2]), cells[3])
        check(row == runs[rid], "row %s: swept values %s = the run's /parameters %s" % (rid, row, runs[rid]))
        seen.add(rid)
    check(seen == set(runs), "one row per run")

    t = fibflow.sweep_summary(out)
    check(t.swept == SWEPT and t.columns[:4] == SWEPT, "sweep_summary: swept keys first (%s)" % t.swept)
    check(len(t) == len(EXPECTED) and t.units["tau1"] == "d/v_m" and t.units["fiber.z0"] == "d",
          "sweep_summary: %d rows, units d/v_m and d" % len(t))
    check(sorted(set(t["fiber.z0"].tolist())) == [10.0, 15.0] and set(t["model.rung"]) == {"free", "rpy"},
          "sweep_summary columns are the swept values")
    with h5py.File(out, "r") as f:
        check(fibflow.sweep_keys(f) == SWEPT and fibflow.zip_keys(f) == ["fiber.A", "fiber.k"],
              "sweep_keys and zip_keys")


def main():
    with tempfile.TemporaryDirectory() as tmp:
        check_fresh_import(tmp)
        ini = os.path.join(tmp, "two.ini")
        with open(ini, "w") as f:
            f.write("[fiber]\nN = 8\nz0 = 10\n\n[fiber.2]\nz0 = 35\n\n[run]\nt_end = 50\n")
        two = os.path.join(tmp, "two.h5")
        p = run([FIBFLOW, ini, "-o", two, "--quiet"])
        check(p.returncode == 0, "the two-fiber run ran")
        if p.returncode == 0:
            check_fibers(two)
            p = run([sys.executable, "-m", "fibflow", "summary", two], env=pkg_env())
            check(p.returncode == 0 and "t-end" in p.stdout and "fiber 2" in p.stdout,
                  "summary of a single run: its status and both fibers: %s" % p.stdout)
        check_sweep(tmp)
    return check.summary()


if __name__ == "__main__":
    sys.exit(main())
