#pragma once
// cpp-httplib's Server with our own connection handling in front of it. Debian ships httplib
// compiled (its limits are compile-time macros we cannot change) and its server reads heads
// without a size or time bound from a pool of threads, so a few dozen slow or idle clients
// stall it. Here every connection has its own thread (up to a cap), and each request head is
// read by us with limits (bytes, fields, a whole-head deadline, a keep-alive idle timeout) and
// answered 400/408/414/431 without httplib. httplib then gets a Stream holding that head and
// exactly the declared body, so it can never read a next request out of a body; when a
// response leaves part of a body unread (or the body was chunked) the connection ends after
// it. The listening socket is exclusive (no SO_REUSEPORT) with a real backlog.
#include <httplib.h>

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <set>
#include <string>

#include "http/request_head.h"
#include "http/socket_stream.h"

namespace stipple::server::http {

struct ConnectionParams {
  HeadLimits head;
  int head_timeout_ms = 10000;  // first byte to blank line; 408 after
  int idle_timeout_ms = 5000;   // keep-alive wait for the next request; closed quietly
  int body_timeout_ms = 30000;  // longest pause inside a body or a write
  int max_connections = 4096;   // more at once: 503 and closed
  int max_requests_per_connection = 1000;
  int listen_backlog = 1024;
};

class ConnectionServer : public httplib::Server {
 public:
  explicit ConnectionServer(ConnectionParams params = {});
  ~ConnectionServer() override;

  // Binds and listens on host:port (0: a free port) with SO_REUSEADDR only, so a second server
  // on a port in use fails here. Returns the port, or -1 with `error` set.
  int bind_exclusive(const std::string& host, int port, std::string& error);
  // Before the routes exist (the store is still being opened): until `done` holds (looked at
  // every 50 ms) or shutdown_all(), accepts on the bound socket one client at a time, reads its
  // request head (the head limits, at most 1 s) and writes `answer(method, target)`, then closes
  // the connection. Clients that connect meanwhile are served by listen_after_bind() after it.
  void answer_until(
      const std::atomic<bool>& done,
      const std::function<RawAnswer(const std::string& method, const std::string& target)>& answer);
  // Stops accepting, ends every open connection (a blocked read or SSE wait returns), and
  // makes listen_after_bind() return once the connection threads are gone.
  void shutdown_all();

  int open_connections() const { return open_; }

 private:
  bool process_and_close_socket(socket_t sock) override;
  void serve(int fd);
  class Threads;

  ConnectionParams params_;
  std::atomic<int> open_{0};
  std::mutex mu_;
  std::set<int> fds_;
};

// Whether the peer of the connection this thread is answering has closed it (or reset it).
// For long answers such as SSE that otherwise only notice at their next write.
bool current_peer_closed();

}  // namespace stipple::server::http
