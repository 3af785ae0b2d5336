#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds Stippler (engine, server, workers, web page) and runs the
# service: http://127.0.0.1:8080/ (SQLite store and results under ./stipple-data).
# Usage: scripts/run.sh [stipple-server options]   e.g. --port 9000 --workers 4 --token SECRET
# Build dir: build/ (override with STIPPLE_BUILD_DIR); data dir: STIPPLE_DATA (./stipple-data).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
build="${STIPPLE_BUILD_DIR:-build}"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" --target stipple stipple-server stipple-worker stipple_web -j "$(nproc)"
data="${STIPPLE_DATA:-stipple-data}"
mkdir -p "$data"
echo "Stippler: http://127.0.0.1:8080/  (data in $data; Ctrl-C stops the server and its workers)"
exec "$build/server/stipple-server" --port 8080 --data "$data" --web web_client/dist "$@"
