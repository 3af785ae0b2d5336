// A mesh with its MTL and textures as one .zip (issue 11): loaded through load_mesh and the
// pipeline, and hostile archives (a zip bomb, escaping, absolute, linked and duplicate entries)
// refused fast and small, with nothing left behind.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdlib>
#include <string>

#include "colour_assets.h"
#include "format/hierarchy_draco.h"
#include "mesh_generators.h"
#include "mesh_test_util.h"
#include "pipeline/pipeline.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;
// Extraction folders go to a temporary folder of the test's own (TMPDIR), so counting them is
// not disturbed by other tests extracting at the same time.
class MeshArchiveTest : public MeshFileTest {
 protected:
  void SetUp() override {
    MeshFileTest::SetUp();
    const char* old = std::getenv("TMPDIR");
    old_tmpdir_ = old ? old : "";
    fs::create_directories(dir_ / "tmp");
    ::setenv("TMPDIR", (dir_ / "tmp").c_str(), 1);
  }
  void TearDown() override {
    if (old_tmpdir_.empty()) {
      ::unsetenv("TMPDIR");
    } else {
      ::setenv("TMPDIR", old_tmpdir_.c_str(), 1);
    }
    MeshFileTest::TearDown();
  }
  std::string old_tmpdir_;
};

long peak_rss_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

int temp_folders() {
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
    n += e.path().filename().string().rfind("stipple-zip-", 0) == 0 ? 1 : 0;
  return n;
}

std::string plane_obj() {
  return "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl a\n"
         "f 1/1 2/2 3/3\n";
}

void expect_refused_fast(const fs::path& zip, const std::string& needle) {
  const int before = temp_folders();
  const long rss = peak_rss_kib();
  const auto t0 = std::chrono::steady_clock::now();
  const std::string m = invalid_message(zip);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(m.find(needle), std::string::npos) << m;
  EXPECT_LT(s, 1.0);
  EXPECT_LT(peak_rss_kib() - rss, 100 * 1024);
  EXPECT_EQ(temp_folders(), before);  // the extraction folder is gone
}

TEST_F(MeshArchiveTest, CheckerSphereZipLoadsWithItsTexture) {
  write_checker_sphere(dir_ / "src", 3, 4);
  write_zip(file("sphere.zip"), folder_entries(dir_ / "src"));
  const int before = temp_folders();
  const LoadResult r = load_mesh(file("sphere.zip"));
  EXPECT_EQ(temp_folders(), before);
  EXPECT_EQ(r.mesh.triangles.size(), 1280u);
  ASSERT_EQ(r.colour.textures.size(), 1u);
  EXPECT_EQ(r.colour.triangle_texture.size(), r.mesh.triangles.size());
}

TEST_F(MeshArchiveTest, MeshInASubfolderResolvesItsNamesThere) {
  write_zip(file("a.zip"), {{"model/p.obj", plane_obj()},
                            {"model/m.mtl", "newmtl a\nmap_Kd tex/t.png\n"},
                            {"model/tex/t.png", encode_png(2, 2, std::vector<uint8_t>(12, 0))},
                            {"readme.txt", "hello"}});
  const LoadResult r = load_mesh(file("a.zip"));
  EXPECT_FLOAT_EQ(luminance(sample_albedo(r.colour, 0, 0.3f, 0.3f)), 0.0f);
}

TEST_F(MeshArchiveTest, PipelineBuildsFromAZip) {
  write_checker_sphere(dir_ / "src", 3, 4);
  write_zip(file("sphere.zip"), folder_entries(dir_ / "src"));
  JobOptions o;
  o.points = 1500;
  run_pipeline({file("sphere.zip"), dir_ / "out"}, o);
  const DecodedHierarchy d = read_hierarchy_drc(dir_ / "out" / "hierarchy.drc");
  EXPECT_EQ(d.points.albedo.size(), d.points.size());
}

TEST_F(MeshArchiveTest, ZipBombIsRefusedWhileReading) {
  write_zip(file("bomb.zip"), {{"p.obj", plane_obj()}, {"m.mtl", std::string(64 << 20, ' ')}});
  EXPECT_LT(fs::file_size(file("bomb.zip")), 1u << 20);
  expect_refused_fast(file("bomb.zip"), "expands more than 200 times");
}

TEST_F(MeshArchiveTest, EscapingAbsoluteLinkedAndDuplicateEntriesAreRefused) {
  write_zip(file("up.zip"), {{"p.obj", plane_obj()}, {"../evil.mtl", "x"}});
  expect_refused_fast(file("up.zip"), "entry '../evil.mtl' leaves the archive's folder");
  write_zip(file("deep.zip"), {{"a/../../p.obj", plane_obj()}});
  expect_refused_fast(file("deep.zip"), "leaves the archive's folder");
  write_zip(file("abs.zip"), {{"/etc/p.obj", plane_obj()}});
  expect_refused_fast(file("abs.zip"), "has an absolute path");
  write_zip(file("link.zip"), {{"p.obj", plane_obj()}, {"m.mtl", "/etc/passwd", true}});
  expect_refused_fast(file("link.zip"), "entry 'm.mtl' is a symbolic link");
  write_zip(file("two.zip"), {{"a.obj", plane_obj()}, {"b.obj", plane_obj()}});
  expect_refused_fast(file("two.zip"), "holds 2 meshes in one folder");
  write_zip(file("none.zip"), {{"a.txt", "x"}});
  expect_refused_fast(file("none.zip"), "holds no mesh");
  write("junk.zip", "PK\x03\x04 not really a zip");
  expect_refused_fast(file("junk.zip"), "is not a readable zip archive");
}

TEST_F(MeshArchiveTest, ProblemsInsideTheArchiveNameTheEntry) {
  // (A missing MTL is skipped, as outside archives; a missing texture it names is an error.)
  write_zip(file("m.zip"), {{"p.obj", plane_obj()}, {"m.mtl", "newmtl a\nmap_Kd gone.png\n"}});
  const std::string m = invalid_message(file("m.zip"));
  EXPECT_NE(m.find("m.zip: p.obj: m.mtl: texture 'gone.png' does not exist"), std::string::npos)
      << m;
  EXPECT_EQ(m.find("stipple-zip-"), std::string::npos) << m;
}

}  // namespace
}  // namespace stipple::test
