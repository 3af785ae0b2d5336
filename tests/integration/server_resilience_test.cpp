// Durability over real processes: workers killed mid-job, the server killed and restarted with
// jobs in flight, many concurrent clients. Every job must end succeeded, exactly once.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <regex>
#include <set>
#include <thread>

#include "mesh_generators.h"
#include "scoped_mount.h"
#include "server_process.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;

class ServerResilienceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir("resilience");
    write_obj(make_icosphere(2), dir_ / "sphere.obj");
    write_obj(make_icosahedron(), dir_ / "ico.obj");
    sphere_ = read_file(dir_ / "sphere.obj");
    ico_ = read_file(dir_ / "ico.obj");
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  static std::string job_status(httplib::Client& cli, const std::string& id) {
    return parse_json(cli.Get(("/v1/jobs/" + id).c_str())).value("status", "");
  }
  static size_t count(const std::string& text, const std::string& what) {
    size_t n = 0;
    for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
    return n;
  }

  fs::path dir_;
  std::string sphere_, ico_;
};

TEST_F(ServerResilienceTest, KilledWorkerJobIsQueuedAgainAndSucceeds) {
  ServerProcess s(dir_ / "data", {"--workers", "1"});
  auto cli = s.client();
  auto r = upload(cli, sphere_, "sphere.obj", R"({"points":150000})");
  ASSERT_TRUE(r);
  std::string id = parse_json(r)["id"];
  // Mid-job: running, and past the first stage.
  ASSERT_TRUE(wait_until(
      [&] {
        auto j = parse_json(cli.Get(("/v1/jobs/" + id).c_str()));
        return j.value("status", "") == "running" && j["progress"]["stage"] != "claimed";
      },
      std::chrono::seconds(20)));
  auto health = parse_json(cli.Get("/healthz"));
  ASSERT_EQ(health["workers"].size(), 1u);
  pid_t victim = health["workers"][0]["pid"];
  ASSERT_GT(victim, 0);
  ASSERT_EQ(kill(victim, SIGKILL), 0);

  nlohmann::json job = wait_for_job(s, id, std::chrono::seconds(90));
  EXPECT_EQ(job["status"], "succeeded") << job.dump();
  EXPECT_EQ(job["attempts"], 2) << "the killed attempt counts, the second one succeeds";
  auto after = parse_json(cli.Get("/healthz"));
  EXPECT_EQ(after["workers"][0]["restarts"], 1);
  EXPECT_NE(after["workers"][0]["pid"], victim);
}

TEST_F(ServerResilienceTest, RestartWithJobsQueuedAndRunningFinishesThemAll) {
  std::vector<std::string> ids;
  {
    // Short leases: a job whose worker vanished without a word is queued again soon.
    ServerProcess s(dir_ / "data", {"--workers", "1", "--lease-seconds", "2"});
    auto cli = s.client();
    for (int i = 0; i < 4; ++i) {
      auto r = upload(cli, sphere_, "sphere.obj",
                      "{\"points\":60000,\"seed\":" + std::to_string(i) + "}");
      ASSERT_TRUE(r);
      ASSERT_EQ(r->status, 202);
      ids.push_back(parse_json(r)["id"]);
    }
    ASSERT_TRUE(
        wait_until([&] { return job_status(cli, ids[0]) == "running"; }, std::chrono::seconds(20)));
    // No goodbye: the server dies at once; its worker follows (parent-death signal).
    s.kill_hard();
  }
  ServerProcess again(dir_ / "data", {"--workers", "2", "--lease-seconds", "2"});
  for (const auto& id : ids) {
    nlohmann::json job = wait_for_job(again, id, std::chrono::seconds(120));
    EXPECT_EQ(job["status"], "succeeded") << job.dump();
  }
}

TEST_F(ServerResilienceTest, GracefulStopGivesRunningJobsBackToTheQueue) {
  std::string id;
  {
    ServerProcess s(dir_ / "data", {"--workers", "1"});
    auto cli = s.client();
    auto r = upload(cli, sphere_, "sphere.obj", R"({"points":150000})");
    ASSERT_TRUE(r);
    id = parse_json(r)["id"];
    ASSERT_TRUE(
        wait_until([&] { return job_status(cli, id) == "running"; }, std::chrono::seconds(20)));
    s.stop();  // SIGTERM: the worker stops its job and releases it
  }
  {
    // No workers: nothing can touch the job; it must already be back in the queue.
    ServerProcess idle(dir_ / "data", {"--workers", "0"});
    auto cli = idle.client();
    auto job = parse_json(cli.Get(("/v1/jobs/" + id).c_str()));
    EXPECT_EQ(job["status"], "queued") << job.dump();
    EXPECT_EQ(job["attempts"], 1);
  }
  ServerProcess again(dir_ / "data", {"--workers", "1"});
  nlohmann::json job = wait_for_job(again, id, std::chrono::seconds(90));
  EXPECT_EQ(job["status"], "succeeded") << job.dump();
  EXPECT_EQ(job["attempts"], 2);
}

TEST_F(ServerResilienceTest, WorkerStartedOnItsOwnServesTheSameQueue) {
  ServerProcess s(dir_ / "data", {"--workers", "0"});
  auto cli = s.client();
  auto r = upload(cli, ico_, "ico.obj", R"({"points":2000})");
  ASSERT_TRUE(r);
  std::string id = parse_json(r)["id"];
  // A batch worker: drains the queue and exits.
  std::vector<std::string> worker = {STIPPLE_WORKER_BIN, "--data", (dir_ / "data").string(),
                                     "--id", "standalone-1", "--exit-when-idle"};
  worker.insert(worker.end(), s.store_args().begin(), s.store_args().end());
  EXPECT_EQ(run_program(worker, dir_ / "worker.log"), 0)
      << read_file(dir_ / "worker.log");
  auto job = parse_json(cli.Get(("/v1/jobs/" + id).c_str()));
  EXPECT_EQ(job["status"], "succeeded") << job.dump();
  EXPECT_NE(read_file(dir_ / "worker.log").find("standalone-1"), std::string::npos);
}

TEST_F(ServerResilienceTest, FortyUploadsFromEightClientsAllSucceedExactlyOnce) {
  ServerProcess s(dir_ / "data", {"--workers", "2"});
  constexpr int kClients = 8, kPerClient = 5;
  std::mutex mu;
  std::vector<std::string> ids;
  std::atomic<bool> done{false};
  std::atomic<int> health_ok{0}, health_bad{0};
  std::thread health([&] {
    auto cli = s.client();
    while (!done) {
      auto r = cli.Get("/healthz");
      (r && r->status == 200 ? health_ok : health_bad)++;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  std::vector<std::thread> clients;
  std::atomic<int> upload_errors{0};
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      auto cli = s.client();
      for (int i = 0; i < kPerClient; ++i) {
        int seed = c * kPerClient + i;  // distinct jobs: no content-key reuse
        auto r =
            upload(cli, ico_, "ico.obj", "{\"points\":2000,\"seed\":" + std::to_string(seed) + "}");
        if (!r || r->status != 202) {
          ++upload_errors;
          continue;
        }
        std::lock_guard lock(mu);
        ids.push_back(parse_json(r)["id"]);
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_EQ(upload_errors.load(), 0);
  ASSERT_EQ(ids.size(), size_t(kClients * kPerClient));
  for (const auto& id : ids) {
    nlohmann::json job = wait_for_job(s, id, std::chrono::seconds(120));
    EXPECT_EQ(job["status"], "succeeded") << job.dump();
    EXPECT_EQ(job["attempts"], 1) << id;
  }
  done = true;
  health.join();
  EXPECT_EQ(health_bad.load(), 0);
  EXPECT_GT(health_ok.load(), 0);
  std::set<std::string> unique(ids.begin(), ids.end());
  EXPECT_EQ(unique.size(), ids.size());
  s.stop();
  // Each job was completed by exactly one attempt of one worker.
  std::string log = read_file(s.log());
  for (const auto& id : ids) {
    EXPECT_EQ(count(log, "job " + id + " attempt 1 succeeded"), 1u) << id;
  }
  EXPECT_EQ(count(log, " succeeded in "), ids.size());
}

TEST_F(ServerResilienceTest, ThreeServerKillsDuringOneJobDoNotFailIt) {
  // Regression: each server death used up an attempt ("attempt 3 of 3 was interrupted").
  ServerProcess s(dir_ / "data", {"--workers", "1", "--lease-seconds", "2"});
  std::string id;
  {
    auto cli = s.client();
    auto r = upload(cli, sphere_, "sphere.obj", R"({"points":60000})");
    ASSERT_TRUE(r);
    id = parse_json(r)["id"];
  }
  for (int kill = 0; kill < 3; ++kill) {
    auto cli = s.client();
    ASSERT_TRUE(wait_until(
        [&] {
          auto j = parse_json(cli.Get(("/v1/jobs/" + id).c_str()));
          return j.value("status", "") == "running" && j["progress"]["stage"] != "claimed";
        },
        std::chrono::seconds(30)))
        << "kill " << kill;
    s.kill_hard();
    s.start();
  }
  nlohmann::json job = wait_for_job(s, id, std::chrono::seconds(90));
  EXPECT_EQ(job["status"], "succeeded") << job.dump();
  EXPECT_EQ(job["attempts"], 4);
}

TEST_F(ServerResilienceTest, MigrateOnlyPreparesTheStoreAndExits) {
  std::vector<std::string> args = {STIPPLE_SERVER_BIN, "--data", (dir_ / "data").string(),
                                   "--migrate-only"};
  std::vector<std::string> store = test_store_for(dir_ / "data");
  args.insert(args.end(), store.begin(), store.end());
  EXPECT_EQ(run_program(args, dir_ / "migrate.log"), 0) << read_file(dir_ / "migrate.log");
  EXPECT_EQ(read_file(dir_ / "migrate.log").find("listening"), std::string::npos);
  // The migrated store serves at once.
  ServerProcess s(dir_ / "data", {"--workers", "0"});
  EXPECT_EQ(parse_json(s.client().Get("/healthz"))["status"], "ok");
}

TEST_F(ServerResilienceTest, RefusesADataFolderWhoseDatabaseWasDeleted) {
  if (testing_postgresql()) GTEST_SKIP() << "deletes the SQLite database";
  std::string id;
  {
    ServerProcess s(dir_ / "data", {"--workers", "0"});
    auto cli = s.client();
    auto r = upload(cli, ico_, "ico.obj", R"({"points":2000})");
    ASSERT_TRUE(r);
    id = parse_json(r)["id"];
  }
  for (const char* f : {"stipple.db", "stipple.db-wal", "stipple.db-shm"}) {
    fs::remove(dir_ / "data" / f);
  }
  // Regression: the server started empty and healthy, the old job folders orphaned.
  std::vector<std::string> args = {STIPPLE_SERVER_BIN, "--host", "127.0.0.1", "--port", "0",
                                   "--data", (dir_ / "data").string(), "--workers", "0"};
  pid_t pid = spawn_logged(args, dir_ / "refused.log");
  int status = -1;
  bool exited = wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; },
                           std::chrono::seconds(15));
  if (!exited) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  ASSERT_TRUE(exited) << "the server started on a folder of orphaned jobs";
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2);
  std::string why = read_file(dir_ / "refused.log");
  EXPECT_NE(why.find("1 job folders its job store does not know"), std::string::npos) << why;
  EXPECT_NE(why.find("--quarantine-orphans"), std::string::npos) << why;
  EXPECT_TRUE(fs::exists(dir_ / "data" / "jobs" / id));
  // The recovery flag moves them aside and starts.
  ServerProcess s(dir_ / "data", {"--workers", "0", "--quarantine-orphans"});
  EXPECT_TRUE(fs::exists(dir_ / "data" / "orphaned" / id));
  EXPECT_FALSE(fs::exists(dir_ / "data" / "jobs" / id));
}

TEST_F(ServerResilienceTest, HealthzIsUnhealthyWhileTheDiskIsFull) {
  ScopedTmpfs disk(dir_ / "disk", 8 << 20);
  if (!disk.available()) GTEST_SKIP() << "cannot mount a tmpfs here (needs CAP_SYS_ADMIN)";
  ServerProcess s(disk.dir() / "data", {"--workers", "0"});
  auto cli = s.client();
  disk.fill();
  // Regression: /healthz said "ok" while every upload failed.
  auto r = cli.Get("/healthz");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  disk.unfill();
  r = cli.Get("/healthz");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
}

TEST_F(ServerResilienceTest, HealthzIsUnhealthyWhileTheDatabaseIsReadOnly) {
  if (testing_postgresql()) GTEST_SKIP() << "freezes the SQLite database file";
  ServerProcess s(dir_ / "data", {"--workers", "0"});
  auto cli = s.client();
  std::vector<fs::path> frozen;
  for (const char* name : {"stipple.db", "stipple.db-wal"}) {
    if (set_immutable(dir_ / "data" / name, true)) frozen.push_back(dir_ / "data" / name);
  }
  if (frozen.size() != 2) {
    for (const auto& p : frozen) set_immutable(p, false);
    GTEST_SKIP() << "cannot set the immutable attribute here";
  }
  auto r = cli.Get("/healthz");
  for (const auto& p : frozen) set_immutable(p, false);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  r = cli.Get("/healthz");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
}

}  // namespace
}  // namespace stipple::test
