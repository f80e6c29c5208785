#!/usr/bin/env python3
"""Floating-point operations per velocity evaluation, counted, and the flop rate.

Part of `make bench`.  For each (rung, N) row of bench_velocity's table it runs
`bench_velocity --evals=RUNG:N:K` under valgrind's callgrind for K = 1 and
K = 3 with per-instruction counts (--dump-instr=yes), maps every executed
instruction address to its mnemonic with objdump (the program, libfibflow
linked in, and the shared libraries such as OpenBLAS), and counts double-
precision arithmetic: add/sub/mul/div/sqrt scalar = 1, packed = 2 per 128 bits
of width, fused multiply-add twice that.  Comparisons, min/max, conversions
and sign flips are not counted.  The difference of the two runs over 2 is the
count of one evaluation, without set-up.  Dividing by the time per evaluation
of the table gives the flop rate.

The count runs the scalar pair kernels (FIBFLOW_ISA=scalar: callgrind cannot
run AVX-512, and vector remainders would inflate the count), so the rate is
useful flops per second of the timed (fastest) variant.

Rows too slow to run under callgrind (more than --max-us native microseconds
per evaluation, callgrind being ~50x slower) are left uncounted (nan).

Usage: bench_flops.py VELOCITY.csv --bench PATH/bench_velocity [--out FILE.csv] [--max-us US]
"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys
import tempfile

FLOP_RE = re.compile(r"^v?(add|sub|mul|div|sqrt)(s|p)d$")
FMA_RE = re.compile(r"^vf(n?m)(add|sub)(132|213|231)?(s|p)d$")


def width_factor(operands):
    if "%zmm" in operands:
        return 4
    if "%ymm" in operands:
        return 2
    return 1


def flops_of(mnemonic, operands):
    m = FLOP_RE.match(mnemonic)
    if m:
        return 1 if m.group(2) == "s" else 2 * width_factor(operands)
    m = FMA_RE.match(mnemonic)
    if m:
        return 2 if m.group(4) == "s" else 4 * width_factor(operands)
    return 0


_disasm = {}


def flop_map(obj):
    """address -> flops of the instruction there, for one object file."""
    if obj in _disasm:
        return _disasm[obj]
    table = {}
    if os.path.exists(obj):
        out = subprocess.run(["objdump", "-d", "--no-show-raw-insn", obj], capture_output=True, text=True).stdout
        for line in out.splitlines():
            parts = line.split("\t")
            if len(parts) < 2 or not parts[0].strip().endswith(":"):
                continue
            try:
                addr = int(parts[0].strip()[:-1], 16)
            except ValueError:
                continue
            ins = parts[1].split(None, 1)
            if not ins:
                continue
            f = flops_of(ins[0], ins[1] if len(ins) > 1 else "")
            if f:
                table[addr] = f
    _disasm[obj] = table
    return table


def parse_position(tok, last):
    if tok == "*":
        return last
    if tok[0] in "+-":
        return last + int(tok, 0)
    return int(tok, 0)


def count_flops(path):
    """Total counted flops of a callgrind file written with --dump-instr=yes."""
    names = {}
    obj = None
    last = [0, 0]
    skip_next = False
    total = 0
    with open(path) as fh:
        for line in fh:
            line = line.rstrip("\n")
            if not line:
                continue
            c = line[0]
            if c.isdigit() or c in "+-*":
                toks = line.split()
                pos = [parse_position(toks[0], last[0])]
                if len(toks) > 2:
                    pos.append(parse_position(toks[1], last[1]))
                last[0] = pos[0]
                if len(pos) > 1:
                    last[1] = pos[1]
                if skip_next:  # inclusive cost of a call: not this instruction's own
                    skip_next = False
                    continue
                f = flop_map(obj).get(pos[0], 0) if obj else 0
                if f:
                    total += f * int(toks[-1])
            elif line.startswith("calls="):
                skip_next = True
            elif line.startswith("ob="):
                m = re.match(r"ob=\((\d+)\)(?: (.*))?", line)
                if m:
                    if m.group(2):
                        names[m.group(1)] = m.group(2)
                    obj = names.get(m.group(1))
                else:
                    obj = line[3:]
            elif line.startswith("cob="):
                m = re.match(r"cob=\((\d+)\)(?: (.*))?", line)
                if m and m.group(2):
                    names[m.group(1)] = m.group(2)
    return total


def flops_per_eval(bench, rung, n, tmp):
    counts = []
    for k in (1, 3):
        out = os.path.join(tmp, "cg.%s.%d.%d" % (rung, n, k))
        subprocess.run(["valgrind", "--tool=callgrind", "--dump-instr=yes", "--callgrind-out-file=" + out,
                        bench, "--evals=%s:%d:%d" % (rung, n, k)],
                       check=True, capture_output=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1", FIBFLOW_ISA="scalar"))
        counts.append(count_flops(out))
    return (counts[1] - counts[0]) / 2.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--bench", required=True)
    ap.add_argument("--out")
    ap.add_argument("--max-us", type=float, default=20000.0)
    a = ap.parse_args()
    with open(a.csv) as fh:
        rows = list(csv.DictReader(fh))
    if not rows or "us_per_eval" not in rows[0]:
        sys.exit("bench_flops: %s is not bench_velocity's table" % a.csv)
    with tempfile.TemporaryDirectory() as tmp:
        for r in rows:
            us = float(r["us_per_eval"])
            n = int(r["N"])
            if us > a.max_us:
                r["flops_per_eval"] = r["flops_per_pair"] = r["gflops"] = "nan"
            else:
                f = flops_per_eval(a.bench, r["rung"], n, tmp)
                r["flops_per_eval"] = "%.6g" % f
                r["flops_per_pair"] = "%.4g" % (f / (0.5 * n * n))
                r["gflops"] = "%.3g" % (f / (us * 1e-6) / 1e9)
            print("%s,%s,%s,%s,%s,%s" % (r["rung"], r["N"], r["us_per_eval"], r["flops_per_eval"],
                                         r["flops_per_pair"], r["gflops"]), flush=True)
    out = a.out or a.csv
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
