#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine and passes every test: unit, integration, web and browser, then
# the unit and integration tests again under AddressSanitizer and UBSan, then a short fuzz run.
# Usage: scripts/test.sh            (build dirs: build/ and build-asan/, which also holds the fuzz
#        targets; override them with STIPPLE_BUILD_DIR and STIPPLE_ASAN_BUILD_DIR, the fuzz time
#        per target with STIPPLE_FUZZ_SECONDS)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="$(nproc)"

# 1. Dependencies.
scripts/install-deps.sh --browser

# 2-3. Release build, every test. A unity build (as stage 4's): CI has no compiler cache, and
# each source's share of httplib, nlohmann-json, OpenMesh and gtest is parsed once per unit
# instead of once per source, for the compiler and for clang-tidy alike (scripts/clang-tidy.sh).
build="${STIPPLE_BUILD_DIR:-build}"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTIPPLE_BUILD_TESTS=ON \
      -DCMAKE_UNITY_BUILD=ON
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 900

# 4. Sanitizer build (clang, AddressSanitizer + UBSan, with libFuzzer's coverage instrumentation so
# stage 5's fuzz targets come from the same build): the tests where memory bugs live (parsers,
# server, stores, job runner, worker) and the programs they run. It must stay cheap (CI has 2 cores
# and no compiler cache): -O1 with line tables only, unity builds, lld; the test executables below
# are left out (STIPPLE_SKIP_TESTS: not built, not run), each for its reason:
skip=(
  subdivision_test        # engine numerics on flat arrays, run in stage 3; the integration tests
  patch_fusion_test       #   below run the whole pipeline under the sanitizers through the worker
  token_relaxation_test   #   (same reason)
  point_hierarchy_test    #   (same reason)
  spacing_test            #   (same reason)
  coverage_test           #   (same reason)
  hard_surfaces_test      #   (same reason)
  scene_eval_test         # CPU scene evaluation, numerics (stage 3); the glTF reader is tested here
  scene_build_test        # one pipeline per object: minutes of engine time under ASan (stage 3)
  baseline_test           # the paper's RTA baseline, OpenMesh numerics, not a product path
  pipeline_test           # the pipeline on larger meshes; the worker runs it here on small ones
  cli_build_test          # `stipple build` end to end: the same pipeline as pipeline_test
  preview_test            # OSMesa rendering: the work is in uninstrumented Mesa, slow under ASan
  print_test              # SVG/PDF/poster rendering through cairo and OSMesa (same reason)
  crash_soak_test         # timing of kills, not memory safety (stage 3)
  server_load_test        # thousands of connections: minutes under ASan, the same code as abuse
  scene_render_test       # GPU deformation through OSMesa (uninstrumented Mesa, as preview_test)
  scene_draw_test         # scene frames and layers through OSMesa (same reason)
  colour_tone_test        # ink measured on OSMesa renders (same reason); colour parsers run here
  chaos_test              # kills and a database restart: process lifecycles (stage 3), not memory
  server_topology_test    # RSS bounds of a 200 MB upload and lease timing: not ASan's numbers
)
asan="${STIPPLE_ASAN_BUILD_DIR:-build-asan}"
cmake -S . -B "$asan" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
      -DCMAKE_EXE_LINKER_FLAGS=-fuse-ld=lld -DCMAKE_UNITY_BUILD=ON \
      -DSTIPPLE_BUILD_TESTS=ON -DSTIPPLE_BUILD_FUZZERS=ON -DSTIPPLE_BUILD_BENCHMARKS=OFF \
      -DSTIPPLE_BUILD_WEB=OFF -DSTIPPLE_SANITIZE=address,undefined,fuzzer-no-link \
      -DSTIPPLE_SKIP_TESTS="$(IFS=';'; echo "${skip[*]}")"
cmake --build "$asan" -j "$jobs"
# Left out of the run as well, each for its reason:
not_run=(
  # AddressSanitizer cannot run under the RLIMIT_AS this test is about (a sanitized job runner
  # sets none: worker/service/job_runner.cpp).
  '^JobRunner\.MemoryLimitStopsAGreedyJob$'
  # The same server code as their SQLite runs (the PostgreSQL store itself is tested here by
  # job_store_test and pg_store_test).
  '\.postgresql$'
  # Kills and restarts during jobs of 60,000-150,000 points, sized to outlast the kills: minutes
  # of engine time each under ASan, about process lifecycles (stage 3), not memory.
  '^ServerResilienceTest\.(KilledWorkerJobIsQueuedAgainAndSucceeds|RestartWithJobsQueuedAndRunningFinishesThemAll|GracefulStopGivesRunningJobsBackToTheQueue|FortyUploadsFromEightClientsAllSucceedExactlyOnce|ThreeServerKillsDuringOneJobDoNotFailIt)$'
  # Renders until the view bound is reached (a minute under ASan); the bound's code runs in
  # ViewRendererTest here.
  '^ViewExportTest\.OneReaderCannotMakeTheServerRenderWithoutBound$'
)
# handle_segv=0: a job that crashes must die of its signal, as JobRunner.CrashIsReportedAsRetryable
# checks (memory errors are still caught by the instrumentation, not by a SIGSEGV handler).
# Leaks inside third-party libraries: scripts/lsan-suppressions.txt.
ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:handle_segv=0 \
LSAN_OPTIONS="suppressions=$PWD/scripts/lsan-suppressions.txt:print_suppressions=0" \
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$asan" --output-on-failure -j "$jobs" --timeout 600 -L 'unit|integration' \
        -E "$(IFS='|'; echo "${not_run[*]}")"

# 5. Short fuzz run: every libFuzzer target of tests/fuzz/ from the build of stage 4, a few seconds
# each, as many at once as there are cores, with a fixed seed (a gate must not pass or fail by
# chance; the campaigns of docs/BENCHMARKS.md "Fuzzing" use fresh seeds to find new inputs).
STIPPLE_FUZZ_BUILD_DIR="$asan" STIPPLE_FUZZ_SKIP_BUILD=1 STIPPLE_FUZZ_PARALLEL="$jobs" \
STIPPLE_FUZZ_SEED="${STIPPLE_FUZZ_SEED:-1}" \
  tests/fuzz/run "${STIPPLE_FUZZ_SECONDS:-10}"
