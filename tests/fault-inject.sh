#!/bin/sh
# fault-inject.sh -- fault injection (issue 12): kill -9 at seeded random times
# of a single run (20 times) and of a sweep's rank 0 and of a worker (5 each),
# then the checks every fault case makes: no crash of the survivor, a one-line
# message where one is due, and every previously complete result still
# readable and unchanged (md5 of every dataset, tests/h5sums.py).  The other
# faults of the issue are cases of tests/cli-output.sh (full disk by
# RLIMIT_FSIZE and tmpfs, odd paths, two runs) and tests/mpi-output.sh (sweep
# full disk, concurrent sweep/run and sweep/sweep, damaged runs), which this
# suite runs as well, so `make check-faults` runs every fault case alone.
# Seed: FAULT_SEED (default 12).  Needs FIBFLOW, FIBFLOW_SWEEP, PYTHON (h5py).
: "${FIBFLOW:?set FIBFLOW to the fibflow program}"
: "${FIBFLOW_SWEEP:?set FIBFLOW_SWEEP to the fibflow-sweep program}"
here=$(cd "$(dirname "$0")" && pwd)
case $FIBFLOW in /*) ;; *) FIBFLOW=$(pwd)/$FIBFLOW ;; esac
case $FIBFLOW_SWEEP in /*) ;; *) FIBFLOW_SWEEP=$(pwd)/$FIBFLOW_SWEEP ;; esac
PYTHON=${PYTHON:-python3}
DATA="$here/data/sweep-shear.ini"
SEED=${FAULT_SEED:-12}
tmp=$(mktemp -d) || exit 1
bg=""
cleanup() {
  for p in $bg; do kill -KILL "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap cleanup EXIT
cd "$tmp" || exit 1
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OPENBLAS_NUM_THREADS=1
export OMPI_MCA_rmaps_base_oversubscribe=1
fwd="-x OPENBLAS_NUM_THREADS"
if [ "${SANITIZE:-0}" = 1 ]; then
  export ASAN_OPTIONS="detect_leaks=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
  fwd="$fwd -x ASAN_OPTIONS"
fi

pass=0 fail=0
result() { # NAME WHY: WHY empty means passed
  if [ -z "$2" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $1:$2"; fi
}
sums() { "$PYTHON" "$here/h5sums.py" "$@"; }
# delays N LO HI: N seeded random delays in [LO, HI) seconds, one a line
delays() {
  "$PYTHON" -c 'import random, sys
r = random.Random(sys.argv[1])  # a str seed is reproducible
for _ in range(int(sys.argv[2])):
    print("%.3f" % r.uniform(float(sys.argv[3]), float(sys.argv[4])))' "$SEED$4" "$1" "$2" "$3"
}

# ---- kill -9 of a single run at 20 random times --------------------------------
# A good earlier result at the same path stays untouched; the killed run's .part
# is readable (its flushed frames) and the next run refuses it with one line
# naming it; --force then replaces it.
"$FIBFLOW" --set run.t_end=30 --set run.dt_out=10 --quiet -o run.h5 2>err || {
  echo "FAIL setup: $(cat err)"
  exit 1
}
sums run.h5 >run.sums
i=0
readable=0 torn=0
for d in $(delays 20 0.05 1.5 run); do
  i=$((i + 1))
  why=""
  "$FIBFLOW" --set run.t_end=1e6 --set run.max_flips=0 --set run.dt_out=0.2 --quiet -o run.h5 2>err &
  p=$!
  bg="$bg $p"
  sleep "$d"
  kill -KILL $p 2>/dev/null
  wait $p 2>/dev/null
  sums run.h5 >now.sums || why="$why run.h5 unreadable;"
  cmp -s run.sums now.sums || why="$why run.h5 changed;"
  if [ -e run.h5.part ]; then
    # Killed before its first flush, HDF5 may not have a superblock yet:
    # then only the size says so (nothing flushed, nothing to keep).  Killed
    # inside a flush (HDF5 1.10 files are not crash-consistent while a flush
    # writes; doc/output.md "Output discipline"), the .part can be torn: counted, not
    # failed -- the guarantees that matter (run.h5 untouched, the stale .part
    # refused) are asserted either way.
    if [ -s run.h5.part ]; then
      if sums run.h5.part >/dev/null 2>&1; then
        readable=$((readable + 1))
      else
        sz=$(wc -c <run.h5.part)
        [ "$sz" -gt 4096 ] && torn=$((torn + 1))
      fi
    fi
    "$FIBFLOW" --set run.t_end=30 --quiet -o run.h5 2>err
    rc=$?
    [ "$rc" -eq 2 ] || why="$why next run exit $rc, want 2 (stale .part);"
    [ "$(wc -l <err)" -eq 1 ] || why="$why $(wc -l <err) lines;"
    # named as stale, not as locked: a kill -9 leaves run.h5.lock behind,
    # but the kernel released the lock with the process
    grep -q 'run.h5.part: left by a run' err || why="$why message: $(cat err);"
    rm -f run.h5.part
  fi
  result "kill-9-run-$i-at-${d}s" "$why"
done
why=""
"$FIBFLOW" --set run.t_end=30 --set run.dt_out=10 --quiet -o run.h5 2>err || why=" a run after the kills failed: $(cat err);"
result run-after-kills "$why"
# the seeded kills must have left readable .part files (their flushed frames), or
# the readability of a killed run's frames was not tested
echo "fault-inject: killed runs' .part: $readable readable, $torn torn (killed inside a flush)"
[ "$readable" -ge 5 ] || result kill-9-run-parts-readable " only $readable readable .part files of 20 kills"

# ---- kill -9 of a sweep's rank 0 or a worker at 5 random times each ------------------
mpi() { timeout 300 mpirun --timeout 240 $fwd -np "$@"; }
solo() { timeout 240 "$FIBFLOW_SWEEP" "$@"; }
# Longer runs (t_end 1500), and the kill times scaled to how long a 3-rank sweep
# runs on this machine (timed once, from the moment rank 0 created its file: MPI
# start-up varies with the load), so that the seeded kills find it running on a
# fast machine and a loaded one alike.
sed 's/^t_end = 200/t_end = 1500/' "$DATA" >slow.ini
DATA=$tmp/slow.ini
solo "$DATA" -o ref.h5 --quiet 2>err || { echo "FAIL setup: $(cat err)"; exit 1; }
sums ref.h5 >ref.sums
now() { "$PYTHON" -c 'import time; print("%.3f" % time.time())'; }
mpi 3 "$FIBFLOW_SWEEP" "$DATA" -o cal.h5 --quiet 2>err &
p=$!
n=0
while [ ! -e cal.h5 ] && [ $n -lt 600 ]; do sleep 0.02; n=$((n + 1)); done
t0=$(now)
wait $p || { echo "FAIL setup: calibration sweep: $(cat err)"; exit 1; }
t1=$(now)
# kills within the first 70 % of the sweep's running time (at least 0.2 s)
span=$("$PYTHON" -c 'import sys; print("%.3f" % max(0.2, 0.7 * (float(sys.argv[2]) - float(sys.argv[1]))))' "$t0" "$t1")
for who in rank0 worker; do
  i=0 killed=0
  for d in $(delays 5 0.0 "$span" "$who"); do
    i=$((i + 1))
    why=""
    rm -f sw.h5 sw.h5.lock
    mpi 3 "$FIBFLOW_SWEEP" "$DATA" -o sw.h5 --quiet 2>err &
    p=$!
    bg="$bg $p"
    n=0
    while [ ! -e sw.h5 ] && [ $n -lt 600 ]; do sleep 0.05; n=$((n + 1)); done
    sleep "$d"
    # the ranks: command lines that start with the program (not mpirun's or
    # timeout's), told apart by the rank Open MPI puts in their environment
    target=""
    for c in $(pgrep -f "^$FIBFLOW_SWEEP $DATA -o sw.h5"); do
      r=$({ tr '\0' '\n' </proc/"$c"/environ; } 2>/dev/null | sed -n 's/^OMPI_COMM_WORLD_RANK=//p')
      if [ "$who" = rank0 ] && [ "$r" = 0 ]; then target=$c; fi
      if [ "$who" = worker ] && [ "$r" = 1 ]; then target=$c; fi
    done
    [ -n "$target" ] && kill -KILL "$target" 2>/dev/null && killed=$((killed + 1))
    wait $p 2>/dev/null
    if [ -e sw.h5 ]; then
      sums sw.h5 >now.sums || why="$why sw.h5 unreadable after the kill;"
      # every run complete in the killed file is the same run as in the reference
      extra=$(comm -23 now.sums ref.sums | wc -l)
      [ "$extra" -eq 0 ] || why="$why $extra datasets of complete runs differ from the reference;"
      solo "$DATA" -o sw.h5 --quiet --resume 2>err
      rc=$?
      [ "$rc" -eq 0 ] || why="$why --resume exit $rc: $(head -c 200 err);"
      sums sw.h5 >now.sums || why="$why unreadable after --resume;"
      cmp -s now.sums ref.sums || why="$why after --resume not the reference;"
    fi
    result "kill-9-sweep-$who-$i-at-${d}s" "$why"
  done
  # the seeded times must hit running sweeps, or this tested nothing
  [ "$killed" -ge 2 ] || result "kill-9-sweep-$who-hits" " only $killed of 5 kills hit a running $who"
done

# ---- the other fault cases, so that this suite is the whole set -----------------------
if [ "${FAULT_ALL:-0}" = 1 ]; then
  FIBFLOW=$FIBFLOW sh "$here/cli-output.sh" || result cli-output " failed"
  FIBFLOW_SWEEP=$FIBFLOW_SWEEP FIBFLOW=$FIBFLOW sh "$here/mpi-output.sh" || result mpi-output " failed"
fi

echo "fault-inject: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
