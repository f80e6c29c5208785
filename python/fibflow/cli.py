"""The command line: ``python3 -m fibflow summary|describe FILE [--run ID]``.

summary   a sweep file's /summary as an aligned table (swept keys first, a
          row of units); for a single-run file, that run's summary
describe  a short summary of each run in FILE (status, work, flips, tau)
"""

import argparse
import os
import sys

import h5py

from . import h5
from .sweep import sweep_summary


def _fmt(x):
    return "%.6g" % x if isinstance(x, float) else str(x)


def describe(run, out=None):
    """Print a short human summary of one run (an h5py Group, see open_run) to
    out (default sys.stdout): status, rung, sizes, time span in d/v_m, work,
    and per fiber (1-based) its flips, first tumbling times (d/v_m), dz/tau (d),
    migration and lag rates (v_m)."""
    w = (out or sys.stdout).write
    s = h5.summary(run)
    p = h5.parameters(run)
    t, r = run["particles/fiber/position/time"], run["particles/fiber/position/value"]
    w("run %s\n" % run.name)
    w("  status      %s%s\n" % (s.get("status", "?"),
                               (" (%s)" % s["status_detail"]) if s.get("status_detail") else ""))
    w("  rung        %s   beads %d   fibers %d   frames %d\n"
      % (p.get("model.rung", "?"), r.shape[1], h5.n_fibers(run), r.shape[0]))
    if t.shape[0]:
        w("  time        %s .. %s d/v_m\n" % (_fmt(float(t[0])), _fmt(float(t[-1]))))
    if "n_steps" in s:
        w("  work        %d steps, %d rhs, %d jac, %s s cpu, %s s wall\n"
          % (s["n_steps"], s["n_rhs"], s["n_jac"], _fmt(s["cpu_s"]), _fmt(s["wall_s"])))
    if "fibers" in run["fibflow"]:
        for k in range(1, h5.n_fibers(run) + 1):
            fr = h5.fiber_result(run, k)
            taus = ", ".join(_fmt(float(x)) for x in fr["tau"][:3])
            w("  fiber %-4d  %d flips; tau %s; dz/tau %s; migration %s; lag rate %s\n"
              % (k, fr["flips"].shape[0], taus or "-", _fmt(fr["dz_per_tau"]),
                 _fmt(fr["migration_rate"]), _fmt(fr["lag_rate"])))


def _describe_file(f, path, run_id, out):
    if run_id is not None:
        describe(h5.open_run(f, run_id), out)
        return 0
    if h5.is_run(f):
        describe(f, out)
        return 0
    ids = h5.run_ids(f)
    if not ids:
        print("%s: no fibflow run found" % path, file=sys.stderr)
        return 1
    for i in ids:
        describe(h5.open_run(f, i), out)
    return 0


def main(argv=None):
    """Entry point of ``python3 -m fibflow``; returns the exit status (0, or 1
    with one line on stderr for an unreadable file).  For backward
    compatibility a first argument that is not a command means describe."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in ("summary", "describe", "-h", "--help"):
        argv.insert(0, "describe")
    ap = argparse.ArgumentParser(prog="python3 -m fibflow",
                                 description="Summarise a fibflow or fibflow-sweep HDF5 file.")
    sub = ap.add_subparsers(dest="command", required=True)
    ps = sub.add_parser("summary", help="a sweep's /summary as a table with units "
                        "(a single run: its summary)")
    pd = sub.add_parser("describe", help="a short summary of each run")
    for q in (ps, pd):
        q.add_argument("file")
        q.add_argument("--run", help="run id of a sweep file (default: every run)")
    a = ap.parse_args(argv)
    out = sys.stdout
    try:
        with h5py.File(a.file, "r") as f:
            if a.command == "summary" and a.run is None and "summary" in f:
                out.write(sweep_summary(f).format())
                return 0
            return _describe_file(f, a.file, a.run, out)
    except BrokenPipeError:
        # the reader of the table (head, ...) left: not an error of the file;
        # stdout is pointed at /dev/null so the interpreter's final flush is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (OSError, KeyError, ValueError) as e:
        print("%s: %s" % (a.file, e), file=sys.stderr)
        return 1
