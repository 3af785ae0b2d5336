#pragma once
// The job queue on one SQLite database in the data directory (WAL, BEGIN IMMEDIATE for every
// write transaction, synchronous=FULL for state changes, NORMAL for progress heartbeats;
// versioned schema migrations, PRAGMA user_version, applied at open).
// Several processes (the server, its workers, workers started on their own) open the same
// directory; each JobStore object is safe to share between the threads of one process.
//
// Layout under data_dir:
//   stipple.db             the jobs and idempotency keys
//   tmp/                   uploads being received
//   jobs/<id>/input.<fmt>  the upload, renamed into place
//   jobs/<id>/attempt-<n>/ output of attempt n while it runs
//   jobs/<id>/result/      the published output of the successful attempt
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "common/change_hub.h"
#include "common/data_dir.h"
#include "queue/job_store.h"
#include "sqlite/sqlite_db.h"

namespace stipple::queue {

struct SqliteStoreParams {
  // Charged crashes and uncharged interruptions a job survives (job_store.h, AttemptEnd).
  RetryPolicy retry;
  // How long a writer waits for another process's write transaction before giving up.
  int busy_timeout_ms = 10000;
  // Clock in Unix milliseconds; tests replace it to expire leases without sleeping.
  std::function<int64_t()> now_ms;
};

class SqliteStore final : public FileLayoutStore {
 public:
  // Creates data_dir and the schema if missing. Throws Internal when the database cannot be
  // opened or migrated.
  explicit SqliteStore(const std::filesystem::path& data_dir, SqliteStoreParams params = {});
  ~SqliteStore() override;
  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;

#include "common/queue_operations.inc"  // submit() ... counts(), check_writable()
  JobChanges wait_job_changes(int64_t timeout_ms) override { return hub_.wait_jobs(timeout_ms); }
  bool wait_for_queued(int64_t timeout_ms) override { return hub_.wait_queued(timeout_ms); }
  bool announces_all_processes() const override { return false; }
  std::vector<WorkerSeen> seen_workers(int64_t) override { return {}; }

 private:
  int64_t now() const { return now_ms(params_.now_ms); }
  using Arg = std::variant<int64_t, std::string>;
  // Requeues (or fails) running jobs whose lease expired; returns their (id, attempt).
  std::vector<std::pair<std::string, int>> requeue_expired_locked();
  // Interrupts the running jobs matching `where` (one '?' bound to `arg`); their (id, attempt).
  std::vector<std::pair<std::string, int>> end_running_locked(const char* where, const Arg& arg);
  // Ends the running attempt of a job as judge_attempt_end says: queued again or failed.
  void end_attempt_locked(const std::string& id, AttemptEnd end, const std::string& problem_json,
                          int64_t now_ms);
  // True when `attempt` still holds the running job (the fence of every worker write).
  bool holds_locked(const std::string& id, int attempt);

  std::filesystem::path dir_;
  SqliteStoreParams params_;
  std::mutex mu_;  // one connection per store; SQLite transactions are per connection
  sqlite3* db_ = nullptr;
  std::unique_ptr<sqlite::ReaderPool> readers_;  // get(), list(), counts(): no lock of ours
  ChangeHub hub_;  // this process's writes, announced (JobStore::wait_job_changes)
};

}  // namespace stipple::queue
