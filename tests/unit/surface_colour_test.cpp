// Colour and texture input (issue 11): PLY and OBJ vertex colours, OBJ + MTL + PNG/JPEG textures
// sampled at exact surface positions, and hostile colour input refused fast and small.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <chrono>
#include <fstream>

#include "colour_assets.h"
#include "mesh/surface_colour.h"
#include "mesh/texture_image.h"
#include "mesh_generators.h"
#include "mesh_test_util.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;
using SurfaceColourTest = MeshFileTest;

long peak_rss_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// The albedo's luminance at the centroid of every triangle, with the centroid's x.
std::vector<std::pair<float, float>> centroid_albedo(const LoadResult& r) {
  std::vector<std::pair<float, float>> out;
  for (size_t t = 0; t < r.mesh.triangles.size(); ++t) {
    float x = 0;
    for (uint32_t v : r.mesh.triangles[t]) x += r.mesh.positions[v][0] / 3;
    out.emplace_back(x, luminance(sample_albedo(r.colour, int32_t(t), 1.f / 3, 1.f / 3)));
  }
  return out;
}

TEST_F(SurfaceColourTest, SrgbDecodingMatchesTheStandardCurve) {
  EXPECT_FLOAT_EQ(srgb_to_linear(0), 0.0f);
  EXPECT_FLOAT_EQ(srgb_to_linear(255), 1.0f);
  EXPECT_NEAR(srgb_to_linear(128), 0.2158605f, 1e-6);
  for (int c = 0; c < 256; ++c) EXPECT_EQ(linear_to_srgb(srgb_to_linear(uint8_t(c))), c);
}

TEST_F(SurfaceColourTest, PlyUcharVertexColoursFollowTheirTriangles) {
  const LoadResult r = load_mesh(write_coloured_ply(dir_, 3));
  ASSERT_FALSE(r.colour.empty());
  ASSERT_EQ(r.colour.corner_rgb.size(), r.mesh.triangles.size() * 3);
  for (size_t t = 0; t < r.mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const auto& p = r.mesh.positions[r.mesh.triangles[t][size_t(k)]];
      EXPECT_FLOAT_EQ(r.colour.corner_rgb[t * 3 + size_t(k)][0], p[0] < 0 ? 0.0f : 1.0f);
    }
}

TEST_F(SurfaceColourTest, PlyFloatColoursAreSrgbDecoded) {
  const auto p = write("f.ply",
                       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float "
                       "y\nproperty float z\nproperty float red\nproperty float green\nproperty "
                       "float blue\nelement face 1\nproperty list uchar int vertex_indices\n"
                       "end_header\n0 0 0 1 0.5 0\n1 0 0 1 0.5 0\n0 1 0 1 0.5 0\n3 0 1 2\n");
  const LoadResult r = load_mesh(p);
  ASSERT_EQ(r.colour.corner_rgb.size(), 3u);
  EXPECT_FLOAT_EQ(r.colour.corner_rgb[0][0], 1.0f);
  EXPECT_NEAR(r.colour.corner_rgb[0][1], srgb_to_linear(128), 1e-6);
  EXPECT_FLOAT_EQ(r.colour.corner_rgb[0][2], 0.0f);
}

TEST_F(SurfaceColourTest, ObjVertexColoursInterpolateAcrossAFace) {
  const auto p = write("c.obj", "v 0 0 0 0 0 0\nv 1 0 0 1 1 1\nv 0 1 0 1 1 1\nf 1 2 3\n");
  const LoadResult r = load_mesh(p);
  ASSERT_FALSE(r.colour.empty());
  EXPECT_FLOAT_EQ(luminance(sample_albedo(r.colour, 0, 0, 0)), 0.0f);
  EXPECT_NEAR(luminance(sample_albedo(r.colour, 0, 0.25f, 0.25f)), 0.5f, 1e-5);
}

TEST_F(SurfaceColourTest, MeshesWithoutColourCarryNone) {
  write_obj(make_icosphere(2), file("plain.obj"));
  write_ply_binary(make_icosphere(2), file("plain.ply"));
  EXPECT_TRUE(load_mesh(file("plain.obj")).colour.empty());
  EXPECT_TRUE(load_mesh(file("plain.ply")).colour.empty());
}

TEST_F(SurfaceColourTest, PngTextureIsSampledBilinearlyAtTheSurfacePosition) {
  const LoadResult r = load_mesh(write_textured_plane(dir_, 16));
  ASSERT_EQ(r.colour.textures.size(), 1u);
  int checked = 0;
  for (const auto& [x, lum] : centroid_albedo(r)) {
    if (std::abs(x - 0.5f) < 0.05f) continue;  // texels blend within one texel of the border
    EXPECT_NEAR(lum, x < 0.5f ? 0.0f : 1.0f, 1e-4) << x;
    ++checked;
  }
  EXPECT_GT(checked, 400);
  // Bilinear between texel centres: halfway between texel 31 (black) and 32 (white) is 0.5.
  const float s = 32.0f / 64.0f;
  const auto& c = r.colour;
  SurfaceColour one = c;
  one.corner_st.assign(c.corner_st.size(), {s, 0.5f});
  EXPECT_NEAR(luminance(sample_albedo(one, 0, 0.2f, 0.2f)), 0.5f, 1e-5);
}

TEST_F(SurfaceColourTest, JpegTexturesDecode) {
  const auto obj = write_textured_plane(dir_, 8, "plane.mtl", "half.jpg");
  write_bytes(dir_ / "half.jpg", encode_jpeg(64, 64, make_pixels(64, 64, [](int x, int) {
                                               return x < 32 ? 0x000000u : 0xffffffu;
                                             })));
  const LoadResult r = load_mesh(obj);
  for (const auto& [x, lum] : centroid_albedo(r)) {
    if (std::abs(x - 0.5f) > 0.1f) {
      EXPECT_NEAR(lum, x < 0.5f ? 0.0f : 1.0f, 0.03) << x;
    }
  }
}

TEST_F(SurfaceColourTest, KdColoursUntexturedMaterials) {
  write("m.mtl", "newmtl grey\nKd 0.25 0.25 0.25\n");
  const auto p = write("m.obj", "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl grey\nf 1 2 3\n");
  const LoadResult r = load_mesh(p);
  EXPECT_NEAR(luminance(sample_albedo(r.colour, 0, 0.3f, 0.3f)), 0.25f, 1e-6);
}

// Runs the loader on `p` expecting a one-line InvalidInput containing `needle`, within 1 s and
// 100 MB of extra peak memory.
void expect_refused_fast(const fs::path& p, const std::string& needle) {
  const long rss = peak_rss_kib();
  const auto t0 = std::chrono::steady_clock::now();
  const std::string m = invalid_message(p);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(m.find(needle), std::string::npos) << m;
  EXPECT_LT(s, 1.0);
  EXPECT_LT(peak_rss_kib() - rss, 100 * 1024);
}

TEST_F(SurfaceColourTest, HugeDeclaredPngIsRefusedBeforeAllocating) {
  const auto obj = write_textured_plane(dir_, 2, "plane.mtl", "huge.png");
  write_bytes(dir_ / "huge.png", png_header_only(100000, 100000));
  expect_refused_fast(obj, "100000 x 100000");
}

TEST_F(SurfaceColourTest, TruncatedJpegIsRefused) {
  const auto obj = write_textured_plane(dir_, 2, "plane.mtl", "cut.jpg");
  std::string jpg = encode_jpeg(256, 256, make_pixels(256, 256, [](int x, int y) {
                                  return uint32_t(x * 65536 + y * 256 + (x ^ y));
                                }));
  jpg.resize(jpg.size() / 2);
  write_bytes(dir_ / "cut.jpg", jpg);
  expect_refused_fast(obj, "truncated JPEG");
}

// An OBJ sent without its .mtl (the usual case for scans exported with materials) still builds:
// the geometry, without colour. Names that leave the folder are still refused (below).
TEST_F(SurfaceColourTest, MissingMtlLibraryLoadsTheGeometryWithoutColour) {
  const auto p = write("a.obj", "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const LoadResult r = load_mesh(p);
  EXPECT_EQ(r.mesh.triangles.size(), 1u);
  EXPECT_TRUE(r.colour.empty());
}

TEST_F(SurfaceColourTest, MissingTextureIsNamed) {
  const auto obj = write_textured_plane(dir_, 2, "plane.mtl", "sub/gone.png");
  expect_refused_fast(obj, "texture 'sub/gone.png' does not exist");
}

TEST_F(SurfaceColourTest, NamesLeavingTheMeshFolderAreRefused) {
  const fs::path inner = dir_ / "a" / "b";
  fs::create_directories(inner);
  write_bytes(dir_ / "secret.png", encode_png(2, 2, std::vector<uint8_t>(12, 0)));
  expect_refused_fast(write_textured_plane(inner, 2, "p.mtl", "../../secret.png"),
                      "texture '../../secret.png' leaves the mesh's folder");
  expect_refused_fast(write_textured_plane(inner, 2, "q.mtl", (dir_ / "secret.png").string()),
                      "is an absolute path");
  fs::create_symlink(dir_ / "secret.png", inner / "link.png");
  expect_refused_fast(write_textured_plane(inner, 2, "r.mtl", "link.png"), "symbolic link");
  std::ofstream(inner / "m.obj") << "mtllib ../x.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  expect_refused_fast(inner / "m.obj", "material library '../x.mtl' leaves");
}

TEST_F(SurfaceColourTest, DecoderRefusesNonImagesAndCorruptPngs) {
  EXPECT_THROW(decode_texture("GIF89a....", "x.gif"), InvalidInput);
  std::string png = encode_png(16, 16, std::vector<uint8_t>(16 * 16 * 3, 7));
  png.resize(png.size() - 20);
  try {
    decode_texture(png, "cut.png");
    ADD_FAILURE() << "a truncated PNG decoded";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(std::string(e.what()).rfind("cut.png: ", 0), 0u) << e.what();
  }
  const TextureImage ok = decode_texture(
      encode_png(3, 2,
                 make_pixels(3, 2, [](int x, int y) { return uint32_t(x * 0x100000 + y * 0x10); })),
      "ok.png");
  EXPECT_EQ(ok.width, 3u);
  EXPECT_EQ(ok.height, 2u);
  EXPECT_EQ(ok.rgb[(1 * 3 + 2) * 3 + 0], 0x20);
  EXPECT_EQ(ok.rgb[(1 * 3 + 2) * 3 + 2], 0x10);
}

}  // namespace
}  // namespace stipple::test
