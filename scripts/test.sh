#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine and passes every test: unit, integration, web and browser.
# Usage: scripts/test.sh            (build dir: build/, override with STIPPLE_BUILD_DIR)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --browser
build="${STIPPLE_BUILD_DIR:-build}"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTIPPLE_BUILD_TESTS=ON
cmake --build "$build" -j "$(nproc)"
cd "$build"
ctest --output-on-failure -j "$(nproc)" --timeout 900
