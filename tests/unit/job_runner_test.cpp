#include "service/job_runner.h"

#include <gtest/gtest.h>

#include <csignal>
#include <vector>

#include "errors/errors.h"

namespace stipple::worker {
namespace {

RunParams quick(int64_t heartbeat_ms = 20) {
  RunParams p;
  p.limits.memory_mb = 1024;
  p.limits.cpu_seconds = 2;
  p.limits.wall_seconds = 20;
  p.heartbeat_ms = heartbeat_ms;
  return p;
}

const Heartbeat kAlwaysOk = [](const std::string&, double) { return true; };

TEST(JobRunner, ReturnsTheChildResult) {
  RunReport r = run_in_child(
      [](const ChildProgress& progress) {
        progress("load", 0.0);
        progress("relaxation", 0.5);
        return nlohmann::json{{"points", 1234}};
      },
      quick(), kAlwaysOk);
  EXPECT_EQ(r.outcome, RunOutcome::Succeeded);
  EXPECT_EQ(r.result["points"], 1234);
}

TEST(JobRunner, HeartbeatsCarryTheLatestProgress) {
  std::string last_stage;
  double last_fraction = -1;
  RunReport r = run_in_child(
      [](const ChildProgress& progress) {
        progress("relaxation", 0.25);
        pause();  // until the parent has seen the progress and stops us
        return nlohmann::json{};
      },
      quick(10),
      [&](const std::string& stage, double fraction) {
        last_stage = stage;
        last_fraction = fraction;
        return stage != "relaxation";
      });
  EXPECT_EQ(r.outcome, RunOutcome::Stopped);
  EXPECT_EQ(last_stage, "relaxation");
  EXPECT_DOUBLE_EQ(last_fraction, 0.25);
}

TEST(JobRunner, InvalidInputIsAnInputFaultWithItsMessage) {
  RunReport r = run_in_child(
      [](const ChildProgress&) -> nlohmann::json {
        throw InvalidInput("bunny.ply: header declares 2147483648 faces");
      },
      quick(), kAlwaysOk);
  EXPECT_EQ(r.outcome, RunOutcome::InputFault);
  EXPECT_FALSE(r.unsupported);
  EXPECT_EQ(r.message, "bunny.ply: header declares 2147483648 faces");
}

TEST(JobRunner, UnsupportedIsAnInputFault) {
  RunReport r =
      run_in_child([](const ChildProgress&) -> nlohmann::json { throw Unsupported("method 'x'"); },
                   quick(), kAlwaysOk);
  EXPECT_EQ(r.outcome, RunOutcome::InputFault);
  EXPECT_TRUE(r.unsupported);
}

TEST(JobRunner, InternalErrorIsOurFault) {
  RunReport r =
      run_in_child([](const ChildProgress&) -> nlohmann::json { throw Internal("disk full"); },
                   quick(), kAlwaysOk);
  EXPECT_EQ(r.outcome, RunOutcome::InternalFault);
  EXPECT_EQ(r.message, "disk full");
}

TEST(JobRunner, MemoryLimitStopsAGreedyJob) {
  // Touching 1 GiB costs ~2 s of CPU time on a slow VM (page faults count as system time): give
  // the CPU limit room so the memory limit is the one that stops the job.
  RunParams p = quick();
  p.limits.cpu_seconds = 15;
  RunReport r = run_in_child(
      [](const ChildProgress&) {
        std::vector<std::vector<char>> hog;
        for (int i = 0; i < 64; ++i) hog.emplace_back(size_t(256) << 20, char(1));  // 16 GiB
        return nlohmann::json{{"size", hog.size()}};
      },
      p, kAlwaysOk);
  EXPECT_EQ(r.outcome, RunOutcome::LimitExceeded);
  EXPECT_NE(r.message.find("memory limit of 1024 MiB"), std::string::npos) << r.message;
}

TEST(JobRunner, CpuLimitStopsASpinningJob) {
  RunParams p = quick();
  p.limits.cpu_seconds = 1;
  RunReport r = run_in_child(
      [](const ChildProgress&) {
        volatile uint64_t x = 0;
        for (;;) x = x + 1;
        return nlohmann::json{};
      },
      p, kAlwaysOk);
  EXPECT_EQ(r.outcome, RunOutcome::LimitExceeded);
  EXPECT_NE(r.message.find("CPU-time limit of 1 s"), std::string::npos) << r.message;
}

TEST(JobRunner, WallClockLimitStopsAHangingJob) {
  RunParams p = quick();
  p.limits.wall_seconds = 1;
  RunReport r = run_in_child(
      [](const ChildProgress&) {
        pause();  // blocks without using CPU
        return nlohmann::json{};
      },
      p, kAlwaysOk);
  EXPECT_EQ(r.outcome, RunOutcome::LimitExceeded);
  EXPECT_NE(r.message.find("wall-clock limit of 1 s"), std::string::npos) << r.message;
}

TEST(JobRunner, CrashIsReportedAsRetryable) {
  RunReport r = run_in_child(
      [](const ChildProgress&) {
        std::raise(SIGSEGV);
        return nlohmann::json{};
      },
      quick(), kAlwaysOk);
  EXPECT_EQ(r.outcome, RunOutcome::Crashed);
  EXPECT_NE(r.message.find("signal 11"), std::string::npos) << r.message;
}

TEST(JobRunner, LostLeaseStopsTheChild) {
  int beats = 0;
  RunReport r = run_in_child(
      [](const ChildProgress&) {
        pause();
        return nlohmann::json{};
      },
      quick(10), [&](const std::string&, double) { return ++beats < 3; });
  EXPECT_EQ(r.outcome, RunOutcome::Stopped);
  EXPECT_EQ(beats, 3);
}

TEST(JobRunner, StopFlagEndsTheChild) {
  std::atomic<bool> stop{false};
  RunParams p = quick(10);
  p.stop = &stop;
  RunReport r = run_in_child(
      [](const ChildProgress&) {
        pause();
        return nlohmann::json{};
      },
      p,
      [&](const std::string&, double) {
        stop = true;
        return true;
      });
  EXPECT_EQ(r.outcome, RunOutcome::Stopped);
}

}  // namespace
}  // namespace stipple::worker
