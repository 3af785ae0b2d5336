// The `stipple` binary as a user meets it: exit codes and one-line messages naming the file.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "mesh_generators.h"

namespace {

namespace fs = std::filesystem;

struct RunResult {
  int status;
  std::string out;  // stdout and stderr
};

RunResult run(const std::string& args) {
  std::string cmd = std::string(STIPPLE_CLI_BIN) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  RunResult r{-1, {}};
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

size_t lines(const std::string& s) {
  size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

class CliBuildTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("stipple_cli_build_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CliBuildTest, BuildsAGeneratedMesh) {
  stipple::test::write_obj(stipple::test::make_icosphere(2), dir_ / "s.obj");
  RunResult r = run("build " + (dir_ / "s.obj").string() + " -o " + (dir_ / "out").string() +
              " --points 1000");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "hierarchy.drc"));
  EXPECT_EQ(lines(r.out), 1u) << r.out;  // quiet when not a terminal: only the summary
}

TEST_F(CliBuildTest, MissingFileExitsTwoWithOneLineNamingIt) {
  RunResult r = run("build " + (dir_ / "nope.obj").string() + " -o " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.out), 1u) << r.out;
  EXPECT_NE(r.out.find("nope.obj"), std::string::npos) << r.out;
}

TEST_F(CliBuildTest, UnknownFormatExitsTwo) {
  std::ofstream(dir_ / "mesh.xyz") << "1 2 3\n";
  RunResult r = run("build " + (dir_ / "mesh.xyz").string() + " -o " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.out), 1u) << r.out;
  EXPECT_NE(r.out.find("mesh.xyz"), std::string::npos) << r.out;
}

TEST_F(CliBuildTest, TruncatedPlyExitsTwo) {
  stipple::test::write_ply_binary(stipple::test::make_icosphere(2), dir_ / "full.ply");
  std::ifstream in(dir_ / "full.ply", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dir_ / "cut.ply", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  RunResult r = run("build " + (dir_ / "cut.ply").string() + " -o " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.out), 1u) << r.out;
  EXPECT_NE(r.out.find("cut.ply"), std::string::npos) << r.out;
}

TEST_F(CliBuildTest, BadOptionsExitTwo) {
  stipple::test::write_obj(stipple::test::make_icosphere(1), dir_ / "s.obj");
  for (const char* opt : {"--points 12", "--points many", "--seed -1", "--method magic",
                          "--frobnicate 3"}) {
    RunResult r = run("build " + (dir_ / "s.obj").string() + " -o " + (dir_ / "out").string() + " " +
                opt);
    EXPECT_EQ(r.status, 2) << opt << ": " << r.out;
    EXPECT_EQ(lines(r.out), 1u) << opt << ": " << r.out;
  }
}

TEST_F(CliBuildTest, NoArgumentsPrintsUsageAndExitsTwo) {
  RunResult r = run("");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("usage"), std::string::npos);
}

}  // namespace
