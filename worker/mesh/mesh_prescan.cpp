#include "mesh/mesh_prescan.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <system_error>
#include <vector>

#include "errors/errors.h"
#include "format/mesh_formats.h"

namespace stipple::mesh_input {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& path, const std::string& problem) {
  throw InvalidInput(path.string() + ": " + problem);
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

bool next_word(std::string_view s, size_t& i, std::string_view& word) {
  while (i < s.size() && is_space(s[i])) ++i;
  if (i >= s.size()) return false;
  const size_t start = i;
  while (i < s.size() && !is_space(s[i])) ++i;
  word = s.substr(start, i - start);
  return true;
}

// Splits `s` into whitespace-separated tokens, at most `max` of them (the rest is ignored).
int tokenize(std::string_view s, std::string_view* out, int max) {
  int n = 0;
  size_t i = 0;
  while (n < max && next_word(s, i, out[n])) ++n;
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

std::string excerpt(std::string_view s, size_t max) {
  std::string out(s.substr(0, max));
  for (char& c : out)
    if (c < 0x20 || c > 0x7e) c = '?';
  return out;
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

bool obj_keyword(std::string_view line, std::string_view& key, std::string_view& rest) {
  constexpr std::string_view kTrimmed = " \t\r\n";
  const size_t first = line.find_first_not_of(kTrimmed);
  if (first == std::string_view::npos) return false;
  line = line.substr(first, line.find_last_not_of(kTrimmed) - first + 1);
  if (line[0] == '#' || is_space(line[0])) return false;
  size_t end = 0;
  while (end < line.size() && !is_space(line[end])) ++end;
  key = line.substr(0, end);
  rest = line.substr(end);
  return true;
}

// OBJ: count vertex and face lines and check every vertex coordinate is a finite number (OpenMesh
// skips a vertex it cannot parse, which would silently renumber every later vertex).
Expected prescan_obj(const fs::path& path, std::string_view d) {
  Expected e{0, 0};
  size_t pos = 0;
  int64_t line_no = 0;
  std::string_view tok[4], key, rest;
  std::vector<int64_t> corners;  // reused: no allocation per face
  while (pos < d.size()) {
    std::string_view line = next_line(d, pos);
    ++line_no;
    if (!obj_keyword(line, key, rest)) continue;
    if (key == "v") {
      ++e.vertices;
      int n = tokenize(rest, tok, 3);
      if (n < 3 || !finite_float_token(tok[0]) || !finite_float_token(tok[1]) ||
          !finite_float_token(tok[2]))
        fail(path, "line " + std::to_string(line_no) +
                       ": vertex has a missing, malformed or non-finite coordinate");
    } else if (key == "f") {
      // OpenMesh's reader removes repeated corners and passes on faces with three or more left;
      // the others count as degenerate. Corners are "v", "v/t", "v//n" or "v/t/n", v < 0 relative.
      corners.clear();
      size_t j = 0;
      std::string_view word;
      while (next_word(rest, j, word)) {
        // The vertex index before any '/'. Without one (e.g. "/2031") OpenMesh's reader builds a
        // face of no corners and fails an assertion, aborting the process: refuse it here.
        int64_t v = 0;
        const auto r = std::from_chars(word.data(), word.data() + word.size(), v);
        if (r.ec != std::errc() || (r.ptr != word.data() + word.size() && *r.ptr != '/'))
          fail(path, "line " + std::to_string(line_no) + ": face corner '" + excerpt(word, 20) +
                         "' has no vertex index");
        // OpenMesh reads the index into an int; a larger one cannot name a vertex.
        if (v > std::numeric_limits<int32_t>::max() || v < -std::numeric_limits<int32_t>::max())
          fail(path, "line " + std::to_string(line_no) + ": face corner '" + excerpt(word, 20) +
                         "' has a vertex index out of range");
        corners.push_back(v < 0 ? e.vertices + 1 + v : v);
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

}  // namespace stipple::mesh_input
