// run_pipeline end to end on generated meshes: files, stats, progress, determinism, errors.
#include "pipeline/pipeline.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

class PipelineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("stipple_pipeline_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string read(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  }

  fs::path dir_;
};

TEST_F(PipelineTest, WritesEveryOutputFileWithConsistentCounts) {
  fs::path mesh = dir_ / "sphere.obj";
  test::write_obj(test::make_icosphere(3), mesh);
  JobOptions o;
  o.points = 5000;
  PipelineResult r = run_pipeline({mesh, dir_ / "out"}, o);

  for (const char* f : {"hierarchy.ply", "hierarchy.drc", "mesh.drc", "stats.json"}) {
    EXPECT_TRUE(fs::exists(dir_ / "out" / f)) << f;
  }
  EXPECT_GT(r.points, 5000 * 3 / 4);
  EXPECT_LT(r.points, 5000 * 5 / 4);
  PointHierarchy ply = read_hierarchy_ply(dir_ / "out" / "hierarchy.ply");
  EXPECT_EQ(int64_t(ply.size()), r.points);
  DecodedHierarchy drc = decode_hierarchy_drc(read_whole_file(dir_ / "out" / "hierarchy.drc"));
  EXPECT_EQ(int64_t(drc.points.size()), r.points);
  EXPECT_EQ(int(drc.info.level_counts.size()), r.levels);

  const nlohmann::json& s = r.stats;
  EXPECT_EQ(s["points"], r.points);
  EXPECT_EQ(s["input"]["faces_read"], 1280);
  for (const char* stage : {"load", "subdivide", "patch_hierarchy", "relaxation", "output"}) {
    EXPECT_TRUE(s["seconds"].contains(stage)) << stage;
  }
  ASSERT_EQ(s["spacing"].size(), size_t(r.levels));
  ASSERT_EQ(s["levels"].size(), size_t(r.levels));
  for (const auto& l : s["levels"]) {
    // A level that relaxed records its energy before and after every iteration.
    if (l["iterations"].get<int>() > 0) {
      EXPECT_EQ(l["energy"].size(), l["iterations"].get<size_t>() + 1);
    }
  }
  // stats.json on disk is what the result says.
  EXPECT_EQ(nlohmann::json::parse(read(dir_ / "out" / "stats.json")), s);
}

TEST_F(PipelineTest, ReportsEveryStageInOrderWithFractionsInRange) {
  fs::path mesh = dir_ / "torus.off";
  test::write_off(test::make_torus(1.0, 0.3, 48, 16), mesh);
  std::vector<std::string> stages;
  bool in_range = true;
  JobOptions o;
  o.points = 2000;
  run_pipeline({mesh, dir_ / "out"}, o, [&](std::string_view stage, double f) {
    in_range = in_range && f >= 0.0 && f <= 1.0;
    if (stages.empty() || stages.back() != stage) stages.emplace_back(stage);
  });
  EXPECT_TRUE(in_range);
  std::vector<std::string> expected = {"load", "subdivide", "patch_hierarchy", "relaxation",
                                       "output"};
  EXPECT_EQ(stages, expected);
}

TEST_F(PipelineTest, SameBytesWhateverTheThreadCount) {
  fs::path mesh = dir_ / "cube.ply";
  test::write_ply_binary(test::make_cube(12), mesh);
  JobOptions o;
  o.points = 4000;
  o.seed = 7;
  o.threads = 1;
  run_pipeline({mesh, dir_ / "t1"}, o);
  o.threads = 2;
  run_pipeline({mesh, dir_ / "t2"}, o);
  o.threads = 3;
  run_pipeline({mesh, dir_ / "t3"}, o);
  for (const char* f : {"hierarchy.ply", "hierarchy.drc", "mesh.drc"}) {
    std::string a = read(dir_ / "t1" / f);
    EXPECT_FALSE(a.empty());
    EXPECT_EQ(a, read(dir_ / "t2" / f)) << f;
    EXPECT_EQ(a, read(dir_ / "t3" / f)) << f;
  }
}

TEST_F(PipelineTest, OtherSeedGivesOtherPoints) {
  fs::path mesh = dir_ / "sphere.obj";
  test::write_obj(test::make_icosphere(3), mesh);
  JobOptions o;
  o.points = 2000;
  run_pipeline({mesh, dir_ / "a"}, o);
  o.seed = 2;
  run_pipeline({mesh, dir_ / "b"}, o);
  EXPECT_NE(read(dir_ / "a" / "hierarchy.ply"), read(dir_ / "b" / "hierarchy.ply"));
}

TEST_F(PipelineTest, FlipsNormalsOfClockwiseMeshesOutwards) {
  TriangleMesh m = test::make_icosphere(3);
  for (auto& t : m.triangles) std::swap(t[1], t[2]);  // wind clockwise: face normals point in
  fs::path mesh = dir_ / "inside_out.obj";
  test::write_obj(m, mesh);
  JobOptions o;
  o.points = 2000;
  PipelineResult r = run_pipeline({mesh, dir_ / "out"}, o);
  EXPECT_TRUE(r.stats["input"]["normals_flipped"].get<bool>());
  PointHierarchy h = read_hierarchy_ply(dir_ / "out" / "hierarchy.ply");
  for (size_t i = 0; i < h.size(); ++i) {
    const auto& p = h.position[i];
    const auto& n = h.normal[i];
    ASSERT_GT(p[0] * n[0] + p[1] * n[1] + p[2] * n[2], 0.5) << i;  // unit sphere: outward
  }
}

TEST_F(PipelineTest, SimplificationMethodWritesTheSameFiles) {
  fs::path mesh = dir_ / "sphere.obj";
  test::write_obj(test::make_icosphere(3), mesh);
  JobOptions o;
  o.points = 2000;
  o.method = "simplification";
  PipelineResult r = run_pipeline({mesh, dir_ / "out"}, o);
  EXPECT_GT(r.points, 0);
  for (const char* f : {"hierarchy.ply", "hierarchy.drc", "mesh.drc", "stats.json"}) {
    EXPECT_TRUE(fs::exists(dir_ / "out" / f)) << f;
  }
}

// The paper as written: 64 working faces per point, the token rule on every level (each level
// reports its energies), no polish - so the prefixes are far less even than ours.
TEST_F(PipelineTest, PaperRelaxationRelaxesEveryLevelOnAFinerGraph) {
  fs::path mesh = dir_ / "sphere.obj";
  test::write_obj(test::make_icosphere(3), mesh);
  JobOptions o;
  o.points = 2000;
  const PipelineResult ours = run_pipeline({mesh, dir_ / "ours"}, o);
  o.relaxation = "paper";
  const PipelineResult paper = run_pipeline({mesh, dir_ / "paper"}, o);
  EXPECT_GE(paper.stats["subdivision"]["faces_out"].get<int64_t>(), 64 * 2000);
  EXPECT_LT(ours.stats["subdivision"]["faces_out"].get<int64_t>(), 4 * 2000);
  for (const auto& l : paper.stats["levels"]) EXPECT_FALSE(l["energy"].empty()) << l.dump();
  EXPECT_EQ(paper.stats["options"]["relaxation"], "paper");
  EXPECT_FALSE(ours.stats["options"].contains("relaxation"));  // default: the bytes of old jobs
  const auto finest = [](const PipelineResult& r) {
    return r.stats["spacing"].back()["p1"].get<double>();
  };
  EXPECT_LT(finest(paper), 0.5);
  EXPECT_GT(finest(ours), 0.65);
}

TEST_F(PipelineTest, BadMeshThrowsInvalidInputAndWritesNothing) {
  fs::path mesh = dir_ / "bad.obj";
  std::ofstream(mesh) << "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n";
  EXPECT_THROW(run_pipeline({mesh, dir_ / "out"}, JobOptions{}), InvalidInput);
  EXPECT_FALSE(fs::exists(dir_ / "out" / "hierarchy.ply"));
}

}  // namespace
}  // namespace stipple
