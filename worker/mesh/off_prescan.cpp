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
// (later values shift into the wrong fields) and on comments (it has no comment syntax after the
// first line), so refuse any other token up front.
void check_ascii_numbers(const fs::path& path, std::string_view d, size_t pos, int64_t line_no) {
  while (pos < d.size()) {
    std::string_view line = next_line(d, pos);
    ++line_no;
    size_t i = 0;
    std::string_view word;
    while (next_word(line, i, word)) {
      if (word.starts_with('#'))
        fail(path, "line " + std::to_string(line_no) +
                       ": has a comment, which OpenMesh's OFF reader reads as a number");
      if (!finite_float_token(word))
        fail(path, "line " + std::to_string(line_no) + ": '" + excerpt(word, 20) +
                       "' is not a finite number");
    }
  }
}

// Whitespace-separated tokens of an ASCII OFF body in OpenMesh's order: one stream across lines.
class TokenCursor {
 public:
  TokenCursor(std::string_view d, size_t pos) : d_(d), pos_(pos) {}

  bool next(std::string_view& tok) {
    for (;;) {
      while (!line_.empty() && is_space(line_.front())) line_.remove_prefix(1);
      if (!line_.empty()) break;
      if (pos_ >= d_.size()) return false;
      line_ = next_line(d_, pos_);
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

void walk_ascii(const fs::path& path, TokenCursor& cur, const OffLayout& layout, uint64_t vertices,
                uint64_t faces) {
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
  const uint64_t record =
      12 + (layout.normals ? 12 : 0) + (layout.colors ? 12 : 0) + (layout.texcoords ? 8 : 0);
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
    fail(path, "has an OFF variant OpenMesh cannot read ('" + excerpt(keyword, 20) + "')");
  layout.binary = n >= 2 && tok[1] == "BINARY";
  return layout;
}

}  // namespace

// OpenMesh's reader takes the keyword from the first line only (its format check reads that line)
// and then reads the rest as one stream of numbers: the three counts wherever the line breaks
// fall, each vertex's coordinates and then the rest of that line, each face's corner count and
// corners. The walk follows the same order, so every count it checks is the one OpenMesh uses (a
// walk that started the vertices on the line after the counts once let OpenMesh read "-50787" as
// a corner count of four billion).
Expected prescan_off(const fs::path& path, std::string_view d) {
  size_t pos = 0;
  std::string_view tok[4];
  const int n = tokenize(next_line(d, pos), tok, 4);
  if (n == 0) fail(path, "is not an OFF file (no OFF keyword on its first line)");
  const OffLayout layout = parse_keyword(path, tok[0], n, tok);
  if (n > (layout.binary ? 2 : 1))
    fail(path,
         "has more than the OFF keyword on its first line (OpenMesh's reader skips that "
         "line: put the counts on the next one)");
  uint64_t counts[2] = {0, 0};
  if (layout.binary) {
    if (d.size() - pos < 12) fail(path, "ends inside its OFF header");
    counts[0] = read_u32(d, pos);
    counts[1] = read_u32(d, pos + 4);
    pos += 12;
    uint64_t remaining = uint64_t(d.size() - pos);
    // Smallest records: three coordinates (12 bytes), a triangle (16 bytes).
    require_bytes(path, counts[0], 12, remaining, "vertices");
    require_bytes(path, counts[1], 16, remaining, "faces");
    walk_binary(path, d, pos, layout, counts[0], counts[1]);
    return {int64_t(counts[0]), int64_t(counts[1])};
  }
  check_ascii_numbers(path, d, pos, 1);
  TokenCursor cur(d, pos);
  std::string_view nums[3];
  for (auto& num : nums)
    if (!cur.next(num)) fail(path, "ends inside its OFF header (vertex, face and edge counts)");
  uint64_t edges = 0;
  if (!parse_u64(nums[0], counts[0]) || !parse_u64(nums[1], counts[1]) ||
      !parse_u64(nums[2], edges))
    fail(path, "has malformed vertex/face/edge counts in its OFF header");
  uint64_t remaining = cur.left() + 1;
  // Smallest records: "0 0 0\n", "3 0 1 2\n": refuses absurd counts before walking anything.
  require_bytes(path, counts[0], 6, remaining, "vertices");
  require_bytes(path, counts[1], 8, remaining, "faces");
  walk_ascii(path, cur, layout, counts[0], counts[1]);
  return {int64_t(counts[0]), int64_t(counts[1])};
}

}  // namespace stipple::mesh_input
