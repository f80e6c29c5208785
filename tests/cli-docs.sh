#!/bin/sh
# cli-docs.sh -- the documentation users get is complete and self-contained:
#   - nothing in the tree cites the developer notes users do not have (the old
#     names of doc/model.md, doc/hydrodynamics.md and the seed paper's source);
#   - each manual page renders with man -l without a warning, and its rendered
#     text names every option, subcommand, scene key and rung the program's
#     --help prints (so an option or key added without documentation fails);
#   - fibflow --help points to doc/;
#   - every relative link (file and #anchor) in README.md and doc/*.md resolves,
#     and doc/README.md lists every file of doc/;
#   - the README's C example is tests/install_example.c, byte for byte.
# Run with FIBFLOW and FIBFLOW_SWEEP set to the programs (make check does that).
: "${FIBFLOW:?set FIBFLOW to the fibflow program}"
FIBFLOW_SWEEP=${FIBFLOW_SWEEP:-$(dirname "$FIBFLOW")/fibflow-sweep}
here=$(cd "$(dirname "$0")/.." && pwd)
case $FIBFLOW in /*) ;; *) FIBFLOW=$(pwd)/$FIBFLOW ;; esac
case $FIBFLOW_SWEEP in /*) ;; *) FIBFLOW_SWEEP=$(pwd)/$FIBFLOW_SWEEP ;; esac
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
cd "$here" || exit 1

pass=0 fail=0
result() { # NAME WHY: WHY empty means passed
  if [ -z "$2" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $1:$2"; fi
}

# 1. No citation of the files that are not in the repository.  The pattern is
# assembled from pieces so that this file does not match it itself.
old="hydro""-reference|seed""-model|(^|[^/])physics""[.]md"
grep -rnE "$old" lib include driver scripts tests doc README.md Makefile >"$tmp/cites" 2>/dev/null
why=""
if [ -s "$tmp/cites" ]; then
  why=" $(wc -l <"$tmp/cites") lines cite files users do not have (cite doc/ instead), e.g. $(head -3 "$tmp/cites" | tr '\n' ' ')"
fi
result no-private-citations "$why"

# 2. The manual pages render cleanly.
why=""
command -v man >/dev/null 2>&1 || why=" man not found (make deps installs man-db)"
for page in doc/fibflow.1 doc/fibflow-sweep.1; do
  [ -n "$why" ] && break
  warn=$(MANWIDTH=80 man -l --warnings=w "$page" 2>&1 >/dev/null)
  [ -z "$warn" ] || why="$why $page: $warn;"
  MANWIDTH=80 LC_ALL=C.UTF-8 man -l "$page" 2>/dev/null >"$tmp/$(basename "$page").txt"
  [ -s "$tmp/$(basename "$page").txt" ] || why="$why $page renders empty;"
done
result man-renders "$why"

# has FILE WORD: WORD appears in FILE as a whole word (hyphens and dots belong to words).
has() { grep -qE -- "(^|[^A-Za-z0-9_.-])$(printf '%s' "$2" | sed 's/[.]/[.]/g')([^A-Za-z0-9_-]|$)" "$1"; }

# Options: the first column of --help's option lines, e.g. "  -o, --output FILE".
options_of() {
  sed -n 's/^  \{1,6\}\(-[A-Za-z], \)\{0,1\}\(--*[A-Za-z][A-Za-z-]*\).*/\1\2/p' | tr -d ',' | tr ' ' '\n' | sed '/^$/d'
}

# 3. fibflow(1) names everything fibflow --help lists.
why=""
"$FIBFLOW" --help >"$tmp/help" 2>/dev/null || why=" fibflow --help failed;"
opts=$(options_of <"$tmp/help")
[ "$(printf '%s\n' "$opts" | wc -w)" -ge 6 ] || why="$why found only '$opts' as options in --help;"
keys=$(sed -n '/^  key  /,/^$/p' "$tmp/help" | awk 'NR > 1 && NF { print $1 }')
[ "$(printf '%s\n' "$keys" | wc -w)" -ge 30 ] || why="$why found only $(printf '%s\n' "$keys" | wc -w) keys in --help;"
rungs=$(sed -n '/^Rungs/,/^$/p' "$tmp/help" | awk 'NR > 1 && NF { print $1 }')
[ -n "$rungs" ] || why="$why no rungs in --help;"
page=$tmp/fibflow.1.txt
for w in $opts mobility $keys $rungs; do
  has "$page" "$w" || why="$why fibflow.1 does not mention $w;"
done
result fibflow-page-complete "$why"

# 4. fibflow-sweep(1) names every option fibflow-sweep --help lists.
why=""
"$FIBFLOW_SWEEP" --help >"$tmp/shelp" 2>/dev/null || why=" fibflow-sweep --help failed;"
opts=$(options_of <"$tmp/shelp")
[ "$(printf '%s\n' "$opts" | wc -w)" -ge 10 ] || why="$why found only '$opts' as options in --help;"
for w in $opts; do
  has "$tmp/fibflow-sweep.1.txt" "$w" || why="$why fibflow-sweep.1 does not mention $w;"
done
result sweep-page-complete "$why"

# The checks above can fail: a page without one of the options is caught.
why=""
grep -v -- 'dry-run' "$tmp/fibflow-sweep.1.txt" >"$tmp/cut.txt"
has "$tmp/cut.txt" "--dry-run" && why=" the word check did not notice a missing --dry-run"
has "$tmp/fibflow-sweep.1.txt" "--dry-run" || why="$why the word check missed a present --dry-run"
has "$tmp/fibflow.1.txt" "fiber.N" || why="$why fiber.N not found in fibflow.1"
has "$tmp/fibflow.1.txt" "fiber.M" && why="$why fiber.M found in fibflow.1"
result word-check-can-fail "$why"

# 5. --help cites the documentation in the repository.
why=""
grep -q 'doc/model.md' "$tmp/help" || why=" fibflow --help does not cite doc/model.md"
result help-cites-doc "$why"

# 6. Links in README.md and doc/*.md resolve (files, and #anchors as GitHub
# makes them from headings); doc/README.md lists every file of doc/.
why=$("${PYTHON:-python3}" - README.md doc/*.md <<'EOF'
import os, re, sys

def slugs(path):
    out, seen, fence = set(), {}, False
    for line in open(path, encoding="utf-8"):
        if line.startswith("```"):
            fence = not fence
        if fence:
            continue
        m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        s = re.sub(r"[^\w\- ]", "", m.group(1).lower()).replace(" ", "-")
        n = seen.get(s, 0)
        seen[s] = n + 1
        out.add(s if n == 0 else "%s-%d" % (s, n))
    return out

bad = []
for md in sys.argv[1:]:
    text = re.sub(r"```.*?```", "", open(md, encoding="utf-8").read(), flags=re.S)
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        full = os.path.normpath(os.path.join(os.path.dirname(md), path)) if path else md
        if not os.path.exists(full):
            bad.append("%s: %s (no file)" % (md, target))
        elif anchor and full.endswith(".md") and anchor not in slugs(full):
            bad.append("%s: %s (no such heading)" % (md, target))
index = open("doc/README.md", encoding="utf-8").read()
for f in sorted(os.listdir("doc")):
    if f != "README.md" and "(%s)" % f not in index:
        bad.append("doc/README.md does not list doc/%s" % f)
print("; ".join(bad))
EOF
)
[ -n "$why" ] && why=" $why"
result links-resolve "$why"

# 7. The README's C example is the program cli-install.sh builds and checks.
why=$("${PYTHON:-python3}" - <<'EOF'
import re
readme = open("README.md", encoding="utf-8").read()
sec = readme.split("## Using the library from C and C++", 1)
m = re.search(r"```c\n(.*?)```", sec[1], re.S) if len(sec) == 2 else None
if not m:
    print("no ```c block under 'Using the library from C and C++'")
elif m.group(1) != open("tests/install_example.c", encoding="utf-8").read():
    print("the README's C example differs from tests/install_example.c")
EOF
)
[ -n "$why" ] && why=" $why"
result readme-c-example "$why"

echo "cli-docs: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
