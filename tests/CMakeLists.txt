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
stipple_add_unit_test(job_runner_test stipple_job_runner)
stipple_add_unit_test(worker_service_test stipple_worker_service)
stipple_add_unit_test(hierarchy_ply_test stipple_format)
stipple_add_unit_test(hierarchy_draco_test stipple_format draco::draco)
# `stipple info` / `stipple export` in-process: their sources, without the rest of the CLI.
stipple_add_unit_test(cli_format_test stipple_format)
target_sources(cli_format_test PRIVATE ${PROJECT_SOURCE_DIR}/worker/cli/info_command.cpp
  ${PROJECT_SOURCE_DIR}/worker/cli/export_command.cpp ${PROJECT_SOURCE_DIR}/worker/cli/arg_parser.cpp)
target_include_directories(cli_format_test PRIVATE ${PROJECT_SOURCE_DIR}/worker)
stipple_add_unit_test(baseline_test stipple_baseline)
# baseline_test also runs `stipple measure` in-process.
target_sources(baseline_test PRIVATE ${PROJECT_SOURCE_DIR}/worker/cli/measure_command.cpp
               ${PROJECT_SOURCE_DIR}/worker/cli/arg_parser.cpp)
target_link_libraries(baseline_test PRIVATE stipple_format)
stipple_add_unit_test(preview_test stipple_preview stipple_pipeline stipple_baseline)
# preview_test also runs `stipple render` in-process.
target_sources(preview_test PRIVATE ${PROJECT_SOURCE_DIR}/worker/cli/render_command.cpp
               ${PROJECT_SOURCE_DIR}/worker/cli/arg_parser.cpp)
# Print output (issue 17): SVG/PDF against the PNG through the external rasterisers, posters.
add_library(stipple_ink_grid support/ink_grid.cpp)
target_include_directories(stipple_ink_grid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
find_package(PNG REQUIRED)
target_link_libraries(stipple_ink_grid PRIVATE PNG::PNG)
stipple_target_defaults(stipple_ink_grid)
add_executable(stipple_ink_compare support/ink_compare_main.cpp)
target_link_libraries(stipple_ink_compare PRIVATE stipple_ink_grid)
stipple_target_defaults(stipple_ink_compare)
stipple_add_unit_test(print_test stipple_preview stipple_pipeline stipple_ink_grid)
target_sources(print_test PRIVATE ${PROJECT_SOURCE_DIR}/worker/cli/render_command.cpp
               ${PROJECT_SOURCE_DIR}/worker/cli/arg_parser.cpp)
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
stipple_add_integration_test(view_export_test)  # print (issue 17)
