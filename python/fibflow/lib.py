"""A thin ctypes binding of libfibflow.so: scenes, mobility matrices, bead
velocities and runs as NumPy arrays, without a compiled extension.

    from fibflow.lib import Scene
    s = Scene({"fiber.N": 10, "model.rung": "rpy-wall1", "channel.walls": 1})
    M = s.mobility_matrix()            # (3B, 3B), row-major like `fibflow mobility`
    U = s.velocities()                 # (B, 3): U = M F(r) + U_amb at the initial beads
    res = s.run(**{"run.t_end": 200})  # frames and summary, as `fibflow` would write them

Units are fibflow's (README "Units"): lengths in bead diameters d, times in
d/v_m, velocities in v_m, forces in f0 = pi eta d v_m; mu0 = 1/3.  Beads are
ordered fiber by fiber; fibers are numbered from 1 in every public argument
and key (``fiber.2.z0``), as in the scene files.

The library is found, in this order: the ``FIBFLOW_LIB`` environment variable
(a path to ``libfibflow.so``); the build tree of the checkout this package sits
in (``build/release/libfibflow.so``); ``pkg-config --variable=libdir fibflow``;
the dynamic linker's search path.  A library built with sanitizers cannot be
loaded into Python.
"""

import ctypes
import ctypes.util
import os
import subprocess

import numpy as np

__all__ = ["FibflowError", "Scene", "RunResult", "library", "version"]

_c_double_p = ctypes.POINTER(ctypes.c_double)


class FibflowError(RuntimeError):
    """A library call failed: ``status`` is the FIB_* code (include/fib_status.h),
    ``name`` its text and the message the library's one-line error."""

    def __init__(self, status, message):
        self.status = int(status)
        super().__init__(message)


# ---- the library ---------------------------------------------------------

_lib = None


def _candidates():
    env = os.environ.get("FIBFLOW_LIB")
    if env:
        yield env
        return
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    yield os.path.join(root, "build", "release", "libfibflow.so")
    try:
        libdir = subprocess.run(["pkg-config", "--variable=libdir", "fibflow"], capture_output=True,
                                text=True, check=False).stdout.strip()
        if libdir:
            yield os.path.join(libdir, "libfibflow.so")
    except OSError:
        pass
    found = ctypes.util.find_library("fibflow")
    if found:
        yield found


def library():
    """The loaded ``ctypes.CDLL`` (loaded once, on first use).  Raises
    ``OSError`` naming every place looked at when none holds the library."""
    global _lib
    if _lib is not None:
        return _lib
    tried = []
    for path in _candidates():
        if os.path.sep in path and not os.path.exists(path):
            tried.append(path + " (missing)")
            continue
        try:
            lib = ctypes.CDLL(path)
        except OSError as e:
            tried.append("%s (%s)" % (path, e))
            continue
        _declare(lib)
        _lib = lib
        return lib
    raise OSError("fibflow: libfibflow.so not found; tried: " + "; ".join(tried) +
                  ". Build it with `make`, or set FIBFLOW_LIB to its path.")


class _Value(ctypes.Structure):
    # fib_scene_value (include/fib_scene.h)
    _fields_ = [("key", ctypes.c_char * 64), ("kind", ctypes.c_int), ("i", ctypes.c_long),
                ("x", ctypes.c_double), ("s", ctypes.c_char_p), ("unit", ctypes.c_char_p)]


class _Frame(ctypes.Structure):
    # fib_frame (include/fib_run.h)
    _fields_ = [("step", ctypes.c_long), ("t", ctypes.c_double), ("n_beads", ctypes.c_size_t),
                ("n_fibers", ctypes.c_size_t), ("r", _c_double_p), ("obs", _c_double_p)]


_FRAME_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(_Frame))


class _Hooks(ctypes.Structure):
    # fib_run_hooks: the progress hook and the interrupt flag are not used here.
    _fields_ = [("frame", _FRAME_FN), ("progress", ctypes.c_void_p), ("ctx", ctypes.c_void_p),
                ("interrupt", ctypes.c_void_p)]


class _FiberResult(ctypes.Structure):
    # fib_fiber_result
    _fields_ = [("n_flips", ctypes.c_size_t), ("flips", _c_double_p), ("z_mid_flip", _c_double_p),
                ("tau", _c_double_p), ("dz_mid", _c_double_p), ("dz_per_tau", ctypes.c_double),
                ("migration_rate", ctypes.c_double), ("lag_rate", ctypes.c_double)]


class _Summary(ctypes.Structure):
    # fib_run_summary
    _fields_ = [("end", ctypes.c_int), ("detail", ctypes.c_char * 256), ("t_final", ctypes.c_double),
                ("n_steps", ctypes.c_ulong), ("n_rhs", ctypes.c_ulong), ("n_jac", ctypes.c_ulong),
                ("cpu_s", ctypes.c_double), ("wall_s", ctypes.c_double),
                ("n_fibers", ctypes.c_size_t), ("fiber", ctypes.POINTER(_FiberResult)),
                ("state", ctypes.c_void_p)]


def _declare(lib):
    P, S, I, D = ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, _c_double_p
    C, IP = ctypes.c_char_p, ctypes.POINTER(ctypes.c_int)
    sig = {
        "fib_version": (C, []),
        "fib_strerror": (C, [I]),
        "fib_end_word": (C, [I]),
        "fib_obs_name": (C, [I]),
        "fib_scene_alloc": (P, []),
        "fib_scene_free": (None, [P]),
        "fib_scene_clone": (P, [P]),
        "fib_scene_set": (I, [P, C, C, C, S]),
        "fib_scene_validate": (I, [P, C, S, C, S]),
        "fib_scene_get": (I, [P, C, ctypes.POINTER(_Value)]),
        "fib_scene_value_count": (S, [P]),
        "fib_scene_value_at": (I, [P, S, ctypes.POINTER(_Value)]),
        "fib_scene_beads": (S, [P]),
        "fib_scene_initial_positions": (None, [P, D]),
        "fib_scene_read_ini_text": (P, [C, C, IP, C, S]),
        "fib_ini_alloc": (P, []),
        "fib_ini_free": (None, [P]),
        "fib_ini_read_file": (I, [P, C, C, S]),
        "fib_ini_set_arg": (I, [P, C, C, S]),
        "fib_ini_validate": (I, [P, C, S]),
        "fib_ini_scene": (P, [P]),
        "fib_ini_resolved_text": (P, [P, C, C]),
        "fib_scene_mobility": (P, [P, IP, C, S]),
        "fib_mobility_free": (None, [P]),
        "fib_mobility_assemble": (I, [P, D, D]),
        "fib_mobility_ambient": (I, [P, D, D]),
        "fib_mobility_apply": (I, [P, D, D, D]),
        "fib_run_alloc": (P, [P, IP, C, S]),
        "fib_run_free": (None, [P]),
        "fib_run_forces": (I, [P, D, D]),
        "fib_run_execute": (I, [P, ctypes.POINTER(_Hooks), C, S]),
        "fib_run_get_summary": (ctypes.POINTER(_Summary), [P]),
    }
    for name, (res, args) in sig.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args
    libc = ctypes.CDLL(None)
    libc.free.argtypes, libc.free.restype = [ctypes.c_void_p], None
    lib._free = libc.free


def version():
    """The library's version string (fib_version)."""
    return library().fib_version().decode()


def _check(status, msg):
    if status:
        text = msg.value.decode("utf-8", "replace") or library().fib_strerror(status).decode()
        raise FibflowError(status, text)


def _word(v):
    """A scene value as INI text: booleans as 0/1, reals to 17 digits."""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _flatten(d, prefix=""):
    """{"fiber": {"N": 20}, "run.t_end": 5} -> [("fiber.N", 20), ("run.t_end", 5)]."""
    out = []
    for k, v in d.items():
        key = prefix + str(k)
        if isinstance(v, dict):
            out.extend(_flatten(v, key + "."))
        else:
            out.append((key, v))
    return out


def _array(a, shape, name):
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.size != int(np.prod(shape)):
        raise ValueError("%s: %d values, need %s" % (name, arr.size, " x ".join(map(str, shape))))
    return arr.reshape(shape)


def _ptr(arr):
    return arr.ctypes.data_as(_c_double_p)


# ---- scenes --------------------------------------------------------------

class Scene:
    """A validated fibflow scene (the keys of README "Scene keys").

    ``Scene(keys)`` starts from the default scene and sets ``keys``, a dict of
    ``"section.key": value`` or nested ``{"section": {"key": value}}``;
    ``Scene.from_ini(path, keys)`` reads a scene file first, as ``fibflow
    SCENE.ini --set ...`` does, with errors that name the file and line.
    Every change is validated at once; a bad key or value raises
    ``FibflowError`` with the library's one-line message.
    """

    def __init__(self, keys=None, _handle=None):
        lib = library()
        self._lib = lib
        self._h = _handle if _handle is not None else lib.fib_scene_alloc()
        if not self._h:
            raise MemoryError("fib_scene_alloc")
        if keys:
            self._set_all(_flatten(keys) if isinstance(keys, dict) else list(keys))
        self._validate()

    @classmethod
    def from_ini(cls, path, keys=None):
        """The scene of the INI file ``path`` with ``keys`` (a dict, as for
        ``Scene``) applied on top as ``--set`` overrides."""
        lib = library()
        ini = lib.fib_ini_alloc()
        if not ini:
            raise MemoryError("fib_ini_alloc")
        msg = ctypes.create_string_buffer(1024)
        try:
            _check(lib.fib_ini_read_file(ini, os.fsencode(path), msg, len(msg)), msg)
            for k, v in _flatten(keys or {}):
                arg = ("%s=%s" % (k, _word(v))).encode()
                _check(lib.fib_ini_set_arg(ini, arg, msg, len(msg)), msg)
            _check(lib.fib_ini_validate(ini, msg, len(msg)), msg)
            h = lib.fib_scene_clone(lib.fib_ini_scene(ini))
        finally:
            lib.fib_ini_free(ini)
        if not h:
            raise MemoryError("fib_scene_clone")
        return cls(_handle=h)

    @classmethod
    def from_text(cls, text, name="<text>"):
        """The scene of INI ``text`` held in memory (``name`` stands for the file
        in error messages)."""
        lib = library()
        st, msg = ctypes.c_int(0), ctypes.create_string_buffer(1024)
        h = lib.fib_scene_read_ini_text(name.encode(), text.encode(), ctypes.byref(st), msg, len(msg))
        if not h:
            _check(st.value or 1, msg)
        return cls(_handle=h)

    def __del__(self):
        h, self._h = getattr(self, "_h", None), None
        if h:
            self._lib.fib_scene_free(h)

    def _set_all(self, items):
        msg = ctypes.create_string_buffer(1024)
        for k, v in items:
            _check(self._lib.fib_scene_set(self._h, str(k).encode(), _word(v).encode(), msg, len(msg)), msg)

    def _validate(self):
        bad, msg = ctypes.create_string_buffer(64), ctypes.create_string_buffer(1024)
        _check(self._lib.fib_scene_validate(self._h, bad, len(bad), msg, len(msg)), msg)

    def copy(self, **keys):
        """A copy with ``keys`` changed (``run.t_end=...`` cannot be a Python
        keyword: pass ``**{"run.t_end": 10}``)."""
        h = self._lib.fib_scene_clone(self._h)
        if not h:
            raise MemoryError("fib_scene_clone")
        return Scene(keys, _handle=h)

    def set(self, **keys):
        """Change keys in place and validate (``s.set(**{"fiber.N": 30})``)."""
        self._set_all(_flatten(keys))
        self._validate()
        return self

    @staticmethod
    def _py(v):
        if v.kind == 0:
            return int(v.i)
        if v.kind == 1:
            return float(v.x)
        return v.s.decode("utf-8", "replace")

    def __getitem__(self, key):
        """The value of one key, e.g. ``s["fiber.2.z0"]`` (int, float or str)."""
        v = _Value()
        if self._lib.fib_scene_get(self._h, key.encode(), ctypes.byref(v)):
            raise KeyError(key)
        return self._py(v)

    def values(self):
        """Every key of the resolved scene with its value, in --help order."""
        out = {}
        for i in range(self._lib.fib_scene_value_count(self._h)):
            v = _Value()
            if self._lib.fib_scene_value_at(self._h, i, ctypes.byref(v)) == 0:
                out[v.key.decode()] = self._py(v)
        return out

    def units(self):
        """The unit of every key (``"d"``, ``"d/v_m"``, ``"1"``, ...)."""
        out = {}
        for i in range(self._lib.fib_scene_value_count(self._h)):
            v = _Value()
            if self._lib.fib_scene_value_at(self._h, i, ctypes.byref(v)) == 0:
                out[v.key.decode()] = (v.unit or b"").decode()
        return out

    def to_ini(self, header=None):
        """The scene as a runnable INI text (what ``/parameters/scene_text`` holds)."""
        p = self._lib.fib_ini_resolved_text(self._h, header.encode() if header else None, None)
        if not p:
            raise ValueError("the scene holds a word INI cannot carry")
        try:
            return ctypes.string_at(p).decode()
        finally:
            self._lib._free(p)

    @property
    def rung(self):
        """The rung that runs (``model.rung`` with ``auto`` resolved): the
        resolved INI text is where the library exposes it."""
        section = None
        for line in self.to_ini().splitlines():
            if line.startswith("["):
                section = line.strip("[]")
            elif section == "model" and line.startswith("rung = "):
                return line.split("=", 1)[1].strip()
        raise RuntimeError("no model.rung in the resolved scene")

    @property
    def n_beads(self):
        """Beads of all fibers (B)."""
        return int(self._lib.fib_scene_beads(self._h))

    def initial_positions(self):
        """The initial bead positions, array (B, 3) in d, fiber by fiber."""
        r = np.empty((self.n_beads, 3))
        self._lib.fib_scene_initial_positions(self._h, _ptr(r))
        return r

    # -- hydrodynamics --

    def _mobility(self):
        st, msg = ctypes.c_int(0), ctypes.create_string_buffer(1024)
        m = self._lib.fib_scene_mobility(self._h, ctypes.byref(st), msg, len(msg))
        if not m:
            _check(st.value or 1, msg)
        return m

    def _positions(self, r):
        return self.initial_positions() if r is None else _array(r, (self.n_beads, 3), "r")

    def mobility_matrix(self, r=None):
        """The dense mobility M (3B, 3B) of the scene's rung at positions ``r``
        ((B, 3), default: the initial beads): row 3i+c, column 3j+e holds
        dU_(i,c)/dF_(j,e), in v_m/f0 (what ``fibflow mobility`` prints)."""
        r = self._positions(r)
        B = self.n_beads
        M = np.empty((3 * B, 3 * B))
        m = self._mobility()
        try:
            st = self._lib.fib_mobility_assemble(m, _ptr(r), _ptr(M))
        finally:
            self._lib.fib_mobility_free(m)
        _check(st, ctypes.create_string_buffer(1))
        return M

    def ambient(self, r=None):
        """The ambient bead velocities U_amb (B, 3) in v_m at ``r``: v0, its
        Faxen term and the rung's stresslet coupling (doc/model.md sections 2-4)."""
        r = self._positions(r)
        U = np.empty_like(r)
        m = self._mobility()
        try:
            st = self._lib.fib_mobility_ambient(m, _ptr(r), _ptr(U))
        finally:
            self._lib.fib_mobility_free(m)
        _check(st, ctypes.create_string_buffer(1))
        return U

    def forces(self, r=None):
        """The fibers' elastic forces (springs, bending) plus the wall repulsion
        when channel.repulsion > 0, array (B, 3) in f0, at ``r``."""
        r = self._positions(r)
        F = np.empty_like(r)
        run = self._run_handle()
        try:
            st = self._lib.fib_run_forces(run, _ptr(r), _ptr(F))
        finally:
            self._lib.fib_run_free(run)
        _check(st, ctypes.create_string_buffer(1))
        return F

    def velocities(self, r=None, forces=None):
        """Bead velocities U = M F + U_amb (B, 3) in v_m at ``r``, with the given
        ``forces`` ((B, 3) in f0) or, by default, the scene's own forces
        (``forces()``): the right-hand side fibflow integrates."""
        r = self._positions(r)
        F = self.forces(r) if forces is None else _array(forces, r.shape, "forces")
        U = np.empty_like(r)
        m = self._mobility()
        try:
            st = self._lib.fib_mobility_apply(m, _ptr(r), _ptr(F), _ptr(U))
        finally:
            self._lib.fib_mobility_free(m)
        _check(st, ctypes.create_string_buffer(1))
        return U + self.ambient(r)

    # -- runs --

    def _run_handle(self):
        st, msg = ctypes.c_int(0), ctypes.create_string_buffer(1024)
        run = self._lib.fib_run_alloc(self._h, ctypes.byref(st), msg, len(msg))
        if not run:
            _check(st.value or 1, msg)
        return run

    def run(self, **keys):
        """Integrate the scene (with ``keys`` changed for this run only, e.g.
        ``**{"run.t_end": 100}``) and return a ``RunResult``: the frames a
        ``fibflow`` run writes (``output.file`` is not written) and its summary."""
        scene = self.copy(**keys) if keys else self
        lib = self._lib
        run = scene._run_handle()
        ts, steps, rs, obs = [], [], [], []
        err = []

        def on_frame(_ctx, fp):
            try:
                fr = fp.contents
                B, nf = fr.n_beads, fr.n_fibers
                ts.append(fr.t)
                steps.append(fr.step)
                rs.append(np.ctypeslib.as_array(fr.r, shape=(3 * B,)).reshape(B, 3).copy())
                nobs = len(_obs_names(lib))
                obs.append(np.ctypeslib.as_array(fr.obs, shape=(nobs * nf,)).reshape(nobs, nf).copy())
                return 0
            except Exception as e:  # an exception cannot cross the C frames
                err.append(e)
                return 1

        cb = _FRAME_FN(on_frame)
        hooks = _Hooks(cb, None, None, None)
        msg = ctypes.create_string_buffer(1024)
        try:
            st = lib.fib_run_execute(run, ctypes.byref(hooks), msg, len(msg))
            if err:
                raise err[0]
            _check(st, msg)
            summary = _summary(lib, lib.fib_run_get_summary(run).contents)
        finally:
            lib.fib_run_free(run)
        names = _obs_names(lib)
        o = np.array(obs).reshape(len(ts), len(names), -1) if obs else np.empty((0, len(names), 0))
        return RunResult(np.array(ts), np.array(steps), np.array(rs),
                         {n: o[:, k, :] for k, n in enumerate(names)}, summary)

    def __repr__(self):
        return "Scene(%d beads, rung %s)" % (self.n_beads, self.rung)


def _obs_names(lib):
    names = []
    k = 0
    while True:
        p = lib.fib_obs_name(k)
        if not p:
            return names
        names.append(p.decode())
        k += 1


def _summary(lib, s):
    fibers = []
    for f in range(s.n_fibers):
        fr = s.fiber[f]
        n = fr.n_flips

        def arr(p, m):
            return np.ctypeslib.as_array(p, shape=(m,)).copy() if m > 0 and p else np.empty(0)
        fibers.append({"n_flips": int(n), "flips": arr(fr.flips, n), "z_mid_flip": arr(fr.z_mid_flip, n),
                       "tau": arr(fr.tau, n - 1 if n else 0), "dz_mid": arr(fr.dz_mid, n - 1 if n else 0),
                       "dz_per_tau": fr.dz_per_tau, "migration_rate": fr.migration_rate,
                       "lag_rate": fr.lag_rate})
    return {"status": lib.fib_end_word(s.end).decode(), "detail": s.detail.decode("utf-8", "replace"),
            "t_final": s.t_final, "n_steps": int(s.n_steps), "n_rhs": int(s.n_rhs), "n_jac": int(s.n_jac),
            "cpu_s": s.cpu_s, "wall_s": s.wall_s, "fibers": fibers}


class RunResult:
    """A finished run: ``t`` (F,) in d/v_m, ``step`` (F,), ``r`` (F, B, 3) in d,
    ``obs[name]`` (F, n_fibers) for each observable of doc/output.md (fibers
    are columns 0.. here; use ``observable(name, fiber)`` for 1-based access),
    and ``summary``: status, counters and per fiber its flips and tumbling
    times ``tau`` (the /observables and /fibflow/result of a run file)."""

    def __init__(self, t, step, r, obs, summary):
        self.t, self.step, self.r, self.obs, self.summary = t, step, r, obs, summary

    @property
    def n_fibers(self):
        return len(self.summary["fibers"])

    def _fiber(self, fiber):
        if not isinstance(fiber, (int, np.integer)) or not 1 <= fiber <= self.n_fibers:
            raise ValueError("fiber = %r: fibers are numbered 1 .. %d" % (fiber, self.n_fibers))
        return int(fiber) - 1

    def observable(self, name, fiber=1):
        """(t, values) of observable ``name`` for fiber ``fiber`` (1-based)."""
        return self.t, self.obs[name][:, self._fiber(fiber)]

    def tau(self, fiber=1):
        """Tumbling times tau_k (d/v_m) of fiber ``fiber`` (1-based)."""
        return self.summary["fibers"][self._fiber(fiber)]["tau"]

    def flips(self, fiber=1):
        """Flip times (d/v_m) of fiber ``fiber`` (1-based)."""
        return self.summary["fibers"][self._fiber(fiber)]["flips"]

    def __repr__(self):
        return "RunResult(%s at t = %g, %d frames)" % (self.summary["status"], self.summary["t_final"], len(self.t))
