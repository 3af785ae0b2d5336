include(GoogleTest)

# Generated meshes and file writers shared by the tests and benchmarks.
add_library(stipple_test_support
  support/mesh_generators.cpp
)
target_include_directories(stipple_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(stipple_test_support PUBLIC stipple_proto)
stipple_target_defaults(stipple_test_support)
# The glTF writer and the scenes of the scene tests (tests/support/gltf_*).
target_sources(stipple_test_support PRIVATE support/gltf_writer.cpp support/gltf_test_scenes.cpp)
# Coloured and textured models and encoded images (issue 11).
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
target_sources(stipple_test_support PRIVATE support/colour_assets.cpp)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
target_link_libraries(stipple_test_support PRIVATE PNG::PNG JPEG::JPEG PkgConfig::LIBZIP)

# A real PostgreSQL for the store tests (tests/support/pg_test_server.h): one server per ctest
# run, started and stopped by the pg_server fixture; its URL in ${STIPPLE_PG_TEST_DIR}/url, where
# the tests look (compiled in; STIPPLE_TEST_PG_DIR overrides). Run by hand, a test starts its own.
add_library(stipple_pg_test_support support/pg_test_server.cpp)
target_include_directories(stipple_pg_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(stipple_pg_test_support PUBLIC PostgreSQL::PostgreSQL)
set(STIPPLE_PG_TEST_DIR "${CMAKE_BINARY_DIR}/pg-test")
target_compile_definitions(stipple_pg_test_support PRIVATE
  STIPPLE_PG_TEST_DIR="${STIPPLE_PG_TEST_DIR}")
stipple_target_defaults(stipple_pg_test_support)
add_executable(pg_test_server support/pg_test_server_main.cpp)
target_link_libraries(pg_test_server PRIVATE stipple_pg_test_support)
stipple_target_defaults(pg_test_server)
add_test(NAME pg_server_start COMMAND pg_test_server start ${STIPPLE_PG_TEST_DIR})
add_test(NAME pg_server_stop COMMAND pg_test_server stop ${STIPPLE_PG_TEST_DIR})
set_tests_properties(pg_server_start PROPERTIES FIXTURES_SETUP pg_server LABELS "unit;integration")
set_tests_properties(pg_server_stop PROPERTIES FIXTURES_CLEANUP pg_server LABELS "unit;integration")

# Where the optional public test meshes live; tests skip when the folder is absent.
set(STIPPLE_SHARED_MESHES "${PROJECT_SOURCE_DIR}/../shared/meshes" CACHE PATH
    "Folder of the optional public test meshes")

# A test executable named in STIPPLE_SKIP_TESTS is neither built by default nor run (the sanitized
# build of scripts/test.sh leaves out the engine's numeric tests, each with its reason there).
set(STIPPLE_SKIP_TESTS "" CACHE STRING "Test executables left out of this build (a ; list)")
# Every test executable passes here. The test code itself is compiled with little optimisation
# (the libraries and programs under test keep their flags): a sanitized build at -O0 (half the
# compile time of -O1), a Release build at -O1 (a quarter less compile time than -O3, measured on
# the heaviest test sources; the tests' own code is assertions and fixtures, not hot loops).
function(stipple_discover_tests name)
  if(STIPPLE_SANITIZE)
    target_compile_options(${name} PRIVATE -O0)
  else()
    target_compile_options(${name} PRIVATE $<$<CONFIG:Release>:-O1>)
  endif()
  if(name IN_LIST STIPPLE_SKIP_TESTS)
    set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL TRUE)
  else()
    gtest_discover_tests(${name} ${ARGN})
  endif()
endfunction()

# stipple_add_unit_test(<name> <libraries...>): tests/unit/<name>.cpp as one gtest executable.
function(stipple_add_unit_test name)
  add_executable(${name} unit/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} stipple_test_support GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    STIPPLE_SHARED_MESHES="${STIPPLE_SHARED_MESHES}")
  stipple_target_defaults(${name})
  stipple_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit)
endfunction()

# Unit tests, one per module (keep in the order of the architecture).
stipple_add_unit_test(errors_test stipple_proto)
stipple_add_unit_test(job_options_test stipple_proto)
stipple_add_unit_test(mesh_loader_test stipple_engine)
stipple_add_unit_test(mesh_importer_test stipple_engine)
stipple_add_unit_test(ply_mesh_reader_test stipple_engine)
stipple_add_unit_test(subdivision_test stipple_engine)
# Colour and texture input, and the tone it drives (issue 11).
stipple_add_unit_test(surface_colour_test stipple_engine)
stipple_add_unit_test(hierarchy_colour_test stipple_pipeline stipple_format)
stipple_add_unit_test(colour_tone_test stipple_preview stipple_pipeline stipple_format)
stipple_add_unit_test(mesh_archive_test stipple_pipeline stipple_format)
stipple_add_unit_test(patch_fusion_test stipple_engine)
stipple_add_unit_test(token_relaxation_test stipple_engine)
stipple_add_unit_test(point_hierarchy_test stipple_engine)
stipple_add_unit_test(spacing_test stipple_engine)
stipple_add_unit_test(coverage_test stipple_engine)
stipple_add_unit_test(hard_surfaces_test stipple_engine)
stipple_add_unit_test(centroidal_test stipple_engine)
stipple_add_unit_test(polish_test stipple_engine)
stipple_add_unit_test(surface_walk_test stipple_engine)
stipple_add_unit_test(visibility_test stipple_engine)
# Memory (issue 14): the radix order that sorts keys and indices as separate arrays.
stipple_add_unit_test(radix_sort_test stipple_engine)
# Scenes: the glTF reader (its validator check runs node with web_client's gltf-validator) and the
# CPU reference of scene evaluation.
stipple_add_unit_test(gltf_reader_test stipple_scene)
target_compile_definitions(gltf_reader_test PRIVATE
  STIPPLE_VALIDATE_GLTF="${CMAKE_CURRENT_SOURCE_DIR}/support/validate_gltf.mjs"
  STIPPLE_NODE_BIN="$<IF:$<BOOL:${STIPPLE_NODE}>,${STIPPLE_NODE},>"
  STIPPLE_WEB_CLIENT="${PROJECT_SOURCE_DIR}/web_client")
# glTF colour (issue 11): reader, scene build, contrast through the shaders, validator.
stipple_add_unit_test(gltf_colour_test stipple_scene_build stipple_scene_render stipple_preview
                      stipple_format)
target_compile_definitions(gltf_colour_test PRIVATE
  STIPPLE_VALIDATE_GLTF="${CMAKE_CURRENT_SOURCE_DIR}/support/validate_gltf.mjs"
  STIPPLE_NODE_BIN="$<IF:$<BOOL:${STIPPLE_NODE}>,${STIPPLE_NODE},>"
  STIPPLE_WEB_CLIENT="${PROJECT_SOURCE_DIR}/web_client")
stipple_add_unit_test(scene_eval_test stipple_scene)
stipple_add_unit_test(obj_groups_test stipple_scene)
# `stipple build scene.glb` in-process and through the binary.
stipple_add_unit_test(scene_build_test stipple_scene_build stipple_format)
target_compile_definitions(scene_build_test PRIVATE STIPPLE_CLI_BIN="$<TARGET_FILE:stipple>"
  STIPPLE_VALIDATE_GLTF="${CMAKE_CURRENT_SOURCE_DIR}/support/validate_gltf.mjs"
  STIPPLE_NODE_BIN="$<IF:$<BOOL:${STIPPLE_NODE}>,${STIPPLE_NODE},>"
  STIPPLE_WEB_CLIENT="${PROJECT_SOURCE_DIR}/web_client")
add_dependencies(scene_build_test stipple)
# Scene results drawn at a time: the GPU deformation pass against the CPU reference.
stipple_add_unit_test(scene_render_test stipple_scene_render stipple_scene_build)
stipple_add_unit_test(scene_draw_test stipple_scene_render stipple_scene_build)
# KHR_draco_mesh_compression (issue 10): Draco twins of the test scenes (also fuzz_seeds'), the
# reader's checks of their payloads, the validator on them.
add_library(stipple_draco_test_support support/gltf_draco_doc.cpp)
target_link_libraries(stipple_draco_test_support PUBLIC stipple_test_support stipple_scene)
stipple_target_defaults(stipple_draco_test_support)
stipple_add_unit_test(gltf_draco_test stipple_draco_test_support stipple_scene)
target_compile_definitions(gltf_draco_test PRIVATE
  STIPPLE_VALIDATE_GLTF="${CMAKE_CURRENT_SOURCE_DIR}/support/validate_gltf.mjs"
  STIPPLE_NODE_BIN="$<IF:$<BOOL:${STIPPLE_NODE}>,${STIPPLE_NODE},>"
  STIPPLE_WEB_CLIENT="${PROJECT_SOURCE_DIR}/web_client")
stipple_add_unit_test(sqlite_store_test stipple_stores)
add_executable(job_store_test unit/job_store_test.cpp)
target_link_libraries(job_store_test PRIVATE stipple_stores stipple_pg_test_support
                      GTest::gtest_main)
stipple_target_defaults(job_store_test)
stipple_discover_tests(job_store_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit
                     FIXTURES_REQUIRED pg_server)
add_executable(pg_store_test unit/pg_store_test.cpp)
target_link_libraries(pg_store_test PRIVATE stipple_stores stipple_pg_test_support
                      GTest::gtest_main)
stipple_target_defaults(pg_store_test)
stipple_discover_tests(pg_store_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit
                     FIXTURES_REQUIRED pg_server)
target_link_libraries(sqlite_store_test PRIVATE SQLite::SQLite3)
stipple_add_unit_test(data_dir_test stipple_stores)
stipple_add_unit_test(http_problem_test stipple_server_lib)
stipple_add_unit_test(byte_ranges_test stipple_server_lib)
stipple_add_unit_test(request_head_test stipple_server_lib)
# The one format table: what the server's upload check accepts, the engine's loader loads.
stipple_add_unit_test(mesh_formats_test stipple_server_lib stipple_engine)
stipple_add_unit_test(job_runner_test stipple_job_runner)
stipple_add_unit_test(worker_service_test stipple_worker_service)
stipple_add_unit_test(ply_header_test stipple_proto)
stipple_add_unit_test(hierarchy_ply_test stipple_format)
stipple_add_unit_test(hierarchy_draco_test stipple_format draco::draco)
# Tiles of a hierarchy (issue 13): format/hierarchy_tiles.h, written by the pipeline.
stipple_add_unit_test(hierarchy_tiles_test stipple_format stipple_pipeline)
# `stipple info` / `stipple export` in-process (stipple_cli).
stipple_add_unit_test(cli_format_test stipple_cli stipple_format)
# baseline_test also runs `stipple measure` in-process.
stipple_add_unit_test(baseline_test stipple_baseline stipple_cli stipple_format)
# preview_test also runs `stipple render` in-process.
stipple_add_unit_test(preview_test stipple_preview stipple_pipeline stipple_baseline stipple_cli)
# Deep zoom (issue 13): finer levels on demand, and the tone under zoom in `stipple render`.
stipple_add_unit_test(refinement_test stipple_engine stipple_pipeline)
stipple_add_unit_test(deep_zoom_test stipple_cli stipple_ink_grid)
stipple_add_unit_test(refinement_blocks_test stipple_engine stipple_pipeline)
# Print output (issue 17): SVG/PDF against the PNG through the external rasterisers, posters.
add_library(stipple_ink_grid support/ink_grid.cpp)
target_include_directories(stipple_ink_grid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
find_package(PNG REQUIRED)
target_link_libraries(stipple_ink_grid PRIVATE PNG::PNG)
stipple_target_defaults(stipple_ink_grid)
add_executable(stipple_ink_compare support/ink_compare_main.cpp)
target_link_libraries(stipple_ink_compare PRIVATE stipple_ink_grid)
stipple_target_defaults(stipple_ink_compare)
stipple_add_unit_test(print_test stipple_preview stipple_pipeline stipple_ink_grid stipple_cli)
# The server's on-demand views with the real `stipple` binary: cache and render bounds.
stipple_add_unit_test(view_renderer_test stipple_server_lib)
target_compile_definitions(view_renderer_test PRIVATE STIPPLE_CLI_BIN="$<TARGET_FILE:stipple>")
add_dependencies(view_renderer_test stipple)

# The pipeline in-process, and the `stipple` binary as users run it.
stipple_add_unit_test(pipeline_test stipple_pipeline)
stipple_add_unit_test(cli_build_test)
target_compile_definitions(cli_build_test PRIVATE STIPPLE_CLI_BIN="$<TARGET_FILE:stipple>")
add_dependencies(cli_build_test stipple)

# Benchmarks: the per-stage Google Benchmark target and the tools of tests/bench/run.
if(STIPPLE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Web client: Vitest unit tests (label web; the Draco interop test runs `stipple build`) and the
# Playwright browser tests against a real stipple-server with real workers (label browser; exit
# code 77 = skipped when the server binary or the built web client is missing).
if(TARGET stipple_web)
  set(web_env "")
  if(TARGET stipple)
    list(APPEND web_env "STIPPLE_CLI=$<TARGET_FILE:stipple>")
  endif()
  add_test(NAME web_unit COMMAND ${STIPPLE_NPM} --prefix ${STIPPLE_WEB_DIR} test)
  set_tests_properties(web_unit PROPERTIES LABELS web ENVIRONMENT "${web_env}" TIMEOUT 300)
  set(browser_env "STIPPLE_WEB_DIST=${STIPPLE_WEB_DIST}"
      "STIPPLE_ARTIFACTS=${CMAKE_BINARY_DIR}/browser-artifacts")
  if(TARGET stipple-server)
    list(APPEND browser_env "STIPPLE_SERVER=$<TARGET_FILE:stipple-server>")
  endif()
  if(TARGET stipple-worker)
    list(APPEND browser_env "STIPPLE_WORKER=$<TARGET_FILE:stipple-worker>")
  endif()
  add_test(NAME browser_viewer COMMAND ${STIPPLE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/viewer.test.mjs)
  set_tests_properties(browser_viewer PROPERTIES LABELS browser ENVIRONMENT "${browser_env}"
                       SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
  # Scene viewer (issue 10): the heartbeat uploaded through the page, played, read back from the GPU.
  add_test(NAME browser_scene_viewer
           COMMAND ${STIPPLE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/scene_viewer.test.mjs)
  set_tests_properties(browser_scene_viewer PROPERTIES LABELS browser ENVIRONMENT "${browser_env}"
                       SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
  # Tile streaming viewer (issue 13): first stipples from the root tile, budget, zoom, same ink.
  add_test(NAME browser_tiles_viewer
           COMMAND ${STIPPLE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/tiles_viewer.test.mjs)
  set_tests_properties(browser_tiles_viewer PROPERTIES LABELS browser ENVIRONMENT "${browser_env}"
                       SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
  # Tone under zoom in the browser (issue 13): refinement blocks streamed from the server, the ink
  # of the same patch at distances 6 to 1.1 (docs/BENCHMARKS.md "Tone under zoom").
  add_test(NAME browser_deep_zoom
           COMMAND ${STIPPLE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/deep_zoom.test.mjs)
  set_tests_properties(browser_deep_zoom PROPERTIES LABELS browser ENVIRONMENT "${browser_env}"
                       SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
endif()

# Integration tests: the built stipple-server, stipple-worker and stipple over real HTTP on
# 127.0.0.1 (tests/integration/server_process.h starts and stops them).
function(stipple_add_integration_test name)
  add_executable(${name} integration/${name}.cpp)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/integration)
  target_link_libraries(${name} PRIVATE PkgConfig::HTTPLIB stipple_test_support
                        nlohmann_json::nlohmann_json Threads::Threads GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    STIPPLE_SERVER_BIN="$<TARGET_FILE:stipple-server>"
    STIPPLE_WORKER_BIN="$<TARGET_FILE:stipple-worker>"
    STIPPLE_CLI_BIN="$<TARGET_FILE:stipple>"
    STIPPLE_OPENAPI="${PROJECT_SOURCE_DIR}/proto/openapi.yaml")
  add_dependencies(${name} stipple-server stipple-worker stipple)
  target_link_libraries(${name} PRIVATE stipple_pg_test_support)
  stipple_target_defaults(${name})
  stipple_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS integration
                       TIMEOUT 300)
  # The same suite against the PostgreSQL store (one server per ctest run, the pg_server fixture).
  if(EXISTS "/usr/lib/postgresql/15/bin/initdb" OR DEFINED ENV{STIPPLE_PG_BIN})
    stipple_discover_tests(${name} DISCOVERY_MODE PRE_TEST TEST_SUFFIX .postgresql
                         PROPERTIES LABELS integration TIMEOUT 300 FIXTURES_REQUIRED pg_server
                         ENVIRONMENT STIPPLE_TEST_STORE=postgresql)
  endif()
endfunction()
stipple_add_integration_test(server_api_test)
stipple_add_integration_test(server_uploads_test)
stipple_add_integration_test(server_resilience_test)
# Issue 12: files in PostgreSQL (no shared disk between hosts), change announcements;
# many hosts on one queue over real processes (200 MB upload memory, SIGSTOP fencing).
add_executable(pg_files_test unit/pg_files_test.cpp)
target_link_libraries(pg_files_test PRIVATE stipple_stores stipple_pg_test_support
                      GTest::gtest_main)
stipple_target_defaults(pg_files_test)
stipple_discover_tests(pg_files_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit
                     FIXTURES_REQUIRED pg_server)
stipple_add_integration_test(server_topology_test)
stipple_add_integration_test(server_scenes_test)
# Issue 13: the tiles of a job over HTTP (index, ETag per tile, hostile names).
stipple_add_integration_test(server_tiles_test)
stipple_add_integration_test(server_refine_test)  # refinement blocks (issue 13)
target_link_libraries(server_refine_test PRIVATE stipple_queue)  # sha256_hex for the ETags
# Chaos on its own PostgreSQL (it restarts it): one run, whatever STIPPLE_TEST_STORE says.
add_executable(chaos_test integration/chaos_test.cpp)
target_include_directories(chaos_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/integration)
target_link_libraries(chaos_test PRIVATE PkgConfig::HTTPLIB stipple_test_support
                      stipple_pg_test_support nlohmann_json::nlohmann_json Threads::Threads
                      GTest::gtest_main)
target_compile_definitions(chaos_test PRIVATE STIPPLE_SERVER_BIN="$<TARGET_FILE:stipple-server>"
  STIPPLE_WORKER_BIN="$<TARGET_FILE:stipple-worker>" STIPPLE_CLI_BIN="$<TARGET_FILE:stipple>")
add_dependencies(chaos_test stipple-server stipple-worker stipple)
stipple_target_defaults(chaos_test)
stipple_discover_tests(chaos_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS integration
                     TIMEOUT 600)

# Lint (label lint): the checks of the contracts and the code, no build outputs but the server.
# api_contract: proto/openapi.yaml is valid OpenAPI 3.1 and names exactly the routes of server/,
# checked in the sources and against a running stipple-server (needs web_client's node_modules).
if(TARGET stipple_web)
  add_test(NAME api_contract COMMAND ${STIPPLE_NODE} --test
           ${CMAKE_CURRENT_SOURCE_DIR}/contract/api_contract.test.mjs)
  set_tests_properties(api_contract PROPERTIES LABELS lint TIMEOUT 300
                       ENVIRONMENT "STIPPLE_SERVER=$<TARGET_FILE:stipple-server>")
  # eslint: the TypeScript of web_client (web_client/eslint.config.js), type-aware.
  add_test(NAME eslint COMMAND ${STIPPLE_NPM} --prefix ${STIPPLE_WEB_DIR} run lint)
  set_tests_properties(eslint PROPERTIES LABELS lint TIMEOUT 600)
endif()
# clang_tidy: .clang-tidy over every C++ source in the compile database, in parallel (it takes
# both cores: PROCESSORS 2 keeps ctest -j2 from running another test beside it).
find_program(STIPPLE_CLANG_TIDY NAMES clang-tidy-14 clang-tidy)
if(STIPPLE_CLANG_TIDY AND CMAKE_EXPORT_COMPILE_COMMANDS)
  add_test(NAME clang_tidy COMMAND ${PROJECT_SOURCE_DIR}/scripts/clang-tidy.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(clang_tidy PROPERTIES LABELS lint TIMEOUT 1800 PROCESSORS 2)
else()
  message(WARNING "clang-tidy not found: ctest clang_tidy is not defined (scripts/install-deps.sh)")
endif()
stipple_add_integration_test(server_http_abuse_test)
stipple_add_integration_test(server_load_test)
# libFuzzer targets (tests/fuzz/run builds them with clang into build-fuzz/).
option(STIPPLE_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
if(STIPPLE_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
stipple_add_integration_test(view_export_test)  # print (issue 17)
stipple_add_integration_test(server_colour_test)  # colour and .zip uploads (issue 11)
stipple_add_integration_test(crash_soak_test)
# Shape (issue 16): the one argument parser (proto/cli/flags.h), in-process and in the programs.
stipple_add_unit_test(flags_test stipple_proto)
target_compile_definitions(flags_test PRIVATE STIPPLE_CLI_BIN="$<TARGET_FILE:stipple>"
  STIPPLE_SERVER_BIN="$<TARGET_FILE:stipple-server>"
  STIPPLE_WORKER_BIN="$<TARGET_FILE:stipple-worker>")
add_dependencies(flags_test stipple stipple-server stipple-worker)
# The one problem catalogue (proto/errors/problems.h) against openapi.yaml and the sources.
stipple_add_unit_test(problems_test stipple_proto)
target_compile_definitions(problems_test PRIVATE STIPPLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  STIPPLE_OPENAPI="${PROJECT_SOURCE_DIR}/proto/openapi.yaml")
# file_size (lint): no source over 450 lines in worker/, server/, proto/ without a stated reason
# (scripts/check-file-size.sh); file_size_rule: the script itself on a generated tree.
add_test(NAME file_size COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-file-size.sh)
add_test(NAME file_size_rule COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/lint/file_size_rule_test.sh)
set_tests_properties(file_size file_size_rule PROPERTIES LABELS lint TIMEOUT 60)
