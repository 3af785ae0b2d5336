#include "open_store.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "errors/errors.h"
#include "postgresql/pg_store.h"
#include "sqlite/sqlite_store.h"

namespace stipple::queue {
namespace {

// Milliseconds as seconds, three digits at most ("0.25", "1.2", "60").
std::string seconds_text(int64_t ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", double(ms) / 1000.0);
  return buf;
}

void pause_ms(int64_t ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

}  // namespace

bool is_postgresql_url(const std::string& store) {
  return store.starts_with("postgresql://") || store.starts_with("postgres://");
}

std::unique_ptr<JobStore> open_store(const std::string& store,
                                     const std::filesystem::path& data_dir) {
  if (store.empty() || store == "sqlite") return std::make_unique<SqliteStore>(data_dir);
  if (is_postgresql_url(store)) return std::make_unique<PgStore>(store, data_dir);
  throw InvalidInput("--store must be sqlite or a postgresql:// URL");
}

std::unique_ptr<JobStore> open_store_waiting(const std::string& store,
                                             const std::filesystem::path& data_dir,
                                             const StoreWait& wait) {
  const auto start = std::chrono::steady_clock::now();
  int64_t delay = std::max<int64_t>(1, wait.first_delay_ms);
  for (int attempt = 1;; ++attempt) {
    int64_t pause = delay;
    try {
      return open_store(store, data_dir);
    } catch (const Unavailable& e) {
      const int64_t waited = std::chrono::duration_cast<std::chrono::milliseconds>(
                                 std::chrono::steady_clock::now() - start)
                                 .count();
      if (wait.give_up_ms >= 0 && waited >= wait.give_up_ms) {
        throw Unavailable("gave up on the job store after " + seconds_text(waited) + " s and " +
                          std::to_string(attempt) + " attempts: " + e.what());
      }
      if (wait.give_up_ms >= 0) pause = std::min(pause, wait.give_up_ms - waited);
      std::fprintf(stderr, "%s: job store not reachable (attempt %d; next in %s s): %s\n",
                   wait.program.c_str(), attempt, seconds_text(pause).c_str(), e.what());
    }
    if (wait.pause ? !wait.pause(pause) : (pause_ms(pause), false)) return nullptr;
    delay = std::min(delay * 2, std::max<int64_t>(1, wait.max_delay_ms));
  }
}

}  // namespace stipple::queue
