#!/bin/sh
# make install into a staging DESTDIR (libraries, headers, programs, manual pages,
# documentation), then build programs against the staged headers and libraries
# with pkg-config (static and shared; the README's C example against `fibflow
# mobility`'s numbers; a C++ program with g++), install into a real PREFIX and
# run without LD_LIBRARY_PATH (the .pc's rpath), and check that make uninstall
# removes every file.
here=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
ok() { pass=$((pass + 1)); }
ko() { fail=$((fail + 1)); echo "cli-install: FAIL: $1"; }
fibflow=${FIBFLOW:-build/release/fibflow}
case $fibflow in /*) ;; *) fibflow=$here/$fibflow ;; esac
cd "$here" || exit 1
stage="$tmp/stage"
if make -s --no-print-directory install DESTDIR="$stage" PREFIX=/opt/fib SANITIZE="${SANITIZE:-0}" >"$tmp/log" 2>&1; then ok; else ko "make install"; cat "$tmp/log"; fi
for f in lib/libfibflow.a lib/libfibflow.so lib/libfibflow.so.0 lib/pkgconfig/fibflow.pc include/fibflow.h bin/fibflow \
         bin/fibflow-sweep share/man/man1/fibflow.1 share/man/man1/fibflow-sweep.1 \
         share/doc/fibflow/README.md share/doc/fibflow/doc/README.md share/doc/fibflow/doc/model.md \
         share/doc/fibflow/doc/hydrodynamics.md; do
  if [ -e "$stage/opt/fib/$f" ]; then ok; else ko "missing $f"; fi
done
# The pages sit where man looks for section 1 under the prefix, and are the repository's.
for p in fibflow fibflow-sweep; do
  found=$(MANPATH="$stage/opt/fib/share/man" man -w "$p" 2>/dev/null)
  if [ "$found" = "$stage/opt/fib/share/man/man1/$p.1" ] && cmp -s "$found" "doc/$p.1"; then ok
  else ko "man -w $p with MANPATH=<stage>/share/man gives '$found'"; fi
done
if grep -q '^prefix=/opt/fib$' "$stage/opt/fib/lib/pkgconfig/fibflow.pc"; then ok; else ko "fibflow.pc does not record PREFIX"; fi
# pkg-config resolves paths against the real prefix; point it at the stage.
export PKG_CONFIG_PATH="$stage/opt/fib/lib/pkgconfig"

cflags=$(pkg-config --cflags fibflow | sed "s#-I/opt/fib/include#-I$stage/opt/fib/include#")
libdir="$stage/opt/fib/lib"
# A sanitized library needs the sanitizer runtimes at link time.
[ "${SANITIZE:-0}" = 1 ] && san="-fsanitize=address,undefined" || san=""
if ${CC:-cc} -std=c99 $san $cflags tests/install_example.c -o "$tmp/ex_shared" -L"$libdir" -lfibflow \
     $(pkg-config --libs gsl hdf5-openmpi) -lm 2>"$tmp/cc1" &&
   LD_LIBRARY_PATH="$libdir" "$tmp/ex_shared" >/dev/null; then ok; else ko "shared build/run"; cat "$tmp/cc1"; fi
# The static link takes everything from the .pc's --static libs (Libs.private:
# the OpenMP runtime, libm; Requires.private: LAPACKE, OpenBLAS).
static_libs=$(pkg-config --static --libs fibflow | sed "s#-L/opt/fib/lib##; s#-lfibflow#$libdir/libfibflow.a#")
if ${CC:-cc} -std=c99 $san $cflags tests/install_example.c -o "$tmp/ex_static" $static_libs 2>"$tmp/cc2" &&
   "$tmp/ex_static" >/dev/null; then ok; else ko "static build/run"; cat "$tmp/cc2"; fi
# The README's C example computes U = M F + U_amb with a unit x-force on bead 1:
# column 1 of `fibflow mobility`'s matrix plus its ambient velocities (the
# oracle: the program's own numbers, printed to 17 digits).
cat >"$tmp/two.ini" <<'INI'
[fiber]
N = 3
z0 = 4
[fiber.2]
z0 = 9
[model]
rung = rpy-wall2
INI
if LD_LIBRARY_PATH="$libdir" "$tmp/ex_shared" "$tmp/two.ini" >"$tmp/ex.out" 2>"$tmp/ex.err" &&
   "$fibflow" mobility "$tmp/two.ini" >"$tmp/mob.out" 2>&1 &&
   ${PYTHON:-python3} - "$tmp/ex.out" "$tmp/mob.out" <<'PY'
import sys
ex = [l.split() for l in open(sys.argv[1]) if l[0].isdigit()]
rows, amb = [], {}
for l in open(sys.argv[2]):
    w = l.split()
    if not w or w[0] == "#":
        continue
    if w[0] == "ambient":
        amb[int(w[1])] = [float(x) for x in w[2:5]]
    elif w[0] not in ("bead", "matrix"):
        rows.append(float(w[0]))
assert len(ex) == 6 and len(rows) == 18, (len(ex), len(rows))
for e in ex:
    i = int(e[0])
    for c in range(3):
        want = rows[3 * (i - 1) + c] + amb[i][c]
        assert abs(float(e[1 + c]) - want) <= 1e-14 * (1 + abs(want)), (i, c, e, want)
PY
then ok; else ko "the README example's velocities differ from fibflow mobility's"; cat "$tmp/ex.err"; fi
# A C++ program includes the headers as they are (extern "C") and links with g++.
if command -v "${CXX:-g++}" >/dev/null 2>&1; then
  if ${CXX:-g++} $san $cflags tests/install_example.cpp -o "$tmp/ex_cxx" -L"$libdir" -lfibflow 2>"$tmp/cxx" &&
     LD_LIBRARY_PATH="$libdir" "$tmp/ex_cxx" >/dev/null; then ok; else ko "C++ build/run with g++"; cat "$tmp/cxx"; fi
else
  ko "no C++ compiler (g++; make deps installs it)"
fi
# A real PREFIX install (no DESTDIR): the .pc's rpath lets the program run
# without LD_LIBRARY_PATH.
pre="$tmp/prefix"
if make -s --no-print-directory install PREFIX="$pre" SANITIZE="${SANITIZE:-0}" >"$tmp/log2" 2>&1 &&
   PKG_CONFIG_PATH="$pre/lib/pkgconfig" ${CC:-cc} -std=c99 $san tests/install_example.c -o "$tmp/ex_rpath" \
     $(PKG_CONFIG_PATH="$pre/lib/pkgconfig" pkg-config --cflags --libs fibflow) 2>"$tmp/cc3" &&
   env -u LD_LIBRARY_PATH "$tmp/ex_rpath" >"$tmp/ex3.out" && grep -q "rung rpy-wall2" "$tmp/ex3.out"; then ok
else ko "PREFIX install: build with pkg-config and run without LD_LIBRARY_PATH"; cat "$tmp/log2" "$tmp/cc3"; fi
make -s --no-print-directory uninstall PREFIX="$pre" SANITIZE="${SANITIZE:-0}" >/dev/null 2>&1
make -s --no-print-directory uninstall DESTDIR="$stage" PREFIX=/opt/fib SANITIZE="${SANITIZE:-0}" >/dev/null 2>&1
left=$(find "$stage" -type f | wc -l)
if [ "$left" -eq 0 ]; then ok; else ko "uninstall left $left files"; fi
echo "cli-install: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
