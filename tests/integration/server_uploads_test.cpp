// Uploads over real HTTP on 127.0.0.1: bad meshes and options get clear problems, oversized
// and chunked bodies are refused without being read as requests, raw bodies, the token.
#include "api_fixture.h"

namespace stipple::test {
namespace {

// Sends the headers of a POST declaring `content_length` bytes, reads the answer, then sends
// `then` on the same connection; returns all the server said until it closed (or 5 s passed).
std::string answer_to_oversized_post(int port, uint64_t content_length, const std::string& then) {
  RawConn conn(port);
  if (!conn.ok()) return "connect failed";
  conn.send_all(
      "POST /v1/jobs?format=obj HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
      "model/obj\r\nContent-Length: " +
      std::to_string(content_length) + "\r\n\r\n");
  conn.read_response(std::chrono::seconds(5));  // the answer to the headers alone
  if (!then.empty()) conn.send_all(then);
  return conn.read_until("", std::chrono::seconds(5));
}

TEST_F(ServerApiTest, BadUploadsGetClearProblemsAndTheServerKeepsWorking) {
  ServerProcess& s = start({"--max-upload", "1M"});
  auto cli = s.client();
  auto expect_problem = [&](const httplib::Result& r, int status, const std::string& what) {
    ASSERT_TRUE(r) << what;
    EXPECT_EQ(r->status, status) << what << ": " << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json") << what;
    auto p = parse_json(r);
    EXPECT_EQ(p["status"], status) << what;
    EXPECT_FALSE(p.value("detail", "").empty()) << what;
    EXPECT_FALSE(p.value("type", "").empty()) << what;
  };
  std::string random_bytes(4096, '\0');
  uint64_t x = 88172645463325252ull;
  for (char& c : random_bytes) {
    x ^= x << 13, x ^= x >> 7, x ^= x << 17;
    c = char(x);
  }
  expect_problem(cli.Post("/v1/jobs?format=obj", "", "model/obj"), 422, "empty body");
  expect_problem(cli.Post("/v1/jobs?format=ply", random_bytes, "application/octet-stream"), 422,
                 "random bytes as PLY");
  expect_problem(cli.Post("/v1/jobs?format=obj", random_bytes, "application/octet-stream"), 422,
                 "random bytes as OBJ");
  expect_problem(cli.Post("/v1/jobs?format=fbx", "v 0 0 0\n", "application/octet-stream"), 415,
                 "unknown format");
  expect_problem(cli.Post("/v1/jobs", "v 0 0 0\n", "image/png"), 415, "unknown content type");
  expect_problem(upload(cli, "v 0 0 0\n", "mesh.xyz", ""), 415, "unknown extension");
  expect_problem(upload(cli, mesh_file(make_icosahedron(), "i.obj"), "i.obj", R"({"points":)"), 400,
                 "options not JSON");
  expect_problem(upload(cli, mesh_file(make_icosahedron(), "i.obj"), "i.obj", R"({"colour":1})"),
                 400, "unknown option");
  expect_problem(upload(cli, mesh_file(make_icosahedron(), "i.obj"), "i.obj", R"({"points":5})"),
                 400, "points out of range");
  // Over the limit: refused from the headers alone, before any of the body is sent.
  std::string answer = answer_to_oversized_post(s.port(), 2u << 20, "");
  EXPECT_EQ(answer.substr(0, answer.find("\r\n")), "HTTP/1.1 413 Payload Too Large") << answer;
  // The unread body is never taken for further requests on the same connection.
  std::string smuggled = answer_to_oversized_post(
      s.port(), 2u << 20, "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  EXPECT_EQ(smuggled.find("HTTP/1.1 200"), std::string::npos) << smuggled;
  EXPECT_EQ(smuggled.rfind("HTTP/1.1 413", 0), 0u) << smuggled;
  // Sent without a length (chunked): the server stops reading at the limit. The client may see
  // the 413 or, still writing, only the closed connection; never a success.
  {
    std::string big(1100 << 10, 'v');
    auto r = cli.Post(
        "/v1/jobs?format=obj",
        [&](size_t offset, httplib::DataSink& sink) {
          if (offset >= big.size()) {
            sink.done();
            return true;
          }
          return sink.write(big.data() + offset, std::min<size_t>(64 << 10, big.size() - offset));
        },
        "model/obj");
    if (r) expect_problem(r, 413, "chunked body over the limit");
  }
}

TEST_F(ServerApiTest, MeshesTheLoaderRefusesFailTheirJobAndTheServerKeepsWorking) {
  ServerProcess& s = start({"--max-upload", "1M"});
  auto cli = s.client();
  // Meshes that pass the cheap checks but not the loader: the job fails, blaming the input.
  std::string ply = mesh_file(make_icosphere(1), "s.ply");
  std::string huge_header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty "
      "float y\nproperty float z\nelement face 2147483648\nproperty list uchar int "
      "vertex_indices\nend_header\n" +
      std::string(36, '\0');
  std::vector<std::pair<std::string, std::string>> bad = {
      {"truncated.ply", ply.substr(0, ply.size() / 2)},
      {"huge.ply", huge_header},
      {"nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
  };
  for (const auto& [name, bytes] : bad) {
    auto r = upload(cli, bytes, name, R"({"points":2000})");
    ASSERT_TRUE(r) << name;
    if (r->status == 422) continue;  // caught by the cheap checks: fine too
    ASSERT_EQ(r->status, 202) << name << ": " << r->body;
    nlohmann::json job = wait_for_job(s, parse_json(r)["id"], std::chrono::seconds(60));
    EXPECT_EQ(job["status"], "failed") << name << ": " << job.dump();
    EXPECT_EQ(job["error"]["fault"], "input") << name << ": " << job.dump();
    EXPECT_EQ(job["error"]["status"], 422) << name;
    EXPECT_FALSE(job["error"].value("detail", "").empty()) << name;
    EXPECT_EQ(job["error"].value("detail", "").find(dir_.string()), std::string::npos)
        << name << ": the problem shows the server's file layout";
    EXPECT_EQ(job["attempts"], 1) << name << ": bad input is not retried";
  }
  // Nothing above hurt the server or the next job.
  auto h = cli.Get("/healthz");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
  nlohmann::json good =
      build(mesh_file(make_icosahedron(), "ok.obj"), "ok.obj", R"({"points":2000})");
  EXPECT_EQ(good["status"], "succeeded") << good.dump();
  EXPECT_TRUE(fs::is_empty(dir_ / "data" / "tmp")) << "uploads left behind";
}

TEST_F(ServerApiTest, RawBodyUploadsTakeTheFormatFromTheContentType) {
  ServerProcess& s = start();
  auto cli = s.client();
  auto r = cli.Post("/v1/jobs?options=%7B%22points%22%3A2000%7D",
                    mesh_file(make_icosahedron(), "i.stl"), "model/stl");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  nlohmann::json job = wait_for_job(s, parse_json(r)["id"]);
  EXPECT_EQ(job["status"], "succeeded") << job.dump();
  EXPECT_EQ(job["options"]["points"], 2000);
}

TEST_F(ServerApiTest, TokenGuardsEveryWrite) {
  ServerProcess& s = start({"--workers", "0", "--token", "s3cret"});
  auto cli = s.client();
  std::string mesh = mesh_file(make_icosahedron(), "ico.obj");
  auto no = upload(cli, mesh, "ico.obj", "");
  ASSERT_TRUE(no);
  EXPECT_EQ(no->status, 401);
  auto wrong = upload(cli, mesh, "ico.obj", "", {{"Authorization", "Bearer guess"}});
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  auto ok = upload(cli, mesh, "ico.obj", "", {{"Authorization", "Bearer s3cret"}});
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 202);
  std::string id = parse_json(ok)["id"];
  auto read = cli.Get(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(read);
  EXPECT_EQ(read->status, 200);
  auto del = cli.Delete(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 401);
}

}  // namespace
}  // namespace stipple::test
