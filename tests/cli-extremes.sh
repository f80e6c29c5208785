#!/bin/sh
# cli-extremes.sh -- the extremes of tests/check_extremes.c seen from fibflow:
# a scene refused at validation exits 2 with one line on stderr naming the key
# and writes nothing; a scene that runs exits 0 (whatever its status: t-end,
# bead-overlap, max-steps, ...) and the status is the one the library suite
# expects, read from /fibflow/status (h5dump) or else the summary on stderr.
# Run with FIBFLOW set to the program (make check does that).
: "${FIBFLOW:?set FIBFLOW to the fibflow program}"
case $FIBFLOW in /*) ;; *) FIBFLOW=$(pwd)/$FIBFLOW ;; esac
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1

pass=0 fail=0 n=0
result() { # NAME WHY: WHY empty means passed
  if [ -z "$2" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $1:$2"; fi
}

# refused NAME NEEDLES ARGS...: exit 2, one stderr line holding every
# '|'-separated NEEDLE, nothing written (no output file, no .part).
refused() {
  name=$1 needles=$2
  shift 2
  n=$((n + 1))
  d=$tmp/case$n
  mkdir "$d"
  (cd "$d" && exec "$FIBFLOW" "$@" -o out.h5) >"$tmp/out" 2>"$tmp/err"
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
  [ -z "$(ls -A "$d")" ] || why="$why wrote $(ls -A "$d");"
  [ -n "$why" ] && why="$why stderr: $(head -c 300 "$tmp/err")"
  result "$name" "$why"
}

# runs NAME STATUS ARGS...: exit 0, out.h5 written (no .part left), status STATUS.
runs() {
  name=$1 want=$2
  shift 2
  n=$((n + 1))
  d=$tmp/case$n
  mkdir "$d"
  (cd "$d" && exec "$FIBFLOW" "$@" -o out.h5) >"$tmp/out" 2>"$tmp/err"
  rc=$?
  why=""
  [ "$rc" -eq 0 ] || why="$why exit $rc, want 0;"
  [ -f "$d/out.h5" ] || why="$why no out.h5;"
  [ -e "$d/out.h5.part" ] && why="$why out.h5.part left;"
  if command -v h5dump >/dev/null 2>&1 && [ -f "$d/out.h5" ]; then
    h5dump -a /fibflow/status "$d/out.h5" 2>/dev/null | grep -qF "\"$want\"" ||
      why="$why /fibflow/status is not $want;"
  fi
  grep -qF "fibflow: $want at t =" "$tmp/err" || why="$why summary does not say $want;"
  [ -n "$why" ] && why="$why stderr: $(head -c 300 "$tmp/err")"
  result "$name" "$why"
}

# Refused at validation (library: fib_scene_validate / fib_scene_set statuses).
# h = 3: auto resolves to rpy-wall2, which refuses channels narrower than 6 d.
refused h3-auto 'model.rung = auto (rpy-wall2)|channel.h' --set channel.h=3 --set fiber.z0=1.5
refused h3-rpy-wall2 'rpy-wall2|channel.h >= 6' --set channel.h=3 --set fiber.z0=1.5 --set model.rung=rpy-wall2
refused z0-below-a '--set fiber.z0=0.49|bead 1|outside' --set fiber.z0=0.49
refused z0-above-h-a '--set fiber.z0=49.51|outside' --set fiber.z0=49.51
refused k-zero '--set fiber.k=0|fiber.k' --set fiber.k=0
refused N-one '--set fiber.N=1|fiber.N' --set fiber.N=1
refused rtol-one '--set run.rtol=1|run.rtol' --set run.rtol=1

# Accepted, each with the status check_extremes expects (cheap settings).
runs h3-rpy t-end --set channel.h=3 --set fiber.z0=1.5 --set model.rung=rpy --set run.t_end=200
runs A-zero bead-overlap --set fiber.A=0
runs k-soft bead-overlap --set fiber.k=0.1
runs N-two max-flips --set fiber.N=2
runs rkf45-stiff max-steps --set fiber.k=1e4 --set run.stepper=rkf45 --set run.max_steps=200

echo "cli-extremes: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
