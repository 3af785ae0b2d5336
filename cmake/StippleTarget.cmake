# Common settings for every Stippler target: C++20, warnings, no global flags.

# Sanitizers for every Stippler target, as -fsanitize takes them: e.g. "address,undefined" (the
# build-asan/ stage of scripts/test.sh). Empty: none. Debian's OpenMesh and Draco stay
# uninstrumented, which AddressSanitizer and UBSan allow.
set(STIPPLE_SANITIZE "" CACHE STRING
    "Sanitizers for every Stippler target (-fsanitize=...), e.g. address,undefined; empty: none")

# Unity builds (CMAKE_UNITY_BUILD, the sanitizer build of scripts/test.sh) put a target's sources
# into one translation unit, where helpers of the same name in anonymous namespaces collide: these
# sources, relative to the project, are compiled alone. A new collision (an error "redefinition of"
# in build-asan/) is fixed by adding the second file here.
set(STIPPLE_UNITY_ALONE
    stores/sqlite/sqlite_store.cpp          # kMigrations, remove_quietly (as pg_store.cpp)
    server/http/request_head.cpp            # trim (as byte_ranges.cpp)
    worker/hierarchy/spacing.cpp            # kChunk (as polish.cpp) ...
    worker/hierarchy/token_relaxation.cpp
    worker/hierarchy/coverage.cpp
    worker/hierarchy/point_radii.cpp
    worker/hierarchy/point_mapping.cpp
    worker/hierarchy/centroidal.cpp         # kChunk, kFixedBit (as polish.cpp)
    worker/hierarchy/visibility.cpp         # vec, find, triangle_area: generic helper names
    worker/hierarchy/patch_fusion.cpp       # kChunk (as polish.cpp), each_chunk
    worker/hierarchy/patch_fusion_rounds.cpp  # span_with, load, clear, ball: generic names
    worker/hierarchy/spatial_hash.cpp       # chunks, kBuildChunk
    worker/mesh/subdivision.cpp             # kChunk (as polish.cpp), NoInit, Flat
    worker/scene/scene_glb.cpp              # kFloat, kUshort, kUint (as gltf_reader.cpp)
    worker/scene/tiny_gltf_impl.cpp         # TINYGLTF_IMPLEMENTATION: must be its own unit
    tests/support/colour_assets.cpp)        # put_u32, write_bytes (as gltf_writer.cpp)

function(stipple_target_defaults target)
  if(CMAKE_UNITY_BUILD)
    get_target_property(sources ${target} SOURCES)
    foreach(s IN LISTS sources)
      cmake_path(ABSOLUTE_PATH s OUTPUT_VARIABLE abs)
      cmake_path(RELATIVE_PATH abs BASE_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE rel)
      if(rel IN_LIST STIPPLE_UNITY_ALONE)
        set_source_files_properties(${s} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
      endif()
    endforeach()
  endif()
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  if(STIPPLE_SANITIZE)
    # Any finding stops the program (a test fails rather than logging on); frame pointers give
    # whole stacks in the reports.
    target_compile_options(${target} PRIVATE -fsanitize=${STIPPLE_SANITIZE}
                           -fno-sanitize-recover=all -fno-omit-frame-pointer)
    # PUBLIC: a library's sanitizer runtime must be linked into every program that uses it.
    target_link_options(${target} PUBLIC -fsanitize=${STIPPLE_SANITIZE})
  endif()
endfunction()
