# The contracts: errors, job options, the hierarchy file format, the queue, the shaders.
add_library(stipple_proto
  job/job_options.cpp
)
target_include_directories(stipple_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_proto PUBLIC nlohmann_json::nlohmann_json)
stipple_target_defaults(stipple_proto)
