include(GoogleTest)

# Generated meshes and file writers shared by the tests and benchmarks.
add_library(stipple_test_support
  support/mesh_generators.cpp
)
target_include_directories(stipple_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(stipple_test_support PUBLIC stipple_proto)
stipple_target_defaults(stipple_test_support)

# Where the optional public test meshes live; tests skip when the folder is absent.
set(STIPPLE_SHARED_MESHES "${PROJECT_SOURCE_DIR}/../shared/meshes" CACHE PATH
    "Folder of the optional public test meshes")

# stipple_add_unit_test(<name> <libraries...>): tests/unit/<name>.cpp as one gtest executable.
function(stipple_add_unit_test name)
  add_executable(${name} unit/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} stipple_test_support GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    STIPPLE_SHARED_MESHES="${STIPPLE_SHARED_MESHES}")
  stipple_target_defaults(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit)
endfunction()

# Unit tests, one per module (keep in the order of the architecture).
stipple_add_unit_test(errors_test stipple_proto)
stipple_add_unit_test(job_options_test stipple_proto)
stipple_add_unit_test(mesh_loader_test stipple_engine)
stipple_add_unit_test(subdivision_test stipple_engine)
stipple_add_unit_test(patch_fusion_test stipple_engine)
stipple_add_unit_test(token_relaxation_test stipple_engine)
stipple_add_unit_test(point_hierarchy_test stipple_engine)
stipple_add_unit_test(spacing_test stipple_engine)
stipple_add_unit_test(sqlite_store_test stipple_queue)
stipple_add_unit_test(http_problem_test stipple_server_lib)
# The one format table: what the server's upload check accepts, the engine's loader loads.
stipple_add_unit_test(mesh_formats_test stipple_server_lib stipple_engine)
stipple_add_unit_test(job_runner_test stipple_job_runner)
stipple_add_unit_test(worker_service_test stipple_worker_service)
stipple_add_unit_test(hierarchy_ply_test stipple_format)
stipple_add_unit_test(hierarchy_draco_test stipple_format draco::draco)
# `stipple info` / `stipple export` in-process (stipple_cli).
stipple_add_unit_test(cli_format_test stipple_cli stipple_format)
# baseline_test also runs `stipple measure` in-process.
stipple_add_unit_test(baseline_test stipple_baseline stipple_cli stipple_format)
# preview_test also runs `stipple render` in-process.
stipple_add_unit_test(preview_test stipple_preview stipple_pipeline stipple_baseline stipple_cli)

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
                       SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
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
  stipple_target_defaults(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS integration
                       TIMEOUT 300)
endfunction()
stipple_add_integration_test(server_api_test)
stipple_add_integration_test(server_resilience_test)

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
