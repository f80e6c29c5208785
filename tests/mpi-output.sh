#!/bin/sh
# mpi-output.sh -- fibflow-sweep's output discipline (issue 12, cases 2, 4, 6):
#   - /summary: every column of every row equals the run's own group
#     (tests/sweep_summary.py; fails if two rate columns were swapped);
#   - a sweep and a single run, and two sweeps, on one path: the second
#     writer exits 2 with one line, the first finishes, nothing lost;
#   - a full disk mid-sweep (RLIMIT_FSIZE, SIGXFSZ ignored): no crash, exit
#     1, the count printed is the number of complete runs in the file, whose
#     datasets --resume keeps byte for byte (tests/h5sums.py) and completes;
#   - a damaged complete run (one byte of a chunk flipped): --resume reports
#     it by number, computes it again, and the file reads back entirely;
#   - odd paths: symlink and a text file refused (exit 2), --force replaces
#     the text file.
# The sweeps run with one rank (a singleton, no mpirun: the file handling is
# rank 0's alone).  Needs FIBFLOW_SWEEP, FIBFLOW (default: next to it), PYTHON
# with h5py.
: "${FIBFLOW_SWEEP:?set FIBFLOW_SWEEP to the fibflow-sweep program}"
here=$(cd "$(dirname "$0")" && pwd)
case $FIBFLOW_SWEEP in /*) ;; *) FIBFLOW_SWEEP=$(pwd)/$FIBFLOW_SWEEP ;; esac
FIBFLOW=${FIBFLOW:-$(dirname "$FIBFLOW_SWEEP")/fibflow}
case $FIBFLOW in /*) ;; *) FIBFLOW=$(pwd)/$FIBFLOW ;; esac
PYTHON=${PYTHON:-python3}
DATA="$here/data/sweep-shear.ini"
tmp=$(mktemp -d) || exit 1
bg=""
cleanup() {
  for p in $bg; do kill -KILL "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap cleanup EXIT
cd "$tmp" || exit 1
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OPENBLAS_NUM_THREADS=1
[ "${SANITIZE:-0}" = 1 ] && export ASAN_OPTIONS="detect_leaks=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"

pass=0 fail=0
result() { # NAME WHY: WHY empty means passed
  if [ -z "$2" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $1:$2"; fi
}
solo() { timeout 240 "$FIBFLOW_SWEEP" "$@"; }
sums() { "$PYTHON" "$here/h5sums.py" "$@"; }
complete_runs() { # FILE: number of /runs/<id> with complete = 1
  "$PYTHON" -c 'import sys, h5py
f = h5py.File(sys.argv[1], "r")
print(sum(int(g.attrs.get("complete", 0)) == 1 for g in f["runs"].values()))' "$1"
}
lines() { wc -l <"$1" | tr -d ' '; }

# ---- /summary against the runs ------------------------------------------------
why=""
solo "$DATA" -o ref.h5 --quiet 2>err || why=" sweep failed: $(cat err);"
out=$("$PYTHON" "$here/sweep_summary.py" ref.h5 2>&1) || why="$why $(echo "$out" | head -3 | tr '\n' ';')"
result summary-equals-runs "$why"
# The checker must see a swap of two columns (shown able to fail).
cp ref.h5 swapped.h5
"$PYTHON" -c 'import h5py
s = h5py.File("swapped.h5", "a")["summary"]
s.move("lag_rate", "x"); s.move("migration_rate", "lag_rate"); s.move("x", "migration_rate")'
if "$PYTHON" "$here/sweep_summary.py" swapped.h5 >/dev/null 2>&1; then
  result summary-check-sees-swap " swapped migration_rate/lag_rate passed"
else
  result summary-check-sees-swap ""
fi

# ---- case 2: concurrent writers --------------------------------------------------
sed 's/^t_end = 200/t_end = 1e6/' "$DATA" >long.ini
for second in run sweep; do
  why=""
  rm -f busy.h5
  "$FIBFLOW_SWEEP" long.ini -o busy.h5 --quiet 2>err1 &
  p=$!
  bg="$bg $p"
  i=0
  while [ ! -e busy.h5 ] && [ $i -lt 400 ]; do sleep 0.05; i=$((i + 1)); done
  sleep 0.3
  if [ $second = run ]; then
    timeout 60 "$FIBFLOW" --set run.t_end=20 --quiet -o busy.h5 2>err2
  else
    solo "$DATA" -o busy.h5 --quiet --resume 2>err2
  fi
  rc=$?
  [ "$rc" -eq 2 ] || why="$why second writer exit $rc, want 2;"
  [ "$(lines err2)" -eq 1 ] || why="$why $(lines err2) lines;"
  grep -q 'another fibflow process' err2 || why="$why message: $(cat err2);"
  kill -TERM $p
  wait $p
  rc=$?
  [ "$rc" -eq 143 ] || why="$why the sweep exit $rc, want 143: $(cat err1);"
  [ -e busy.h5.part ] && why="$why a .part appeared;"
  sums busy.h5 >/dev/null || why="$why busy.h5 unreadable;"
  result "sweep-then-$second" "$why"
done
why=""
rm -f busy.h5
"$FIBFLOW" --set run.t_end=1e7 --set run.max_flips=0 --quiet -o busy.h5 2>err1 &
p=$!
bg="$bg $p"
i=0
while [ ! -e busy.h5.part ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
solo "$DATA" -o busy.h5 --quiet 2>err2
rc=$?
[ "$rc" -eq 2 ] || why="$why sweep exit $rc, want 2;"
grep -q 'another fibflow process' err2 || why="$why message: $(cat err2);"
kill -INT $p
wait $p || why="$why the run failed: $(cat err1);"
[ -e busy.h5 ] || why="$why the run's file is missing;"
result run-then-sweep "$why"

# ---- case 4: a full disk mid-sweep, then --resume --------------------------------------
fsz() { # LIMIT_KB PROGRAM ARGS...
  lim=$1
  shift
  # PMIx keeps its data store in shared-memory files, which the limit would
  # break in MPI_Init: its hash store instead.
  PMIX_MCA_gds=hash timeout 240 "$PYTHON" -c '
import os, resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
n = int(sys.argv[1]) * 1024
resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))
os.execv(sys.argv[2], sys.argv[2:])' "$lim" "$@"
}
why=""
fsz 300 "$FIBFLOW_SWEEP" "$DATA" -o full.h5 --quiet 2>err
rc=$?
[ "$rc" -eq 1 ] || why="$why exit $rc, want 1;"
grep -q 'File too large' err || why="$why no errno text: $(cat err);"
k=$(complete_runs full.h5 2>/dev/null)
[ -n "$k" ] || why="$why full.h5 unreadable;"
grep -q "stopped by an internal failure: $k of 6 runs complete" err || why="$why count not $k: $(cat err);"
[ "${k:-0}" -ge 1 ] && [ "${k:-0}" -lt 6 ] || why="$why $k runs complete: adjust the limit;"
sums full.h5 >before.sums || why="$why complete runs unreadable;"
solo "$DATA" -o full.h5 --quiet --resume 2>err
rc=$?
[ "$rc" -eq 0 ] || why="$why --resume exit $rc: $(cat err);"
[ "$(complete_runs full.h5)" = 6 ] || why="$why not 6 complete after --resume;"
sums full.h5 >after.sums || why="$why unreadable after --resume;"
missing=$(comm -23 before.sums after.sums | wc -l)
[ "$missing" -eq 0 ] || why="$why $missing datasets of the complete runs changed;"
out=$("$PYTHON" "$here/sweep_summary.py" full.h5 2>&1) || why="$why $(echo "$out" | head -2 | tr '\n' ';')"
result full-disk-mid-sweep-resume "$why"

# ---- case 6: a damaged complete run is found and computed again ------------------------
why=""
cp ref.h5 dmg.h5
victim=$("$PYTHON" -c 'import h5py
f = h5py.File("dmg.h5", "r")
ids = list(f["summary"]["id"][:])
rid = ids[2].decode()
d = f["runs"][rid]["particles/fiber/position/value"]
info = d.id.get_chunk_info(0)
print(rid, info.byte_offset + info.size // 2)')
set -- $victim
"$PYTHON" -c 'import sys
with open("dmg.h5", "r+b") as f:
    f.seek(int(sys.argv[1])); b = f.read(1); f.seek(int(sys.argv[1])); f.write(bytes([b[0] ^ 0x5a]))' "$2"
sums dmg.h5 >/dev/null 2>&1 && why="$why the damage was not seen by h5py;"
solo "$DATA" -o dmg.h5 --resume 2>err
rc=$?
[ "$rc" -eq 0 ] || why="$why --resume exit $rc;"
grep -q "run 3 ($1).*damaged" err || why="$why no report of run 3: $(head -c 300 err);"
grep -q "6 of 6 runs complete (1 now, 5 before)" err || why="$why not 1 recomputed: $(tail -1 err);"
sums dmg.h5 >dmg.sums || why="$why still unreadable;"
sums ref.h5 >ref.sums
cmp -s dmg.sums ref.sums || why="$why recomputed data differ from the reference;"
result damaged-run-recomputed "$why"

# ---- odd paths ------------------------------------------------------------------------
ln -s ref.h5 link.h5
why=""
solo "$DATA" -o link.h5 --quiet --force 2>err
[ $? -eq 2 ] || why=" exit not 2;"
grep -q 'symbolic link' err || why="$why message: $(cat err);"
[ -L link.h5 ] || why="$why the link was replaced;"
result sweep-symlink "$why"
printf 'notes\n' >notes.txt
why=""
solo "$DATA" -o notes.txt --quiet --resume 2>err
[ $? -eq 2 ] || why=" exit not 2;"
grep -q 'not a fibflow output' err || why="$why message: $(cat err);"
[ "$(cat notes.txt)" = notes ] || why="$why notes.txt changed;"
solo "$DATA" -o notes.txt --quiet --force 2>err || why="$why --force: $(cat err);"
[ "$(complete_runs notes.txt)" = 6 ] || why="$why --force did not write the sweep;"
result sweep-text-file "$why"

# ---- --dry-run of a huge sweep streams its listing ---------------------------------
# 25 000 and 100 000 runs (beyond SWEEP_LIST_MAX = 10 000): every run listed,
# and the peak memory does not grow with the runs (holding every run's scene,
# 1.6 kB each, would add 120 MB); the ids are those of the expanded listing.
"$PYTHON" -c 'def ints(a, b): return ", ".join(str(i) for i in range(a, b))
open("big.ini", "w").write("[run]\nt_end = 100\n[sweep]\nfiber.z0 = %s\nfiber.A = %s\nfiber.k = %s\n" % (ints(5, 45), ints(1, 26), ints(1, 26)))
open("huge.ini", "w").write("[run]\nt_end = 100\n[sweep]\nfiber.z0 = %s\nfiber.A = %s\nfiber.k = %s\nfiber.l0 = 1, 2, 3, 4\n" % (ints(5, 45), ints(1, 26), ints(1, 26)))
open("small.ini", "w").write("[run]\nt_end = 100\n[sweep]\nfiber.z0 = 5, 6\nfiber.A = 1\nfiber.k = 1, 2\n")'
rss() { # INI OUT: the listing into OUT, prints the peak RSS (kB) of the program
  # (under ASan without its quarantine of freed memory, which would grow it)
  ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=0" "$PYTHON" -c 'import resource, subprocess, sys
with open(sys.argv[3], "w") as out:
    rc = subprocess.call([sys.argv[1], sys.argv[2], "--dry-run"], stdout=out, timeout=600)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss if rc == 0 else -rc)' "$FIBFLOW_SWEEP" "$1" "$2"
}
why=""
r1=$(rss big.ini big.txt)
r2=$(rss huge.ini huge.txt)
[ "$(grep -c '^ *[0-9]' big.txt)" -eq 25000 ] || why="$why big: $(grep -c '^ *[0-9]' big.txt) rows;"
[ "$(grep -c '^ *[0-9]' huge.txt)" -eq 100000 ] || why="$why huge: $(grep -c '^ *[0-9]' huge.txt) rows;"
[ "$r1" -gt 0 ] && [ "$r2" -gt 0 ] && [ $((r2 - r1)) -lt 30000 ] || why="$why peak memory $r1 kB for 25 000 runs, $r2 kB for 100 000;"
solo small.ini --dry-run >small.txt 2>&1 || why="$why small listing failed;"
id_small=$(awk '$1 == 3 {print $2}' small.txt) # z0 = 6, k = 1
id_big=$(awk '$1 == 626 {print $2}' big.txt)   # z0 = 6, A = 1, k = 1
[ -n "$id_small" ] && [ "$id_small" = "$id_big" ] || why="$why ids differ: $id_small (expanded) $id_big (streamed);"
result dry-run-streams "$why"

# ---- exit statuses: the program's own, and what mpirun makes of them ----------------
# Each rank's own status through a wrapper; mpirun's as observed with Open MPI
# 4.1 (doc/sweeps.md, "Exit status under mpirun"): it passes the ranks' status on (2
# for bad input, 143 when the ranks end after SIGTERM), but returns 1 when
# mpirun itself is sent SIGTERM or SIGINT (it kills the ranks).
cat >rank.sh <<EOF2
#!/bin/sh
"$FIBFLOW_SWEEP" "\$@"
rc=\$?
echo "rank \${OMPI_COMM_WORLD_RANK:-0} \$rc" >>ranks.txt
exit \$rc
EOF2
chmod +x rank.sh
why=""
rm -f ranks.txt
printf '[sweep]\nfiber.N = 1, 2\n' >bad.ini
timeout 120 mpirun --timeout 100 --oversubscribe -np 2 ./rank.sh bad.ini -o bad.h5 --quiet >/dev/null 2>err
rc=$?
[ "$rc" -eq 2 ] || why="$why mpirun exit $rc on bad input, want 2;"
[ "$(sort ranks.txt | tr '\n' ' ')" = "rank 0 2 rank 1 2 " ] || why="$why ranks: $(cat ranks.txt | tr '\n' ' ');"
result exit-status-bad-input "$why"
for to in ranks mpirun; do
  for sig in TERM INT; do
    why=""
    rm -f ranks.txt term.h5
    mpirun --timeout 100 --oversubscribe -np 2 ./rank.sh long.ini -o term.h5 >/dev/null 2>err &
    p=$!
    bg="$bg $p"
    i=0
    while [ ! -e term.h5 ] && [ $i -lt 400 ]; do sleep 0.05; i=$((i + 1)); done
    sleep 0.5
    if [ $to = ranks ]; then
      for c in $(pgrep -f "^$FIBFLOW_SWEEP long.ini -o term.h5"); do kill -$sig "$c"; done
    else
      kill -$sig $p
    fi
    wait $p
    rc=$?
    case $sig in TERM) code=143 ;; INT) code=130 ;; esac
    if [ $to = ranks ]; then
      [ "$(sort ranks.txt | tr '\n' ' ')" = "rank 0 $code rank 1 $code " ] || why="$why ranks: $(cat ranks.txt 2>/dev/null | tr '\n' ' ');"
      [ "$rc" -eq "$code" ] || why="$why mpirun exit $rc, want the ranks' $code;"
    else
      [ "$rc" -eq 1 ] || why="$why mpirun exit $rc after SIG$sig to mpirun, doc/sweeps.md says 1;"
    fi
    result "exit-status-sig$sig-to-$to" "$why"
  done
done

echo "mpi-output: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
