#pragma once
// The stipple-worker loop: claim a job from the queue with a lease, run it in a child process
// under limits (job_runner.h), heartbeat and report progress while it runs, and complete it
// fenced on (job, attempt). It speaks to the server only through the job table.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "queue/job_store.h"
#include "service/job_runner.h"

namespace stipple::worker {

struct WorkerParams {
  std::filesystem::path data_dir;
  std::string id;            // unique per worker process; default host-pid
  int64_t lease_ms = 30000;  // a job whose worker is silent this long is queued again
  int64_t heartbeat_ms = 0;  // 0: lease_ms / 3
  int64_t poll_ms = 250;     // how often an idle worker looks for work (10x with announcements)
  JobLimits limits;
  int threads = 0;              // engine threads for jobs that ask for 0 (all cores)
  bool exit_when_idle = false;  // stop once the queue is empty (batch use, tests)
};

// What a worker does with one claimed job. An internal fault while the store or the job folder
// refuses writes (full disk, read-only, I/O error) is an interruption, retried without charging
// the job; a crashed child is charged (queue::AttemptEnd). `run` performs the job in the child; the
// default (used by stipple-worker) is the pipeline (make_pipeline_job). Returns the outcome.
RunOutcome process_job(queue::JobStore& store, const queue::JobRecord& job,
                       const WorkerParams& params, const std::atomic<bool>* stop);

// The pipeline as a child job: input file -> output directory, progress to the parent.
ChildJob make_pipeline_job(const std::filesystem::path& input, const std::filesystem::path& out,
                           const nlohmann::json& options, int default_threads);

// The result JSON of a finished output directory: {"points","levels","seconds","files":{name:
// {"size","sha256"}}}. Throws Internal when a file cannot be read.
nlohmann::json describe_result(const std::filesystem::path& dir, const nlohmann::json& child,
                               double seconds);

// Claims and processes jobs until `stop` is set (or the queue is empty with exit_when_idle).
// Returns the number of jobs processed.
int run_worker(queue::JobStore& store, const WorkerParams& params, const std::atomic<bool>& stop);

}  // namespace stipple::worker
