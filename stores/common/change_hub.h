#pragma once
// Change announcements inside one process (the SQLite store's JobStore::wait_job_changes and
// wait_for_queued): writers call changed(), one waiter per kind takes what accumulated.
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <set>
#include <string>

#include "queue/job_store.h"

namespace stipple::queue {

class ChangeHub {
 public:
  // Job `id` changed; `queued`: it may be claimable now.
  void changed(const std::string& id, bool queued);
  // The ids changed since the last call, waiting up to timeout_ms for the first.
  JobChanges wait_jobs(int64_t timeout_ms);
  // True when a job was queued since the last call, waiting up to timeout_ms for one.
  bool wait_queued(int64_t timeout_ms);

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::set<std::string> pending_;
  bool queued_ = false;
};

}  // namespace stipple::queue
