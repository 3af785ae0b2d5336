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

}  // namespace

RunReport run_in_child(const ChildJob& job, const RunParams& params, const Heartbeat& heartbeat) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    throw Internal(std::string("worker: pipe failed: ") + std::strerror(errno));
  }
  pid_t pid = fork();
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

  RunReport report;
  std::string stage = "started", buffer, error_message;
  double fraction = 0;
  bool have_result = false, killed_for_wall = false, stopped = false;
  auto t0 = Clock::now(), last_beat = Clock::now();
  int64_t wall_ms = params.limits.wall_seconds * 1000;
  bool progressed = false;

  auto kill_child = [&] { ::kill(pid, SIGKILL); };
  bool open = true;
  while (open) {
    int64_t until_beat = std::max<int64_t>(0, params.heartbeat_ms - ms_since(last_beat));
    int64_t until_wall = std::max<int64_t>(0, wall_ms - ms_since(t0));
    // Progress is written at most every 200 ms; heartbeats at least every heartbeat_ms.
    int64_t wait = std::min(until_beat, until_wall);
    if (progressed) wait = std::min<int64_t>(wait, std::max<int64_t>(0, 200 - ms_since(last_beat)));
    pollfd pfd{fds[0], POLLIN, 0};
    int rc = ::poll(&pfd, 1, int(std::min<int64_t>(wait, 1 << 30)));
    if (params.stop && params.stop->load()) {
      stopped = true;
      kill_child();
      break;
    }
    if (rc < 0 && errno != EINTR) {
      kill_child();
      break;
    }
    if (rc > 0) {
      char buf[4096];
      ssize_t n = ::read(fds[0], buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        open = false;
      } else {
        buffer.append(buf, size_t(n));
        size_t nl;
        while ((nl = buffer.find('\n')) != std::string::npos) {
          nlohmann::json m = nlohmann::json::parse(buffer.substr(0, nl), nullptr, false);
          buffer.erase(0, nl + 1);
          if (m.is_discarded() || !m.is_object()) continue;
          std::string t = m.value("t", "");
          if (t == "p") {
            stage = m.value("stage", stage);
            fraction = m.value("f", fraction);
            progressed = true;
          } else if (t == "r") {
            report.result = m.value("result", nlohmann::json::object());
            have_result = true;
          } else if (t == "e") {
            error_message = m.value("message", "");
          }
        }
      }
    }
    if (ms_since(t0) >= wall_ms) {
      killed_for_wall = true;
      kill_child();
      break;
    }
    if (open && (ms_since(last_beat) >= params.heartbeat_ms ||
                 (progressed && ms_since(last_beat) >= 200))) {
      last_beat = Clock::now();
      progressed = false;
      if (!heartbeat(stage, fraction)) {
        stopped = true;
        kill_child();
        break;
      }
    }
  }
  ::close(fds[0]);
  int status = 0;
  rusage ru{};
  while (::wait4(pid, &status, 0, &ru) < 0 && errno == EINTR) {
  }
  double cpu = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
               1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);

  if (stopped) {
    report.outcome = RunOutcome::Stopped;
    report.message = "stopped";
  } else if (killed_for_wall) {
    report.outcome = RunOutcome::LimitExceeded;
    report.message = "the job exceeded the wall-clock limit of " +
                     std::to_string(params.limits.wall_seconds) + " s";
  } else if (WIFEXITED(status)) {
    int code = WEXITSTATUS(status);
    report.message = error_message;
    if (code == kExitOk && have_result) {
      report.outcome = RunOutcome::Succeeded;
    } else if (code == kExitInput || code == kExitUnsupported) {
      report.outcome = RunOutcome::InputFault;
      report.unsupported = code == kExitUnsupported;
    } else if (code == kExitMemory) {
      report.outcome = RunOutcome::LimitExceeded;
      report.message = "the job exceeded the memory limit of " +
                       std::to_string(params.limits.memory_mb) + " MiB";
    } else {
      report.outcome = RunOutcome::InternalFault;
      if (report.message.empty()) {
        report.message = "the job process exited with code " + std::to_string(code);
      }
    }
  } else if (WIFSIGNALED(status)) {
    int sig = WTERMSIG(status);
    if (sig == SIGXCPU || (sig == SIGKILL && cpu >= double(params.limits.cpu_seconds))) {
      report.outcome = RunOutcome::LimitExceeded;
      report.message = "the job exceeded the CPU-time limit of " +
                       std::to_string(params.limits.cpu_seconds) + " s";
    } else {
      report.outcome = RunOutcome::Crashed;
      report.message = std::string("the job process was killed by signal ") + std::to_string(sig) +
                       " (" + strsignal(sig) + ")";
    }
  }
  return report;
}

}  // namespace stipple::worker
