#include "http/byte_ranges.h"

#include <algorithm>
#include <optional>

namespace stipple::server::http {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// A run of 1 to 19 digits (fits uint64_t); nullopt for anything else.
std::optional<uint64_t> digits(std::string_view s) {
  if (s.empty() || s.size() > 19) return std::nullopt;
  uint64_t n = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    n = n * 10 + uint64_t(c - '0');
  }
  return n;
}

struct Spec {
  std::optional<uint64_t> first, last;  // "-n": first empty, last = n
};

std::optional<Spec> parse_spec(std::string_view s) {
  size_t dash = s.find('-');
  if (dash == std::string_view::npos) return std::nullopt;
  std::string_view a = s.substr(0, dash), b = s.substr(dash + 1);
  Spec spec;
  if (!a.empty() && !(spec.first = digits(a))) return std::nullopt;
  if (!b.empty() && !(spec.last = digits(b))) return std::nullopt;
  if (!spec.first && !spec.last) return std::nullopt;                            // "-"
  if (spec.first && spec.last && *spec.last < *spec.first) return std::nullopt;  // "9-3"
  return spec;
}

// The part of the file a spec selects; nullopt when it selects nothing.
std::optional<ByteRange> clip(const Spec& s, uint64_t size) {
  if (size == 0) return std::nullopt;
  if (!s.first) {  // suffix: the last n bytes
    if (*s.last == 0) return std::nullopt;
    return ByteRange{size - std::min(*s.last, size), size - 1};
  }
  if (*s.first >= size) return std::nullopt;
  return ByteRange{*s.first, s.last ? std::min(*s.last, size - 1) : size - 1};
}

bool equals_ignore_case(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return (x | 0x20) == (y | 0x20);
         });
}

}  // namespace

RangeResult decide_ranges(std::string_view header, uint64_t size, const RangeParams& params) {
  RangeResult full;
  size_t eq = header.find('=');
  if (eq == std::string_view::npos || !equals_ignore_case(trim(header.substr(0, eq)), "bytes")) {
    return full;
  }
  std::vector<ByteRange> picked;
  size_t specs = 0;
  std::string_view rest = header.substr(eq + 1);
  while (true) {
    size_t comma = rest.find(',');
    std::string_view item = trim(rest.substr(0, comma));
    if (!item.empty()) {  // empty list elements are allowed (RFC 9110 §5.6.1)
      if (++specs > params.max_ranges) return full;
      auto spec = parse_spec(item);
      if (!spec) return full;
      if (auto r = clip(*spec, size)) picked.push_back(*r);
    }
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  if (specs == 0) return full;
  RangeResult out;
  if (picked.empty()) {
    out.outcome = RangeOutcome::Unsatisfiable;
    return out;
  }
  std::sort(picked.begin(), picked.end(),
            [](const ByteRange& a, const ByteRange& b) { return a.first < b.first; });
  out.outcome = RangeOutcome::Partial;
  for (const ByteRange& r : picked) {
    if (!out.ranges.empty() && r.first <= out.ranges.back().last + 1) {
      out.ranges.back().last = std::max(out.ranges.back().last, r.last);
    } else {
      out.ranges.push_back(r);
    }
  }
  return out;
}

std::string content_range(const ByteRange& r, uint64_t size) {
  return "bytes " + std::to_string(r.first) + "-" + std::to_string(r.last) + "/" +
         std::to_string(size);
}

}  // namespace stipple::server::http
