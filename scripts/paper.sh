#!/bin/sh
# make paper / make paper-quick: run the seed study's series with fibflow-sweep
# under mpirun on the local cores, then write every figure into out/paper/.
# usage: scripts/paper.sh full|quick RUNG NP SWEEP_PROGRAM
set -e
mode=$1; rung=$2; np=$3; sweep=$4
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
src="$here/paper"; [ "$mode" = quick ] && src="$here/paper/quick"
out="$top/out/paper"; [ "$mode" = quick ] && out="$top/out/paper-quick"
PYTHON=${PYTHON:-python3}
mkdir -p "$out/h5"
if [ "$(id -u)" -eq 0 ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
export OPENBLAS_NUM_THREADS=1
start=$(date +%s)
for s in position length stiffness flow typical; do
  ini="$out/h5/$s.ini"
  # The series file plus the rung: the shipped files have no [model] section.
  { cat "$src/$s.ini"; printf '\n[model]\nrung = %s\n' "$rung"; } > "$ini"
  rm -f "$out/h5/$s.h5"
  echo "paper: $s series ($rung, $np ranks)"
  mpirun --oversubscribe -np "$np" "$sweep" "$ini" -o "$out/h5/$s.h5" --quiet
done
fig() { "$PYTHON" "$here/figures.py" "$@" -o "$out"; }
fig "$out/h5/position.h5" --name position_ --label fiber.z0
fig "$out/h5/length.h5" --name length_ --label fiber.N --dx
fig "$out/h5/stiffness.h5" --name stiffness_ --label fiber.A
fig "$out/h5/flow.h5" --name flow_ --label fiber.A
fig "$out/h5/typical.h5" --name typical_ --shapes --gif
end=$(date +%s)
echo "paper: figures in $out (PNG and PDF), data in $out/h5; $((end - start)) s"
