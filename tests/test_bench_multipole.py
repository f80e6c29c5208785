#!/usr/bin/env python3
"""The multipole trade table of `make bench` (scripts/bench_multipole.py) on synthetic runs.

Oracle: hand-computed differences.  `multipole-L3` with tau1 = 2288.559 against HYDROLIB's
2265.857 at L = 3 (tests/data/hydrolib_tau.txt) is +1.00 %; `multipole-L1` has no HYDROLIB number (dash); `rpy` has no order
(dash); a run that did not reach its flips (t-end, no tau) shows dashes and counts as bad.
Prints "bench-multipole: N passed, M failed"."""

import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "scripts"))

import bench_multipole as B  # noqa: E402
from scripttest import Checks  # noqa: E402

check = Checks("bench-multipole")


def run(rung, L, tau1, status="max-flips"):
    return {"rung": rung, "L": L, "status": status, "flips": 3, "tau1": tau1, "tau2": tau1 + 0.3,
            "cpu_s": 12.34, "n_rhs": 3000}


rows = [run("rpy", "", 2195.4), run("multipole-L1", 1, 2377.9), run("multipole-L3", 3, 2288.559),
        run("multipole-L4", 4, math.nan, "t-end")]
text, bad = B.table(rows)
lines = {l.split("|")[1].strip(): [c.strip() for c in l.split("|")[1:-1]] for l in text.splitlines()[2:]}
check(len(lines) == 4, "four rows: %r" % list(lines))
check(lines.get("`multipole-L3`", [""] * 7)[3:5] == ["2265.9", "+1.00 %"], "L3 against HYDROLIB: %r"
      % lines.get("`multipole-L3`"))
check(lines.get("`multipole-L1`", [""] * 7)[3:5] == ["–", "–"], "L1 has no reference: %r" % lines.get("`multipole-L1`"))
check(lines.get("`rpy`", [""] * 7)[1:5] == ["2195.4", "2195.7", "–", "–"], "rpy row: %r" % lines.get("`rpy`"))
check(lines.get("`multipole-L4`", [""] * 7)[1:5] == ["–", "–", "2297.8", "–"], "unfinished run: %r"
      % lines.get("`multipole-L4`"))
check(lines.get("`rpy`", [""] * 7)[5:7] == ["12.3", "3000"], "CPU and RHS columns: %r" % lines.get("`rpy`"))
check(bad == 1, "one run short of its flips: %d" % bad)
# the reference read from tests/data/hydrolib_tau.txt: its rtol 1e-8 runs, not the tighter rerun
ref = B.hydrolib_tau()
check(sorted(ref) == [2, 3, 4], "HYDROLIB tau at L = 2, 3, 4: %r" % ref)
check(abs(ref.get(3, 0) - 2265.8565747998168) < 1e-9, "L = 3 is the rtol 1e-8 run: %r" % ref.get(3))
sys.exit(check.summary())
