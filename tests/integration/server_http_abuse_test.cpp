// stipple-server against hostile clients, over raw sockets on 127.0.0.1 (issue 15): cut-off and
// ambiguous bodies, requests hidden in refused bodies, header floods, slow and idle clients,
// many event streams, a second server on a taken port.
#include <sys/resource.h>

#include <gtest/gtest.h>

#include "mesh_generators.h"
#include "raw_client.h"
#include "server_process.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

constexpr milliseconds kAnswer{5000};  // a bound for answers that should come at once

class ServerHttpAbuseTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("abuse"); }
  void TearDown() override {
    server_.reset();
    if (!HasFailure()) fs::remove_all(dir_);
  }
  ServerProcess& start(std::vector<std::string> extra = {"--workers", "0"}) {
    server_ = std::make_unique<ServerProcess>(dir_ / "data", std::move(extra));
    return *server_;
  }
  std::string obj() {
    write_obj(make_icosphere(2), dir_ / "m.obj");
    return read_file(dir_ / "m.obj");
  }
  size_t job_count() { return parse_json(server_->client().Get("/v1/jobs"))["jobs"].size(); }

  fs::path dir_;
  std::unique_ptr<ServerProcess> server_;
};

std::string post_head(size_t length, const std::string& type = "model/obj",
                      const std::string& extra = "") {
  return "POST /v1/jobs?format=obj HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: " + type +
         "\r\nContent-Length: " + std::to_string(length) + "\r\n" + extra + "\r\n";
}

std::string form(const std::string& boundary, const std::vector<std::string>& meshes, bool closed) {
  std::string b;
  for (const std::string& m : meshes) {
    b += "--" + boundary +
         "\r\nContent-Disposition: form-data; name=\"mesh\"; filename=\"m.obj\"\r\n"
         "Content-Type: application/octet-stream\r\n\r\n" +
         m + "\r\n";
  }
  return b + (closed ? "--" + boundary + "--\r\n" : "");
}

TEST_F(ServerHttpAbuseTest, CutOffUploadsAreNeverQueued) {
  ServerProcess& s = start();
  std::string mesh = obj();
  const std::string bd = "xYzBoundary";
  std::string multipart = form(bd, {mesh}, true);
  struct Case {
    std::string what, head, body;
  } cases[] = {
      {"raw body", post_head(mesh.size()), mesh.substr(0, mesh.size() * 6 / 10)},
      {"multipart", post_head(multipart.size(), "multipart/form-data; boundary=" + bd),
       multipart.substr(0, multipart.size() * 6 / 10)},
  };
  for (const Case& c : cases) {
    RawConn conn(s.port());
    ASSERT_TRUE(conn.ok());
    ASSERT_TRUE(conn.send_all(c.head + c.body));
    conn.shutdown_write();  // the client is gone after 60% of what it declared
    std::string answer = conn.read_response(kAnswer);
    EXPECT_EQ(status_of(answer), 400) << c.what << ": " << answer;
  }
  // Every declared byte sent, but the form never closed: no job either.
  std::string open_form = form(bd, {mesh}, false);
  RawConn conn(s.port());
  conn.send_all(post_head(open_form.size(), "multipart/form-data; boundary=" + bd) + open_form);
  EXPECT_EQ(status_of(conn.read_response(kAnswer)), 400);
  EXPECT_EQ(job_count(), 0u);
  EXPECT_TRUE(fs::is_empty(dir_ / "data" / "tmp")) << "a partial upload was left behind";
}

TEST_F(ServerHttpAbuseTest, TwoMeshPartsAreRefusedNotConcatenated) {
  ServerProcess& s = start();
  std::string half = obj();
  std::string body = form("b0undary", {half, half}, true);
  RawConn conn(s.port());
  conn.send_all(post_head(body.size(), "multipart/form-data; boundary=b0undary") + body);
  std::string answer = conn.read_response(kAnswer);
  EXPECT_EQ(status_of(answer), 400) << answer;
  EXPECT_NE(answer.find("more than one 'mesh'"), std::string::npos) << answer;
  EXPECT_EQ(job_count(), 0u);
}

TEST_F(ServerHttpAbuseTest, AClientThatHalfClosesAfterItsRequestGetsTheAnswer) {
  ServerProcess& s = start();
  std::string mesh = obj();
  RawConn conn(s.port());
  conn.send_all(post_head(mesh.size()) + mesh);
  conn.shutdown_write();
  std::string answer = conn.read_response(kAnswer);
  EXPECT_EQ(status_of(answer), 202) << answer;
}

TEST_F(ServerHttpAbuseTest, ARequestHiddenInARefusedBodyIsNeverRun) {
  ServerProcess& s = start({"--workers", "0", "--token", "s3cret"});
  std::string hidden = "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  RawConn conn(s.port());
  conn.send_all(post_head(hidden.size()));
  std::string first = conn.read_response(kAnswer);  // answered from the head alone
  EXPECT_EQ(status_of(first), 401) << first;
  conn.send_all(hidden);  // the body, in a later segment as real clients send it
  std::string all = conn.read_until("", kAnswer);
  EXPECT_EQ(all.find("HTTP/1.1 200"), std::string::npos) << all;
}

TEST_F(ServerHttpAbuseTest, BadContentLengthsAnswer400AtOnce) {
  ServerProcess& s = start();
  for (const char* cl : {"-1", "1e3", "5, 6", "99999999999999999999999"}) {
    RawConn conn(s.port());
    auto t0 = Clock::now();
    conn.send_all("POST /v1/jobs?format=obj HTTP/1.1\r\nHost: x\r\nContent-Length: " +
                  std::string(cl) + "\r\n\r\nv 0 0 0\n");
    std::string answer = conn.read_response(kAnswer);
    EXPECT_EQ(status_of(answer), 400) << cl << ": " << answer;
    EXPECT_NE(answer.find("application/problem+json"), std::string::npos) << cl;
    EXPECT_LT(Clock::now() - t0, milliseconds(2000)) << cl;
    EXPECT_TRUE(conn.closed_by_server(kAnswer)) << cl;
  }
}

long rss_kb(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

TEST_F(ServerHttpAbuseTest, HeaderFloodsAreRefusedWithBoundedMemory) {
  ServerProcess& s = start();
  long before = rss_kb(s.pid());
  std::string many;
  for (int i = 0; i < 200; ++i) many += "X-F" + std::to_string(i) + ": y\r\n";
  RawConn fields(s.port());
  fields.send_all("GET /healthz HTTP/1.1\r\nHost: x\r\n" + many + "\r\n");
  EXPECT_EQ(status_of(fields.read_response(kAnswer)), 431);
  // Ten clients sending 5 MB header blocks each: refused early, the memory not kept.
  std::string flood = "GET /healthz HTTP/1.1\r\nHost: x\r\n";
  while (flood.size() < (5u << 20)) flood += "X-Flood: " + std::string(4000, 'a') + "\r\n";
  std::vector<std::thread> senders;
  std::vector<int> statuses(10, 0);
  for (int i = 0; i < 10; ++i) {
    senders.emplace_back([&, i] {
      RawConn c(s.port());
      c.send_all(flood);  // fails midway once the server closes: expected
      statuses[size_t(i)] = status_of(c.read_response(kAnswer));
    });
  }
  for (auto& t : senders) t.join();
  for (int st : statuses) EXPECT_EQ(st, 431);
  long after = rss_kb(s.pid());
  EXPECT_LT(after - before, 30 * 1024) << "RSS " << before << " kB -> " << after << " kB";
  EXPECT_EQ(s.client().Get("/healthz")->status, 200);
}

TEST_F(ServerHttpAbuseTest, ASlowHeadIsAnswered408AndClosed) {
  ServerProcess& s = start({"--workers", "0", "--head-timeout-ms", "300"});
  RawConn conn(s.port());
  conn.send_all("GET /healthz HTTP/1.1\r\nHost: x\r\n");  // and never the blank line
  std::string answer = conn.read_until("", kAnswer);
  EXPECT_EQ(status_of(answer), 408) << answer;
  EXPECT_TRUE(conn.closed_by_server(kAnswer));
}

TEST_F(ServerHttpAbuseTest, PipelinedRequestsOnOneConnectionAreEachAnswered) {
  ServerProcess& s = start();
  RawConn conn(s.port());
  std::string get = "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n";
  conn.send_all(get + get + get);
  std::string all = conn.read_until("", milliseconds(1500));  // kept alive: ends by deadline
  size_t n = 0;
  for (size_t at = all.find("HTTP/1.1 200"); at != std::string::npos;
       at = all.find("HTTP/1.1 200", at + 1)) {
    ++n;
  }
  EXPECT_EQ(n, 3u) << all;
}

// Counts the lines of an answer's head that start with `field`.
int count_fields(const std::string& answer, const std::string& field) {
  std::string head = answer.substr(0, answer.find("\r\n\r\n"));
  int n = 0;
  for (size_t at = head.find("\r\n" + field); at != std::string::npos;
       at = head.find("\r\n" + field, at + 1)) {
    ++n;
  }
  return n;
}

TEST_F(ServerHttpAbuseTest, RangesFollowRfc9110AndCannotAmplify) {
  ServerProcess& s = start({"--workers", "1"});
  auto r =
      upload(*std::make_unique<httplib::Client>(s.client()), obj(), "m.obj", R"({"points":2000})");
  ASSERT_TRUE(r && r->status == 202);
  nlohmann::json job = wait_for_job(s, parse_json(r)["id"]);
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  std::string url = job["links"]["hierarchy.drc"];
  auto cli = s.client();
  size_t size = cli.Get(url.c_str())->body.size();
  std::string sz = std::to_string(size);
  std::string copies = "bytes=0-" + std::to_string(size - 1);
  for (int i = 0; i < 15; ++i) copies += ",0-" + std::to_string(size - 1);
  auto many = cli.Get(url.c_str(), {{"Range", copies}});
  EXPECT_EQ(many->status, 206);
  EXPECT_EQ(many->body.size(), size) << "16 copies of one range coalesce into one";
  std::string flood = "bytes=0-0";
  for (int i = 0; i < 400; ++i) flood += ",0-0";
  auto over = cli.Get(url.c_str(), {{"Range", flood}});
  EXPECT_EQ(over->status, 200);
  EXPECT_EQ(over->body.size(), size) << "over the range bound: the whole file, once";
  auto clipped = cli.Get(url.c_str(), {{"Range", "bytes=0-999999"}});
  EXPECT_EQ(clipped->status, 206);
  EXPECT_EQ(clipped->get_header_value("Content-Range"),
            "bytes 0-" + std::to_string(size - 1) + "/" + sz);
  auto items = cli.Get(url.c_str(), {{"Range", "items=0-5"}});
  EXPECT_EQ(items->status, 200) << "an unknown unit is ignored";
  auto two = cli.Get(url.c_str(), {{"Range", "bytes=0-1,10-12"}});
  EXPECT_EQ(two->status, 206);
  EXPECT_NE(two->get_header_value("Content-Type").find("multipart/byteranges"), std::string::npos);
  EXPECT_NE(two->body.find("Content-Range: bytes 10-12/" + sz), std::string::npos) << two->body;
  RawConn raw(s.port());
  raw.send_all("GET " + url + " HTTP/1.1\r\nHost: x\r\nRange: bytes=" + sz + "-\r\n\r\n");
  std::string past = raw.read_response(kAnswer);
  EXPECT_EQ(status_of(past), 416) << past;
  EXPECT_EQ(count_fields(past, "Content-Range:"), 1) << past;
  EXPECT_NE(past.find("\r\nContent-Range: bytes */" + sz + "\r\n"), std::string::npos) << past;
}

TEST_F(ServerHttpAbuseTest, ASecondServerOnATakenPortRefusesToStart) {
  ServerProcess& s = start();
  fs::path log = dir_ / "second.log";
  pid_t pid =
      spawn_logged({STIPPLE_SERVER_BIN, "--host", "127.0.0.1", "--port", std::to_string(s.port()),
                    "--data", (dir_ / "data2").string(), "--workers", "0"},
                   log);
  int status = 0;
  bool exited =
      wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; }, std::chrono::seconds(15));
  if (!exited) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  EXPECT_TRUE(exited) << "a second server is listening on port " << s.port();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  EXPECT_NE(read_file(log).find("cannot listen on 127.0.0.1:" + std::to_string(s.port())),
            std::string::npos)
      << read_file(log);
}

TEST_F(ServerHttpAbuseTest, ListensOnLoopbackOnlyByDefault) {
  fs::path data = dir_ / "d", port_file = dir_ / "port", log = dir_ / "default.log";
  pid_t pid = spawn_logged({STIPPLE_SERVER_BIN, "--port", "0", "--port-file", port_file.string(),
                            "--data", data.string(), "--workers", "0"},
                           log);
  bool up = wait_until([&] { return fs::exists(port_file); }, std::chrono::seconds(15));
  kill(pid, SIGTERM);
  waitpid(pid, nullptr, 0);
  ASSERT_TRUE(up) << read_file(log);
  EXPECT_NE(read_file(log).find("listening on 127.0.0.1:"), std::string::npos) << read_file(log);
}

}  // namespace
}  // namespace stipple::test
