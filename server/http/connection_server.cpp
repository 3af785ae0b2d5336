#include "http/connection_server.h"

#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <thread>

#include "http/socket_stream.h"

namespace stipple::server::http {
namespace {

thread_local RequestStream* t_request = nullptr;  // the request this thread is answering

struct ThreadCount {
  std::mutex mu;
  std::condition_variable cv;
  int running = 0;
};

enum class HeadWait { Ready, Idle, Refused };

// Reads until c.buf holds a whole head (returns its length in `end`), the connection idles out
// or closes (Idle: close quietly), or the head breaks a limit (Refused: answered already).
HeadWait read_head(Connection& c, const ConnectionParams& p, size_t& end) {
  auto deadline = Clock::now() + std::chrono::milliseconds(p.idle_timeout_ms);
  bool started = !c.buf.empty();
  if (started) deadline = Clock::now() + std::chrono::milliseconds(p.head_timeout_ms);
  while ((end = find_head_end(c.buf)) == 0) {
    if (c.buf.size() > p.head.max_head_bytes) {
      write_refusal(c.fd, 431,
                    "the request head is over " + std::to_string(p.head.max_head_bytes) + " bytes");
      return HeadWait::Refused;
    }
    if (!wait_readable(c.fd, deadline)) {
      if (!started) return HeadWait::Idle;
      write_refusal(
          c.fd, 408,
          "the request head did not arrive within " + std::to_string(p.head_timeout_ms) + " ms");
      return HeadWait::Refused;
    }
    if (fill(c, p.head.max_head_bytes + 1 - c.buf.size()) <= 0) return HeadWait::Idle;
    if (!started) {
      started = true;
      deadline = Clock::now() + std::chrono::milliseconds(p.head_timeout_ms);
    }
  }
  return HeadWait::Ready;
}

// The target of a checked head's request line (METHOD SP TARGET SP VERSION).
std::string request_target(const std::string& forwarded) {
  size_t from = forwarded.find(' ');
  if (from == std::string::npos) return "";
  size_t to = forwarded.find(' ', from + 1);
  return forwarded.substr(from + 1, to == std::string::npos ? to : to - from - 1);
}

int listen_socket(const addrinfo& ai, int backlog, std::string& error) {
  int fd = socket(ai.ai_family, ai.ai_socktype | SOCK_CLOEXEC, ai.ai_protocol);
  if (fd < 0) {
    error = std::strerror(errno);
    return -1;
  }
  int yes = 1;
  // SO_REUSEADDR lets a restarted server bind over TIME_WAIT connections but, unlike
  // SO_REUSEPORT (httplib's default), never lets a second server listen on the same port.
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);  // accepted sockets inherit it
  if (::bind(fd, ai.ai_addr, ai.ai_addrlen) != 0 || ::listen(fd, backlog) != 0) {
    error = std::strerror(errno);
    close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

// A thread per connection: slow, idle and streaming clients each hold only their own thread,
// never one a further client waits for (ConnectionParams::max_connections bounds them).
class ConnectionServer::Threads : public httplib::TaskQueue {
 public:
  void enqueue(std::function<void()> fn) override {
    {
      std::lock_guard lock(count_->mu);
      ++count_->running;
    }
    auto done = [count = count_] {
      std::lock_guard lock(count->mu);
      --count->running;
      count->cv.notify_all();
    };
    try {
      std::thread([fn, done] {
        fn();
        done();
      }).detach();
    } catch (const std::system_error&) {
      fn();  // no thread to be had: serve it here rather than leak the socket
      done();
    }
  }
  // After the accept loop ends (shutdown_all() has ended the connections): waits for them.
  void shutdown() override {
    std::unique_lock lock(count_->mu);
    count_->cv.wait_for(lock, std::chrono::seconds(10), [&] { return count_->running == 0; });
  }

 private:
  std::shared_ptr<ThreadCount> count_ = std::make_shared<ThreadCount>();
};

ConnectionServer::ConnectionServer(ConnectionParams params) : params_(params) {
  new_task_queue = [] { return new Threads(); };
  // A response that leaves part of its body unread ends the connection: say so in it.
  set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
    if (!t_request || t_request->discard_buffered_rest()) return;
    res.headers.erase("Keep-Alive");
    if (!res.has_header("Connection")) res.set_header("Connection", "close");
  });
}

ConnectionServer::~ConnectionServer() = default;

int ConnectionServer::bind_exclusive(const std::string& host, int port, std::string& error) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* list = nullptr;
  if (int rc = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &list); rc != 0) {
    error = gai_strerror(rc);
    return -1;
  }
  int fd = -1;
  for (addrinfo* ai = list; ai && fd < 0; ai = ai->ai_next) {
    fd = listen_socket(*ai, params_.listen_backlog, error);
  }
  freeaddrinfo(list);
  if (fd < 0) return -1;
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  svr_sock_ = fd;
  return addr.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&addr)->sin6_port)
                                    : ntohs(reinterpret_cast<sockaddr_in*>(&addr)->sin_port);
}

void ConnectionServer::shutdown_all() {
  // Not httplib's stop(), which does nothing before listen_after_bind() has started (a signal
  // right after bind would leave the server running): an invalid socket also stops a listen
  // that has not begun.
  socket_t sock = svr_sock_.exchange(INVALID_SOCKET);
  if (sock != INVALID_SOCKET) {
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
  }
  std::lock_guard lock(mu_);
  for (int fd : fds_) ::shutdown(fd, SHUT_RDWR);
}

bool ConnectionServer::process_and_close_socket(socket_t sock) {
  if (open_.fetch_add(1) >= params_.max_connections) {
    write_refusal(sock, 503, "the server has too many open connections; try again later");
  } else {
    {
      std::lock_guard lock(mu_);
      fds_.insert(sock);
    }
    serve(sock);
    std::lock_guard lock(mu_);
    fds_.erase(sock);
  }
  --open_;
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  return true;
}

void ConnectionServer::serve(int fd) {
  Connection c{fd, {}};
  for (int served = 0; served < params_.max_requests_per_connection; ++served) {
    if (svr_sock_ == INVALID_SOCKET) return;  // stopping
    size_t end = 0;
    HeadWait w = read_head(c, params_, end);
    if (w == HeadWait::Idle) return;
    RequestHead head =
        w == HeadWait::Ready
            ? parse_request_head(std::string_view(c.buf).substr(0, end), params_.head)
            : RequestHead{};
    if (w == HeadWait::Refused || head.status != 0) {
      if (w == HeadWait::Ready) write_refusal(fd, head.status, head.detail);
      linger_close(fd);
      return;
    }
    c.buf.erase(0, end);
    RequestStream stream(c, head, params_.body_timeout_ms);
    bool last =
        head.framing == BodyFraming::Chunked || served + 1 == params_.max_requests_per_connection;
    bool closed = false;
    t_request = &stream;
    bool ok = process_request(stream, last, closed, [&](httplib::Request& req) {
      if (!head.range.empty()) req.set_header(kRangeField, head.range);
    });
    t_request = nullptr;
    if (!ok || closed || last || stream.failed() || !stream.discard_buffered_rest()) {
      if (!stream.body_consumed() || stream.chunked()) linger_close(fd);
      return;
    }
  }
}

void ConnectionServer::answer_until(
    const std::atomic<bool>& done,
    const std::function<RawAnswer(const std::string&, const std::string&)>& answer) {
  ConnectionParams p = params_;
  p.idle_timeout_ms = p.head_timeout_ms = std::min(p.head_timeout_ms, 1000);
  while (!done.load()) {
    int lfd = svr_sock_;
    if (lfd == INVALID_SOCKET) return;  // shut down
    pollfd pf{lfd, POLLIN, 0};
    if (poll(&pf, 1, 50) <= 0) continue;
    int fd = accept4(lfd, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    timeval send_timeout{1, 0};  // the answer is small; a client that does not read loses it
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &send_timeout, sizeof send_timeout);
    Connection c{fd, {}};
    size_t end = 0;
    if (read_head(c, p, end) == HeadWait::Ready) {
      std::string_view text = std::string_view(c.buf).substr(0, end);
      RequestHead head = parse_request_head(text, p.head);
      if (head.status != 0) {
        write_refusal(fd, head.status, head.detail);
      } else {
        write_answer(fd, answer(head.method, request_target(head.forwarded)));
      }
    }
    linger_close(fd);
    ::close(fd);
  }
}

bool current_peer_closed() {
  if (!t_request) return false;
  pollfd p{t_request->fd(), POLLIN | POLLRDHUP, 0};
  if (poll(&p, 1, 0) <= 0) return false;
  if (p.revents & (POLLERR | POLLHUP | POLLRDHUP)) return true;
  char b;
  return recv(t_request->fd(), &b, 1, MSG_PEEK | MSG_DONTWAIT) == 0;
}

}  // namespace stipple::server::http
