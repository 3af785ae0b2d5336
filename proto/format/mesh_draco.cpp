#include "format/hierarchy_draco.h"

#include <cmath>
#include <limits>
#include <memory>
#include <new>
#include <string_view>

#include <draco/compression/decode.h>
#include <draco/compression/expert_encode.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>

#include "errors/errors.h"
#include "format/draco_codec.h"

namespace stipple {
namespace {

using namespace draco_codec;

constexpr std::string_view kMeshFormatName = "stipple-mesh";
constexpr int kMeshFormatVersion = 1;

const AttributeSpec kMeshAttributes[1] = {
    {draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3, "position"}};

void precheck_mesh(std::span<const char> bytes) {
  ByteReader r(bytes);
  read_draco_header(r, 1);
  const uint32_t faces = r.varint("face count");
  const uint32_t points = r.varint("vertex count");
  if (faces > r.remaining() / 3) corrupt("truncated Draco data (faces)");
  if (static_cast<uint64_t>(points) > 3ull * faces) corrupt("corrupt Draco mesh (vertex count)");
  if (r.u8("connectivity") != 1) corrupt("unsupported Draco mesh connectivity coding");
  // Raw indices, width chosen by the vertex count (see Draco's MeshSequentialDecoder).
  if (points < 256) {
    r.skip(3ull * faces, "faces");
  } else if (points < (1u << 16)) {
    r.skip(6ull * faces, "faces");
  } else if (points < (1u << 21)) {
    for (uint64_t i = 0; i < 3ull * faces; ++i) r.varint("faces");
  } else {
    r.skip(12ull * faces, "faces");
  }
  read_attribute_header(r, kMeshAttributes);
}

}  // namespace

// ---- mesh.drc ----------------------------------------------------------------------------------

std::vector<char> encode_mesh_drc(const TriangleMesh& m, const DracoParams& p) {
  check_bits("mesh_position_bits", p.mesh_position_bits);
  const size_t nv = m.positions.size();
  const size_t nf = m.triangles.size();
  if (nf == 0) throw Internal("cannot encode mesh.drc: the mesh has no faces");
  if (nf > static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    throw Internal("cannot encode mesh.drc: too many faces");
  }
  // Keep the used vertices in order; drop unused ones (usually none: then indices are unchanged).
  std::vector<uint32_t> remap(nv, UINT32_MAX);
  for (const auto& t : m.triangles) {
    for (uint32_t v : t) {
      if (v >= nv) throw Internal("cannot encode mesh.drc: vertex index out of range");
      remap[v] = 0;
    }
  }
  uint32_t used = 0;
  for (size_t v = 0; v < nv; ++v) {
    if (remap[v] == 0) remap[v] = used++;
  }
  draco::Mesh mesh;
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, 12, 0);
  const int pos = mesh.AddAttribute(ga, /*identity_mapping=*/true, used);
  draco::PointAttribute* att = mesh.attribute(pos);
  att->set_unique_id(0);
  for (size_t v = 0; v < nv; ++v) {
    if (remap[v] == UINT32_MAX) continue;
    const auto& q = m.positions[v];
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) {
      throw Internal("cannot encode mesh.drc: non-finite vertex position");
    }
    att->SetAttributeValue(draco::AttributeValueIndex(remap[v]), q.data());
  }
  mesh.set_num_points(used);
  mesh.SetNumFaces(nf);
  for (size_t f = 0; f < nf; ++f) {
    const auto& t = m.triangles[f];
    draco::Mesh::Face face{draco::PointIndex(remap[t[0]]), draco::PointIndex(remap[t[1]]),
                           draco::PointIndex(remap[t[2]])};
    mesh.SetFace(draco::FaceIndex(static_cast<uint32_t>(f)), face);
  }
  auto md = std::make_unique<draco::GeometryMetadata>();
  md->AddEntryString("format", std::string(kMeshFormatName));
  md->AddEntryInt("version", kMeshFormatVersion);
  md->AddEntryInt("face_count", static_cast<int32_t>(nf));
  mesh.AddMetadata(std::move(md));
  auto am = std::make_unique<draco::AttributeMetadata>();
  am->AddEntryString("name", "position");
  mesh.AddAttributeMetadata(pos, std::move(am));

  draco::ExpertEncoder encoder(mesh);
  // Edgebreaker visits faces in traversal order; the sequential coder keeps face i as face i.
  encoder.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
  encoder.SetSpeedOptions(0, 0);
  if (!p.lossless) encoder.SetAttributeQuantization(pos, p.mesh_position_bits);
  draco::EncoderBuffer out;
  const draco::Status status = encoder.EncodeToBuffer(&out);
  if (!status.ok()) throw Internal("Draco cannot encode mesh.drc: " + status.error_msg_string());
  return to_bytes(out);
}

TriangleMesh decode_mesh_drc(std::span<const char> bytes) {
  precheck_mesh(bytes);
  const std::unique_ptr<draco::Mesh> mesh = decode_mesh_checked(bytes);
  const draco::GeometryMetadata* md = mesh->GetMetadata();
  if (!md) corrupt("Draco file has no metadata (not a mesh.drc)");
  if (need_string(*md, "format") != kMeshFormatName) corrupt("Draco file is not a stipple mesh");
  const int version = need_int(*md, "version");
  if (version < 1 || version > kMeshFormatVersion) {
    corrupt("unsupported mesh format version " + std::to_string(version));
  }
  const draco::PointAttribute* att = mesh->GetAttributeByUniqueId(0);
  if (!att || att->attribute_type() != draco::GeometryAttribute::POSITION ||
      att->data_type() != draco::DT_FLOAT32 || att->num_components() != 3) {
    corrupt("Draco mesh has no float POSITION attribute");
  }
  const uint32_t np = mesh->num_points();
  if (need_int(*md, "face_count") != static_cast<int64_t>(mesh->num_faces())) {
    corrupt("metadata face_count does not match the faces");
  }
  TriangleMesh m;
  m.positions.resize(np);
  for (uint32_t v = 0; v < np; ++v) {
    const draco::AttributeValueIndex avi = att->mapped_index(draco::PointIndex(v));
    if (avi.value() >= att->size()) corrupt("Draco mesh vertex without a position");
    att->GetValue(avi, m.positions[v].data());
    const auto& q = m.positions[v];
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) {
      corrupt("Draco mesh has a non-finite vertex position");
    }
  }
  m.triangles.resize(mesh->num_faces());
  for (uint32_t f = 0; f < mesh->num_faces(); ++f) {
    const auto& face = mesh->face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) {
      if (face[k].value() >= np) corrupt("Draco mesh face index out of range");
      m.triangles[f][k] = face[k].value();
    }
  }
  return m;
}
void write_mesh_drc(const TriangleMesh& m, const std::filesystem::path& path,
                    const DracoParams& p) {
  write_file_atomically(path, encode_mesh_drc(m, p));
}

TriangleMesh read_mesh_drc(const std::filesystem::path& path) {
  const std::vector<char> bytes = read_whole_file(path);
  try {
    return decode_mesh_drc(bytes);
  } catch (const InvalidInput& e) {
    throw InvalidInput(path.string() + ": " + e.what());
  }
}

}  // namespace stipple
