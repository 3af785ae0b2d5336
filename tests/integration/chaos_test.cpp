// Chaos on one PostgreSQL (issue 12, acceptance 2), over real processes: 2 API servers and 3
// workers, each with its own data folder (no shared disk); workers killed with SIGKILL while they
// hold jobs (and restarted, as a process manager would), each API server killed once, and the
// database restarted once, mid-run. Every job must end succeeded exactly once with the bytes of
// `stipple build`, and a client following /events through a server kill must see its job finish
// after reconnecting with Last-Event-ID. Sized for CI by default; tests/bench/chaos.sh runs the
// issue's full size (STIPPLE_CHAOS_JOBS=60, STIPPLE_CHAOS_WORKER_KILLS=20).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <random>
#include <thread>

#include "mesh_generators.h"
#include "pg_test_server.h"
#include "server_process.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

// Three worker slots; a killed worker is started again under a new id, as systemd would.
class WorkerPool {
 public:
  WorkerPool(fs::path dir, std::string url) : dir_(std::move(dir)), url_(std::move(url)) {
    for (int i = 0; i < 3; ++i) start(i);
  }
  ~WorkerPool() {
    for (pid_t p : pids_) {
      kill(p, SIGKILL);
      waitpid(p, nullptr, 0);
    }
  }
  // True when slot `i` holds a job now (its log's last claim has no outcome after it).
  bool busy(int i) const {
    std::string log = read_file(log_of(i));
    size_t claim = log.rfind("claimed job");
    if (claim == std::string::npos) return false;
    for (const char* end : {" succeeded in ", " failed: ", " stopped", ": ready on", "discarded"}) {
      size_t at = log.rfind(end);
      if (at != std::string::npos && at > claim) return false;
    }
    return true;
  }
  void kill_and_restart(int i) {
    kill(pids_[size_t(i)], SIGKILL);
    waitpid(pids_[size_t(i)], nullptr, 0);
    start(i);
  }
  std::string all_logs() const {
    std::string s;
    for (int i = 0; i < 3; ++i) s += read_file(log_of(i));
    return s;
  }

 private:
  fs::path log_of(int i) const { return dir_ / ("worker-" + std::to_string(i) + ".log"); }
  void start(int i) {
    // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "w" + s + "-" + t here.
    std::string id = "w";
    id.append(std::to_string(i)).append("-").append(std::to_string(generation_++));
    pid_t pid = spawn_logged(
        {STIPPLE_WORKER_BIN, "--data", (dir_ / ("host-w" + std::to_string(i))).string(), "--store",
         url_, "--id", id, "--lease-seconds", "3", "--poll-ms", "100", "--threads", "1"},
        log_of(i));
    if (pids_.size() <= size_t(i)) pids_.resize(size_t(i) + 1);
    pids_[size_t(i)] = pid;
  }
  fs::path dir_;
  std::string url_;
  std::vector<pid_t> pids_;
  int generation_ = 0;
};

// Follows one job's /events, moving to the other server whenever a stream breaks, resuming
// with Last-Event-ID; `finished` once it read the job's succeeded event.
class EventFollower {
 public:
  EventFollower(std::vector<const ServerProcess*> servers, std::string id)
      : servers_(std::move(servers)), id_(std::move(id)), thread_([this] { run(); }) {}
  ~EventFollower() {
    stop_ = true;
    thread_.join();
  }
  std::atomic<bool> connected{false}, finished{false};
  std::atomic<int> reconnects{0};

 private:
  void run() {
    std::string last_id;
    for (size_t turn = 0; !stop_ && !finished; ++turn) {
      const ServerProcess* s = servers_[turn % servers_.size()];
      if (s->pid() <= 0) continue;
      httplib::Client cli("127.0.0.1", s->port());
      cli.set_read_timeout(20, 0);  // the server sends a keep-alive every 15 s
      httplib::Headers h;
      if (!last_id.empty()) h.emplace("Last-Event-ID", last_id);
      std::string buf;
      bool got_data = false;
      auto r = cli.Get(("/v1/jobs/" + id_ + "/events").c_str(), h, [&](const char* data, size_t n) {
        buf.append(data, n);
        got_data = true;
        connected = true;
        for (size_t nl; (nl = buf.find("\n\n")) != std::string::npos;) {
          std::string ev = buf.substr(0, nl);
          buf.erase(0, nl + 2);
          size_t at = ev.find("id: ");
          if (at != std::string::npos) {
            last_id = ev.substr(at + 4, ev.find('\n', at) - at - 4);
          }
          if (ev.find("\"status\":\"succeeded\"") != std::string::npos) {
            finished = true;
          }
        }
        return !stop_.load();
      });
      // A stream that delivered events after an earlier one broke: a reconnection.
      if (got_data && streams_++ > 0) ++reconnects;
      if (!r) std::this_thread::sleep_for(std::chrono::milliseconds(100));  // server away
    }
  }
  std::vector<const ServerProcess*> servers_;
  std::string id_;
  std::atomic<bool> stop_{false};
  int streams_ = 0;
  std::thread thread_;
};

class ChaosTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!pg_.available()) GTEST_SKIP() << "PostgreSQL 15 binaries not found";
    dir_ = make_temp_dir("chaos");
    // The database runs as `nobody` when we are root: it must be able to pass through.
    fs::permissions(dir_, fs::perms::others_exec | fs::perms::group_exec, fs::perm_options::add);
    pg_.start(dir_ / "pg");
    url_ = create_test_database(pg_.url());
  }
  void TearDown() override {
    if (!HasFailure() && !dir_.empty()) fs::remove_all(dir_);
  }
  // The meshes and options of the run: different meshes and seeds, so no two jobs share a key.
  void make_inputs(int n) {
    const std::vector<std::pair<std::string, TriangleMesh>> meshes = {
        {"sphere", make_icosphere(2)},
        {"torus", make_torus(1.0, 0.35, 24, 12)},
        {"cube", make_cube(4)},
        {"knot", make_torus_knot(0.2, 64, 8)}};
    for (const auto& [name, m] : meshes) write_obj(m, dir_ / (name + ".obj"));
    for (int i = 0; i < n; ++i) {
      inputs_.push_back({meshes[size_t(i) % meshes.size()].first, 100 + i});
    }
  }
  std::string cli_drc(int i) {
    fs::path out = dir_ / ("cli-" + std::to_string(i));
    const auto& [mesh, seed] = inputs_[size_t(i)];
    int rc = run_program({STIPPLE_CLI_BIN, "build", (dir_ / (mesh + ".obj")).string(), "-o",
                          out.string(), "--points", "6000", "--seed", std::to_string(seed)},
                         dir_ / "cli.log");
    return rc == 0 ? read_file(out / "hierarchy.drc") : "cli failed";
  }
  // Submits job i to `s` (retried through the other server while one is down: the
  // Idempotency-Key makes a retry return the same job).
  std::string submit(ServerProcess& s, ServerProcess& other, int i) {
    const auto& [mesh, seed] = inputs_[size_t(i)];
    std::string body = read_file(dir_ / (mesh + ".obj"));
    std::string opts = R"({"points":6000,"seed":)" + std::to_string(seed) + "}";
    for (int tries = 0; tries < 50; ++tries) {
      ServerProcess& to = (tries % 2 == 0 && s.pid() > 0) ? s : other;
      auto cli = to.client();
      auto r = upload(cli, body, mesh + ".obj", opts,
                      {{"Idempotency-Key", "chaos-" + std::to_string(i)}});
      if (r && (r->status == 202 || r->status == 200)) return parse_json(r)["id"];
    }
    return "";
  }
  PgTestServer pg_;
  fs::path dir_;
  std::string url_;
  std::vector<std::pair<std::string, int>> inputs_;
};

TEST_F(ChaosTest, KilledWorkersServersAndADatabaseRestartLoseAndDuplicateNoJob) {
  const int jobs = env_int("STIPPLE_CHAOS_JOBS", 12);
  const int kills = env_int("STIPPLE_CHAOS_WORKER_KILLS", 6);
  make_inputs(jobs);
  const std::vector<std::string> flags = {"--workers",       "0", "--store", url_,
                                          "--lease-seconds", "3"};
  ServerProcess a(dir_ / "api-a", flags), b(dir_ / "api-b", flags);
  std::vector<std::string> ids;
  for (int i = 0; i < jobs; ++i) ids.push_back(submit(i % 2 ? b : a, i % 2 ? a : b, i));
  const auto t0 = Clock::now();
  WorkerPool workers(dir_, url_);
  EventFollower follower({&a, &b}, ids.back());  // the last job: it finishes late
  ASSERT_TRUE(wait_until([&] { return follower.connected.load(); }, std::chrono::seconds(20)));

  std::mt19937 rng(12);
  int worker_kills = 0, server_kills = 0, db_restarts = 0;
  auto all_done = [&] {
    auto cli = (a.pid() > 0 ? a : b).client();
    auto list = parse_json(cli.Get("/v1/jobs?limit=100"));
    if (!list.contains("jobs")) return false;
    for (const auto& j : list["jobs"]) {
      if (j["status"] != "succeeded" && j["status"] != "failed") return false;
    }
    return list["jobs"].size() == size_t(jobs);
  };
  while (worker_kills < kills) {
    int victim = -1;
    // A worker holding a job, chosen at random (bounded wait; the run may end first).
    bool found = wait_until(
        [&] {
          std::vector<int> busy;
          for (int i = 0; i < 3; ++i)
            if (workers.busy(i)) busy.push_back(i);
          if (!busy.empty()) victim = busy[rng() % busy.size()];
          return victim >= 0 || all_done();
        },
        std::chrono::seconds(60));
    if (!found || victim < 0) break;
    workers.kill_and_restart(victim);
    ++worker_kills;
    if (worker_kills == 1 || worker_kills == std::max(2, 2 * kills / 3)) {
      ServerProcess& s = worker_kills == 1 ? a : b;
      s.kill_hard();  // SIGKILL
      ++server_kills;
      s.start();
    }
    if (worker_kills == std::max(2, kills / 3) && db_restarts == 0) {
      pg_.restart();
      ++db_restarts;
    }
  }
  ASSERT_TRUE(wait_until(all_done, std::chrono::seconds(300))) << workers.all_logs();
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_GE(worker_kills, std::min(kills, 3)) << "too few kills landed on running jobs";
  EXPECT_EQ(server_kills, kills >= 2 ? 2 : 1);
  EXPECT_EQ(db_restarts, 1);

  const std::string logs = workers.all_logs();
  auto cli = a.client();
  for (int i = 0; i < jobs; ++i) {
    auto job = parse_json(cli.Get(("/v1/jobs/" + ids[size_t(i)]).c_str()));
    ASSERT_EQ(job["status"], "succeeded") << job.dump();
    size_t published = 0;
    for (size_t p = logs.find("job " + ids[size_t(i)]); p != std::string::npos;
         p = logs.find("job " + ids[size_t(i)], p + 1)) {
      size_t eol = logs.find('\n', p);
      if (logs.substr(p, eol - p).find(" succeeded in ") != std::string::npos) ++published;
    }
    EXPECT_EQ(published, 1u) << "job " << i << " published " << published << " times";
    auto drc =
        (i % 2 ? b : a).client().Get(("/v1/jobs/" + ids[size_t(i)] + "/hierarchy.drc").c_str());
    ASSERT_TRUE(drc);
    EXPECT_EQ(drc->body, cli_drc(i)) << "job " << i << " differs from stipple build";
  }
  EXPECT_TRUE(wait_until([&] { return follower.finished.load(); }, std::chrono::seconds(30)))
      << "the /events client did not see its job finish";
  EXPECT_GE(follower.reconnects.load(), 1);
  std::printf(
      "chaos: %d jobs, %d worker kills, %d server kills, %d database restarts, "
      "%d event-stream reconnects, %.1f s\n",
      jobs, worker_kills, server_kills, db_restarts, follower.reconnects.load(), seconds);
}

}  // namespace
}  // namespace stipple::test
