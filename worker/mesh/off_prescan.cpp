// OFF: the header counts and every face's corner count, checked against the bytes that follow
// before OpenMesh reads anything. OpenMesh's reader pushes as many corner indices as a face
// declares, whether the file holds them or not: "2000000000 0 1 2" cost 104 s and 8.4 GB.
#include <algorithm>
#include <cstring>

#include "mesh/mesh_prescan.h"

namespace stipple::mesh_input {
namespace {

namespace fs = std::filesystem;

// The keyword's prefixes ([ST][C][N]OFF), which add fields to each vertex record.
struct OffLayout {
  bool binary = false;
  bool texcoords = false, colors = false, normals = false;
};

// ASCII OFF bodies hold numbers only; OpenMesh's stream parsing goes astray on "nan" or "inf"
// (later values shift into the wrong fields), so refuse any other token up front.
void check_ascii_numbers(const fs::path& path, std::string_view d, size_t pos, int64_t line_no) {
  while (pos < d.size()) {
    std::string_view line = next_line(d, pos);
    ++line_no;
    line = line.substr(0, std::min(line.size(), line.find('#')));
    size_t i = 0;
    std::string_view word;
    while (next_word(line, i, word))
      if (!finite_float_token(word))
        fail(path, "line " + std::to_string(line_no) + ": '" + excerpt(word, 20) +
                       "' is not a finite number");
  }
}

// Whitespace-separated tokens of an ASCII OFF body, line by line ('#' starts a comment).
class TokenCursor {
 public:
  TokenCursor(std::string_view d, size_t pos) : d_(d), pos_(pos) {}

  bool next(std::string_view& tok) {
    for (;;) {
      while (!line_.empty() && is_space(line_.front())) line_.remove_prefix(1);
      if (!line_.empty()) break;
      if (pos_ >= d_.size()) return false;
      line_ = next_line(d_, pos_);
      line_ = line_.substr(0, std::min(line_.size(), line_.find('#')));
    }
    size_t j = 0;
    while (j < line_.size() && !is_space(line_[j])) ++j;
    tok = line_.substr(0, j);
    line_.remove_prefix(j);
    return true;
  }
  // OpenMesh reads the rest of a vertex's line (and of a coloured face's) as one string.
  void drop_line() { line_ = {}; }
  // Bytes not yet read, including the rest of the current line.
  uint64_t left() const { return uint64_t(d_.size() - pos_) + line_.size(); }

 private:
  std::string_view d_;
  size_t pos_;
  std::string_view line_;
};

[[noreturn]] void too_many_corners(const fs::path& path, uint64_t face, uint64_t corners,
                                   uint64_t left) {
  fail(path, "face " + std::to_string(face) + " declares " + std::to_string(corners) +
                 " corners but only " + std::to_string(left) + " bytes follow");
}

void walk_ascii(const fs::path& path, std::string_view d, size_t pos, const OffLayout& layout,
                uint64_t vertices, uint64_t faces) {
  TokenCursor cur(d, pos);
  std::string_view tok;
  const int coords = layout.normals ? 6 : 3;
  for (uint64_t v = 0; v < vertices; ++v) {
    for (int k = 0; k < coords; ++k)
      if (!cur.next(tok)) fail(path, "ends inside vertex " + std::to_string(v + 1));
    cur.drop_line();
  }
  for (uint64_t f = 0; f < faces; ++f) {
    uint64_t corners = 0;
    if (!cur.next(tok)) fail(path, "ends before face " + std::to_string(f + 1));
    if (!parse_u64(tok, corners))
      fail(path, "face " + std::to_string(f + 1) + " has a malformed corner count");
    // Each corner takes a digit and a separator (the last one needs no separator).
    if (corners > (cur.left() + 1) / 2) too_many_corners(path, f + 1, corners, cur.left());
    for (uint64_t k = 0; k < corners; ++k)
      if (!cur.next(tok)) fail(path, "ends inside face " + std::to_string(f + 1));
    if (layout.colors) cur.drop_line();
  }
}

uint32_t read_u32(std::string_view d, size_t at) {
  // OpenMesh reads binary OFF in the machine's (little-endian) order.
  uint32_t v = 0;
  std::memcpy(&v, d.data() + at, 4);
  return v;
}

void walk_binary(const fs::path& path, std::string_view d, size_t pos, const OffLayout& layout,
                 uint64_t vertices, uint64_t faces) {
  // Coordinates, then normals, colours (three ints: the loader asks for no alpha) and texcoords.
  const uint64_t record = 12 + (layout.normals ? 12 : 0) + (layout.colors ? 12 : 0) +
                          (layout.texcoords ? 8 : 0);
  uint64_t left = d.size() - pos;
  require_bytes(path, vertices, record, left, "vertices");
  pos += size_t(vertices * record);
  for (uint64_t f = 0; f < faces; ++f) {
    if (left < 4) fail(path, "ends before face " + std::to_string(f + 1));
    const uint64_t corners = read_u32(d, pos);
    pos += 4;
    left -= 4;
    if (corners > left / 4) too_many_corners(path, f + 1, corners, left);
    pos += size_t(4 * corners);
    left -= 4 * corners;
  }
}

// The keyword line: [ST][C][N]OFF, optionally followed by BINARY.
OffLayout parse_keyword(const fs::path& path, std::string_view keyword, int n,
                        const std::string_view* tok) {
  OffLayout layout;
  if (keyword.size() < 3 || keyword.substr(keyword.size() - 3) != "OFF")
    fail(path, "is not an OFF file (no OFF header)");
  std::string_view prefix = keyword.substr(0, keyword.size() - 3);
  if (prefix.starts_with("ST")) {
    layout.texcoords = true;
    prefix.remove_prefix(2);
  }
  if (prefix.starts_with("C")) {
    layout.colors = true;
    prefix.remove_prefix(1);
  }
  if (prefix.starts_with("N")) {
    layout.normals = true;
    prefix.remove_prefix(1);
  }
  if (!prefix.empty())
    fail(path, "has an OFF variant OpenMesh cannot read ('" + excerpt(keyword, 20) +
                   "')");
  layout.binary = n >= 2 && tok[1] == "BINARY";
  return layout;
}

}  // namespace

Expected prescan_off(const fs::path& path, std::string_view d) {
  size_t pos = 0;
  std::string_view tok[4];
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
  if (n == 0) fail(path, "is not an OFF file (no OFF header)");
  const OffLayout layout = parse_keyword(path, tok[0], n, tok);
  uint64_t counts[2] = {0, 0};
  if (layout.binary) {
    if (d.size() - pos < 12) fail(path, "ends inside its OFF header");
    counts[0] = read_u32(d, pos);
    counts[1] = read_u32(d, pos + 4);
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
  uint64_t remaining = uint64_t(d.size() - pos) + (layout.binary ? 0 : 1);
  // Smallest records: three coordinates ("0 0 0\n" or 12 bytes), a triangle ("3 0 1 2\n", 16
  // bytes): refuses absurd counts before walking anything.
  require_bytes(path, counts[0], layout.binary ? 12 : 6, remaining, "vertices");
  require_bytes(path, counts[1], layout.binary ? 16 : 8, remaining, "faces");
  if (layout.binary) {
    walk_binary(path, d, pos, layout, counts[0], counts[1]);
  } else {
    check_ascii_numbers(path, d, pos, line_no);
    walk_ascii(path, d, pos, layout, counts[0], counts[1]);
  }
  return {int64_t(counts[0]), int64_t(counts[1])};
}

}  // namespace stipple::mesh_input
