#pragma once
// Runs one job in a forked child process under limits: memory (RLIMIT_AS), CPU time
// (RLIMIT_CPU) and wall-clock time (the parent kills the child). The child reports progress and
// its result as JSON lines on a pipe; the parent turns them into heartbeats. A crash, a limit or
// a hang of the engine can therefore never take the worker, its lease or the queue down.
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace stipple::worker {

struct JobLimits {
  int64_t memory_mb = 8192;    // address space of the child
  int64_t cpu_seconds = 7200;  // CPU time of the child, all threads together
  int64_t wall_seconds = 3600;
};

enum class RunOutcome {
  Succeeded,
  InputFault,     // the job threw InvalidInput or Unsupported: fail, do not retry
  InternalFault,  // the job threw Internal or another exception: fail, do not retry
  LimitExceeded,  // memory, CPU or wall-clock limit: fail, do not retry
  Crashed,        // killed by a signal we did not send: retry
  Stopped,        // heartbeat said stop (canceled, lease lost) or the worker is shutting down
};

struct RunReport {
  RunOutcome outcome = RunOutcome::InternalFault;
  std::string message;       // one line: the error, the limit, or the signal
  bool unsupported = false;  // InputFault because of Unsupported (HTTP 415) rather than invalid
  nlohmann::json result;     // what the job function returned, when it succeeded
};

// Progress inside the child; cheap to call often (the child throttles what it sends).
using ChildProgress = std::function<void(std::string_view stage, double fraction)>;
// The work done in the child. Returns the result to hand back; throws the typed errors.
using ChildJob = std::function<nlohmann::json(const ChildProgress&)>;
// Called in the parent at least every heartbeat_ms with the latest progress; false = stop now.
using Heartbeat = std::function<bool(const std::string& stage, double fraction)>;

struct RunParams {
  JobLimits limits;
  int64_t heartbeat_ms = 10000;
  const std::atomic<bool>* stop = nullptr;  // set by the worker's SIGTERM handler
};

// Forks, runs `job` in the child under the limits, and supervises it until it ends.
RunReport run_in_child(const ChildJob& job, const RunParams& params, const Heartbeat& heartbeat);

}  // namespace stipple::worker
