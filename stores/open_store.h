#pragma once
// Picks the JobStore implementation named by --store.
#include <cstdint>
#include <filesystem>
#include <functional>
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

// How open_store_waiting() waits for a store that cannot be reached yet.
struct StoreWait {
  int64_t give_up_ms = 60000;       // after this long, give up; < 0: never
  int64_t first_delay_ms = 250;     // pause after the first failed attempt; doubles each time
  int64_t max_delay_ms = 5000;      // the longest pause
  std::string program = "stipple";  // the prefix of the log lines
  // Pauses `ms`; false when the program was asked to stop meanwhile. Default: sleeps, true.
  std::function<bool(int64_t ms)> pause;
};

// open_store(), tried again while the store is Unavailable (a PostgreSQL server not up yet or
// restarting), with a bounded exponential backoff and one line on stderr per failed attempt
// ("<program>: job store not reachable (attempt N; next in T s): <reason>"). Returns null when
// pause() said stop. Once give_up_ms has passed, throws Unavailable "gave up on the job store
// after S s and N attempts: <reason>". Other errors (a bad URL, a newer schema) throw at once.
std::unique_ptr<JobStore> open_store_waiting(const std::string& store,
                                             const std::filesystem::path& data_dir,
                                             const StoreWait& wait);

}  // namespace stipple::queue
