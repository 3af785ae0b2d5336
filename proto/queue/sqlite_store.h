#pragma once
// The job queue on one SQLite database in the data directory (WAL, BEGIN IMMEDIATE for every
// write transaction, synchronous=FULL for state changes, NORMAL for progress heartbeats).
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

#include "queue/job_store.h"

struct sqlite3;

namespace stipple::queue {

struct SqliteStoreParams {
  // A job whose lease expired this many times (or whose worker died this many times) fails.
  int max_attempts = 3;
  // How long a writer waits for another process's write transaction before giving up.
  int busy_timeout_ms = 10000;
  // Clock in Unix milliseconds; tests replace it to expire leases without sleeping.
  std::function<int64_t()> now_ms;
};

class SqliteStore final : public JobStore {
 public:
  // Creates data_dir and the schema if missing. Throws Internal when the database cannot be
  // opened or migrated.
  explicit SqliteStore(const std::filesystem::path& data_dir, SqliteStoreParams params = {});
  ~SqliteStore() override;
  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;

  std::filesystem::path tmp_dir() const override;
  std::filesystem::path input_path(const JobRecord& job) const override;
  std::filesystem::path result_dir(const std::string& id) const override;
  std::filesystem::path staging_dir(const std::string& id, int attempt) const override;

  SubmitResult submit(const NewJob& nj) override;
  std::optional<JobRecord> get(const std::string& id) override;
  std::vector<JobRecord> list(int limit, const std::string& after_id) override;
  std::optional<JobRecord> claim(const std::string& worker_id, int64_t lease_ms) override;
  bool heartbeat(const std::string& id, int attempt, int64_t lease_ms, const std::string& stage,
                 double fraction) override;
  bool complete(const std::string& id, int attempt, const std::string& result_json) override;
  bool fail(const std::string& id, int attempt, const std::string& problem_json,
            bool retry) override;
  bool release(const std::string& id, int attempt) override;
  int release_worker(const std::string& worker_id) override;
  int requeue_expired() override;
  RemoveOutcome cancel_or_delete(const std::string& id) override;
  QueueCounts counts() override;

 private:
  int64_t now() const;
  int requeue_expired_locked();
  // A running job whose worker is gone: queued again, or failed after its last attempt.
  void requeue_or_fail_locked(const std::string& id, int attempts, int64_t now_ms, const char* why);

  std::filesystem::path dir_;
  SqliteStoreParams params_;
  std::mutex mu_;  // one connection per store; SQLite transactions are per connection
  sqlite3* db_ = nullptr;
};

}  // namespace stipple::queue
