// `stipple info` and `stipple export`, run in-process on real files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"
#include "format_test_util.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

class CliFormat : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("stipple_cli_format_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    mesh_ = test::make_icosphere(2);
    h_ = test::make_test_hierarchy(mesh_, 700, 19);
    info_ = test::make_test_info(h_, mesh_);
    info_.seed = 12345678901234567ull;
    write_hierarchy_drc(h_, info_, dir_ / "hierarchy.drc");
    write_mesh_drc(mesh_, dir_ / "mesh.drc");
    write_hierarchy_ply(h_, info_, dir_ / "hierarchy.ply");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs a command, returns its stdout; the exit code must be 0.
  static std::string run(int (*cmd)(const cli::Args&), const cli::Args& args) {
    ::testing::internal::CaptureStdout();
    int rc = -1;
    try {
      rc = cmd(args);
    } catch (...) {
      ::testing::internal::GetCapturedStdout();
      throw;
    }
    std::string out = ::testing::internal::GetCapturedStdout();
    EXPECT_EQ(rc, 0);
    return out;
  }

  fs::path dir_;
  TriangleMesh mesh_;
  PointHierarchy h_;
  HierarchyInfo info_;
};

TEST_F(CliFormat, InfoPrintsMetadataAndPerLevelCounts) {
  const std::string out = run(cli::run_info, {(dir_ / "hierarchy.drc").string()});
  EXPECT_NE(out.find("stipple-hierarchy version 1"), std::string::npos) << out;
  EXPECT_NE(out.find("700 in " + std::to_string(info_.level_counts.size()) + " levels"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("12345678901234567"), std::string::npos) << out;
  // The coarsest level's line: its count equals its prefix.
  const size_t top = info_.level_counts.size() - 1;
  const std::string c = std::to_string(info_.level_counts[top]);
  EXPECT_NE(out.find(std::to_string(top) + std::string(10 - c.size() + 1, ' ') + c),
            std::string::npos)
      << out;
}

TEST_F(CliFormat, InfoJsonMatchesTheFile) {
  const nlohmann::json j =
      nlohmann::json::parse(run(cli::run_info, {(dir_ / "hierarchy.drc").string(), "--json"}));
  EXPECT_EQ(j["format"], "stipple-hierarchy");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["points"], 700);
  EXPECT_EQ(j["level_counts"].get<std::vector<int64_t>>(), info_.level_counts);
  EXPECT_EQ(j["level_prefix"][0], 700);
  EXPECT_EQ(j["seed"].get<uint64_t>(), info_.seed);
  EXPECT_EQ(j["options"]["method"], "graph");  // options shown as JSON, not a string
  EXPECT_EQ((j["bbox_max"].get<std::array<float, 3>>()), info_.bbox_max);
  EXPECT_EQ(j["bytes"].get<uint64_t>(), fs::file_size(dir_ / "hierarchy.drc"));
}

TEST_F(CliFormat, InfoReadsMeshDrcAndHierarchyPly) {
  const nlohmann::json m =
      nlohmann::json::parse(run(cli::run_info, {(dir_ / "mesh.drc").string(), "--json"}));
  EXPECT_EQ(m["format"], "stipple-mesh");
  EXPECT_EQ(m["faces"], mesh_.triangles.size());
  const nlohmann::json p =
      nlohmann::json::parse(run(cli::run_info, {(dir_ / "hierarchy.ply").string(), "--json"}));
  EXPECT_EQ(p["encoding"], "ply");
  EXPECT_EQ(p["points"], 700);
  EXPECT_EQ(p["level_counts"].get<std::vector<int64_t>>(), info_.level_counts);
}

TEST_F(CliFormat, ExportWritesThePlyOfTheDecodedHierarchy) {
  const fs::path out = dir_ / "exported.ply";
  run(cli::run_export, {(dir_ / "hierarchy.drc").string(), "-o", out.string()});
  const DecodedHierarchy d = read_hierarchy_drc(dir_ / "hierarchy.drc");
  const PlyHierarchyFile f = read_hierarchy_ply_file(out);
  EXPECT_EQ(f.points.position, d.points.position);
  EXPECT_EQ(f.points.radius, h_.radius);
  EXPECT_EQ(f.points.level, h_.level);
  EXPECT_EQ(f.points.face, h_.face);
  EXPECT_EQ(f.points.uv, d.points.uv);
  EXPECT_EQ(f.info.level_counts, info_.level_counts);
  EXPECT_EQ(f.info.seed, info_.seed);
  EXPECT_EQ(f.info.options_json, info_.options_json);
}

TEST_F(CliFormat, BadFilesAreInvalidInputNamingTheFile) {
  const fs::path junk = dir_ / "junk.drc";
  { std::ofstream(junk) << "DRACO garbage garbage"; }
  for (const cli::Args& args :
       {cli::Args{junk.string()}, cli::Args{(dir_ / "missing.drc").string()},
        cli::Args{(dir_ / "mesh.drc").string(), "--bogus"}, cli::Args{}}) {
    EXPECT_THROW(run(cli::run_info, args), InvalidInput);
  }
  try {
    run(cli::run_info, {junk.string()});
  } catch (const InvalidInput& e) {
    EXPECT_EQ(std::string(e.what()).rfind(junk.string() + ": ", 0), 0u) << e.what();
  }
  EXPECT_THROW(run(cli::run_export, {junk.string(), "-o", (dir_ / "x.ply").string()}),
               InvalidInput);
  EXPECT_THROW(
      run(cli::run_export, {(dir_ / "mesh.drc").string(), "-o", (dir_ / "x.ply").string()}),
      InvalidInput);
  EXPECT_THROW(run(cli::run_export, {(dir_ / "hierarchy.drc").string()}), InvalidInput);
  EXPECT_THROW(run(cli::run_export, {(dir_ / "hierarchy.drc").string(), "-o",
                                     (dir_ / "no" / "such" / "x.ply").string()}),
               InvalidInput);
  EXPECT_FALSE(fs::exists(dir_ / "x.ply"));
}

}  // namespace
}  // namespace stipple
