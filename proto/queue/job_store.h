#pragma once
// The durable job queue: one interface, implemented on SQLite and PostgreSQL (stores/).
// Interface history: fail() takes an AttemptEnd (was bool retry); check_writable() added;
// JobRecord::failures added (attempts charged to the job, apart from interruptions).
// Issue 12: result_file(), the change announcements (wait_job_changes, wait_for_queued,
// announces_all_processes) and seen_workers() added. It is shaped
// so a PostgreSQL backend maps each call onto one statement or one short transaction:
//   claim()     -> UPDATE jobs SET status='running', attempts=attempts+1, ... WHERE id =
//                  (SELECT id FROM jobs WHERE status='queued' ORDER BY seq LIMIT 1
//                   FOR UPDATE SKIP LOCKED) RETURNING *
//   heartbeat() -> UPDATE ... WHERE id=$1 AND attempts=$2 AND status='running'
//   complete()/fail() likewise fenced on (id, attempt).
// Uploads and results are files under the data directory; the store owns their layout. A store
// whose files live in its database (PostgreSQL) keeps the data directory as a local cache: the
// path methods below fetch a file into it on first use.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "queue/job_record.h"

namespace stipple::queue {

struct NewJob {
  std::string input_format;            // "obj", "ply", "stl", "off"
  std::string options_json;            // validated options
  std::string content_key;             // same key + succeeded/pending job -> that job again
  std::string idempotency_key;         // optional; same key -> the same job again
  std::filesystem::path staged_input;  // a file under tmp_dir(); moved into place or removed
};

struct SubmitResult {
  JobRecord job;
  bool created = false;  // false: an existing job was returned (idempotency key or content key)
};

struct QueueCounts {
  int64_t by_status[5] = {0, 0, 0, 0, 0};  // indexed by JobStatus
  double succeeded_seconds_sum = 0.0;      // sum of (finished - started) of succeeded jobs
  int64_t succeeded_count = 0;
};

enum class RemoveOutcome { NotFound, Canceled, Deleted };

// A worker as the store last heard from it (a claim or a heartbeat).
struct WorkerSeen {
  std::string id;      // its --id (host and pid by default)
  std::string job_id;  // the job it held then ("" : it found none)
  int64_t age_ms = 0;  // since then
};

// Jobs announced as changed (created, claimed, progressed, ended, deleted).
struct JobChanges {
  bool everything = false;       // announcements may have been missed: look at every job
  std::vector<std::string> ids;  // the jobs that changed since the last wait (no order)
};

// How an attempt ended without a result, and so whether it is charged to the job. Only the job's
// own faults use up its attempts; the machinery's (a worker or server killed, a lease lost, a
// full or read-only disk) are retried under a separate bound, so infrastructure crashes cannot
// fail a good job.
enum class AttemptEnd {
  Failed,       // the job's deterministic fault (bad input, a limit, our bug): failed at once
  Crashed,      // its child process crashed: queued again, charged; failed after max_failures
  Interrupted,  // not the job's fault: queued again, not charged; failed after max_interruptions
};

// The bounds every store applies (see AttemptEnd).
struct RetryPolicy {
  int max_failures = 3;        // charged attempts (crashes) before the job fails
  int max_interruptions = 10;  // uncharged interruptions before the job fails
};

// The state a running job moves to when an attempt ends without a result: `requeue`, or failed
// with `problem_json`. `attempts` and `failures` are the job's counters before this end.
struct AttemptVerdict {
  bool requeue = false;
  int failures = 0;          // the job's new failures count
  std::string problem_json;  // error_json to store (the given problem, or why it gave up)
};
AttemptVerdict judge_attempt_end(const RetryPolicy& policy, int attempts, int failures,
                                 AttemptEnd end, const std::string& problem_json);

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Layout of the files under the data directory.
  virtual std::filesystem::path tmp_dir() const = 0;  // for staging uploads (same file system)
  virtual std::filesystem::path input_path(const JobRecord& job) const = 0;
  virtual std::filesystem::path result_dir(const std::string& id) const = 0;
  // result_dir(id) / name, fetching only that file when the store caches (a missing name gives
  // a path where no file exists).
  virtual std::filesystem::path result_file(const std::string& id,
                                            const std::string& name) const = 0;
  // Where attempt `attempt` of a job writes its output before complete() publishes it.
  virtual std::filesystem::path staging_dir(const std::string& id, int attempt) const = 0;

  // Creates a queued job with a fresh random id, unless the idempotency key or the content key
  // (of a queued, running or succeeded job) names an existing one, which is returned instead.
  virtual SubmitResult submit(const NewJob& job) = 0;
  virtual std::optional<JobRecord> get(const std::string& id) = 0;
  // Newest first; `after_id` (optional) is the last id of the previous page.
  virtual std::vector<JobRecord> list(int limit, const std::string& after_id) = 0;

  // Takes the oldest queued job for `worker_id` with a lease of `lease_ms`, after requeueing (or
  // failing, after max_attempts) the running jobs whose lease expired. nullopt: nothing queued.
  virtual std::optional<JobRecord> claim(const std::string& worker_id, int64_t lease_ms) = 0;
  // Extends the lease and records progress. False when the attempt lost its job (canceled,
  // requeued after lease expiry, or claimed again): the worker must stop and discard its output.
  virtual bool heartbeat(const std::string& id, int attempt, int64_t lease_ms,
                         const std::string& stage, double fraction) = 0;
  // Publishes staging_dir(id, attempt) as result_dir(id) and marks the job succeeded, fenced on
  // (id, attempt). False (nothing published) when the attempt no longer holds the job.
  virtual bool complete(const std::string& id, int attempt, const std::string& result_json) = 0;
  // Ends the attempt with a problem, judged by judge_attempt_end (queued again or failed).
  // Removes every attempt-<n> folder of the job. Fenced like complete().
  virtual bool fail(const std::string& id, int attempt, const std::string& problem_json,
                    AttemptEnd end) = 0;
  // Gives back the job of this attempt without blaming it (worker shutting down): an
  // AttemptEnd::Interrupted. Fenced like complete().
  virtual bool release(const std::string& id, int attempt) = 0;
  // A worker is known dead: its running jobs are queued again at once (Interrupted). Returns how
  // many jobs were touched.
  virtual int release_worker(const std::string& worker_id) = 0;
  // Requeues (Interrupted) running jobs whose lease expired. Returns how many.
  virtual int requeue_expired() = 0;

  // Proves the store can take a write now: a durable write to its database and a small file
  // written and synced in tmp_dir(). Throws Internal naming what failed (read-only database or
  // folder, full disk, I/O error). /healthz and an idle worker call it.
  virtual void check_writable() = 0;

  // Queued or running: canceled (a running worker notices at its next heartbeat).
  // Finished: the job, its idempotency keys and its files are deleted.
  virtual RemoveOutcome cancel_or_delete(const std::string& id) = 0;

  virtual QueueCounts counts() = 0;
  // The workers heard from in the last `within_ms`, from every host (PostgreSQL); a store whose
  // workers are one host's children (SQLite) returns none (the server's supervisor knows them).
  virtual std::vector<WorkerSeen> seen_workers(int64_t within_ms) = 0;

  // Change announcements, so nobody polls the store to notice a change: PostgreSQL's
  // LISTEN/NOTIFY (from any process on the database), the SQLite store's own writes in this
  // process. Each waits up to `timeout_ms`; one thread per store calls each (the server's SSE
  // notifier, an idle worker). A caller still looks at the store now and then as a fallback:
  // SQLite announces nothing from other processes, and a lease that runs out is noticed by the
  // next claim().
  virtual JobChanges wait_job_changes(int64_t timeout_ms) = 0;
  // True when a job may have become claimable (queued) since the last call, false on timeout.
  virtual bool wait_for_queued(int64_t timeout_ms) = 0;
  // True when the store's announcements reach across processes and hosts (PostgreSQL).
  virtual bool announces_all_processes() const = 0;
};

}  // namespace stipple::queue
