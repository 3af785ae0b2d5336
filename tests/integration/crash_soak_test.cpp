// The crash soak as a test (issue 15): real stipple-server and stipple-worker processes, kill -9
// of workers and of the server while a batch of jobs runs. No job may be lost, duplicated or
// failed by the kills alone, and every result must be byte-identical to `stipple build`.
#include <gtest/gtest.h>

#include <map>
#include <cstdio>
#include <random>
#include <set>

#include "mesh_generators.h"
#include "server_process.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;

constexpr int kJobs = 6;
constexpr int kWorkerKills = 5;
constexpr int kServerKills = 2;
constexpr int kPoints = 15000;

std::string options(int seed) {
  return "{\"points\":" + std::to_string(kPoints) + ",\"seed\":" + std::to_string(seed) +
         ",\"threads\":1}";
}

// The pid of a worker (chosen by `rng`) while some job is running, or 0 when none is. With more
// jobs queued than workers, every live worker is busy.
pid_t busy_worker(httplib::Client& cli, std::mt19937& rng) {
  auto jobs = parse_json(cli.Get("/v1/jobs?limit=100"));
  std::set<std::string> busy;
  for (const auto& j : jobs.value("jobs", nlohmann::json::array())) {
    if (j.value("status", "") == "running") busy.insert(j.value("id", ""));
  }
  if (busy.empty()) return 0;
  auto health = parse_json(cli.Get("/healthz"));
  std::vector<pid_t> pids;
  for (const auto& w : health.value("workers", nlohmann::json::array())) {
    if (w.value("pid", 0) > 0) pids.push_back(pid_t(w.value("pid", 0)));
  }
  return pids.empty() ? 0 : pids[rng() % pids.size()];
}

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(CrashSoak, KillsOfWorkersAndServerLoseDuplicateAndFailNoJob) {
  fs::path dir = make_temp_dir("soak");
  write_obj(make_icosphere(2), dir / "sphere.obj");
  const std::string mesh = read_file(dir / "sphere.obj");
  // Short leases: jobs of a server killed without a word are queued again soon.
  ServerProcess s(dir / "data", {"--workers", "2", "--lease-seconds", "2", "--worker-threads", "1"});
  // The reference results, built by the CLI while the soak runs.
  std::vector<pid_t> references;
  for (int seed = 0; seed < kJobs; ++seed) {
    references.push_back(spawn_logged(
        {STIPPLE_CLI_BIN, "build", (dir / "sphere.obj").string(), "-o",
         (dir / ("cli-" + std::to_string(seed))).string(), "--points", std::to_string(kPoints),
         "--seed", std::to_string(seed), "--threads", "1"},
        dir / "cli.log"));
  }
  const auto t0 = Clock::now();
  std::vector<std::string> ids;
  {
    auto cli = s.client();
    for (int seed = 0; seed < kJobs; ++seed) {
      auto r = upload(cli, mesh, "sphere.obj", options(seed));
      ASSERT_TRUE(r);
      ASSERT_EQ(r->status, 202) << r->body;
      ids.push_back(parse_json(r)["id"]);
    }
  }
  std::mt19937 rng(15);  // fixed: the same kill schedule every run
  int worker_kills = 0, server_kills = 0;
  auto finished = [&] {
    auto cli = s.client();
    auto jobs = parse_json(cli.Get("/v1/jobs?limit=100"));
    int done = 0;
    for (const auto& j : jobs.value("jobs", nlohmann::json::array())) {
      done += j.value("status", "") == "succeeded" || j.value("status", "") == "failed";
    }
    return done;
  };
  while (worker_kills < kWorkerKills || server_kills < kServerKills) {
    if (finished() >= kJobs) break;
    // Kill the server after every second worker kill; otherwise a worker mid-job.
    if (worker_kills >= 2 * (server_kills + 1) && server_kills < kServerKills) {
      s.kill_hard();
      ++server_kills;
      s.start();
      continue;
    }
    pid_t victim = 0;
    auto cli = s.client();
    ASSERT_TRUE(wait_until([&] { return (victim = busy_worker(cli, rng)) > 0 || finished() >= kJobs; },
                           std::chrono::seconds(30)));
    if (victim == 0) break;
    // Some way into the job, not always at its start.
    std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 400));
    if (kill(victim, SIGKILL) == 0) ++worker_kills;
  }
  EXPECT_GE(worker_kills, 3) << "the soak ended before it could kill";

  std::map<std::string, nlohmann::json> final_jobs;
  for (const auto& id : ids) final_jobs[id] = wait_for_job(s, id, std::chrono::seconds(90));
  std::printf("soak: %d worker kills, %d server kills, %d jobs finished in %.1f s\n",
              worker_kills, server_kills, kJobs,
              std::chrono::duration<double>(Clock::now() - t0).count());
  for (pid_t pid : references) {
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << read_file(dir / "cli.log");
  }
  auto cli = s.client();
  auto all = parse_json(cli.Get("/v1/jobs?limit=100"));
  EXPECT_EQ(all["jobs"].size(), size_t(kJobs)) << "no job lost or duplicated";
  std::string log = read_file(s.log());
  for (int seed = 0; seed < kJobs; ++seed) {
    const std::string& id = ids[size_t(seed)];
    ASSERT_EQ(final_jobs[id]["status"], "succeeded") << final_jobs[id].dump();
    size_t completions = 0;
    for (int a = 1; a <= 20; ++a) {
      completions += count(log, "job " + id + " attempt " + std::to_string(a) + " succeeded");
    }
    EXPECT_EQ(completions, 1u) << id << " completed exactly once";
    fs::path expected_dir = dir / ("cli-" + std::to_string(seed));
    auto got = cli.Get(("/v1/jobs/" + id + "/hierarchy.drc").c_str());
    ASSERT_TRUE(got && got->status == 200);
    EXPECT_TRUE(got->body == read_file(expected_dir / "hierarchy.drc"))
        << "job " << id << " differs from `stipple build`";
    for (const auto& e : fs::directory_iterator(dir / "data" / "jobs" / id)) {
      EXPECT_FALSE(e.path().filename().string().starts_with("attempt-"))
          << e.path() << " left behind";
    }
  }
  s.stop();
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace stipple::test
