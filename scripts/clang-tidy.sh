#!/usr/bin/env bash
# clang-tidy (checks in .clang-tidy) over every C++ source of worker/, server/, proto/ and stores/
# in the compile database, in parallel; exits non-zero on any finding. ctest clang_tidy (label
# lint) runs it after the build. tests/ is left out by default: its 66 files took 40% of the
# lint's 8 CPU-minutes in CI for checks aimed at product code (the tests' own .clang-tidy turns the
# size rule off); STIPPLE_TIDY_TESTS=1 includes them.
# Usage: scripts/clang-tidy.sh [BUILD_DIR]   (default build/; jobs: STIPPLE_TIDY_JOBS or nproc)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
tidy="$(command -v clang-tidy-14 || command -v clang-tidy)"
db="$build/compile_commands.json"
[ -f "$db" ] || { echo "clang-tidy.sh: no $db (configure with CMake first)" >&2; exit 2; }
# Each source once, ours only (not the build folder's generated files). In a unity build
# (CMAKE_UNITY_BUILD, as scripts/test.sh builds) the units are the build folder's unity_*.cxx,
# which include our sources: checking them parses the shared headers (httplib, json, OpenMesh)
# once per unit instead of once per source, and .clang-tidy's header filter reports what is found
# in the included sources. tests/ units stay out of a unity check (their .clang-tidy would not
# apply: clang-tidy reads the configuration of the unit's folder).
mapfile -t files < <(python3 - "$db" "$root" "$build" "${STIPPLE_TIDY_TESTS:-0}" <<'PY'
import json, sys
db, root, build, tests = sys.argv[1:]
product = ("worker", "server", "proto", "stores")
folders = product + (("tests",) if tests == "1" else ())
seen = set()
for e in json.load(open(db)):
    f = e["file"]
    if f in seen:
        continue
    if f.startswith(build + "/"):
        ours = "/Unity/unity_" in f and f[len(build) + 1:].split("/")[0] in product
    else:
        ours = f.startswith(root + "/") and f[len(root) + 1:].split("/")[0] in folders
    if ours:
        seen.add(f)
        print(f)
PY
)
# A unity unit includes .cpp files by design: that check is off when any unit is one.
extra=()
if printf '%s\n' "${files[@]}" | grep -q '/Unity/unity_'; then
  extra=(--checks=-bugprone-suspicious-include)
fi
echo "clang-tidy: ${#files[@]} files, ${STIPPLE_TIDY_JOBS:-$(nproc)} at a time"
start=$SECONDS
status=0
printf '%s\n' "${files[@]}" |
  xargs -P "${STIPPLE_TIDY_JOBS:-$(nproc)}" -n 1 "$tidy" -p "$build" --quiet "${extra[@]}" 2>&1 |
  sed '/^[0-9]* warnings\? generated\.$/d; /^Suppressed [0-9]* warnings/d; /^Use -header-filter/d' ||
  status=$?
echo "clang-tidy: $((SECONDS - start)) s, $([ $status -eq 0 ] && echo clean || echo FINDINGS)"
exit $status
