// One format table (proto/format/mesh_formats.h) for the server's upload check and the engine's
// loader: every file the upload check accepts, the loader loads, and what one refuses the other
// refuses too. Links the server's checks and the engine side by side (the server binary never
// does).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include "errors/errors.h"
#include "format/mesh_formats.h"
#include "mesh/mesh_loader.h"
#include "mesh_generators.h"
#include "upload_checks.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

class MeshFormats : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("stipple_formats_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The upload check as the server runs it: format from the file name, magic from the first 4 KiB.
  static void check_upload(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string format =
        server::detect_format("", "application/octet-stream", file.filename().string());
    server::check_mesh_magic(format, std::string_view(bytes).substr(0, 4096), bytes.size());
  }

  fs::path dir_;
};

using Writer = std::function<void(const TriangleMesh&, const fs::path&)>;

TEST_F(MeshFormats, EveryFormatTheUploadCheckAcceptsLoadsInTheEngine) {
  const TriangleMesh ico = test::make_icosahedron();
  const std::pair<const char*, Writer> files[] = {
      {"a.obj", test::write_obj},       {"a.off", test::write_off},
      {"a.ply", test::write_ply_ascii}, {"b.ply", test::write_ply_binary},
      {"a.stl", test::write_stl_ascii}, {"b.stl", test::write_stl_binary},
  };
  int formats_seen[std::size(kMeshFormats)] = {};
  for (const auto& [name, write] : files) {
    const fs::path file = dir_ / name;
    write(ico, file);
    ASSERT_NO_THROW(check_upload(file)) << name;
    LoadResult loaded;
    ASSERT_NO_THROW(loaded = load_mesh(file)) << name;
    EXPECT_EQ(loaded.mesh.triangles.size(), 20u) << name;
    for (size_t f = 0; f < std::size(kMeshFormats); ++f)
      formats_seen[f] += file.extension() == kMeshFormats[f].extension;
  }
  for (size_t f = 0; f < std::size(kMeshFormats); ++f)
    EXPECT_GT(formats_seen[f], 0) << kMeshFormats[f].name << " is in the table but not tested";
}

TEST_F(MeshFormats, TheUploadCheckAndTheLoaderAgreeOnTheBinaryStlSize) {
  const fs::path good = dir_ / "good.stl";
  test::write_stl_binary(test::make_icosahedron(), good);
  ASSERT_EQ(fs::file_size(good), binary_stl_size(20));
  // One byte more or one less than 84 + 50 n: refused by both, never queued to fail later.
  for (int delta : {+1, -1}) {
    const fs::path bad = dir_ / ("bad" + std::to_string(delta + 1) + ".stl");
    fs::copy_file(good, bad);
    fs::resize_file(bad, fs::file_size(good) + delta);
    EXPECT_THROW(check_upload(bad), InvalidInput) << "size " << fs::file_size(bad);
    EXPECT_THROW(load_mesh(bad), InvalidInput) << "size " << fs::file_size(bad);
  }
}

TEST_F(MeshFormats, AnExtensionOutsideTheTableIsUnsupportedByBoth) {
  const fs::path file = dir_ / "a.xyz";
  test::write_obj(test::make_icosahedron(), file);
  EXPECT_THROW(check_upload(file), Unsupported);
  EXPECT_THROW(load_mesh(file), Unsupported);
}

TEST(MeshFormatTable, NamesAndExtensionsMatch) {
  for (const MeshFormatInfo& f : kMeshFormats) {
    EXPECT_EQ(mesh_format_named(f.name), f.format);
    EXPECT_EQ(f.extension, "." + std::string(f.name));
    EXPECT_NE(kMeshFormatNames.find(f.name), std::string_view::npos) << f.name;
  }
  EXPECT_FALSE(mesh_format_named("OBJ").has_value());  // callers lower-case first
  EXPECT_FALSE(mesh_format_named("gltf").has_value());
}

}  // namespace
}  // namespace stipple
