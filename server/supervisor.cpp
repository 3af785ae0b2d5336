#include "supervisor.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>

#include "queue/content_hash.h"

namespace stipple::server {
namespace {

int64_t now_ms() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace

WorkerSupervisor::WorkerSupervisor(SupervisorParams params, queue::JobStore& store)
    : params_(std::move(params)), store_(store) {
  // Unique across restarts of the server, so a new worker never inherits an old one's jobs.
  prefix_ = "srv" + std::to_string(getpid()) + "-" + queue::random_id().substr(0, 6);
  slots_.resize(size_t(std::max(0, params_.workers)));
}

WorkerSupervisor::~WorkerSupervisor() { stop(); }

void WorkerSupervisor::start() {
  std::lock_guard lock(mu_);
  for (Slot& s : slots_) spawn(s);
  thread_ = std::thread([this] { run(); });
}

void WorkerSupervisor::spawn(Slot& slot) {
  size_t index = size_t(&slot - slots_.data());
  slot.info.id = prefix_ + "-w" + std::to_string(index) + "-g" + std::to_string(generation_++);
  std::vector<std::string> args = {params_.worker_binary.string(),
                                   "--data",
                                   params_.data_dir.string(),
                                   "--id",
                                   slot.info.id,
                                   "--supervised"};
  args.insert(args.end(), params_.worker_args.begin(), params_.worker_args.end());
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t parent = getpid();
  pid_t pid = fork();
  if (pid == 0) {
    // Child: signals the server blocks for its signal thread must work here again; a worker
    // whose server dies gets SIGTERM, gives its job back and exits.
    sigset_t all;
    sigfillset(&all);
    sigprocmask(SIG_UNBLOCK, &all, nullptr);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(0);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "stipple-server: cannot start worker %s: %s\n", argv[0],
                 std::strerror(errno));
    _exit(127);
  }
  if (pid < 0) {
    std::fprintf(stderr, "stipple-server: fork failed: %s\n", std::strerror(errno));
    slot.info.pid = 0;
    slot.respawn_at_ms = now_ms() + 1000;
    return;
  }
  slot.info.pid = pid;
  slot.started_ms = now_ms();
}

void WorkerSupervisor::run() {
  std::unique_lock lock(mu_);
  for (;;) {
    lock.unlock();
    int status = 0;
    pid_t pid = waitpid(-1, &status, WNOHANG);
    lock.lock();
    if (pid > 0) {
      for (Slot& s : slots_) {
        if (s.info.pid != pid) continue;
        std::string dead = s.info.id;
        s.info.pid = 0;
        if (!stopping_) {
          if (WIFSIGNALED(status)) {
            std::fprintf(stderr, "stipple-server: worker %s (pid %d) killed by signal %d\n",
                         dead.c_str(), int(pid), WTERMSIG(status));
          } else {
            std::fprintf(stderr, "stipple-server: worker %s (pid %d) exited with %d\n",
                         dead.c_str(), int(pid), WEXITSTATUS(status));
          }
          // A worker that keeps dying at start is restarted at most once a second.
          s.respawn_at_ms = now_ms() - s.started_ms < 2000 ? now_ms() + 1000 : 0;
          ++restarts_;
          ++s.info.restarts;
        }
        lock.unlock();
        try {
          store_.release_worker(dead);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "stipple-server: cannot requeue jobs of %s: %s\n", dead.c_str(),
                       e.what());
        }
        lock.lock();
      }
      continue;  // reap everything that is ready before sleeping
    }
    bool alive = false;
    for (const Slot& s : slots_) alive = alive || s.info.pid != 0;
    if (stopping_ && !alive) return;
    if (!stopping_) {
      for (Slot& s : slots_) {
        if (s.info.pid == 0 && now_ms() >= s.respawn_at_ms) spawn(s);
      }
    }
    // Children report death only through waitpid; 50 ms bounds how late a death is noticed.
    cv_.wait_for(lock, std::chrono::milliseconds(50));
  }
}

void WorkerSupervisor::stop(int grace_ms) {
  {
    std::lock_guard lock(mu_);
    if (!thread_.joinable()) return;
    stopping_ = true;
    for (const Slot& s : slots_) {
      if (s.info.pid > 0) kill(s.info.pid, SIGTERM);
    }
  }
  int64_t deadline = now_ms() + grace_ms;
  for (;;) {
    std::unique_lock lock(mu_);
    bool alive = false;
    for (const Slot& s : slots_) alive = alive || s.info.pid != 0;
    if (!alive) break;
    if (now_ms() > deadline) {
      for (const Slot& s : slots_) {
        if (s.info.pid > 0) kill(s.info.pid, SIGKILL);
      }
      deadline = INT64_MAX;
    }
    cv_.wait_for(lock, std::chrono::milliseconds(50));
  }
  thread_.join();
}

std::vector<WorkerInfo> WorkerSupervisor::workers() const {
  std::lock_guard lock(mu_);
  std::vector<WorkerInfo> out;
  for (const Slot& s : slots_) out.push_back(s.info);
  return out;
}

int64_t WorkerSupervisor::restarts() const {
  std::lock_guard lock(mu_);
  return restarts_;
}

}  // namespace stipple::server
