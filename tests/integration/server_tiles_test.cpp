// The tiled hierarchy over real HTTP (issue 13): GET /v1/jobs/{id}/tiles/index.json and
// /v1/jobs/{id}/tiles/{tile}, served like every result file (strong ETag = the tile's SHA-256 in
// the index, 304, Range), the same bytes as `stipple build`, hostile names refused as 4xx
// problem+json. Runs against SQLite and, with the .postgresql suffix, PostgreSQL.
#include <gtest/gtest.h>

#include <string>

#include "api_fixture.h"

namespace stipple::test {
namespace {

class ServerTilesTest : public ServerApiTest {};

TEST_F(ServerTilesTest, TilesAreServedImmutableWithTheirHashAsEtagAndEqualTheCliBuild) {
  ServerProcess& s = start();
  const std::string mesh = mesh_file(make_icosphere(3), "sphere.obj");
  const std::string options = R"({"points":12000,"seed":3})";
  nlohmann::json job = build(mesh, "sphere.obj", options);
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  const std::string id = job["id"];
  ASSERT_EQ(job["links"]["tiles"], "/v1/jobs/" + id + "/tiles/index.json");
  auto cli = s.client();
  auto ix = cli.Get(job["links"]["tiles"].get<std::string>().c_str());
  ASSERT_TRUE(ix);
  ASSERT_EQ(ix->status, 200) << ix->body;
  EXPECT_EQ(ix->get_header_value("Content-Type"), "application/json");
  const nlohmann::json index = nlohmann::json::parse(ix->body);
  ASSERT_GT(index["tiles"].size(), 2u);

  const fs::path cli_out = dir_ / "cli";
  ASSERT_EQ(run_program({STIPPLE_CLI_BIN, "build", (dir_ / "sphere.obj").string(), "-o",
                         cli_out.string(), "--points", "12000", "--seed", "3"},
                        dir_ / "cli.log"),
            0)
      << read_file(dir_ / "cli.log");
  EXPECT_EQ(ix->body, read_file(cli_out / "tiles" / "index.json"));
  for (const auto& t : index["tiles"]) {
    const std::string url = "/v1/jobs/" + id + "/tiles/" + t["file"].get<std::string>();
    auto r = cli.Get(url.c_str());
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << url << ": " << r->body;
    EXPECT_EQ(r->body.size(), t["bytes"].get<size_t>()) << url;
    EXPECT_TRUE(r->body == read_file(cli_out / "tiles" / t["file"].get<std::string>())) << url;
    std::string etag(1, '"');  // appended piecewise: GCC 12 warns falsely (-Wrestrict)
    etag.append(t["sha256"].get<std::string>()).push_back('"');
    EXPECT_EQ(r->get_header_value("ETag"), etag) << url;
    EXPECT_NE(r->get_header_value("Cache-Control").find("immutable"), std::string::npos);
    auto again = cli.Get(url.c_str(), {{"If-None-Match", etag}});
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, 304) << url;
    auto part = cli.Get(url.c_str(), {{"Range", "bytes=2-9"}});
    ASSERT_TRUE(part);
    EXPECT_EQ(part->status, 206) << url;
    EXPECT_EQ(part->body, r->body.substr(2, 8)) << url;
  }
}

TEST_F(ServerTilesTest, HostileTileNamesAreProblemsAndReachNoFile) {
  ServerProcess& s = start();
  nlohmann::json job =
      build(mesh_file(make_icosahedron(), "ico.obj"), "ico.obj", R"({"points":2000})");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  const std::string base = "/v1/jobs/" + job["id"].get<std::string>() + "/tiles/";
  auto cli = s.client();
  // Names the route admits but the job's index does not list.
  expect_problem(cli, base + "L99999999999999999999-k0.drc", 404);
  expect_problem(cli, base + "L0-k" + std::string(70, '1') + ".drc", 404);
  expect_problem(cli, base + "hierarchy.drc", 404);
  expect_problem(cli, base + "stats.drc", 404);
  // Names no route admits: traversal, encoded traversal, other suffixes, too long.
  expect_problem(cli, base + "../hierarchy.drc", 404);
  expect_problem(cli, base + "..%2f..%2fhierarchy.drc", 404);
  expect_problem(cli, base + "%2e%2e/stats.json", 404);
  expect_problem(cli, base + "root.drc.tmp", 404);
  expect_problem(cli, base + std::string(81, 'a') + ".drc", 404);
  expect_problem(cli, base + "index.json%00.drc", 404);
  // A job that does not exist, and one that is not finished, as for every result file.
  expect_problem(cli, "/v1/jobs/0123456789abcdef0123456789abcdef/tiles/root.drc", 404);
}

// `stipple-server --import MESH BUILD_DIR`: a CLI build becomes a succeeded job, served like a
// built one, and the same mesh posted with the same options gets that job (its content key).
TEST_F(ServerTilesTest, AnImportedCliBuildIsServedAndAnsweredForTheSameUpload) {
  const std::string mesh = mesh_file(make_icosphere(2), "ico.obj");
  const fs::path out = dir_ / "cli";
  ASSERT_EQ(run_program({STIPPLE_CLI_BIN, "build", (dir_ / "ico.obj").string(), "-o", out.string(),
                         "--points", "3000", "--seed", "4"},
                        dir_ / "cli.log"),
            0)
      << read_file(dir_ / "cli.log");
  std::vector<std::string> args = {STIPPLE_SERVER_BIN,          "--data",
                                   (dir_ / "data").string(),    "--import",
                                   (dir_ / "ico.obj").string(), out.string()};
  for (const std::string& a : test_store_for(dir_ / "data")) args.push_back(a);
  ASSERT_EQ(run_program(args, dir_ / "import.log"), 0) << read_file(dir_ / "import.log");
  const std::string id = read_file(dir_ / "import.log").substr(0, 32);
  args[4] = out.string();  // not a mesh: one line naming the file, non-zero
  ASSERT_NE(run_program(args, dir_ / "bad.log"), 0);
  EXPECT_NE(read_file(dir_ / "bad.log").find(out.string()), std::string::npos);

  ServerProcess& s = start({"--workers", "0"});
  auto cli = s.client();
  auto job = cli.Get(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(job);
  ASSERT_EQ(job->status, 200) << job->body;
  EXPECT_EQ(nlohmann::json::parse(job->body)["status"], "succeeded");
  for (const char* name : {"hierarchy.drc", "tiles/index.json", "tiles/root.drc"}) {
    auto r = cli.Get(("/v1/jobs/" + id + "/" + name).c_str());
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << name;
    EXPECT_TRUE(r->body == read_file(out / name)) << name;
  }
  // No worker runs: the upload is answered from the imported job.
  nlohmann::json again = build(mesh, "ico.obj", R"({"points":3000,"seed":4})");
  EXPECT_EQ(again["id"], id);
  EXPECT_EQ(again["status"], "succeeded");
}

}  // namespace
}  // namespace stipple::test
