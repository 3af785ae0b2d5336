// The HTTP API over real HTTP on 127.0.0.1: the built stipple-server with real stipple-worker
// processes, real uploads, real results compared byte for byte with `stipple build`.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <regex>
#include <set>

#include "api_fixture.h"

namespace stipple::test {
namespace {

TEST_F(ServerApiTest, UploadedMeshGivesTheSameBytesAsTheCli) {
  ServerProcess& s = start();
  std::string mesh = mesh_file(make_icosphere(2), "sphere.obj");
  auto cli = s.client();
  auto r = upload(cli, mesh, "sphere.obj", R"({"points":2000,"seed":7})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  auto created = nlohmann::json::parse(r->body);
  std::string id = created["id"];
  EXPECT_EQ(r->get_header_value("Location"), "/v1/jobs/" + id);
  EXPECT_EQ(id.size(), 32u);
  EXPECT_EQ(created["status"], "queued");

  nlohmann::json job = wait_for_job(s, id);
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  EXPECT_EQ(job["attempts"], 1);
  EXPECT_EQ(job["progress"]["stage"], "done");
  EXPECT_GT(job["result"]["points"].get<int64_t>(), 1000);
  EXPECT_GT(job["result"]["levels"].get<int>(), 1);
  EXPECT_FALSE(job["started"].is_null());
  EXPECT_FALSE(job["finished"].is_null());

  fs::path cli_out = dir_ / "cli";
  ASSERT_EQ(run_program({STIPPLE_CLI_BIN, "build", (dir_ / "sphere.obj").string(), "-o",
                         cli_out.string(), "--points", "2000", "--seed", "7"},
                        dir_ / "cli.log"),
            0)
      << read_file(dir_ / "cli.log");
  for (const char* name : {"hierarchy.drc", "mesh.drc", "hierarchy.ply"}) {
    auto d = cli.Get(("/v1/jobs/" + id + "/" + name).c_str());
    ASSERT_TRUE(d);
    ASSERT_EQ(d->status, 200) << name << ": " << d->body;
    std::string expected = read_file(cli_out / name);
    ASSERT_FALSE(expected.empty()) << name;
    EXPECT_TRUE(d->body == expected) << name << " differs from `stipple build` (" << d->body.size()
                                     << " vs " << expected.size() << " bytes)";
  }
  auto stats = cli.Get(("/v1/jobs/" + id + "/stats.json").c_str());
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->status, 200);
  EXPECT_FALSE(nlohmann::json::parse(stats->body, nullptr, false).is_discarded());
  // Every job also renders its previews (PNG signature, served as image/png).
  for (const char* name : {"preview.png", "thumbnail.png"}) {
    auto d = cli.Get(("/v1/jobs/" + id + "/" + name).c_str());
    ASSERT_TRUE(d);
    ASSERT_EQ(d->status, 200) << name;
    EXPECT_EQ(d->body.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << name;
    EXPECT_EQ(d->get_header_value("Content-Type"), "image/png") << name;
  }
}

TEST_F(ServerApiTest, ResultFilesHaveStrongEtagsAndServeRanges) {
  ServerProcess& s = start();
  nlohmann::json job =
      build(mesh_file(make_icosahedron(), "ico.obj"), "ico.obj", R"({"points":2000})");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  std::string url = job["links"]["hierarchy.drc"];
  auto cli = s.client();
  auto full = cli.Get(url.c_str());
  ASSERT_TRUE(full);
  ASSERT_EQ(full->status, 200);
  std::string etag = full->get_header_value("ETag");
  std::string sha = job["result"]["files"]["hierarchy.drc"]["sha256"];
  EXPECT_EQ(etag, std::string(1, '"').append(sha).append(1, '"'));
  EXPECT_NE(full->get_header_value("Cache-Control").find("immutable"), std::string::npos);

  auto again = cli.Get(url.c_str(), {{"If-None-Match", etag}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 304);
  EXPECT_TRUE(again->body.empty());
  auto other = cli.Get(url.c_str(), {{"If-None-Match", "\"0000\""}});
  ASSERT_TRUE(other);
  EXPECT_EQ(other->status, 200);

  auto part = cli.Get(url.c_str(), {{"Range", "bytes=5-14"}});
  ASSERT_TRUE(part);
  EXPECT_EQ(part->status, 206);
  EXPECT_EQ(part->body, full->body.substr(5, 10));
  EXPECT_EQ(part->get_header_value("Content-Range"),
            "bytes 5-14/" + std::to_string(full->body.size()));
  auto past =
      cli.Get(url.c_str(), {{"Range", "bytes=" + std::to_string(full->body.size() + 10) + "-"}});
  ASSERT_TRUE(past);
  EXPECT_EQ(past->status, 416);
}

TEST_F(ServerApiTest, SameMeshAndOptionsReturnTheFinishedJobWithoutRecomputing) {
  ServerProcess& s = start();
  std::string mesh = mesh_file(make_icosahedron(), "ico.obj");
  nlohmann::json first = build(mesh, "ico.obj", R"({"points":2000,"seed":3})");
  ASSERT_EQ(first["status"], "succeeded");
  auto cli = s.client();
  // Another name and another thread count: neither changes the output.
  auto r = upload(cli, mesh, "other-name.obj", R"({"points":2000,"seed":3,"threads":1})");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  auto again = nlohmann::json::parse(r->body);
  EXPECT_EQ(again["id"], first["id"]);
  EXPECT_EQ(again["status"], "succeeded");
  EXPECT_EQ(again["attempts"], 1);
  // A different seed is a different job.
  auto r2 = upload(cli, mesh, "ico.obj", R"({"points":2000,"seed":4})");
  ASSERT_TRUE(r2);
  EXPECT_EQ(r2->status, 202);
  EXPECT_NE(nlohmann::json::parse(r2->body)["id"], first["id"]);
}

TEST_F(ServerApiTest, IdempotencyKeyMakesRetriedPostsSafe) {
  ServerProcess& s = start({"--workers", "0"});
  std::string mesh = mesh_file(make_icosahedron(), "ico.obj");
  auto cli = s.client();
  auto a = upload(cli, mesh, "ico.obj", R"({"seed":1})", {{"Idempotency-Key", "retry-42"}});
  auto b = upload(cli, mesh, "ico.obj", R"({"seed":2})", {{"Idempotency-Key", "retry-42"}});
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->status, 202);
  EXPECT_EQ(b->status, 200);
  EXPECT_EQ(parse_json(a)["id"], parse_json(b)["id"]);
  auto list = parse_json(cli.Get("/v1/jobs"));
  EXPECT_EQ(list["jobs"].size(), 1u);
}

TEST_F(ServerApiTest, EventsStreamEveryChangeUntilTheJobEnds) {
  ServerProcess& s = start({"--events-poll-ms", "20"});
  auto cli = s.client();
  auto r = upload(cli, mesh_file(make_icosphere(2), "s.obj"), "s.obj", R"({"points":60000})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202);
  std::string id = parse_json(r)["id"];
  std::string stream;
  auto ev = cli.Get(("/v1/jobs/" + id + "/events").c_str(), [&](const char* data, size_t n) {
    stream.append(data, n);
    return true;
  });
  ASSERT_TRUE(ev);
  EXPECT_EQ(ev->status, 200);
  EXPECT_EQ(ev->get_header_value("Content-Type"), "text/event-stream");
  std::vector<nlohmann::json> events;
  std::regex data_line("data: (.*)");
  for (std::sregex_iterator it(stream.begin(), stream.end(), data_line), end; it != end; ++it) {
    events.push_back(nlohmann::json::parse((*it)[1].str()));
  }
  ASSERT_GE(events.size(), 2u) << stream;
  EXPECT_EQ(events.back()["status"], "succeeded");
  // Statuses only move forward: queued -> running -> succeeded.
  auto rank = [](const std::string& st) { return st == "queued" ? 0 : st == "running" ? 1 : 2; };
  for (size_t i = 1; i < events.size(); ++i) {
    EXPECT_LE(rank(events[i - 1]["status"]), rank(events[i]["status"]));
  }
  std::set<std::string> stages;
  for (const auto& e : events) stages.insert(e["progress"]["stage"].get<std::string>());
  EXPECT_GE(stages.size(), 3u) << "too few progress stages seen: " << stream.size() << " bytes";
}

TEST_F(ServerApiTest, ListIsNewestFirstAndPaginates) {
  ServerProcess& s = start({"--workers", "0"});
  auto cli = s.client();
  std::string mesh = mesh_file(make_icosahedron(), "ico.obj");
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) {
    auto r = upload(cli, mesh, "ico.obj", "{\"seed\":" + std::to_string(i) + "}");
    ASSERT_TRUE(r);
    ids.push_back(parse_json(r)["id"]);
  }
  auto p1 = parse_json(cli.Get("/v1/jobs?limit=2"));
  ASSERT_EQ(p1["jobs"].size(), 2u);
  EXPECT_EQ(p1["jobs"][0]["id"], ids[4]);
  EXPECT_EQ(p1["jobs"][1]["id"], ids[3]);
  std::string next = p1["next"];
  auto p2 = parse_json(cli.Get(next.c_str()));
  ASSERT_EQ(p2["jobs"].size(), 2u);
  EXPECT_EQ(p2["jobs"][0]["id"], ids[2]);
  auto p3 = parse_json(cli.Get(p2["next"].get<std::string>().c_str()));
  ASSERT_EQ(p3["jobs"].size(), 1u);
  EXPECT_EQ(p3["jobs"][0]["id"], ids[0]);
  EXPECT_TRUE(p3["next"].is_null());
  auto bad = cli.Get("/v1/jobs?limit=1000");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
}

TEST_F(ServerApiTest, DeleteCancelsAQueuedJobThenDeletesItAndItsFiles) {
  ServerProcess& s = start({"--workers", "0"});
  auto cli = s.client();
  auto r = upload(cli, mesh_file(make_icosahedron(), "ico.obj"), "ico.obj", "");
  ASSERT_TRUE(r);
  std::string id = parse_json(r)["id"];
  EXPECT_TRUE(fs::exists(dir_ / "data" / "jobs" / id));
  auto c = cli.Delete(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(c);
  EXPECT_EQ(c->status, 200);
  EXPECT_EQ(parse_json(c)["status"], "canceled");
  auto d = cli.Delete(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(d);
  EXPECT_EQ(d->status, 204);
  auto g = cli.Get(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(g);
  EXPECT_EQ(g->status, 404);
  EXPECT_EQ(g->get_header_value("Content-Type"), "application/problem+json");
  EXPECT_FALSE(fs::exists(dir_ / "data" / "jobs" / id));
}

TEST_F(ServerApiTest, CancelStopsARunningJob) {
  ServerProcess& s = start({"--workers", "1"});
  auto cli = s.client();
  auto r = upload(cli, mesh_file(make_icosphere(2), "s.obj"), "s.obj", R"({"points":400000})");
  ASSERT_TRUE(r);
  std::string id = parse_json(r)["id"];
  ASSERT_TRUE(wait_until(
      [&] { return parse_json(cli.Get(("/v1/jobs/" + id).c_str()))["status"] == "running"; },
      std::chrono::seconds(20)));
  auto c = cli.Delete(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(c);
  EXPECT_EQ(c->status, 200);
  // The worker notices at its next heartbeat (a third of the lease) and takes the next job.
  auto r2 = upload(cli, mesh_file(make_icosahedron(), "i.obj"), "i.obj", R"({"points":2000})");
  ASSERT_TRUE(r2);
  nlohmann::json next = wait_for_job(s, parse_json(r2)["id"], std::chrono::seconds(30));
  EXPECT_EQ(next["status"], "succeeded");
  EXPECT_EQ(parse_json(cli.Get(("/v1/jobs/" + id).c_str()))["status"], "canceled");
}

// The routes of proto/openapi.yaml, read with a tiny reader: "  /path:" then "    method:".
std::vector<std::pair<std::string, std::string>> documented_routes() {
  std::ifstream f(STIPPLE_OPENAPI);
  std::vector<std::pair<std::string, std::string>> out;
  std::string line, path;
  std::regex path_re("^  (/[^:]*):\\s*$"), method_re("^    (get|post|put|patch|delete):.*$");
  bool in_paths = false;
  while (std::getline(f, line)) {
    if (line.rfind("paths:", 0) == 0) {
      in_paths = true;
      continue;
    }
    if (in_paths && !line.empty() && line[0] != ' ') in_paths = false;
    if (!in_paths) continue;
    std::smatch m;
    if (std::regex_match(line, m, path_re)) path = m[1];
    if (std::regex_match(line, m, method_re)) out.emplace_back(m[1], path);
  }
  return out;
}

TEST_F(ServerApiTest, EveryDocumentedRouteIsServed) {
  auto routes = documented_routes();
  ASSERT_GE(routes.size(), 10u) << "cannot read " << STIPPLE_OPENAPI;
  ServerProcess& s = start();
  nlohmann::json job =
      build(mesh_file(make_icosahedron(), "ico.obj"), "ico.obj", R"({"points":2000})");
  ASSERT_EQ(job["status"], "succeeded");
  auto cli = s.client();
  for (const auto& [method, templ] : routes) {
    // DELETE on an unknown id: the route answers "no job", and the real job survives.
    std::string id = method == "delete" ? std::string(32, '0') : job["id"].get<std::string>();
    std::string path = std::regex_replace(templ, std::regex("\\{id\\}"), id);
    // A mesh job has no objects: the scene routes answer a routed 404 naming the object.
    path = std::regex_replace(path, std::regex("\\{object\\}"), "0");
    // A tile of the job's tiled hierarchy (issue 13): its root tile exists.
    path = std::regex_replace(path, std::regex("\\{tile\\}"), "root.drc");
    // A well-formed refinement block (issue 13): computed, empty, or a routed 404 off the grid.
    path = std::regex_replace(path, std::regex("\\{block\\}"), "1-0-0-0.drc");
    httplib::Result r = method == "get"      ? cli.Get(path.c_str())
                        : method == "post"   ? cli.Post(path.c_str(), "", "model/obj")
                        : method == "delete" ? cli.Delete(path.c_str())
                                             : cli.Put(path.c_str(), "", "text/plain");
    ASSERT_TRUE(r) << method << " " << path;
    EXPECT_NE(r->status, 405) << method << " " << path;
    // A routed 404 names the missing thing; an unrouted one says "no resource at".
    if (r->status == 404) {
      EXPECT_EQ(parse_json(r)["detail"].get<std::string>().find("no resource at"),
                std::string::npos)
          << method << " " << path << " is documented but not served";
    }
  }
}

TEST_F(ServerApiTest, MetricsCountJobsByState) {
  ServerProcess& s = start();
  nlohmann::json job =
      build(mesh_file(make_icosahedron(), "ico.obj"), "ico.obj", R"({"points":2000})");
  ASSERT_EQ(job["status"], "succeeded");
  auto m = s.client().Get("/metrics");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->status, 200);
  EXPECT_NE(m->body.find("stipple_jobs{state=\"succeeded\"} 1\n"), std::string::npos) << m->body;
  EXPECT_NE(m->body.find("stipple_queue_depth 0\n"), std::string::npos) << m->body;
  EXPECT_NE(m->body.find("stipple_job_seconds_count 1\n"), std::string::npos) << m->body;
  EXPECT_NE(m->body.find("stipple_workers 2\n"), std::string::npos) << m->body;
}

// PNG width and height from the IHDR chunk.
std::pair<uint32_t, uint32_t> png_size(const std::string& png) {
  auto be32 = [&](size_t at) {
    return uint32_t(uint8_t(png[at])) << 24 | uint32_t(uint8_t(png[at + 1])) << 16 |
           uint32_t(uint8_t(png[at + 2])) << 8 | uint32_t(uint8_t(png[at + 3]));
  };
  if (png.size() < 24 || png.compare(12, 4, "IHDR") != 0) return {0, 0};
  return {be32(16), be32(20)};
}

TEST_F(ServerApiTest, PreviewViewsRenderOnDemandAndAreCached) {
  ServerProcess& s = start({"--render-bin", STIPPLE_CLI_BIN});
  nlohmann::json job = build(mesh_file(make_icosphere(2), "sphere.obj"), "sphere.obj",
                             R"({"points":2000,"seed":3})");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  std::string base = "/v1/jobs/" + job["id"].get<std::string>() + "/preview.png";
  auto cli = s.client();

  auto a = cli.Get((base + "?width=200&height=120&azimuth=30&elevation=10&silhouettes=1").c_str());
  ASSERT_TRUE(a);
  ASSERT_EQ(a->status, 200) << a->body;
  EXPECT_EQ(a->get_header_value("Content-Type"), "image/png");
  EXPECT_EQ(png_size(a->body), std::make_pair(200u, 120u));

  // The same view in another spelling is the cached file: same bytes, same strong ETag.
  auto b =
      cli.Get((base + "?silhouettes=true&elevation=10.0&azimuth=30&height=120&width=200").c_str());
  ASSERT_TRUE(b);
  ASSERT_EQ(b->status, 200);
  EXPECT_EQ(a->get_header_value("ETag"), b->get_header_value("ETag"));
  EXPECT_TRUE(a->body == b->body);
  httplib::Headers h = {{"If-None-Match", a->get_header_value("ETag")}};
  auto c =
      cli.Get((base + "?width=200&height=120&azimuth=30&elevation=10&silhouettes=1").c_str(), h);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->status, 304);

  // Another view is another image; the default preview is still the worker's.
  auto d = cli.Get((base + "?width=200&height=120&azimuth=120").c_str());
  ASSERT_TRUE(d);
  ASSERT_EQ(d->status, 200);
  EXPECT_NE(a->get_header_value("ETag"), d->get_header_value("ETag"));
  auto plain = cli.Get(base.c_str());
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->status, 200);
  EXPECT_EQ(plain->get_header_value("ETag"),
            "\"" + job["result"]["files"]["preview.png"]["sha256"].get<std::string>() + "\"");

  for (const char* bad : {"?width=5", "?width=abc", "?elevation=95", "?colour=red",
                          "?silhouettes=maybe", "?light=1,2", "?width=100;rm"}) {
    auto r = cli.Get((base + bad).c_str());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << bad << ": " << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json") << bad;
  }
}

TEST_F(ServerApiTest, PreviewViewsAnswer503WithRetryAfterWhenTheRendererIsSaturated) {
  // Zero concurrent renders: every custom view finds the renderer saturated.
  ServerProcess& s = start({"--render-bin", STIPPLE_CLI_BIN, "--render-concurrency", "0"});
  nlohmann::json job = build(mesh_file(make_icosphere(1), "s.obj"), "s.obj", R"({"points":500})");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  auto cli = s.client();
  auto r = cli.Get(("/v1/jobs/" + job["id"].get<std::string>() + "/preview.png?width=64").c_str());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503);
  EXPECT_EQ(r->get_header_value("Retry-After"), "2");
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json");
  EXPECT_EQ(cli.Get("/healthz")->status, 200);
}

TEST_F(ServerApiTest, RootSaysWhenTheWebClientIsNotBuilt) {
  ServerProcess& s = start({"--workers", "0"});
  auto r = s.client().Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("not built"), std::string::npos);
}

}  // namespace
}  // namespace stipple::test
