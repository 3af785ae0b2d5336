#pragma once
// Job changes for the SSE streams: ONE thread looks at the store for every job some stream
// watches (once per poll period, however many streams watch it) and wakes the streams waiting
// on it. A stream never polls the store itself. A store that can announce changes would replace
// the body of poll_once() and nothing else.
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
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
  void poll_once();

  queue::JobStore& store_;
  std::chrono::milliseconds poll_;
  std::mutex mu_;
  std::condition_variable changed_, wake_;  // wake_: only to stop the thread
  std::map<std::string, Watch> watches_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace stipple::server
