#pragma once
// Starts and supervises N stipple-worker processes. A worker that dies is started again (after a
// short back-off when it keeps dying), and the job it held is queued again at once through
// JobStore::release_worker, instead of waiting for its lease to expire.
#include <sys/types.h>

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "queue/job_store.h"

namespace stipple::server {

struct SupervisorParams {
  std::filesystem::path worker_binary;  // stipple-worker
  std::filesystem::path data_dir;
  int workers = 1;
  // Passed to every worker after --data and --id (lease, heartbeat, limits, threads...).
  std::vector<std::string> worker_args;
};

struct WorkerInfo {
  std::string id;
  pid_t pid = 0;  // 0 while waiting to be restarted
  int64_t restarts = 0;
};

class WorkerSupervisor {
 public:
  WorkerSupervisor(SupervisorParams params, queue::JobStore& store);
  ~WorkerSupervisor();  // stop()
  void start();
  // SIGTERM to every worker (each gives its job back), SIGKILL after `grace_ms`, then joins.
  void stop(int grace_ms = 10000);
  std::vector<WorkerInfo> workers() const;
  int64_t restarts() const;

 private:
  struct Slot {
    WorkerInfo info;
    int64_t started_ms = 0;
    int64_t respawn_at_ms = 0;
  };
  void run();
  void spawn(Slot& slot);

  SupervisorParams params_;
  queue::JobStore& store_;
  std::string prefix_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<Slot> slots_;
  int64_t generation_ = 0;
  int64_t restarts_ = 0;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace stipple::server
