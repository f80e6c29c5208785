#!/usr/bin/env python3
"""The pair-kernel tables of `make bench` (scripts/bench_pairs.py) on synthetic programs.

Oracle: hand-computed pairs per second and ratios.  A fake bench_pairs answers every
RUNG:N with seconds = c * N^2 * 1e-9, where c depends only on the variant and the thread
count it is run with (FIBFLOW_ISA, BENCH_THREADS): scalar 10, avx2 4, avx512 2, and half
of that on two threads; the velocity evaluation costs twice the M.F product.  A fake
"base" build answers with c = 20.  So M.F runs at 1e9 / c pairs per second at every N
(1e8 for scalar, 5e8 for avx512), and the base build's time over a variant's is 20 / c
(2.0 scalar, 10.0 avx512, 20.0 avx512 on two threads).  A variant the fake refuses
(avx512 when FAKE_NO_AVX512 is set) has no column.  Prints "bench-pairs: N passed,
M failed"."""

import os
import stat
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(os.path.dirname(HERE), "scripts", "bench_pairs.py")
sys.path.insert(0, HERE)
from scripttest import Checks  # noqa: E402

check = Checks("bench-pairs")

FAKE = r'''#!/usr/bin/env python3
import os, sys
isa = os.environ.get("FIBFLOW_ISA", "auto")
if isa == "avx512" and os.environ.get("FAKE_NO_AVX512"):
    sys.exit(2)
c = {"scalar": 10.0, "avx2": 4.0, "avx512": 2.0, "auto": 2.0}[isa] if not os.environ.get("FAKE_BASE") else 20.0
if os.environ.get("BENCH_THREADS") == "2":
    c /= 2
print("rung,N,op,seconds,reps")
for arg in sys.argv[2:]:
    rung, n = arg.split(":")
    t = c * int(n) ** 2 * 1e-9
    print("%s,%s,mf,%.12g,3" % (rung, n, t))
    print("%s,%s,velocity,%.12g,3" % (rung, n, 2 * t))
'''


def cells(text, heading, rung, n):
    """The cells of the row (rung, n) in the table under heading."""
    block = text.split(heading, 1)[1].split("\n## ", 1)[0]
    for line in block.splitlines():
        parts = [p.strip() for p in line.split("|")[1:-1]]
        if len(parts) > 2 and parts[0] == rung and parts[1] == str(n):
            return parts
    return None


with tempfile.TemporaryDirectory() as d:
    fake = os.path.join(d, "bench_pairs")
    with open(fake, "w") as fh:
        fh.write(FAKE)
    os.chmod(fake, stat.S_IRWXU)
    base = os.path.join(d, "base_pairs")
    with open(base, "w") as fh:
        fh.write("#!/bin/sh\nFAKE_BASE=1 exec %s \"$@\"\n" % fake)
    os.chmod(base, stat.S_IRWXU)
    out = os.path.join(d, "pairs.md")
    r = subprocess.run([sys.executable, SCRIPT, fake, "--repeats", "3", "--seconds", "0",
                        "--base", base, "--out", out], capture_output=True, text=True)
    check(r.returncode == 0, "bench_pairs.py exits 0: %s" % r.stderr[-300:])
    text = open(out).read() if os.path.exists(out) else ""
    row = cells(text, "## M.F", "rpy-wall1", 400)
    check(row is not None, "an M.F row for rpy-wall1 at N = 400")
    if row:
        # columns: base, scalar, avx2, avx512, 2 threads
        check(row[2].startswith("5e+07/s"), "base: 5e7 pairs/s, %r" % row[2])
        check(row[3].startswith("1e+08/s"), "scalar: 1e8 pairs/s, %r" % row[3])
        check(row[5].startswith("5e+08/s"), "avx512: 5e8 pairs/s, %r" % row[5])
        check(row[6].startswith("1e+09/s"), "two threads: 1e9 pairs/s, %r" % row[6])
    row = cells(text, "## full velocity", "rpy", 2000)
    check(row is not None and row[5].startswith("2.5e+08/s"), "velocity at half the M.F rate: %r" % row)
    block = text.split("## Speed-up over the base build", 1)[-1]
    sp = [l for l in block.splitlines() if l.startswith("| rpy-wall2 | 100 | mf |")]
    vals = [p.strip() for p in sp[0].split("|")[4:-1]] if sp else []
    check(vals == ["2.00", "5.00", "10.00", "20.00"], "speed-ups 20/c: %r" % vals)

    env = dict(os.environ, FAKE_NO_AVX512="1")
    out2 = os.path.join(d, "pairs2.md")
    r = subprocess.run([sys.executable, SCRIPT, fake, "--repeats", "1", "--seconds", "0", "--out", out2],
                       capture_output=True, text=True, env=env)
    text2 = open(out2).read() if os.path.exists(out2) else ""
    header = [l for l in text2.splitlines() if l.startswith("| rung | N |")]
    check(r.returncode == 0 and header and "avx512" not in header[0] and "avx2" in header[0],
          "an unsupported variant has no column: %r" % header[:1])

sys.exit(check.summary())
