# The contracts: errors, job options, the hierarchy file format, the queue, the shaders.
# format/ply_header.cpp is here rather than in stipple_format so the engine's mesh loader, which
# links only stipple_proto, reads PLY headers with the same code as the hierarchy reader.
# cli/flags.cpp is the argument parser of the three programs (CLI11, header only);
# format/file_io.cpp the one atomic writer, here so the server (no stipple_format) shares it.
add_library(stipple_proto
  cli/flags.cpp
  errors/problems.cpp
  format/file_io.cpp
  job/job_options.cpp
  format/ply_header.cpp
)
target_include_directories(stipple_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_proto PUBLIC nlohmann_json::nlohmann_json CLI11::CLI11)
stipple_target_defaults(stipple_proto)

# The shared shaders (contract in shaders/README.md), one list for their two hosts: embedded in
# the worker's previews (worker/CMakeLists.txt) and bundled into the web client (web_client/).
set(STIPPLE_SHADER_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/stipple.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/stipple.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/mesh.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/mesh.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/deform.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/deform.frag
  CACHE INTERNAL "the shaders of proto/shaders")

# The hierarchy file format: hierarchy.ply and the Draco files (proto/hierarchy-format.md).
add_library(stipple_format
  format/draco_codec.cpp
  format/hierarchy_common.cpp
  format/hierarchy_draco.cpp
  format/hierarchy_ply.cpp
  format/hierarchy_tiles.cpp
  format/hierarchy_tiles_read.cpp
  format/mesh_draco.cpp
)
target_include_directories(stipple_format PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_format PUBLIC stipple_proto PRIVATE draco::draco stipple_queue)
stipple_target_defaults(stipple_format)

# The contract of the durable job queue (JobStore, records, the attempt rules), the protocol
# between stipple-server and stipple-worker; its implementations are in stores/.
find_package(OpenSSL REQUIRED COMPONENTS Crypto GLOBAL)
add_library(stipple_queue
  queue/content_hash.cpp
  queue/job_rules.cpp
)
target_include_directories(stipple_queue PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_queue PUBLIC stipple_proto PRIVATE OpenSSL::Crypto)
stipple_target_defaults(stipple_queue)
