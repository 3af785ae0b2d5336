#pragma once
// The byte level of one connection (http/connection_server.h): a socket with the bytes read
// from it but not yet used, and the httplib::Stream that one request is served through.
#include <httplib.h>

#include <chrono>
#include <cstdint>
#include <string>

#include "http/request_head.h"

namespace stipple::server::http {

using Clock = std::chrono::steady_clock;

struct Connection {
  int fd = -1;
  std::string buf;  // read from fd, not yet consumed (the start of the next request, or body)
};

// Waits until fd is readable or `deadline` passes. False on timeout or error.
bool wait_readable(int fd, Clock::time_point deadline);
// Appends up to `cap` bytes from the socket to c.buf. Returns what recv returned.
ssize_t fill(Connection& c, size_t cap);
// Writes a whole buffer (the socket's SO_SNDTIMEO bounds each send). False when it could not.
bool write_all(int fd, const char* data, size_t n);
// A whole answer written by the connection layer itself, with "Connection: close". `headers`
// are further header lines, each ending in CRLF.
struct RawAnswer {
  int status = 503;
  std::string content_type;
  std::string body;
  std::string headers;
};
void write_answer(int fd, const RawAnswer& a);
// A problem+json answer written by the connection layer itself, with "Connection: close".
void write_refusal(int fd, int status, const std::string& detail);
// Half-closes after the answer and discards what the client still sends for a moment, so it can
// read the answer rather than meet a reset; the caller then closes the socket.
void linger_close(int fd);

// One request as httplib reads it: the checked head (RequestHead::forwarded), then at most the
// declared body straight from the connection (a Content-Length body), or the rest of the
// connection (chunked; the connection closes after the request), or nothing.
class RequestStream : public httplib::Stream {
 public:
  RequestStream(Connection& c, const RequestHead& head, int body_timeout_ms);

  bool is_readable() const override;
  bool is_writable() const override;
  ssize_t read(char* ptr, size_t size) override;
  ssize_t write(const char* ptr, size_t size) override;
  void get_remote_ip_and_port(std::string& ip, int& port) const override;
  void get_local_ip_and_port(std::string& ip, int& port) const override;
  // httplib only asks to guard its select() against descriptors >= FD_SETSIZE; this stream
  // uses poll(), so it reports none and large descriptors are served too.
  socket_t socket() const override { return INVALID_SOCKET; }

  // Every byte of a Content-Length body was read, or there was no body.
  bool body_consumed() const { return framing_ == BodyFraming::None || remaining_ == 0; }
  // When the rest of the body is already buffered (a small refused body): drops it and returns
  // true, so the connection can serve its next request.
  bool discard_buffered_rest();
  bool chunked() const { return framing_ == BodyFraming::Chunked; }
  bool failed() const { return failed_; }
  int fd() const { return c_.fd; }

 private:
  Connection& c_;
  std::string head_;
  size_t head_pos_ = 0;
  BodyFraming framing_;
  uint64_t remaining_;  // Length: body bytes not yet handed to httplib
  int body_timeout_ms_;
  bool failed_ = false;
};

}  // namespace stipple::server::http
