#!/usr/bin/env python3
"""The Python binding (python/fibflow/lib.py) against the C program's numbers.

Oracles: `fibflow mobility` (the dense mobility and the ambient velocities
printed to 17 digits) for every rung on a two-fiber scene, to 1e-14; a
`fibflow` run of the same scene (frames, flips, tumbling times read from its
HDF5 file), to 1e-12; the INI reader's resolved scene, equal to the
program's /parameters/scene_text; Newton's third law for the internal forces
(they sum to zero, with zero torque).  The library under test is the build's
(BUILD, default build/release); under SANITIZE=1 the suite is skipped, since a
sanitized library cannot be loaded into python3.
"""

import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "python"))
from scripttest import Checks  # noqa: E402

check = Checks("test_binding")
if os.environ.get("SANITIZE", "0") == "1":
    print("test_binding: skipped under SANITIZE=1 (a sanitized libfibflow.so cannot be loaded into python3)")
    print("test_binding: 0 passed, 0 failed")
    sys.exit(0)

BUILD = os.path.join(ROOT, os.environ.get("BUILD", "build/release"))
FIBFLOW = os.path.join(ROOT, os.environ.get("FIBFLOW", os.path.join(BUILD, "fibflow")))
os.environ["FIBFLOW_LIB"] = os.path.join(BUILD, "libfibflow.so")

import h5py  # noqa: E402
from fibflow import lib as fl  # noqa: E402

TWO_FIBERS = """[fiber]
N = 4
z0 = 5
tilt = 0.3
[fiber.2]
N = 3
z0 = 11
[run]
t_end = 400
dt_out = 20
"""


def program_mobility(path, rung):
    """M (3B, 3B) and U_amb (B, 3) as `fibflow mobility` prints them."""
    out = subprocess.run([FIBFLOW, "mobility", path, "--set", "model.rung=" + rung], capture_output=True,
                         text=True, check=True).stdout
    rows, amb = [], []
    for line in out.splitlines():
        w = line.split()
        if not w or w[0] in ("#", "bead", "matrix"):
            continue
        if w[0] == "ambient":
            amb.append([float(x) for x in w[2:5]])
        else:
            rows.append([float(x) for x in w])
    return np.array(rows), np.array(amb)


def rel(a, b):
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def main():
    with tempfile.TemporaryDirectory() as tmp:
        ini = os.path.join(tmp, "two.ini")
        with open(ini, "w") as f:
            f.write(TWO_FIBERS)
        check(fl.version() == subprocess.run([FIBFLOW, "--version"], capture_output=True,
                                             text=True).stdout.split()[1], "version agrees with fibflow --version")

        # 1. Mobility matrix and ambient velocities of every rung.
        for rung, walls in (("free", 2), ("rpy", 0), ("rpy-wall1", 1), ("rpy-wall2", 2), ("lub", 2),
                            ("multipole", 0)):
            path = os.path.join(tmp, rung + ".ini")
            with open(path, "w") as f:
                f.write(TWO_FIBERS + "[channel]\nwalls = %d\n" % walls +
                        ("[flow]\ntype = shear\n" if walls < 2 else ""))
            try:
                s = fl.Scene.from_ini(path, {"model.rung": rung})
                Mp, Ap = program_mobility(path, rung)
                M, A = s.mobility_matrix(), s.ambient()
                err = rel(M, Mp) if M.shape == Mp.shape else np.inf
                check(M.shape == (21, 21) and err <= 1e-14,
                      "%s: mobility matrix = fibflow mobility's (rel %.2g)" % (rung, err))
                check(rel(A, Ap) <= 1e-14, "%s: ambient velocities = fibflow mobility's" % rung)
                check(s.rung == rung, "%s: the scene runs it" % rung)
            except (fl.FibflowError, subprocess.CalledProcessError) as e:
                check(False, "%s: %s" % (rung, e))

        # 2. Velocities: U = M F + U_amb with the scene's own forces; the
        # internal forces sum to zero with zero torque (Newton's third law).
        s = fl.Scene.from_ini(ini)
        r = s.initial_positions()
        r[1] += [0.02, 0.0, -0.05]            # stretch and bend fiber 1
        F = s.forces(r)
        check(np.max(np.abs(F)) > 1e-3, "a deformed fiber has forces")
        check(np.max(np.abs(F.sum(axis=0))) < 1e-12, "internal forces sum to zero")
        check(np.max(np.abs(np.cross(r, F).sum(axis=0))) < 1e-11, "internal forces have no torque")
        U = s.velocities(r)
        want = (s.mobility_matrix(r) @ F.ravel()).reshape(-1, 3) + s.ambient(r)
        check(rel(U, want) <= 1e-14, "velocities = M F + U_amb")
        G = np.zeros_like(r)
        G[0, 0] = 1.0
        check(rel(s.velocities(r, forces=G), (s.mobility_matrix(r)[:, 0]).reshape(-1, 3) + s.ambient(r)) <= 1e-14,
              "velocities with given forces")

        # 3. A run against the program's run of the same scene.
        h5 = os.path.join(tmp, "run.h5")
        subprocess.run([FIBFLOW, ini, "-q", "-o", h5], check=True)
        res = s.run()
        with h5py.File(h5, "r") as f:
            pos = f["particles/fiber/position/value"][()]
            t = f["particles/fiber/position/time"][()]
            text = f["parameters"].attrs.get("scene_text")
            if text is None:
                text = f["parameters/scene_text"][()]
            text = text.decode() if isinstance(text, bytes) else str(text)
            flips = [f["fibflow/fibers/%d/flips" % k][()] for k in (1, 2)]
            zmid = f["observables/z_mid/value"][()]
        check(res.r.shape == pos.shape and rel(res.r, pos) <= 1e-12, "frames = the program's positions")
        check(np.array_equal(res.t, t), "frame times = the program's")
        check(rel(res.obs["z_mid"], zmid) <= 1e-12, "z_mid of both fibers = the program's")
        for k in (1, 2):
            a, b = res.flips(k), flips[k - 1]
            check(a.shape == b.shape and (a.size == 0 or rel(a, b) <= 1e-12), "fiber %d flips = the program's" % k)
        check(res.summary["status"] == "t-end", "run ended at t-end")
        try:
            res.observable("z_mid", fiber=0)
            check(False, "fiber = 0 refused")
        except ValueError as e:
            check("1 .. 2" in str(e), "fiber = 0 refused: %s" % e)
        strip = lambda x: [ln for ln in x.splitlines() if ln and not ln.startswith(";")]  # noqa: E731
        check(strip(s.copy(**{"output.file": h5}).to_ini()) == strip(text),
              "to_ini = the program's /parameters/scene_text")

        # 4. Scenes from dicts and errors.
        d = fl.Scene({"fiber": {"N": 4, "z0": 5, "tilt": 0.3}, "fiber.2.N": 3, "fiber.2.z0": 11,
                      "run": {"t_end": 400, "dt_out": 20}})
        check(d.values() == s.values(), "a nested dict gives the INI file's scene")
        check(d["fiber.2.z0"] == 11.0 and d.rung == "rpy-wall2",
              "key lookup; auto resolves to rpy-wall2")
        for bad, want in (({"fiber.N": "many"}, "fiber.N"), ({"run.bogus": 1}, "run.bogus"),
                          ({"fiber.z0": 0.1}, "fiber.z0")):
            try:
                fl.Scene(bad)
                check(False, "refused: %s" % bad)
            except fl.FibflowError as e:
                check(want in str(e) and e.status != 0, "refused %s: %s" % (bad, e))
        badini = os.path.join(tmp, "bad.ini")
        with open(badini, "w") as f:
            f.write("[fiber]\nN = 4\nk = stiff\n")
        try:
            fl.Scene.from_ini(badini)
            check(False, "bad INI refused")
        except fl.FibflowError as e:
            check(str(e).startswith(badini + ":3: fiber.k"), "bad INI names file and line: %s" % e)
    return check.summary()


if __name__ == "__main__":
    sys.exit(main())
