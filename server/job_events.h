#pragma once
// Job changes for the SSE streams: ONE thread waits for the store's change announcements
// (JobStore::wait_job_changes: LISTEN/NOTIFY on PostgreSQL), looks at the announced jobs some
// stream watches, and wakes the streams waiting on them. A stream never polls the store itself.
// Fallback: every watched job is looked at once per poll period on a store whose announcements
// miss other processes (SQLite), once per 10 periods on one that announces all (PostgreSQL).
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "queue/job_store.h"

namespace stipple::server {

class JobEvents {
 public:
  JobEvents(queue::JobStore& store, std::chrono::milliseconds poll);
  ~JobEvents();
  JobEvents(const JobEvents&) = delete;
  JobEvents& operator=(const JobEvents&) = delete;

  struct Seen {
    bool exists = false;  // false: the job was deleted
    std::optional<queue::JobRecord> job;
  };
  // Waits up to `timeout` for job `id` to differ from version `last_version` (-1: any state
  // counts). Returns the job as last seen (nullopt on timeout); exists = false once deleted.
  std::optional<Seen> wait_change(const std::string& id, int64_t last_version,
                                  std::chrono::milliseconds timeout);

 private:
  struct Watch {
    int waiters = 0;
    bool fetched = false;
    Seen seen;
  };
  void run();
  // Looks at the watched jobs: all of them, or (`only` set) the announced ones and new watches.
  void poll_once(const std::set<std::string>* only);

  queue::JobStore& store_;
  std::chrono::milliseconds poll_;
  std::mutex mu_;
  std::condition_variable changed_;
  std::map<std::string, Watch> watches_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace stipple::server
