// The benchmark contestants made here: the RTA simplification baseline and uniform sampling.
#include "baseline/point_cloud_ply.h"
#include "baseline/simplification_hierarchy.h"
#include "baseline/uniform_sampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "errors/errors.h"
#include "format/hierarchy_ply.h"
#include "geometry/vec3.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

Vec3 corner(const TriangleMesh& m, int32_t face, int c) {
  const auto& p = m.positions[m.triangles[size_t(face)][size_t(c)]];
  return {p[0], p[1], p[2]};
}

double bbox_diagonal(const TriangleMesh& m) {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& p : m.positions) {
    lo = {std::min(lo.x, double(p[0])), std::min(lo.y, double(p[1])), std::min(lo.z, double(p[2]))};
    hi = {std::max(hi.x, double(p[0])), std::max(hi.y, double(p[1])), std::max(hi.z, double(p[2]))};
  }
  return distance(lo, hi);
}

// Every point lies on its input face: valid barycentrics, position = barycentric point, on the
// face's plane, and the stored normal is the face's.
void ExpectPointsOnTheirFaces(const PointHierarchy& h, const TriangleMesh& m) {
  const double tol = 1e-6 * bbox_diagonal(m);
  ASSERT_EQ(h.position.size(), h.size());
  ASSERT_EQ(h.normal.size(), h.size());
  ASSERT_EQ(h.level.size(), h.size());
  ASSERT_EQ(h.face.size(), h.size());
  ASSERT_EQ(h.uv.size(), h.size());
  for (size_t i = 0; i < h.size(); ++i) {
    ASSERT_GE(h.face[i], 0);
    ASSERT_LT(size_t(h.face[i]), m.triangles.size());
    const float u = h.uv[i][0], v = h.uv[i][1];
    ASSERT_GE(u, 0.0f) << i;
    ASSERT_GE(v, 0.0f) << i;
    ASSERT_LE(double(u) + double(v), 1.0) << i;
    const Vec3 a = corner(m, h.face[i], 0), b = corner(m, h.face[i], 1),
               c = corner(m, h.face[i], 2);
    const Vec3 p{h.position[i][0], h.position[i][1], h.position[i][2]};
    const Vec3 n = normalized(cross(b - a, c - a));
    ASSERT_LE(std::abs(dot(p - a, n)), tol) << i;
    ASSERT_LE(distance(p, a * (1.0 - u - v) + b * u + c * v), 10 * tol) << i;
    const Vec3 sn{h.normal[i][0], h.normal[i][1], h.normal[i][2]};
    ASSERT_NEAR(dot(sn, n), 1.0, 1e-5) << i;
  }
}

void ExpectRadiiNonIncreasingAndLevelsPrefixOrdered(const PointHierarchy& h) {
  for (size_t i = 1; i < h.size(); ++i) {
    ASSERT_LE(h.radius[i], h.radius[i - 1]) << i;
    ASSERT_LE(h.level[i], h.level[i - 1]) << i;
    ASSERT_GT(h.radius[i], 0.0f) << i;
  }
  ASSERT_GT(h.size(), 0u);
  EXPECT_EQ(h.level.back(), 0);
}

bool SameBytes(const PointHierarchy& a, const PointHierarchy& b) {
  return a.position == b.position && a.normal == b.normal && a.radius == b.radius &&
         a.level == b.level && a.face == b.face && a.uv == b.uv;
}

double MinDistanceBetweenPoints(const PointHierarchy& h, size_t n) {
  double best = 1e300;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const Vec3 p{h.position[i][0], h.position[i][1], h.position[i][2]};
      const Vec3 q{h.position[j][0], h.position[j][1], h.position[j][2]};
      best = std::min(best, distance(p, q));
    }
  return best;
}

TEST(SimplificationHierarchy, PointsLieOnTheirInputFaces) {
  const TriangleMesh m = test::make_torus(1.0, 0.35, 40, 20);
  SimplificationParams p;
  p.target_points = 600;
  const SimplificationResult r = build_simplification_hierarchy(m, p);
  ExpectPointsOnTheirFaces(r.points, m);
}

TEST(SimplificationHierarchy, RadiiAreNonIncreasingAndLevelsFormPrefixes) {
  const TriangleMesh m = test::make_icosphere(3);
  SimplificationParams p;
  p.target_points = 500;
  const SimplificationResult r = build_simplification_hierarchy(m, p);
  ExpectRadiiNonIncreasingAndLevelsPrefixOrdered(r.points);
  EXPECT_GE(r.points.level.front(), 4);  // 500 halves down to ~16 at the top
}

TEST(SimplificationHierarchy, SubdividesACoarseMeshToReachTheTarget) {
  const TriangleMesh m = test::make_icosahedron();  // 12 vertices
  SimplificationParams p;
  p.target_points = 2000;
  const SimplificationResult r = build_simplification_hierarchy(m, p);
  EXPECT_EQ(r.subdivision_rounds, 4);  // 12 -> 42 -> 162 -> 642 -> 2562 vertices
  EXPECT_EQ(r.working_vertices, 2562);
  EXPECT_EQ(r.points.size(), 2000u);
  EXPECT_GE(r.collapses, 2562 - 20);
  ExpectPointsOnTheirFaces(r.points, m);
  ExpectRadiiNonIncreasingAndLevelsPrefixOrdered(r.points);
}

TEST(SimplificationHierarchy, KeepsEveryVertexOfAFineEnoughMeshWithoutSubdividing) {
  const TriangleMesh m = test::make_grid(1.0, 20);  // 441 vertices, open boundary
  SimplificationParams p;
  p.target_points = 441;
  const SimplificationResult r = build_simplification_hierarchy(m, p);
  EXPECT_EQ(r.subdivision_rounds, 0);
  EXPECT_EQ(r.points.size(), 441u);
  ExpectPointsOnTheirFaces(r.points, m);
  // Jittered vertices stay distinct: no two points coincide.
  EXPECT_GT(MinDistanceBetweenPoints(r.points, r.points.size()), 1e-4);
}

TEST(SimplificationHierarchy, CoarsePrefixIsSpreadOverTheSurface) {
  // The first points survive the simplification the longest: they must not bunch up. On the unit
  // sphere the closest pair of the 40 coarsest points is 0.27-0.31 apart for seeds 1-5; for 40
  // uniform random points it is 0.05 (median) and below 0.16 in 200 of 200 draws.
  const TriangleMesh m = test::make_icosphere(4);
  SimplificationParams p;
  p.target_points = 2562;
  const SimplificationResult r = build_simplification_hierarchy(m, p);
  EXPECT_GT(MinDistanceBetweenPoints(r.points, 40), 0.2);
}

TEST(SimplificationHierarchy, SameSeedGivesSameBytesAndAnotherSeedDiffers) {
  const TriangleMesh m = test::make_cube(6);
  SimplificationParams p;
  p.target_points = 300;
  const auto a = build_simplification_hierarchy(m, p);
  const auto b = build_simplification_hierarchy(m, p);
  EXPECT_TRUE(SameBytes(a.points, b.points));
  p.seed = 2;
  const auto c = build_simplification_hierarchy(m, p);
  EXPECT_FALSE(SameBytes(a.points, c.points));
}

TEST(SimplificationHierarchy, RejectsBadParametersAndEmptyMesh) {
  const TriangleMesh m = test::make_icosahedron();
  SimplificationParams p;
  p.target_points = 0;
  EXPECT_THROW(build_simplification_hierarchy(m, p), InvalidInput);
  p.target_points = 100;
  p.jitter = 1.5;
  EXPECT_THROW(build_simplification_hierarchy(m, p), InvalidInput);
  EXPECT_THROW(build_simplification_hierarchy(TriangleMesh{}, {}), InvalidInput);
  TriangleMesh bad = m;
  bad.triangles[3][1] = 999;
  EXPECT_THROW(build_simplification_hierarchy(bad, {}), InvalidInput);
}

TEST(UniformSampling, ProducesTheRequestedCountOnTheSurface) {
  const TriangleMesh m = test::make_torus(1.0, 0.3, 32, 16);
  UniformSamplingParams p;
  p.points = 3000;
  const PointHierarchy h = build_uniform_sampling(m, p);
  EXPECT_EQ(h.size(), 3000u);
  ExpectPointsOnTheirFaces(h, m);
  ExpectRadiiNonIncreasingAndLevelsPrefixOrdered(h);
}

TEST(UniformSampling, PointsAreAreaWeighted) {
  // A grid of equal faces: each half of the square gets half the points within 4 sigma.
  const TriangleMesh m = test::make_grid(2.0, 8);
  UniformSamplingParams p;
  p.points = 10000;
  const PointHierarchy h = build_uniform_sampling(m, p);
  const auto left = std::count_if(h.position.begin(), h.position.end(),
                                  [](const std::array<float, 3>& q) { return q[0] < 1.0f; });
  EXPECT_NEAR(double(left), 5000.0, 4 * std::sqrt(10000 * 0.25));
}

TEST(UniformSampling, SameSeedGivesSameBytesAndAnotherSeedDiffers) {
  const TriangleMesh m = test::make_icosphere(2);
  UniformSamplingParams p;
  p.points = 1000;
  const PointHierarchy a = build_uniform_sampling(m, p);
  EXPECT_TRUE(SameBytes(a, build_uniform_sampling(m, p)));
  p.seed = 7;
  EXPECT_FALSE(SameBytes(a, build_uniform_sampling(m, p)));
}

TEST(UniformSampling, RejectsZeroPointsAndEmptyMesh) {
  UniformSamplingParams p;
  p.points = 0;
  EXPECT_THROW(build_uniform_sampling(test::make_icosahedron(), p), InvalidInput);
  EXPECT_THROW(build_uniform_sampling(TriangleMesh{}, {}), InvalidInput);
}

// A scratch folder per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            (std::string("stipple_baseline_test_") + info->test_suite_name() + "_" + info->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::filesystem::path file(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

void WriteBytes(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

template <class T>
void Append(std::string& out, T v, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

TEST(PointCloudPly, ReadsAsciiWithLevelsAndSkipsOtherProperties) {
  TempDir dir;
  WriteBytes(dir.file("a.ply"),
             "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\n"
             "property float x\nproperty float nx\nproperty float y\nproperty float z\n"
             "property int level\nelement face 0\nproperty list uchar int vertex_indices\n"
             "end_header\n1 9 2 3 2\n4 9 5 6 1\n7 9 8 9 0\n");
  const PointCloud c = read_point_cloud_ply(dir.file("a.ply"));
  ASSERT_EQ(c.position.size(), 3u);
  EXPECT_EQ(c.position[1], (std::array<float, 3>{4, 5, 6}));
  EXPECT_EQ(c.level, (std::vector<int32_t>{2, 1, 0}));
}

TEST(PointCloudPly, ReadsBinaryBothEndiannessesAfterAnEarlierElement) {
  TempDir dir;
  for (bool big : {false, true}) {
    std::string bytes = std::string("ply\nformat ") +
                        (big ? "binary_big_endian" : "binary_little_endian") +
                        " 1.0\nelement camera 1\nproperty list uchar float k\n"
                        "element vertex 2\nproperty double x\nproperty double y\n"
                        "property double z\nproperty uchar red\nend_header\n";
    Append<uint8_t>(bytes, 2);
    Append<float>(bytes, 1.5f, big);
    Append<float>(bytes, 2.5f, big);
    for (double v : {1.0, 2.0, 3.0}) Append<double>(bytes, v, big);
    Append<uint8_t>(bytes, 255);
    for (double v : {-1.0, -2.0, -3.0}) Append<double>(bytes, v, big);
    Append<uint8_t>(bytes, 0);
    WriteBytes(dir.file("b.ply"), bytes);
    const PointCloud c = read_point_cloud_ply(dir.file("b.ply"));
    ASSERT_EQ(c.position.size(), 2u) << big;
    EXPECT_EQ(c.position[0], (std::array<float, 3>{1, 2, 3})) << big;
    EXPECT_EQ(c.position[1], (std::array<float, 3>{-1, -2, -3})) << big;
    EXPECT_TRUE(c.level.empty());
  }
}

TEST(PointCloudPly, RejectsTruncatedPlyAndHugeCountsWithTheFileName) {
  TempDir dir;
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  for (int i = 0; i < 30; ++i) Append<float>(bytes, 1.0f);
  WriteBytes(dir.file("huge.ply"), bytes);
  try {
    read_point_cloud_ply(dir.file("huge.ply"));
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("huge.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  WriteBytes(dir.file("cut.ply"),
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
             "property float y\nproperty float z\nend_header\n1 2 3\n4 5");
  EXPECT_THROW(read_point_cloud_ply(dir.file("cut.ply")), InvalidInput);
  WriteBytes(dir.file("noend.ply"), "ply\nformat ascii 1.0\nelement vertex 2\n");
  EXPECT_THROW(read_point_cloud_ply(dir.file("noend.ply")), InvalidInput);
  WriteBytes(dir.file("noxyz.ply"),
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
             "end_header\n1\n");
  EXPECT_THROW(read_point_cloud_ply(dir.file("noxyz.ply")), InvalidInput);
  WriteBytes(dir.file("nan.ply"),
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
             "property float y\nproperty float z\nend_header\n1 nan 2\n");
  EXPECT_THROW(read_point_cloud_ply(dir.file("nan.ply")), InvalidInput);
  WriteBytes(dir.file("empty.ply"), "");
  EXPECT_THROW(read_point_cloud_ply(dir.file("empty.ply")), InvalidInput);
  EXPECT_THROW(read_point_cloud_ply(dir.file("missing.ply")), InvalidInput);
}

TEST(PointCloudPly, HalvingLevelsKeepAtLeastTenPointsAtTheTop) {
  const auto l = halving_prefix_levels(100);  // prefixes 100, 50, 25, 13
  ASSERT_EQ(l.size(), 100u);
  EXPECT_EQ(std::count(l.begin(), l.end(), 3), 13);
  EXPECT_EQ(std::count(l.begin(), l.end(), 2), 12);
  EXPECT_EQ(std::count(l.begin(), l.end(), 1), 25);
  EXPECT_EQ(std::count(l.begin(), l.end(), 0), 50);
  EXPECT_TRUE(std::is_sorted(l.rbegin(), l.rend()));
  EXPECT_EQ(halving_prefix_levels(5), std::vector<int32_t>(5, 0));
}

std::string RunMeasure(const cli::Args& args) {
  ::testing::internal::CaptureStdout();
  int code = -1;
  try {
    code = cli::run_measure(args);
  } catch (...) {
    ::testing::internal::GetCapturedStdout();
    throw;
  }
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(code, 0);
  return out;
}

TEST(MeasureCommand, ReportsExactSpacingOfASquareLatticeAtHalvingPrefixes) {
  // 11 x 11 points 0.1 apart on the unit square, no level property: prefixes 16, 31, 61, 121 of
  // the row-major order, and every point's nearest neighbour is 0.1 away in each of them.
  TempDir dir;
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 121\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      ply += std::to_string(j * 0.1) + " " + std::to_string(i * 0.1) + " 0\n";
  WriteBytes(dir.file("lattice.ply"), ply);
  test::write_obj(test::make_grid(1.0, 4), dir.file("square.obj"));
  const auto j = nlohmann::json::parse(RunMeasure(
      {dir.file("lattice.ply").string(), "--mesh", dir.file("square.obj").string(), "--json"}));
  EXPECT_EQ(j["levels"], "halving");
  EXPECT_NEAR(j["surface_area"].get<double>(), 1.0, 1e-9);
  const auto& pre = j["prefixes"];
  ASSERT_EQ(pre.size(), 4u);
  const int64_t sizes[] = {16, 31, 61, 121};
  for (size_t k = 0; k < 4; ++k) {
    const double d_hex = std::sqrt(2.0 / (std::sqrt(3.0) * double(sizes[k])));
    EXPECT_EQ(pre[k]["points"].get<int64_t>(), sizes[k]);
    EXPECT_EQ(pre[k]["level"].get<int>(), 3 - int(k));
    EXPECT_NEAR(pre[k]["rho"].get<double>(), 0.1 / d_hex, 1e-4);
    EXPECT_NEAR(pre[k]["p1"].get<double>(), 0.1 / d_hex, 1e-4);
    EXPECT_NEAR(pre[k]["mean"].get<double>(), 0.1 / d_hex, 1e-4);
    EXPECT_NEAR(pre[k]["cv"].get<double>(), 0.0, 1e-4);
  }
}

TEST(MeasureCommand, UsesTheLevelsOfAHierarchyFileAndPrintsATable) {
  TempDir dir;
  const TriangleMesh m = test::make_icosphere(2);
  UniformSamplingParams p;
  p.points = 400;  // halving levels 8..0 of 400 -> 200 -> ... -> 13
  write_hierarchy_ply(build_uniform_sampling(m, p), dir.file("h.ply"));
  test::write_off(m, dir.file("sphere.off"));
  const std::string table =
      RunMeasure({dir.file("h.ply").string(), "--mesh", dir.file("sphere.off").string()});
  EXPECT_NE(table.find("400 points"), std::string::npos) << table;
  EXPECT_NE(table.find("levels from the file"), std::string::npos) << table;
  // Header line plus one line per prefix (levels 5..0: 13, 25, 50, 100, 200, 400 points).
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 2 + 6) << table;
}

TEST(MeasureCommand, RejectsLevelsOutOfPrefixOrderAndAMissingMesh) {
  TempDir dir;
  WriteBytes(dir.file("bad.ply"),
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nproperty int level\nend_header\n0 0 0 0\n1 0 0 1\n0 1 0 0\n");
  test::write_obj(test::make_grid(1.0, 2), dir.file("g.obj"));
  EXPECT_THROW(RunMeasure({dir.file("bad.ply").string(), "--mesh", dir.file("g.obj").string()}),
               InvalidInput);
  EXPECT_THROW(RunMeasure({dir.file("bad.ply").string()}), InvalidInput);
  WriteBytes(dir.file("good.ply"),
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
             "property float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n");
  EXPECT_THROW(RunMeasure({dir.file("good.ply").string(), "--mesh", dir.file("no.obj").string()}),
               InvalidInput);
}

}  // namespace
}  // namespace stipple
