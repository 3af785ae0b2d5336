#include "format/hierarchy_ply.h"

#include <unistd.h>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>

#include "errors/errors.h"
#include "format/file_io.h"
#include "format/hierarchy_common.h"
#include "format/ply_header.h"

namespace stipple {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the PLY writer copies little-endian values directly");

constexpr size_t kBytesPerPoint = 44;
constexpr size_t kMaxHeaderBytes = 1
                                   << 20;  // a header is a few hundred bytes; refuse garbage early

// The exact property list, in file order.
struct PropertySpec {
  const char* name;
  bool is_float;
};
constexpr PropertySpec kProperties[] = {
    {"x", true},      {"y", true},      {"z", true},     {"nx", true}, {"ny", true}, {"nz", true},
    {"radius", true}, {"level", false}, {"face", false}, {"u", true},  {"v", true},
};
constexpr size_t kPropertyCount = sizeof(kProperties) / sizeof(kProperties[0]);

// Optional trailing properties (issue 11), all uchar: `albedo`, then `red green blue`.
struct ColourLayout {
  bool albedo = false;
  bool colour = false;
  size_t bytes() const { return kBytesPerPoint + (albedo ? 1 : 0) + (colour ? 3 : 0); }
};

ColourLayout layout_of(const PointHierarchy& h) { return {!h.albedo.empty(), !h.colour.empty()}; }

// Copies the optional values of point i to / from a record's tail at `p`.
void put_colour(const PointHierarchy& h, const ColourLayout& l, size_t i, char* p) {
  if (l.albedo) *p++ = static_cast<char>(h.albedo[i]);
  if (l.colour) std::memcpy(p, h.colour[i].data(), 3);
}
void get_colour(PointHierarchy& h, const ColourLayout& l, size_t i, const char* p) {
  if (l.albedo) h.albedo[i] = static_cast<uint8_t>(*p++);
  if (l.colour) std::memcpy(h.colour[i].data(), p, 3);
}

// Shortest text that reads back to the same value.
template <typename T>
std::string number_text(T v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string one_line(const std::string& s) {
  std::string out = s;
  // JSON whitespace outside strings is insignificant, and raw newlines inside strings are invalid,
  // so this keeps valid JSON valid.
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

std::string make_header(size_t n, const HierarchyInfo* info, const std::vector<int64_t>& counts,
                        const ColourLayout& colour) {
  // Built with append only: GCC 12 warns falsely (-Wrestrict) on `"literal" + std::string&&`.
  std::string s;
  auto line = [&s](std::string_view key) { s.append("comment stipple ").append(key); };
  auto item = [&s](std::string_view v) { s.append(" ").append(v); };
  s.append("ply\nformat binary_little_endian 1.0\n");
  line("format");
  item(kHierarchyFormatName);
  item(std::to_string(kHierarchyFormatVersion));
  s.append("\n");
  if (info) {
    line("seed");
    item(std::to_string(info->seed));
    s.append("\n");
    line("surface_area");
    item(number_text(info->surface_area));
    s.append("\n");
    line("bbox_min");
    for (float v : info->bbox_min) item(number_text(v));
    s.append("\n");
    line("bbox_max");
    for (float v : info->bbox_max) item(number_text(v));
    s.append("\n");
    line("level_counts");
    for (int64_t c : counts) item(std::to_string(c));
    s.append("\n");
    if (!info->options_json.empty()) {
      line("options_json");
      item(one_line(info->options_json));
      s.append("\n");
    }
  }
  s.append("element vertex ").append(std::to_string(n)).append("\n");
  for (const auto& p : kProperties) {
    s.append("property ").append(p.is_float ? "float " : "int ").append(p.name).append("\n");
  }
  if (colour.albedo) s.append("property uchar albedo\n");
  if (colour.colour) s.append("property uchar red\nproperty uchar green\nproperty uchar blue\n");
  s.append("end_header\n");
  return s;
}

void write_file(const PointHierarchy& h, const HierarchyInfo* info,
                const std::filesystem::path& path) {
  check_hierarchy_arrays(h);
  const size_t n = h.size();
  std::vector<int64_t> counts;
  if (info) {
    // The info comments must describe these points, or readers refuse the file.
    const std::string problem = find_hierarchy_problem(h, /*check_order=*/false);
    if (!problem.empty()) throw Internal(path.string() + ": cannot write hierarchy: " + problem);
    counts = count_levels(h);
    if (!info->level_counts.empty() && trim_level_counts(info->level_counts) != counts) {
      throw Internal(path.string() + ": HierarchyInfo.level_counts does not match the points");
    }
  }
  write_atomically(path, [&](std::ostream& out) {
    const ColourLayout colour = layout_of(h);
    const size_t record = colour.bytes();
    const std::string header = make_header(n, info, counts, colour);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    // Serialize in chunks: bounded memory whatever the point count.
    constexpr size_t kChunk = 1 << 15;
    std::vector<char> buf(kChunk * record);
    for (size_t begin = 0; begin < n; begin += kChunk) {
      const size_t end = std::min(n, begin + kChunk);
      char* p = buf.data();
      for (size_t i = begin; i < end; ++i) {
        std::memcpy(p, h.position[i].data(), 12);
        std::memcpy(p + 12, h.normal[i].data(), 12);
        std::memcpy(p + 24, &h.radius[i], 4);
        std::memcpy(p + 28, &h.level[i], 4);
        std::memcpy(p + 32, &h.face[i], 4);
        std::memcpy(p + 36, h.uv[i].data(), 8);
        put_colour(h, colour, i, p + kBytesPerPoint);
        p += record;
      }
      out.write(buf.data(), static_cast<std::streamsize>((end - begin) * record));
    }
  });
}

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& problem) {
  throw InvalidInput(path.string() + ": " + problem);
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

template <typename T>
bool parse_number(std::string_view s, T& out) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Parses one `comment stipple <key> ...` line into `info`. Unknown keys are ignored (forward
// compatibility); a known key with a malformed value is an error.
void parse_info_comment(const std::filesystem::path& path, std::string_view rest,
                        HierarchyInfo& info, bool& has_level_counts) {
  const auto words = split_words(rest);
  if (words.empty()) return;
  const std::string_view key = words[0];
  auto bad = [&]() { fail(path, "malformed header comment 'stipple " + std::string(key) + "'"); };
  if (key == "format") {
    if (words.size() != 3 || words[1] != kHierarchyFormatName) bad();
    int version = 0;
    if (!parse_number(words[2], version)) bad();
    if (version < 1 || version > kHierarchyFormatVersion) {
      fail(path, "unsupported hierarchy format version " + std::string(words[2]));
    }
  } else if (key == "seed") {
    if (words.size() != 2 || !parse_number(words[1], info.seed)) bad();
  } else if (key == "surface_area") {
    if (words.size() != 2 || !parse_number(words[1], info.surface_area)) bad();
  } else if (key == "bbox_min" || key == "bbox_max") {
    auto& box = key == "bbox_min" ? info.bbox_min : info.bbox_max;
    if (words.size() != 4) bad();
    for (int k = 0; k < 3; ++k) {
      if (!parse_number(words[k + 1], box[k])) bad();
    }
  } else if (key == "level_counts") {
    if (words.size() - 1 > static_cast<size_t>(kMaxHierarchyLevels)) bad();
    info.level_counts.clear();
    for (size_t k = 1; k < words.size(); ++k) {
      int64_t c = 0;
      if (!parse_number(words[k], c) || c < 0) bad();
      info.level_counts.push_back(c);
    }
    has_level_counts = true;
  } else if (key == "options_json") {
    // Everything after the key, as written.
    const size_t at = rest.find("options_json") + std::string_view("options_json").size();
    std::string_view v = rest.substr(at);
    while (!v.empty() && v.front() == ' ') v.remove_prefix(1);
    info.options_json = std::string(v);
  }
}

// The header, through the shared PLY header reader, checked against the one layout this format
// has; the info comments go to `result`. Returns the declared point count.
// The optional properties after the fixed ones; InvalidInput for anything else.
ColourLayout read_colour_layout(const std::filesystem::path& path, const PlyElement& el) {
  ColourLayout l;
  size_t i = kPropertyCount;
  auto is_uchar = [&](size_t k, const char* name) {
    return k < el.properties.size() && !el.properties[k].is_list && el.properties[k].name == name &&
           el.properties[k].type == PlyType::Uint8;
  };
  if (is_uchar(i, "albedo")) {
    l.albedo = true;
    ++i;
  }
  if (is_uchar(i, "red") && is_uchar(i + 1, "green") && is_uchar(i + 2, "blue")) {
    l.colour = true;
    i += 3;
  }
  if (el.properties.size() > i) fail(path, "PLY vertex has extra properties");
  return l;
}

uint64_t read_header(const std::filesystem::path& path, std::string_view head,
                     PlyHierarchyFile& result, bool& has_level_counts, size_t& header_bytes,
                     ColourLayout& colour) {
  PlyHeaderParams params;
  params.max_header_bytes = kMaxHeaderBytes;
  params.allow_crlf = false;
  const PlyHeader h = read_ply_header(head, path.string(), params);
  header_bytes = h.body_offset;
  if (h.version != "1.0") fail(path, "malformed PLY format line");
  if (h.encoding != PlyEncoding::BinaryLittleEndian)
    fail(path, "PLY format is not supported for hierarchies (need binary_little_endian)");
  if (h.elements.size() != 1 || h.elements[0].name != "vertex")
    fail(path, "PLY must have exactly one element, 'vertex'");
  const PlyElement& el = h.elements[0];
  for (size_t i = 0; i < kPropertyCount; ++i) {
    const PropertySpec& spec = kProperties[i];
    if (i >= el.properties.size()) fail(path, "PLY vertex lacks properties");
    const PlyProperty& p = el.properties[i];
    if (p.is_list || p.name != spec.name)
      fail(path,
           std::string("PLY property ") + std::to_string(i + 1) + " must be '" + spec.name + "'");
    if (p.type != (spec.is_float ? PlyType::Float32 : PlyType::Int32))
      fail(path, std::string("PLY property '") + spec.name + "' must be " +
                     (spec.is_float ? "float" : "int"));
  }
  colour = read_colour_layout(path, el);
  constexpr std::string_view kPrefix = "stipple ";
  for (const std::string& c : h.comments)
    if (std::string_view(c).starts_with(kPrefix))
      parse_info_comment(path, std::string_view(c).substr(kPrefix.size()), result.info,
                         has_level_counts);
  return el.count;
}

PlyHierarchyFile read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open file");
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) fail(path, "cannot read file size");

  // Header: text lines up to "end_header\n", within the first kMaxHeaderBytes.
  std::string head(size_t(std::min<uint64_t>(file_size, kMaxHeaderBytes)), '\0');
  if (!in.read(head.data(), std::streamsize(head.size()))) fail(path, "cannot read file");
  PlyHierarchyFile result;
  bool has_level_counts = false;
  size_t header_bytes = 0;
  ColourLayout colour;
  const uint64_t count = read_header(path, head, result, has_level_counts, header_bytes, colour);
  const size_t record = colour.bytes();
  in.seekg(std::streamoff(header_bytes));

  // Check the declared count against the bytes really present before allocating anything.
  const uint64_t body = file_size >= header_bytes ? file_size - header_bytes : 0;
  if (count > body / record) {
    fail(path, "truncated: header declares " + std::to_string(count) + " points, file holds " +
                   std::to_string(body / record));
  }
  if (body != count * record) {
    fail(path, "file is longer than its header declares (" + std::to_string(body) + " bytes for " +
                   std::to_string(count) + " points)");
  }

  PointHierarchy& h = result.points;
  const size_t n = static_cast<size_t>(count);
  h.resize(n);
  if (colour.albedo) h.albedo.resize(n);
  if (colour.colour) h.colour.resize(n);
  constexpr size_t kChunk = 1 << 15;
  std::vector<char> buf(kChunk * record);
  for (size_t begin = 0; begin < n; begin += kChunk) {
    const size_t end = std::min(n, begin + kChunk);
    const size_t bytes = (end - begin) * record;
    if (!in.read(buf.data(), static_cast<std::streamsize>(bytes))) {
      fail(path, "truncated point data");
    }
    const char* p = buf.data();
    for (size_t i = begin; i < end; ++i) {
      std::memcpy(h.position[i].data(), p, 12);
      std::memcpy(h.normal[i].data(), p + 12, 12);
      std::memcpy(&h.radius[i], p + 24, 4);
      std::memcpy(&h.level[i], p + 28, 4);
      std::memcpy(&h.face[i], p + 32, 4);
      std::memcpy(h.uv[i].data(), p + 36, 8);
      get_colour(h, colour, i, p + kBytesPerPoint);
      p += record;
    }
  }

  // Values: finite floats, levels and faces in range (order is not enforced: this is the raw,
  // debuggable form; the Draco file is the strict one).
  const std::string problem = find_hierarchy_problem(h, /*check_order=*/false);
  if (!problem.empty()) fail(path, problem);
  const std::vector<int64_t> counts = count_levels(h);
  if (has_level_counts) {
    // Trailing zero levels are allowed in the comment; compare the non-zero part.
    if (trim_level_counts(result.info.level_counts) != counts)
      fail(path, "level_counts comment does not match the points");
  } else {
    result.info.level_counts = counts;
  }
  return result;
}

}  // namespace

void write_hierarchy_ply(const PointHierarchy& h, const std::filesystem::path& path) {
  write_file(h, nullptr, path);
}

void write_hierarchy_ply(const PointHierarchy& h, const HierarchyInfo& info,
                         const std::filesystem::path& path) {
  write_file(h, &info, path);
}

PointHierarchy read_hierarchy_ply(const std::filesystem::path& path) {
  return read_file(path).points;
}

PlyHierarchyFile read_hierarchy_ply_file(const std::filesystem::path& path) {
  return read_file(path);
}

}  // namespace stipple
