// GET /v1/jobs/{id}/view.svg and view.pdf over real HTTP on 127.0.0.1 (real server, workers and
// `stipple render` children), and the bound on what one unauthenticated reader can make the server
// render (issue 15: 20 random views used to mean 21 cached files and 12 s of render, unbounded).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <string>

#include "colour_assets.h"
#include "mesh_generators.h"
#include "server_process.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;

class ViewExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir("views");
    server_ = std::make_unique<ServerProcess>(
        dir_ / "data", std::vector<std::string>{"--render-bin", STIPPLE_CLI_BIN});
    write_obj(make_icosphere(2), dir_ / "s.obj");
    auto cli = server_->client();
    auto r = upload(cli, read_file(dir_ / "s.obj"), "s.obj", R"({"points":2000,"seed":3})");
    ASSERT_TRUE(r);
    job_ = wait_for_job(*server_, nlohmann::json::parse(r->body)["id"]);
    ASSERT_EQ(job_["status"], "succeeded") << job_.dump();
    base_ = "/v1/jobs/" + job_["id"].get<std::string>() + "/";
  }
  void TearDown() override {
    server_.reset();
    if (!HasFailure()) fs::remove_all(dir_);
  }
  int cached_view_files() const {
    int n = 0;
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(dir_ / "data" / "cache", ec))
      n += e.is_regular_file() && e.path().filename().string().starts_with("view-");
    return n;
  }
  fs::path dir_;
  std::unique_ptr<ServerProcess> server_;
  nlohmann::json job_;
  std::string base_;
};

TEST_F(ViewExportTest, ServesTheCurrentViewAsSvgAndPdfCachedByItsParameters) {
  auto cli = server_->client();
  auto a = cli.Get((base_ + "view.svg?width=200&height=150&azimuth=30&elevation=10").c_str());
  ASSERT_TRUE(a);
  ASSERT_EQ(a->status, 200) << a->body;
  EXPECT_EQ(a->get_header_value("Content-Type"), "image/svg+xml");
  EXPECT_EQ(a->body.rfind("<?xml", 0), 0u);
  EXPECT_NE(a->body.find("viewBox=\"0 0 200 150\""), std::string::npos);
  EXPECT_NE(a->body.find("<circle "), std::string::npos);
  auto b = cli.Get((base_ + "view.svg?elevation=10.0&azimuth=30&height=150&width=200").c_str());
  ASSERT_TRUE(b);
  EXPECT_EQ(a->get_header_value("ETag"), b->get_header_value("ETag"));
  EXPECT_TRUE(a->body == b->body);

  auto pdf = cli.Get((base_ + "view.pdf?width=200&height=150&azimuth=30&elevation=10").c_str());
  ASSERT_TRUE(pdf);
  ASSERT_EQ(pdf->status, 200) << pdf->body;
  EXPECT_EQ(pdf->get_header_value("Content-Type"), "application/pdf");
  EXPECT_EQ(pdf->body.rfind("%PDF-", 0), 0u);
  EXPECT_NE(pdf->get_header_value("ETag"), a->get_header_value("ETag"));

  auto plain = cli.Get((base_ + "view.svg").c_str());  // the default view
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->status, 200);
  auto bad = cli.Get((base_ + "view.svg?width=99999").c_str());
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(bad->get_header_value("Content-Type"), "application/problem+json");
  auto none = cli.Get("/v1/jobs/0123456789abcdef0123456789abcdef/view.pdf");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 404);
}

// Issue 11: tone and ink-from-colour reach the render of a coloured job (a vertex-coloured PLY,
// black where x < 0): each circle of view.svg gets its own fill, the tones draw different stipples,
// a bad tone is a 400 problem.
TEST_F(ViewExportTest, ToneAndInkFromColourDriveTheViewsOfAColouredJob) {
  auto cli = server_->client();
  const fs::path ply = write_coloured_ply(dir_ / "colour", 2);
  auto r = upload(cli, read_file(ply), "c.ply", R"({"points":3000,"seed":4})");
  ASSERT_TRUE(r);
  const nlohmann::json job = wait_for_job(*server_, nlohmann::json::parse(r->body)["id"]);
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  const std::string base = "/v1/jobs/" + job["id"].get<std::string>() + "/view.svg?width=200";
  auto count = [](const std::string& text, const std::string& needle) {
    size_t n = 0;
    for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
    return n;
  };
  auto coloured = cli.Get((base + "&ink-from-colour=1").c_str());
  ASSERT_TRUE(coloured);
  ASSERT_EQ(coloured->status, 200) << coloured->body;
  const size_t circles = count(coloured->body, "<circle");
  EXPECT_GT(circles, 100u);
  EXPECT_EQ(count(coloured->body, " fill=\"#"), circles + 2);  // + the paper and the group
  auto colour = cli.Get((base + "&tone=colour").c_str());
  auto lighting = cli.Get((base + "&tone=lighting").c_str());
  ASSERT_TRUE(colour && lighting);
  ASSERT_EQ(colour->status, 200);
  ASSERT_EQ(lighting->status, 200);
  EXPECT_NE(colour->get_header_value("ETag"), lighting->get_header_value("ETag"));
  EXPECT_NE(count(colour->body, "<circle"), count(lighting->body, "<circle"));
  auto bad = cli.Get((base + "&tone=dark").c_str());
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(bad->get_header_value("Content-Type"), "application/problem+json");
}

TEST_F(ViewExportTest, OneReaderCannotMakeTheServerRenderWithoutBound) {
  auto cli = server_->client();
  int rendered = 0, refused = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 24; ++i) {
    auto r = cli.Get((base_ + "preview.png?width=16&azimuth=" + std::to_string(i)).c_str());
    ASSERT_TRUE(r);
    if (r->status == 200) ++rendered;
    if (r->status == 503) {
      ++refused;
      EXPECT_FALSE(r->get_header_value("Retry-After").empty());
    }
  }
  // The default budget is 20 new views per client per minute (a slower machine frees some of it).
  if (std::chrono::steady_clock::now() - start < std::chrono::seconds(60)) {
    EXPECT_EQ(rendered, 20);
    EXPECT_EQ(refused, 4);
  }
  EXPECT_GE(refused, 1);
  EXPECT_LE(cached_view_files(), 20);
  // Cached views are still served, and the server goes on.
  auto again = cli.Get((base_ + "preview.png?width=16&azimuth=0").c_str());
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 200);
  EXPECT_EQ(cli.Get("/healthz")->status, 200);
}

}  // namespace
}  // namespace stipple::test
