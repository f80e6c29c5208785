#!/usr/bin/env python3
"""The multipole rung's generated tables (lib/multipole_tables.c) against their generator.

Oracle: scripts/derive/multipole.py, rerun here into a temporary file; the generator itself
checks its tables (orthonormal basis, one sphere's Stokes and rotational drag and Lamb's
toroidal eigenvalues, the series stopping at order 2L + 4, a brute-force double surface
quadrature at r = 8a, the RPY limit at L = 1) and exits non-zero if one fails.  The committed
file must hold the same entries (the same indices, powers and exponents, exactly) and the same numbers to
1e-12 of the largest of each table (the last bits may differ with numpy's and the BLAS's
summation order).  Prints "multipole-tables: N passed, M failed"."""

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


def tables(path):
    """{array name: list of its numbers} of a generated C file."""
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


with tempfile.TemporaryDirectory() as tmp:
    fresh = os.path.join(tmp, "tables.c")
    p = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "derive", "multipole.py"), "--out", fresh],
                       capture_output=True, text=True)
    check(p.returncode == 0, "the generator's own checks pass: %s" % (p.stdout[-400:] + p.stderr[-400:]))
    if p.returncode == 0:
        a, b = tables(os.path.join(ROOT, "lib", "multipole_tables.c")), tables(fresh)
        check(sorted(a) == sorted(b), "the same arrays: %s / %s" % (sorted(a), sorted(b)))
        for name in sorted(set(a) & set(b)):
            x, y = a[name], b[name]
            if len(x) != len(y):
                check(False, "%s: %d numbers committed, %d generated" % (name, len(x), len(y)))
                continue
            ints = [(u, v) for u, v in zip(x, y) if isinstance(u, int) or isinstance(v, int)]
            check(all(u == v for u, v in ints), "%s: the same indices, powers and exponents" % name)
            fl = [(u, v) for u, v in zip(x, y) if isinstance(u, float) and isinstance(v, float)]
            scale = max([abs(v) for _, v in fl] + [1e-300])
            dev = max([abs(u - v) for u, v in fl] + [0.0]) / scale
            check(dev <= 1e-12, "%s: committed = generated to %.2g of its largest entry" % (name, dev))
sys.exit(check.summary())
