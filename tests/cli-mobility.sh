#!/bin/sh
# cli-mobility.sh -- `fibflow mobility` on tiny scenes: the output format, and
# independent checks of the printed matrix: symmetric (M_ij = M_ji^T), every
# diagonal entry mu0 = 1/(6 pi eta a) = 1/3 in fibflow's units (eta = 1/pi,
# a = 1/2) for the unbounded rungs, bead positions by the section 10 formula.
# Run with FIBFLOW set to the program (make check does that).
: "${FIBFLOW:?set FIBFLOW to the fibflow program}"
case $FIBFLOW in /*) ;; *) FIBFLOW=$(pwd)/$FIBFLOW ;; esac
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1

pass=0 fail=0
result() { # NAME WHY: WHY empty means passed
  if [ -z "$2" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $1:$2"; fi
}

# check_matrix FILE B DIAG: the layout for B beads; symmetric to 1e-14
# (relative to the largest entry); with DIAG non-empty every diagonal entry
# equal to DIAG to 1e-15.  Prints the problems found, nothing when all is well.
check_matrix() {
  awk -v B="$2" -v diag="$3" '
    function abs(x) { return x < 0 ? -x : x }
    /^#/ { next }
    $1 == "bead" { nb++; if (NF != 5 || $2 != nb) bad = bad " bad bead line " NR ";"; next }
    $1 == "matrix" { if ($2 != 3 * B || $3 != 3 * B) bad = bad " matrix size " $2 "x" $3 ";"
                     inm = 1; next }
    $1 == "ambient" { na++; inm = 0; if (NF != 5 || $2 != na) bad = bad " bad ambient line " NR ";"; next }
    inm { nr++; if (NF != 3 * B) bad = bad " row " nr " has " NF " numbers;"
          for (j = 1; j <= NF; j++) { M[nr, j] = $j + 0; if (abs($j) > big) big = abs($j) } next }
    { bad = bad " unexpected line " NR ";" }
    END {
      d = 3 * B
      if (nb != B) bad = bad " " nb " bead lines;"
      if (nr != d) bad = bad " " nr " matrix rows;"
      if (na != B) bad = bad " " na " ambient lines;"
      for (i = 1; i <= nr; i++) for (j = 1; j < i; j++)
        if (abs(M[i, j] - M[j, i]) > 1e-14 * big) { bad = bad " M[" i "," j "] != M[" j "," i "];"; break }
      if (diag != "") for (i = 1; i <= nr; i++)
        if (abs(M[i, i] - diag) > 1e-15) { bad = bad " M[" i "," i "] = " M[i, i] ";"; break }
      printf "%s", bad
    }' "$1"
}

# ---- two beads, no walls, no flow, rpy -------------------------------------------
printf '[fiber]\nN = 2\n[channel]\nwalls = 0\n[flow]\ntype = none\n[model]\nrung = rpy\n' >two.ini
"$FIBFLOW" mobility two.ini >two.txt 2>err.txt
rc=$?
why=""
[ "$rc" -eq 0 ] || why=" exit $rc: $(head -c 300 err.txt);"
[ -s err.txt ] && why="$why stderr: $(head -c 200 err.txt);"
grep -q '^# rung: rpy;' two.txt || why="$why no rung header;"
why="$why$(check_matrix two.txt 2 0.33333333333333331)"
result rpy-two-beads "$why"

# Beads at x = -+ l0/2 = -+0.525, y = 0, z = z0 = 15; ambient zero without flow.
why=$(awk '
  function abs(x) { return x < 0 ? -x : x }
  $1 == "bead" { x[$2] = $3; y[$2] = $4; z[$2] = $5 }
  $1 == "ambient" { for (c = 3; c <= 5; c++) if ($c != 0) bad = bad " ambient " $2 " not zero;" }
  END {
    if (abs(x[1] + 0.525) > 1e-15 || abs(x[2] - 0.525) > 1e-15) bad = bad " bead x " x[1] ", " x[2] ";"
    if (y[1] != 0 || y[2] != 0 || z[1] != 15 || z[2] != 15) bad = bad " bead y or z;"
    printf "%s", bad
  }' two.txt)
result rpy-two-beads-positions "$why"

# The pair block: the RPY tensor at r = l0 = 1.05 >= 2a (Rotne & Prager 1969),
# (1/(8 pi eta r)) [(1 + 2a^2/3r^2) I + (1 - 2a^2/r^2) rr] with 8 pi eta = 8:
# parallel 0.2021020048230933, perpendicular 0.1370442356836915.
why=$(awk '
  function abs(x) { return x < 0 ? -x : x }
  $1 == "matrix" { inm = 1; next }
  $1 == "ambient" { inm = 0 }
  inm { r++; if (r == 1) xx = $4; if (r == 2) yy = $5; if (r == 3) zz = $6 }
  END {
    if (abs(xx - 0.2021020048230933) > 1e-14) bad = bad " M_xx(1,2) = " xx ";"
    if (abs(yy - 0.1370442356836915) > 1e-14) bad = bad " M_yy(1,2) = " yy ";"
    if (abs(zz - 0.1370442356836915) > 1e-14) bad = bad " M_zz(1,2) = " zz ";"
    printf "%s", bad
  }' two.txt)
result rpy-pair-block "$why"

# ---- every registered rung: symmetric on its own kind of scene ---------------------
for rung in $("$FIBFLOW" --help | sed -n '/^Rungs/,/^$/p' | awk 'NR > 1 && NF { print $1 }'); do
  for walls in 0 1 2; do
    flow=shear
    [ "$walls" = 1 ] || flow=poiseuille
    out=$rung-$walls.txt
    "$FIBFLOW" mobility --set fiber.N=3 --set fiber.tilt=0.3 --set channel.walls=$walls \
      --set flow.type=$flow --set flow.shear_rate=0.1 --set model.rung="$rung" >"$out" 2>err.txt
    rc=$?
    # A rung may refuse a scene (exit 2, one line); what it prints must be right.
    if [ "$rc" -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ]; then continue; fi
    why=""
    [ "$rc" -eq 0 ] || why=" exit $rc: $(head -c 300 err.txt);"
    diag=""
    [ "$walls" = 0 ] && diag=0.33333333333333331
    case $rung in free | rpy) diag=0.33333333333333331 ;; esac # they ignore the walls
    case $rung in lub | multipole) diag="" ;; esac # lubrication (and multipole reflections) change the self mobility of beads with close neighbours
    why="$why$(check_matrix "$out" 3 "$diag")"
    result "$rung-walls$walls" "$why"
  done
done

# free draining: M = mu0 I exactly (no pair terms).
if "$FIBFLOW" --help | grep -q '^  free '; then
  "$FIBFLOW" mobility two.ini --set model.rung=free >free.txt 2>err.txt
  why=$(awk '$1 == "matrix" { inm = 1; next } $1 == "ambient" { inm = 0 }
    inm { r++; for (j = 1; j <= NF; j++) if (j != r && $j != 0) { bad = " off-diagonal " r "," j; exit } }
    END { printf "%s", bad }' free.txt)
  result free-diagonal "$why"
fi

# ---- bad input: exit 2, one line, nothing on stdout -------------------------------
"$FIBFLOW" mobility two.ini --set fiber.N=1 >out.txt 2>err.txt
rc=$?
why=""
[ "$rc" -eq 2 ] || why=" exit $rc;"
[ "$(wc -l <err.txt)" -eq 1 ] || why="$why stderr not one line;"
grep -q -- '--set fiber.N=1' err.txt || why="$why no key in: $(cat err.txt);"
[ -s out.txt ] && why="$why printed a matrix;"
result mobility-bad-input "$why"

echo "cli-mobility: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
