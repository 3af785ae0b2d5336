// KHR_draco_mesh_compression: Draco-compressed twins of the test scenes read as their uncompressed
// originals within the quantization bound, and payloads whose counts, ids or bytes lie are refused
// naming the primitive.
#include "scene/gltf_draco.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <ctime>
#include <fstream>
#include <functional>

#include "errors/errors.h"
#include "gltf_draco_doc.h"
#include "gltf_test_scenes.h"
#include "gltf_validator.h"
#include "sanitizer_factor.h"
#include "scene/gltf_reader.h"
#include "scene/scene_eval.h"
#include "scene_test_support.h"

namespace stipple {
namespace {

using nlohmann::json;
using test::GltfDoc;
using Corners = std::array<std::array<double, 3>, 3>;

Scene read_doc(const GltfDoc& d) { return read_gltf_from_bytes(d.to_glb(), "draco.glb").scene; }

std::vector<Corners> posed_triangles(const Scene& s, int clip, double t) {
  const ScenePose pose = evaluate_scene(s, {clip, t});
  std::vector<Corners> out;
  for (const auto& tri : s.triangles)
    out.push_back({pose.positions[tri[0]], pose.positions[tri[1]], pose.positions[tri[2]]});
  return out;
}

double corner_distance(const Corners& a, const Corners& b, int rotation) {
  double worst = 0;
  for (size_t k = 0; k < 3; ++k) {
    const auto& p = a[k];
    const auto& q = b[(k + size_t(rotation)) % 3];
    worst = std::max(worst, std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
  }
  return worst;
}

// Each triangle of `a` against its nearest unused one of `b` (any of the 3 rotations, since
// edgebreaker reorders triangles and may start them at another corner): the worst such distance.
double worst_match(const std::vector<Corners>& a, const std::vector<Corners>& b) {
  EXPECT_EQ(a.size(), b.size());
  std::vector<uint8_t> used(b.size(), 0);
  double worst = 0;
  for (const Corners& t : a) {
    double best = 1e300;
    size_t at = 0;
    for (size_t j = 0; j < b.size(); ++j)
      for (int r = 0; r < 3 && !used[j]; ++r)
        if (const double d = corner_distance(t, b[j], r); d < best) best = d, at = j;
    used[at] = 1;
    worst = std::max(worst, best);
  }
  return worst;
}

// The quantization bound of a primitive whose box's largest side is `side`: half a step per axis.
double bound(double side, int bits) { return std::sqrt(3.0) * side / ((1 << bits) - 1) / 2; }

TEST(GltfDraco, EdgebreakerCylinderLoadsToItsTwinsTrianglesWithinTheQuantizationBound) {
  const GltfDoc twin = test::make_bending_cylinder();
  const GltfDoc draco = test::draco_compressed(twin);
  ASSERT_TRUE(draco.json["meshes"][0]["primitives"][0].contains("extensions"));
  const Scene a = read_doc(twin), b = read_doc(draco);
  ASSERT_EQ(b.objects.size(), 1u);
  EXPECT_EQ(b.objects.name[0], "cylinder");
  EXPECT_EQ(b.objects.skin[0], 0);
  // At rest and bent by 90 degrees: the joints and weights came through Draco with the vertices.
  for (const double t : {0.0, 0.5, 1.0}) {
    const double worst = worst_match(posed_triangles(a, 0, t), posed_triangles(b, 0, t));
    EXPECT_LE(worst, bound(2.0, 14) + 1e-6) << "t = " << t;
    std::printf("t = %.1f: worst corner %.3g (bound %.3g)\n", t, worst, bound(2.0, 14));
  }
}

TEST(GltfDraco, SequentialHeartbeatKeepsTheOrderAndItsMorphTargetsLineUp) {
  const GltfDoc twin = test::make_heartbeat();
  test::DracoDocParams p;
  p.sequential = true;
  p.position_bits = 20;
  const Scene a = read_doc(twin), b = read_doc(test::draco_compressed(twin, p));
  ASSERT_EQ(a.triangles, b.triangles);
  ASSERT_EQ(b.objects.size(), 2u);
  EXPECT_EQ(b.objects.morph_count[0], 1u);
  for (const double t : {0.0, 0.3, 0.5, 0.8}) {
    const ScenePose pa = evaluate_scene(a, {0, t}), pb = evaluate_scene(b, {0, t});
    double worst = 0;
    for (size_t v = 0; v < pa.positions.size(); ++v)
      for (size_t e = 0; e < 3; ++e)
        worst = std::max(worst, std::abs(pa.positions[v][e] - pb.positions[v][e]));
    EXPECT_LE(worst, 2.0 / ((1 << 20) - 1) / 2 + 1e-7) << "t = " << t;  // unit shell: side 2
  }
}

// ---- Hostile payloads: InvalidInput naming the primitive, one line, fast.

struct Case {
  std::string what;
  std::function<void(GltfDoc&)> edit;
  std::string expected;
};

json& prim(GltfDoc& d) { return d.json["meshes"][0]["primitives"][0]; }
json& accessor(GltfDoc& d, const char* attribute) {
  const int a = std::string(attribute) == "indices" ? prim(d)["indices"].get<int>()
                                                    : prim(d)["attributes"][attribute].get<int>();
  return d.json["accessors"][size_t(a)];
}
json& payload_view(GltfDoc& d) {
  const size_t v = prim(d)["extensions"]["KHR_draco_mesh_compression"]["bufferView"];
  return d.json["bufferViews"][v];
}

std::vector<Case> hostile_cases() {
  return {
      {"lying face count", [](GltfDoc& d) { accessor(d, "indices")["count"] = 3 * 639; },
       "mesh 0 primitive 0: the Draco data has 640 triangles, its accessors 639"},
      {"lying vertex count", [](GltfDoc& d) { accessor(d, "POSITION")["count"] = 335; },
       "mesh 0 primitive 0: the Draco data has 336 vertices, its POSITION accessor 335"},
      {"lying JOINTS_0 count", [](GltfDoc& d) { accessor(d, "JOINTS_0")["count"] = 3; },
       "JOINTS_0 (id 1): its accessor has 3 values, the Draco data 336 vertices"},
      {"attribute size differs",
       [](GltfDoc& d) { accessor(d, "JOINTS_0")["componentType"] = 5121; },
       "JOINTS_0 (id 1) has 4 components of Draco type 4, unlike its accessor"},
      {"wrong attribute id",
       [](GltfDoc& d) {
         prim(d)["extensions"]["KHR_draco_mesh_compression"]["attributes"]["POSITION"] = 7;
       },
       "mesh 0 primitive 0: Draco attribute POSITION (id 7) is not in the Draco data"},
      {"truncated payload", [](GltfDoc& d) { payload_view(d)["byteLength"] = 200; },
       "mesh 0 primitive 0: corrupt Draco data"},
      {"payload beyond its buffer", [](GltfDoc& d) { payload_view(d)["byteLength"] = 1 << 24; },
       "mesh 0 primitive 0: the Draco buffer view lies beyond its buffer"},
      {"2^31 vertices claimed",
       [](GltfDoc& d) {
         accessor(d, "POSITION")["count"] = uint64_t(1) << 31;
         accessor(d, "indices")["count"] = uint64_t(3) << 30;
       },
       "bytes of vertices and indices, more than 1024 per byte allows"},
      {"not an attribute of the primitive",
       [](GltfDoc& d) {
         prim(d)["extensions"]["KHR_draco_mesh_compression"]["attributes"]["NORMAL"] = 3;
       },
       "Draco attribute NORMAL is not an attribute of the primitive"},
      {"mode LINES", [](GltfDoc& d) { prim(d)["mode"] = 1; },
       "Draco compression needs mode TRIANGLES"},
  };
}

TEST(GltfDraco, RefusesLyingCountsIdsAndPayloadsNamingThePrimitive) {
  const GltfDoc base = test::draco_compressed(test::make_bending_cylinder());
  for (const Case& c : hostile_cases()) {
    GltfDoc d = base;
    c.edit(d);
    const std::vector<uint8_t> bytes = d.to_glb();
    const std::clock_t start = std::clock();
    try {
      read_gltf_from_bytes(bytes, "hostile.glb");
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const InvalidInput& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind("hostile.glb: ", 0), 0u) << c.what << ": " << m;
      EXPECT_NE(m.find(c.expected), std::string::npos) << c.what << ": " << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << c.what;
    }
    EXPECT_LT(double(std::clock() - start) / CLOCKS_PER_SEC, 1.0 * test::kSanitizerFactor)
        << c.what;
  }
}

TEST(GltfDraco, CompressedTriangleStripIsUnsupported) {
  GltfDoc d = test::draco_compressed(test::make_bending_cylinder());
  prim(d)["mode"] = 5;
  EXPECT_THROW(read_doc(d), Unsupported);
}

// The Draco twins pass the Khronos validator with 0 errors.
TEST(GltfDraco, TwinsPassTheKhronosValidator) {
  if (!test::gltf_validator_available()) GTEST_SKIP() << test::kNoGltfValidator;
  const auto dir = test::fresh_temp_dir("gltf_draco", "validator");
  test::DracoDocParams seq;
  seq.sequential = true;
  test::write_bytes(dir / "cylinder.glb",
                    test::draco_compressed(test::make_bending_cylinder()).to_glb());
  test::write_bytes(dir / "heartbeat.glb",
                    test::draco_compressed(test::make_heartbeat(), seq).to_glb());
  test::write_bytes(dir / "three.glb", test::draco_compressed(test::make_static_three()).to_glb());
  const auto [status, text] = test::validate_gltf(
      {dir / "cylinder.glb", dir / "heartbeat.glb", dir / "three.glb"}, dir / "report.txt");
  EXPECT_EQ(status, 0) << text;
  EXPECT_NE(text.find("cylinder.glb: 0 errors"), std::string::npos) << text;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace stipple
