// The server's on-demand views (server/view_renderer) with the real `stipple` binary: the cache is
// bounded in entries and bytes with least-recently-used eviction, and the renders one client can
// cause per minute are bounded (issue 15: 20 random views used to leave 21 files and 12 s of
// render behind, for anyone, unauthenticated). SVG and PDF views are cached like PNG ones.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "mesh_generators.h"
#include "problem.h"
#include "view_renderer.h"

namespace stipple::server {
namespace {

namespace fs = std::filesystem;

struct Built {
  fs::path root = fs::temp_directory_path() / ("stipple_views_" + std::to_string(getpid()));
  fs::path build = root / "build";
  Built() {
    fs::create_directories(root);
    test::write_obj(test::make_icosphere(2), root / "s.obj");
    const std::string cmd = std::string(STIPPLE_CLI_BIN) + " build '" + (root / "s.obj").string() +
                            "' -o '" + build.string() + "' --points 1500 --seed 1 > /dev/null";
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error("stipple build failed");
  }
  ~Built() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
};
Built& built() {
  static Built b;
  return b;
}

class ViewRendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    cache_ =
        built().root /
        ("cache-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  }
  ViewRendererParams params() const {
    ViewRendererParams p;
    p.render_binary = STIPPLE_CLI_BIN;
    p.cache_dir = cache_;
    return p;
  }
  static ViewOptions view(int azimuth) {
    return parse_view_query({{"width", "32"}, {"azimuth", std::to_string(azimuth)}});
  }
  int files_in_cache() const {
    int n = 0;
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(cache_, ec)) n += e.is_regular_file();
    return n;
  }
  fs::path cache_;
};

// Issue 11: tone and ink-from-colour reach `stipple render` in canonical form; others are 400.
TEST(ViewQuery, TakesToneAndInkFromColour) {
  const ViewOptions v = parse_view_query({{"tone", "color"}, {"ink-from-colour", "1"}});
  EXPECT_EQ(v, (ViewOptions{{"--ink-from-colour", ""}, {"--tone", "colour"}}));
  EXPECT_EQ(parse_view_query({{"tone", "both"}, {"ink-from-colour", "0"}}),
            (ViewOptions{{"--tone", "both"}}));
  for (const char* bad : {"dark", "", "--both"}) {
    try {
      parse_view_query({{"tone", bad}});
      ADD_FAILURE() << bad;
    } catch (const HttpProblem& e) {
      EXPECT_EQ(e.problem().status, 400);
    }
  }
}

TEST_F(ViewRendererTest, KeepsAtMostItsEntriesAndEvictsTheLeastRecentlyUsed) {
  auto p = params();
  p.max_cache_entries = 3;
  ViewRenderer r(p);
  const fs::path a = r.render("job1", built().build, view(0));
  const fs::path b = r.render("job1", built().build, view(10));
  r.render("job2", built().build, view(20));
  EXPECT_EQ(r.render("job1", built().build, view(0)), a);  // a is now the most recent
  const fs::path d = r.render("job2", built().build, view(30));
  EXPECT_TRUE(fs::exists(a));
  EXPECT_FALSE(fs::exists(b)) << "the least recently used view stays";
  EXPECT_TRUE(fs::exists(d));
  EXPECT_EQ(r.cached_views(), 3);
  for (int az = 40; az < 100; az += 10) r.render("job3", built().build, view(az));
  EXPECT_EQ(files_in_cache(), 3);
}

TEST_F(ViewRendererTest, KeepsItsBytesUnderTheBound) {
  auto p = params();
  ViewRenderer probe(p);
  const int64_t one = int64_t(fs::file_size(probe.render("j", built().build, view(0))));
  p.max_cache_bytes = one * 5 / 2;  // room for two views of about this size
  ViewRenderer r(p);
  for (int az = 10; az < 80; az += 10) r.render("j", built().build, view(az));
  EXPECT_LE(r.cached_bytes(), p.max_cache_bytes);
  EXPECT_LE(files_in_cache(), 3);
  EXPECT_GE(r.cached_views(), 1);
}

TEST_F(ViewRendererTest, CountsTheViewsOfAnEarlierRunAgainstTheBound) {
  {
    ViewRenderer r(params());
    for (int az = 0; az < 50; az += 10) r.render("j", built().build, view(az));
  }
  EXPECT_EQ(files_in_cache(), 5);
  auto p = params();
  p.max_cache_entries = 2;
  ViewRenderer r(p);
  EXPECT_EQ(files_in_cache(), 2);
  EXPECT_EQ(r.cached_views(), 2);
}

TEST_F(ViewRendererTest, BoundsTheNewViewsOneClientCausesButServesCachedOnes) {
  auto p = params();
  p.renders_per_client_per_minute = 2;
  ViewRenderer r(p);
  r.render("j", built().build, view(0), ViewFormat::kPng, "10.0.0.1");
  r.render("j", built().build, view(10), ViewFormat::kPng, "10.0.0.1");
  try {
    r.render("j", built().build, view(20), ViewFormat::kPng, "10.0.0.1");
    FAIL() << "a third new view within the minute was rendered";
  } catch (const HttpProblem& e) {
    EXPECT_EQ(e.problem().status, 503);
    EXPECT_NE(e.problem().detail.find("cached views are still served"), std::string::npos);
  }
  EXPECT_NO_THROW(r.render("j", built().build, view(0), ViewFormat::kPng, "10.0.0.1"));
  EXPECT_NO_THROW(r.render("j", built().build, view(20), ViewFormat::kPng, "10.0.0.2"));
  EXPECT_EQ(files_in_cache(), 3);
}

TEST_F(ViewRendererTest, BoundsTheNewViewsOfAllClientsTogether) {
  auto p = params();
  p.renders_per_minute = 3;
  ViewRenderer r(p);
  for (int i = 0; i < 3; ++i)
    r.render("j", built().build, view(10 * i), ViewFormat::kPng, "c" + std::to_string(i));
  EXPECT_THROW(r.render("j", built().build, view(90), ViewFormat::kPng, "c9"), HttpProblem);
}

TEST_F(ViewRendererTest, RendersSvgAndPdfViewsAsTheirOwnCacheEntries) {
  ViewRenderer r(params());
  const fs::path svg = r.render("j", built().build, view(0), ViewFormat::kSvg);
  const fs::path pdf = r.render("j", built().build, view(0), ViewFormat::kPdf);
  const fs::path png = r.render("j", built().build, view(0), ViewFormat::kPng);
  EXPECT_EQ(svg.extension(), ".svg");
  EXPECT_EQ(pdf.extension(), ".pdf");
  std::string head(5, '\0');
  std::ifstream(svg).read(head.data(), 5);
  EXPECT_EQ(head, "<?xml");
  std::ifstream(pdf).read(head.data(), 5);
  EXPECT_EQ(head, "%PDF-");
  EXPECT_NE(svg, png);
  EXPECT_EQ(r.cached_views(), 3);
  r.forget("j");
  EXPECT_EQ(r.cached_views(), 0);
  EXPECT_EQ(files_in_cache(), 0);
}

}  // namespace
}  // namespace stipple::server
