#include "http/request_head.h"

#include <algorithm>
#include <vector>

namespace stipple::server::http {
namespace {

bool is_tchar(char c) {
  if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9')) return true;
  return std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(c >= 'A' && c <= 'Z' ? c + 32 : c);
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Lines without their CRLF or LF; the final empty line is not included.
std::vector<std::string_view> split_lines(std::string_view head) {
  std::vector<std::string_view> lines;
  while (!head.empty()) {
    size_t nl = head.find('\n');
    std::string_view line = head.substr(0, nl);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (nl == std::string_view::npos) break;
    head.remove_prefix(nl + 1);
  }
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  return lines;
}

RequestHead refuse(int status, std::string detail) {
  RequestHead h;
  h.status = status;
  h.detail = std::move(detail);
  return h;
}

// "METHOD SP target SP HTTP/1.x" (RFC 9112 §3).
bool parse_request_line(std::string_view line, RequestHead& h) {
  size_t a = line.find(' ');
  size_t b = a == std::string_view::npos ? a : line.find(' ', a + 1);
  if (b == std::string_view::npos || line.find(' ', b + 1) != std::string_view::npos) return false;
  std::string_view method = line.substr(0, a), target = line.substr(a + 1, b - a - 1);
  std::string_view version = line.substr(b + 1);
  if (method.empty() || !std::all_of(method.begin(), method.end(), is_tchar)) return false;
  if (target.empty() || version.size() != 8 || version.substr(0, 7) != "HTTP/1.") return false;
  if (version[7] != '0' && version[7] != '1') return false;
  for (char c : target) {
    if (static_cast<unsigned char>(c) <= ' ' || c == 0x7f) return false;
  }
  h.method = std::string(method);
  return true;
}

// Every Content-Length value (comma lists too) must be the same run of digits (§6.3).
bool merge_content_length(std::string_view value, bool& seen, uint64_t& n) {
  while (true) {
    size_t comma = value.find(',');
    std::string_view v = trim(value.substr(0, comma));
    if (v.empty() || v.size() > 18 ||
        !std::all_of(v.begin(), v.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      return false;
    }
    uint64_t x = std::stoull(std::string(v));
    if (seen && x != n) return false;
    seen = true;
    n = x;
    if (comma == std::string_view::npos) return true;
    value.remove_prefix(comma + 1);
  }
}

// The fields: checked, then copied to `forwarded` except Range and Content-Length.
RequestHead parse_fields(const std::vector<std::string_view>& lines, RequestHead h,
                         const HeadLimits& limits) {
  if (lines.size() - 1 > limits.max_fields) {
    return refuse(431, "more than " + std::to_string(limits.max_fields) + " header fields");
  }
  bool has_length = false, has_te = false;
  for (size_t i = 1; i < lines.size(); ++i) {
    std::string_view line = lines[i];
    if (line.size() > limits.max_line_bytes) {
      return refuse(
          431, "a header field is longer than " + std::to_string(limits.max_line_bytes) + " bytes");
    }
    size_t colon = line.find(':');
    if (colon == 0 || colon == std::string_view::npos ||
        !std::all_of(line.begin(), line.begin() + long(colon), is_tchar)) {
      return refuse(400, "malformed header field (or obsolete line folding)");
    }
    std::string name = lower(line.substr(0, colon));
    std::string_view value = trim(line.substr(colon + 1));
    if (name == "content-length") {
      if (!merge_content_length(value, has_length, h.content_length)) {
        return refuse(400, "Content-Length must be one non-negative integer");
      }
      continue;
    }
    if (name == "range") {
      h.range = std::string(value);
      continue;
    }
    if (name == lower(kRangeField)) continue;  // only we set it
    if (name == "transfer-encoding") {
      if (has_te || lower(value) != "chunked") {
        return refuse(400, "only \"Transfer-Encoding: chunked\" is supported");
      }
      has_te = true;
    }
    h.forwarded.append(line).append("\r\n");
  }
  if (has_te && has_length) {
    return refuse(400,
                  "both Content-Length and Transfer-Encoding: a request must have one framing");
  }
  if (has_length) {
    h.forwarded += "Content-Length: " + std::to_string(h.content_length) + "\r\n";
  }
  h.framing = has_te                               ? BodyFraming::Chunked
              : has_length && h.content_length > 0 ? BodyFraming::Length
                                                   : BodyFraming::None;
  h.forwarded += "\r\n";
  return h;
}

}  // namespace

size_t find_head_end(std::string_view buf) {
  size_t start = 0;  // RFC 9112 §2.2: ignore empty lines before the request line
  while (start < buf.size() && (buf[start] == '\r' || buf[start] == '\n')) ++start;
  for (size_t i = buf.find('\n', start); i != std::string_view::npos; i = buf.find('\n', i + 1)) {
    if (i >= 1 && buf[i - 1] == '\n') return i + 1;
    if (i >= 2 && buf[i - 1] == '\r' && buf[i - 2] == '\n') return i + 1;
  }
  return 0;
}

RequestHead parse_request_head(std::string_view head, const HeadLimits& limits) {
  if (head.size() > limits.max_head_bytes) {
    return refuse(431,
                  "the request head is over " + std::to_string(limits.max_head_bytes) + " bytes");
  }
  while (!head.empty() && (head.front() == '\r' || head.front() == '\n')) head.remove_prefix(1);
  std::vector<std::string_view> lines = split_lines(head);
  if (lines.empty()) return refuse(400, "empty request");
  if (lines[0].size() > limits.max_line_bytes) {
    return refuse(414,
                  "the request line is over " + std::to_string(limits.max_line_bytes) + " bytes");
  }
  RequestHead h;
  if (!parse_request_line(lines[0], h)) return refuse(400, "malformed request line");
  h.forwarded.append(lines[0]).append("\r\n");
  return parse_fields(lines, std::move(h), limits);
}

}  // namespace stipple::server::http
