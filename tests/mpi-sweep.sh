#!/bin/sh
# mpi-sweep.sh -- fibflow-sweep under mpirun (issue 5).  Checks:
#   - the 6-run sweep of tests/data/sweep-shear.ini with 1, 2 and 3 ranks gives
#     identical files except cpu_s, wall_s and provenance (tests/mpi_compare.py),
#     and a sweep run equals the same scene run by fibflow;
#   - SIGKILL of the whole job after some runs finished, then --resume: complete,
#     identical to an uninterrupted sweep, no finished run redone;
#   - SIGTERM (to the program, and to mpirun): running runs recorded as
#     interrupted and not complete, exit 143; --resume completes it identically;
#   - failing runs (wall-contact, max-steps) are recorded and the others finish,
#     with more ranks than runs;
#   - bad sweep files and bad use: exit 2, one line naming file, line, key and
#     value, nothing written; an existing output without --resume, --resume on a
#     file from another sweep text; all ranks exit 2 with one message.
# Needs FIBFLOW_SWEEP (make check sets it; FIBFLOW defaults to the program next
# to it) and PYTHON with h5py.  Runs alone: FIBFLOW_SWEEP=build/release/fibflow-sweep
# sh tests/mpi-sweep.sh.  Under SANITIZE=1 leak detection is off for the MPI
# processes (Open MPI's own allocations; ecosystem.md 4.4).  Every mpirun is
# bounded by mpirun --timeout and timeout(1).
: "${FIBFLOW_SWEEP:?set FIBFLOW_SWEEP to the fibflow-sweep program}"
here=$(cd "$(dirname "$0")" && pwd)
case $FIBFLOW_SWEEP in /*) ;; *) FIBFLOW_SWEEP=$(pwd)/$FIBFLOW_SWEEP ;; esac
FIBFLOW=${FIBFLOW:-$(dirname "$FIBFLOW_SWEEP")/fibflow}
case $FIBFLOW in /*) ;; *) FIBFLOW=$(pwd)/$FIBFLOW ;; esac
PYTHON=${PYTHON:-python3}
CMP="$here/mpi_compare.py"
DATA="$here/data/sweep-shear.ini"
tmp=$(mktemp -d) || exit 1
bg=""
cleanup() {
  for p in $bg; do kill -KILL "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap cleanup EXIT
cd "$tmp" || exit 1
set -f

export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1 OPENBLAS_NUM_THREADS=1
fwd="-x OPENBLAS_NUM_THREADS"
if [ "${SANITIZE:-0}" = 1 ]; then
  export ASAN_OPTIONS="detect_leaks=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
  fwd="$fwd -x ASAN_OPTIONS"
fi

pass=0 fail=0
result() { # NAME WHY: WHY empty means passed
  if [ -z "$2" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $1:$2"; fi
}
# mpi NP ARGS...: the program under mpirun, bounded twice.
mpi() {
  np=$1
  shift
  timeout 300 mpirun --timeout 240 --oversubscribe $fwd -np "$np" "$FIBFLOW_SWEEP" "$@"
}
solo() { timeout 240 "$FIBFLOW_SWEEP" "$@"; }
same() { # NAME A B [--single]: the trees compare equal
  out=$("$PYTHON" "$CMP" "$2" "$3" $4 2>&1)
  if [ $? -eq 0 ]; then result "$1" ""; else result "$1" " $(echo "$out" | head -5 | tr '\n' ';')"; fi
}
expect() { # NAME FILE FACT...
  name=$1 file=$2
  shift 2
  out=$("$PYTHON" "$CMP" --expect "$file" "$@" 2>&1)
  if [ $? -eq 0 ]; then result "$name" ""; else result "$name" " $(echo "$out" | tr '\n' ';')"; fi
}
# wait_for FILE PATTERN SECONDS: until grep finds PATTERN (extended) in FILE.
wait_for() {
  i=0
  while [ "$i" -lt $(($3 * 20)) ]; do
    grep -Eq "$2" "$1" 2>/dev/null && return 0
    sleep 0.05
    i=$((i + 1))
  done
  return 1
}
descendants() { # PID: every descendant pid
  for c in $(pgrep -P "$1"); do
    echo "$c"
    descendants "$c"
  done
}

if ! command -v mpirun >/dev/null 2>&1; then
  echo "FAIL mpirun not found (install openmpi-bin: make deps)"
  echo "mpi-sweep: 0 passed, 1 failed"
  exit 1
fi

# ---- help, version, dry run ---------------------------------------------------
why=""
"$FIBFLOW_SWEEP" --help >help.txt 2>&1 || why="$why --help exit $?;"
grep -q 'sweep.zip' help.txt || why="$why --help lacks [sweep.zip];"
"$FIBFLOW_SWEEP" --version | grep -q '^fibflow-sweep ' || why="$why --version;"
result help-version "$why"

why=""
solo "$DATA" --dry-run >dry.txt 2>dry.err || why="$why exit $?;"
[ "$(grep -Ec '^ +[0-9]+  [0-9a-f]{16} ' dry.txt)" -eq 6 ] || why="$why not 6 runs listed;"
[ -e OUT.h5 ] && why="$why wrote a file;"
result dry-run "$why$(head -c 200 dry.err)"

# run.rtol above 1e-3: a warning once per distinct value (0.1 and 1e-1 are
# one), at the [sweep] line, on a dry run and a real one; not an error.
printf '[run]\nt_end = 60\n[sweep]\nfiber.z0 = 5, 10, 15\nrun.rtol = 0.1, 1e-1, 1e-7\n[sweep.zip]\nkeys = fiber.z0, run.rtol\n' >rtol.ini
for mode in dry real; do
  why=""
  if [ $mode = dry ]; then solo rtol.ini --dry-run >rtol.out 2>rtol.err || why=" exit $?;"
  else solo rtol.ini -o rtol.h5 -q >rtol.out 2>rtol.err || why=" exit $?;"; fi
  [ "$(grep -c warning rtol.err)" -eq 1 ] || why="$why $(grep -c warning rtol.err) warnings, want 1;"
  grep -qF 'rtol.ini:5: sweep.run.rtol = 0.1, 1e-1, 1e-7: value 1 "0.1": warning: above 1e-3' rtol.err ||
    why="$why no warning at rtol.ini:5;"
  if [ $mode = dry ]; then
    [ "$(grep -Ec '^ +[0-9]+  [0-9a-f]{16} ' rtol.out)" -eq 3 ] || why="$why not 3 runs listed;"
  else
    [ "$(wc -l <rtol.err)" -eq 1 ] || why="$why $(wc -l <rtol.err) lines on stderr with -q;"
    [ -f rtol.h5 ] || why="$why no rtol.h5;"
  fi
  [ -n "$why" ] && why="$why $(head -c 300 rtol.err)"
  result "rtol-warning-$mode" "$why"
done

# Ranges start:stop:step mix with plain items; --dry-run lists the expanded runs.
printf '[run]\nt_end = 60\n[sweep]\nfiber.z0 = 1, 5:20:5, 40\nfiber.N = 8:12:4\n' >range.ini
why=""
solo range.ini --dry-run >range.out 2>range.err || why=" exit $?;"
got=$(grep -E '^ +[0-9]+  [0-9a-f]{16} ' range.out | awk '{printf "%s/%s ", $4, $5}')
want="1/8 1/12 5/8 5/12 10/8 10/12 15/8 15/12 20/8 20/12 40/8 40/12 "
[ "$got" = "$want" ] || why="$why runs $got, want $want;"
[ -s range.err ] && why="$why stderr: $(head -c 200 range.err)"
result dry-run-ranges "$why"

# ---- 1, 2, 3 ranks give the same file -------------------------------------------
for np in 1 2 3; do
  mpi "$np" "$DATA" -o "np$np.h5" -q >"np$np.out" 2>"np$np.err"
  rc=$?
  why=""
  [ "$rc" -eq 0 ] || why=" exit $rc: $(head -c 300 "np$np.err")"
  result "ranks-$np" "$why"
done
expect complete-np1 np1.h5 complete=1 runs=6 n_complete=6 statuses=t-end,t-end,t-end,t-end,t-end,t-end
same identical-np1-np2 np1.h5 np2.h5
same identical-np1-np3 np1.h5 np3.h5

# A sweep run is the run fibflow makes of the same scene (the serialised frames
# replayed through the same writer), apart from what only a sweep run has.
sed '/^\[sweep/,$d' "$DATA" >base.ini
id=$(grep -E '^ +1  ' dry.txt | awk '{print $2}')
if timeout 120 "$FIBFLOW" base.ini --set fiber.N=8 --set fiber.A=1 --set fiber.k=20 -o single.h5 -q 2>single.err; then
  same sweep-run-equals-fibflow "np2.h5:/runs/$id" single.h5:/ --single
else
  result sweep-run-equals-fibflow " fibflow failed: $(head -c 200 single.err)"
fi

# ---- resume on a complete file, existing file, other sweep text --------------------
cp np1.h5 keep.h5
mpi 2 "$DATA" -o np1.h5 --resume >res.out 2>res.err
rc=$?
why=""
[ "$rc" -eq 0 ] || why=" exit $rc;"
grep -q '0 to run, 6 complete' res.err || why="$why not '0 to run': $(head -c 200 res.err);"
result resume-complete-runs-nothing "$why"
same resume-complete-unchanged keep.h5 np1.h5

why=""
cp keep.h5 keep0.h5
solo "$DATA" -o keep.h5 -q >ex.out 2>ex.err
rc=$?
[ "$rc" -eq 2 ] || why=" exit $rc, want 2;"
[ "$(wc -l <ex.err)" -eq 1 ] || why="$why $(wc -l <ex.err) lines;"
grep -q 'keep.h5: exists.*--resume' ex.err || why="$why message: $(head -c 200 ex.err);"
cmp -s keep.h5 keep0.h5 || why="$why the file changed;"
result existing-output-refused "$why"

{ cat "$DATA"; echo "; an edit"; } >edited.ini
cp keep.h5 keep2.h5
why=""
solo edited.ini -o keep2.h5 --resume >ed.out 2>ed.err
rc=$?
[ "$rc" -eq 2 ] || why=" exit $rc, want 2;"
[ "$(wc -l <ed.err)" -eq 1 ] || why="$why $(wc -l <ed.err) lines;"
grep -q 'made from a different sweep text' ed.err || why="$why message: $(head -c 200 ed.err);"
cmp -s keep.h5 keep2.h5 || why="$why the file changed;"
result resume-other-sweep-refused "$why"

# ---- SIGKILL of the whole job, then --resume --------------------------------------
# Slower runs (t_end 3000, about 0.5 s each) so that the kill lands mid-sweep.
sed 's/^t_end = 200$/t_end = 3000/' "$DATA" >slow.ini
mpi 3 slow.ini -o ref.h5 -q >ref.out 2>ref.err || result slow-reference " exit $?: $(head -c 200 ref.err)"
mpi 2 slow.ini -o kill.h5 >kill.out 2>kill.err &
job=$!
bg="$job"
why=""
if wait_for kill.err ' [2-6]/6 runs done' 200; then
  kill -KILL $job $(descendants "$job") 2>/dev/null
else
  why=" no progress line: $(head -c 300 kill.err);"
  kill -KILL $job $(descendants "$job") 2>/dev/null
fi
wait "$job" 2>/dev/null
bg=""
grep -q '6/6 runs done' kill.err && why="$why the sweep finished before the kill;"
kept=$("$PYTHON" "$CMP" --complete kill.h5 2>&1)
nk=$(echo "$kept" | tr ',' '\n' | grep -c .)
[ "$nk" -ge 2 ] || why="$why $nk complete runs kept after the kill ($kept);"
solo slow.ini -o kill.h5 --resume --dry-run >kdry.txt 2>kdry.err || why="$why dry run exit $?;"
[ "$(grep -c '  done  ' kdry.txt)" -eq "$nk" ] || why="$why --dry-run --resume lists $(grep -c '  done  ' kdry.txt) done, want $nk;"
mpi 3 slow.ini -o kill.h5 --resume -q >kres.out 2>kres.err || why="$why resume exit $?: $(head -c 200 kres.err);"
result sigkill-resume "$why"
same sigkill-resume-identical ref.h5 kill.h5
expect sigkill-kept-not-rerun kill.h5 complete=1 "noresume=$kept"

# ---- SIGTERM: to the program (1 rank), and to mpirun (3 ranks) -------------------
# In the background without a wrapper, so that $! is the program (or mpirun).
"$FIBFLOW_SWEEP" slow.ini -o term.h5 >term.out 2>term.err &
job=$!
bg="$job"
why=""
wait_for term.err ' [1-6]/6 runs done' 200 || why=" no progress line;"
kill -TERM "$job"
wait "$job"
rc=$?
bg=""
[ "$rc" -eq 143 ] || why="$why exit $rc, want 143;"
grep -q 'interrupted: .* continue with --resume' term.err || why="$why no closing line: $(tail -c 200 term.err);"
result sigterm-stops "$why"
expect sigterm-recorded term.h5 complete=0 interrupted_incomplete=1
mpi 2 slow.ini -o term.h5 --resume -q >tres.out 2>tres.err || result sigterm-resume " exit $?: $(head -c 200 tres.err)"
same sigterm-resume-identical ref.h5 term.h5

# SIGTERM to every rank of a 3-rank job (what a batch system's cancel does).
mpirun --timeout 240 --oversubscribe $fwd -np 3 "$FIBFLOW_SWEEP" slow.ini -o mterm.h5 \
  >mterm.out 2>mterm.err &
job=$!
bg="$job"
why=""
wait_for mterm.err ' [1-6]/6 runs done' 200 || why=" no progress line;"
kill -TERM $(pgrep -P "$job") 2>/dev/null
wait "$job"
bg=""
grep -q 'interrupted: .* continue with --resume' mterm.err || why="$why no closing line: $(tail -c 300 mterm.err);"
result ranks-sigterm-stops "$why"
expect ranks-sigterm-recorded mterm.h5 complete=0 interrupted_incomplete=1
mpi 3 slow.ini -o mterm.h5 --resume -q >mres.out 2>mres.err || result ranks-sigterm-resume " exit $?: $(head -c 200 mres.err)"
same ranks-sigterm-resume-identical ref.h5 mterm.h5

# SIGTERM to mpirun: it passes SIGTERM on to the ranks after
# odls_base_sigkill_timeout (1 s) and SIGKILLs them 1 s later, so the closing
# line may or may not come; whatever was written must resume to the same file.
mpirun --timeout 240 --oversubscribe $fwd -np 3 "$FIBFLOW_SWEEP" slow.ini -o pterm.h5 \
  >pterm.out 2>pterm.err &
job=$!
bg="$job"
wait_for pterm.err ' [1-6]/6 runs done' 200 || result mpirun-sigterm " no progress line"
kill -TERM "$job"
wait "$job"
bg=""
mpi 2 slow.ini -o pterm.h5 --resume -q >pres.out 2>pres.err || result mpirun-sigterm-resume " exit $?: $(head -c 200 pres.err)"
same mpirun-sigterm-resume-identical ref.h5 pterm.h5

# ---- runs that fail are recorded; more ranks than runs ----------------------------
cat >failing.ini <<'EOF'
; z0 = 1.5 reaches the wall (rpy ignores it) at t ~ 5; max_steps = 30 stops the third
[fiber]
N = 10
tilt = -0.1
[channel]
walls = 1
[flow]
type = shear
shear_rate = 1
[model]
rung = rpy
[run]
t_end = 100
dt_out = 1
rtol = 1e-5
atol = 1e-7
[sweep]
fiber.z0 = 1.5, 3, 4
run.max_steps = 0, 0, 30
[sweep.zip]
keys = fiber.z0, run.max_steps
EOF
mpi 5 failing.ini -o failing.h5 >fail.out 2>fail.err
rc=$?
why=""
[ "$rc" -eq 0 ] || why=" exit $rc: $(head -c 300 fail.err);"
grep -q '3 of 3 runs complete .*, 2 failed' fail.err || why="$why closing line: $(tail -c 200 fail.err);"
result failing-runs-recorded "$why"
expect failing-statuses failing.h5 complete=1 statuses=wall-contact,t-end,max-steps hasframes=1

# ---- bad input: exit 2, one line, nothing written ----------------------------------
# bad NAME TEXT NEEDLES: sweep.ini holding TEXT (printf %b) must give exit 2,
# exactly one stderr line containing every '|'-separated needle, no file.
n=0
bad() {
  name=$1 text=$2 needles=$3
  n=$((n + 1))
  d=$tmp/bad$n
  mkdir "$d"
  printf '%b' "$text" >"$d/sweep.ini"
  (cd "$d" && exec timeout 120 "$FIBFLOW_SWEEP" sweep.ini -o out.h5) >"$d/stdout" 2>"$d/stderr"
  rc=$?
  why=""
  [ "$rc" -eq 2 ] || why="$why exit $rc, want 2;"
  [ "$(wc -l <"$d/stderr")" -eq 1 ] || why="$why $(wc -l <"$d/stderr") lines on stderr;"
  old_ifs=$IFS
  IFS='|'
  for s in $needles; do grep -qF -- "$s" "$d/stderr" || why="$why no \"$s\";"; done
  IFS=$old_ifs
  [ -e "$d/out.h5" ] && why="$why wrote out.h5;"
  [ -s "$d/stdout" ] && why="$why wrote to stdout;"
  [ -n "$why" ] && why="$why stderr: $(head -c 300 "$d/stderr")"
  result "bad-$name" "$why"
}
bad unknown-key '[fiber]\nN = 10\n[sweep]\nfiber.zz = 1, 2\n' 'sweep.ini:4:|fiber.zz|1, 2|unknown key'
bad unknown-section-key '[sweep]\nfibre.N = 10, 20\n' 'sweep.ini:2:|fibre.N|unknown section'
bad empty-list '[sweep]\nfiber.z0 =\n' 'sweep.ini:2:|fiber.z0|empty list'
bad empty-value '[sweep]\nfiber.z0 = 5, , 10\n' 'sweep.ini:2:|fiber.z0|5, , 10|value 2 of 3 is empty'
bad malformed-value '[sweep]\nfiber.N = 10, ten\n' 'sweep.ini:2:|fiber.N|"ten"|not an integer'
bad out-of-range '[sweep]\nfiber.N = 10, 1\n' 'sweep.ini:2:|fiber.N|value 2|must be >= 2'
bad repeated-value '[sweep]\nfiber.z0 = 5, 5\n' 'sweep.ini:2:|fiber.z0|repeats value 1'
bad same-scene '[sweep]\nfiber.z0 = 5, 5.0\n' 'sweep.ini|runs 1 (fiber.z0 = 5) and 2 (fiber.z0 = 5.0)|same scene'
bad zip-unequal '[sweep]\nfiber.A = 1, 2, 3\nfiber.k = 10, 20\n[sweep.zip]\nkeys = fiber.A, fiber.k\n' 'sweep.ini:5:|sweep.zip.keys|fiber.A has 3 values (line 2)|fiber.k has 2 (line 3)'
bad zip-not-swept '[sweep]\nfiber.A = 1, 2\n[sweep.zip]\nkeys = fiber.A, fiber.k\n' 'sweep.ini:4:|sweep.zip.keys|"fiber.k" is not a key of [sweep]'
bad zip-one-key '[sweep]\nfiber.A = 1, 2\n[sweep.zip]\nkeys = fiber.A\n' 'sweep.ini:4:|at least two keys'
bad zip-other-key '[sweep.zip]\nkey = fiber.A, fiber.k\n' 'sweep.ini:2:|sweep.zip.key|unknown key'
bad output-swept '[sweep]\noutput.file = a.h5, b.h5\n' 'sweep.ini:2:|output.file|cannot be swept'
bad run-outside '[sweep]\nfiber.z0 = 10, 0.2\n' 'sweep.ini:2:|fiber.z0 = 0.2|outside|run 2 of 2'
bad base-outside '[fiber]\nz0 = 0.3\n[sweep]\nfiber.N = 10, 20\n' 'sweep.ini:2:|fiber.z0 = 0.3|outside|run 1 of 2'
bad rung-refuses '[sweep]\nmodel.rung = rpy, rpy-wall1\n' 'sweep.ini:2:|model.rung = rpy-wall1|run 2 of 2'
bad syntax '[sweep]\nfiber.z0\n' 'sweep.ini:2:|syntax error'
bad range-step-0 '[sweep]\nfiber.z0 = 5, 10:20:0\n' 'sweep.ini:2:|fiber.z0|value 2 "10:20:0"|step 0'
bad range-wrong-sign '[sweep]\nfiber.z0 = 20:5:5\n' 'sweep.ini:2:|fiber.z0|"20:5:5"|goes away from stop'
bad range-not-numbers '[sweep]\nfiber.z0 = 5:ten:5\n' 'sweep.ini:2:|fiber.z0|"5:ten:5"|must be numbers'
bad range-fractional-int '[sweep]\nfiber.N = 8:12:0.5\n' 'sweep.ini:2:|fiber.N|"8:12:0.5"|fractional range for an integer key'
bad range-too-long '[sweep]\nfiber.z0 = 1:49:1e-4\n' 'sweep.ini:2:|fiber.z0|"1:49:1e-4"|more than 100000 values'

# Bad use.
why=""
solo no-such.ini -o x.h5 >u.out 2>u.err
rc=$?
[ "$rc" -eq 2 ] && [ "$(wc -l <u.err)" -eq 1 ] && grep -q 'no-such.ini: cannot read' u.err || why=" exit $rc: $(head -c 200 u.err)"
result bad-missing-file "$why"
why=""
solo "$DATA" >u.out 2>u.err
rc=$?
[ "$rc" -eq 2 ] && grep -q 'no output file' u.err || why=" exit $rc: $(head -c 200 u.err)"
result bad-no-output "$why"
why=""
solo "$DATA" -o x.h5 --frobnicate >u.out 2>u.err
rc=$?
[ "$rc" -eq 2 ] && [ "$(wc -l <u.err)" -eq 1 ] && grep -q 'unknown option "--frobnicate"' u.err || why=" exit $rc: $(head -c 200 u.err)"
[ -e x.h5 ] && why="$why wrote x.h5"
result bad-option "$why"

# Every rank validates: with 3 ranks a bad file ends all with exit 2 and one message.
mkdir mbad && printf '[sweep]\nfiber.zz = 1, 2\n' >mbad/sweep.ini
(cd mbad && mpi 3 sweep.ini -o out.h5) >mbad.out 2>mbad.err
rc=$?
why=""
[ "$rc" -eq 2 ] || why=" mpirun exit $rc, want 2;"
[ "$(grep -c 'sweep.ini:2: ' mbad.err)" -eq 1 ] || why="$why message $(grep -c 'sweep.ini:2: ' mbad.err) times;"
[ -e mbad/out.h5 ] && why="$why wrote out.h5;"
result bad-all-ranks "$why"

echo "mpi-sweep: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
