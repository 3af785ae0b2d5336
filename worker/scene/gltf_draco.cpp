// KHR_draco_mesh_compression: the primitive encoder of scene.glb, and the reader's expansion of
// compressed primitives of any input into ordinary accessors (a new buffer) before the rest of the
// reader runs. Draco trusts its own counts, so every count of a payload is checked against the
// primitive's accessors before and after decoding, and what all payloads may expand to is bounded
// by their bytes.
#include "scene/gltf_draco.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>

#include <draco/compression/expert_encode.h>
#include <draco/mesh/mesh.h>

#include "format/draco_codec.h"
#include "scene/gltf_internal.h"

namespace stipple {
namespace {

constexpr const char* kExtension = "KHR_draco_mesh_compression";

int add_attribute(draco::Mesh& mesh, draco::GeometryAttribute::Type type, draco::DataType dt,
                  int components, size_t n, int unique_id, const void* values) {
  draco::GeometryAttribute ga;
  const int64_t stride = int64_t(components) * draco::DataTypeLength(dt);
  ga.Init(type, nullptr, int8_t(components), dt, false, stride, 0);
  const int a = mesh.AddAttribute(ga, /*identity_mapping=*/true, uint32_t(n));
  draco::PointAttribute* att = mesh.attribute(a);
  att->set_unique_id(uint32_t(unique_id));
  const auto* p = static_cast<const uint8_t*>(values);
  for (size_t v = 0; v < n; ++v)
    att->SetAttributeValue(draco::AttributeValueIndex(uint32_t(v)), p + v * size_t(stride));
  return a;
}

// The decoded payload, as a reader sees it (and the check that the encoder kept every count).
void read_back(const std::vector<uint8_t>& bytes, const DracoPrimitiveInput& in, bool sequential,
               DracoPrimitiveResult& r) {
  const std::span<const char> span(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const std::unique_ptr<draco::Mesh> m = draco_codec::decode_mesh_checked(span);
  if (sequential &&
      (m->num_points() != in.positions.size() || m->num_faces() != in.triangles.size()))
    throw Internal("Draco changed the counts of a sequentially encoded primitive");
  const draco::PointAttribute* pos = m->GetAttributeByUniqueId(kDracoPositionId);
  const draco::PointAttribute* j = m->GetAttributeByUniqueId(kDracoJointsId);
  const draco::PointAttribute* w = m->GetAttributeByUniqueId(kDracoWeightsId);
  const size_t n = m->num_points();
  r.positions.resize(n);
  if (!in.joints.empty()) r.joints.resize(n), r.weights.resize(n);
  for (uint32_t v = 0; v < n; ++v) {
    const draco::PointIndex p(v);
    pos->GetMappedValue(p, r.positions[v].data());
    if (!in.joints.empty()) j->GetMappedValue(p, r.joints[v].data());
    if (!in.joints.empty()) w->GetMappedValue(p, r.weights[v].data());
  }
  r.triangles.resize(m->num_faces());
  for (uint32_t f = 0; f < m->num_faces(); ++f)
    for (int c = 0; c < 3; ++c) r.triangles[f][size_t(c)] = m->face(draco::FaceIndex(f))[c].value();
}

}  // namespace

DracoPrimitiveResult encode_draco_primitive(const DracoPrimitiveInput& in,
                                            const DracoPrimitiveParams& params) {
  draco_codec::check_bits("position_bits", params.position_bits);
  const size_t n = in.positions.size();
  if (n == 0 || in.triangles.empty() || n > size_t(std::numeric_limits<int32_t>::max()))
    throw Internal("Draco primitive: no vertices or triangles, or too many vertices");
  if ((!in.joints.empty() || !in.weights.empty()) &&
      (in.joints.size() != n || in.weights.size() != n))
    throw Internal("Draco primitive: JOINTS_0 / WEIGHTS_0 sizes differ from POSITION");
  for (const auto& q : in.positions)
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2]))
      throw Internal("Draco primitive: non-finite position");
  draco::Mesh mesh;
  const int pos = add_attribute(mesh, draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3, n,
                                kDracoPositionId, in.positions.data());
  if (!in.joints.empty()) {
    add_attribute(mesh, draco::GeometryAttribute::GENERIC, draco::DT_UINT16, 4, n, kDracoJointsId,
                  in.joints.data());
    add_attribute(mesh, draco::GeometryAttribute::GENERIC, draco::DT_FLOAT32, 4, n, kDracoWeightsId,
                  in.weights.data());
  }
  mesh.set_num_points(uint32_t(n));
  mesh.SetNumFaces(in.triangles.size());
  for (size_t f = 0; f < in.triangles.size(); ++f) {
    draco::Mesh::Face face;
    for (int c = 0; c < 3; ++c) {
      if (in.triangles[f][size_t(c)] >= n) throw Internal("Draco primitive: index out of range");
      face[c] = draco::PointIndex(in.triangles[f][size_t(c)]);
    }
    mesh.SetFace(draco::FaceIndex(uint32_t(f)), face);
  }
  draco::ExpertEncoder encoder(mesh);
  encoder.SetEncodingMethod(params.sequential ? draco::MESH_SEQUENTIAL_ENCODING
                                              : draco::MESH_EDGEBREAKER_ENCODING);
  encoder.SetSpeedOptions(0, 0);
  encoder.SetAttributeQuantization(pos, params.position_bits);
  draco::EncoderBuffer out;
  const draco::Status status = encoder.EncodeToBuffer(&out);
  if (!status.ok()) throw Internal("Draco cannot encode a primitive: " + status.error_msg_string());
  DracoPrimitiveResult r;
  r.bytes.assign(out.data(), out.data() + out.size());
  read_back(r.bytes, in, params.sequential, r);
  return r;
}

namespace gltf_detail {
namespace {

draco::DataType draco_type(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
      return draco::DT_INT8;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return draco::DT_UINT8;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
      return draco::DT_INT16;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return draco::DT_UINT16;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return draco::DT_UINT32;
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return draco::DT_FLOAT32;
    default:
      return draco::DT_INVALID;
  }
}

// One compressed primitive as the extension describes it, checked against the model.
struct DracoUse {
  tinygltf::Primitive* p = nullptr;
  std::string at;                 // "mesh M primitive P", for messages
  std::span<const char> payload;  // the extension's buffer view
  int view = -1;
  std::map<std::string, int> ids;    // attribute name -> Draco unique id
  uint64_t faces = 0, vertices = 0;  // what the accessors say
  uint64_t decoded_bytes = 0;        // what the new accessors will hold
};

int int_member(const tinygltf::Value& v, const char* key) {
  if (!v.Has(key) || !v.Get(key).IsInt()) return -1;
  return v.Get(key).GetNumberAsInt();
}

const tinygltf::Accessor& accessor_of(const tinygltf::Model& m, int a, const std::string& what,
                                      std::string_view name) {
  if (a < 0 || size_t(a) >= m.accessors.size())
    fail(name, what + " accessor " + std::to_string(a) + " does not exist");
  return m.accessors[size_t(a)];
}

uint64_t element_bytes(const tinygltf::Accessor& a) {
  const int cs = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
  const int nc = tinygltf::GetNumComponentsInType(uint32_t(a.type));
  return cs > 0 && nc > 0 ? uint64_t(cs) * uint64_t(nc) : 0;
}

DracoUse describe(tinygltf::Model& m, tinygltf::Primitive& p, const std::string& at,
                  std::string_view name) {
  DracoUse u;
  u.p = &p;
  u.at = at;
  const tinygltf::Value& ext = p.extensions.at(kExtension);
  u.view = int_member(ext, "bufferView");
  if (!ext.IsObject() || u.view < 0 || size_t(u.view) >= m.bufferViews.size())
    fail(name, at + ": " + kExtension + " names no existing bufferView");
  const tinygltf::BufferView& bv = m.bufferViews[size_t(u.view)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= m.buffers.size() ||
      bv.byteOffset > m.buffers[size_t(bv.buffer)].data.size() ||
      bv.byteLength > m.buffers[size_t(bv.buffer)].data.size() - bv.byteOffset)
    fail(name, at + ": the Draco buffer view lies beyond its buffer");
  u.payload = {
      reinterpret_cast<const char*>(m.buffers[size_t(bv.buffer)].data.data()) + bv.byteOffset,
      bv.byteLength};
  if (p.mode == TINYGLTF_MODE_TRIANGLE_STRIP)
    throw Unsupported(std::string(name) + ": " + at + ": Draco-compressed TRIANGLE_STRIP");
  if (p.mode != TINYGLTF_MODE_TRIANGLES)
    fail(name, at + ": Draco compression needs mode TRIANGLES, not " + std::to_string(p.mode));
  const tinygltf::Value attrs = ext.Has("attributes") ? ext.Get("attributes") : tinygltf::Value();
  if (!attrs.IsObject() || !attrs.Has("POSITION"))
    fail(name, at + ": " + kExtension + " has no POSITION attribute id");
  for (const std::string& key : attrs.Keys()) {
    const int id = attrs.Get(key).IsInt() ? attrs.Get(key).GetNumberAsInt() : -1;
    if (id < 0)
      fail(name, at + ": Draco attribute id of " + key + " is not a non-negative integer");
    auto it = p.attributes.find(key);
    if (it == p.attributes.end())
      fail(name, at + ": Draco attribute " + key + " is not an attribute of the primitive");
    const tinygltf::Accessor& a = accessor_of(m, it->second, key, name);
    if (a.count > (uint64_t(1) << 32))
      fail(name, at + ": " + key + " accessor count " + std::to_string(a.count) + " is too large");
    u.decoded_bytes += a.count * element_bytes(a);
    u.ids[key] = id;
  }
  u.vertices = accessor_of(m, p.attributes.at("POSITION"), "POSITION", name).count;
  // The container moved the primitive's `indices` into the extension (gltf_container.cpp).
  if (ext.Has("indices"))
    p.indices = ext.Get("indices").IsInt() ? ext.Get("indices").GetNumberAsInt() : -2;
  if (p.indices == -2) fail(name, at + ": indices is not an accessor index");
  const uint64_t corners =
      p.indices >= 0 ? accessor_of(m, p.indices, "indices", name).count : u.vertices;
  if (corners > (uint64_t(1) << 32))
    fail(name, at + ": indices accessor count " + std::to_string(corners) + " is too large");
  if (corners % 3 != 0)
    fail(name, at + ": " + std::to_string(corners) + " indices are not whole triangles");
  u.faces = corners / 3;
  u.decoded_bytes += corners * 4;
  return u;
}

// The payload's own counts against the accessors: before decoding (Draco allocates what its
// header says) and after.
void check_counts(const DracoUse& u, uint64_t faces, uint64_t points, bool exact_points,
                  std::string_view name) {
  if (faces != u.faces)
    fail(name, u.at + ": the Draco data has " + std::to_string(faces) +
                   " triangles, its accessors " + std::to_string(u.faces));
  if (exact_points ? points != u.vertices : points > u.vertices)
    fail(name, u.at + ": the Draco data has " + std::to_string(points) +
                   " vertices, its POSITION accessor " + std::to_string(u.vertices));
}

// Appends accessor `like` with `bytes` as its data (a new buffer view of buffer `b`); returns its
// index.
int add_decoded(tinygltf::Model& m, int b, tinygltf::Accessor like,
                const std::vector<uint8_t>& bytes) {
  std::vector<unsigned char>& data = m.buffers[size_t(b)].data;
  while (data.size() % 4 != 0) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = b;
  view.byteOffset = data.size();
  view.byteLength = bytes.size();
  data.insert(data.end(), bytes.begin(), bytes.end());
  m.bufferViews.push_back(view);
  like.bufferView = int(m.bufferViews.size()) - 1;
  like.byteOffset = 0;
  like.sparse.isSparse = false;
  m.accessors.push_back(like);
  return int(m.accessors.size()) - 1;
}

// The values of attribute `key` (unique id `id`) for every point, in its accessor's layout.
std::vector<uint8_t> attribute_bytes(const draco::Mesh& mesh, const tinygltf::Accessor& a,
                                     const std::string& key, int id, const DracoUse& u,
                                     std::string_view name) {
  const draco::PointAttribute* att = mesh.GetAttributeByUniqueId(uint32_t(id));
  const std::string what = u.at + ": Draco attribute " + key + " (id " + std::to_string(id) + ")";
  if (!att) fail(name, what + " is not in the Draco data");
  if (a.count != mesh.num_points())
    fail(name, what + ": its accessor has " + std::to_string(a.count) + " values, the Draco data " +
                   std::to_string(mesh.num_points()) + " vertices");
  const uint64_t element = element_bytes(a);
  if (att->data_type() != draco_type(a.componentType) ||
      att->num_components() != tinygltf::GetNumComponentsInType(uint32_t(a.type)) ||
      uint64_t(att->byte_stride()) != element)
    fail(name, what + " has " + std::to_string(att->num_components()) +
                   " components of Draco type " + std::to_string(int(att->data_type())) +
                   ", unlike its accessor");
  std::vector<uint8_t> out(mesh.num_points() * element);
  for (uint32_t v = 0; v < mesh.num_points(); ++v) {
    const draco::AttributeValueIndex avi = att->mapped_index(draco::PointIndex(v));
    if (avi.value() >= att->size())
      fail(name, what + " has no value for vertex " + std::to_string(v));
    att->GetValue(avi, out.data() + v * element);
  }
  return out;
}

void expand(tinygltf::Model& m, DracoUse& u, int b, std::string_view name) {
  draco_codec::DracoMeshCounts c;
  try {
    c = draco_codec::read_mesh_counts(u.payload);
  } catch (const InvalidInput& e) {
    fail(name, u.at + ": " + e.what());
  }
  check_counts(u, c.faces, c.vertices, c.encoder_method == 0, name);
  std::unique_ptr<draco::Mesh> mesh;
  try {
    mesh = draco_codec::decode_mesh_checked(u.payload);
  } catch (const InvalidInput& e) {
    fail(name, u.at + ": " + e.what());
  }
  check_counts(u, mesh->num_faces(), mesh->num_points(), true, name);
  tinygltf::Primitive& p = *u.p;
  for (const auto& [key, id] : u.ids) {
    const tinygltf::Accessor a = m.accessors[size_t(p.attributes.at(key))];
    p.attributes[key] = add_decoded(m, b, a, attribute_bytes(*mesh, a, key, id, u, name));
  }
  std::vector<uint8_t> idx(size_t(mesh->num_faces()) * 12);
  for (uint32_t f = 0; f < mesh->num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = mesh->face(draco::FaceIndex(f))[k].value();
      if (v >= mesh->num_points()) fail(name, u.at + ": a Draco triangle names a missing vertex");
      std::memcpy(idx.data() + (size_t(f) * 3 + size_t(k)) * 4, &v, 4);
    }
  tinygltf::Accessor ia;
  if (p.indices >= 0) ia = m.accessors[size_t(p.indices)];
  ia.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  ia.type = TINYGLTF_TYPE_SCALAR;
  ia.count = size_t(mesh->num_faces()) * 3;
  ia.normalized = false;
  p.indices = add_decoded(m, b, ia, idx);
  p.extensions.erase(kExtension);
}

}  // namespace

uint64_t expand_draco_primitives(tinygltf::Model& m, std::string_view name,
                                 const GltfReadParams& params) {
  std::vector<DracoUse> uses;
  std::map<int, uint64_t> payload_bytes;  // per buffer view: shared payloads count once
  uint64_t decoded = 0;
  for (size_t mi = 0; mi < m.meshes.size(); ++mi)
    for (size_t pi = 0; pi < m.meshes[mi].primitives.size(); ++pi) {
      tinygltf::Primitive& p = m.meshes[mi].primitives[pi];
      if (!p.extensions.count(kExtension)) continue;
      uses.push_back(
          describe(m, p, "mesh " + std::to_string(mi) + " primitive " + std::to_string(pi), name));
      payload_bytes[uses.back().view] = uses.back().payload.size();
      decoded += uses.back().decoded_bytes;
    }
  if (uses.empty()) return 0;
  uint64_t payload = 0;
  for (const auto& [view, bytes] : payload_bytes) payload += bytes;
  const uint64_t limit = payload * params.max_bytes_per_draco_byte + (uint64_t(16) << 20);
  if (decoded > limit)
    fail(name, "its Draco data of " + std::to_string(payload) + " bytes claims " +
                   std::to_string(decoded) + " bytes of vertices and indices, more than " +
                   std::to_string(params.max_bytes_per_draco_byte) + " per byte allows");
  m.buffers.emplace_back();
  const int b = int(m.buffers.size()) - 1;
  m.buffers[size_t(b)].data.reserve(decoded + 4 * 8 * uses.size());
  for (DracoUse& u : uses) expand(m, u, b, name);
  return decoded;
}

}  // namespace gltf_detail
}  // namespace stipple
