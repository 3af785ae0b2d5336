#include "gltf_draco_doc.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>

#include "scene/gltf_draco.h"

namespace stipple::test {
namespace {

using nlohmann::json;

// Accessor `a` of the doc's (tightly packed) buffer as `count * N` values of T.
template <typename T, size_t N>
std::vector<std::array<T, N>> read(const GltfDoc& d, int a) {
  const json& acc = d.json["accessors"][size_t(a)];
  const json& view = d.json["bufferViews"][acc["bufferView"].get<size_t>()];
  const size_t at = view["byteOffset"].get<size_t>() + acc.value("byteOffset", size_t(0));
  std::vector<std::array<T, N>> out(acc["count"].get<size_t>());
  std::memcpy(out.data(), d.bin.data() + at, out.size() * sizeof(out[0]));
  return out;
}

std::vector<std::array<uint32_t, 3>> triangles(const GltfDoc& d, int a) {
  const int type = d.json["accessors"][size_t(a)]["componentType"];
  std::vector<uint32_t> flat;
  if (type == kGlUint) {
    for (const auto& v : read<uint32_t, 1>(d, a)) flat.push_back(v[0]);
  } else if (type == kGlUshort) {
    for (const auto& v : read<uint16_t, 1>(d, a)) flat.push_back(v[0]);
  } else {
    for (const auto& v : read<uint8_t, 1>(d, a)) flat.push_back(v[0]);
  }
  std::vector<std::array<uint32_t, 3>> t(flat.size() / 3);
  std::memcpy(t.data(), flat.data(), t.size() * 12);
  return t;
}

int add_plain_accessor(GltfDoc& d, int component, const char* type, size_t count) {
  d.json["accessors"].push_back({{"componentType", component}, {"count", count}, {"type", type}});
  return int(d.json["accessors"].size()) - 1;
}

void compress(GltfDoc& d, json& prim, const DracoDocParams& params) {
  json& attrs = prim["attributes"];
  const auto pos = read<float, 3>(d, attrs["POSITION"].get<int>());
  const auto tris = triangles(d, prim["indices"].get<int>());
  std::vector<std::array<uint16_t, 4>> joints;
  std::vector<std::array<float, 4>> weights;
  const bool skinned = attrs.contains("JOINTS_0") && attrs.contains("WEIGHTS_0");
  if (skinned) {
    const int ja = attrs["JOINTS_0"];
    if (d.json["accessors"][size_t(ja)]["componentType"] == kGlUshort) {
      joints = read<uint16_t, 4>(d, ja);
    } else {
      for (const auto& j : read<uint8_t, 4>(d, ja)) joints.push_back({j[0], j[1], j[2], j[3]});
    }
    weights = read<float, 4>(d, attrs["WEIGHTS_0"].get<int>());
  }
  DracoPrimitiveParams dp;
  dp.sequential = params.sequential;
  dp.position_bits = params.position_bits;
  const DracoPrimitiveResult r = encode_draco_primitive({pos, tris, joints, weights}, dp);
  const size_t n = r.positions.size();
  const int p = add_plain_accessor(d, kGlFloat, "VEC3", n);
  std::array<float, 3> lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
  for (const auto& q : r.positions)
    for (size_t e = 0; e < 3; ++e) lo[e] = std::min(lo[e], q[e]), hi[e] = std::max(hi[e], q[e]);
  d.json["accessors"][size_t(p)]["min"] = lo;
  d.json["accessors"][size_t(p)]["max"] = hi;
  json ids = {{"POSITION", kDracoPositionId}};
  attrs["POSITION"] = p;
  if (skinned) {
    attrs["JOINTS_0"] = add_plain_accessor(d, kGlUshort, "VEC4", n);
    attrs["WEIGHTS_0"] = add_plain_accessor(d, kGlFloat, "VEC4", n);
    ids["JOINTS_0"] = kDracoJointsId;
    ids["WEIGHTS_0"] = kDracoWeightsId;
  }
  prim["indices"] = add_plain_accessor(d, kGlUint, "SCALAR", 3 * r.triangles.size());
  while (d.bin.size() % 4 != 0) d.bin.push_back(0);
  d.json["bufferViews"].push_back(
      {{"buffer", 0}, {"byteOffset", d.bin.size()}, {"byteLength", r.bytes.size()}});
  d.bin.insert(d.bin.end(), r.bytes.begin(), r.bytes.end());
  prim["extensions"]["KHR_draco_mesh_compression"] = {
      {"bufferView", d.json["bufferViews"].size() - 1}, {"attributes", ids}};
}

}  // namespace

GltfDoc draco_compressed(const GltfDoc& doc, const DracoDocParams& params) {
  GltfDoc d = doc;
  for (json& mesh : d.json["meshes"])
    for (json& prim : mesh["primitives"]) {
      if (prim.value("mode", 4) != 4 || !prim.contains("indices")) continue;
      if (prim.contains("targets") && !params.sequential) continue;
      compress(d, prim, params);
    }
  d.json["extensionsUsed"] = {"KHR_draco_mesh_compression"};
  d.json["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  return d;
}

}  // namespace stipple::test
