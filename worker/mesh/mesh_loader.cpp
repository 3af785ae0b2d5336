#include "mesh/mesh_loader.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <algorithm>
#include <cerrno>
#include <charconv>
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

namespace stipple {
namespace {

namespace fs = std::filesystem;
using PolyMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

using Format = MeshFormat;  // the one table: proto/format/mesh_formats.h

[[noreturn]] void fail(const fs::path& path, const std::string& problem) {
  throw InvalidInput(path.string() + ": " + problem);
}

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

// What the pre-scan learnt, to compare with what OpenMesh passed on (never used to allocate).
struct Expected {
  int64_t vertices = -1;  // -1: the format does not say (STL)
  int64_t faces = -1;     // face records OpenMesh should hand to the importer
  int64_t skipped = 0;    // faces the reader itself drops (OBJ: fewer than 3 distinct corners)
};

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// Splits `s` into whitespace-separated tokens, at most `max` of them (the rest is ignored).
int tokenize(std::string_view s, std::string_view* out, int max) {
  int n = 0;
  size_t i = 0;
  while (n < max) {
    while (i < s.size() && is_space(s[i])) ++i;
    if (i >= s.size()) break;
    size_t j = i;
    while (j < s.size() && !is_space(s[j])) ++j;
    out[n++] = s.substr(i, j - i);
    i = j;
  }
  return n;
}

// Next line of `d` from `pos` (without the line break); advances `pos` past the break.
std::string_view next_line(std::string_view d, size_t& pos) {
  size_t start = pos;
  const void* nl = std::memchr(d.data() + start, '\n', d.size() - start);
  size_t end = nl ? size_t(static_cast<const char*>(nl) - d.data()) : d.size();
  pos = nl ? end + 1 : d.size();
  if (end > start && d[end - 1] == '\r') --end;
  return d.substr(start, end - start);
}

bool parse_u64(std::string_view s, uint64_t& out) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

// A coordinate OpenMesh will store as a finite float.
bool finite_float_token(std::string_view s) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(v) &&
         std::fabs(v) <= double(std::numeric_limits<float>::max());
}

// `count` records of at least `per` bytes each must fit in `remaining`; consumes them.
void require_bytes(const fs::path& path, uint64_t count, uint64_t per, uint64_t& remaining,
                   std::string_view what) {
  if (per == 0 || count == 0) return;
  if (count > remaining / per)
    fail(path, "declares " + std::to_string(count) + " " + std::string(what) + " but only " +
                   std::to_string(remaining) + " bytes of data follow the header");
  remaining -= count * per;
}

// ASCII PLY and OFF bodies hold numbers only; OpenMesh's stream parsing goes astray on "nan" or
// "inf" (later values shift into the wrong fields), so refuse any other token up front.
void check_ascii_numbers(const fs::path& path, std::string_view d, size_t pos, int64_t line_no,
                         bool comments) {
  while (pos < d.size()) {
    std::string_view line = next_line(d, pos);
    ++line_no;
    if (comments) line = line.substr(0, std::min(line.size(), line.find('#')));
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_space(line[i])) ++i;
      if (i >= line.size()) break;
      size_t j = i;
      while (j < line.size() && !is_space(line[j])) ++j;
      if (!finite_float_token(line.substr(i, j - i)))
        fail(path, "line " + std::to_string(line_no) + ": '" +
                       std::string(line.substr(i, std::min<size_t>(j - i, 20))) +
                       "' is not a finite number");
      i = j;
    }
  }
}

// OBJ: count vertex and face lines and check every vertex coordinate is a finite number (OpenMesh
// skips a vertex it cannot parse, which would silently renumber every later vertex).
Expected prescan_obj(const fs::path& path, std::string_view d) {
  Expected e{0, 0};
  size_t pos = 0;
  int64_t line_no = 0;
  std::string_view tok[4];
  std::vector<int64_t> corners;  // reused: no allocation per face
  while (pos < d.size()) {
    std::string_view line = next_line(d, pos);
    ++line_no;
    size_t i = 0;
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i + 1 >= line.size() || (line[i + 1] != ' ' && line[i + 1] != '\t')) continue;
    if (line[i] == 'v') {
      ++e.vertices;
      int n = tokenize(line.substr(i + 1), tok, 3);
      if (n < 3 || !finite_float_token(tok[0]) || !finite_float_token(tok[1]) ||
          !finite_float_token(tok[2]))
        fail(path, "line " + std::to_string(line_no) +
                       ": vertex has a missing, malformed or non-finite coordinate");
    } else if (line[i] == 'f') {
      // OpenMesh's reader removes repeated corners and passes on faces with three or more left;
      // the others count as degenerate. Corners are "v", "v/t", "v//n" or "v/t/n", v < 0 relative.
      corners.clear();
      std::string_view rest = line.substr(i + 1);
      size_t j = 0;
      while (j < rest.size()) {
        while (j < rest.size() && is_space(rest[j])) ++j;
        if (j >= rest.size()) break;
        size_t k = j;
        while (k < rest.size() && !is_space(rest[k])) ++k;
        // The vertex index before any '/'; an unreadable one counts as distinct from all others
        // (OpenMesh then reports the face, and so do we).
        int64_t v = 0;
        const bool ok = std::from_chars(rest.data() + j, rest.data() + k, v).ec == std::errc();
        if (!ok) v = std::numeric_limits<int64_t>::min() + int64_t(corners.size());
        corners.push_back(ok && v < 0 ? e.vertices + 1 + v : v);
        j = k;
      }
      std::sort(corners.begin(), corners.end());
      const size_t distinct = size_t(std::unique(corners.begin(), corners.end()) - corners.begin());
      if (distinct >= 3) {
        ++e.faces;
      } else {
        ++e.skipped;
      }
    }
  }
  return e;
}

int ply_type_size(std::string_view t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

// PLY: parse the header and check every element's declared count against the bytes that follow.
Expected prescan_ply(const fs::path& path, std::string_view d) {
  size_t pos = 0;
  int64_t line_no = 1;
  if (next_line(d, pos) != "ply") fail(path, "is not a PLY file (no 'ply' magic line)");
  struct Element {
    std::string name;
    uint64_t count = 0;
    uint64_t min_binary = 0;  // smallest record in a binary file
    uint64_t min_ascii = 0;   // smallest record in an ascii file ("0 " per value)
  };
  std::vector<Element> elements;
  bool binary = false, have_format = false, ended = false;
  std::string_view tok[6];
  constexpr size_t kMaxHeader = size_t(1) << 20;
  while (pos < d.size() && pos < kMaxHeader) {
    std::string_view line = next_line(d, pos);
    ++line_no;
    int n = tokenize(line, tok, 6);
    if (n == 0) continue;
    if (tok[0] == "end_header") {
      ended = true;
      break;
    }
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "format" && n >= 2) {
      if (tok[1] == "ascii") {
        binary = false;
      } else if (tok[1] == "binary_little_endian" || tok[1] == "binary_big_endian") {
        binary = true;
      } else {
        fail(path, "has an unknown PLY format '" + std::string(tok[1]) + "'");
      }
      have_format = true;
    } else if (tok[0] == "element" && n >= 3) {
      Element el;
      el.name = std::string(tok[1]);
      if (!parse_u64(tok[2], el.count))
        fail(path, "has a malformed element count '" + std::string(tok[2]) + "'");
      elements.push_back(std::move(el));
    } else if (tok[0] == "property" && n >= 3 && !elements.empty()) {
      Element& el = elements.back();
      if (tok[1] == "list") {
        if (n < 5) fail(path, "has a malformed list property in its header");
        int cs = ply_type_size(tok[2]), is = ply_type_size(tok[3]);
        if (cs == 0 || is == 0) fail(path, "has an unknown property type in its header");
        // A face needs three corners; other lists may be empty.
        bool corners =
            el.name == "face" && (tok[4] == "vertex_indices" || tok[4] == "vertex_index");
        el.min_binary += uint64_t(cs) + (corners ? 3 * uint64_t(is) : 0);
        el.min_ascii += corners ? 8 : 2;
      } else {
        int s = ply_type_size(tok[1]);
        if (s == 0) fail(path, "has an unknown property type '" + std::string(tok[1]) + "'");
        el.min_binary += uint64_t(s);
        el.min_ascii += 2;
      }
    } else {
      fail(path, "has a malformed PLY header line '" + std::string(line.substr(0, 60)) + "'");
    }
  }
  if (!ended) fail(path, "has no end_header line");
  if (!have_format) fail(path, "has no format line in its PLY header");
  // The last ascii value needs no separator after it.
  uint64_t remaining = uint64_t(d.size() - pos) + (binary ? 0 : 1);
  Expected e;
  for (const Element& el : elements) {
    require_bytes(path, el.count, binary ? el.min_binary : el.min_ascii, remaining,
                  el.name + " elements");
    if (el.name == "vertex") e.vertices = int64_t(el.count);
    if (el.name == "face") e.faces = int64_t(el.count);
  }
  if (e.vertices < 0) fail(path, "has no vertex element");
  if (e.faces < 0) fail(path, "has no face element");
  if (!binary) check_ascii_numbers(path, d, pos, line_no, false);
  return e;
}

// OFF: check the declared vertex and face counts against the bytes that follow the counts.
Expected prescan_off(const fs::path& path, std::string_view d) {
  size_t pos = 0;
  std::string_view tok[4];
  // Header keyword: [ST][C][N][4][n]OFF, optionally followed by BINARY on the same line.
  std::string_view line;
  int n = 0;
  int64_t line_no = 0;
  while (pos < d.size()) {
    line = next_line(d, pos);
    ++line_no;
    n = tokenize(line, tok, 4);
    if (n > 0 && tok[0][0] != '#') break;
    n = 0;
  }
  if (n == 0 || tok[0].size() < 3 || tok[0].substr(tok[0].size() - 3) != "OFF")
    fail(path, "is not an OFF file (no OFF header)");
  const bool binary = n >= 2 && tok[1] == "BINARY";
  uint64_t counts[2] = {0, 0};
  if (binary) {
    if (d.size() - pos < 12) fail(path, "ends inside its OFF header");
    for (int k = 0; k < 2; ++k) {
      const auto* b = reinterpret_cast<const unsigned char*>(d.data() + pos + 4 * k);
      counts[k] = (uint64_t(b[0]) << 24) | (uint64_t(b[1]) << 16) | (uint64_t(b[2]) << 8) | b[3];
    }
    pos += 12;
  } else {
    // The counts may follow the keyword on its line or come on the next non-comment line.
    std::string_view nums[3];
    int have = 0;
    for (int k = 1; k < n && have < 3; ++k) nums[have++] = tok[k];
    while (have < 2 && pos < d.size()) {
      line = next_line(d, pos);
      ++line_no;
      int m = tokenize(line, tok, 3);
      if (m == 0 || tok[0][0] == '#') continue;
      for (int k = 0; k < m && have < 3; ++k) nums[have++] = tok[k];
    }
    if (have < 2 || !parse_u64(nums[0], counts[0]) || !parse_u64(nums[1], counts[1]))
      fail(path, "has malformed vertex/face counts in its OFF header");
  }
  uint64_t remaining = uint64_t(d.size() - pos) + (binary ? 0 : 1);
  // Smallest records: three coordinates ("0 0 0\n" or 12 bytes), a triangle ("3 0 1 2\n", 16
  // bytes).
  require_bytes(path, counts[0], binary ? 12 : 6, remaining, "vertices");
  require_bytes(path, counts[1], binary ? 16 : 8, remaining, "faces");
  if (!binary) check_ascii_numbers(path, d, pos, line_no, true);
  return {int64_t(counts[0]), int64_t(counts[1])};
}

// STL: binary when the size is exactly 84 + 50 n (even if the header starts with "solid"),
// otherwise ascii, which must start with "solid".
Expected prescan_stl(const fs::path& path, std::string_view d, bool& binary) {
  Expected e;
  if (d.size() >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, d.data() + 80, 4);
    if (binary_stl_size(n) == d.size()) {
      binary = true;
      e.faces = n;
      // OpenMesh merges STL corners in an ordered map, which a NaN would break: check first.
      for (uint64_t t = 0; t < n; ++t) {
        float v[9];
        std::memcpy(v, d.data() + 84 + 50 * t + 12, sizeof v);
        for (float x : v)
          if (!std::isfinite(x))
            fail(path, "triangle " + std::to_string(t + 1) + " has a non-finite coordinate");
      }
      return e;
    }
  }
  size_t i = 0;
  while (i < d.size() && is_space(d[i])) ++i;
  if (d.substr(i, 5) != "solid" && d.size() >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, d.data() + 80, 4);
    fail(path, "binary STL declares " + std::to_string(n) + " triangles, which need " +
                   std::to_string(binary_stl_size(n)) + " bytes, but the file has " +
                   std::to_string(d.size()));
  }
  if (d.substr(i, 5) != "solid")
    fail(path,
         "is neither a binary STL (its size is not 84 + 50 x its triangle count) nor an ASCII STL "
         "(it does not start with 'solid')");
  binary = false;
  e.faces = 0;
  size_t pos = 0;
  int64_t line_no = 0;
  std::string_view tok[4];
  while (pos < d.size()) {
    std::string_view line = next_line(d, pos);
    ++line_no;
    int n = tokenize(line, tok, 4);
    if (n == 0) continue;
    if (tok[0] == "facet") {
      ++e.faces;
    } else if (tok[0] == "vertex") {
      if (n < 4 || !finite_float_token(tok[1]) || !finite_float_token(tok[2]) ||
          !finite_float_token(tok[3]))
        fail(path, "line " + std::to_string(line_no) +
                       ": vertex has a missing, malformed or non-finite coordinate");
    }
  }
  return e;
}

// Receives what OpenMesh's reader parses: fan-triangulates polygons, drops zero-area triangles,
// and counts the triangles OpenMesh's add_face rejects (ImporterT then re-adds them on their own
// copies of the corners, so none is lost). Records the triangles in file order as it goes, so the
// result needs no walk over the halfedge structure.
class Importer final : public OpenMesh::IO::ImporterT<PolyMesh> {
 public:
  explicit Importer(PolyMesh& mesh) : ImporterT(mesh), mesh_(mesh), tri_(3) {}

  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3f& p) override {
    ++file_vertices;
    return ImporterT::add_vertex(p);
  }
  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3d& p) override {
    ++file_vertices;
    return ImporterT::add_vertex(p);
  }
  OpenMesh::VertexHandle add_vertex() override {
    ++file_vertices;
    return ImporterT::add_vertex();
  }

  OpenMesh::FaceHandle add_face(const VHandles& corners) override {
    ++faces_seen;
    const size_t n = corners.size();
    if (n < 3) {
      ++degenerate_dropped;
      return OpenMesh::FaceHandle();
    }
    for (const auto& v : corners)
      if (!v.is_valid() || int64_t(v.idx()) >= file_vertices) {
        if (error.empty())
          error = "face " + std::to_string(faces_seen) + " refers to a vertex that does not exist";
        return OpenMesh::FaceHandle();
      }
    if (n > 3) ++polygons_triangulated;
    OpenMesh::FaceHandle last;
    for (size_t k = 1; k + 1 < n; ++k) {
      tri_[0] = corners[0];
      tri_[1] = corners[k];
      tri_[2] = corners[k + 1];
      if (degenerate()) {
        ++degenerate_dropped;
        continue;
      }
      const size_t before = mesh_.n_vertices();
      OpenMesh::FaceHandle fh = ImporterT::add_face(tri_);
      if (!fh.is_valid()) {
        if (error.empty()) error = "face " + std::to_string(faces_seen) + " could not be added";
        continue;
      }
      if (mesh_.n_vertices() == before) {
        triangles.push_back(
            {uint32_t(tri_[0].idx()), uint32_t(tri_[1].idx()), uint32_t(tri_[2].idx())});
      } else {
        // ImporterT copied the three corners, in order, to the end of the vertex array.
        ++faces_repaired;
        vertices_duplicated += int64_t(mesh_.n_vertices() - before);
        triangles.push_back({uint32_t(before), uint32_t(before + 1), uint32_t(before + 2)});
      }
      last = fh;
    }
    return last;
  }

  // The triangles are not the file's polygons, so per-corner texture coordinates do not apply
  // (and ImporterT would walk an invalid face handle for a dropped polygon).
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec3f>&) override {}

  int64_t file_vertices = 0, faces_seen = 0, polygons_triangulated = 0, faces_repaired = 0,
          vertices_duplicated = 0, degenerate_dropped = 0;
  std::vector<std::array<uint32_t, 3>> triangles;
  std::string error;  // first problem met while OpenMesh parsed (exceptions must not cross it)

 private:
  // Zero area up to rounding: twice the area is below 1e-12 x the squared longest edge (a sliver
  // far thinner than float precision can express), or a corner repeats.
  bool degenerate() const {
    if (tri_[0] == tri_[1] || tri_[1] == tri_[2] || tri_[0] == tri_[2]) return true;
    const auto& a = mesh_.point(tri_[0]);
    const auto& b = mesh_.point(tri_[1]);
    const auto& c = mesh_.point(tri_[2]);
    double e1[3], e2[3], e3[3];
    for (int i = 0; i < 3; ++i) {
      e1[i] = double(b[i]) - a[i];
      e2[i] = double(c[i]) - a[i];
      e3[i] = double(c[i]) - b[i];
    }
    double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
           cz = e1[0] * e2[1] - e1[1] * e2[0];
    double c2 = cx * cx + cy * cy + cz * cz;
    auto sq = [](const double* e) { return e[0] * e[0] + e[1] * e[1] + e[2] * e[2]; };
    double l2 = std::max({sq(e1), sq(e2), sq(e3)});
    return !(c2 > 1e-24 * l2 * l2);
  }

  PolyMesh& mesh_;
  VHandles tri_;  // reused for every triangle: no allocation per face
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

}  // namespace

LoadResult load_mesh(const fs::path& path, const LoadParams& params) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  std::optional<MeshFormat> named;
  if (ext.size() > 1 && ext[0] == '.') named = mesh_format_named(std::string_view(ext).substr(1));
  if (!named) {
    throw Unsupported(path.string() + ": unsupported mesh format '" + ext + "' (expected " +
                      std::string(kMeshFormatNames) + ")");
  }
  const Format format = *named;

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

  Expected expected;
  bool stl_binary = false;
  {
    MappedFile file(path, size_t(size));
    switch (format) {
      case Format::Obj:
        expected = prescan_obj(path, file.view());
        break;
      case Format::Off:
        expected = prescan_off(path, file.view());
        break;
      case Format::Ply:
        expected = prescan_ply(path, file.view());
        break;
      case Format::Stl:
        expected = prescan_stl(path, file.view(), stl_binary);
        break;
    }
  }
  if (expected.faces + expected.skipped == 0) fail(path, "has no faces");

  PolyMesh poly;
  Importer importer(poly);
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
  if (expected.vertices >= 0 && importer.file_vertices != expected.vertices)
    fail(path, "holds " + std::to_string(importer.file_vertices) + " readable vertices of " +
                   std::to_string(expected.vertices) + " declared");
  if (importer.faces_seen != expected.faces)
    fail(path, "holds " + std::to_string(importer.faces_seen) + " readable faces of " +
                   std::to_string(expected.faces) + " declared");
  if (int64_t(importer.triangles.size()) != int64_t(poly.n_faces()))
    throw Internal(path.string() + ": triangle bookkeeping lost a face");

  // Every coordinate finite; the box of the file's vertices not a point or a line.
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
  s.degenerate_dropped = importer.degenerate_dropped + expected.skipped;

  // Keep the vertices the triangles use, in their order.
  constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> remap(nv, kUnused);
  for (const auto& t : importer.triangles)
    for (uint32_t v : t) remap[v] = 0;
  TriangleMesh& m = result.mesh;
  uint32_t used = 0;
  for (size_t v = 0; v < nv; ++v)
    if (remap[v] != kUnused) remap[v] = used++;
  m.positions.resize(used);
  for (size_t v = 0; v < nv; ++v)
    if (remap[v] != kUnused) m.positions[remap[v]] = {pts[v][0], pts[v][1], pts[v][2]};
  m.triangles = std::move(importer.triangles);
  for (auto& t : m.triangles)
    for (auto& v : t) v = remap[v];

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
  return result;
}

}  // namespace stipple
