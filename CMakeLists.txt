cmake_minimum_required(VERSION 3.25)
project(stippler VERSION 0.1.0 LANGUAGES CXX C)

option(STIPPLE_BUILD_TESTS "Build the unit and integration tests" ON)
option(STIPPLE_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(STIPPLE_BUILD_WEB "Build the web client with npm (needs node and npm)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(cmake/StippleTarget.cmake)
# compile_commands.json for clang-tidy (scripts/clang-tidy.sh, ctest clang_tidy).
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Threads REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(draco REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(CLI11 CONFIG REQUIRED)  # the one argument parser (proto/cli/flags.h)

add_subdirectory(proto)
add_subdirectory(stores)
add_subdirectory(worker)
add_subdirectory(server)
add_subdirectory(web_client)

# The server links no engine code (docs/ARCHITECTURE.md).
include(cmake/StippleLayering.cmake)
stipple_check_no_link(stipple-server stipple_engine stipple_baseline stipple_pipeline
                      stipple_preview stipple_cli stipple_worker_service OpenMeshCore draco::draco)

if(STIPPLE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
