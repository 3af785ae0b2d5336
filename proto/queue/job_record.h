#pragma once
// A job as the queue stores it. The job table is the protocol between the server (which creates,
// reads, cancels and deletes jobs) and the workers (which claim, heartbeat and complete them).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace stipple::queue {

enum class JobStatus { Queued, Running, Succeeded, Failed, Canceled };

// "queued", "running", "succeeded", "failed", "canceled".
std::string_view to_string(JobStatus s);
// Throws Internal on an unknown name (the database is ours; a bad value is our fault).
JobStatus job_status_from_string(std::string_view s);
// Succeeded, failed and canceled jobs never change again (except by deletion).
inline bool is_terminal(JobStatus s) {
  return s == JobStatus::Succeeded || s == JobStatus::Failed || s == JobStatus::Canceled;
}

struct JobRecord {
  std::string id;  // 32 lowercase hex digits from /dev/urandom
  JobStatus status = JobStatus::Queued;
  std::string input_format;  // "obj", "ply", "stl" or "off": the extension of the stored input
  std::string options_json;  // validated JobOptions as JSON
  std::string content_key;   // hash of input bytes + options that change the output
  std::string stage;         // progress: current stage ("queued", "load", ... "done")
  double fraction = 0.0;     // progress: fraction of that stage in [0, 1]
  int64_t created_ms = 0;    // Unix milliseconds; 0 = not yet
  int64_t started_ms = 0;    // start of the current (or last) attempt
  int64_t finished_ms = 0;
  int attempts = 0;       // number of claims so far; the fence of every worker write
  int failures = 0;       // attempts charged to the job (its child crashed); see AttemptEnd
  std::string worker_id;  // the worker holding the lease while running
  int64_t lease_expires_ms = 0;
  std::string result_json;  // when succeeded: {"points","levels","files":{name:{size,sha256}}}
  std::string error_json;   // when failed: an RFC 9457 problem plus "fault": "input" | "internal"
  int64_t version = 0;      // increases on every change; the server's change detector for SSE
};

}  // namespace stipple::queue
