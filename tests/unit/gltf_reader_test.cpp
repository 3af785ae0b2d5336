// The glTF reader: the test scenes read back as built, and hostile files are refused fast with a
// message naming the fault.
#include "scene/gltf_reader.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>

#include "errors/errors.h"
#include "gltf_test_scenes.h"
#include "gltf_validator.h"
#include "sanitizer_factor.h"

namespace stipple {
namespace {

using nlohmann::json;
using test::GltfDoc;

std::span<const uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

SceneReadResult read_glb(const GltfDoc& doc) {
  const auto bytes = doc.to_glb();
  return read_gltf_from_bytes(bytes, "test.glb");
}

std::filesystem::path temp_dir(const std::string& name) {
  auto dir = std::filesystem::path(testing::TempDir()) /
             ("gltf_reader_" + name + "_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(GltfReader, ReadsSkinnedCylinderAlikeFromGlbAndGltf) {
  const GltfDoc doc = test::make_bending_cylinder();
  const auto dir = temp_dir("cylinder");
  test::write_bytes(dir / "cylinder.glb", doc.to_glb());
  test::write_text(dir / "cylinder.gltf", doc.to_gltf());
  for (const char* file : {"cylinder.glb", "cylinder.gltf"}) {
    const Scene s = read_gltf(dir / file).scene;
    ASSERT_EQ(s.objects.size(), 1u) << file;
    EXPECT_EQ(s.objects.name[0], "cylinder");
    EXPECT_EQ(s.objects.skin[0], 0);
    EXPECT_EQ(s.triangles.size(), size_t(2 * test::kCylinderSegments * (test::kCylinderRings - 1)));
    EXPECT_EQ(s.positions.size(), size_t(test::kCylinderSegments * test::kCylinderRings));
    ASSERT_EQ(s.skins.size(), 1u);
    EXPECT_EQ(s.skins.joint_count[0], 2u);
    EXPECT_DOUBLE_EQ(s.skins.inverse_bind[1][13], -1.0);
    ASSERT_EQ(s.clips.size(), 1u);
    EXPECT_EQ(s.clips.name[0], "bend");
    EXPECT_DOUBLE_EQ(s.clips.duration[0], 1.0);
    EXPECT_EQ(s.channels.path[0], ChannelPath::Rotation);
    // Top ring: all weight on the second joint.
    EXPECT_EQ(s.joints.back()[0], 1);
    EXPECT_FLOAT_EQ(s.weights.back()[0], 1.0f);
  }
  std::filesystem::remove_all(dir);
}

TEST(GltfReader, NamesObjectsAfterNodeThenMeshAndSkipsPointsAndLines) {
  const SceneReadResult r = read_glb(test::make_static_three());
  const Scene& s = r.scene;
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(s.objects.name, (std::vector<std::string>{"box", "box_2", "ball"}));
  EXPECT_EQ(r.stats.point_primitives_skipped, 1);
  EXPECT_EQ(r.stats.line_primitives_skipped, 1);
  EXPECT_EQ(r.stats.primitives_read, 3);
  EXPECT_EQ(s.clips.size(), 0u);
  EXPECT_TRUE(s.joints.empty());
  // The ball's node is a child of "group".
  EXPECT_EQ(s.nodes.name[size_t(s.nodes.parent[size_t(s.objects.node[2])])], "group");
}

TEST(GltfReader, ConvertsStripsAndFansKeepingTheirNumbering) {
  const Scene s = read_glb(test::make_strip_and_fan()).scene;
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects.triangle_count[0], 2u);
  EXPECT_EQ(s.objects.triangle_count[1], 6u);
  // Strip triangle 1 is (v1, v3, v2) by glTF's rule; fan triangle k is (v[k+1], v[k+2], v0).
  EXPECT_EQ(s.triangles[1], (std::array<uint32_t, 3>{1, 3, 2}));
  const uint32_t f = s.objects.vertex_begin[1];
  EXPECT_EQ(s.triangles[2], (std::array<uint32_t, 3>{f + 1, f + 2, f}));
  EXPECT_EQ(s.source_triangle[7], 5u);
  EXPECT_EQ(s.source_primitive[7], 0u);
  for (double a : s.rest_area) EXPECT_GT(a, 0.0);
}

TEST(GltfReader, ReadsMorphTargetsAndDefaultWeights) {
  const Scene s = read_glb(test::make_heartbeat()).scene;
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects.name[1], "heart");
  EXPECT_EQ(s.objects.morph_count[0], 1u);
  EXPECT_EQ(s.default_weights, (std::vector<float>{0.0f, 0.0f}));
  EXPECT_EQ(s.morph_deltas.size(), s.positions.size());
  const auto& p = s.positions[s.objects.vertex_begin[1]];
  const auto& d = s.morph_deltas[s.objects.morph_begin[1]];
  EXPECT_FLOAT_EQ(d[0], 0.4f * p[0]);
  ASSERT_EQ(s.channels.size(), 2u);
  EXPECT_EQ(s.channels.width[0], 1u);
  EXPECT_EQ(s.channels.path[1], ChannelPath::Weights);
}

TEST(GltfReader, MeshOfOnlyDegenerateTrianglesMakesNoObject) {
  GltfDoc doc = test::make_strip_and_fan();
  const int v = doc.add_floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", test::kArrayBuffer, true);
  const int i = doc.add_indices({0, 1, 1, 2, 2, 0});
  const int mesh = doc.add_mesh(
      {{"primitives", json::array({{{"attributes", {{"POSITION", v}}}, {"indices", i}}})}});
  doc.json["scenes"][0]["nodes"].push_back(doc.add_node({{"mesh", mesh}}));
  const SceneReadResult r = read_glb(doc);
  EXPECT_EQ(r.scene.objects.size(), 2u);
  EXPECT_EQ(r.stats.degenerate_dropped, 2);
  EXPECT_EQ(r.scene.positions.size(), size_t(4 + 7));  // the strip's and the fan's only
}

TEST(GltfReader, IgnoresImagesWithoutOpeningThem) {
  GltfDoc doc = test::make_static_three();
  doc.json["images"] = json::array({{{"uri", "/etc/passwd"}}, {{"uri", "http://example.com/t.png"}}});
  const SceneReadResult r = read_glb(doc);
  EXPECT_EQ(r.stats.images_ignored, 2);
  EXPECT_EQ(r.scene.objects.size(), 3u);
}

TEST(GltfReader, RefusesOtherExtensionsAsUnsupported) {
  EXPECT_THROW(read_gltf("scene.fbx"), Unsupported);
}

// ---- Hostile files: each refused with InvalidInput naming the fault, fast and small.

struct Hostile {
  std::string what;
  std::function<std::vector<uint8_t>()> bytes;
  std::string expected;  // a part of the message
};

std::vector<uint8_t> gltf_bytes(const GltfDoc& d) {
  const std::string s = d.to_gltf();
  return {s.begin(), s.end()};
}

GltfDoc with(std::function<void(GltfDoc&)> edit) {
  GltfDoc d = test::make_bending_cylinder();
  edit(d);
  return d;
}

int position_accessor(const GltfDoc& d) {
  return d.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>();
}

std::vector<uint8_t> glb_with_u32(size_t at, uint32_t value) {
  auto b = test::make_bending_cylinder().to_glb();
  for (int i = 0; i < 4; ++i) b[at + size_t(i)] = uint8_t(value >> (8 * i));
  return b;
}

std::vector<Hostile> hostile_cases() {
  std::vector<Hostile> h;
  for (std::string uri : {"../x.bin", "/etc/passwd", "http://example.com/x.bin"}) {
    h.push_back({"external URI " + uri, [uri] {
                   GltfDoc d = test::make_bending_cylinder();
                   std::string text = d.to_gltf();
                   json j = json::parse(text);
                   j["buffers"][0]["uri"] = uri;
                   text = j.dump();
                   return std::vector<uint8_t>(text.begin(), text.end());
                 }, "external URI '" + uri + "'"});
  }
  h.push_back({"accessor beyond its buffer", [] {
                 return gltf_bytes(with([](GltfDoc& d) {
                   d.json["accessors"][size_t(position_accessor(d))]["byteOffset"] = 4096;
                 }));
               }, "lies beyond its buffer view"});
  h.push_back({"wrong component type", [] {
                 return gltf_bytes(with([](GltfDoc& d) {
                   d.json["accessors"][size_t(position_accessor(d))]["componentType"] = 5123;
                 }));
               }, "POSITION accessor 2 has the wrong component type UNSIGNED_SHORT"});
  h.push_back({"2^31 count", [] {
                 return with([](GltfDoc& d) {
                   d.json["accessors"][size_t(position_accessor(d))]["count"] = uint64_t(1) << 31;
                 }).to_glb();
               }, "count 2147483648) lies beyond"});
  h.push_back({"node cycle", [] {
                 return with([](GltfDoc& d) { d.json["nodes"][1]["children"] = {2}; }).to_glb();
               }, "node cycle"});
  h.push_back({"deep JSON nesting", [] {
                 GltfDoc d = test::make_bending_cylinder();
                 std::string text = d.to_gltf();
                 text.pop_back();  // the closing brace
                 text += ",\"extras\":" + std::string(100000, '[') + std::string(100000, ']') + "}";
                 return std::vector<uint8_t>(text.begin(), text.end());
               }, "JSON nested deeper than 64 levels"});
  h.push_back({"GLB length lies", [] { return glb_with_u32(8, 1u << 30); },
               "GLB header length 1073741824 differs from the file size"});
  h.push_back({"GLB JSON chunk length lies", [] { return glb_with_u32(12, 0x7ffffffc); },
               "GLB JSON chunk length 2147483644 does not fit"});
  h.push_back({"GLB BIN chunk length lies", [] {
                 auto b = test::make_bending_cylinder().to_glb();
                 uint32_t json_length;
                 std::memcpy(&json_length, &b[12], 4);
                 const size_t at = 20 + json_length;
                 for (int i = 0; i < 4; ++i) b[at + size_t(i)] = uint8_t(0xfffffff0u >> (8 * i));
                 return b;
               }, "GLB BIN chunk length 4294967280 does not fit"});
  h.push_back({"skin joint node out of range", [] {
                 return with([](GltfDoc& d) { d.json["skins"][0]["joints"] = {2, 99}; }).to_glb();
               }, "skin 0 names joint node 99"});
  h.push_back({"JOINTS_0 out of range", [] {
                 return with([](GltfDoc& d) {
                   const int a = d.json["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"];
                   const int v = d.json["accessors"][size_t(a)]["bufferView"];
                   d.bin[d.json["bufferViews"][size_t(v)]["byteOffset"].get<size_t>() + 1] = 7;
                 }).to_glb();
               }, "JOINTS_0 names joint 7 of skin 0, which has 2"});
  h.push_back({"one mesh on 20000 nodes", [] {
                 return with([](GltfDoc& d) {
                   std::vector<int> roots;
                   for (int i = 0; i < 20000; ++i) roots.push_back(d.add_node({{"mesh", 0}}));
                   d.set_scene_roots(roots);
                 }).to_glb();
               }, "expands to more scene data than its size allows"});
  return h;
}

size_t peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return size_t(u.ru_maxrss) * 1024;
}

TEST(GltfReader, RefusesHostileFilesNamingTheFaultUnderOneSecondAnd100MB) {
  double slowest = 0;
  std::string slowest_case;
  for (const Hostile& c : hostile_cases()) {
    const std::vector<uint8_t> bytes = c.bytes();
    // CPU time, not wall time: the bound must hold on a loaded machine too.
    const std::clock_t start = std::clock();
    try {
      read_gltf_from_bytes(bytes, "hostile.glb");
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos)
          << c.what << ": " << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << c.what;
    }
    const double seconds = double(std::clock() - start) / CLOCKS_PER_SEC;
    EXPECT_LT(seconds, 1.0 * test::kSanitizerFactor) << c.what;
    if (seconds > slowest) slowest = seconds, slowest_case = c.what;
  }
  std::printf("slowest hostile case: %s, %.3f s; peak RSS %.1f MB\n", slowest_case.c_str(),
              slowest, double(peak_rss_bytes()) / (1 << 20));
  // The whole test process, every case included, stays under 100 MB at its peak.
  EXPECT_LT(double(peak_rss_bytes()), double(size_t(100) << 20) * test::kSanitizerFactor);
}

TEST(GltfReader, RefusesSelfParentAndMissingChild) {
  GltfDoc self = with([](GltfDoc& d) { d.json["nodes"][1]["children"] = {1}; });
  EXPECT_THROW(read_glb(self), InvalidInput);
  GltfDoc missing = with([](GltfDoc& d) { d.json["nodes"][2]["children"] = {1, 42}; });
  try {
    read_glb(missing);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("child 42, which does not exist"), std::string::npos);
  }
}

TEST(GltfReader, RefusesTruncatedAndNonJsonInput) {
  EXPECT_THROW(read_gltf_from_bytes(as_bytes("glTF"), "t.glb"), InvalidInput);
  EXPECT_THROW(read_gltf_from_bytes(as_bytes("not json at all"), "t.gltf"), InvalidInput);
  EXPECT_THROW(read_gltf_from_bytes(as_bytes("{\"asset\":{\"version\":\"2.0\"}}"), "t.gltf"),
               InvalidInput);
}

// The well-formed assets pass the Khronos validator with 0 errors.
TEST(GltfAssets, PassTheKhronosValidator) {
  if (!test::gltf_validator_available()) GTEST_SKIP() << test::kNoGltfValidator;
  const auto dir = temp_dir("assets");
  test::write_bytes(dir / "cylinder.glb", test::make_bending_cylinder().to_glb());
  test::write_text(dir / "cylinder.gltf", test::make_bending_cylinder().to_gltf());
  test::write_bytes(dir / "heartbeat.glb", test::make_heartbeat().to_glb());
  test::write_bytes(dir / "static_three.glb", test::make_static_three().to_glb());
  test::write_bytes(dir / "keyed_triangle.glb", test::make_keyed_triangle().to_glb());
  test::write_bytes(dir / "strip_and_fan.glb", test::make_strip_and_fan().to_glb());
  test::write_bytes(dir / "inflating_sphere.glb", test::make_inflating_sphere().to_glb());
  std::vector<std::filesystem::path> files;
  for (const auto& f : {"cylinder.glb", "cylinder.gltf", "heartbeat.glb", "static_three.glb",
                        "keyed_triangle.glb", "strip_and_fan.glb", "inflating_sphere.glb"})
    files.push_back(dir / f);
  const auto [status, text] = test::validate_gltf(files, dir / "report.txt");
  EXPECT_EQ(status, 0) << text;
  EXPECT_NE(text.find("heartbeat.glb: 0 errors"), std::string::npos) << text;
  EXPECT_NE(text.find("cylinder.glb: 0 errors, 0 warnings"), std::string::npos) << text;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace stipple
