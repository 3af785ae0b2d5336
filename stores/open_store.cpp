#include "open_store.h"

#include "errors/errors.h"
#include "postgresql/pg_store.h"
#include "sqlite/sqlite_store.h"

namespace stipple::queue {

bool is_postgresql_url(const std::string& store) {
  return store.starts_with("postgresql://") || store.starts_with("postgres://");
}

std::unique_ptr<JobStore> open_store(const std::string& store,
                                     const std::filesystem::path& data_dir) {
  if (store.empty() || store == "sqlite") return std::make_unique<SqliteStore>(data_dir);
  if (is_postgresql_url(store)) return std::make_unique<PgStore>(store, data_dir);
  throw InvalidInput("--store must be sqlite or a postgresql:// URL");
}

}  // namespace stipple::queue
