#pragma once
// The job queue on PostgreSQL (--store postgresql://...), for many API servers and workers on
// many hosts. Each call is one statement or one short transaction:
//   claim()     UPDATE ... WHERE id = (SELECT id ... WHERE status='queued' ORDER BY seq LIMIT 1
//               FOR UPDATE SKIP LOCKED) RETURNING ...
//   heartbeat() UPDATE ... WHERE id=$1 AND attempts=$2 AND status='running'
//   complete(), fail() fenced the same way, under the job row's lock (SELECT ... FOR UPDATE).
// The schema is versioned (schema_migrations) and migrated at open under an advisory lock.
// Uploads and results live in the database (pg_files.h: chunked, streamed), so hosts share
// nothing but the URL; the data directory holds this host's bounded cache of them, in the SQLite
// store's layout (common/data_dir.h), and the running attempts' output. A job's result files and
// its `succeeded` state commit in one transaction. Each object is safe to share between the
// threads of one process; file transfers use a second connection, so a long upload or download
// does not hold up the short statements.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "common/data_dir.h"
#include "postgresql/pg_files.h"
#include "queue/job_store.h"

#include "postgresql/pg_conn.h"

namespace stipple::queue {

struct PgStoreParams {
  RetryPolicy retry;
  // Clock in Unix milliseconds; tests replace it to expire leases without sleeping.
  std::function<int64_t()> now_ms;
  // Bound of this host's cache of uploads and results under the data directory (2 GiB).
  uint64_t cache_bytes = uint64_t(2) << 30;
};

class PgStore final : public FileLayoutStore {
 public:
  // Connects to `url` (libpq syntax), applies pending migrations, creates data_dir. Throws
  // Internal when the server cannot be reached or the schema is newer than this program.
  PgStore(const std::string& url, const std::filesystem::path& data_dir, PgStoreParams params = {});
  ~PgStore() override;
  PgStore(const PgStore&) = delete;
  PgStore& operator=(const PgStore&) = delete;

#include "common/queue_operations.inc"  // submit() ... counts(), check_writable()
  std::vector<WorkerSeen> seen_workers(int64_t within_ms) override;

  // Local copies of the database's files, fetched into the cache on first use.
  std::filesystem::path input_path(const JobRecord& job) const override;
  std::filesystem::path result_dir(const std::string& id) const override;
  std::filesystem::path result_file(const std::string& id, const std::string& name) const override;

  // LISTEN/NOTIFY on a connection of their own each (pg_store_files.cpp).
  JobChanges wait_job_changes(int64_t timeout_ms) override;
  bool wait_for_queued(int64_t timeout_ms) override;
  bool announces_all_processes() const override { return true; }

 private:
  int64_t now() const { return now_ms(params_.now_ms); }
  // Ends attempt `attempt` of a job whose row this transaction has locked (judge_attempt_end).
  void end_attempt_locked(const std::string& id, int attempts, int failures, AttemptEnd end,
                          const std::string& problem_json);
  // Interrupts running jobs matching `where` ($1 bound to `arg`); their (id, attempt).
  std::vector<std::pair<std::string, int>> interrupt_running(const std::string& where,
                                                             const std::string& arg);
  // The job an idempotency key or content key names (inside submit's transaction).
  std::optional<JobRecord> existing_job(const NewJob& nj);
  // Copies the database's file `name` of job `id` to `dest` unless it is there; false when the
  // database has no such file.
  bool cached_copy(const std::string& id, const std::string& name,
                   const std::filesystem::path& dest) const;
  // Streams a staged upload into the database under the job's id (its own transaction).
  void store_upload(const JobRecord& job, const std::filesystem::path& staged);

  PgStoreParams params_;
  std::mutex mu_;  // one connection per store; a transaction is per connection
  std::unique_ptr<pg::Connection> db_;
  std::unique_ptr<pg::ConnectionPool> readers_;  // get(), list(), counts(): no lock of ours
  mutable std::mutex bulk_mu_;  // the file-transfer connection (uploads, downloads, complete)
  std::unique_ptr<pg::Connection> bulk_;
  mutable pg::FileCache cache_;
  std::string url_;  // for the listener connections, opened on first wait
  std::mutex jobs_listen_mu_, queue_listen_mu_;
  std::unique_ptr<pg::Connection> jobs_listener_, queue_listener_;
};

}  // namespace stipple::queue
