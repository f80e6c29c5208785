"""Read fibflow HDF5 output (the H5MD 1.1 layout of doc/model.md section 7).

A *run* is the H5MD root of one simulation: the root of a single-run file, or
``/runs/<id>`` of a sweep file.  Every function takes that run as an
``h5py.Group`` (an ``h5py.File`` is one).  Works with numpy 1.24 and 2.x and
h5py 3.7 and later.

    import fibflow
    with fibflow.open_run("out/demo.h5") as run:
        t, z_mid = fibflow.observable(run, "z_mid", fiber=1)
        print(fibflow.status(run), fibflow.tau(run))

Units are fibflow's reduced units (README "Units"): lengths in bead
diameters d, times in d/v_m.  Fibers are numbered from 1, as in the files
(``fiber_index``, ``/fibflow/fibers/<k>``); a fiber number outside
1..n_fibers raises ValueError.

String attributes are fixed-length in the files, which h5py returns as
``bytes``; everything here hands back ``str``.  Long texts (scene_text,
command_line) may be stored as a scalar dataset instead of an attribute when
they exceed the attribute size limit; ``text()`` reads both forms.
"""

import numbers

import h5py
import numpy as np

OBSERVABLES = ("z_mid", "x_mid", "x_M", "z_M", "dx", "dz", "lag", "lag_path",
               "length", "min_gap", "min_wall")
NORMAL_ENDS = ("t-end", "max-flips")
# The attribute holding a dataset's unit (not H5MD's `unit`: doc/output.md,
# "Units and other readers").
UNIT_ATTR = "fibflow_unit"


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


def unit(dataset):
    """The unit string of a dataset ("d", "d/v_m", "1" for dimensionless, ""
    for text), or None when the file predates unit attributes there."""
    if UNIT_ATTR not in dataset.attrs:
        return None
    return decode(dataset.attrs[UNIT_ATTR])


def is_run(group):
    """True if group is the H5MD root of a fibflow run."""
    return isinstance(group, h5py.Group) and "h5md" in group and "particles" in group


def is_sweep(f):
    """True if f (an open file) is a fibflow-sweep file (/sweep and /runs)."""
    return isinstance(f, h5py.Group) and "sweep" in f and "runs" in f


def open_run(source, run_id=None):
    """The run at source, an h5py Group.

    source: a path (opened read-only; returns the h5py.File, usable in a
    ``with`` statement, when the run is at the file root) or an h5py Group.
    run_id: for a sweep file, the id under /runs (the file is then reachable
    as ``run.file``; close it with ``run.file.close()``)."""
    if isinstance(source, h5py.Group):
        g = source
    else:
        g = h5py.File(source, "r")
    if run_id is not None:
        if "runs" not in g or str(run_id) not in g["runs"]:
            raise ValueError("%s: no run %r (the ids are under /runs of a sweep file)"
                             % (g.file.filename, str(run_id)))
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


def is_complete(run):
    """True for a single run, and for a sweep run marked complete (a killed
    or interrupted sweep run is not: ``--resume`` redoes it)."""
    if run.name == "/":
        return True
    return bool(int(decode(run.attrs.get("complete", 0)) or 0))


class open_runs:
    """Every complete run of a single-run or sweep file, with its parameters:

        with fibflow.open_runs("out/paper/position.h5") as runs:
            for run, params in runs:
                t, z = fibflow.observable(run, "z_mid", fiber=1)
                print(params["fiber.z0"], z[-1])

    A context manager: the file stays open inside the ``with`` block.  Runs of a
    sweep file that are not marked complete (killed or interrupted) are left out.
    """

    def __init__(self, path):
        self.file = h5py.File(path, "r")
        ids = run_ids(self.file)
        if ids:
            groups = [g for g in (self.file["runs"][i] for i in ids) if is_complete(g)]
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
    """(time [F], positions [F, B, 3]) of all beads: time in d/v_m, positions in d."""
    p = run["particles/fiber/position"]
    return p["time"][()], p["value"][()]


def fiber_index(run):
    """1-based fiber number of each bead, int array [B]."""
    return run["particles/fiber/fiber_index"][()]


def n_fibers(run):
    """Number of fibers of the run (fibers are numbered 1..n_fibers)."""
    return int(run["observables/z_mid/value"].shape[1])


def check_fiber(run, fiber):
    """fiber as an int, after checking it is a fiber of run: 1-based, so
    1 <= fiber <= n_fibers(run); ValueError otherwise (0 is not the first
    fiber, and negative numbers do not count from the end)."""
    if isinstance(fiber, bool) or not isinstance(fiber, numbers.Integral):
        raise ValueError("fiber must be an integer from 1 to %d, not %r" % (n_fibers(run), fiber))
    n = n_fibers(run)
    if not 1 <= fiber <= n:
        raise ValueError("fiber %d: %s has %s numbered 1 to %d (fibers are 1-based)"
                         % (fiber, run.name, "1 fiber" if n == 1 else "%d fibers" % n, n))
    return int(fiber)


def fiber_positions(run, fiber=1):
    """(time [F] in d/v_m, positions [F, N_fiber, 3] in d) of one fiber's beads
    (fiber 1-based)."""
    fiber = check_fiber(run, fiber)
    beads = np.flatnonzero(fiber_index(run) == fiber)
    p = run["particles/fiber/position"]
    # Beads of a fiber are contiguous: one slice, read lazily.
    return p["time"][()], p["value"][:, int(beads[0]):int(beads[-1]) + 1, :]


def observable_names(run):
    """Names of the run's observables (doc/output.md, "Observables and frames")."""
    return sorted(run["observables"].keys())


def observable(run, name, fiber=None):
    """(time [F] in d/v_m, value) of observable name (every one is in d, see
    ``observable_unit``): value [F, n_fibers] for fiber None, else [F] for
    that fiber (1-based)."""
    g = run["observables"][name]
    if fiber is None:
        return g["time"][()], g["value"][()]
    fiber = check_fiber(run, fiber)
    return g["time"][()], g["value"][:, fiber - 1]


def observable_unit(run, name):
    """The unit of observable name as the file records it ("d")."""
    return unit(run["observables"][name]["value"])


def _fiber_group(run, fiber):
    return run["fibflow/fibers"][str(check_fiber(run, fiber))]


def flips(run, fiber=1):
    """Flip times of one fiber (1-based), d/v_m (may be empty)."""
    return _fiber_group(run, fiber)["flips"][()]


def tau(run, fiber=1):
    """Tumbling times tau_k = flip_{k+1} - flip_k of one fiber (1-based), d/v_m
    (may be empty)."""
    return _fiber_group(run, fiber)["tau"][()]


def fiber_result(run, fiber=1):
    """Everything /fibflow/fibers/<fiber> holds (fiber 1-based), as a dict:
    flips and tau (d/v_m), z_mid_flip and dz_mid (d), dz_per_tau (d),
    migration_rate and lag_rate (v_m), dz_per_tau_note (str)."""
    g = _fiber_group(run, fiber)
    out = {k: g[k][()] for k in ("flips", "tau", "z_mid_flip", "dz_mid")}
    out.update(attrs(g))
    return out


def summary(run):
    """The /fibflow run summary attributes of one run (status, status_detail,
    t_final in d/v_m, n_steps, n_rhs, n_jac, cpu_s and wall_s in s) as a dict.
    A sweep's table of runs is ``sweep_summary``."""
    return attrs(run["fibflow"])


def status(run):
    """The status word of the run ("t-end", ...; "running" if it never finished)."""
    return decode(run["fibflow"].attrs["status"])


def parameters(run):
    """The resolved scene: {key: value} for every /parameters attribute except
    scene_text and scene_input (int, float or str; units as in the README's
    scene-key table)."""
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
    """/parameters/provenance as a dict of str (version, git revision,
    compiler, library versions, command line, host, UTC date, ...)."""
    g = run["parameters/provenance"]
    out = attrs(g)
    if "command_line" not in out and "command_line" in g:
        out["command_line"] = text(g, "command_line")
    return out
