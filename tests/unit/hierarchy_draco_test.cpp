#include "format/hierarchy_draco.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>

#include <draco/compression/decode.h>
#include <draco/compression/expert_encode.h>
#include <draco/point_cloud/point_cloud.h>

#include "errors/errors.h"
#include "format/hierarchy_ply.h"
#include "format_test_util.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& tag) {
  fs::path d =
      fs::temp_directory_path() / ("stipple_drc_test_" + std::to_string(::getpid()) + "_" + tag);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Largest axis extent of a set of 3-vectors: Draco's quantization range.
template <size_t K>
float value_range(const std::vector<std::array<float, K>>& v) {
  float range = 0;
  for (size_t k = 0; k < K; ++k) {
    float lo = 1e30f, hi = -1e30f;
    for (const auto& x : v) {
      lo = std::min(lo, x[k]);
      hi = std::max(hi, x[k]);
    }
    range = std::max(range, hi - lo);
  }
  return range;
}

float max_abs_error(const std::vector<std::array<float, 3>>& a,
                    const std::vector<std::array<float, 3>>& b) {
  float e = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 3; ++k) e = std::max(e, std::abs(a[i][k] - b[i][k]));
  }
  return e;
}

double max_angle_degrees(const std::vector<std::array<float, 3>>& a,
                         const std::vector<std::array<float, 3>>& b) {
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    double dot = 0, la = 0, lb = 0;
    for (int k = 0; k < 3; ++k) {
      dot += double(a[i][k]) * b[i][k];
      la += double(a[i][k]) * a[i][k];
      lb += double(b[i][k]) * b[i][k];
    }
    const double c = std::clamp(dot / std::sqrt(la * lb), -1.0, 1.0);
    worst = std::max(worst, std::acos(c) * 180.0 / M_PI);
  }
  return worst;
}

// Quantization bound of the format doc: range / (2 * (2^bits - 1)), plus float rounding slack.
float quant_bound(float range, int bits) {
  return range / (2.0f * float((1 << bits) - 1)) * 1.0001f + range * 1e-6f;
}

struct Fixture {
  TriangleMesh mesh;
  PointHierarchy h;
  HierarchyInfo info;
};

Fixture make_fixture(int subdivisions, size_t points, uint32_t seed) {
  Fixture f;
  f.mesh = test::make_icosphere(subdivisions);
  f.h = test::make_test_hierarchy(f.mesh, points, seed);
  f.info = test::make_test_info(f.h, f.mesh);
  return f;
}

TEST(HierarchyDraco, RoundTripKeepsOrderExactRadiusLevelFaceAndBoundedQuantization) {
  const Fixture f = make_fixture(3, 5000, 21);
  const DracoParams p;
  const std::vector<char> bytes = encode_hierarchy_drc(f.h, f.info, p);
  const DecodedHierarchy d = decode_hierarchy_drc(bytes);
  ASSERT_EQ(d.points.size(), f.h.size());
  // Exact attributes, element by element: this is also the order check.
  EXPECT_EQ(d.points.radius, f.h.radius);
  EXPECT_EQ(d.points.level, f.h.level);
  EXPECT_EQ(d.points.face, f.h.face);
  // Quantized ones within the documented bounds.
  EXPECT_LE(max_abs_error(d.points.position, f.h.position),
            quant_bound(value_range(f.h.position), p.position_bits));
  EXPECT_LE(max_angle_degrees(d.points.normal, f.h.normal), 0.25);
  float uv_err = 0;
  for (size_t i = 0; i < f.h.size(); ++i) {
    for (int k = 0; k < 2; ++k)
      uv_err = std::max(uv_err, std::abs(d.points.uv[i][k] - f.h.uv[i][k]));
  }
  EXPECT_LE(uv_err, quant_bound(value_range(f.h.uv), p.uv_bits));
  EXPECT_GT(uv_err, 0.0f);  // really quantized
  // Metadata.
  EXPECT_EQ(d.format, "stipple-hierarchy");
  EXPECT_EQ(d.version, 1);
  EXPECT_FALSE(d.lossless);
  EXPECT_EQ(d.info.level_counts, f.info.level_counts);
  EXPECT_EQ(d.info.surface_area, f.info.surface_area);
  EXPECT_EQ(d.info.bbox_min, f.info.bbox_min);
  EXPECT_EQ(d.info.bbox_max, f.info.bbox_max);
  EXPECT_EQ(d.info.options_json, f.info.options_json);
  EXPECT_EQ(d.info.seed, f.info.seed);
}

TEST(HierarchyDraco, NormalErrorStaysWithinTheDocumentedAngle) {
  Fixture f = make_fixture(1, 50000, 17);
  std::mt19937 rng(3);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (auto& n : f.h.normal) {
    n = {g(rng), g(rng), g(rng)};
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (auto& x : n) x /= len;
  }
  const DecodedHierarchy d = decode_hierarchy_drc(encode_hierarchy_drc(f.h, f.info));
  const double worst = max_angle_degrees(d.points.normal, f.h.normal);
  std::printf("normal error, 10 bits: %.4f degrees\n", worst);
  EXPECT_LE(worst, 0.25);
}

TEST(HierarchyDraco, LosslessKeepsEveryFloatExactly) {
  const Fixture f = make_fixture(2, 2000, 5);
  DracoParams p;
  p.lossless = true;
  const DecodedHierarchy d = decode_hierarchy_drc(encode_hierarchy_drc(f.h, f.info, p));
  EXPECT_TRUE(d.lossless);
  EXPECT_EQ(d.points.position, f.h.position);
  EXPECT_EQ(d.points.normal, f.h.normal);
  EXPECT_EQ(d.points.radius, f.h.radius);
  EXPECT_EQ(d.points.level, f.h.level);
  EXPECT_EQ(d.points.face, f.h.face);
  EXPECT_EQ(d.points.uv, f.h.uv);
}

TEST(HierarchyDraco, SameInputGivesSameBytes) {
  const Fixture f = make_fixture(2, 1000, 8);
  EXPECT_EQ(encode_hierarchy_drc(f.h, f.info), encode_hierarchy_drc(f.h, f.info));
  EXPECT_EQ(encode_mesh_drc(f.mesh), encode_mesh_drc(f.mesh));
}

TEST(HierarchyDraco, AttributesHaveFixedUniqueIdsAndMetadataNames) {
  const Fixture f = make_fixture(1, 300, 2);
  const std::vector<char> bytes = encode_hierarchy_drc(f.h, f.info);
  draco::DecoderBuffer buf;
  buf.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  auto pc = decoder.DecodePointCloudFromBuffer(&buf).value();
  ASSERT_EQ(pc->num_attributes(), 6);
  const char* names[] = {"position", "normal", "radius", "level", "face", "uv"};
  for (int id = 0; id < 6; ++id) {
    const int att = pc->GetAttributeIdByMetadataEntry("name", names[id]);
    ASSERT_GE(att, 0) << names[id];
    EXPECT_EQ(pc->attribute(att)->unique_id(), static_cast<uint32_t>(id)) << names[id];
  }
  EXPECT_EQ(pc->attribute(pc->GetAttributeIdByMetadataEntry("name", "level"))->data_type(),
            draco::DT_INT32);
  EXPECT_EQ(pc->attribute(pc->GetAttributeIdByMetadataEntry("name", "uv"))->num_components(), 2);
  const draco::GeometryMetadata* md = pc->GetMetadata();
  ASSERT_NE(md, nullptr);
  std::string format;
  int32_t count = 0;
  std::vector<int32_t> counts;
  EXPECT_TRUE(md->GetEntryString("format", &format));
  EXPECT_EQ(format, "stipple-hierarchy");
  EXPECT_TRUE(md->GetEntryInt("point_count", &count));
  EXPECT_EQ(count, 300);
  EXPECT_TRUE(md->GetEntryIntArray("level_counts", &counts));
  EXPECT_EQ(counts.size(), f.info.level_counts.size());
}

// A file written by a later version with an attribute this reader does not know still decodes
// (proto/hierarchy-format.md, Versioning), and the known attributes are unchanged.
TEST(HierarchyDraco, ReaderIgnoresUnknownOptionalAttributes) {
  const Fixture f = make_fixture(3, 200, 2);
  const std::vector<char> bytes = encode_hierarchy_drc(f.h, f.info, {.lossless = true});
  draco::DecoderBuffer buf;
  buf.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  auto pc = decoder.DecodePointCloudFromBuffer(&buf).value();
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::GENERIC, nullptr, 1, draco::DT_UINT8, false, 1, 0);
  const int extra = pc->AddAttribute(ga, /*identity_mapping=*/true, pc->num_points());
  for (uint32_t i = 0; i < pc->num_points(); ++i) {
    const uint8_t v = static_cast<uint8_t>(i * 7);
    pc->attribute(extra)->SetAttributeValue(draco::AttributeValueIndex(i), &v);
  }
  pc->attribute(extra)->set_unique_id(6);
  auto am = std::make_unique<draco::AttributeMetadata>();
  am->AddEntryString("name", "from_the_future");
  pc->AddAttributeMetadata(extra, std::move(am));
  draco::ExpertEncoder encoder(*pc);
  encoder.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
  draco::EncoderBuffer out;
  ASSERT_TRUE(encoder.EncodeToBuffer(&out).ok());
  const DecodedHierarchy d =
      decode_hierarchy_drc(std::span<const char>(out.data(), out.size()));
  EXPECT_EQ(d.points.radius, f.h.radius);
  EXPECT_EQ(d.points.face, f.h.face);
  EXPECT_EQ(d.points.position, f.h.position);
}

TEST(HierarchyDraco, LevelCountsGivePrefixesOfWholeLevels) {
  const Fixture f = make_fixture(2, 3000, 13);
  const DecodedHierarchy d = decode_hierarchy_drc(encode_hierarchy_drc(f.h, f.info));
  const auto& c = d.info.level_counts;
  for (size_t L = 0; L < c.size(); ++L) {
    int64_t prefix = 0;
    for (size_t l = L; l < c.size(); ++l) prefix += c[l];
    // The first `prefix` points are exactly those of level >= L.
    for (int64_t i = 0; i < static_cast<int64_t>(d.points.size()); ++i) {
      ASSERT_EQ(d.points.level[i] >= static_cast<int32_t>(L), i < prefix)
          << "L=" << L << " i=" << i;
    }
  }
}

TEST(HierarchyDraco, EmptyInfoLevelCountsAreComputed) {
  Fixture f = make_fixture(1, 200, 3);
  const auto expected = f.info.level_counts;
  f.info.level_counts.clear();
  EXPECT_EQ(decode_hierarchy_drc(encode_hierarchy_drc(f.h, f.info)).info.level_counts, expected);
}

TEST(HierarchyDraco, EncoderRefusesBrokenHierarchiesAndParams) {
  const Fixture f = make_fixture(1, 100, 3);
  PointHierarchy unsorted = f.h;
  std::swap(unsorted.radius[0], unsorted.radius[50]);
  EXPECT_THROW(encode_hierarchy_drc(unsorted, f.info), Internal);
  PointHierarchy short_arrays = f.h;
  short_arrays.uv.pop_back();
  EXPECT_THROW(encode_hierarchy_drc(short_arrays, f.info), Internal);
  HierarchyInfo wrong = f.info;
  wrong.level_counts[0] += 1;
  EXPECT_THROW(encode_hierarchy_drc(f.h, wrong), Internal);
  DracoParams p;
  p.position_bits = 31;
  EXPECT_THROW(encode_hierarchy_drc(f.h, f.info, p), InvalidInput);
}

TEST(HierarchyDraco, MeshKeepsFaceOrderAndPositions) {
  const TriangleMesh m = test::make_torus(2.0, 0.5, 40, 24);
  const TriangleMesh d = decode_mesh_drc(encode_mesh_drc(m));
  ASSERT_EQ(d.triangles.size(), m.triangles.size());
  ASSERT_EQ(d.positions.size(), m.positions.size());
  EXPECT_EQ(d.triangles, m.triangles);  // face i is triangle i, same corners
  EXPECT_LE(max_abs_error(d.positions, m.positions), quant_bound(value_range(m.positions), 16));
  DracoParams p;
  p.lossless = true;
  const TriangleMesh exact = decode_mesh_drc(encode_mesh_drc(m, p));
  EXPECT_EQ(exact.positions, m.positions);
  EXPECT_EQ(exact.triangles, m.triangles);
}

TEST(HierarchyDraco, MeshDropsUnusedVerticesButKeepsEveryTriangle) {
  TriangleMesh m = test::make_icosahedron();
  m.positions.insert(m.positions.begin(), {9.0f, 9.0f, 9.0f});  // unused vertex 0
  for (auto& t : m.triangles) {
    for (auto& v : t) ++v;
  }
  DracoParams p;
  p.lossless = true;
  const TriangleMesh d = decode_mesh_drc(encode_mesh_drc(m, p));
  ASSERT_EQ(d.triangles.size(), m.triangles.size());
  EXPECT_EQ(d.positions.size(), m.positions.size() - 1);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(d.positions[d.triangles[f][k]], m.positions[m.triangles[f][k]]);
    }
  }
}

TEST(HierarchyDraco, FilesRoundTripAndLeaveNoTemporaries) {
  const fs::path dir = temp_dir("files");
  const Fixture f = make_fixture(2, 800, 4);
  write_hierarchy_drc(f.h, f.info, dir / "hierarchy.drc");
  write_mesh_drc(f.mesh, dir / "mesh.drc");
  EXPECT_EQ(read_hierarchy_drc(dir / "hierarchy.drc").points.radius, f.h.radius);
  EXPECT_EQ(read_mesh_drc(dir / "mesh.drc").triangles, f.mesh.triangles);
  size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 2u);
  try {
    read_hierarchy_drc(dir / "mesh.drc");
    ADD_FAILURE() << "mesh accepted as hierarchy";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.drc: "), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_mesh_drc(dir / "hierarchy.drc"), InvalidInput);
  EXPECT_THROW(read_hierarchy_drc(dir / "missing.drc"), InvalidInput);
  fs::remove_all(dir);
}

// Runs the reference decoder on `file`; returns the vertex count of its PLY output, -1 on failure.
long draco_decoder_vertices(const fs::path& file, const fs::path& out) {
  const std::string cmd = "/usr/bin/draco_decoder -i '" + file.string() + "' -o '" + out.string() +
                          "' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) return -1;
  std::ifstream in(out, std::ios::binary);
  std::string line;
  while (std::getline(in, line) && line != "end_header") {
    long n = 0;
    if (std::sscanf(line.c_str(), "element vertex %ld", &n) == 1) return n;
  }
  return -2;
}

TEST(HierarchyDraco, ReferenceDracoDecoderReadsBothFiles) {
  if (!fs::exists("/usr/bin/draco_decoder")) GTEST_SKIP() << "draco_decoder not installed";
  const fs::path dir = temp_dir("tool");
  const Fixture f = make_fixture(2, 1234, 6);
  write_hierarchy_drc(f.h, f.info, dir / "hierarchy.drc");
  write_mesh_drc(f.mesh, dir / "mesh.drc");
  EXPECT_EQ(draco_decoder_vertices(dir / "hierarchy.drc", dir / "h.ply"), 1234);
  EXPECT_EQ(draco_decoder_vertices(dir / "mesh.drc", dir / "m.ply"),
            static_cast<long>(f.mesh.positions.size()));
  fs::remove_all(dir);
}

TEST(HierarchyDraco, EveryTruncationIsInvalidInput) {
  const Fixture f = make_fixture(1, 60, 9);
  const std::vector<char> h = encode_hierarchy_drc(f.h, f.info);
  for (size_t len = 0; len < h.size(); ++len) {
    EXPECT_THROW(decode_hierarchy_drc(std::span<const char>(h.data(), len)), InvalidInput)
        << "hierarchy prefix " << len << " of " << h.size();
  }
  const std::vector<char> m = encode_mesh_drc(test::make_icosphere(1));
  for (size_t len = 0; len < m.size(); ++len) {
    EXPECT_THROW(decode_mesh_drc(std::span<const char>(m.data(), len)), InvalidInput)
        << "mesh prefix " << len << " of " << m.size();
  }
}

// A corrupt byte may still decode to some valid file; what matters is that nothing else happens
// (no crash, no other exception, no huge allocation).
template <typename Decode>
void flip_every_bit(const std::vector<char>& good, Decode decode, size_t* rejected) {
  for (size_t i = 0; i < good.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<char> bad = good;
      bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
      try {
        decode(bad);
      } catch (const InvalidInput&) {
        ++*rejected;
      }
    }
  }
}

TEST(HierarchyDraco, BitFlipsGiveInvalidInputOrAValidDecodeNeverACrash) {
  const Fixture f = make_fixture(1, 40, 10);
  size_t rejected = 0;
  const std::vector<char> h = encode_hierarchy_drc(f.h, f.info);
  flip_every_bit(
      h, [](const std::vector<char>& b) { decode_hierarchy_drc(b); }, &rejected);
  DracoParams lossless;
  lossless.lossless = true;
  const std::vector<char> hl = encode_hierarchy_drc(f.h, f.info, lossless);
  auto decode_h = [](const std::vector<char>& b) { decode_hierarchy_drc(b); };
  auto decode_m = [](const std::vector<char>& b) { decode_mesh_drc(b); };
  flip_every_bit(hl, decode_h, &rejected);
  for (const DracoParams& p : {DracoParams{}, lossless}) {
    flip_every_bit(encode_mesh_drc(test::make_icosahedron(), p), decode_m, &rejected);
  }
  EXPECT_GT(rejected, 0u);
}

TEST(HierarchyDraco, HugePointCountIsRefusedBeforeAllocating) {
  const Fixture f = make_fixture(1, 1234, 12);
  const std::vector<char> good = encode_hierarchy_drc(f.h, f.info);
  // 1234 appears as a raw int32 in the metadata (point_count) and as the Draco point count.
  const int32_t n = 1234;
  bool saw_truncated = false;
  for (size_t i = 0; i + 4 <= good.size(); ++i) {
    if (std::memcmp(good.data() + i, &n, 4) != 0) continue;
    std::vector<char> bad = good;
    const int32_t huge = 0x7fffffff;
    std::memcpy(bad.data() + i, &huge, 4);
    try {
      decode_hierarchy_drc(bad);
      ADD_FAILURE() << "accepted a patched count at " << i;
    } catch (const InvalidInput& e) {
      saw_truncated |= std::string(e.what()).find("do not fit") != std::string::npos;
    }
  }
  EXPECT_TRUE(saw_truncated);
}

TEST(HierarchyDraco, RejectsGarbage) {
  EXPECT_THROW(decode_hierarchy_drc({}), InvalidInput);
  const std::string junk = "DRACO this is not a draco file at all";
  EXPECT_THROW(decode_hierarchy_drc(std::span<const char>(junk.data(), junk.size())), InvalidInput);
  EXPECT_THROW(decode_mesh_drc(std::span<const char>(junk.data(), junk.size())), InvalidInput);
}

TEST(HierarchyDraco, EmptyInputsAreRefusedByTheEncoders) {
  const TriangleMesh mesh = test::make_icosahedron();
  EXPECT_THROW(encode_hierarchy_drc(PointHierarchy{}, HierarchyInfo{}), Internal);
  EXPECT_THROW(encode_mesh_drc(TriangleMesh{}), Internal);
}

// Where the bytes go, per attribute, at default quantization (printed for the report).
TEST(HierarchyDraco, DefaultSizeStaysWithinItsMeasuredBudget) {
  const Fixture f = make_fixture(5, 100000, 31);  // 20480 faces, 100k points
  const size_t total = encode_hierarchy_drc(f.h, f.info).size();
  const double n = double(f.h.size());
  std::printf("hierarchy.drc default: %.2f B/point (PLY 44):", double(total) / n);
  for (const auto& a : measure_hierarchy_drc(f.h)) {
    std::printf(" %s %.2f", a.name.c_str(), double(a.bytes) / n);
  }
  DracoParams lossless;
  lossless.lossless = true;
  std::printf("; lossless %.2f B/point\n",
              double(encode_hierarchy_drc(f.h, f.info, lossless).size()) / n);
  // 14 + 10 + 12 bits, raw radius, ~14.3 bits of face index: 16.8 measured.
  EXPECT_LT(double(total) / n, 17.5);
}

}  // namespace
}  // namespace stipple
