#pragma once
// The head of an HTTP/1.1 request (request line and header fields, RFC 9112), checked before
// cpp-httplib sees it: bounded in size and field count, with exactly one way to know where the
// body ends (a plain Content-Length or "Transfer-Encoding: chunked", never both), so no body
// can be read as a further request. Pure functions, no I/O.
#include <cstdint>
#include <string>
#include <string_view>

namespace stipple::server::http {

// The request field the routes find the client's Range in (httplib never sees "Range", so it
// neither answers 416 for unknown units nor slices ranges itself).
inline constexpr const char* kRangeField = "Stipple-Range";

struct HeadLimits {
  size_t max_head_bytes = 16 << 10;  // request line + fields + blank line; 431 above
  size_t max_fields = 100;           // header fields; 431 above
  size_t max_line_bytes = 8 << 10;   // one line; 414 for the request line, 431 for a field
};

enum class BodyFraming { None, Length, Chunked };

struct RequestHead {
  int status = 0;      // 0: well-formed; else the status to answer (400, 414, 431) and close
  std::string detail;  // why, one line, for the problem answer
  std::string method;
  BodyFraming framing = BodyFraming::None;
  uint64_t content_length = 0;  // Length only
  std::string range;            // the Range field ("" when absent); removed from `forwarded`
  // The head as cpp-httplib gets it: CRLF line ends, one Content-Length, no Range field (the
  // routes decide ranges themselves, http/byte_ranges.h).
  std::string forwarded;
};

// The length of the head at the start of `buf` (through its blank line), or 0 while the blank
// line has not arrived. Leading empty lines before the request line are part of the head.
size_t find_head_end(std::string_view buf);

// Parses a complete head as found by find_head_end. Never throws.
RequestHead parse_request_head(std::string_view head, const HeadLimits& limits = {});

}  // namespace stipple::server::http
