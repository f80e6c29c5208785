#!/bin/sh
# cli-continue.sh -- fibflow --continue and --replay (issue 14 item 2; README
# "Continuing and replaying runs").  Checks:
#   - --continue of an rkf45 run stopped at an output time with
#     run.output_at = steps gives the file of the uninterrupted run: every
#     frame, the flips and the status bit for bit (the old frames copied, then
#     the new ones), and the continued file can be continued again;
#   - --replay gives the same status, flips and positions; so does running
#     /parameters/scene_text as a scene file (it is the resolved scene), and
#     /parameters/scene_input keeps the input as given;
#   - --replay of a file from an older fibflow (no scene_input) rebuilds the
#     scene from the /parameters attributes;
#   - --replay SWEEP.h5 --run ID reruns one run of a fibflow-sweep file
#     (mpirun) into a file equal to that run (tests/mpi_compare.py --single);
#   - fiber.initial: a text bead list is frame 0 exactly, replays, a frame of
#     an output is another run's start, sweep ids hash the beads (not the
#     file name), and bad files are one line naming key, value and line;
#   - bad uses (no -o, -o naming the input, a key --continue cannot change,
#     nothing left to do, a run that ended on a bead overlap, a sweep file without
#     --run, a stale .part) exit 2 with one line on stderr and leave every file
#     as it was.
# Run with FIBFLOW set (make check does that; FIBFLOW_SWEEP for the sweep case).
: "${FIBFLOW:?set FIBFLOW to the fibflow program}"
here=$(cd "$(dirname "$0")" && pwd)
case $FIBFLOW in /*) ;; *) FIBFLOW=$(pwd)/$FIBFLOW ;; esac
FIBFLOW_SWEEP=${FIBFLOW_SWEEP:-$(dirname "$FIBFLOW")/fibflow-sweep}
case $FIBFLOW_SWEEP in /*) ;; *) FIBFLOW_SWEEP=$(pwd)/$FIBFLOW_SWEEP ;; esac
PYTHON=${PYTHON:-python3}
CMP="$here/mpi_compare.py"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
touch before after err

pass=0 fail=0
result() { # NAME WHY: WHY empty means passed
  if [ -z "$2" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $1:$2"; fi
}
one_line() {
  n=$(wc -l <"$1")
  [ "$n" -eq 1 ] || echo " $n lines on stderr: $(head -c 300 "$1");"
}
# same_run A B: "" when status, flips and every frame (time, step, positions,
# observables) are equal bit for bit, else the first difference.
same_run() {
  "$PYTHON" - "$1" "$2" <<'EOF'
import sys, h5py, numpy as np
a, b = (h5py.File(p, "r") for p in sys.argv[1:3])
def grab(f):
    d = {"status": f["fibflow"].attrs["status"], "t_final": f["fibflow"].attrs["t_final"]}
    for k in f["fibflow/fibers"]:
        d["flips " + k] = f["fibflow/fibers"][k]["flips"][()]
    for k in ("step", "time", "value"):
        d["position/" + k] = f["particles/fiber/position"][k][()]
    for k in f["observables"]:
        d["observables/" + k] = f["observables"][k]["value"][()]
    return d
da, db = grab(a), grab(b)
for k in da:
    x, y = np.asarray(da[k]), np.asarray(db.get(k))
    if x.shape != y.shape or not np.array_equal(x, y):
        print(" %s differs: %r ... vs %r ..." % (k, x.ravel()[:4], y.ravel()[:4]))
        sys.exit(0)
EOF
}
# attr FILE PATH NAME: an attribute as text
attr() {
  "$PYTHON" -c '
import sys, h5py
v = h5py.File(sys.argv[1], "r")[sys.argv[2]].attrs[sys.argv[3]]
print(v.decode() if isinstance(v, bytes) else v)' "$1" "$2" "$3"
}
# bad NAME ARGS...: exit 2, one line on stderr, every .h5 here unchanged, no
# new file; the line must match the pattern in $want.
bad() {
  name=$1
  shift
  sum0=$(cksum ./*.h5 | sort)
  ls >before
  "$FIBFLOW" "$@" --quiet 2>err
  rc=$?
  why=""
  [ "$rc" -eq 2 ] || why=" exit $rc, want 2;"
  why="$why$(one_line err)"
  grep -q -- "$want" err || why="$why no '$want' in: $(cat err);"
  [ "$(cksum ./*.h5 | sort)" = "$sum0" ] || why="$why a file changed;"
  ls >after
  cmp -s before after || why="$why files appeared: $(diff before after | tr '\n' ' ');"
  result "$name" "$why"
}

quick="--set model.rung=rpy --set fiber.N=12 --set run.stepper=rkf45 --set run.output_at=steps --set run.max_flips=0 --quiet"

# ---- continue: bit for bit with rkf45 on output times ----------------------------
why=""
"$FIBFLOW" $quick --set run.t_end=600 -o a.h5 2>err || why="$why first run: $(cat err);"
"$FIBFLOW" $quick --set run.t_end=1200 -o u.h5 2>err || why="$why uninterrupted run: $(cat err);"
"$FIBFLOW" --continue a.h5 --set run.t_end=1200 -o b.h5 --quiet 2>err || why="$why continue: $(cat err);"
why="$why$(same_run b.h5 u.h5)"
[ "$(attr b.h5 fibflow n_steps)" = "$(attr u.h5 fibflow n_steps)" ] || why="$why n_steps differ;"
[ "$(attr u.h5 fibflow/fibers/1 dz_per_tau_note)" = "$(attr b.h5 fibflow/fibers/1 dz_per_tau_note)" ] || why="$why notes differ;"
grep -q -- '--continue a.h5' err && why="$why stderr not quiet;"
"$PYTHON" -c '
import sys, h5py
t = h5py.File("b.h5", "r")["parameters"].attrs["scene_input"].decode()
sys.exit(0 if "--continue a.h5" in t and "run.t_end=1200" in t and "run.t_end=600" in t else 1)' ||
  why="$why scene_input does not record the continuation;"
result continue-rkf45-bitwise "$why"

why=""
"$FIBFLOW" $quick --set run.t_end=1500 -o u2.h5 2>err || why="$why uninterrupted: $(cat err);"
"$FIBFLOW" --continue b.h5 --set run.t_end=1500 -o c.h5 --quiet 2>err || why="$why continue again: $(cat err);"
why="$why$(same_run c.h5 u2.h5)"
result continue-twice "$why"

# ---- continue by flips (msbdf: not bitwise; counts and order only) --------------
why=""
"$FIBFLOW" --set model.rung=rpy --set fiber.N=12 --set run.max_flips=1 -o f1.h5 --quiet 2>err || why="$why: $(cat err);"
"$FIBFLOW" --continue f1.h5 --set run.max_flips=2 -o f2.h5 --quiet 2>err || why="$why continue: $(cat err);"
"$PYTHON" - <<'EOF' || why="$why flips or frames wrong;"
import sys, h5py, numpy as np
a, b = h5py.File("f1.h5", "r"), h5py.File("f2.h5", "r")
fa, fb = a["fibflow/fibers/1/flips"][()], b["fibflow/fibers/1/flips"][()]
ta, tb = a["particles/fiber/position/time"][()], b["particles/fiber/position/time"][()]
ok = (len(fa) == 1 and len(fb) == 2 and fb[0] == fa[0] and fb[1] > fa[0] and
      b["fibflow"].attrs["status"] == b"max-flips" and np.array_equal(tb[:len(ta)], ta) and
      np.all(np.diff(tb) > 0) and
      np.array_equal(b["particles/fiber/position/value"][:len(ta)], a["particles/fiber/position/value"][()]))
sys.exit(0 if ok else 1)
EOF
result continue-flips "$why"

# ---- replay --------------------------------------------------------------------
why=""
"$FIBFLOW" --set model.rung=rpy --set fiber.N=12 --set run.max_flips=1 --set fiber.z0=12 -o r.h5 --quiet 2>err ||
  why="$why: $(cat err);"
"$FIBFLOW" --replay r.h5 -o r2.h5 --quiet 2>err || why="$why replay: $(cat err);"
why="$why$(same_run r2.h5 r.h5)"
"$PYTHON" -c '
import h5py
open("scene.ini", "w").write(h5py.File("r.h5", "r")["parameters"].attrs["scene_text"].decode())'
sed -i 's/^file = .*/file = r3.h5/' scene.ini
"$FIBFLOW" scene.ini --quiet 2>err || why="$why scene_text as a file: $(cat err);"
why="$why$(same_run r3.h5 r.h5)"
"$PYTHON" -c '
import sys, h5py
t = h5py.File("r.h5", "r")["parameters"].attrs["scene_input"].decode()
sys.exit(0 if "--set fiber.z0=12" in t and "max_flips = 3" in t else 1)' ||
  why="$why scene_input is not the input as given;"
result replay "$why"

# A file of an older fibflow (no scene_input; scene_text the raw input with
# --set lines): --replay rebuilds the scene from the /parameters attributes.
why=""
cp r.h5 old.h5
"$PYTHON" - <<'EOF' || why="$why could not make the old file;"
import h5py, numpy as np
with h5py.File("old.h5", "r+") as f:
    p = f["parameters"]
    del p.attrs["scene_input"]
    t = "; fibflow's default scene\n[run]\nmax_flips = 3\n--set model.rung=rpy\n-o r.h5\n"
    p.attrs.create("scene_text", np.bytes_(t), dtype=h5py.string_dtype("utf-8", len(t) + 1))
    del f["fibflow/continuation"]
EOF
"$FIBFLOW" --replay old.h5 -o old2.h5 --quiet 2>err || why="$why replay: $(cat err);"
why="$why$(same_run old2.h5 r.h5)"
"$PYTHON" -c '
import sys, h5py
t = h5py.File("old2.h5", "r")["parameters"].attrs["scene_input"].decode()
sys.exit(0 if t.startswith("; fibflow") and "--replay old.h5" in t else 1)' ||
  why="$why scene_input is not the old input;"
result replay-old-file "$why"
want="no /fibflow/continuation"
bad continue-old-file --continue old.h5 --set run.max_flips=2 -o x.h5

# ---- replay one run of a sweep ------------------------------------------------------
why=""
if command -v mpirun >/dev/null 2>&1 && [ -x "$FIBFLOW_SWEEP" ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
  export OPENBLAS_NUM_THREADS=1
  fwd="-x OPENBLAS_NUM_THREADS"
  if [ "${SANITIZE:-0}" = 1 ]; then
    export ASAN_OPTIONS="detect_leaks=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
    fwd="$fwd -x ASAN_OPTIONS"
  fi
  timeout 300 mpirun --timeout 240 --oversubscribe $fwd -np 2 "$FIBFLOW_SWEEP" "$here/data/sweep-shear.ini" \
    -o sw.h5 --quiet >/dev/null 2>err || why="$why sweep: $(head -c 300 err);"
  id=$("$PYTHON" -c 'import h5py; print(sorted(h5py.File("sw.h5", "r")["runs"])[2])' 2>/dev/null)
  "$FIBFLOW" --replay sw.h5 --run "$id" -o one.h5 --quiet 2>err || why="$why replay --run $id: $(cat err);"
  out=$("$PYTHON" "$CMP" "sw.h5:/runs/$id" one.h5:/ --single 2>&1) || why="$why $(echo "$out" | head -3 | tr '\n' ';')"
  [ "$(attr one.h5 parameters fiber.N)" = "$(attr sw.h5 "runs/$id/parameters" fiber.N)" ] || why="$why fiber.N differs;"
  # Without -o a sweep run is replayed into ID.h5.
  "$FIBFLOW" --replay sw.h5 --run "$id" --quiet 2>err || why="$why replay without -o: $(cat err);"
  why="$why$(same_run "$id.h5" one.h5)"
  rm -f "$id.h5"
  result replay-sweep-run "$why"
  want="say which run with --run"
  bad replay-sweep-no-run --replay sw.h5 -o x.h5
  want="no run /runs/0123"
  bad replay-sweep-unknown-run --replay sw.h5 --run 0123 -o x.h5
  want="sweep runs cannot be continued"
  bad continue-sweep --continue sw.h5 -o x.h5
else
  result replay-sweep-run " mpirun or $FIBFLOW_SWEEP missing"
fi

# ---- fiber.initial ------------------------------------------------------------------
why=""
"$PYTHON" - <<'EOF'
import math
with open("beads.txt", "w") as f:
    f.write("# a bent fiber: x y z per bead\n\n")
    for i in range(12):
        f.write("%.17g 0 %.17g  # bead %d\n" % (1.05 * (i - 5.5), 15 + 0.5 * math.sin(i / 2.0), i + 1))
EOF
cp beads.txt same.txt
sed 's/^0/0.5/' beads.txt >other.txt
"$FIBFLOW" --set model.rung=rpy --set fiber.N=12 --set fiber.initial=beads.txt --set run.t_end=50 -o i.h5 --quiet \
  2>err || why="$why run: $(cat err);"
"$PYTHON" - <<'EOF' || why="$why frame 0 is not the file's beads;"
import sys, h5py, numpy as np
want = np.loadtxt("beads.txt")
got = h5py.File("i.h5", "r")["particles/fiber/position/value"][0]
sys.exit(0 if np.array_equal(got, want) else 1)
EOF
"$FIBFLOW" --replay i.h5 -o i2.h5 --quiet 2>err || why="$why replay: $(cat err);"
why="$why$(same_run i2.h5 i.h5)"
"$FIBFLOW" --set model.rung=rpy --set fiber.N=12 --set fiber.initial=i.h5:-1 --set run.t_end=50 -o i3.h5 --quiet \
  2>err || why="$why from the last frame: $(cat err);"
"$PYTHON" - <<'EOF' || why="$why i3.h5 does not start at i.h5's last frame;"
import sys, h5py, numpy as np
a = h5py.File("i.h5", "r")["particles/fiber/position/value"][-1]
b = h5py.File("i3.h5", "r")["particles/fiber/position/value"][0]
sys.exit(0 if np.array_equal(a, b) else 1)
EOF
result initial-file-replay "$why"
# Sweep run ids hash the beads, not the file's name.
why=""
ids() { "$FIBFLOW_SWEEP" --dry-run "$1" 2>&1 | awk '$1 ~ /^[0-9]+$/ { print $2 }'; }
for f in beads same other; do
  printf '[fiber]\nN = 12\ninitial = %s.txt\n[run]\nt_end = 10\n[sweep]\nfiber.A = 1, 2\n' "$f" >"sw-$f.ini"
done
a=$(ids sw-beads.ini) b=$(ids sw-same.ini) c=$(ids sw-other.ini)
[ -n "$a" ] && [ "$(echo "$a" | wc -l)" -eq 2 ] || why="$why no ids listed: $a;"
[ "$a" = "$b" ] || why="$why a copy under another name changes the ids ($a vs $b);"
[ "$a" != "$c" ] || why="$why other beads give the same ids;"
result initial-sweep-ids "$why"
# Bad bead files: one line naming the key, the value and the file's line.
printf '0 0 15\n1.05 0 15 3\n' >bad.txt
printf '[fiber]\nN = 2\ninitial = bad.txt\n' >bad.ini
want='bad.ini:3: fiber.initial = bad.txt: bad.txt:2: "1.05 0 15 3": want three finite numbers'
bad initial-bad-line bad.ini -o x.h5
want='fiber.initial=beads.txt: the file has 12 beads, fiber 1 has 20'
bad initial-bad-count --set fiber.initial=beads.txt -o x.h5
want='fiber.initial=i.h5:7: i.h5: frame 7 out of range'
bad initial-bad-frame --set fiber.N=12 --set fiber.initial=i.h5:7 -o x.h5
want='fiber.2.initial=same.txt: initial fibers overlap'
bad initial-overlap --set fiber.N=12 --set fiber.initial=beads.txt --set fiber.2.initial=same.txt -o x.h5

# ---- refusals --------------------------------------------------------------------
want="is the input itself; give -o NEW.h5"
bad continue-no-o --continue a.h5 --set run.t_end=1200
bad continue-o-input --continue a.h5 --set run.t_end=1200 -o a.h5
ln -s a.h5 link.h5
bad continue-o-link-to-input --continue a.h5 --set run.t_end=1200 -o link.h5
rm -f link.h5
bad replay-no-o --replay r.h5
want="--continue changes only run.t_end"
bad continue-physics-key --continue a.h5 --set fiber.N=10 -o x.h5
want="the run is already at t = 600"
bad continue-nothing-to-do --continue a.h5 -o x.h5
want="every fiber has flipped that often"
bad continue-no-more-flips --continue f1.h5 -o x.h5
want="no scene file with --continue"
bad continue-scene-file --continue a.h5 scene.ini -o x.h5
want="not a fibflow output"
echo "[fiber]" >plain.ini
bad continue-not-h5 --continue plain.ini -o x.h5
"$FIBFLOW" --set model.rung=free --set fiber.N=3 --set run.min_center_distance=1.2 --set run.t_end=100 \
  -o ov.h5 --quiet 2>/dev/null
if [ "$(attr ov.h5 fibflow status 2>/dev/null)" = bead-overlap ]; then
  want="the run ended as bead-overlap"
  bad continue-bead-overlap --continue ov.h5 --set run.t_end=200 -o x.h5
else
  result continue-bead-overlap " setup: the run ended as $(attr ov.h5 fibflow status 2>&1)"
fi
# A stale .part is refused (output discipline) and kept; --force overwrites it.
echo stale >x.h5.part
want="x.h5.part"
bad continue-stale-part --continue a.h5 --set run.t_end=700 -o x.h5
why=""
[ "$(cat x.h5.part)" = stale ] || why="$why the .part was touched;"
"$FIBFLOW" --continue a.h5 --set run.t_end=700 -o x.h5 --force --quiet 2>err || why="$why --force: $(cat err);"
[ -e x.h5.part ] && why="$why .part left;"
[ -e x.h5.lock ] && why="$why lock left;"
[ "$(attr x.h5 fibflow status)" = t-end ] || why="$why status $(attr x.h5 fibflow status);"
result continue-force "$why"

# ---- help -------------------------------------------------------------------
why=""
"$FIBFLOW" --help >help 2>&1 || why=" --help failed;"
for w in --continue --replay --run; do grep -q -- "$w" help || why="$why no $w in --help;"; done
result help "$why"

echo "cli-continue: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
