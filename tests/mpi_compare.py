#!/usr/bin/env python3
"""Compare two HDF5 trees object by object, for the fibflow-sweep tests.

    mpi_compare.py A.h5 B.h5                      two sweep files
    mpi_compare.py A.h5:/runs/ID B.h5:/ --single  a sweep run against a fibflow file
    mpi_compare.py --complete A.h5                 print the ids of the complete runs
    mpi_compare.py --expect A.h5 KEY=VALUE...      check /sweep and /summary facts

Equal means: the same link names, link kinds and soft-link targets; the same
attribute names, types and values; the same dataset types, shapes, chunking,
filters and values (NaN equals NaN) -- everything except the attributes cpu_s and
wall_s, the column /summary/cpu_s and the groups parameters/provenance, which
hold timings, host and command line (doc/model.md section 7).  --single also
ignores what only a sweep run has: /parameters scene_text, output.file and
equivalent.*, and the run group's complete attribute, and what only a fibflow
file has: /parameters scene_input (the input as given) and
/fibflow/continuation (a sweep run's state stays on its worker).  Exit 0 when equal; else
the differences (at most 20) on stdout and exit 1.
"""
import sys

import h5py
import numpy as np

TIMING = {"cpu_s", "wall_s"}


def same_values(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


class Compare:
    def __init__(self, single):
        self.single = single
        self.diffs = []

    def diff(self, path, what):
        self.diffs.append(f"{path}: {what}")

    def attrs(self, path, a, b, is_params, is_root):
        ignore = set(TIMING)
        names_a, names_b = set(a.attrs.keys()), set(b.attrs.keys())
        if self.single:
            extra = {"scene_text", "scene_input", "output.file"} if is_params else set()
            extra |= {"complete"} if is_root else set()
            names_a = {n for n in names_a if n not in extra and not n.startswith("equivalent.")}
            names_b = {n for n in names_b if n not in extra and not n.startswith("equivalent.")}
        if names_a != names_b:
            self.diff(path, f"attributes differ: only in A {sorted(names_a - names_b)}, "
                            f"only in B {sorted(names_b - names_a)}")
        for n in sorted(names_a & names_b):
            if n in ignore:
                continue
            ta, tb = a.attrs.get_id(n).dtype, b.attrs.get_id(n).dtype
            if ta != tb:
                self.diff(f"{path}@{n}", f"type {ta} vs {tb}")
            elif not same_values(a.attrs[n], b.attrs[n]):
                self.diff(f"{path}@{n}", f"{a.attrs[n]!r} vs {b.attrs[n]!r}")

    def dataset(self, path, a, b):
        for prop in ("dtype", "shape", "maxshape", "chunks", "compression", "compression_opts",
                     "shuffle"):
            if getattr(a, prop) != getattr(b, prop):
                self.diff(path, f"{prop} {getattr(a, prop)} vs {getattr(b, prop)}")
                return
        if not same_values(a[()], b[()]):
            self.diff(path, "values differ")

    def group(self, path, a, b, is_root=False):
        self.attrs(path, a, b, path.endswith("/parameters"), is_root)
        ka, kb = set(a.keys()), set(b.keys())
        if self.single and path.endswith("/fibflow"):
            ka.discard("continuation")
            kb.discard("continuation")
        if ka != kb:
            self.diff(path, f"members differ: only in A {sorted(ka - kb)}, only in B {sorted(kb - ka)}")
        for n in sorted(ka & kb):
            p = f"{path.rstrip('/')}/{n}"
            if n == "provenance" and path.endswith("parameters"):
                continue
            if path.rstrip("/").endswith("summary") and n in TIMING:
                continue
            la, lb = a.get(n, getlink=True), b.get(n, getlink=True)
            if type(la) is not type(lb):
                self.diff(p, f"link kind {type(la).__name__} vs {type(lb).__name__}")
                continue
            if isinstance(la, h5py.SoftLink):
                if la.path != lb.path:
                    self.diff(p, f"soft link {la.path} vs {lb.path}")
                continue
            if isinstance(la, h5py.ExternalLink):
                if (la.filename, la.path) != (lb.filename, lb.path):
                    self.diff(p, "external link differs")
                continue
            oa, ob = a[n], b[n]
            if isinstance(oa, h5py.Group) != isinstance(ob, h5py.Group):
                self.diff(p, "group vs dataset")
            elif isinstance(oa, h5py.Group):
                self.group(p, oa, ob)
            else:
                self.attrs(p, oa, ob, False, False)
                self.dataset(p, oa, ob)


def open_tree(spec):
    path, _, inner = spec.partition(":")
    f = h5py.File(path, "r")
    return f, f[inner or "/"]


def complete_runs(path):
    with h5py.File(path, "r") as f:
        runs = f.get("runs", {})
        return sorted(k for k in runs if runs[k].attrs.get("complete", 0) == 1)


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def expect(path, facts):
    """KEY=VALUE facts: complete=0|1 (/sweep complete), status:ROW=WORD,
    n_complete=N, incomplete=N (groups without complete), runs=N (groups),
    statuses=WORD,WORD,... (all rows), noresume=ID,... (command line of those
    runs has no --resume), interrupted_incomplete=1 (no run with status
    interrupted is complete), hasframes=1 (every run has a frame), ids=ID,..."""
    bad = []
    with h5py.File(path, "r") as f:
        runs = f["runs"]
        st = [text(x) for x in f["summary/status"][()]] if "summary" in f else []
        ids = [text(x) for x in f["summary/id"][()]] if "summary" in f else []
        for fact in facts:
            k, _, v = fact.partition("=")
            if k == "complete":
                got = int(f["sweep"].attrs.get("complete", 0))
                ok = got == int(v)
            elif k == "runs":
                got = len(runs)
                ok = got == int(v)
            elif k == "n_complete":
                got = sum(1 for r in runs if runs[r].attrs.get("complete", 0) == 1)
                ok = got == int(v)
            elif k == "incomplete":
                got = sum(1 for r in runs if runs[r].attrs.get("complete", 0) != 1)
                ok = got == int(v)
            elif k == "statuses":
                got = ",".join(st)
                ok = got == v
            elif k.startswith("status:"):
                got = st[int(k[7:])]
                ok = got == v
            elif k == "noresume":
                got = [text(runs[i]["parameters/provenance"].attrs["command_line"])
                       for i in v.split(",") if i]
                ok = all("--resume" not in c for c in got)
            elif k == "interrupted_incomplete":
                # every run recorded as interrupted is not complete
                got = [r for r in runs if text(runs[r]["fibflow"].attrs.get("status", b"")) ==
                       "interrupted" and runs[r].attrs.get("complete", 0) == 1]
                ok = not got
            elif k == "hasframes":
                got = [r for r in runs if runs[r]["particles/fiber/position/time"].shape[0] < 1]
                ok = not got
            elif k == "ids":
                got = ",".join(ids)
                ok = got == v
            else:
                got, ok = "unknown fact", False
            if not ok:
                bad.append(f"{fact}: got {got}")
    for b in bad:
        print(f"{path}: {b}")
    return 0 if not bad else 1


def main(argv):
    if len(argv) >= 2 and argv[0] == "--complete":
        print(",".join(complete_runs(argv[1])))
        return 0
    if len(argv) >= 2 and argv[0] == "--expect":
        return expect(argv[1], argv[2:])
    single = "--single" in argv
    args = [a for a in argv if a != "--single"]
    if len(args) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    fa, a = open_tree(args[0])
    fb, b = open_tree(args[1])
    c = Compare(single)
    c.group(a.name, a, b, is_root=True)
    fa.close()
    fb.close()
    for d in c.diffs[:20]:
        print(d)
    if len(c.diffs) > 20:
        print(f"... {len(c.diffs) - 20} more")
    return 1 if c.diffs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
