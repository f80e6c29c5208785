#!/bin/sh
# make install into a staging DESTDIR (libraries, headers, programs, manual pages,
# documentation), then build a program against the staged headers and libraries
# with pkg-config (static and shared), run both, and check that make uninstall
# removes every file.
here=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
ok() { pass=$((pass + 1)); }
ko() { fail=$((fail + 1)); echo "cli-install: FAIL: $1"; }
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
make -s --no-print-directory uninstall DESTDIR="$stage" PREFIX=/opt/fib SANITIZE="${SANITIZE:-0}" >/dev/null 2>&1
left=$(find "$stage" -type f | wc -l)
if [ "$left" -eq 0 ]; then ok; else ko "uninstall left $left files"; fi
echo "cli-install: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
