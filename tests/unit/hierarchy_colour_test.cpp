// The optional colour attributes of the hierarchy files (issue 11): `albedo` and `colour` in
// hierarchy.drc and hierarchy.ply, written only for models with colour, and the pipeline's
// per-point albedo at exact surface positions.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "colour_assets.h"
#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"
#include "format_test_util.h"
#include "mesh_generators.h"
#include "pipeline/pipeline.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;

class HierarchyColourTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("stipple_colour_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

PointHierarchy coloured(size_t n) {
  PointHierarchy h = make_test_hierarchy(make_icosphere(2), n, 5);
  for (size_t i = 0; i < n; ++i) {
    h.albedo.push_back(uint8_t(i * 7));
    h.colour.push_back({uint8_t(i), uint8_t(i * 3), uint8_t(255 - i)});
  }
  return h;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

TEST_F(HierarchyColourTest, DracoRoundTripsAlbedoAndColourExactly) {
  const PointHierarchy h = coloured(300);
  for (bool lossless : {false, true}) {
    DracoParams p;
    p.lossless = lossless;
    const DecodedHierarchy d = decode_hierarchy_drc(encode_hierarchy_drc(h, {}, p));
    EXPECT_EQ(d.points.albedo, h.albedo);
    EXPECT_EQ(d.points.colour, h.colour);
  }
}

TEST_F(HierarchyColourTest, DracoWithoutColourHasNoOptionalAttributes) {
  PointHierarchy h = coloured(100);
  PointHierarchy plain = h;
  plain.albedo.clear();
  plain.colour.clear();
  const auto bytes = encode_hierarchy_drc(plain, {});
  const DecodedHierarchy d = decode_hierarchy_drc(bytes);
  EXPECT_TRUE(d.points.albedo.empty());
  EXPECT_TRUE(d.points.colour.empty());
  EXPECT_LT(bytes.size(), encode_hierarchy_drc(h, {}).size());
  // Albedo alone (a grey model) is allowed too.
  h.colour.clear();
  EXPECT_EQ(decode_hierarchy_drc(encode_hierarchy_drc(h, {})).points.albedo, h.albedo);
}

TEST_F(HierarchyColourTest, PlyRoundTripsColourAndKeepsTheColourlessLayout) {
  const PointHierarchy h = coloured(200);
  write_hierarchy_ply(h, dir_ / "c.ply");
  const PointHierarchy back = read_hierarchy_ply(dir_ / "c.ply");
  EXPECT_EQ(back.albedo, h.albedo);
  EXPECT_EQ(back.colour, h.colour);
  EXPECT_NE(slurp(dir_ / "c.ply").find("property uchar albedo\nproperty uchar red\n"),
            std::string::npos);
  PointHierarchy plain = h;
  plain.albedo.clear();
  plain.colour.clear();
  write_hierarchy_ply(plain, dir_ / "p.ply");
  EXPECT_EQ(slurp(dir_ / "p.ply").find("uchar"), std::string::npos);
  EXPECT_EQ(fs::file_size(dir_ / "c.ply") - fs::file_size(dir_ / "p.ply"),
            200u * 4 + std::string("property uchar albedo\nproperty uchar red\n"
                                   "property uchar green\nproperty uchar blue\n")
                           .size());
}

TEST_F(HierarchyColourTest, PlyRefusesUnknownExtraProperties) {
  write_hierarchy_ply(coloured(10), dir_ / "c.ply");
  std::string s = slurp(dir_ / "c.ply");
  s.replace(s.find("uchar albedo"), 12, "uchar albedx");
  std::ofstream(dir_ / "bad.ply", std::ios::binary) << s;
  EXPECT_THROW(read_hierarchy_ply(dir_ / "bad.ply"), InvalidInput);
}

TEST_F(HierarchyColourTest, PipelineStoresTheAlbedoOfTheTexturedPlane) {
  const fs::path obj = write_textured_plane(dir_ / "in", 8);
  JobOptions o;
  o.points = 4000;
  o.seed = 3;
  run_pipeline({obj, dir_ / "out"}, o);
  const DecodedHierarchy d = read_hierarchy_drc(dir_ / "out" / "hierarchy.drc");
  ASSERT_EQ(d.points.albedo.size(), d.points.size());
  ASSERT_EQ(d.points.colour.size(), d.points.size());
  int black = 0, white = 0;
  for (size_t i = 0; i < d.points.size(); ++i) {
    const float x = d.points.position[i][0];
    // Within a texel of the border, or of the edges where the (repeating) texture wraps.
    if (std::abs(x - 0.5f) < 1.0f / 64 || x < 1.0f / 64 || x > 1 - 1.0f / 64) continue;
    if (x < 0.5f) {
      EXPECT_EQ(d.points.albedo[i], 0) << x;
      ++black;
    } else {
      EXPECT_EQ(d.points.albedo[i], 255) << x;
      EXPECT_EQ(d.points.colour[i], (std::array<uint8_t, 3>{255, 255, 255}));
      ++white;
    }
  }
  EXPECT_GT(black, 1500);
  EXPECT_GT(white, 1500);
  EXPECT_EQ(read_hierarchy_ply(dir_ / "out" / "hierarchy.ply").albedo, d.points.albedo);
}

TEST_F(HierarchyColourTest, PipelineGivesColourlessMeshesNoColourAttributes) {
  write_obj(make_icosphere(3), dir_ / "plain.obj");
  JobOptions o;
  o.points = 2000;
  run_pipeline({dir_ / "plain.obj", dir_ / "out"}, o);
  EXPECT_TRUE(read_hierarchy_drc(dir_ / "out" / "hierarchy.drc").points.albedo.empty());
  EXPECT_EQ(slurp(dir_ / "out" / "hierarchy.ply").find("albedo"), std::string::npos);
}

TEST_F(HierarchyColourTest, PipelineColoursVertexColouredPly) {
  JobOptions o;
  o.points = 3000;
  run_pipeline({write_coloured_ply(dir_ / "in", 4), dir_ / "out"}, o);
  const DecodedHierarchy d = read_hierarchy_drc(dir_ / "out" / "hierarchy.drc");
  ASSERT_EQ(d.points.albedo.size(), d.points.size());
  int far_checked = 0;
  for (size_t i = 0; i < d.points.size(); ++i) {
    const float x = d.points.position[i][0];
    if (std::abs(x) < 0.1f) continue;  // triangles across x = 0 blend the two colours
    EXPECT_EQ(d.points.albedo[i], x < 0 ? 0 : 255) << x;
    ++far_checked;
  }
  EXPECT_GT(far_checked, 2000);
}

}  // namespace
}  // namespace stipple::test
