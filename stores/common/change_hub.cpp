#include "common/change_hub.h"

#include <chrono>

namespace stipple::queue {

void ChangeHub::changed(const std::string& id, bool queued) {
  {
    std::lock_guard lock(mu_);
    pending_.insert(id);
    queued_ = queued_ || queued;
  }
  cv_.notify_all();
}

JobChanges ChangeHub::wait_jobs(int64_t timeout_ms) {
  std::unique_lock lock(mu_);
  cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return !pending_.empty(); });
  JobChanges out;
  out.ids.assign(pending_.begin(), pending_.end());
  pending_.clear();
  return out;
}

bool ChangeHub::wait_queued(int64_t timeout_ms) {
  std::unique_lock lock(mu_);
  bool got = cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return queued_; });
  queued_ = false;
  return got;
}

}  // namespace stipple::queue
