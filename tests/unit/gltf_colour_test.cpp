// glTF colour (issue 11): baseColorFactor, baseColorTexture (TEXCOORD_n, KHR_texture_transform;
// images in a GLB buffer view, a data: URI or a file beside the .gltf) and COLOR_0 read by the
// scene reader, sampled per point by the scene build; a textured and a COLOR_0 plane pass the
// contrast test through the shared shaders; hostile colour input is one line of InvalidInput;
// colourless scenes keep their bytes. Every asset is generated here.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "colour_assets.h"
#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "gltf_validator.h"
#include "gltf_writer.h"
#include "mesh_generators.h"
#include "preview/stipple_renderer.h"
#include "preview_ink.h"
#include "scene/gltf_reader.h"
#include "scene/scene_build.h"
#include "scene/scene_draw.h"
#include "scene/scene_render.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::path(testing::TempDir()) / ("gltf_colour_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// 64 x 64 pixels, black where the column is < 32 (texture u < 0.5), white elsewhere.
std::string half_png() {
  return encode_png(64, 64,
                    make_pixels(64, 64, [](int x, int) { return x < 32 ? 0x000000u : 0xffffffu; }));
}

// The square [0,1]^2 at z = 0 (n x n quads), node "plane", with extra attributes made from each
// vertex position by `attributes` (which adds accessors to the document) and material `material`.
GltfDoc plane_doc(int n, const std::function<json(GltfDoc&, const TriangleMesh&)>& attributes,
                  const json& material) {
  GltfDoc doc;
  const TriangleMesh grid = make_grid(1.0, n);
  const json extra = attributes ? attributes(doc, grid) : json::object();
  const int mesh = doc.add_triangle_mesh(grid, "plane", extra);
  if (!material.is_null()) {
    doc.json["materials"] = json::array({material});
    doc.json["meshes"][size_t(mesh)]["primitives"][0]["material"] = 0;
  }
  doc.json["scenes"][0]["nodes"].push_back(doc.add_node({{"name", "plane"}, {"mesh", mesh}}));
  return doc;
}

// TEXCOORD_<set> = (x, 1 - y): glTF's v runs down the image.
json texcoords(GltfDoc& d, const TriangleMesh& m, int set = 0) {
  std::vector<float> uv;
  for (const auto& p : m.positions) uv.insert(uv.end(), {p[0], 1.0f - p[1]});
  return {{"TEXCOORD_" + std::to_string(set), d.add_floats(uv, "VEC2", kArrayBuffer, false)}};
}

json textured_material(const json& texture_info = {{"index", 0}}) {
  return {{"pbrMetallicRoughness", {{"baseColorTexture", texture_info}, {"metallicFactor", 0.0}}}};
}

// The plane with half_png() as baseColorTexture, the image in the buffer.
GltfDoc textured_plane(int n = 16) {
  GltfDoc doc = plane_doc(
      n, [](GltfDoc& d, const TriangleMesh& m) { return texcoords(d, m); }, textured_material());
  doc.add_image(half_png(), "image/png");
  doc.json["textures"] = json::array({{{"source", 0}}});
  return doc;
}

// The plane with COLOR_0 (VEC4, normalized unsigned bytes): black where x < 0.5, white elsewhere.
GltfDoc coloured_plane(int n = 16) {
  return plane_doc(
      n,
      [](GltfDoc& d, const TriangleMesh& m) {
        std::vector<uint8_t> rgba;
        for (const auto& p : m.positions) {
          const uint8_t c = p[0] < 0.5f ? 0 : 255;
          rgba.insert(rgba.end(), {c, c, c, 255});
        }
        const int a = d.add_accessor(rgba.data(), rgba.size(), kGlUbyte, "VEC4", m.positions.size(),
                                     kArrayBuffer);
        d.json["accessors"][size_t(a)]["normalized"] = true;
        return json{{"COLOR_0", a}};
      },
      nullptr);
}

// Linear albedo at the centroid of every triangle, as (centroid x, luminance).
std::vector<std::pair<double, double>> centroid_albedo(const Scene& s) {
  std::vector<std::pair<double, double>> out;
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    double x = 0;
    for (uint32_t v : s.triangles[t]) x += s.positions[v][0] / 3.0;
    out.emplace_back(x, luminance(sample_albedo(s.colour, int32_t(t), 1 / 3.0f, 1 / 3.0f)));
  }
  return out;
}

// Every triangle whose centroid lies where `black` says is dark, every other light.
void expect_halves(const Scene& s, const std::function<bool(double)>& black) {
  ASSERT_FALSE(s.colour.empty());
  int wrong = 0;
  for (const auto& [x, lum] : centroid_albedo(s)) wrong += (lum < 0.5) != black(x) ? 1 : 0;
  EXPECT_EQ(wrong, 0);
}

TEST(GltfColour, ReadsBaseColorTextureFromTheGlbBuffer) {
  const auto bytes = textured_plane().to_glb();
  const SceneReadResult r = read_gltf_from_bytes(bytes, "plane.glb");
  EXPECT_EQ(r.scene.colour.textures.size(), 1u);
  EXPECT_EQ(r.stats.images_used, 1);
  EXPECT_EQ(r.stats.images_ignored, 0);
  expect_halves(r.scene, [](double x) { return x < 0.5; });
}

TEST(GltfColour, ReadsImagesFromDataUrisAndFilesBesideTheGltf) {
  const fs::path d = temp_dir("uris");
  GltfDoc doc = textured_plane();
  doc.json["images"][0] = {{"uri", data_uri("image/png", half_png())}};
  write_text(d / "data.gltf", doc.to_gltf());
  expect_halves(read_gltf(d / "data.gltf").scene, [](double x) { return x < 0.5; });
  fs::create_directories(d / "tex");
  write_bytes(d / "tex" / "half paint.png", half_png());
  doc.json["images"][0] = {{"uri", "tex/half%20paint.png"}};
  write_text(d / "file.gltf", doc.to_gltf());
  expect_halves(read_gltf(d / "file.gltf").scene, [](double x) { return x < 0.5; });
  fs::remove_all(d);
}

TEST(GltfColour, AppliesKhrTextureTransformAndItsTexCoordSet) {
  // TEXCOORD_1 holds the coordinates, TEXCOORD_0 is all zero (a black corner): only the
  // extension's texCoord override picks the right set; offset 0.5 in u swaps the halves.
  GltfDoc doc = textured_plane();
  auto& prim = doc.json["meshes"][0]["primitives"][0];
  const int uv = prim["attributes"]["TEXCOORD_0"];
  prim["attributes"]["TEXCOORD_1"] = uv;
  const size_t count = doc.json["accessors"][size_t(uv)]["count"];
  prim["attributes"]["TEXCOORD_0"] =
      doc.add_floats(std::vector<float>(2 * count, 0.0f), "VEC2", kArrayBuffer, false);
  doc.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
      {"KHR_texture_transform", {{"offset", {0.5, 0.0}}, {"texCoord", 1}}}};
  doc.json["extensionsUsed"] = {"KHR_texture_transform"};
  const auto bytes = doc.to_glb();
  expect_halves(read_gltf_from_bytes(bytes, "t.glb").scene, [](double x) { return x >= 0.5; });
  // Rotation by a half turn about the origin maps u to -u: the halves swap back.
  doc.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
      {"KHR_texture_transform", {{"rotation", M_PI}, {"texCoord", 1}}}};
  const auto turned = doc.to_glb();
  expect_halves(read_gltf_from_bytes(turned, "t.glb").scene, [](double x) { return x >= 0.5; });
}

TEST(GltfColour, MultipliesBaseColorFactorAndColor0) {
  GltfDoc doc = coloured_plane(4);
  doc.json["materials"] =
      json::array({{{"pbrMetallicRoughness", {{"baseColorFactor", {0.5, 0.25, 1.0, 1.0}}}}}});
  doc.json["meshes"][0]["primitives"][0]["material"] = 0;
  const auto bytes = doc.to_glb();
  const Scene s = read_gltf_from_bytes(bytes, "c.glb").scene;
  ASSERT_EQ(s.colour.corner_rgb.size(), 3 * s.triangles.size());
  EXPECT_TRUE(s.colour.triangle_texture.empty());
  for (size_t t = 0; t < s.triangles.size(); ++t)
    for (size_t k = 0; k < 3; ++k) {
      const bool white = s.positions[s.triangles[t][k]][0] >= 0.5f;
      const std::array<float, 3> want =
          white ? std::array<float, 3>{0.5f, 0.25f, 1.0f} : std::array<float, 3>{0, 0, 0};
      EXPECT_EQ(s.colour.corner_rgb[3 * t + k], want);
    }
}

TEST(GltfColour, WhiteMaterialsAndNoMaterialGiveNoColour) {
  GltfDoc doc =
      plane_doc(4, nullptr, {{"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, 0.5}}}}});
  doc.json["images"] = json::array({{{"uri", "/etc/passwd"}}});  // unused: never opened
  const auto bytes = doc.to_glb();
  const SceneReadResult r = read_gltf_from_bytes(bytes, "w.glb");
  EXPECT_TRUE(r.scene.colour.empty());
  EXPECT_EQ(r.stats.images_ignored, 1);
  EXPECT_EQ(r.stats.images_used, 0);
}

TEST(GltfColour, PrimitivesWithoutColourBesideColouredOnesStayWhite) {
  // Mesh of two primitives: a plain copy of the plane moved to z = 1, then the textured plane.
  GltfDoc doc = textured_plane(4);
  json plain = doc.json["meshes"][0]["primitives"][0];
  plain.erase("material");
  doc.json["meshes"][0]["primitives"].insert(doc.json["meshes"][0]["primitives"].begin(), plain);
  const auto bytes = doc.to_glb();
  const Scene s = read_gltf_from_bytes(bytes, "two.glb").scene;
  const size_t half = s.triangles.size() / 2;
  ASSERT_EQ(s.colour.triangle_texture.size(), s.triangles.size());
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    EXPECT_EQ(s.colour.triangle_texture[t], t < half ? -1 : 0);
    if (t < half) {
      EXPECT_EQ(luminance(sample_albedo(s.colour, int32_t(t), 0.3f, 0.3f)), 1.0f);
    }
  }
}

// ---- Built and drawn: the scene build samples the colour per point, the shaders turn it into ink.

using preview::Camera;
using preview::Image;
using preview::StippleParams;
using preview::StippleRenderer;
using preview::ViewParams;

// Builds `doc` as a scene (GLB) and draws object 0 face-on, lit evenly to 0.9; returns the ink
// over the black half and over the white half.
std::pair<double, double> half_inks(const GltfDoc& doc, const std::string& name) {
  const fs::path d = temp_dir(name);
  write_bytes(d / (name + ".glb"), doc.to_glb());
  JobOptions o;
  o.points = 40000;
  o.seed = 11;
  build_scene(d / (name + ".glb"), d / "out", o);
  const DecodedHierarchy h = read_hierarchy_drc(d / "out/objects/0/hierarchy.drc");
  const TriangleMesh mesh = read_mesh_drc(d / "out/objects/0/mesh.drc");
  EXPECT_EQ(h.points.albedo.size(), h.points.size());
  EXPECT_EQ(h.points.colour.size(), h.points.size());
  StippleRenderer r(h.points, &mesh);
  ViewParams v;
  v.width = v.height = 512;
  v.distance = 2.0;
  StippleParams p;
  p.lights = {preview::Light{{0, 0, 1}, 0.9f}};
  const Image img = r.render(v, p).image;
  const Camera cam = r.camera(v);
  const double black = region_ink(img, cam, 0.1, 0.4, 0.1, 0.9);
  const double white = region_ink(img, cam, 0.6, 0.9, 0.1, 0.9);
  std::printf("%s: ink over black %.4f, over white %.4f (ratio %.1f)\n", name.c_str(), black, white,
              black / white);
  fs::remove_all(d);
  return {black, white};
}

TEST(GltfColourTone, TexturedGlbBlackHalfGetsAtLeastFourTimesTheInk) {
  const auto [black, white] = half_inks(textured_plane(), "textured");
  EXPECT_GE(black, 4.0 * white);
  EXPECT_GT(white, 0.02);
}

TEST(GltfColourTone, Color0GlbBlackHalfGetsAtLeastFourTimesTheInk) {
  const auto [black, white] = half_inks(coloured_plane(), "color0");
  EXPECT_GE(black, 4.0 * white);
  EXPECT_GT(white, 0.02);
}

// The scene renderer (stipple render SCENE, the scene previews) carries each object's colour to
// the shaders: dark paint gets the ink, --tone lighting ignores it. Object 0 is the textured
// plane, object 1 a plain copy beside it (white: the lighting alone).
TEST(GltfColourTone, SceneFramesDrawTheColourWithTheirTone) {
  GltfDoc doc = textured_plane(8);
  doc.json["scenes"][0]["nodes"].push_back(
      doc.add_node({{"name", "plain"},
                    {"mesh", doc.add_triangle_mesh(make_grid(1.0, 8), "")},
                    {"translation", {0.0, -1.5, 0.0}}}));
  const fs::path d = temp_dir("frames");
  write_bytes(d / "two.glb", doc.to_glb());
  JobOptions o;
  o.points = 30000;
  o.seed = 3;
  build_scene(d / "two.glb", d / "out", o);
  const SceneResult result = read_scene_result(d / "out");
  ASSERT_FALSE(result.objects[0].albedo.empty());
  EXPECT_TRUE(result.objects[1].albedo.empty());
  SceneAnimator animator(result);
  const SceneFrame frame = animator.frame({-1, 0.0});
  EXPECT_EQ(frame.points.albedo.size(), frame.points.size());
  const SceneFrame cpu = reference_frame(result, {-1, 0.0});
  EXPECT_EQ(cpu.points.albedo, frame.points.albedo);
  const Box box = clip_box(result.scene, -1);
  ViewParams v;
  v.width = v.height = 512;
  SceneDrawParams params;
  params.stipple.lights = {preview::Light{{0, 0, 1}, 0.9f}};
  // Column inks over the rows of the textured plane (the upper third of the picture; the plain
  // plane lies below it); the plane's columns are those inked under the lighting alone.
  auto columns = [&](preview::Tone tone) {
    params.stipple.tone = tone;
    const Image img = draw_scene_frame(frame, box, v, params);
    std::vector<double> ink(size_t(img.width), 0.0);
    const int rows = img.height / 3;
    for (int x = 0; x < img.width; ++x)
      for (int y = 0; y < rows; ++y) ink[size_t(x)] += ink_at(img, x, y) / rows;
    return ink;
  };
  const std::vector<double> lit = columns(preview::Tone::Lighting);
  const std::vector<double> auto_tone = columns(preview::Tone::Auto);
  int x0 = -1, x1 = -1;
  for (int x = 0; x < v.width; ++x)
    if (lit[size_t(x)] > 0.01) {
      if (x0 < 0) x0 = x;
      x1 = x;
    }
  ASSERT_GT(x1 - x0, 50);
  auto mean = [&](const std::vector<double>& ink, double from, double to) {
    double sum = 0;
    int n = 0;
    for (int x = x0 + int(from * (x1 - x0)); x < x0 + int(to * (x1 - x0)); ++x, ++n)
      sum += ink[size_t(x)];
    return sum / n;
  };
  const double black = mean(auto_tone, 0.1, 0.4), white = mean(auto_tone, 0.6, 0.9);
  const double lit_black = mean(lit, 0.1, 0.4), lit_white = mean(lit, 0.6, 0.9);
  std::printf("scene frame: black %.3f white %.3f; --tone lighting: %.3f %.3f\n", black, white,
              lit_black, lit_white);
  EXPECT_GE(black, 4.0 * white);
  EXPECT_NEAR(lit_black / lit_white, 1.0, 0.2);
  fs::remove_all(d);
}

// A glTF without material colour builds to the same bytes as before: the white material adds
// nothing, and no albedo attribute is written.
TEST(GltfColourTone, SceneWithoutMaterialColourKeepsItsBytes) {
  const fs::path d = temp_dir("bytes");
  GltfDoc plain = plane_doc(8, nullptr, nullptr);
  GltfDoc white =
      plane_doc(8, nullptr, {{"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, 1}}}}});
  write_bytes(d / "plain.glb", plain.to_glb());
  write_bytes(d / "white.glb", white.to_glb());
  JobOptions o;
  o.points = 3000;
  o.seed = 5;
  build_scene(d / "plain.glb", d / "a", o);
  build_scene(d / "white.glb", d / "b", o);
  EXPECT_TRUE(read_gltf(d / "white.glb").scene.colour.empty());
  for (const char* f :
       {"objects/0/hierarchy.drc", "objects/0/hierarchy.ply", "objects/0/mesh.drc", "scene.glb"}) {
    std::ifstream a(d / "a" / f, std::ios::binary), b(d / "b" / f, std::ios::binary);
    const std::string x((std::istreambuf_iterator<char>(a)), {}),
        y((std::istreambuf_iterator<char>(b)), {});
    EXPECT_FALSE(x.empty()) << f;
    EXPECT_EQ(x, y) << f;
  }
  EXPECT_TRUE(read_hierarchy_drc(d / "a/objects/0/hierarchy.drc").points.albedo.empty());
  fs::remove_all(d);
}

// The coloured assets pass the Khronos validator with 0 errors.
TEST(GltfColourAssets, PassTheKhronosValidator) {
  if (!test::gltf_validator_available()) GTEST_SKIP() << test::kNoGltfValidator;
  const fs::path d = temp_dir("validator");
  GltfDoc data = textured_plane();
  data.json["images"][0] = {{"uri", data_uri("image/png", half_png())}};
  GltfDoc transformed = textured_plane();
  transformed.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
      {"KHR_texture_transform",
       {{"offset", {0.5, 0.0}}, {"rotation", 0.5}, {"scale", {2.0, 2.0}}}}};
  transformed.json["extensionsUsed"] = {"KHR_texture_transform"};
  write_bytes(d / "textured.glb", textured_plane().to_glb());
  write_text(d / "data_uri.gltf", data.to_gltf());
  write_bytes(d / "transformed.glb", transformed.to_glb());
  write_bytes(d / "color0.glb", coloured_plane().to_glb());
  const auto [status, text] = test::validate_gltf(
      {d / "textured.glb", d / "data_uri.gltf", d / "transformed.glb", d / "color0.glb"},
      d / "report.txt");
  EXPECT_EQ(status, 0) << text;
  for (const char* f : {"textured.glb: 0 errors", "data_uri.gltf: 0 errors",
                        "transformed.glb: 0 errors", "color0.glb: 0 errors"})
    EXPECT_NE(text.find(f), std::string::npos) << text;
  fs::remove_all(d);
}

// ---- Hostile colour input: one line of InvalidInput naming the problem, fast and small.

void expect_refused(const GltfDoc& doc, const std::string& needle, const fs::path& dir = {}) {
  const auto bytes = doc.to_glb();
  GltfReadParams params;
  params.asset_dir = dir;
  const auto start = std::chrono::steady_clock::now();
  try {
    read_gltf_from_bytes(bytes, "hostile.glb", params);
    ADD_FAILURE() << "accepted; expected: " << needle;
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_EQ(what.rfind("hostile.glb: ", 0), 0u) << what;
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1)) << needle;
}

TEST(GltfColourHostile, HugeDeclaredImageIsRefusedBeforeDecoding) {
  GltfDoc doc = plane_doc(
      2, [](GltfDoc& d, const TriangleMesh& m) { return texcoords(d, m); }, textured_material());
  doc.add_image(png_header_only(100000, 100000), "image/png");
  doc.json["textures"] = json::array({{{"source", 0}}});
  expect_refused(doc, "declares an image of 100000 x 100000 pixels");
}

TEST(GltfColourHostile, TruncatedImageIsRefused) {
  GltfDoc doc = plane_doc(
      2, [](GltfDoc& d, const TriangleMesh& m) { return texcoords(d, m); }, textured_material());
  const std::string png = half_png();
  doc.add_image(png.substr(0, png.size() / 2), "image/png");
  doc.json["textures"] = json::array({{{"source", 0}}});
  expect_refused(doc, "image 0");
  GltfDoc jpeg = plane_doc(
      2, [](GltfDoc& d, const TriangleMesh& m) { return texcoords(d, m); }, textured_material());
  const std::string jpg =
      encode_jpeg(64, 64, make_pixels(64, 64, [](int x, int) { return x * 0x040404u; }));
  jpeg.add_image(jpg.substr(0, jpg.size() / 2), "image/jpeg");
  jpeg.json["textures"] = json::array({{{"source", 0}}});
  expect_refused(jpeg, "corrupt or truncated JPEG");
}

TEST(GltfColourHostile, TextureIndexOutOfRangeIsRefused) {
  GltfDoc doc = textured_plane(2);
  doc.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = 7;
  expect_refused(doc, "baseColorTexture names texture 7, which does not exist");
  GltfDoc no_image = textured_plane(2);
  no_image.json["textures"][0]["source"] = 3;
  expect_refused(no_image, "texture 0 has no PNG or JPEG image");
}

TEST(GltfColourHostile, MissingTexcoordSetIsRefused) {
  GltfDoc doc = textured_plane(2);
  doc.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = 1;
  expect_refused(doc, "TEXCOORD_1, which the primitive lacks");
}

TEST(GltfColourHostile, ExternalImagesStayInsideTheFolder) {
  const fs::path d = temp_dir("escape");
  fs::create_directories(d / "in");
  write_bytes(d / "secret.png", half_png());
  GltfDoc doc = textured_plane(2);
  doc.json["images"][0] = {{"uri", "../secret.png"}};
  expect_refused(doc, "'../secret.png' leaves the mesh's folder", d / "in");
  doc.json["images"][0] = {{"uri", (d / "secret.png").string()}};
  expect_refused(doc, "is an absolute path", d / "in");
  doc.json["images"][0] = {{"uri", "missing.png"}};
  expect_refused(doc, "image 0 'missing.png' does not exist", d / "in");
  expect_refused(doc, "only embedded images can be read here");  // bytes without a folder
  fs::remove_all(d);
}

}  // namespace
}  // namespace stipple::test
