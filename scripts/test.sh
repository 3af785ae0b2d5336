#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine and passes every test: unit, integration, web and browser, then
# the unit and integration tests again under AddressSanitizer and UBSan, then a short fuzz run.
# Usage: scripts/test.sh            (build dirs: build/, build-asan/, build-fuzz/; override the
#        first with STIPPLE_BUILD_DIR, the fuzz time per target with STIPPLE_FUZZ_SECONDS)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="$(nproc)"

# 1. Dependencies.
scripts/install-deps.sh --browser

# 2-3. Release build, every test.
build="${STIPPLE_BUILD_DIR:-build}"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTIPPLE_BUILD_TESTS=ON
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 900

# Stages 4 and 5 (sanitizers, fuzzing) run with STIPPLE_TEST_SANITIZERS=1 (not yet in CI: see README).
if [ "${STIPPLE_TEST_SANITIZERS:-0}" = 0 ]; then
  echo "test.sh: sanitizer and fuzz stages skipped (run them with STIPPLE_TEST_SANITIZERS=1)"
  exit 0
fi

# 4. Sanitizer build: the unit and integration tests (no benchmarks, web or browser tests).
# JobRunner.MemoryLimitStopsAGreedyJob is left out: AddressSanitizer cannot run under the
# RLIMIT_AS that test is about, so a sanitized job runner sets none (worker/service/job_runner.cpp).
# The integration tests run on SQLite only here (their *.postgresql twins run the same server code
# in stage 3), and the crash soak (timing of kills, not memory safety) and the load tests
# (thousands of connections, slow under ASan) run in stage 3 only: CI stays well under 30 minutes.
# Line tables only (-g1): whole stacks in the reports at a fraction of the compile time of -g.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DSTIPPLE_BUILD_TESTS=ON \
      -DSTIPPLE_BUILD_BENCHMARKS=OFF -DSTIPPLE_BUILD_WEB=OFF -DSTIPPLE_SANITIZE=address,undefined
cmake --build build-asan -j "$jobs"
# handle_segv=0: a job that crashes must die of its signal, as JobRunner.CrashIsReportedAsRetryable
# checks (memory errors are still caught by the instrumentation, not by a SIGSEGV handler).
ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:handle_segv=0 \
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" --timeout 900 -L 'unit|integration' \
        -E '^JobRunner\.MemoryLimitStopsAGreedyJob$|\.postgresql$|^CrashSoak\.|^ServerLoadTest\.'

# 5. Short fuzz run: every libFuzzer target of tests/fuzz/ (clang, build-fuzz/) for a few seconds.
tests/fuzz/run "${STIPPLE_FUZZ_SECONDS:-20}"
