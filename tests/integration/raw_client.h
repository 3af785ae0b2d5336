#pragma once
// A raw TCP client for the HTTP abuse tests: exact bytes on the wire, half-closes, and reads
// bounded by a deadline (never a sleep).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>

namespace stipple::test {

class RawConn {
 public:
  explicit RawConn(int port) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      close(fd_);
      fd_ = -1;
    }
  }
  ~RawConn() {
    if (fd_ >= 0) close(fd_);
  }
  RawConn(RawConn&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  RawConn(const RawConn&) = delete;

  bool ok() const { return fd_ >= 0; }
  bool send_all(const std::string& s) {
    size_t done = 0;
    while (done < s.size()) {
      ssize_t n = ::send(fd_, s.data() + done, s.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return false;
      done += size_t(n);
    }
    return true;
  }
  void shutdown_write() { ::shutdown(fd_, SHUT_WR); }
  // Reads until `until` appears in what arrived (empty: until the server closes) or the
  // deadline passes; returns everything read.
  std::string read_until(const std::string& until, std::chrono::milliseconds deadline) {
    auto end = Clock::now() + deadline;
    while ((until.empty() || got_.find(until) == std::string::npos) && read_more(end)) {
    }
    return got_;
  }
  // Reads one whole answer with a Content-Length body (or until the server closes).
  std::string read_response(std::chrono::milliseconds deadline) {
    auto end = Clock::now() + deadline;
    while (got_.find("\r\n\r\n") == std::string::npos && read_more(end)) {
    }
    size_t head = got_.find("\r\n\r\n");
    size_t cl = got_.find("Content-Length: ");
    if (head == std::string::npos || cl == std::string::npos || cl > head) {
      while (read_more(end)) {
      }
      return got_;
    }
    size_t want = head + 4 + std::stoul(got_.substr(cl + 16));
    while (got_.size() < want && read_more(end)) {
    }
    return got_;
  }
  bool closed_by_server(std::chrono::milliseconds deadline) {
    read_until("", deadline);
    return closed_;
  }
  const std::string& received() const { return got_; }

 private:
  using Clock = std::chrono::steady_clock;
  // One recv before `end`; false on timeout, close or error.
  bool read_more(Clock::time_point end) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    pollfd p{fd_, POLLIN, 0};
    if (left.count() <= 0 || poll(&p, 1, int(left.count())) <= 0) return false;
    char buf[65536];
    ssize_t n = recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      closed_ = true;
      return false;
    }
    got_.append(buf, size_t(n));
    return true;
  }
  int fd_ = -1;
  std::string got_;
  bool closed_ = false;
};

// The status code of the first answer in `s`, 0 when there is none.
inline int status_of(const std::string& s) {
  if (s.rfind("HTTP/1.1 ", 0) != 0 || s.size() < 12) return 0;
  return std::atoi(s.substr(9, 3).c_str());
}

}  // namespace stipple::test
