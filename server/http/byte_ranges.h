#pragma once
// Range requests (RFC 9110 §14) decided as a pure function of the header and the file size.
// Invalid syntax, another unit than "bytes" or more specs than allowed: the header is ignored
// and the whole file is sent (200), as §14.2 permits. Satisfiable specs are clipped to the file,
// sorted and coalesced (overlapping or adjacent ones merge), so a client can never make the
// answer larger than the file plus the multipart framing of at most `max_ranges` parts.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace stipple::server::http {

struct ByteRange {
  uint64_t first = 0;  // inclusive
  uint64_t last = 0;   // inclusive, < size
};

struct RangeParams {
  size_t max_ranges = 16;  // more specs than this in one header: ignored (200)
};

enum class RangeOutcome {
  Full,           // no usable Range header: 200 with the whole file
  Partial,        // 206 with `ranges` (one: Content-Range; several: multipart/byteranges)
  Unsatisfiable,  // 416 with "Content-Range: bytes */size"
};

struct RangeResult {
  RangeOutcome outcome = RangeOutcome::Full;
  std::vector<ByteRange> ranges;  // Partial only: sorted, disjoint, non-adjacent
};

// `header` is the Range field value ("" when absent). No preconditions; never throws.
RangeResult decide_ranges(std::string_view header, uint64_t size, const RangeParams& params = {});

// "bytes first-last/size", the Content-Range of one part.
std::string content_range(const ByteRange& r, uint64_t size);

}  // namespace stipple::server::http
