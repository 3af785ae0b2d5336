# The contracts: errors, job options, the hierarchy file format, the queue, the shaders.
add_library(stipple_proto
  job/job_options.cpp
)
target_include_directories(stipple_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_proto PUBLIC nlohmann_json::nlohmann_json)
stipple_target_defaults(stipple_proto)

# The hierarchy file format: hierarchy.ply and the Draco files (proto/hierarchy-format.md).
add_library(stipple_format
  format/hierarchy_common.cpp
  format/hierarchy_draco.cpp
  format/hierarchy_ply.cpp
)
target_include_directories(stipple_format PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_format PUBLIC stipple_proto PRIVATE draco::draco)
stipple_target_defaults(stipple_format)

# The durable job queue (SQLite); the protocol between stipple-server and stipple-worker.
find_package(OpenSSL REQUIRED COMPONENTS Crypto GLOBAL)
add_library(stipple_queue
  queue/content_hash.cpp
  queue/data_dir.cpp
  queue/job_rules.cpp
  queue/sqlite_db.cpp
  queue/sqlite_store.cpp
)
target_include_directories(stipple_queue PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_queue PUBLIC stipple_proto PRIVATE SQLite::SQLite3 OpenSSL::Crypto)
stipple_target_defaults(stipple_queue)
