#!/usr/bin/env python3
"""The multipole rung's generated tables (lib/multipole_tables.c) against their generator.

Oracle: scripts/derive/multipole.py, rerun here into a temporary file; the generator itself
checks its tables (orthonormal basis, one sphere's Stokes and rotational drag and Lamb's
toroidal eigenvalues, the series stopping at order 2L + 4, a brute-force double surface
quadrature at r = 8a, the RPY limit at L = 1) and exits non-zero if one fails.  The committed
file must describe the same tables: every pair-series, self-block, spherical-harmonic and
moment entry equal to 1e-12 of its table's largest, an entry missing on one side counting as
zero.  (The generator drops entries below 1e-14 of the largest as rounding, so which of those
tiny entries are written depends on numpy's and the BLAS's summation order: seen on CI, one
entry more of the 1824 pair entries.)  Prints "multipole-tables: N passed, M failed"."""

import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from scripttest import Checks  # noqa: E402

check = Checks("multipole-tables")
NUM = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def arrays(path):
    """{array name: list of its numbers (ints where written as integers)} of a generated C file."""
    out, name = {}, None
    with open(path) as fh:
        for line in fh:
            m = re.match(r"const\s+\w+(?:\s+\w+)?\s+(fib_mp_\w+)(?:\[[^\]]*\])*\s*=\s*(.*)", line)
            if m:
                name = m.group(1)
                out[name] = []
                line = m.group(2)
            if name:
                out[name] += [int(x) if re.fullmatch(r"[-+]?\d+", x) else float(x) for x in NUM.findall(line)]
                if line.rstrip().endswith(";"):
                    name = None
    return out


def tables(path):
    """The tables as maps from their keys to values: pair {(k, j, N): c}, self {(k, j): c},
    spherical harmonics {(harmonic, i, j, k): c}, moments {position: value}."""
    a = arrays(path)
    pair = {tuple(a["fib_mp_pair"][q:q + 3]): a["fib_mp_pair"][q + 3] for q in range(0, len(a["fib_mp_pair"]), 4)}
    self_ = {tuple(a["fib_mp_self"][q:q + 2]): a["fib_mp_self"][q + 3] for q in range(0, len(a["fib_mp_self"]), 4)}
    start, terms = a["fib_mp_sh_start"], a["fib_mp_sh_terms"]
    sh = {}
    for h in range(len(start) - 1):
        for t in range(start[h], start[h + 1]):
            sh[(h,) + tuple(terms[4 * t:4 * t + 3])] = terms[4 * t + 3]
    mom = dict(enumerate(a["fib_mp_moment"]))
    return {"pair series": pair, "self block": self_, "spherical harmonics": sh, "moments": mom,
            "moment exponents": dict(enumerate(a["fib_mp_moment_exp"]))}


with tempfile.TemporaryDirectory() as tmp:
    fresh = os.path.join(tmp, "tables.c")
    p = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "derive", "multipole.py"), "--out", fresh],
                       capture_output=True, text=True)
    check(p.returncode == 0, "the generator's own checks pass: %s" % (p.stdout[-400:] + p.stderr[-400:]))
    if p.returncode == 0:
        A, B = tables(os.path.join(ROOT, "lib", "multipole_tables.c")), tables(fresh)
        for name in A:
            x, y = A[name], B[name]
            keys = set(x) | set(y)
            scale = max([abs(v) for v in y.values()] + [1e-300])
            dev = max([abs(x.get(k, 0) - y.get(k, 0)) for k in keys] + [0.0]) / scale
            check(dev <= 1e-12, "%s: committed = generated to %.2g of the largest entry (%d / %d entries)"
                  % (name, dev, len(x), len(y)))
        check(A["moment exponents"] == B["moment exponents"], "the same moment exponents")
sys.exit(check.summary())
