#include "http/socket_stream.h"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>

#include <cstring>
#include <vector>

#include "problem.h"

namespace stipple::server::http {
namespace {

const char* reason(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 408:
      return "Request Timeout";
    case 413:
      return "Payload Too Large";
    case 414:
      return "URI Too Long";
    case 431:
      return "Request Header Fields Too Large";
    case 503:
      return "Service Unavailable";
    default:
      return "Error";
  }
}

void address(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  auto* sa = reinterpret_cast<sockaddr*>(&addr);
  if ((peer ? getpeername(fd, sa, &len) : getsockname(fd, sa, &len)) != 0) return;
  char host[NI_MAXHOST], serv[NI_MAXSERV];
  if (getnameinfo(sa, len, host, sizeof host, serv, sizeof serv, NI_NUMERICHOST | NI_NUMERICSERV) ==
      0) {
    ip = host;
    port = std::atoi(serv);
  }
}

}  // namespace

bool wait_readable(int fd, Clock::time_point deadline) {
  while (true) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    int r = poll(&p, 1, int(std::min<int64_t>(left.count(), 1 << 30)));
    if (r > 0) return true;
    if (r < 0 && errno != EINTR) return false;
  }
}

ssize_t fill(Connection& c, size_t cap) {
  char tmp[16 << 10];
  ssize_t n;
  do {
    n = recv(c.fd, tmp, std::min(sizeof tmp, cap), 0);
  } while (n < 0 && errno == EINTR);
  if (n > 0) c.buf.append(tmp, size_t(n));
  return n;
}

bool write_all(int fd, const char* data, size_t n) {
  while (n > 0) {
    ssize_t w = send(fd, data, n, MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    data += w;
    n -= size_t(w);
  }
  return true;
}

void write_answer(int fd, const RawAnswer& a) {
  std::string out = "HTTP/1.1 " + std::to_string(a.status) + " " + reason(a.status) +
                    "\r\nContent-Type: " + a.content_type +
                    "\r\nContent-Length: " + std::to_string(a.body.size()) + "\r\n" + a.headers +
                    "Connection: close\r\n\r\n" + a.body;
  write_all(fd, out.data(), out.size());
}

void write_refusal(int fd, int status, const std::string& detail) {
  write_answer(
      fd, {status, "application/problem+json", to_json(make_problem(status, detail)).dump(), ""});
}

void linger_close(int fd) {
  shutdown(fd, SHUT_WR);
  std::vector<char> buf(1 << 16);
  auto end = Clock::now() + std::chrono::seconds(2);
  size_t discarded = 0;
  while (discarded < (16u << 20) && wait_readable(fd, end)) {
    ssize_t n = recv(fd, buf.data(), buf.size(), MSG_DONTWAIT);
    if (n <= 0) break;
    discarded += size_t(n);
  }
}

RequestStream::RequestStream(Connection& c, const RequestHead& head, int body_timeout_ms)
    : c_(c),
      head_(head.forwarded),
      framing_(head.framing),
      remaining_(head.framing == BodyFraming::Length ? head.content_length : 0),
      body_timeout_ms_(body_timeout_ms) {}

bool RequestStream::is_readable() const {
  if (head_pos_ < head_.size()) return true;
  if (framing_ == BodyFraming::None || (framing_ == BodyFraming::Length && remaining_ == 0)) {
    return false;
  }
  return !c_.buf.empty() ||
         wait_readable(c_.fd, Clock::now() + std::chrono::milliseconds(body_timeout_ms_));
}

ssize_t RequestStream::read(char* ptr, size_t size) {
  if (head_pos_ < head_.size()) {
    size_t n = std::min(size, head_.size() - head_pos_);
    std::memcpy(ptr, head_.data() + head_pos_, n);
    head_pos_ += n;
    return ssize_t(n);
  }
  if (framing_ == BodyFraming::None) return 0;
  bool length = framing_ == BodyFraming::Length;
  if (length && remaining_ == 0) return 0;
  if (c_.buf.empty()) {
    // Never read past a Content-Length body: what follows is the next request.
    size_t cap = length ? size_t(std::min<uint64_t>(remaining_, 1 << 16)) : size_t(1 << 16);
    auto deadline = Clock::now() + std::chrono::milliseconds(body_timeout_ms_);
    if (!wait_readable(c_.fd, deadline) || fill(c_, cap) <= 0) {
      failed_ = true;  // timed out, cut off or reset: the body is incomplete
      return -1;
    }
  }
  size_t n = std::min(size, c_.buf.size());
  if (length) n = size_t(std::min<uint64_t>(n, remaining_));
  std::memcpy(ptr, c_.buf.data(), n);
  c_.buf.erase(0, n);
  if (length) remaining_ -= n;
  return ssize_t(n);
}

ssize_t RequestStream::write(const char* ptr, size_t size) {
  if (!write_all(c_.fd, ptr, size)) {
    failed_ = true;
    return -1;
  }
  return ssize_t(size);
}

bool RequestStream::is_writable() const {
  if (failed_) return false;
  pollfd p{c_.fd, POLLOUT, 0};
  return poll(&p, 1, body_timeout_ms_) > 0 && (p.revents & (POLLERR | POLLHUP)) == 0;
}

void RequestStream::get_remote_ip_and_port(std::string& ip, int& port) const {
  address(c_.fd, true, ip, port);
}

void RequestStream::get_local_ip_and_port(std::string& ip, int& port) const {
  address(c_.fd, false, ip, port);
}

bool RequestStream::discard_buffered_rest() {
  if (framing_ != BodyFraming::Length || remaining_ > c_.buf.size()) return body_consumed();
  c_.buf.erase(0, size_t(remaining_));
  remaining_ = 0;
  return true;
}

}  // namespace stipple::server::http
