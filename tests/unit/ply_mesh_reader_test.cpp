// The PLY mesh reader (worker/mesh/ply_mesh_reader.*) through load_mesh: triangle strips and the
// face element variants scanners wrote, validated like the rest.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "format/ply_header.h"
#include "mesh/mesh_loader.h"
#include "mesh_test_util.h"

namespace stipple {
namespace {

using test::contains;
using test::invalid_message;
using PlyMeshReader = test::MeshFileTest;

// A PLY file written value by value in any of the three encodings.
class PlyWriter {
 public:
  explicit PlyWriter(PlyEncoding enc) : enc_(enc) {}

  void header(const std::string& lines) {
    const char* f = enc_ == PlyEncoding::Ascii                ? "ascii"
                    : enc_ == PlyEncoding::BinaryLittleEndian ? "binary_little_endian"
                                                              : "binary_big_endian";
    head_ = std::string("ply\nformat ") + f + " 1.0\n" + lines + "end_header\n";
  }
  void value(PlyType t, double v) {
    if (enc_ == PlyEncoding::Ascii) {
      body_ += (t == PlyType::Float32 || t == PlyType::Float64) ? std::to_string(v)
                                                                : std::to_string(int64_t(v));
      body_ += ' ';
      return;
    }
    unsigned char b[8];
    const size_t n = ply_type_size(t);
    switch (t) {
      case PlyType::Int8: store(b, int8_t(v)); break;
      case PlyType::Uint8: store(b, uint8_t(v)); break;
      case PlyType::Int16: store(b, int16_t(v)); break;
      case PlyType::Uint16: store(b, uint16_t(v)); break;
      case PlyType::Int32: store(b, int32_t(v)); break;
      case PlyType::Uint32: store(b, uint32_t(v)); break;
      case PlyType::Float32: store(b, float(v)); break;
      case PlyType::Float64: store(b, v); break;
    }
    if (enc_ == PlyEncoding::BinaryBigEndian)
      for (size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    body_.append(reinterpret_cast<const char*>(b), n);
  }
  void end_record() {
    if (enc_ == PlyEncoding::Ascii) body_ += '\n';
  }
  std::string bytes() const { return head_ + body_; }

 private:
  template <typename T>
  static void store(unsigned char* b, T v) {
    std::memcpy(b, &v, sizeof v);
  }
  PlyEncoding enc_;
  std::string head_, body_;
};

constexpr PlyEncoding kEncodings[] = {PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian,
                                      PlyEncoding::BinaryBigEndian};

// A grid of (cols + 1) x (rows + 1) vertices in the plane z = 0; vertex (i, j) is
// i * (cols + 1) + j.
constexpr int kRows = 3, kCols = 4;
int vid(int i, int j) { return i * (kCols + 1) + j; }

void write_vertices(PlyWriter& w) {
  for (int i = 0; i <= kRows; ++i)
    for (int j = 0; j <= kCols; ++j) {
      w.value(PlyType::Float32, j);
      w.value(PlyType::Float32, i);
      w.value(PlyType::Float32, 0);
      w.end_record();
    }
}

const std::string kVertexHeader = "element vertex " + std::to_string((kRows + 1) * (kCols + 1)) +
                                  "\nproperty float x\nproperty float y\nproperty float z\n";

// The grid's triangles written out one by one: row by row, per quad (a, b, c) = (top j, bottom j,
// top j+1) and (top j+1, bottom j, bottom j+1), where bottom is row i and top row i + 1.
std::vector<std::array<int, 3>> grid_triangles() {
  std::vector<std::array<int, 3>> t;
  for (int i = 0; i < kRows; ++i)
    for (int j = 0; j < kCols; ++j) {
      t.push_back({vid(i + 1, j), vid(i, j), vid(i + 1, j + 1)});
      t.push_back({vid(i + 1, j + 1), vid(i, j), vid(i, j + 1)});
    }
  return t;
}

std::string triangle_list_ply(PlyEncoding enc) {
  const auto tris = grid_triangles();
  PlyWriter w(enc);
  w.header(kVertexHeader + "element face " + std::to_string(tris.size()) +
           "\nproperty list uchar int vertex_indices\n");
  write_vertices(w);
  for (const auto& t : tris) {
    w.value(PlyType::Uint8, 3);
    for (int v : t) w.value(PlyType::Int32, v);
    w.end_record();
  }
  return w.bytes();
}

// The same surface as strips, one per row (top j, bottom j, top j+1, bottom j+1, ...): rows 0 and
// 1 in one record joined by a -1 restart, row 2 in a second record after two joiner corners.
std::string tristrip_ply(PlyEncoding enc) {
  auto row = [](int i, std::vector<int>& s) {
    for (int j = 0; j <= kCols; ++j) {
      s.push_back(vid(i + 1, j));
      s.push_back(vid(i, j));
    }
  };
  std::vector<int> first, second;
  row(0, first);
  first.push_back(-1);
  row(1, first);
  // Joined the other common way: repeat a corner, so the joining triangles have no area.
  second = {vid(2, 0), vid(2, 0)};
  row(2, second);
  PlyWriter w(enc);
  w.header(kVertexHeader + "element tristrips 2\nproperty list int int vertex_indices\n");
  write_vertices(w);
  for (const auto* s : {&first, &second}) {
    w.value(PlyType::Int32, double(s->size()));
    for (int v : *s) w.value(PlyType::Int32, v);
    w.end_record();
  }
  return w.bytes();
}

TEST_F(PlyMeshReader, LoadsTristripsToTheTrianglesOfTheirTriangleListTwin) {
  for (PlyEncoding enc : kEncodings) {
    SCOPED_TRACE(int(enc));
    const LoadResult list = load_mesh(write("list.ply", triangle_list_ply(enc)));
    const LoadResult strips = load_mesh(write("strips.ply", tristrip_ply(enc)));
    ASSERT_EQ(list.stats.triangles, 2 * kRows * kCols);
    EXPECT_EQ(strips.mesh.triangles, list.mesh.triangles);
    EXPECT_EQ(strips.mesh.positions, list.mesh.positions);
    EXPECT_EQ(strips.stats.faces_read, 2 * kRows * kCols);  // the joiners are not faces
    EXPECT_EQ(strips.stats.degenerate_dropped, 0);
    EXPECT_NEAR(strips.stats.surface_area, kRows * kCols, 1e-9);
  }
}

// Face elements as scanners wrote them: `vertex_index`, any integer count and index types, other
// properties around the list, extra vertex properties (a list among them).
TEST_F(PlyMeshReader, LoadsFaceElementVariantsToTheSameTriangles) {
  const auto tris = grid_triangles();
  struct Variant {
    const char* name;
    PlyType count, index;
  } variants[] = {{"vertex_indices", PlyType::Uint8, PlyType::Uint32},
                  {"vertex_index", PlyType::Int32, PlyType::Int32},
                  {"vertex_index", PlyType::Uint32, PlyType::Uint32},
                  {"vertex_indices", PlyType::Uint16, PlyType::Int16}};
  const LoadResult want = load_mesh(write("want.ply", triangle_list_ply(PlyEncoding::Ascii)));
  const char* types[] = {"char", "uchar", "short", "ushort", "int", "uint", "float", "double"};
  for (PlyEncoding enc : kEncodings)
    for (const Variant& v : variants) {
      SCOPED_TRACE(std::string(v.name) + " " + std::to_string(int(enc)));
      PlyWriter w(enc);
      w.header("element vertex 20\nproperty double x\nproperty float nx\nproperty float y\n"
               "property list uchar float texcoord\nproperty float z\n"
               "element face " + std::to_string(tris.size()) + "\nproperty uchar red\n"
               "property list " + types[int(v.count)] + " " + types[int(v.index)] + " " +
               v.name + "\nproperty float quality\n");
      for (int i = 0; i <= kRows; ++i)
        for (int j = 0; j <= kCols; ++j) {
          w.value(PlyType::Float64, j);
          w.value(PlyType::Float32, 0.5);
          w.value(PlyType::Float32, i);
          w.value(PlyType::Uint8, 2);
          w.value(PlyType::Float32, 0.25);
          w.value(PlyType::Float32, 0.75);
          w.value(PlyType::Float32, 0);
          w.end_record();
        }
      for (const auto& t : tris) {
        w.value(PlyType::Uint8, 200);
        w.value(v.count, 3);
        for (int c : t) w.value(v.index, c);
        w.value(PlyType::Float32, 1.5);
        w.end_record();
      }
      const LoadResult got = load_mesh(write("variant.ply", w.bytes()));
      EXPECT_EQ(got.mesh.triangles, want.mesh.triangles);
      EXPECT_EQ(got.mesh.positions, want.mesh.positions);
    }
}

TEST_F(PlyMeshReader, RefusesBadStripsAndIndices) {
  auto strip_file = [](const std::string& list_type, const std::string& values) {
    std::string s = "ply\nformat ascii 1.0\n" + kVertexHeader + "element tristrips 1\n" +
                    "property list " + list_type + " vertex_indices\nend_header\n";
    for (int i = 0; i <= kRows; ++i)
      for (int j = 0; j <= kCols; ++j)
        s += std::to_string(j) + " " + std::to_string(i) + " 0\n";
    return s + values + "\n";
  };
  std::string m = invalid_message(write("neg.ply", strip_file("int int", "4 0 5 -2 6")));
  EXPECT_TRUE(contains(m, "tristrips 1 refers to vertex -2")) << m;
  m = invalid_message(write("far.ply", strip_file("int int", "3 0 5 20")));
  EXPECT_TRUE(contains(m, "vertex 20, which does not exist")) << m;
  m = invalid_message(write("long.ply", strip_file("int int", "2000000000 0 5 1")));
  EXPECT_TRUE(contains(m, "list of 2000000000 items")) << m;
  m = invalid_message(write("range.ply", strip_file("uchar int", "300 0 5 1")));
  EXPECT_TRUE(contains(m, "out of its type's range")) << m;
  m = invalid_message(write("cut.ply", strip_file("int int", "3 0 5          ")));
  EXPECT_TRUE(contains(m, "cut off")) << m;
  // A list of floats is not a corner list: no face element then.
  m = invalid_message(write("float.ply", strip_file("int float", "3 0 5 1")));
  EXPECT_TRUE(contains(m, "no face element")) << m;
}

}  // namespace
}  // namespace stipple
