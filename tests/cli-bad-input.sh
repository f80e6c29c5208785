#!/bin/sh
# cli-bad-input.sh -- fibflow on bad input: every class exits 2 with one line on
# stderr that names the place (FILE:LINE or the option), the key and the value,
# and writes nothing (no output file, no .part).  Also: --help and --version,
# a good tiny run, an existing output surviving a failed run, SIGINT.
# Run with FIBFLOW set to the program (make check does that).
: "${FIBFLOW:?set FIBFLOW to the fibflow program}"
case $FIBFLOW in /*) ;; *) FIBFLOW=$(pwd)/$FIBFLOW ;; esac
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
set -f # needles such as "[fibre]" must not glob

pass=0 fail=0 n=0
result() { # NAME WHY: WHY empty means passed
  if [ -z "$2" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $1:$2"; fi
}

# bad NAME SCENE NEEDLES ARGS...: run in a fresh directory holding scene.ini
# (SCENE, printf %b escapes; none if empty); expect exit 2, exactly one line
# on stderr containing every '|'-separated NEEDLE, and no new file.
bad() {
  name=$1 text=$2 needles=$3
  shift 3
  n=$((n + 1))
  d=$tmp/case$n
  mkdir "$d"
  [ -n "$text" ] && printf '%b' "$text" >"$d/scene.ini"
  (cd "$d" && exec "$FIBFLOW" "$@") >"$tmp/out" 2>"$tmp/err"
  rc=$?
  why=""
  [ "$rc" -eq 2 ] || why="$why exit $rc, want 2;"
  lines=$(wc -l <"$tmp/err")
  [ "$lines" -eq 1 ] || why="$why $lines lines on stderr;"
  old_ifs=$IFS
  IFS='|'
  for s in $needles; do
    grep -qF -- "$s" "$tmp/err" || why="$why no \"$s\";"
  done
  IFS=$old_ifs
  left=$(ls -A "$d" | grep -vx 'scene.ini')
  [ -z "$left" ] || why="$why wrote $(echo $left);"
  [ -s "$tmp/out" ] && why="$why wrote to stdout;"
  [ -n "$why" ] && why="$why stderr: $(head -c 300 "$tmp/err")"
  result "$name" "$why"
}

# ---- the scene file ----------------------------------------------------------
bad unknown-section '[fiber]\nN = 20\n[fibre]\nN = 5\n' 'scene.ini:4:|fibre.N|5|unknown section' scene.ini
bad unknown-key '[fiber]\nbeads = 5\n' 'scene.ini:2:|fiber.beads|5|unknown key' scene.ini
bad dotted-key '[fiber]\n2.z0 = 5\n' 'scene.ini:2:|2.z0|5' scene.ini
bad malformed-int '[fiber]\nN = 1.5\n' 'scene.ini:2:|fiber.N|1.5|not an integer' scene.ini
bad malformed-real '[fiber]\nk = ten\n' 'scene.ini:2:|fiber.k|ten|not a number' scene.ini
bad empty-value '[fiber]\nk =\n' 'scene.ini:2:|fiber.k|not a number' scene.ini
bad trailing-junk '; x\n[fiber]\n\nk = 10x\n' 'scene.ini:4:|fiber.k|10x' scene.ini
bad hash-comment '[fiber]\nN = 20 # beads\n' 'scene.ini:2:|fiber.N|20 # beads' scene.ini
bad out-of-range '[fiber]\nN = 1\n' 'scene.ini:2:|fiber.N = 1|must be >= 2' scene.ini
bad out-of-range-h '[channel]\nh = 1\n' 'scene.ini:2:|channel.h = 1|> 2' scene.ini
bad walls-3 '[channel]\nwalls = 3\n' 'scene.ini:2:|channel.walls = 3' scene.ini
bad unknown-flow '[flow]\ntype = swirl\n' 'scene.ini:2:|flow.type|swirl|unknown flow type' scene.ini
bad unknown-rung '[model]\nrung = stokes\n' 'scene.ini:2:|model.rung|stokes|unknown rung' scene.ini
bad unknown-stepper '[run]\nstepper = euler\n' 'scene.ini:2:|run.stepper|euler|unknown stepper' scene.ini
bad duplicate-key '[fiber]\nN = 20\nk = 5\nN = 30\n' 'scene.ini:4:|fiber.N|30|lines 2 and 4' scene.ini
bad syntax '[fiber]\nN 20\n' 'scene.ini:2:|N 20|syntax error' scene.ini
bad syntax-section '[fiber\nN = 20\n' 'scene.ini:1:|[fiber' scene.ini
bad outside-section 'N = 20\n' 'scene.ini:1:|N|20|outside any section' scene.ini
bad missing-scene '' 'missing.ini|cannot read' missing.ini

# Issue 12: input inih would drop silently, refused with the line.
bad one-line-section '[fiber]\nN = 20\n[run] t_end = 100\n' 'scene.ini:3:|t_end = 100|[run]|own line' scene.ini
bad cr-line-endings '[run]\rt_end = 100\r' 'scene.ini:1:|carriage return' scene.ini
bad cr-in-a-line '[fiber]\nN = 20\rk = 5\n' 'scene.ini:2:|carriage return' scene.ini
# Runs refused up front: too many frames, more memory than the machine has.
bad too-many-frames '' 'run.dt_out = 1e-300|1e+07' --set run.dt_out=1e-300
bad too-much-memory '' '100000 beads|GB|memory' --set fiber.N=100000
# Bytes that are not printable are quoted, so the message stays one line.
bad non-printable '' 'fiber.N=\xff' --set "$(printf 'fiber.N=\377')"
bad newline-in-value '' 'fiber.N=2\x0a' --set "$(printf 'fiber.N=2\nx')"

# ---- cross-key validation, reported where the key was given -----------------
bad bead-below-wall '[fiber]\nN = 20\nz0 = 0.2\n' 'scene.ini:3:|fiber.z0|0.2|bead 1' scene.ini
bad bead-above-wall '[fiber]\nz0 = 49.8\n' 'scene.ini:2:|fiber.z0|49.8' scene.ini
bad bead-tilted-out '[fiber]\nz0 = 2\ntilt = 0.5\n' 'scene.ini:3:|fiber.tilt|0.5|bead 1' scene.ini
bad fiber2-outside '[fiber.2]\nz0 = 49.9\n' 'scene.ini:2:|fiber.2.z0|49.9|fiber 2' scene.ini
bad overlap '[fiber]\nN = 10\n[fiber.2]\nx0 = 0.5\n' 'scene.ini:4:|fiber.2.x0|0.5|overlap' scene.ini
bad overlap-inherited '[fiber]\nz0 = 10\n[fiber.2]\nN = 5\n' 'scene.ini:2:|fiber.z0|10|overlap|fiber.2.z0' scene.ini
bad fiber-gap '[fiber.3]\nz0 = 30\n' 'scene.ini:2:|fiber.3.z0|30|fiber 2' scene.ini
bad poiseuille-one-wall '[channel]\nwalls = 1\n' 'scene.ini:2:|channel.walls|1|poiseuille' scene.ini
bad poiseuille-one-wall-set '' '--set flow.type=poiseuille|channel.walls' \
  --set channel.walls=1 --set flow.type=poiseuille
bad dt-out-after-t-end '' '--set run.dt_out=100|run.t_end = 50' --set run.t_end=50 --set run.dt_out=100

# ---- --set overrides ---------------------------------------------------------
bad set-malformed '' '--set fiber.N=1.5|not an integer' --set fiber.N=1.5
bad set-range '' '--set fiber.N=1|must be >= 2' --set fiber.N=1
bad set-nonfinite '' '--set flow.vm=inf|flow.vm' --set flow.vm=inf
bad set-unknown-section '' '--set fibre.N=3|fibre' --set fibre.N=3
bad set-no-equals '' '--set fiber.N|section.key=value' --set fiber.N
bad set-no-argument '' '--set' --set
bad set-rung '' '--set model.rung=stokes|unknown rung' --set model.rung=stokes
bad set-stepper '' '--set run.stepper=euler|unknown stepper' --set run.stepper=euler
bad set-bead-outside '' '--set fiber.z0=0.1|bead 1' --set fiber.z0=0.1
bad set-after-file '[fiber]\nN = 20\n' '--set fiber.N=0|fiber.N' scene.ini --set fiber.N=0

# The rung's own refusal, with whichever refusing rung is registered.
rungs=$("$FIBFLOW" --help | sed -n '/^Rungs/,/^$/p')
if echo "$rungs" | grep -q '^  rpy-wall1 '; then
  bad rung-refuses '' '--set model.rung=rpy-wall1|rpy-wall1' --set model.rung=rpy-wall1
elif echo "$rungs" | grep -q '^  rpy-wall2 '; then
  bad rung-refuses '' '--set model.rung=rpy-wall2|rpy-wall2' --set model.rung=rpy-wall2 \
    --set channel.walls=0 --set flow.type=shear
else
  echo "skip rung-refuses: no wall rung registered yet"
fi
if echo "$rungs" | grep -q '^  multipole '; then
  # unbounded fluid only: the default two-wall scene, and a bad order
  bad multipole-walls '' '--set model.rung=multipole|multipole|channel.walls = 2' --set model.rung=multipole
  bad multipole-order '' 'model.multipole_order=6|in [1, 5]' --set model.rung=multipole --set channel.walls=0 \
    --set flow.type=shear --set model.multipole_order=6
fi

# ---- options and output paths ------------------------------------------------
bad bad-option '' '--bogus|unknown option' --bogus
bad two-scenes '[fiber]\nN = 20\n' 'other.ini|second scene file' scene.ini other.ini
bad o-no-argument '' '-o|file name' -o
bad unwritable-o '' '-o nodir/x.h5|nodir/x.h5|No such file' -o nodir/x.h5
bad unwritable-output-file '[output]\nfile = nodir/y.h5\n' 'scene.ini:2:|output.file|nodir/y.h5' scene.ini
bad output-is-directory '' '-o .|directory' -o .
bad empty-o '' '-o |must not be empty' -o ''
bad mobility-bad-scene '[fiber]\nN = 1\n' 'scene.ini:2:|fiber.N = 1' mobility scene.ini
bad mobility-with-o '' 'not an option here' mobility -o x.h5

# ---- the environment ----------------------------------------------------------
# FIBFLOW_ISA forces a pair-kernel variant (include/fib_isa.h); a bad value is an
# input error, not a silent fallback.
export FIBFLOW_ISA=sse9
bad isa-unknown '' 'FIBFLOW_ISA|"sse9"|scalar, avx2, avx512'
unset FIBFLOW_ISA
# FIBFLOW_PROGRESS_S sets the interval of progress lines in a log.
export FIBFLOW_PROGRESS_S=soon
bad progress-s-word '' 'FIBFLOW_PROGRESS_S|"soon"|seconds'
export FIBFLOW_PROGRESS_S=-1
bad progress-s-negative '' 'FIBFLOW_PROGRESS_S|"-1"|seconds'
unset FIBFLOW_PROGRESS_S

# ---- what must work ------------------------------------------------------------
why=""
"$FIBFLOW" --help >"$tmp/out" 2>"$tmp/err" || why=" --help failed;"
grep -q 'fiber.N' "$tmp/out" || why="$why no fiber.N in --help;"
grep -q '^  rpy ' "$tmp/out" || why="$why no rung rpy in --help;"
grep -q 'msbdf' "$tmp/out" || why="$why no stepper msbdf in --help;"
[ -s "$tmp/err" ] && why="$why stderr not empty;"
result help "$why"

why=""
"$FIBFLOW" --version >"$tmp/out" 2>&1 || why=" --version failed;"
grep -q '^fibflow [0-9]' "$tmp/out" || why="$why no version: $(cat "$tmp/out");"
result version "$why"

# -V is --version, as for fibflow-sweep (issue 15).
why=""
"$FIBFLOW" -V >"$tmp/out" 2>"$tmp/err" || why=" -V failed: $(head -c 200 "$tmp/err");"
grep -q '^fibflow [0-9]' "$tmp/out" || why="$why no version: $(cat "$tmp/out");"
[ -s "$tmp/err" ] && why="$why stderr not empty;"
result version-V "$why"

mkdir good && cd good || exit 1
why=""
"$FIBFLOW" --set run.t_end=50 --set run.dt_out=10 -o ok.h5 --quiet >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" -eq 0 ] || why=" exit $rc: $(head -c 300 "$tmp/err");"
[ -f ok.h5 ] || why="$why no ok.h5;"
[ -e ok.h5.part ] && why="$why ok.h5.part left;"
[ -s "$tmp/err" ] && why="$why --quiet printed: $(head -c 200 "$tmp/err");"
result good-run "$why"

# Progress in a log (issue 15): with stderr a file, plain lines ending in a
# newline (no carriage return) every FIBFLOW_PROGRESS_S seconds (0: at every
# output frame), each fiber's flips in fiber order; --quiet silences them.
why=""
FIBFLOW_PROGRESS_S=0 "$FIBFLOW" --set fiber.N=10 --set fiber.2.z0=30 --set run.dt_out=50 \
  -o prog.h5 >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" -eq 0 ] || why=" exit $rc: $(head -c 300 "$tmp/err");"
np=$(grep -c '^fibflow: t = [0-9.e+]* / 20000  steps [0-9]*  flips [0-9]*,[0-9]*  ETA .*  elapsed ' "$tmp/err")
[ "$np" -ge 10 ] || why="$why $np progress lines, want >= 10: $(head -c 300 "$tmp/err");"
tr -d '\n' <"$tmp/err" | grep -q "$(printf '\r')" && why="$why a carriage return in the log;"
# The last line before the summary: fiber 1 (z0 = 15) has flipped more often than fiber 2 (z0 = 30).
last=$(grep '^fibflow: t = ' "$tmp/err" | tail -1)
echo "$last" | grep -qE ' flips [5-9],3 ' || why="$why last progress line $last, want flips 5..9,3;"
result progress-log "$why"
why=""
FIBFLOW_PROGRESS_S=0 "$FIBFLOW" --set run.t_end=200 --set run.dt_out=10 -q -o progq.h5 >"$tmp/out" 2>"$tmp/err"
[ -s "$tmp/err" ] && why=" --quiet printed: $(head -c 200 "$tmp/err");"
result progress-log-quiet "$why"
# The default interval is a minute: a short run writes no progress line.
why=""
"$FIBFLOW" --set run.t_end=200 --set run.dt_out=10 -o progd.h5 >"$tmp/out" 2>"$tmp/err"
grep -q '^fibflow: t = ' "$tmp/err" && why=" a progress line within a minute: $(head -c 200 "$tmp/err");"
result progress-log-default "$why"

# OpenBLAS's load-time worker threads (fibflow.c, driver_openblas_quiet_start):
# started without OPENBLAS_NUM_THREADS, a 20-bead run (one pair-pass thread)
# has one thread.  On a one-core machine OpenBLAS starts no workers either
# way, so this can fail only where it matters.
why=""
env -u OPENBLAS_NUM_THREADS -u OMP_NUM_THREADS "$FIBFLOW" -q --set run.t_end=1e6 --set run.max_flips=0 \
  --set run.max_wall_s=30 -o thr.h5 >"$tmp/out" 2>"$tmp/err" &
pid=$!
sleep 1
thr=$(awk '/^Threads:/ {print $2}' /proc/$pid/status 2>/dev/null)
kill -INT $pid 2>/dev/null
wait $pid
[ "$thr" = 1 ] || why=" $thr threads, want 1;"
result openblas-one-thread "$why"

# run.rtol above 1e-3 (README: flips not resolved) is a warning where it was
# given, not an error: the run goes on; --quiet keeps it; none at 1e-3.
rtol_case() { # NAME NEEDLE|"" ARGS...: exit 0, a file, and the warning line or none
  name=$1 needle=$2
  shift 2
  why=""
  rm -f rtol.h5
  "$FIBFLOW" "$@" -q -o rtol.h5 >"$tmp/out" 2>"$tmp/err"
  rc=$?
  [ "$rc" -eq 0 ] || why=" exit $rc;"
  [ -f rtol.h5 ] || why="$why no rtol.h5;"
  nw=$(grep -c 'warning' "$tmp/err")
  if [ -n "$needle" ]; then
    [ "$nw" -eq 1 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] || why="$why $nw warnings, want one line;"
    grep -qF -- "$needle" "$tmp/err" || why="$why no \"$needle\";"
    grep -q 'above 1e-3.*README' "$tmp/err" || why="$why no advice;"
  else
    [ -s "$tmp/err" ] && why="$why printed;"
  fi
  [ -n "$why" ] && why="$why stderr: $(head -c 300 "$tmp/err")"
  result "$name" "$why"
}
printf '[run]\nt_end = 200\nrtol = 0.1\n' >rtol.ini
rtol_case rtol-warn-file 'rtol.ini:3: run.rtol = 0.1: warning: ' rtol.ini
rtol_case rtol-warn-set '--set run.rtol=1e-1: warning: ' --set run.t_end=200 --set run.rtol=1e-1
rtol_case rtol-no-warn-1e-3 '' --set run.t_end=200 --set run.rtol=1e-3
rtol_case rtol-no-warn-default '' --set run.t_end=200

# An existing output file survives every failure: parse, validation, option.
echo keep >keep.h5
for args in "--set fiber.N=1" "--set fiber.z0=0.1" "--set model.rung=stokes" "--bogus"; do
  why=""
  # shellcheck disable=SC2086 # args is split on purpose
  "$FIBFLOW" $args -o keep.h5 >/dev/null 2>&1
  rc=$?
  [ "$rc" -eq 2 ] || why=" exit $rc;"
  [ "$(cat keep.h5)" = keep ] || why="$why keep.h5 changed;"
  [ -e keep.h5.part ] && why="$why keep.h5.part left;"
  result "existing-output-survives($args)" "$why"
done
printf '[fiber]\nz0 = 0.2\n[output]\nfile = keep.h5\n' >keep.ini
why=""
"$FIBFLOW" keep.ini >/dev/null 2>"$tmp/err"
[ $? -eq 2 ] || why=" exit not 2;"
[ "$(cat keep.h5)" = keep ] || why="$why keep.h5 changed;"
result existing-output-file-key-survives "$why"

# SIGINT ends the run as "interrupted", exit 0, and the file is finished and renamed.
why=""
"$FIBFLOW" --set run.t_end=1e7 --set run.max_flips=0 -o int.h5 --quiet 2>"$tmp/err" &
pid=$!
i=0
while [ ! -e int.h5.part ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
sleep 0.3
kill -INT $pid 2>/dev/null
wait $pid
rc=$?
[ "$rc" -eq 0 ] || why=" exit $rc: $(head -c 300 "$tmp/err");"
[ -f int.h5 ] || why="$why no int.h5;"
[ -e int.h5.part ] && why="$why int.h5.part left;"
if command -v h5dump >/dev/null 2>&1 && [ -f int.h5 ]; then
  h5dump -a /fibflow/status int.h5 2>/dev/null | grep -q '"interrupted"' || why="$why status not interrupted;"
fi
result sigint "$why"
# A run that becomes non-finite keeps its initial frame (finite, the initial
# positions) and its last finite frame; no frame of NaN.
why=""
"$FIBFLOW" --set flow.vm=1e308 -o nonfinite.h5 --quiet 2>"$tmp/err"
rc=$?
[ "$rc" -eq 0 ] || why=" exit $rc: $(head -c 300 "$tmp/err");"
if command -v "${PYTHON:-python3}" >/dev/null 2>&1 && [ -f nonfinite.h5 ]; then
  out=$("${PYTHON:-python3}" -c 'import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
v = f["particles/fiber/position/value"][:]
s = f["fibflow"].attrs["status"]
ok = len(v) >= 1 and np.isfinite(v).all() and abs(v[0, 0, 2] - 15) < 1e-12 and s == b"non-finite"
print("ok" if ok else "frames %d finite %s z0 %s status %s" % (len(v), np.isfinite(v).all(), v[0, 0, 2] if len(v) else None, s))' nonfinite.h5 2>&1)
  [ "$out" = ok ] || why="$why $out;"
fi
result nonfinite-keeps-frames "$why"
cd .. || exit 1

echo "cli-bad-input: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
