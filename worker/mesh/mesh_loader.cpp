#include "mesh/mesh_loader.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "errors/errors.h"
#include "format/mesh_formats.h"
#include "mesh/mesh_importer.h"
#include "mesh/mesh_prescan.h"
#include "mesh/obj_appearance.h"
#include "mesh/ply_mesh_reader.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;
using mesh_input::Expected;
using mesh_input::fail;

using Format = MeshFormat;  // the one table: proto/format/mesh_formats.h

// Read-only view of the whole file, for the pre-scan (OpenMesh reads the file again itself; the
// second read comes from the page cache).
class MappedFile {
 public:
  MappedFile(const fs::path& path, size_t size) : size_(size) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) fail(path, std::string("cannot be opened: ") + std::strerror(errno));
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd_, 0);
    if (p == MAP_FAILED) {
      int err = errno;
      ::close(fd_);
      fail(path, std::string("cannot be read: ") + std::strerror(err));
    }
    ::madvise(p, size_, MADV_SEQUENTIAL);
    data_ = static_cast<const char*>(p);
  }
  ~MappedFile() {
    ::munmap(const_cast<char*>(data_), size_);
    ::close(fd_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view view() const { return {data_, size_}; }

 private:
  int fd_ = -1;
  const char* data_ = nullptr;
  size_t size_ = 0;
};

std::mutex& openmesh_mutex() {
  static std::mutex m;
  return m;
}

const char* format_name(Format f) {
  switch (f) {
    case Format::Obj:
      return "OBJ";
    case Format::Off:
      return "OFF";
    case Format::Ply:
      return "PLY";
    case Format::Stl:
      return "STL";
  }
  return "?";
}

Format format_of(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  std::optional<MeshFormat> named;
  if (ext.size() > 1 && ext[0] == '.') named = mesh_format_named(std::string_view(ext).substr(1));
  if (!named) {
    throw Unsupported(path.string() + ": unsupported mesh format '" + ext + "' (expected " +
                      std::string(kMeshFormatNames) + ")");
  }
  return *named;
}

// The file's size, once it is known to be a readable, non-empty regular file within the limit.
uint64_t checked_size(const fs::path& path, const LoadParams& params) {
  std::error_code ec;
  auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) fail(path, "does not exist");
  if (!fs::is_regular_file(status)) fail(path, "is not a regular file");
  uint64_t size = fs::file_size(path, ec);
  if (ec) fail(path, "cannot be read: " + ec.message());
  if (size == 0) fail(path, "is empty");
  if (size > params.max_file_bytes)
    fail(path, "is " + std::to_string(size) + " bytes, more than the limit of " +
                   std::to_string(params.max_file_bytes));
  return size;
}

// OBJ, OFF, STL: the prescan, then OpenMesh's reader into `importer`; what the prescan expects.
Expected read_with_openmesh(const fs::path& path, Format format, std::string_view data,
                            MeshImporter& importer) {
  Expected expected;
  bool stl_binary = false;
  if (format == Format::Obj) expected = mesh_input::prescan_obj(path, data);
  if (format == Format::Off) expected = mesh_input::prescan_off(path, data);
  if (format == Format::Stl) expected = mesh_input::prescan_stl(path, data, stl_binary);
  if (expected.faces + expected.skipped == 0) fail(path, "has no faces");
  bool ok = false;
  {
    // OpenMesh's readers are singletons with per-read state, and its log streams are global.
    std::lock_guard<std::mutex> lock(openmesh_mutex());
    static std::once_flag quiet;
    std::call_once(quiet, [] {
      omerr().disable();
      omlog().disable();
      omout().disable();
    });
    OpenMesh::IO::Options opt;
    if (format == Format::Stl && stl_binary) opt += OpenMesh::IO::Options::Binary;
    ok = OpenMesh::IO::IOManager().read(path.string(), importer, opt);
  }
  if (!importer.error.empty()) fail(path, importer.error);
  if (!ok) fail(path, std::string("could not be parsed as ") + format_name(format));
  return expected;
}

// Every coordinate finite; the box of the file's vertices not a point or a line.
void check_vertices(const fs::path& path, const LoaderPolyMesh& poly) {
  const size_t nv = poly.n_vertices();
  const OpenMesh::Vec3f* pts = poly.points();
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (size_t v = 0; v < nv; ++v) {
    const OpenMesh::Vec3f& p = pts[v];
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(p[i]))
        fail(path, "vertex " + std::to_string(v + 1) + " has a non-finite coordinate");
      lo[i] = v == 0 ? p[i] : std::min(lo[i], p[i]);
      hi[i] = v == 0 ? p[i] : std::max(hi[i], p[i]);
    }
  }
  int flat = 0;
  for (int i = 0; i < 3; ++i) flat += hi[i] == lo[i] ? 1 : 0;
  if (flat == 3) fail(path, "has a degenerate bounding box (all vertices coincide)");
  if (flat == 2) fail(path, "has a degenerate bounding box (all vertices lie on a line)");
}

// Keeps the vertices the triangles use, in their order.
void compact(const LoaderPolyMesh& poly, std::vector<std::array<uint32_t, 3>>&& triangles,
             TriangleMesh& m) {
  const size_t nv = poly.n_vertices();
  const OpenMesh::Vec3f* pts = poly.points();
  constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> remap(nv, kUnused);
  for (const auto& t : triangles)
    for (uint32_t v : t) remap[v] = 0;
  uint32_t used = 0;
  for (size_t v = 0; v < nv; ++v)
    if (remap[v] != kUnused) remap[v] = used++;
  m.positions.resize(used);
  for (size_t v = 0; v < nv; ++v)
    if (remap[v] != kUnused) m.positions[remap[v]] = {pts[v][0], pts[v][1], pts[v][2]};
  m.triangles = std::move(triangles);
  for (auto& t : m.triangles)
    for (auto& v : t) v = remap[v];
}

void measure(const TriangleMesh& m, LoadStats& s) {
  s.triangles = int64_t(m.triangles.size());
  s.bbox_min = m.positions[0];
  s.bbox_max = m.positions[0];
  for (const auto& p : m.positions)
    for (int i = 0; i < 3; ++i) {
      s.bbox_min[i] = std::min(s.bbox_min[i], p[i]);
      s.bbox_max[i] = std::max(s.bbox_max[i], p[i]);
    }
  double area = 0;
  for (const auto& t : m.triangles) {
    const auto& a = m.positions[t[0]];
    const auto& b = m.positions[t[1]];
    const auto& c = m.positions[t[2]];
    double ux = double(b[0]) - a[0], uy = double(b[1]) - a[1], uz = double(b[2]) - a[2];
    double vx = double(c[0]) - a[0], vy = double(c[1]) - a[1], vz = double(c[2]) - a[2];
    double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    area += 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
  }
  s.surface_area = area;
}

bool is_zip(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".zip";
}

}  // namespace

LoadResult load_mesh(const fs::path& path, const LoadParams& params) {
  if (is_zip(path)) {
    checked_size(path, params);
    std::optional<LoadResult> r;
    mesh_input::with_extracted_model(path, params.archive,
                                     [&](const fs::path& mesh) { r = load_mesh(mesh, params); });
    return std::move(*r);
  }
  const Format format = format_of(path);
  const uint64_t size = checked_size(path, params);

  LoaderPolyMesh poly;
  MeshImporter importer(poly);
  Expected expected;
  mesh_input::ObjAppearance appearance;
  {
    MappedFile file(path, size_t(size));
    if (format == Format::Obj && params.read_colour) {
      mesh_input::ObjAppearanceParams ap;
      ap.texture = params.texture;
      ap.max_total_pixels = params.max_texture_pixels;
      appearance = mesh_input::read_obj_appearance(path, file.view(), ap);
      importer.record_sources = appearance.present;
    }
    if (format == Format::Ply) {
      const mesh_input::PlyMeshCounts c = mesh_input::read_ply_mesh(path, file.view(), importer);
      if (c.faces == 0) fail(path, "has no faces");
      if (!importer.error.empty()) fail(path, importer.error);
      expected = {c.vertices, c.faces, 0};
    } else {
      expected = read_with_openmesh(path, format, file.view(), importer);
    }
  }
  if (expected.vertices >= 0 && importer.file_vertices != expected.vertices)
    fail(path, "holds " + std::to_string(importer.file_vertices) + " readable vertices of " +
                   std::to_string(expected.vertices) + " declared");
  if (importer.faces_seen != expected.faces)
    fail(path, "holds " + std::to_string(importer.faces_seen) + " readable faces of " +
                   std::to_string(expected.faces) + " declared");
  if (int64_t(importer.triangles.size()) != int64_t(poly.n_faces()))
    throw Internal(path.string() + ": triangle bookkeeping lost a face");
  check_vertices(path, poly);
  if (importer.triangles.empty())
    fail(path, "has no face with non-zero area (" +
                   std::to_string(importer.degenerate_dropped + expected.skipped) +
                   " degenerate dropped)");

  LoadResult result;
  LoadStats& s = result.stats;
  s.vertices = importer.file_vertices;
  s.faces_read = importer.faces_seen + expected.skipped;
  s.polygons_triangulated = importer.polygons_triangulated;
  s.faces_repaired = importer.faces_repaired;
  s.vertices_duplicated = importer.vertices_duplicated;
  s.vertices_split = importer.vertices_split;
  s.degenerate_dropped = importer.degenerate_dropped + expected.skipped;
  compact(poly, std::move(importer.triangles), result.mesh);
  measure(result.mesh, s);
  if (params.read_colour && importer.record_sources) {
    if (format == Format::Ply) appearance.vertex_rgb = std::move(importer.vertex_rgb);
    result.colour = mesh_input::obj_surface_colour(std::move(appearance), importer.source_face,
                                                   importer.source_vertex);
  }
  return result;
}

}  // namespace stipple
