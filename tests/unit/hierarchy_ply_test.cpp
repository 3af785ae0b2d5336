#include "format/hierarchy_ply.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "errors/errors.h"
#include "format_test_util.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

class HierarchyPly : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("stipple_ply_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string read_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  static void write_bytes(const fs::path& p, const std::string& s) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(s.data(), static_cast<std::streamsize>(s.size()));
  }

  fs::path dir_;
};

std::string valid_header(const std::string& count) {
  return "ply\nformat binary_little_endian 1.0\nelement vertex " + count +
         "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\n"
         "property float ny\nproperty float nz\nproperty float radius\nproperty int level\n"
         "property int face\nproperty float u\nproperty float v\nend_header\n";
}

TEST_F(HierarchyPly, RoundTripsEveryValueExactlyAndInOrder) {
  const TriangleMesh mesh = test::make_icosphere(2);
  const PointHierarchy h = test::make_test_hierarchy(mesh, 1000, 11);
  const fs::path p = dir_ / "h.ply";
  write_hierarchy_ply(h, p);
  const PointHierarchy back = read_hierarchy_ply(p);
  ASSERT_EQ(back.size(), h.size());
  EXPECT_EQ(back.position, h.position);
  EXPECT_EQ(back.normal, h.normal);
  EXPECT_EQ(back.radius, h.radius);
  EXPECT_EQ(back.level, h.level);
  EXPECT_EQ(back.face, h.face);
  EXPECT_EQ(back.uv, h.uv);
}

TEST_F(HierarchyPly, WritesTheExactPropertyListAnd44BytesPerPoint) {
  const PointHierarchy h = test::make_test_hierarchy(test::make_icosphere(1), 37, 3);
  const fs::path p = dir_ / "h.ply";
  write_hierarchy_ply(h, p);
  const std::string bytes = read_bytes(p);
  const size_t end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = bytes.substr(0, end + 11);
  // Comments aside, the header is exactly the contract's.
  std::string no_comments;
  size_t at = 0;
  while (at < header.size()) {
    const size_t nl = header.find('\n', at);
    const std::string line = header.substr(at, nl - at + 1);
    if (line.rfind("comment ", 0) != 0) no_comments += line;
    at = nl + 1;
  }
  EXPECT_EQ(no_comments, valid_header("37"));
  EXPECT_EQ(bytes.size() - header.size(), 37u * 44u);
  // First point's x as little-endian float right after the header.
  float x = 0;
  std::memcpy(&x, bytes.data() + header.size(), 4);
  EXPECT_EQ(x, h.position[0][0]);
}

TEST_F(HierarchyPly, RoundTripsInfoInHeaderComments) {
  const TriangleMesh mesh = test::make_icosphere(2);
  const PointHierarchy h = test::make_test_hierarchy(mesh, 500, 5);
  HierarchyInfo info = test::make_test_info(h, mesh);
  info.surface_area = 12.566370614359172;
  info.seed = 18446744073709551615ull;
  const fs::path p = dir_ / "h.ply";
  write_hierarchy_ply(h, info, p);
  const PlyHierarchyFile back = read_hierarchy_ply_file(p);
  EXPECT_EQ(back.points.radius, h.radius);
  EXPECT_EQ(back.info.level_counts, info.level_counts);
  EXPECT_EQ(back.info.surface_area, info.surface_area);
  EXPECT_EQ(back.info.bbox_min, info.bbox_min);
  EXPECT_EQ(back.info.bbox_max, info.bbox_max);
  EXPECT_EQ(back.info.options_json, info.options_json);
  EXPECT_EQ(back.info.seed, info.seed);
}

TEST_F(HierarchyPly, ComputesLevelCountsWhenHeaderHasNone) {
  const TriangleMesh mesh = test::make_icosphere(1);
  const PointHierarchy h = test::make_test_hierarchy(mesh, 300, 9);
  const fs::path p = dir_ / "h.ply";
  write_hierarchy_ply(h, p);
  EXPECT_EQ(read_hierarchy_ply_file(p).info.level_counts,
            test::make_test_info(h, mesh).level_counts);
}

TEST_F(HierarchyPly, RoundTripsAnEmptyHierarchy) {
  const fs::path p = dir_ / "h.ply";
  write_hierarchy_ply(PointHierarchy{}, p);
  EXPECT_EQ(read_hierarchy_ply(p).size(), 0u);
}

TEST_F(HierarchyPly, LeavesNoTemporaryFileAndReplacesAnOldFile) {
  const fs::path p = dir_ / "h.ply";
  write_bytes(p, "old");
  const PointHierarchy h = test::make_test_hierarchy(test::make_icosphere(1), 10, 1);
  write_hierarchy_ply(h, p);
  EXPECT_EQ(read_hierarchy_ply(p).size(), 10u);
  size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1u);
}

TEST_F(HierarchyPly, RefusesArraysOfDifferentLengths) {
  PointHierarchy h = test::make_test_hierarchy(test::make_icosphere(1), 10, 1);
  h.face.pop_back();
  EXPECT_THROW(write_hierarchy_ply(h, dir_ / "h.ply"), Internal);
}

TEST_F(HierarchyPly, RejectsTruncatedPly) {
  const PointHierarchy h = test::make_test_hierarchy(test::make_icosphere(1), 20, 2);
  const fs::path p = dir_ / "h.ply";
  write_hierarchy_ply(h, p);
  const std::string bytes = read_bytes(p);
  const fs::path t = dir_ / "t.ply";
  // Every prefix, header and body, is refused with InvalidInput naming the file.
  for (size_t len = 0; len < bytes.size(); ++len) {
    write_bytes(t, bytes.substr(0, len));
    try {
      read_hierarchy_ply(t);
      ADD_FAILURE() << "prefix of " << len << " bytes accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(t.string()), std::string::npos) << e.what();
    }
  }
}

TEST_F(HierarchyPly, RejectsHeaderDeclaringMoreVerticesThanTheFileHolds) {
  const fs::path p = dir_ / "h.ply";
  // A count that would need petabytes if trusted: must fail on the size check, not allocate.
  write_bytes(p, valid_header("1000000000000000") + std::string(44 * 3, '\0'));
  try {
    read_hierarchy_ply(p);
    FAIL() << "accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  write_bytes(p, valid_header("4") + std::string(44 * 3, '\0'));
  EXPECT_THROW(read_hierarchy_ply(p), InvalidInput);
  write_bytes(p, valid_header("18446744073709551615") + std::string(44, '\0'));
  EXPECT_THROW(read_hierarchy_ply(p), InvalidInput);
  write_bytes(p, valid_header("99999999999999999999999") + std::string(44, '\0'));
  EXPECT_THROW(read_hierarchy_ply(p), InvalidInput);
}

TEST_F(HierarchyPly, RejectsTrailingBytes) {
  const fs::path p = dir_ / "h.ply";
  write_bytes(p, valid_header("2") + std::string(44 * 2 + 1, '\0'));
  EXPECT_THROW(read_hierarchy_ply(p), InvalidInput);
  write_bytes(p, valid_header("2") + std::string(44 * 2, '\0'));
  EXPECT_EQ(read_hierarchy_ply(p).size(), 2u);
}

TEST_F(HierarchyPly, RejectsOtherLayouts) {
  const fs::path p = dir_ / "h.ply";
  const std::string body(44, '\0');
  auto replaced = [](std::string s, const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const std::string good = valid_header("1");
  const std::string bad_headers[] = {
      replaced(good, "binary_little_endian", "ascii"),
      replaced(good, "binary_little_endian", "binary_big_endian"),
      replaced(good, "property float x\nproperty float y", "property float y\nproperty float x"),
      replaced(good, "property int level", "property float level"),
      replaced(good, "property float v\n", "property float v\nproperty float w\n"),
      replaced(good, "property float v\n", ""),
      replaced(good, "end_header\n", "element face 0\nend_header\n"),
      replaced(good, "ply\n", "plx\n"),
      replaced(good, "element vertex 1", "element vertex -1"),
  };
  for (const auto& header : bad_headers) {
    write_bytes(p, header + body);
    EXPECT_THROW(read_hierarchy_ply(p), InvalidInput) << header;
  }
  // Type aliases and unknown comments are fine.
  write_bytes(p, replaced(replaced(good, "float x", "float32 x"), "ply\n",
                          "ply\ncomment made elsewhere\ncomment stipple future_key 1 2\n") +
                     body);
  EXPECT_EQ(read_hierarchy_ply(p).size(), 1u);
}

TEST_F(HierarchyPly, RejectsBadValues) {
  const fs::path p = dir_ / "h.ply";
  PointHierarchy h = test::make_test_hierarchy(test::make_icosphere(1), 5, 4);
  PointHierarchy bad = h;
  bad.level[2] = -1;
  write_hierarchy_ply(bad, p);
  EXPECT_THROW(read_hierarchy_ply(p), InvalidInput);
  bad = h;
  bad.face[1] = -5;
  write_hierarchy_ply(bad, p);
  EXPECT_THROW(read_hierarchy_ply(p), InvalidInput);
  bad = h;
  bad.position[3][1] = std::nanf("");
  write_hierarchy_ply(bad, p);
  EXPECT_THROW(read_hierarchy_ply(p), InvalidInput);
  bad = h;
  bad.level[0] = 1 << 30;  // would need a huge per-level table if trusted
  write_hierarchy_ply(bad, p);
  EXPECT_THROW(read_hierarchy_ply(p), InvalidInput);
}

TEST_F(HierarchyPly, RejectsLevelCountsThatDisagreeWithThePoints) {
  const TriangleMesh mesh = test::make_icosphere(1);
  const PointHierarchy h = test::make_test_hierarchy(mesh, 50, 4);
  HierarchyInfo info = test::make_test_info(h, mesh);
  const fs::path p = dir_ / "h.ply";
  write_hierarchy_ply(h, info, p);
  // A file whose comment disagrees with its points is refused.
  std::string bytes = read_bytes(p);
  const size_t at = bytes.find("comment stipple level_counts ");
  ASSERT_NE(at, std::string::npos);
  bytes.insert(at + std::string("comment stipple level_counts ").size(), "1");
  write_bytes(p, bytes);
  EXPECT_THROW(read_hierarchy_ply(p), InvalidInput);
  // And the writer refuses to produce one.
  info.level_counts[0] += 1;
  EXPECT_THROW(write_hierarchy_ply(h, info, p), Internal);
}

TEST_F(HierarchyPly, RejectsMissingFileNamingIt) {
  const fs::path p = dir_ / "nope.ply";
  try {
    read_hierarchy_ply(p);
    FAIL() << "accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("nope.ply"), std::string::npos);
  }
}

}  // namespace
}  // namespace stipple
