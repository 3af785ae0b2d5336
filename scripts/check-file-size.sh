#!/usr/bin/env bash
# Issue 16, acceptance 1: no source file over 450 lines in worker/, server/, proto/ (tests and
# generated files aside: the build folder is not searched), unless the file gives its reason in
# one line containing "size-exception:". Functions over 80 lines are clang-tidy's
# readability-function-size (.clang-tidy). ctest file_size (label lint) runs this.
# Usage: scripts/check-file-size.sh [ROOT]   (default: the repository; limit STIPPLE_MAX_FILE_LINES)
set -euo pipefail
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
limit="${STIPPLE_MAX_FILE_LINES:-450}"
status=0
checked=0
while IFS= read -r -d '' f; do
  checked=$((checked + 1))
  n=$(wc -l <"$f")
  if [ "$n" -gt "$limit" ] && ! grep -q "size-exception:" "$f"; then
    echo "${f#"$root"/}: $n lines, over $limit (split it, or say why in a '// size-exception: ...' line)"
    status=1
  fi
done < <(cd "$root" && find "$root/worker" "$root/server" "$root/proto" -type f \
           \( -name '*.cpp' -o -name '*.h' -o -name '*.vert' -o -name '*.frag' \) -print0 2>/dev/null)
echo "file size: $checked files, $([ $status -eq 0 ] && echo "none over $limit lines" || echo FINDINGS)"
exit $status
