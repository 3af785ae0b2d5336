// Issue 15, acceptance 2, as a bounded test: with 500 half-sent heads and 500 idle connections
// open, or with 1,000 open event streams, /healthz still answers at once and a normal upload
// still succeeds. The bound here is generous for a loaded CI machine; tests/bench/http_abuse.py
// measures the latencies themselves (docs/BENCHMARKS.md).
#include <sys/resource.h>

#include <gtest/gtest.h>

#include <algorithm>

#include "mesh_generators.h"
#include "raw_client.h"
#include "server_process.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

constexpr milliseconds kCiBound{1000};

void raise_fd_limit(rlim_t want) {
  rlimit r{};
  getrlimit(RLIMIT_NOFILE, &r);
  if (r.rlim_cur < want) {
    r.rlim_cur = std::min(want, r.rlim_max);
    setrlimit(RLIMIT_NOFILE, &r);
  }
}

class ServerLoadTest : public ::testing::Test {
 protected:
  void SetUp() override {
    raise_fd_limit(8192);
    dir_ = make_temp_dir("load");
    // Long head and idle timeouts: the slow clients stay open for the whole test.
    server_ = std::make_unique<ServerProcess>(
        dir_ / "data", std::vector<std::string>{"--workers", "0", "--head-timeout-ms", "120000",
                                                "--idle-timeout-ms", "120000"});
  }
  void TearDown() override {
    server_.reset();
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // The slowest of five /healthz calls, each on a fresh connection.
  milliseconds slowest_healthz() {
    milliseconds worst{0};
    for (int i = 0; i < 5; ++i) {
      auto cli = server_->client();
      auto t0 = Clock::now();
      auto r = cli.Get("/healthz");
      auto took = std::chrono::duration_cast<milliseconds>(Clock::now() - t0);
      EXPECT_TRUE(r && r->status == 200);
      worst = std::max(worst, took);
    }
    return worst;
  }
  // Waits until the server has accepted at least `n` connections (its /metrics gauge).
  bool accepted(int n) {
    auto cli = server_->client();
    return wait_until(
        [&] {
          auto m = cli.Get("/metrics");
          size_t at = m ? m->body.find("\nstipple_http_connections ") : std::string::npos;
          return at != std::string::npos && std::stoi(m->body.substr(at + 26)) >= n;
        },
        std::chrono::seconds(60));
  }
  int upload_status(int seed) {
    write_obj(make_icosahedron(), dir_ / "i.obj");
    auto cli = server_->client();
    auto r =
        upload(cli, read_file(dir_ / "i.obj"), "i.obj", "{\"seed\":" + std::to_string(seed) + "}");
    return r ? r->status : -1;
  }

  fs::path dir_;
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(ServerLoadTest, HalfHeadsAndIdleConnectionsDoNotDelayHealthOrUploads) {
  std::vector<RawConn> conns;
  for (int i = 0; i < 1000; ++i) {
    conns.emplace_back(server_->port());
    ASSERT_TRUE(conns.back().ok()) << i;
    if (i % 2 == 0) conns.back().send_all("POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Le");
  }
  ASSERT_TRUE(accepted(1000));
  milliseconds worst = slowest_healthz();
  EXPECT_LT(worst, kCiBound) << "slowest /healthz with 1000 slow clients: " << worst.count();
  EXPECT_EQ(upload_status(1), 202);
  std::printf("healthz with 500 half heads + 500 idle: slowest of 5 = %lld ms\n",
              static_cast<long long>(worst.count()));
}

TEST_F(ServerLoadTest, AThousandEventStreamsDoNotDelayHealthOrUploads) {
  ASSERT_EQ(upload_status(2), 202);
  std::string id = parse_json(server_->client().Get("/v1/jobs"))["jobs"][0]["id"];
  std::vector<RawConn> streams;
  std::string get = "GET /v1/jobs/" + id + "/events HTTP/1.1\r\nHost: x\r\n\r\n";
  for (int i = 0; i < 1000; ++i) {
    streams.emplace_back(server_->port());
    ASSERT_TRUE(streams.back().ok()) << i;
    streams.back().send_all(get);
  }
  int open = 0;
  for (RawConn& s : streams)
    open += s.read_until("event: job", milliseconds(20000)).find("event: job") != std::string::npos;
  EXPECT_EQ(open, 1000) << "streams that got their first event";
  milliseconds worst = slowest_healthz();
  EXPECT_LT(worst, kCiBound) << "slowest /healthz with 1000 streams: " << worst.count();
  EXPECT_EQ(upload_status(3), 202);
  std::printf("healthz with 1000 event streams: slowest of 5 = %lld ms\n",
              static_cast<long long>(worst.count()));
}

}  // namespace
}  // namespace stipple::test
