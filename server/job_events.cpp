#include "job_events.h"

#include <cstdio>
#include <vector>

namespace stipple::server {

JobEvents::JobEvents(queue::JobStore& store, std::chrono::milliseconds poll)
    : store_(store), poll_(poll), thread_([this] { run(); }) {}

JobEvents::~JobEvents() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void JobEvents::run() {
  const auto fallback = store_.announces_all_processes() ? 10 * poll_ : poll_;
  auto last_full = std::chrono::steady_clock::now();
  for (;;) {
    {
      std::lock_guard lock(mu_);
      if (stopping_) break;
    }
    queue::JobChanges changes;
    try {
      changes = store_.wait_job_changes(poll_.count());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "stipple-server: events: %s\n", e.what());
      changes.everything = true;
    }
    auto now = std::chrono::steady_clock::now();
    if (changes.everything || now - last_full >= fallback) {
      last_full = now;
      poll_once(nullptr);
    } else {
      std::set<std::string> only(changes.ids.begin(), changes.ids.end());
      poll_once(&only);
    }
  }
}

void JobEvents::poll_once(const std::set<std::string>* only) {
  std::vector<std::string> ids;
  {
    std::lock_guard lock(mu_);
    for (auto it = watches_.begin(); it != watches_.end();) {
      if (it->second.waiters == 0) {
        it = watches_.erase(it);  // no stream waits on it any more
      } else {
        if (!only || !it->second.fetched || only->count(it->first)) ids.push_back(it->first);
        ++it;
      }
    }
  }
  for (const std::string& id : ids) {
    Seen now;
    try {
      now.job = store_.get(id);
      now.exists = now.job.has_value();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "stipple-server: events: %s\n", e.what());
      continue;  // a store hiccup: keep the last state, try again next period
    }
    std::lock_guard lock(mu_);
    auto it = watches_.find(id);
    if (it == watches_.end()) continue;
    Watch& w = it->second;
    bool differs = !w.fetched || w.seen.exists != now.exists ||
                   (now.job && w.seen.job && now.job->version != w.seen.job->version);
    w.fetched = true;
    if (differs) {
      w.seen = std::move(now);
      changed_.notify_all();
    }
  }
}

std::optional<JobEvents::Seen> JobEvents::wait_change(const std::string& id, int64_t last_version,
                                                      std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  Watch& w = watches_[id];
  ++w.waiters;
  auto differs = [&] {
    if (stopping_ || !w.fetched) return stopping_;
    return !w.seen.exists || last_version < 0 || w.seen.job->version != last_version;
  };
  bool got = changed_.wait_for(lock, timeout, differs);
  std::optional<Seen> out;
  if (got && !stopping_) out = w.seen;
  --w.waiters;  // poll_once() drops watches nobody waits on
  return out;
}

}  // namespace stipple::server
