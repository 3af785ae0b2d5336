// The free functions of job_record.h and job_store.h: the rules every store applies alike.
#include <nlohmann/json.hpp>

#include "errors/errors.h"
#include "errors/problems.h"
#include "queue/job_record.h"
#include "queue/job_store.h"

namespace stipple::queue {

std::string_view to_string(JobStatus s) {
  switch (s) {
    case JobStatus::Queued:
      return "queued";
    case JobStatus::Running:
      return "running";
    case JobStatus::Succeeded:
      return "succeeded";
    case JobStatus::Failed:
      return "failed";
    case JobStatus::Canceled:
      return "canceled";
  }
  return "unknown";
}

JobStatus job_status_from_string(std::string_view s) {
  if (s == "queued") return JobStatus::Queued;
  if (s == "running") return JobStatus::Running;
  if (s == "succeeded") return JobStatus::Succeeded;
  if (s == "failed") return JobStatus::Failed;
  if (s == "canceled") return JobStatus::Canceled;
  throw Internal("job store: unknown job status '" + std::string(s) + "'");
}

AttemptVerdict judge_attempt_end(const RetryPolicy& policy, int attempts, int failures,
                                 AttemptEnd end, const std::string& problem_json) {
  AttemptVerdict v;
  v.failures = failures;
  v.problem_json = problem_json;
  switch (end) {
    case AttemptEnd::Failed:
      return v;
    case AttemptEnd::Crashed:
      v.failures = failures + 1;
      v.requeue = v.failures < policy.max_failures;
      return v;
    case AttemptEnd::Interrupted: {
      // The attempt that just ended is one of the interruptions.
      int interruptions = attempts - failures;
      v.requeue = interruptions < policy.max_interruptions;
      if (!v.requeue) {
        v.problem_json = job_problem_json(
            problems::kAttemptsExhausted,
            "the job was interrupted " + std::to_string(interruptions) +
                " times (its worker or server stopped, or the disk refused writes); giving up");
      }
      return v;
    }
  }
  return v;
}

}  // namespace stipple::queue
