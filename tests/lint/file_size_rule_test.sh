#!/usr/bin/env bash
# scripts/check-file-size.sh on a generated tree: a 451-line source fails, a 450-line one passes,
# and a one-line size-exception reason lets a long file pass.
set -euo pipefail
check="$(cd "$(dirname "$0")/../.." && pwd)/scripts/check-file-size.sh"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/worker" "$tmp/server" "$tmp/proto"
seq 450 | sed 's/^/\/\/ /' >"$tmp/server/ok.cpp"
"$check" "$tmp" >/dev/null || { echo "FAIL: a 450-line file was refused"; exit 1; }
seq 451 | sed 's/^/\/\/ /' >"$tmp/worker/long.cpp"
if "$check" "$tmp" >"$tmp/out"; then echo "FAIL: a 451-line file passed"; exit 1; fi
grep -q "worker/long.cpp: 451 lines" "$tmp/out" || { echo "FAIL: not named: $(cat "$tmp/out")"; exit 1; }
echo "// size-exception: one table of test data" >>"$tmp/worker/long.cpp"
"$check" "$tmp" >/dev/null || { echo "FAIL: the stated exception was refused"; exit 1; }
echo "file size rule: ok"
