#pragma once
// Picks the JobStore implementation named by --store.
#include <filesystem>
#include <memory>
#include <string>

#include "queue/job_store.h"

namespace stipple::queue {

// `store` empty or "sqlite": the SQLite store in data_dir (stipple.db). "postgresql://..." or
// "postgres://..." (libpq URL): the PostgreSQL store, files in data_dir. Throws InvalidInput on
// another scheme, Internal when the store cannot be opened.
std::unique_ptr<JobStore> open_store(const std::string& store,
                                     const std::filesystem::path& data_dir);

// True when `store` names a PostgreSQL database.
bool is_postgresql_url(const std::string& store);

}  // namespace stipple::queue
