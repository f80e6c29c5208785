#!/usr/bin/env python3
"""Read fibflow HDF5 output (the H5MD 1.1 layout of doc/model.md section 7).

A *run* is the H5MD root of one simulation: the root of a single-run file, or
``/runs/<id>`` of a sweep file.  Every function takes that run as an
``h5py.Group`` (an ``h5py.File`` is one).  Works with numpy 1.24 and 2.x and
h5py 3.7 and 3.16.

    import fibflow_h5 as fh
    with fh.open_run("out/demo.h5") as run:
        t, z_mid = fh.observable(run, "z_mid", fiber=1)
        print(fh.status(run), fh.tau(run))

String attributes are fixed-length in the files, which h5py returns as
``bytes``; everything here hands back ``str``.  Long texts (scene_text,
command_line) may be stored as a scalar dataset instead of an attribute when
they exceed the attribute size limit; ``text()`` reads both forms.

Command line: ``python3 scripts/fibflow_h5.py FILE [--run ID]`` prints a short
summary of each run in FILE.
"""

import argparse
import sys

import h5py
import numpy as np

OBSERVABLES = ("z_mid", "x_mid", "x_M", "z_M", "dx", "dz", "lag", "lag_path",
               "length", "min_gap", "min_wall")
NORMAL_ENDS = ("t-end", "max-flips")


def decode(v):
    """A plain Python value from an attribute: str for strings (bytes are
    decoded as UTF-8), int/float for numpy scalars, lists for arrays."""
    if isinstance(v, (bytes, np.bytes_)):
        return bytes(v).decode("utf-8", "replace")
    if isinstance(v, np.ndarray):
        if v.shape == ():
            return decode(v[()])
        return [decode(x) for x in v.tolist()]
    if isinstance(v, np.generic):
        return v.item()
    return v


def attrs(obj):
    """All attributes of a group or dataset as a dict of decoded values."""
    return {k: decode(obj.attrs[k]) for k in obj.attrs}


def is_run(group):
    """True if group is the H5MD root of a fibflow run."""
    return isinstance(group, h5py.Group) and "h5md" in group and "particles" in group


def open_run(source, run_id=None):
    """The run at source.

    source: a path (opened read-only; returns the h5py.File, usable in a
    ``with`` statement, when the run is at the file root) or an h5py Group.
    run_id: for a sweep file, the id under /runs (the file is then reachable
    as ``run.file``; close it with ``run.file.close()``)."""
    if isinstance(source, h5py.Group):
        g = source
    else:
        g = h5py.File(source, "r")
    if run_id is not None:
        g = g["runs"][str(run_id)]
    if not is_run(g):
        raise ValueError("%s: no fibflow run here (no h5md and particles groups); "
                         "for a sweep file give run_id" % g.name)
    return g


def run_ids(f):
    """Ids of the runs of a sweep file (its /runs groups), sorted; [] otherwise."""
    if "runs" not in f:
        return []
    return sorted(k for k in f["runs"] if is_run(f["runs"][k]))


class open_runs:
    """Every complete run of a single-run or sweep file, with its parameters:

        with fh.open_runs("out/paper/position.h5") as runs:
            for run, params in runs:
                t, z = fh.observable(run, "z_mid", fiber=1)
                print(params["fiber.z0"], z[-1])

    A context manager: the file stays open inside the ``with`` block.  Runs of a
    sweep file that are not marked complete (killed or interrupted) are left out.
    """

    def __init__(self, path):
        self.file = h5py.File(path, "r")
        ids = run_ids(self.file)
        if ids:
            groups = [self.file["runs"][i] for i in ids]
            groups = [g for g in groups if int(decode(g.attrs.get("complete", 0)) or 0)]
        else:
            groups = [open_run(self.file)]
        self.runs = [(g, parameters(g)) for g in groups]

    def __enter__(self):
        return self.runs

    def __exit__(self, *exc):
        self.file.close()
        return False


def text(group, name):
    """A text stored as attribute or as scalar string dataset (see module doc)."""
    if name in group.attrs:
        return decode(group.attrs[name])
    if name in group and isinstance(group[name], h5py.Dataset):
        return decode(group[name][()])
    raise KeyError("%s has no text %r" % (group.name, name))


def positions(run):
    """(time [F], positions [F, B, 3]) of all beads, units d/v_m and d."""
    p = run["particles/fiber/position"]
    return p["time"][()], p["value"][()]


def fiber_index(run):
    """1-based fiber number of each bead, int array [B]."""
    return run["particles/fiber/fiber_index"][()]


def n_fibers(run):
    return int(run["observables/z_mid/value"].shape[1])


def fiber_positions(run, fiber=1):
    """(time [F], positions [F, N_fiber, 3]) of one fiber's beads."""
    idx = fiber_index(run)
    beads = np.flatnonzero(idx == fiber)
    if beads.size == 0:
        raise KeyError("no fiber %d in %s" % (fiber, run.name))
    p = run["particles/fiber/position"]
    # Beads of a fiber are contiguous: one slice, read lazily.
    return p["time"][()], p["value"][:, int(beads[0]):int(beads[-1]) + 1, :]


def observable_names(run):
    return sorted(run["observables"].keys())


def observable(run, name, fiber=None):
    """(time [F], value) of observable name: value [F, n_fibers], or [F] for
    one fiber (1-based)."""
    g = run["observables"][name]
    if fiber is None:
        return g["time"][()], g["value"][()]
    return g["time"][()], g["value"][:, fiber - 1]


def _fiber_group(run, fiber):
    return run["fibflow/fibers"][str(fiber)]


def flips(run, fiber=1):
    """Flip times of one fiber, d/v_m (may be empty)."""
    return _fiber_group(run, fiber)["flips"][()]


def tau(run, fiber=1):
    """Tumbling times tau_k = flip_{k+1} - flip_k of one fiber (may be empty)."""
    return _fiber_group(run, fiber)["tau"][()]


def fiber_result(run, fiber=1):
    """Everything /fibflow/fibers/<k> holds, as a dict of arrays and floats."""
    g = _fiber_group(run, fiber)
    out = {k: g[k][()] for k in ("flips", "tau", "z_mid_flip", "dz_mid")}
    out.update(attrs(g))
    return out


def summary(run):
    """The /fibflow run summary attributes (status, status_detail, t_final,
    n_steps, n_rhs, n_jac, cpu_s, wall_s) as a dict."""
    return attrs(run["fibflow"])


def status(run):
    """The status word of the run ("t-end", ...; "running" if it never finished)."""
    return decode(run["fibflow"].attrs["status"])


def parameters(run):
    """The resolved scene: {key: value} for every /parameters attribute except
    scene_text and scene_input (int, float or str)."""
    p = attrs(run["parameters"])
    p.pop("scene_text", None)
    p.pop("scene_input", None)
    return p


def scene_text(run):
    """The resolved scene as INI text (every key with its value; a runnable scene file)."""
    return text(run["parameters"], "scene_text")


def scene_input(run):
    """The input as given: the scene file's text, then the command's --set (and -o, ...) lines."""
    return text(run["parameters"], "scene_input")


def provenance(run):
    g = run["parameters/provenance"]
    out = attrs(g)
    if "command_line" not in out and "command_line" in g:
        out["command_line"] = text(g, "command_line")
    return out


def _fmt(x):
    return "%.6g" % x if isinstance(x, float) else str(x)


def describe(run, out=sys.stdout):
    """Print a short human summary of one run."""
    s = summary(run)
    p = parameters(run)
    t, r = run["particles/fiber/position/time"], run["particles/fiber/position/value"]
    w = out.write
    w("run %s\n" % run.name)
    w("  status      %s%s\n" % (s.get("status", "?"),
                               (" (%s)" % s["status_detail"]) if s.get("status_detail") else ""))
    w("  rung        %s   beads %d   fibers %d   frames %d\n"
      % (p.get("model.rung", "?"), r.shape[1], n_fibers(run), r.shape[0]))
    if t.shape[0]:
        w("  time        %s .. %s d/v_m\n" % (_fmt(float(t[0])), _fmt(float(t[-1]))))
    if "n_steps" in s:
        w("  work        %d steps, %d rhs, %d jac, %s s cpu, %s s wall\n"
          % (s["n_steps"], s["n_rhs"], s["n_jac"], _fmt(s["cpu_s"]), _fmt(s["wall_s"])))
    if "fibers" in run["fibflow"]:
        for k in range(1, n_fibers(run) + 1):
            fr = fiber_result(run, k)
            taus = ", ".join(_fmt(float(x)) for x in fr["tau"][:3])
            w("  fiber %-4d  %d flips; tau %s; dz/tau %s; migration %s; lag rate %s\n"
              % (k, fr["flips"].shape[0], taus or "-", _fmt(fr["dz_per_tau"]),
                 _fmt(fr["migration_rate"]), _fmt(fr["lag_rate"])))


def main(argv=None):
    ap = argparse.ArgumentParser(description="Summarise a fibflow HDF5 file.")
    ap.add_argument("file")
    ap.add_argument("--run", help="run id of a sweep file (default: every run)")
    a = ap.parse_args(argv)
    try:
        with h5py.File(a.file, "r") as f:
            if a.run is not None:
                describe(open_run(f, a.run))
            elif is_run(f):
                describe(f)
            else:
                ids = run_ids(f)
                if not ids:
                    print("%s: no fibflow run found" % a.file, file=sys.stderr)
                    return 1
                for i in ids:
                    describe(open_run(f, i))
    except (OSError, KeyError, ValueError) as e:
        print("%s: %s" % (a.file, e), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
