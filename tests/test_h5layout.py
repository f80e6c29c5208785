#!/usr/bin/env python3
"""The output contract (doc/model.md section 7) as seen from Python.

Runs the program named by $FIBFLOW (default build/release/fibflow) on a short
default scene, then checks every path of the section 7 table with h5py, both
directly and through the fibflow package (python/fibflow), plus what MDAnalysis's H5MD reader
needs.  Plain script: prints one line per failure and a last line
"h5layout: N passed, M failed"; exits non-zero on any failure.

    python3 tests/test_h5layout.py              # run $FIBFLOW, check its file
    python3 tests/test_h5layout.py --file F.h5  # check the layout of F.h5 only
"""

import configparser
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "python"))

OBS = ("z_mid", "x_mid", "x_M", "z_M", "dx", "dz", "lag", "lag_path", "length",
       "min_gap", "min_wall")
STATUS_WORDS = ("t-end", "max-flips", "wall-contact", "bead-overlap", "step-underflow",
                "max-steps", "wall-clock", "non-finite", "solver-failure", "interrupted")
RUNGS = ("free", "rpy", "rpy-wall1", "rpy-wall2", "lub", "multipole")
PROVENANCE = ("version", "git_revision", "compiler", "gsl_version", "hdf5_version",
              "blas_version", "pair_kernels_isa", "command_line", "host", "date_utc")
SUMMARY_F64 = ("t_final", "cpu_s", "wall_s")
SUMMARY_I64 = ("n_steps", "n_rhs", "n_jac")

passed = 0
failed = 0


def check(name, cond, detail=None):
    """Record one check; never raises."""
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL %s%s" % (name, "" if detail is None else ": " + str(detail)))
    return bool(cond)


def guarded(name, fn, *args):
    """Run a group of checks; an exception counts as one failure."""
    try:
        fn(*args)
    except Exception as e:  # noqa: BLE001 -- a broken file must not stop the report
        check(name, False, "%s: %s" % (type(e).__name__, e))


def finish():
    print("h5layout: %d passed, %d failed" % (passed, failed))
    sys.exit(1 if failed or not passed else 0)


try:
    import h5py
    import numpy as np
    import fibflow as fh
except ImportError as e:
    check("import h5py, numpy, fibflow (python/fibflow)", False, e)
    finish()


def s(v):
    """str of a string attribute, whichever way h5py returns it."""
    return v.decode("utf-8") if isinstance(v, bytes) else str(v)


def attr_dtype(obj, name):
    return obj.attrs.get_id(name).dtype


def is_fixed_str(obj, name):
    return attr_dtype(obj, name).kind == "S"


# ---- the section 7 table, read directly with h5py ------------------------------

def check_h5md(run):
    h = run["h5md"]
    v = h.attrs["version"]
    check("h5md/version is int[2] = [1, 1]",
          attr_dtype(h, "version").kind == "i" and list(np.asarray(v)) == [1, 1], v)
    check("h5md/author/name is a fixed-length string",
          is_fixed_str(h["author"], "name") and s(h["author"].attrs["name"]) != "")
    c = h["creator"]
    check("h5md/creator/name = fibflow", s(c.attrs["name"]) == "fibflow", c.attrs["name"])
    pv = s(run["parameters/provenance"].attrs["version"])
    check("h5md/creator/version starts with the library version",
          is_fixed_str(c, "version") and s(c.attrs["version"]).startswith(pv),
          c.attrs["version"])


def check_particles(run, params):
    g = run["particles/fiber"]
    box = g["box"]
    check("box dimension = 3 (integer)",
          attr_dtype(box, "dimension").kind == "i" and int(box.attrs["dimension"]) == 3)
    b = [s(x) for x in box.attrs["boundary"]]
    check("box boundary = none x3, fixed-length", b == ["none"] * 3 and
          attr_dtype(box, "boundary").kind == "S", b)
    pos = g["position"]
    st, t, v = pos["step"], pos["time"], pos["value"]
    F = v.shape[0]
    check("position/step int64 [F]", st.dtype == np.int64 and st.shape == (F,),
          (st.dtype, st.shape))
    check("position/time f64 [F]", t.dtype == np.float64 and t.shape == (F,), (t.dtype, t.shape))
    check("position/value f64 [F, B, 3]",
          v.dtype == np.float64 and v.ndim == 3 and v.shape[2] == 3, (v.dtype, v.shape))
    check("position/value fibflow_unit d", s(v.attrs.get("fibflow_unit", b"")) == "d")
    check("position/time fibflow_unit d/v_m", s(t.attrs.get("fibflow_unit", b"")) == "d/v_m")
    check("no H5MD unit attribute on position (MDAnalysis rejects fibflow's units)",
          "unit" not in v.attrs and "unit" not in t.attrs)
    for d in (st, t, v):
        check("%s extendible, chunked, shuffled, deflated" % d.name,
              d.maxshape[0] is None and d.chunks is not None and d.shuffle and
              d.compression == "gzip", (d.maxshape, d.chunks, d.shuffle, d.compression))
    tv = t[()]
    check("position/time is increasing", F < 2 or bool(np.all(np.diff(tv) > 0)), tv[:8])
    sv = st[()]
    check("position/step is non-decreasing", F < 2 or bool(np.all(np.diff(sv) >= 0)), sv[:8])
    check("positions are finite", bool(np.all(np.isfinite(v[()]))))
    idx = g["fiber_index"]
    B = v.shape[1]
    check("fiber_index int32 [B]", idx.dtype == np.int32 and idx.shape == (B,),
          (idx.dtype, idx.shape))
    iv = idx[()]
    nf = run["observables/z_mid/value"].shape[1]
    check("fiber_index numbers fibers 1..n in order",
          B > 0 and iv[0] == 1 and iv[-1] == nf and bool(np.all(np.diff(iv) >= 0)) and
          sorted(set(iv.tolist())) == list(range(1, nf + 1)), iv)
    # bead counts agree with the resolved parameters
    counts = [int(np.sum(iv == k)) for k in range(1, nf + 1)]
    n1 = params.get("fiber.N")
    want = [n1 if k == 1 else params.get("fiber.%d.N" % k, n1) for k in range(1, nf + 1)]
    check("fiber_index matches fiber.N / fiber.K.N", counts == want, (counts, want))
    return F, B, nf


def check_observables(run, F, nf, walls):
    o = run["observables"]
    want = [n for n in OBS if n != "min_wall" or walls > 0]
    check("observables are exactly the contract's (min_wall iff walls)",
          sorted(o.keys()) == sorted(want), sorted(o.keys()))
    pos = run["particles/fiber/position"]
    for n in want:
        if n not in o:
            continue
        g = o[n]
        check("observables/%s/step, time are position's (hard links)" % n,
              g["step"] == pos["step"] and g["time"] == pos["time"])
        v = g["value"]
        check("observables/%s/value f64 [F, n_fibers]" % n,
              v.dtype == np.float64 and v.shape == (F, nf), (v.dtype, v.shape))
        check("observables/%s/value fibflow_unit d" % n, s(v.attrs.get("fibflow_unit", b"")) == "d")


def check_fibflow(run, nf):
    g = run["fibflow"]
    check("fibflow/status is a contract word", s(g.attrs["status"]) in STATUS_WORDS,
          g.attrs["status"])
    check("fibflow/status_detail is a string", "status_detail" in g.attrs and
          attr_dtype(g, "status_detail").kind == "S")
    for a in SUMMARY_F64:
        check("fibflow@%s f64" % a, a in g.attrs and attr_dtype(g, a) == np.float64)
    for a in SUMMARY_I64:
        check("fibflow@%s int64 >= 0" % a, a in g.attrs and attr_dtype(g, a) == np.int64 and
              int(g.attrs[a]) >= 0)
    fibers = g["fibers"]
    check("fibflow/fibers has one group per fiber",
          sorted(fibers.keys(), key=int) == [str(k) for k in range(1, nf + 1)],
          list(fibers.keys()))
    for k in range(1, nf + 1):
        fg = fibers[str(k)]
        fl, ta = fg["flips"][()], fg["tau"][()]
        n = fl.shape[0]
        check("fibers/%d/flips f64 [n_flips]" % k,
              fg["flips"].dtype == np.float64 and fl.ndim == 1)
        check("fibers/%d/tau f64 [n_flips - 1]" % k,
              fg["tau"].dtype == np.float64 and ta.shape == (max(n - 1, 0),), ta.shape)
        check("fibers/%d/tau = diff(flips)" % k, np.allclose(ta, np.diff(fl)), (ta, fl))
        check("fibers/%d/flips increasing" % k, n < 2 or bool(np.all(np.diff(fl) > 0)))
        check("fibers/%d/z_mid_flip [n_flips], dz_mid [n_flips - 1]" % k,
              fg["z_mid_flip"].shape == (n,) and fg["dz_mid"].shape == (max(n - 1, 0),))
        check("fibers/%d/dz_mid = diff(z_mid_flip)" % k,
              np.allclose(fg["dz_mid"][()], np.diff(fg["z_mid_flip"][()])))
        for a in ("dz_per_tau", "migration_rate", "lag_rate"):
            check("fibers/%d@%s f64" % (k, a), a in fg.attrs and attr_dtype(fg, a) == np.float64)
        note = s(fg.attrs.get("dz_per_tau_note", b"?")) if "dz_per_tau_note" in fg.attrs else None
        check("fibers/%d@dz_per_tau_note is a string" % k, isinstance(note, str), note)
        if isinstance(note, str) and "dz_per_tau" in fg.attrs:
            dz = float(fg.attrs["dz_per_tau"])
            # doc/model.md section 6: the mean over tumbles 2 and later, so at least 4 flips
            check("fibers/%d: dz_per_tau is NaN exactly when fewer than 4 flips, and the note says why"
                  % k, (np.isnan(dz) == (n < 4)) and ((note != "") == (n < 4)) and
                  (n >= 4 or "4 flips" in note), (dz, n, note))
    for name in ("flips", "tau"):
        link = g.get(name, getlink=True)
        check("fibflow/%s is a soft link" % name, isinstance(link, h5py.SoftLink), link)
        target = fibers["1"][name]
        check("fibflow/%s resolves to fibers/1/%s" % (name, name), g[name] == target)
        # h5py-style absolute path from the file, as for a sweep's /runs/<id>
        full = run.name.rstrip("/") + "/fibflow/" + name
        check("%s resolves through the full path" % full, run.file[full] == target)


def check_continuation(run, nf, sweep):
    """/fibflow/continuation (README "Output"): in a run file, never in a sweep's run."""
    g = run["fibflow"]
    if sweep:
        check("sweep run has no fibflow/continuation", "continuation" not in g)
        return
    check("fibflow/continuation exists", isinstance(g.get("continuation"), h5py.Group))
    c = g["continuation"]
    for a in ("t", "h", "frame_velocity", "frame_origin_t", "cpu_s", "wall_s"):
        check("continuation@%s f64" % a, a in c.attrs and attr_dtype(c, a) == np.float64)
    for a in ("n_steps", "n_rhs", "n_jac"):
        check("continuation@%s int64 = fibflow@%s" % (a, a),
              a in c.attrs and attr_dtype(c, a) == np.int64 and c.attrs[a] == g.attrs[a])
    check("continuation@t = fibflow@t_final", c.attrs["t"] == g.attrs["t_final"])
    check("continuation@h > 0", float(c.attrs["h"]) > 0)
    check("continuation@frame_origin_t = 0", float(c.attrs["frame_origin_t"]) == 0.0)
    for name, kind, n, unit in (("x_M0", "f", nf, "d"), ("event_side", "i", nf, "1"),
                                ("lag_fit", "f", 6 * nf, None), ("state", "f", None, "d")):
        d = c[name]
        check("continuation/%s 1-D %s of %s" % (name, kind, n),
              d.ndim == 1 and d.dtype.kind == kind and (n is None or d.shape[0] == n), (d.dtype, d.shape))
        check("continuation/%s fibflow_unit" % name, "fibflow_unit" in d.attrs and
              (unit is None or s(d.attrs["fibflow_unit"]) == unit))
    check("continuation/event_side in {-1, 0, 1}", set(np.unique(c["event_side"][()])) <= {-1, 0, 1})
    # The state's positions are the last frame's (x shifted by the co-moving frame).
    last = run["particles/fiber/position/value"][-1]
    B, y = last.shape[0], c["state"][()]
    planar = y.shape[0] == 2 * B + nf
    check("continuation/state has 2B + n_fibers or 3B + n_fibers", planar or y.shape[0] == 3 * B + nf, y.shape)
    z = y[1:2 * B:2] if planar else y[2:3 * B:3]
    check("continuation/state z = the last frame's z", np.array_equal(z, last[:, 2]))


def check_parameters(run, sweep=False):
    p = run["parameters"]
    check("parameters/scene_text is a string",
          ("scene_text" in p.attrs and attr_dtype(p, "scene_text").kind == "S") or
          ("scene_text" in p and isinstance(p["scene_text"], h5py.Dataset)))
    check("parameters/scene_input is a string",
          ("scene_input" in p.attrs and attr_dtype(p, "scene_input").kind == "S") or
          ("scene_input" in p and isinstance(p["scene_input"], h5py.Dataset)))
    # scene_text is the resolved scene as INI: every parameter, its value.
    ini = configparser.ConfigParser(interpolation=None, comment_prefixes=(";", "#"))
    ini.optionxform = str
    ini.read_string(fh.scene_text(run))
    keys = {"%s.%s" % (sec, k): v for sec in ini.sections() for k, v in ini[sec].items()}
    attrs = {k for k in p.attrs if k not in ("scene_text", "scene_input") and not k.startswith("equivalent.")}
    check("scene_text has every /parameters key", set(keys) == attrs, sorted(set(keys) ^ attrs)[:6])
    bad = []
    for k in sorted(set(keys) & attrs):
        v = p.attrs[k]
        if sweep and k == "output.file":
            continue
        if isinstance(v, bytes):
            ok = keys[k] == s(v)
        elif attr_dtype(p, k) == np.int64:
            ok = int(keys[k]) == int(v)
        else:
            ok = float(keys[k]) == float(v)
        if not ok:
            bad.append((k, keys[k], v))
    check("scene_text values equal the /parameters attributes", not bad, bad[:4])
    rung = s(p.attrs.get("model.rung", b"auto"))
    check("parameters model.rung is resolved (not auto)", rung in RUNGS, rung)
    check("parameters fiber.N is int64",
          "fiber.N" in p.attrs and attr_dtype(p, "fiber.N") == np.int64)
    for k in p.attrs:
        dt = attr_dtype(p, k)
        check("parameters@%s is int64, f64 or a fixed string" % k,
              dt == np.int64 or dt == np.float64 or dt.kind == "S", dt)
    pr = run["parameters/provenance"]
    for a in PROVENANCE:
        ok = a in pr.attrs or (a == "command_line" and a in pr)
        check("provenance@%s present" % a, ok)
        if a in pr.attrs and a != "command_line":
            check("provenance@%s non-empty fixed string" % a,
                  is_fixed_str(pr, a) and s(pr.attrs[a]) != "")
    if "date_utc" in pr.attrs:
        d = s(pr.attrs["date_utc"])
        check("provenance@date_utc is ISO 8601 UTC",
              re.match(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ$", d) is not None, d)
    return fh.parameters(run)


def check_reader(run, path, F, B, nf):
    """The fibflow package gives the same as the direct reads."""
    t, r = fh.positions(run)
    check("fh.positions shapes", t.shape == (F,) and r.shape == (F, B, 3), (t.shape, r.shape))
    t2, v = fh.observable(run, "z_mid")
    check("fh.observable(z_mid)", v.shape == (F, nf) and np.array_equal(t2, t))
    _, v1 = fh.observable(run, "z_mid", fiber=1)
    check("fh.observable(z_mid, fiber=1)", v1.shape == (F,) and np.array_equal(v1, v[:, 0]))
    check("fh.flips/tau = the datasets",
          np.array_equal(fh.flips(run), run["fibflow/fibers/1/flips"][()]) and
          np.array_equal(fh.tau(run, 1), run["fibflow/fibers/1/tau"][()]))
    st = fh.status(run)
    check("fh.status is a str word", isinstance(st, str) and st in STATUS_WORDS, repr(st))
    p = fh.parameters(run)
    check("fh.parameters decodes words to str, ints to int",
          isinstance(p.get("model.rung"), str) and isinstance(p.get("fiber.N"), int),
          p.get("fiber.N"))
    check("fh.parameters leaves out scene_text and scene_input", "scene_text" not in p and "scene_input" not in p)
    check("fh.scene_text is str", isinstance(fh.scene_text(run), str))
    check("fh.provenance is all str", all(isinstance(x, str) for x in fh.provenance(run).values()))
    _, fp = fh.fiber_positions(run, 1)
    check("fh.fiber_positions(1)", fp.shape == (F, int(np.sum(fh.fiber_index(run) == 1)), 3))
    args = [sys.executable, "-m", "fibflow", "describe", path]
    if run.name != "/":
        args += ["--run", run.name.rsplit("/", 1)[1]]
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "python"))
    cp = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                        universal_newlines=True, timeout=120, env=env)
    check("python -m fibflow describe", cp.returncode == 0 and st in cp.stdout,
          cp.stdout + cp.stderr)
    # The old command, now a shim over the package.
    args[1:4] = [os.path.join(ROOT, "scripts", "fibflow_h5.py")]
    cp = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                        universal_newlines=True, timeout=120)
    check("scripts/fibflow_h5.py (shim) summary", cp.returncode == 0 and st in cp.stdout,
          cp.stdout + cp.stderr)


def check_mdanalysis_needs(run, F, B):
    """What MDAnalysis's H5MD reader relies on (ecosystem.md 3.2)."""
    check("an h5md group at the root", "h5md" in run)
    first = sorted(run["particles"].keys())[0]
    check("the first particles group is fiber", first == "fiber", first)
    check("its box has dimension 3", int(run["particles"][first]["box"].attrs["dimension"]) == 3)
    pos = run["particles"][first]["position"]
    check("position/value has fibflow_unit attrs readable as strings",
          isinstance(s(pos["value"].attrs["fibflow_unit"]), str) and
          isinstance(s(pos["time"].attrs["fibflow_unit"]), str))
    check("observables have as many rows as positions",
          all(run["observables"][n]["value"].shape[0] == F for n in run["observables"]))
    if run.name != "/":
        return  # MDAnalysis reads single-run files (a sweep's runs sit below /runs)
    import MDAnalysis as mda  # required: scripts/requirements.txt, installed by make deps
    import numpy as np
    pv, tv = pos["value"][()], pos["time"][()]
    # fibflow's units (d, d/v_m) have no MDAnalysis equivalent: the file carries them in
    # fibflow_unit, and MDAnalysis reads it without conversion (doc/output.md "Units and other readers").
    for kw in ({"convert_units": False},):
        u = mda.Universe.empty(B, trajectory=True)
        u.load_new(run.file.filename, format="H5MD", **kw)
        check("MDAnalysis %s: reads every frame" % kw, len(u.trajectory) == F, len(u.trajectory))
        check("MDAnalysis %s: the file's bead count" % kw, u.atoms.n_atoms == B, u.atoms.n_atoms)
        worst_x = worst_t = 0.0
        for k, ts in enumerate(u.trajectory):
            worst_x = max(worst_x, float(np.max(np.abs(ts.positions - pv[k]))))
            worst_t = max(worst_t, abs(float(ts.time) - float(tv[k])))
        # MDAnalysis keeps positions in float32: 1e-6 of the coordinates' size
        scale = max(1.0, float(np.max(np.abs(pv))))
        check("MDAnalysis %s: positions per frame" % kw, worst_x <= 1e-6 * scale, worst_x)
        check("MDAnalysis %s: times per frame" % kw, worst_t <= 1e-9 * max(1.0, float(np.max(np.abs(tv)))),
              worst_t)


def check_file(path, run_id=None):
    """Every generic contract check on the run at path; returns (run params, F, B)."""
    with h5py.File(path, "r") as f:
        run = f if run_id is None else f["runs"][run_id]
        check("%s is a fibflow run" % path, fh.is_run(run))
        for grp in ("h5md", "particles/fiber/box", "particles/fiber/position", "observables",
                    "parameters", "parameters/provenance", "fibflow", "fibflow/fibers"):
            check("group %s exists" % grp, isinstance(run.get(grp), h5py.Group))
        guarded("h5md header", check_h5md, run)
        params = {}
        try:
            params = check_parameters(run, run_id is not None)
        except Exception as e:  # noqa: BLE001
            check("parameters", False, e)
        F = B = nf = 0
        try:
            F, B, nf = check_particles(run, params)
        except Exception as e:  # noqa: BLE001
            check("particles", False, e)
        guarded("observables", check_observables, run, F, nf, int(params.get("channel.walls", 0)))
        guarded("fibflow", check_fibflow, run, nf)
        guarded("fibflow/continuation", check_continuation, run, nf, run_id is not None)
        guarded("fibflow reader", check_reader, run, path, F, B, nf)
        guarded("MDAnalysis needs", check_mdanalysis_needs, run, F, B)
        return params, F, B, run_id


def fibflow_program():
    prog = os.environ.get("FIBFLOW", "build/release/fibflow")
    if not os.path.isabs(prog) and not os.path.exists(prog):
        prog = os.path.join(ROOT, prog)
    return prog


def run_program():
    prog = fibflow_program()
    if not check("the program %s exists" % prog, os.access(prog, os.X_OK)):
        return
    with tempfile.TemporaryDirectory(prefix="h5layout.") as tmp:
        out = os.path.join(tmp, "x.h5")
        cmd = [prog, "--set", "run.t_end=200", "--set", "run.dt_out=10", "-o", out, "--quiet"]
        cp = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            universal_newlines=True, timeout=1800)
        check("fibflow run exits 0", cp.returncode == 0,
              "rc %d: %s" % (cp.returncode, cp.stderr.strip()[-500:]))
        check("output file written", os.path.exists(out))
        check("no .part left after the run", not os.path.exists(out + ".part"))
        if not os.path.exists(out):
            return
        params, F, B, _ = check_file(out)
        with h5py.File(out, "r") as f:
            v = f["particles/fiber/position/value"]
            check("position/value shape (frames, 20, 3)",
                  v.shape[1:] == (20, 3) and v.shape[0] >= 2, v.shape)
            t = f["particles/fiber/position/time"][()]
            st = fh.status(f)
            check("the run ends normally", st in ("t-end", "max-flips"), st)
            if st == "t-end":
                check("t = 0 .. 200 on the dt_out = 10 grid",
                      t.shape[0] == 21 and np.allclose(t, 10.0 * np.arange(21)), t)
                check("fibflow@t_final = 200",
                      abs(float(f["fibflow"].attrs["t_final"]) - 200) < 1e-9)
            p = fh.parameters(f)
            check("parameters fiber.N == 20", p.get("fiber.N") == 20, p.get("fiber.N"))
            check("parameters model.rung resolved", p.get("model.rung") in RUNGS,
                  p.get("model.rung"))
            check("parameters run.t_end == 200, run.dt_out == 10",
                  p.get("run.t_end") == 200 and p.get("run.dt_out") == 10,
                  (p.get("run.t_end"), p.get("run.dt_out")))
            inp = fh.scene_input(f)
            check("scene_input records the --set lines", "--set run.t_end=200" in inp, inp[-200:])
            check("scene_text holds the resolved t_end", "t_end = 200\n" in fh.scene_text(f),
                  fh.scene_text(f)[:200])
            cl = fh.provenance(f).get("command_line", "")
            check("provenance command_line records the arguments", "run.t_end=200" in cl, cl)
        # dz_per_tau explains itself: NaN with a reason below 4 flips, a value from 4 on
        # (a short fiber in unbounded shear tumbles in a few time units).
        for flips, want in ((3, "dz_per_tau = nan: needs at least 4 flips"), (5, "dz_per_tau = ")):
            o2 = os.path.join(tmp, "f%d.h5" % flips)
            cp2 = subprocess.run([prog, "--set", "fiber.N=4", "--set", "channel.walls=0", "--set",
                                  "flow.type=shear", "--set", "flow.shear_rate=1", "--set",
                                  "run.max_flips=%d" % flips, "--set", "run.dt_out=1", "-o", o2],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 universal_newlines=True, timeout=300)
            line = [l for l in cp2.stderr.splitlines() if "dz_per_tau" in l]
            check("%d flips: the summary prints dz_per_tau (%s)" % (flips, want),
                  cp2.returncode == 0 and len(line) == 1 and want in line[0] and
                  (flips < 4 or "nan" not in line[0]), cp2.stderr[-400:])
            if os.path.exists(o2):
                check_file(o2)
        # An unwritable output path is refused with nothing written.
        bad = "/nonexistent/dir/x.h5"
        cp = subprocess.run(cmd[:5] + ["-o", bad, "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            universal_newlines=True, timeout=300)
        check("unwritable -o fails", cp.returncode != 0, cp.returncode)
        check("the error names the path", bad in cp.stderr, cp.stderr.strip())
        check("nothing written for an unwritable path",
              not os.path.exists(bad) and not os.path.exists(bad + ".part"))


def main():
    args = sys.argv[1:]
    if args[:1] == ["--file"] and len(args) >= 2:
        run_id = args[3] if args[2:3] == ["--run"] and len(args) >= 4 else None
        check("file %s exists" % args[1], os.path.exists(args[1]))
        if os.path.exists(args[1]):
            check_file(args[1], run_id)
    elif args:
        print(__doc__)
        sys.exit(2)
    else:
        run_program()
    finish()


if __name__ == "__main__":
    main()
