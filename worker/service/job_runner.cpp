#include "service/job_runner.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <new>
#include <utility>

#include "errors/errors.h"

namespace stipple::worker {
namespace {

using Clock = std::chrono::steady_clock;

int64_t ms_since(Clock::time_point t0) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count();
}

// Exit codes of the child (a signal means it did not get to choose).
constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitInput = 2;
constexpr int kExitMemory = 3;
constexpr int kExitUnsupported = 4;

void write_all(int fd, const std::string& s) {
  size_t off = 0;
  while (off < s.size()) {
    ssize_t n = ::write(fd, s.data() + off, s.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the parent is gone; PDEATHSIG ends us
    off += size_t(n);
  }
}

void send_line(int fd, const nlohmann::json& j) { write_all(fd, j.dump() + "\n"); }

// GCC says __SANITIZE_ADDRESS__, clang __has_feature(address_sanitizer).
#if defined(__SANITIZE_ADDRESS__)
#define STIPPLE_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define STIPPLE_ADDRESS_SANITIZER 1
#endif
#endif
#ifndef STIPPLE_ADDRESS_SANITIZER
#define STIPPLE_ADDRESS_SANITIZER 0
#endif

[[noreturn]] void child_main(int fd, const ChildJob& job, const JobLimits& limits) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // a job never outlives its worker
#if !STIPPLE_ADDRESS_SANITIZER
  rlimit as{rlim_t(limits.memory_mb) << 20, rlim_t(limits.memory_mb) << 20};
  setrlimit(RLIMIT_AS, &as);
#endif  // AddressSanitizer's terabytes of shadow address space would fail every allocation
  // Soft limit: SIGXCPU; the hard limit a little later makes sure with SIGKILL.
  rlimit cpu{rlim_t(limits.cpu_seconds), rlim_t(limits.cpu_seconds + 5)};
  setrlimit(RLIMIT_CPU, &cpu);
  int code = kExitOk;
  try {
    std::string last_stage;
    double last_fraction = -1;
    auto last_sent = Clock::now();
    ChildProgress progress = [&](std::string_view stage, double fraction) {
      // Send stage changes at once, fractions at most every 100 ms.
      bool new_stage = stage != last_stage;
      if (!new_stage && (fraction == last_fraction || ms_since(last_sent) < 100)) return;
      last_stage = stage;
      last_fraction = fraction;
      last_sent = Clock::now();
      send_line(fd, {{"t", "p"}, {"stage", last_stage}, {"f", fraction}});
    };
    nlohmann::json result = job(progress);
    send_line(fd, {{"t", "r"}, {"result", result}});
  } catch (const Unsupported& e) {
    send_line(fd, {{"t", "e"}, {"message", e.what()}});
    code = kExitUnsupported;
  } catch (const InvalidInput& e) {
    send_line(fd, {{"t", "e"}, {"message", e.what()}});
    code = kExitInput;
  } catch (const std::bad_alloc&) {
    send_line(fd, {{"t", "e"}, {"message", "out of memory"}});
    code = kExitMemory;
  } catch (const std::exception& e) {
    send_line(fd, {{"t", "e"}, {"message", e.what()}});
    code = kExitInternal;
  } catch (...) {
    send_line(fd, {{"t", "e"}, {"message", "unknown exception"}});
    code = kExitInternal;
  }
  ::close(fd);
  _exit(code);  // no atexit handlers: the parent's state (database connection) is not ours
}

// What the child said on the pipe: JSON lines of progress ("p"), result ("r") or error ("e").
struct ChildMessages {
  std::string stage = "started";
  double fraction = 0;
  bool progressed = false;  // since the last heartbeat
  bool have_result = false;
  nlohmann::json result;
  std::string error_message;
  std::string buffer;  // an unfinished line

  void append(const char* data, size_t n) {
    buffer.append(data, n);
    for (size_t nl; (nl = buffer.find('\n')) != std::string::npos;) {
      nlohmann::json m = nlohmann::json::parse(buffer.substr(0, nl), nullptr, false);
      buffer.erase(0, nl + 1);
      if (m.is_discarded() || !m.is_object()) continue;
      const std::string t = m.value("t", "");
      if (t == "p") {
        stage = m.value("stage", stage);
        fraction = m.value("f", fraction);
        progressed = true;
      } else if (t == "r") {
        result = m.value("result", nlohmann::json::object());
        have_result = true;
      } else if (t == "e") {
        error_message = m.value("message", "");
      }
    }
  }
};

// How the parent stopped watching.
enum class WatchEnd { kPipeClosed, kStopped, kWallClock, kPollFailed };

// The parent's side of one child: watch the pipe, heartbeat, enforce the wall clock, reap.
class ChildWatch {
 public:
  ChildWatch(pid_t pid, int fd, const RunParams& params, const Heartbeat& heartbeat)
      : pid_(pid), fd_(fd), params_(params), heartbeat_(heartbeat) {}

  // Until the pipe closes, a stop, the wall-clock limit or a failed poll (the child then killed).
  WatchEnd watch() {
    const int64_t wall_ms = params_.limits.wall_seconds * 1000;
    for (;;) {
      pollfd pfd{fd_, POLLIN, 0};
      const int rc = ::poll(&pfd, 1, next_wait_ms(wall_ms));
      if (params_.stop && params_.stop->load()) return kill(WatchEnd::kStopped);
      if (rc < 0 && errno != EINTR) return kill(WatchEnd::kPollFailed);
      bool open = true;
      if (rc > 0) {
        char buf[4096];
        const ssize_t n = ::read(fd_, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) open = false;
        if (n > 0) messages_.append(buf, size_t(n));
      }
      if (ms_since(t0_) >= wall_ms) return kill(WatchEnd::kWallClock);
      if (!open) return WatchEnd::kPipeClosed;
      if (!beat_if_due()) return kill(WatchEnd::kStopped);
    }
  }

  // Waits for the child; returns its wait status and the CPU seconds it used.
  std::pair<int, double> reap() {
    ::close(fd_);
    int status = 0;
    rusage ru{};
    while (::wait4(pid_, &status, 0, &ru) < 0 && errno == EINTR) {
    }
    const double cpu = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                       1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    return {status, cpu};
  }

  ChildMessages& messages() { return messages_; }

 private:
  WatchEnd kill(WatchEnd why) {
    ::kill(pid_, SIGKILL);
    return why;
  }

  // Progress is written at most every 200 ms; heartbeats at least every heartbeat_ms.
  int next_wait_ms(int64_t wall_ms) const {
    const int64_t until_beat = std::max<int64_t>(0, params_.heartbeat_ms - ms_since(last_beat_));
    const int64_t until_wall = std::max<int64_t>(0, wall_ms - ms_since(t0_));
    int64_t wait = std::min(until_beat, until_wall);
    if (messages_.progressed)
      wait = std::min<int64_t>(wait, std::max<int64_t>(0, 200 - ms_since(last_beat_)));
    return int(std::min<int64_t>(wait, 1 << 30));
  }

  // False when the heartbeat says stop.
  bool beat_if_due() {
    const int64_t since = ms_since(last_beat_);
    if (since < params_.heartbeat_ms && !(messages_.progressed && since >= 200)) return true;
    last_beat_ = Clock::now();
    messages_.progressed = false;
    return heartbeat_(messages_.stage, messages_.fraction);
  }

  pid_t pid_;
  int fd_;
  const RunParams& params_;
  const Heartbeat& heartbeat_;
  ChildMessages messages_;
  Clock::time_point t0_ = Clock::now(), last_beat_ = Clock::now();
};

// The child exited on its own: its exit code says how.
void judge_exit(int code, const ChildMessages& m, const JobLimits& limits, RunReport& report) {
  report.message = m.error_message;
  if (code == kExitOk && m.have_result) {
    report.outcome = RunOutcome::Succeeded;
  } else if (code == kExitInput || code == kExitUnsupported) {
    report.outcome = RunOutcome::InputFault;
    report.unsupported = code == kExitUnsupported;
  } else if (code == kExitMemory) {
    report.outcome = RunOutcome::LimitExceeded;
    report.message =
        "the job exceeded the memory limit of " + std::to_string(limits.memory_mb) + " MiB";
  } else {
    report.outcome = RunOutcome::InternalFault;
    if (report.message.empty()) {
      report.message = "the job process exited with code " + std::to_string(code);
    }
  }
}

// A signal ended the child: the CPU limit, or a crash.
void judge_signal(int sig, double cpu, const JobLimits& limits, RunReport& report) {
  if (sig == SIGXCPU || (sig == SIGKILL && cpu >= double(limits.cpu_seconds))) {
    report.outcome = RunOutcome::LimitExceeded;
    report.message =
        "the job exceeded the CPU-time limit of " + std::to_string(limits.cpu_seconds) + " s";
  } else {
    report.outcome = RunOutcome::Crashed;
    report.message = std::string("the job process was killed by signal ") + std::to_string(sig) +
                     " (" + strsignal(sig) + ")";
  }
}

}  // namespace

RunReport run_in_child(const ChildJob& job, const RunParams& params, const Heartbeat& heartbeat) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    throw Internal(std::string("worker: pipe failed: ") + std::strerror(errno));
  }
  const pid_t pid = fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw Internal(std::string("worker: fork failed: ") + std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fds[0]);
    child_main(fds[1], job, params.limits);
  }
  ::close(fds[1]);

  ChildWatch child(pid, fds[0], params, heartbeat);
  const WatchEnd end = child.watch();
  const auto [status, cpu] = child.reap();
  RunReport report;
  report.result = std::move(child.messages().result);
  if (end == WatchEnd::kStopped) {
    report.outcome = RunOutcome::Stopped;
    report.message = "stopped";
  } else if (end == WatchEnd::kWallClock) {
    report.outcome = RunOutcome::LimitExceeded;
    report.message = "the job exceeded the wall-clock limit of " +
                     std::to_string(params.limits.wall_seconds) + " s";
  } else if (WIFEXITED(status)) {
    judge_exit(WEXITSTATUS(status), child.messages(), params.limits, report);
  } else if (WIFSIGNALED(status)) {
    judge_signal(WTERMSIG(status), cpu, params.limits, report);
  }
  return report;
}

}  // namespace stipple::worker
