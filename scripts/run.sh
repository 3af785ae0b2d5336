#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds Stippler and runs the main job.
# Usage: scripts/run.sh [ARGS...]   (build dir: build/, override with STIPPLE_BUILD_DIR)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
build="${STIPPLE_BUILD_DIR:-build}"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTIPPLE_BUILD_TESTS=OFF
cmake --build "$build" -j "$(nproc)"
# Until the server lands: build the hierarchy of a generated demo mesh.
mkdir -p out
"$build/worker/stipple" demo-mesh out/demo.obj
exec "$build/worker/stipple" build out/demo.obj -o out/demo "$@"
