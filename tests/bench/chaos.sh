#!/bin/sh
# The chaos run of issue 12 at its full size: 60 jobs of different meshes and seeds on 2 API
# servers + 3 workers + PostgreSQL (each with its own data folder), 20 SIGKILLs of workers that
# hold jobs, each API server killed once, PostgreSQL restarted once, an /events client following
# a job through the server kills. The same test as ctest's ChaosTest (which runs 12 jobs and 6
# kills), sized by environment. Prints the run's summary line (docs/BENCHMARKS.md).
#   usage: tests/bench/chaos.sh [BUILD_DIR]   (default: build)
set -eu
build=${1:-build}
STIPPLE_CHAOS_JOBS=${STIPPLE_CHAOS_JOBS:-60} STIPPLE_CHAOS_WORKER_KILLS=${STIPPLE_CHAOS_WORKER_KILLS:-20} \
  nice "$build/tests/chaos_test" 2>&1 | grep -E '^chaos:|PASSED|FAILED|Failure|Expected|Which|Value'
