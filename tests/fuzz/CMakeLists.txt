# libFuzzer targets (clang only), built by tests/fuzz/run into build-fuzz/ with
# -DSTIPPLE_BUILD_FUZZERS=ON -DSTIPPLE_SANITIZE=address,undefined,fuzzer-no-link, so the project's
# libraries are instrumented for coverage and the targets link libFuzzer's main. Debian's Draco
# and OpenMesh are linked as the product links them (not instrumented).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "STIPPLE_BUILD_FUZZERS needs clang (libFuzzer): use tests/fuzz/run")
endif()

function(stipple_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  stipple_target_defaults(${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

foreach(format obj ply stl off)
  stipple_add_fuzzer(fuzz_mesh_${format} mesh_loader_fuzzer.cpp stipple_engine)
  target_compile_definitions(fuzz_mesh_${format} PRIVATE STIPPLE_FUZZ_EXTENSION=".${format}")
endforeach()
stipple_add_fuzzer(fuzz_hierarchy_draco hierarchy_draco_fuzzer.cpp stipple_format)
stipple_add_fuzzer(fuzz_hierarchy_ply hierarchy_ply_fuzzer.cpp stipple_format)
# Issue 13: a tile and tiles/index.json.
stipple_add_fuzzer(fuzz_hierarchy_tiles hierarchy_tiles_fuzzer.cpp stipple_format)
# Read-only use of the server's checks (server/upload_checks.*): the one source the server compiles,
# without the rest of the server library (HTTP, supervisor), which these checks do not call.
stipple_add_fuzzer(fuzz_upload_checks upload_checks_fuzzer.cpp stipple_proto)
target_sources(fuzz_upload_checks PRIVATE ${PROJECT_SOURCE_DIR}/server/upload_checks.cpp)
target_include_directories(fuzz_upload_checks PRIVATE ${PROJECT_SOURCE_DIR}/server)
stipple_add_fuzzer(fuzz_job_options job_options_fuzzer.cpp stipple_proto)
# Scenes (worker/scene/): the glTF reader on bytes, OBJ groups through a file.
stipple_add_fuzzer(fuzz_gltf gltf_fuzzer.cpp stipple_scene)
stipple_add_fuzzer(fuzz_obj_groups obj_groups_fuzzer.cpp stipple_scene)

# The seed corpora, written from the tests' generators (nothing binary is committed).
add_executable(fuzz_seeds make_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE stipple_format stipple_test_support
                                         stipple_draco_test_support)
stipple_target_defaults(fuzz_seeds)

add_custom_target(stipple_fuzzers DEPENDS fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_stl fuzz_mesh_off
                  fuzz_hierarchy_draco fuzz_hierarchy_ply fuzz_upload_checks fuzz_job_options
                  fuzz_gltf fuzz_obj_groups fuzz_hierarchy_tiles fuzz_seeds)
# Issue 11: textures and MTL (tests/fuzz/run SECONDS fuzz_colour).
stipple_add_fuzzer(fuzz_colour colour_fuzzer.cpp stipple_engine)
add_dependencies(stipple_fuzzers fuzz_colour)
