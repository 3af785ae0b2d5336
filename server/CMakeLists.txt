# stipple-server: HTTP only (routes, uploads, limits, auth, problem+json, SSE, worker
# supervision). It never includes a geometry header; it meets the workers in proto/queue.
# Debian's cpp-httplib is a compiled library; its pkg-config flags (OpenSSL, zlib, brotli) must
# match the ones it was built with. GLOBAL: the integration tests use its client too.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
add_library(stipple_server_lib
  api.cpp
  http/byte_ranges.cpp
  http/connection_server.cpp
  http/request_head.cpp
  http/socket_stream.cpp
  job_events.cpp
  routes_events.cpp
  routes_files.cpp
  routes_refine.cpp
  refine_blocks.cpp
  routes_jobs.cpp
  routes_ops.cpp
  upload_bundle.cpp  # multipart `files` packed into a zip (issue 11)
  data_checks.cpp
  job_json.cpp
  problem.cpp
  supervisor.cpp
  upload_checks.cpp
  import_build.cpp  # --import: a `stipple build` folder as a succeeded job (issue 13)
  view_renderer.cpp
)
target_include_directories(stipple_server_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
target_link_libraries(stipple_server_lib PUBLIC stipple_stores stipple_proto Threads::Threads
                      PRIVATE PkgConfig::HTTPLIB PkgConfig::LIBZIP)
stipple_target_defaults(stipple_server_lib)

add_executable(stipple-server main.cpp)
target_compile_definitions(stipple-server PRIVATE STIPPLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(stipple-server PRIVATE stipple_server_lib cpp-httplib)
stipple_target_defaults(stipple-server)
