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
stipple_add_unit_test(job_options_test stipple_proto)
