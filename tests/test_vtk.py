#!/usr/bin/env python3
"""scripts/fibflow_vtk.py read back by meshio, against the HDF5 file (h5py).

Runs $FIBFLOW (default build/release/fibflow) on a short scene with two fibers of
different lengths (6 and 4 beads), writes the VTK series with the script, and
checks every frame that meshio reads: points equal to /particles/fiber/position
(exactly: the series stores float64), the TimeValue field and the .series time
equal to position/time, the point fields fiber (= fiber_index) and bead, and the
bond cells, expected from the two fibers' N alone.  Also: --every, the refusal
to overwrite and --force, a sweep-like file's runs, and that the frame check
does catch a frame whose beads were swapped.  Prints "vtk: N passed, M failed".
"""

import json
import os
import subprocess
import sys
import tempfile

from scripttest import Checks

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCRIPT = os.path.join(ROOT, "scripts", "fibflow_vtk.py")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
checks = Checks("vtk")


def check(cond, what):
    """One check (see scripttest.Checks); returns whether it passed."""
    checks(bool(cond), what)
    return bool(cond)


try:
    import h5py
    import meshio
    import numpy as np

    import fibflow_vtk
except ImportError as e:
    check(False, "import h5py, meshio, numpy, scripts/fibflow_vtk.py: %s" % e)
    sys.exit(checks.summary())

N1, N2 = 6, 4  # beads of fiber 1 and fiber 2 in the scene below


def fibflow_program():
    prog = os.environ.get("FIBFLOW", "build/release/fibflow")
    if not os.path.isabs(prog) and not os.path.exists(prog):
        prog = os.path.join(ROOT, prog)
    return prog


def run(cmd):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          universal_newlines=True, timeout=600)


def tool(*args):
    return run([sys.executable, SCRIPT] + list(args))


def expected_topology():
    """Fields and bonds of the scene, from N1 and N2 only."""
    fiber = np.array([1] * N1 + [2] * N2)
    bead = np.concatenate([np.arange(1, N1 + 1), np.arange(1, N2 + 1)])
    pairs = [(i, i + 1) for i in range(N1 - 1)] + [(N1 + i, N1 + i + 1) for i in range(N2 - 1)]
    return fiber, bead, np.array(pairs)


def frame_errors(m, value, t):
    """What differs between one meshio mesh and the HDF5 frame (value [B, 3], t)."""
    fiber, bead, pairs = expected_topology()
    err = []
    if m.points.shape != value.shape or not np.array_equal(m.points, value):
        err.append("points differ from position/value")
    if not np.array_equal(m.point_data.get("fiber"), fiber):
        err.append("point field fiber %s" % m.point_data.get("fiber"))
    if not np.array_equal(m.point_data.get("bead"), bead):
        err.append("point field bead %s" % m.point_data.get("bead"))
    if len(m.cells) != 1 or m.cells[0].type != "line" or \
            not np.array_equal(m.cells[0].data, pairs):
        err.append("cells %s" % [(c.type, c.data.tolist()) for c in m.cells])
    cf = m.cell_data.get("fiber")
    if cf is None or len(cf) != 1 or not np.array_equal(cf[0], fiber[pairs[:, 0]]):
        err.append("cell field fiber %s" % cf)
    tv = m.field_data.get("TimeValue")
    if tv is None or np.asarray(tv).ravel().tolist() != [t]:
        err.append("TimeValue %s, want %r" % (tv, t))
    return err


def check_series(series, h5path, frames, what, run_group=None):
    """The series at `series` holds exactly the HDF5 frames `frames` (None: all)."""
    with h5py.File(h5path, "r") as f:
        g = f if run_group is None else f[run_group]
        value = g["particles/fiber/position/value"][()]
        times = g["particles/fiber/position/time"][()]
        check(np.array_equal(g["particles/fiber/fiber_index"][()], expected_topology()[0]),
              "%s: the HDF5 file has fibers of %d and %d beads" % (what, N1, N2))
    if frames is None:
        frames = list(range(value.shape[0]))
    if not check(os.path.isfile(series), "%s: %s written" % (what, series)):
        return
    with open(series) as fp:
        meta = json.load(fp)
    files = meta.get("files", [])
    check(meta.get("file-series-version") == "1.0", "%s: file-series-version" % what)
    check(len(files) == len(frames), "%s: %d frames listed, want %d" % (what, len(files), len(frames)))
    check([e.get("time") for e in files] == [float(times[k]) for k in frames],
          "%s: .series times equal position/time" % what)
    bad = []
    for e, k in zip(files, frames):
        path = os.path.join(os.path.dirname(series), e["name"])
        if not e["name"].endswith("_%06d.vtu" % k):
            bad.append("%s is not frame %d" % (e["name"], k))
            continue
        bad += ["frame %d: %s" % (k, x)
                for x in frame_errors(meshio.read(path), value[k], float(times[k]))]
    check(not bad, "%s: every frame read by meshio equals the HDF5 frame: %s" % (what, bad[:5]))


def main():
    prog = fibflow_program()
    if not check(os.access(prog, os.X_OK), "the program %s exists" % prog):
        return checks.summary()
    # The helpers on a hand-made fiber_index (3 fibers of 3, 2, 3 beads).
    idx = np.array([1, 1, 1, 2, 2, 3, 3, 3])
    check(fibflow_vtk.bonds(idx).tolist() == [[0, 1], [1, 2], [3, 4], [5, 6], [6, 7]],
          "bonds() of 3 fibers: %s" % fibflow_vtk.bonds(idx).tolist())
    check(fibflow_vtk.bead_numbers(idx).tolist() == [1, 2, 3, 1, 2, 1, 2, 3],
          "bead_numbers() of 3 fibers: %s" % fibflow_vtk.bead_numbers(idx).tolist())
    with tempfile.TemporaryDirectory(prefix="vtk.") as tmp:
        h5 = os.path.join(tmp, "two.h5")
        cp = run([prog, "--set", "fiber.N=%d" % N1, "--set", "fiber.z0=20",
                  "--set", "fiber.2.N=%d" % N2, "--set", "fiber.2.z0=30", "--set", "fiber.2.x0=5",
                  "--set", "fiber.2.tilt=0.5", "--set", "run.t_end=50", "--set", "run.dt_out=5",
                  "-o", h5, "--quiet"])
        if not check(cp.returncode == 0 and os.path.exists(h5),
                     "fibflow two-fiber run: rc %d %s" % (cp.returncode, cp.stderr[-300:])):
            return checks.summary()
        with h5py.File(h5, "r") as f:
            v = f["particles/fiber/position/value"][()]
        nf = v.shape[0]
        check(nf == 11, "11 frames in the run (t = 0, 5, ..., 50): %d" % nf)
        # The beads move between frames, so a frame written under the wrong number fails.
        check(all(np.max(np.abs(v[k + 1] - v[k])) > 1e-3 for k in range(nf - 1)),
              "every frame differs from the one before")

        series = os.path.join(tmp, "two.vtu.series")
        cp = tool(h5)
        check(cp.returncode == 0, "fibflow_vtk.py two.h5: rc %d %s" % (cp.returncode, cp.stderr))
        check(series in cp.stdout and "%d frames" % nf in cp.stdout, "summary line: %s" % cp.stdout)
        check_series(series, h5, None, "all frames")

        # An existing series is refused (exit 2, nothing changed); --force replaces it.
        before = sorted(os.listdir(os.path.join(tmp, "two.vtu.d")))
        cp = tool(h5, "--every", "3")
        check(cp.returncode == 2 and "--force" in cp.stderr, "second write refused: rc %d %s"
              % (cp.returncode, cp.stderr))
        check(sorted(os.listdir(os.path.join(tmp, "two.vtu.d"))) == before,
              "a refused write leaves the frames as they were")
        cp = tool(h5, "--every", "3", "--force")
        check(cp.returncode == 0, "--every 3 --force: rc %d %s" % (cp.returncode, cp.stderr))
        check_series(series, h5, [0, 3, 6, 9, 10], "--every 3 (and the last frame)")
        check(len(os.listdir(os.path.join(tmp, "two.vtu.d"))) == 5,
              "--force leaves only the new frames: %s" % os.listdir(os.path.join(tmp, "two.vtu.d")))
        check(not [n for n in os.listdir(tmp) if n.startswith(".")],
              "no temporary directory left: %s" % os.listdir(tmp))

        # The check itself fails on a wrong frame: two beads swapped in a copy of frame 3.
        m = meshio.read(os.path.join(tmp, "two.vtu.d", "two_000003.vtu"))
        with h5py.File(h5, "r") as f:
            v3 = f["particles/fiber/position/value"][3]
            t3 = float(f["particles/fiber/position/time"][3])
        check(frame_errors(m, v3, t3) == [], "frame 3 as written passes the frame check")
        fib, bead, pairs = expected_topology()
        swapped = v3.copy()
        swapped[[1, 2]] = swapped[[2, 1]]
        bad = os.path.join(tmp, "swapped.vtu")
        with open(bad, "w") as fp:
            fp.write(fibflow_vtk.vtu_text(swapped, fib, bead, pairs, t3))
        check(frame_errors(meshio.read(bad), v3, t3) == ["points differ from position/value"],
              "the frame check catches two swapped beads")
        e = frame_errors(m, v3, t3 + 5)
        check(len(e) == 1 and e[0].startswith("TimeValue"),
              "the frame check catches a wrong time: %s" % e)

        # A sweep-like file: /runs/1 complete, /runs/2 not; the script writes run 1 only,
        # as PREFIX.run-1, or the run named by --run.
        sw = os.path.join(tmp, "sweep.h5")
        with h5py.File(h5, "r") as src, h5py.File(sw, "w") as dst:
            runs = dst.create_group("runs")
            for rid, complete in (("1", 1), ("2", 0)):
                g = runs.create_group(rid)
                for k in src:
                    src.copy(k, g)
                g.attrs["complete"] = np.int32(complete)
        cp = tool(sw)
        check(cp.returncode == 0, "sweep file: rc %d %s" % (cp.returncode, cp.stderr))
        check_series(os.path.join(tmp, "sweep.run-1.vtu.series"), sw, None, "sweep run 1",
                     "runs/1")
        check(not os.path.exists(os.path.join(tmp, "sweep.run-2.vtu.series")),
              "the incomplete run is left out")
        out = os.path.join(tmp, "sub", "r2")
        os.makedirs(os.path.dirname(out))
        cp = tool(sw, "--run", "2", "-o", out)
        check(cp.returncode == 0, "--run 2 -o sub/r2: rc %d %s" % (cp.returncode, cp.stderr))
        check_series(out + ".vtu.series", sw, None, "sweep run 2 by --run", "runs/2")
        cp = tool(sw, "-o", os.path.join(tmp, "x"))
        check(cp.returncode == 0 and os.path.exists(os.path.join(tmp, "x.vtu.series")),
              "-o on a sweep file with one complete run: rc %d %s" % (cp.returncode, cp.stderr))
        cp = tool(sw, "--run", "9")
        check(cp.returncode == 1 and "sweep.h5" in cp.stderr, "an unknown run id: rc %d %s"
              % (cp.returncode, cp.stderr))
    return checks.summary()


if __name__ == "__main__":
    sys.exit(main())
