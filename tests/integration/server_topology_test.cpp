// Many hosts on one queue (issue 12), over real processes: a 200 MB upload streams through the
// server in bounded memory; with PostgreSQL, API servers and workers that share nothing but the
// database URL (each its own data folder) serve each other's uploads and results, byte-identical
// to `stipple build`; a worker paused past its lease (SIGSTOP) cannot publish when it resumes;
// a server started before its database says "starting" until it can reach it, or gives up.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <fstream>

#include "mesh_generators.h"
#include "server_process.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;

// A field of /proc/<pid>/status in KiB ("VmRSS", "VmHWM"); -1 when unreadable.
int64_t proc_status_kib(pid_t pid, const std::string& field) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.starts_with(field + ":")) return std::stoll(line.substr(field.size() + 1));
  }
  return -1;
}

class ServerTopologyTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("topology"); }
  void TearDown() override {
    for (pid_t p : workers_) {
      kill(p, SIGCONT);
      kill(p, SIGKILL);
      waitpid(p, nullptr, 0);
    }
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // A stipple-worker process with its own data folder `name`, on the server's store.
  pid_t start_worker(const ServerProcess& s, const std::string& name,
                     const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {
        STIPPLE_WORKER_BIN, "--data", (dir_ / name).string(), "--id", name, "--poll-ms", "50"};
    args.insert(args.end(), s.store_args().begin(), s.store_args().end());
    args.insert(args.end(), extra.begin(), extra.end());
    pid_t pid = spawn_logged(args, dir_ / (name + ".log"));
    workers_.push_back(pid);
    return pid;
  }
  fs::path dir_;
  std::vector<pid_t> workers_;
};

TEST_F(ServerTopologyTest, UploadOf200MBGrowsServerMemoryByAtMost64MB) {
  ServerProcess s(dir_ / "data", {"--workers", "0", "--max-upload", "256M"});
  const int64_t rss_before = proc_status_kib(s.pid(), "VmRSS");
  ASSERT_GT(rss_before, 0);
  // 200 MB of OBJ vertices, made while sending: neither side holds the whole mesh.
  const std::string line = "v 0.1234567 0.2345678 0.3456789\n";
  const size_t total = size_t(200) << 20;
  auto cli = s.client();
  cli.set_write_timeout(120, 0);
  cli.set_read_timeout(120, 0);
  std::string block;
  while (block.size() < (64u << 10)) block += line;
  auto r = cli.Post(
      "/v1/jobs?format=obj", total,
      [&](size_t offset, size_t length, httplib::DataSink& sink) {
        size_t at = offset % line.size();  // continue the line pattern where it stopped
        size_t n = std::min(length, block.size() - at);
        return sink.write(block.data() + at, std::min(n, total - offset));
      },
      "model/obj");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  ASSERT_EQ(r->status, 202) << r->body;
  const int64_t peak = proc_status_kib(s.pid(), "VmHWM");
  const int64_t growth_mb = (peak - rss_before) / 1024;
  RecordProperty("rss_growth_mb", std::to_string(growth_mb));
  std::printf("server RSS %lld KiB before, peak %lld KiB: growth %lld MB\n",
              static_cast<long long>(rss_before), static_cast<long long>(peak),
              static_cast<long long>(growth_mb));
  EXPECT_LE(growth_mb, 64);
  std::string id = parse_json(r)["id"];
  auto job = parse_json(cli.Get(("/v1/jobs/" + id).c_str()));
  EXPECT_EQ(job["status"], "queued") << job.dump();
}

TEST_F(ServerTopologyTest, HostsSharingOnlyTheDatabaseServeEachOthersFiles) {
  if (!testing_postgresql()) GTEST_SKIP() << "hosts without a shared disk need PostgreSQL";
  ServerProcess a(dir_ / "api-a", {"--workers", "0"});
  write_obj(make_icosphere(2), dir_ / "sphere.obj");
  auto ca = a.client();
  auto r = upload(ca, read_file(dir_ / "sphere.obj"), "sphere.obj", R"({"points":2000,"seed":7})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  std::string id = parse_json(r)["id"];
  start_worker(a, "worker-host");
  // Server B: its own folder (no copy of anything), the same database.
  ServerProcess b(dir_ / "api-b", {"--workers", "0", "--store", a.store_args().at(1)});
  auto job = wait_for_job(b, id);
  ASSERT_EQ(job["status"], "succeeded") << job.dump() << read_file(dir_ / "worker-host.log");
  ASSERT_EQ(run_program({STIPPLE_CLI_BIN, "build", (dir_ / "sphere.obj").string(), "-o",
                         (dir_ / "cli").string(), "--points", "2000", "--seed", "7"},
                        dir_ / "cli.log"),
            0)
      << read_file(dir_ / "cli.log");
  auto cb = b.client();
  for (const char* name : {"hierarchy.drc", "mesh.drc", "hierarchy.ply"}) {
    auto d = cb.Get(("/v1/jobs/" + id + "/" + name).c_str());
    ASSERT_TRUE(d);
    ASSERT_EQ(d->status, 200) << name << ": " << d->body;
    EXPECT_EQ(d->body, read_file(dir_ / "cli" / name)) << name << " differs from stipple build";
    auto part = cb.Get(("/v1/jobs/" + id + "/" + name).c_str(), {{"Range", "bytes=0-9"}});
    ASSERT_TRUE(part);
    EXPECT_EQ(part->status, 206);
    EXPECT_EQ(part->body, d->body.substr(0, 10));
    auto again = cb.Get(("/v1/jobs/" + id + "/" + name).c_str(),
                        {{"If-None-Match", d->get_header_value("ETag")}});
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, 304);
  }
  EXPECT_FALSE(fs::exists(dir_ / "api-b" / "jobs" / id / "input.obj"))
      << "server B never needed the upload";
  auto metrics = cb.Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_NE(metrics->body.find("stipple_worker_heartbeat_age_seconds{worker=\"worker-host\""),
            std::string::npos)
      << "a worker of another host shows in /metrics:\n"
      << metrics->body;
}

TEST_F(ServerTopologyTest, WorkerPausedPastItsLeaseCannotPublishWhenResumed) {
  ServerProcess s(dir_ / "data", {"--workers", "0", "--lease-seconds", "2"});
  write_obj(make_icosphere(2), dir_ / "sphere.obj");
  auto cli = s.client();
  auto r = upload(cli, read_file(dir_ / "sphere.obj"), "sphere.obj", R"({"points":60000})");
  ASSERT_TRUE(r);
  std::string id = parse_json(r)["id"];
  auto job_json = [&] { return parse_json(cli.Get(("/v1/jobs/" + id).c_str())); };
  // Same data folder as the server for SQLite (one host); its own folder for PostgreSQL.
  const std::string folder = testing_postgresql() ? "paused-host" : "data";
  pid_t paused =
      start_worker(s, "paused-host", {"--lease-seconds", "2", "--data", (dir_ / folder).string()});
  ASSERT_TRUE(wait_until([&] { return job_json().value("status", "") == "running"; },
                         std::chrono::seconds(20)));
  ASSERT_EQ(kill(paused, SIGSTOP), 0);
  const int first_attempt = job_json()["attempts"];
  // A second worker takes the job over once the lease has run out, and finishes it.
  start_worker(s, "rescuer",
               {"--lease-seconds", "30", "--data",
                (dir_ / (testing_postgresql() ? "rescuer" : "data")).string()});
  nlohmann::json done = wait_for_job(s, id);
  ASSERT_EQ(done["status"], "succeeded") << done.dump();
  EXPECT_EQ(done["attempts"], first_attempt + 1);
  const std::string result_before = done["result"].dump();

  const fs::path log = dir_ / "paused-host.log";
  const size_t log_at_resume = read_file(log).size();
  ASSERT_EQ(kill(paused, SIGCONT), 0);
  // Resumed, it reports on the job (stopped by its lost lease, or its output refused).
  ASSERT_TRUE(
      wait_until([&] { return read_file(log).find(id, log_at_resume) != std::string::npos; },
                 std::chrono::seconds(30)))
      << read_file(log);
  nlohmann::json after = job_json();
  EXPECT_EQ(after["status"], "succeeded");
  EXPECT_EQ(after["attempts"], first_attempt + 1);
  EXPECT_EQ(after["result"].dump(), result_before) << "the late attempt changed the result";
  EXPECT_EQ(read_file(log).find("attempt " + std::to_string(first_attempt) + " succeeded"),
            std::string::npos);
}

// A stipple-server on `store_url` with no workers, whatever its store does; its pid.
pid_t spawn_server(const fs::path& dir, const std::string& store_url,
                   const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {STIPPLE_SERVER_BIN,
                                   "--port",
                                   "0",
                                   "--port-file",
                                   (dir / "port").string(),
                                   "--data",
                                   (dir / "data").string(),
                                   "--workers",
                                   "0",
                                   "--store",
                                   store_url};
  args.insert(args.end(), extra.begin(), extra.end());
  return spawn_logged(args, dir / "server.log");
}

// The port of a stipple-server once it has bound it (its --port-file); 0 after 15 s.
int port_of(const fs::path& dir) {
  int port = 0;
  wait_until([&] { return bool(std::ifstream(dir / "port") >> port); }, std::chrono::seconds(15));
  return port;
}

// A loopback port nobody listens on (bound and closed again).
int closed_port() {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  bind(fd, reinterpret_cast<sockaddr*>(&a), len);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

int count_lines_with(const std::string& text, const std::string& part) {
  std::istringstream in(text);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.find(part) != std::string::npos;
  return n;
}

TEST_F(ServerTopologyTest, ServerStartedBeforeItsDatabaseSaysStartingUntilItIsUp) {
  if (!testing_postgresql()) GTEST_SKIP() << "runs in the PostgreSQL pass (its own server)";
  PgTestServer pg;
  if (!pg.available()) GTEST_SKIP() << "PostgreSQL is not installed";
  // The database runs as nobody when the tests run as root: it must reach its folder.
  fs::permissions(dir_, fs::perms::others_exec | fs::perms::group_exec, fs::perm_options::add);
  pg.start(dir_ / "pg");  // initdb and a port of its own, then down until the server waits
  pg.stop();
  pid_t pid = spawn_server(dir_, pg.url());
  workers_.push_back(pid);  // killed at the end whatever happens
  httplib::Client cli("127.0.0.1", port_of(dir_));
  cli.set_read_timeout(5, 0);
  auto h = cli.Get("/healthz");
  ASSERT_TRUE(h) << read_file(dir_ / "server.log");
  EXPECT_EQ(h->status, 503);
  EXPECT_EQ(nlohmann::json::parse(h->body, nullptr, false).value("status", ""), "starting");
  EXPECT_EQ(h->get_header_value("Retry-After"), "1");
  auto jobs = cli.Get("/v1/jobs");
  ASSERT_TRUE(jobs);
  EXPECT_EQ(jobs->status, 503);
  EXPECT_EQ(jobs->get_header_value("Content-Type"), "application/problem+json");
  ASSERT_TRUE(wait_until(
      [&] { return count_lines_with(read_file(dir_ / "server.log"), "not reachable") >= 2; },
      std::chrono::seconds(10)));

  pg.restart();  // the same port: the database comes up late
  ASSERT_TRUE(wait_until(
      [&] {
        auto r = cli.Get("/healthz");
        return r && r->status == 200;
      },
      std::chrono::seconds(30)))
      << read_file(dir_ / "server.log");
  auto listed = cli.Get("/v1/jobs");
  ASSERT_TRUE(listed);
  EXPECT_EQ(listed->status, 200);
  const std::string log = read_file(dir_ / "server.log");
  EXPECT_GE(count_lines_with(log, "stipple-server: job store not reachable (attempt 1; next in"), 1)
      << log;
  EXPECT_EQ(count_lines_with(log, "gave up"), 0) << log;
}

TEST_F(ServerTopologyTest, ServerGivesUpOnAnUnreachableDatabaseWithOneLineAndStatus1) {
  const std::string url = "postgresql://stipple@127.0.0.1:" + std::to_string(closed_port()) +
                          "/postgres?connect_timeout=2";
  const auto t0 = Clock::now();
  pid_t pid = spawn_server(dir_, url, {"--store-wait-seconds", "2"});
  int status = 0;
  waitpid(pid, &status, 0);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::string log = read_file(dir_ / "server.log");
  ASSERT_TRUE(WIFEXITED(status)) << log;
  EXPECT_EQ(WEXITSTATUS(status), 1) << log;
  EXPECT_GE(seconds, 2.0);
  EXPECT_LT(seconds, 10.0);
  EXPECT_EQ(count_lines_with(log, "stipple-server: gave up on the job store after"), 1) << log;
  EXPECT_GE(count_lines_with(log, "not reachable (attempt"), 2) << log;
}

TEST_F(ServerTopologyTest, ServerWaitingForItsDatabaseStopsAtOnceOnSigterm) {
  const std::string url =
      "postgresql://stipple@127.0.0.1:" + std::to_string(closed_port()) + "/postgres";
  pid_t pid = spawn_server(dir_, url);
  ASSERT_GT(port_of(dir_), 0);
  const auto t0 = Clock::now();
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 5.0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << read_file(dir_ / "server.log");
}

}  // namespace
}  // namespace stipple::test
