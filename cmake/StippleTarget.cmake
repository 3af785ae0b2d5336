# Common settings for every Stippler target: C++20, warnings, no global flags.

# Sanitizers for every Stippler target, as -fsanitize takes them: e.g. "address,undefined" (the
# build-asan/ stage of scripts/test.sh). Empty: none. Debian's OpenMesh and Draco stay
# uninstrumented, which AddressSanitizer and UBSan allow.
set(STIPPLE_SANITIZE "" CACHE STRING
    "Sanitizers for every Stippler target (-fsanitize=...), e.g. address,undefined; empty: none")

function(stipple_target_defaults target)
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
