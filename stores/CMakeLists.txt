# The JobStore implementations side by side (proto/queue/job_store.h is the contract): SQLite,
# the embedded default, and PostgreSQL for many servers and workers; open_store() picks one from
# --store. common/ holds what both share (the data-folder layout, probes, orphan checks).
add_library(stipple_stores
  common/change_hub.cpp
  common/data_dir.cpp
  open_store.cpp
  postgresql/pg_conn.cpp
  postgresql/pg_files.cpp
  postgresql/pg_store.cpp
  postgresql/pg_store_files.cpp
  sqlite/sqlite_db.cpp
  sqlite/sqlite_store.cpp
)
target_include_directories(stipple_stores PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_stores PUBLIC stipple_queue
                      PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL nlohmann_json::nlohmann_json)
stipple_target_defaults(stipple_stores)
