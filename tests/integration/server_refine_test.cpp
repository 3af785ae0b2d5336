// Refinement blocks over real HTTP (issue 13, deep zoom in the browser): GET
// /v1/jobs/{id}/refine/index.json and /v1/jobs/{id}/refine/<k>-<x>-<y>-<z>.drc are computed by a
// child `stipple refine`, equal the CLI's bytes, are immutable (strong ETag = SHA-256, 304), an
// empty block is 204, bad ids are 4xx problem+json, and refinements beyond the concurrency bound
// answer 503 with Retry-After, and the cached blocks stay under --refine-cache-bytes (an evicted
// block is computed again, byte-identical). Runs against SQLite and, with the .postgresql suffix,
// PostgreSQL.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <list>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "api_fixture.h"
#include "queue/content_hash.h"

namespace stipple::test {
namespace {

class ServerRefineTest : public ServerApiTest {
 protected:
  // A 12,000-point sphere job, and the same build by the CLI in dir_/cli.
  std::string sphere_job() {
    const std::string mesh = mesh_file(make_icosphere(3), "sphere.obj");
    nlohmann::json job = build(mesh, "sphere.obj", R"({"points":12000,"seed":3})");
    EXPECT_EQ(job["status"], "succeeded") << job.dump();
    return job.value("id", std::string());
  }
  std::string cli(const std::vector<std::string>& args) {
    std::vector<std::string> all = {STIPPLE_CLI_BIN};
    all.insert(all.end(), args.begin(), args.end());
    EXPECT_EQ(run_program(all, dir_ / "cli.log"), 0) << read_file(dir_ / "cli.log");
    return read_file(dir_ / "out.bin");
  }
};

std::string quoted_sha(const std::string& body) {
  std::string etag(1, '"');  // appended piecewise: GCC 12 warns falsely (-Wrestrict)
  etag.append(queue::sha256_hex(body)).push_back('"');
  return etag;
}

TEST_F(ServerRefineTest, BlocksEqualTheCliAndAreImmutable) {
  ServerProcess& s = start({"--render-bin", STIPPLE_CLI_BIN});
  const std::string id = sphere_job();
  const std::string base = "/v1/jobs/" + id + "/refine/";
  auto c = s.client();
  auto ix = c.Get((base + "index.json").c_str());
  ASSERT_TRUE(ix);
  ASSERT_EQ(ix->status, 200) << ix->body;
  EXPECT_EQ(ix->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(ix->get_header_value("ETag"), quoted_sha(ix->body));
  const nlohmann::json index = nlohmann::json::parse(ix->body);
  ASSERT_GE(index["max_levels"].get<int>(), 2);
  ASSERT_FALSE(index["level1_blocks"].empty());

  const fs::path build_dir = dir_ / "cli_build";
  ASSERT_EQ(run_program({STIPPLE_CLI_BIN, "build", (dir_ / "sphere.obj").string(), "-o",
                         build_dir.string(), "--points", "12000", "--seed", "3"},
                        dir_ / "build.log"),
            0);
  const std::string out = (dir_ / "out.bin").string();
  EXPECT_EQ(ix->body, cli({"refine", build_dir.string(), "--index", "-o", out}));
  // Every level-1 block, and the level-2 children of the first one.
  std::vector<std::string> ids;
  for (const auto& b : index["level1_blocks"])
    ids.push_back("1-" + std::to_string(b[0].get<int>()) + "-" + std::to_string(b[1].get<int>()) +
                  "-" + std::to_string(b[2].get<int>()));
  const int d1 = index["levels"][0]["block_depth"], d2 = index["levels"][1]["block_depth"];
  const auto& b0 = index["level1_blocks"][0];
  for (int i = 0; i < 8; ++i) {
    const int sh = d2 - d1;  // 0 or 1
    const int x = (b0[0].get<int>() << sh) + (sh ? (i >> 2) : 0);
    const int y = (b0[1].get<int>() << sh) + (sh ? ((i >> 1) & 1) : 0);
    const int z = (b0[2].get<int>() << sh) + (sh ? (i & 1) : 0);
    ids.push_back("2-" + std::to_string(x) + "-" + std::to_string(y) + "-" + std::to_string(z));
  }
  int with_points = 0;
  for (const std::string& b : ids) {
    const std::string url = base + b + ".drc";
    auto r = c.Get(url.c_str());
    ASSERT_TRUE(r) << url;
    ASSERT_TRUE(r->status == 200 || r->status == 204) << url << ": " << r->status << r->body;
    EXPECT_EQ(r->body, cli({"refine", build_dir.string(), "--block", b, "-o", out})) << url;
    EXPECT_EQ(r->get_header_value("ETag"), quoted_sha(r->body)) << url;
    EXPECT_NE(r->get_header_value("Cache-Control").find("immutable"), std::string::npos);
    if (r->status == 200) {
      ++with_points;
      EXPECT_EQ(r->get_header_value("Content-Type"), "application/octet-stream");
      EXPECT_EQ(r->body.substr(0, 5), "DRACO") << url;
    }
    auto again = c.Get(url.c_str(), {{"If-None-Match", quoted_sha(r->body)}});
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, 304) << url;
  }
  EXPECT_GE(with_points, int(index["level1_blocks"].size()));
}

TEST_F(ServerRefineTest, BadBlockIdsAreProblemsBeforeAnyRefinement) {
  ServerProcess& s = start({"--render-bin", STIPPLE_CLI_BIN});
  const std::string id = sphere_job();
  const std::string base = "/v1/jobs/" + id + "/refine/";
  auto c = s.client();
  for (const char* bad : {"1-0-0.drc", "1-0-0-0-0.drc", "0-0-0-0.drc", "1-00-0-0.drc", "1--0-0.drc",
                          "a-b-c-d.drc", "65-0-0-0.drc", "1-9999999999-0-0.drc"})
    expect_problem(c, base + bad, 400);
  expect_problem(c, base + "1-99-0-0.drc", 404);     // outside the level's grid
  expect_problem(c, base + "64-0-0-0.drc", 404);     // beyond the job's levels
  expect_problem(c, base + "..%2findex.json", 404);  // no route
  expect_problem(c, base + "1-0-0-0.json", 404);
  expect_problem(c, "/v1/jobs/0123456789abcdef0123456789abcdef/refine/index.json", 404);
  // Nothing was computed for the bad ids: only the index is in the job's cache folder.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "data" / "cache" / id / "refine")) {
    EXPECT_EQ(e.path().filename(), "index.json");
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST_F(ServerRefineTest, RefinementsBeyondTheBoundAnswer503WithRetryAfter) {
  ServerProcess& s = start({"--render-bin", STIPPLE_CLI_BIN, "--render-concurrency", "1"});
  const std::string id = sphere_job();
  const std::string base = "/v1/jobs/" + id + "/refine/";
  {
    auto c = s.client();
    auto ix = c.Get((base + "index.json").c_str());
    ASSERT_TRUE(ix && ix->status == 200);
  }
  // Eight different uncached blocks at once, released together: with one refinement at a time,
  // all but the first running one are refused until it ends.
  std::atomic<int> ready{0}, ok{0}, busy{0}, other{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i)
    threads.emplace_back([&, i] {
      auto c = s.client();
      const std::string url =
          base + "2-" + std::to_string(i % 4) + "-" + std::to_string(i / 4) + "-1.drc";
      ready.fetch_add(1);
      while (ready.load() < 8) std::this_thread::yield();
      auto r = c.Get(url.c_str());
      if (r && (r->status == 200 || r->status == 204)) {
        ok.fetch_add(1);
      } else if (r && r->status == 503 && r->get_header_value("Retry-After") == "1" &&
                 r->get_header_value("Content-Type") == "application/problem+json") {
        busy.fetch_add(1);
      } else {
        other.fetch_add(1);
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(other.load(), 0);
  EXPECT_GE(ok.load(), 1);
  EXPECT_GE(busy.load(), 1);
}

// The block files in a job's refinement cache folder, and their bytes.
std::set<std::string> cached_blocks(const fs::path& dir, int64_t& bytes) {
  std::set<std::string> out;
  bytes = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".drc") {
      out.insert(e.path().stem().string());
      bytes += int64_t(e.file_size());
    }
  return out;
}

// The cache as documented: least recently used first out, a file counts at least 4096 bytes, the
// block just used always stays.
struct LruModel {
  int64_t cap;
  std::list<std::pair<std::string, int64_t>> lru;  // most recent first
  void use(const std::string& id, size_t size) {
    lru.remove_if([&](const auto& e) { return e.first == id; });
    lru.emplace_front(id, std::max<int64_t>(int64_t(size), 4096));
    int64_t sum = 0;
    for (const auto& e : lru) sum += e.second;
    while (sum > cap && lru.size() > 1) {
      sum -= lru.back().second;
      lru.pop_back();
    }
  }
  std::set<std::string> ids() const {
    std::set<std::string> out;
    for (const auto& e : lru) out.insert(e.first);
    return out;
  }
};

TEST_F(ServerRefineTest, TheBlockCacheStaysUnderItsByteCapAndRecomputesEvictedBlocks) {
  const int64_t cap = 60000;  // two or three blocks of the 12,000-point sphere
  ServerProcess& s =
      start({"--render-bin", STIPPLE_CLI_BIN, "--refine-cache-bytes", std::to_string(cap)});
  const std::string id = sphere_job();
  const std::string base = "/v1/jobs/" + id + "/refine/";
  const fs::path cache = dir_ / "data" / "cache" / id / "refine";
  auto c = s.client();
  auto ix = c.Get((base + "index.json").c_str());
  ASSERT_TRUE(ix && ix->status == 200);
  const nlohmann::json index = nlohmann::json::parse(ix->body);
  std::vector<std::string> ids;
  for (const auto& b : index["level1_blocks"])
    ids.push_back("1-" + std::to_string(b[0].get<int>()) + "-" + std::to_string(b[1].get<int>()) +
                  "-" + std::to_string(b[2].get<int>()));
  std::map<std::string, std::string> body, etag;
  LruModel model{cap, {}};
  int64_t total = 0, bytes = 0;
  auto get = [&](const std::string& b) {
    auto r = c.Get((base + b + ".drc").c_str());
    ASSERT_TRUE(r && (r->status == 200 || r->status == 204)) << b;
    if (body.count(b)) {  // asked before (and maybe evicted and made again): the same bytes
      EXPECT_EQ(r->body, body[b]) << b;
      EXPECT_EQ(r->get_header_value("ETag"), etag[b]) << b;
    } else {
      total += int64_t(r->body.size());
    }
    body[b] = r->body;
    etag[b] = r->get_header_value("ETag");
    model.use(b, r->body.size());
    EXPECT_EQ(cached_blocks(cache, bytes), model.ids()) << "after " << b;
    EXPECT_LE(bytes, std::max<int64_t>(cap, int64_t(r->body.size()))) << "after " << b;
  };
  for (const std::string& b : ids) get(b);
  ASSERT_GT(total, 2 * cap) << "the test needs more blocks than the cap holds";
  ASSERT_FALSE(fs::exists(cache / (ids[0] + ".drc")));  // the least recently used went first
  EXPECT_TRUE(fs::exists(cache / "index.json"));        // the index is never evicted
  get(ids[0]);      // evicted: made again, byte-identical (same ETag)
  get(ids.back());  // a cache hit: the most recently used now
  get(ids[1]);      // made again: evicts from the cold end, not the block just hit
  get(ids[ids.size() / 2]);
}

}  // namespace
}  // namespace stipple::test
