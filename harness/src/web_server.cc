#include "web_server.h"

#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <exception>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "gist/common/strings.h"
#include "http_request.h"

namespace gist::harness {
namespace {

using Clock = std::chrono::steady_clock;

constexpr HttpHeadLimits kHeadLimits{};
// After a closing answer the unread rest of the request is drained for this
// long: closing a socket with unread bytes resets the connection, and a
// reset can make the client drop the answer before reading it.
constexpr std::chrono::seconds kLinger{2};
// Deadlines are checked this often, so they hold to within this.
constexpr std::chrono::milliseconds kTick{100};
// Bytes one read of one connection takes before others get their turn.
constexpr size_t kReadChunkBytes = 64 * 1024;
constexpr size_t kReadTurnBytes = 256 * 1024;

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(s));
}

const char* Reason(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 201:
      return "Created";
    case 204:
      return "No Content";
    case 400:
      return "Bad Request";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 408:
      return "Request Timeout";
    case 413:
      return "Content Too Large";
    case 414:
      return "URI Too Long";
    case 415:
      return "Unsupported Media Type";
    case 417:
      return "Expectation Failed";
    case 422:
      return "Unprocessable Content";
    case 429:
      return "Too Many Requests";
    case 431:
      return "Request Header Fields Too Large";
    case 500:
      return "Internal Server Error";
    case 501:
      return "Not Implemented";
    case 503:
      return "Service Unavailable";
    case 505:
      return "HTTP Version Not Supported";
    default:
      return status < 400 ? "OK" : "Error";
  }
}

// One answer's bytes: status line, headers (with the security headers every
// answer carries), and the body unless the request was HEAD.
std::string SerializeResponse(const WebResponse& w,
                              bool head_only,
                              bool keep_alive,
                              bool http10) {
  std::string out;
  out.reserve(w.body.size() + 512);
  out += StrFormat("HTTP/1.1 %d %s\r\n", w.status, Reason(w.status));
  out += "Content-Type: " + w.content_type + "\r\n";
  out += "Content-Length: " + std::to_string(w.body.size()) + "\r\n";
  out +=
      "X-Content-Type-Options: nosniff\r\n"
      "Referrer-Policy: no-referrer\r\n"
      "Content-Security-Policy: default-src 'self'; img-src 'self' data:; "
      "frame-ancestors 'none'; base-uri 'none'; form-action 'self'\r\n";
  if (w.content_type == "application/json")
    out += "Cache-Control: no-store\r\n";
  if (!keep_alive)
    out += "Connection: close\r\n";
  else if (http10)
    out += "Connection: keep-alive\r\n";
  out += "\r\n";
  if (!head_only) out += w.body;
  return out;
}

// The client address without its port, as a map key; an IPv4-mapped IPv6
// address counts as its IPv4 one.
std::string AddressKey(const sockaddr_storage& sa) {
  if (sa.ss_family == AF_INET) {
    const auto& a = reinterpret_cast<const sockaddr_in&>(sa);
    return std::string("4") +
           std::string(reinterpret_cast<const char*>(&a.sin_addr), 4);
  }
  if (sa.ss_family == AF_INET6) {
    const auto& a = reinterpret_cast<const sockaddr_in6&>(sa);
    const char* bytes = reinterpret_cast<const char*>(&a.sin6_addr);
    if (IN6_IS_ADDR_V4MAPPED(&a.sin6_addr))
      return std::string("4") + std::string(bytes + 12, 4);
    return std::string("6") + std::string(bytes, 16);
  }
  return "?";
}

Status CheckSeconds(const char* field, double value) {
  if (!(value > 0 && value <= 3600))
    return InvalidArgument(
        StrFormat("serve.%s = %g: must be in (0, 3600]", field, value));
  return {};
}

Status CheckCount(const char* field, int64_t value, int64_t max) {
  if (value < 1 || value > max)
    return InvalidArgument(StrFormat("serve.%s = %lld: must be in [1, %lld]",
                                     field,
                                     static_cast<long long>(value),
                                     static_cast<long long>(max)));
  return {};
}

}  // namespace

Status ServerLimits::Validate() const {
  GIST_RETURN_IF_ERROR(
      CheckCount("max_body_bytes", max_body_bytes, int64_t{1} << 40));
  GIST_RETURN_IF_ERROR(CheckCount("threads", threads, 256));
  GIST_RETURN_IF_ERROR(CheckSeconds("header_timeout_s", header_timeout_s));
  GIST_RETURN_IF_ERROR(CheckSeconds("body_timeout_s", body_timeout_s));
  GIST_RETURN_IF_ERROR(CheckSeconds("idle_timeout_s", idle_timeout_s));
  GIST_RETURN_IF_ERROR(CheckSeconds("write_timeout_s", write_timeout_s));
  GIST_RETURN_IF_ERROR(CheckCount("max_connections", max_connections, 65536));
  GIST_RETURN_IF_ERROR(CheckCount(
      "max_connections_per_address", max_connections_per_address, 65536));
  return {};
}

struct WebServer::Impl {
  // Where a connection is in its request/answer cycle.
  enum class Phase {
    kIdle,       // waiting for the first byte of a request (or sending the
                 // answer to the last one)
    kHead,       // the head is arriving (header deadline)
    kBody,       // the body is arriving (body deadline)
    kClosing,    // sending a last answer, then lingering
    kLingering,  // written side shut; unread bytes are drained, then close
  };

  // A connection is touched by one serving thread at a time: its socket is
  // armed EPOLLONESHOT, so the thread an event went to has it alone until it
  // arms it again (or frees it). The timer thread only reads the watched
  // deadline and shuts the socket past it, under registry_mutex.
  struct Connection {
    int fd = -1;
    std::string address;
    Phase phase = Phase::kIdle;
    Clock::time_point phase_deadline;  // of kIdle, kHead, kBody, kLingering
    Clock::time_point write_deadline;  // while `out` is not empty
    std::string in;                    // received, not yet consumed
    size_t scanned = 0;                // of the head in `in`
    HttpRequestHead head;              // kBody
    std::string out;                   // answers being sent, in order
    size_t sent = 0;                   // bytes of `out` already sent
    bool peer_closed = false;          // read the client's end
    bool hung_up = false;              // epoll said the client shut its side
    bool dead = false;                 // to be freed by its thread
    // For the timer: the deadline in force while the socket is armed
    // (steady-clock nanoseconds), whether passing it only ends the
    // connection (idle, lingering, an unread answer) or earns a 408 (head,
    // body), and whether the timer has shut the socket for it.
    std::atomic<int64_t> watched_deadline_ns{0};
    std::atomic<bool> close_on_expiry{false};
    std::atomic<bool> expired{false};
  };

  struct Counters {
    std::atomic<int64_t> connections_accepted{0};
    std::atomic<int64_t> refused_per_address{0};
    std::atomic<int64_t> refused_capacity{0};
    std::atomic<int64_t> requests_answered{0};
    std::atomic<int64_t> requests_refused{0};
    std::atomic<int64_t> header_timeouts{0};
    std::atomic<int64_t> body_timeouts{0};
    std::atomic<int64_t> idle_closes{0};
    std::atomic<int64_t> write_timeouts{0};
  };

  Impl(const WebApp& a, const ServerLimits& l) : app(a), limits(l) {}
  ~Impl();

  Status Run();
  void Stop();
  Status ServeLoop();
  void TimerLoop();

  void AcceptAll(std::vector<char>& buffer);
  void RefuseAtAccept(int fd,
                      int status,
                      const char* message,
                      std::vector<char>& buffer);
  void OnEvent(Connection& c, uint32_t events, std::vector<char>& buffer);
  void Expire(Connection& c, Clock::time_point now);
  bool Read(Connection& c, std::vector<char>& buffer);
  bool Advance(Connection& c, Clock::time_point now);
  bool Write(Connection& c, Clock::time_point now);
  void Refuse(Connection& c,
              int status,
              const std::string& message,
              Clock::time_point now);
  void Send(Connection& c, std::string bytes, Clock::time_point now);
  void Answer(Connection& c);
  void Close(Connection& c);
  void Free(Connection* c);
  void Arm(Connection& c);
  size_t ReadBound(const Connection& c) const;

  const WebApp& app;
  const ServerLimits limits;
  int listen_fd = -1;
  int epoll_fd = -1;
  int wake_fd = -1;  // eventfd: Stop was called
  int port = 0;
  std::atomic<bool> stop_requested{false};
  std::atomic<bool> accept_paused{false};
  Counters counters;

  // Every open connection, for the timer, the caps and the final close.
  std::mutex registry_mutex;
  std::unordered_map<Connection*, std::unique_ptr<Connection>> registry;
  std::unordered_map<std::string, int> per_address;

  std::mutex timer_mutex;
  std::condition_variable timer_cv;
  bool timer_stop = false;
};

namespace {

int64_t Nanoseconds(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             t.time_since_epoch())
      .count();
}

}  // namespace

WebServer::Impl::~Impl() {
  for (auto& [key, c] : registry) ::close(c->fd);
  if (listen_fd >= 0) ::close(listen_fd);
  if (epoll_fd >= 0) ::close(epoll_fd);
  if (wake_fd >= 0) ::close(wake_fd);
}

void WebServer::Impl::Stop() {
  stop_requested.store(true);
  const uint64_t one = 1;
  // Nothing to do when the eventfd's counter is full: a wake-up is pending.
  [[maybe_unused]] const ssize_t n = ::write(wake_fd, &one, sizeof(one));
}

Status WebServer::Impl::Run() {
  std::vector<std::thread> threads;
  std::vector<Status> statuses(static_cast<size_t>(limits.threads));
  for (int i = 1; i < limits.threads; ++i)
    threads.emplace_back([this, &statuses, i] {
      statuses[static_cast<size_t>(i)] = ServeLoop();
    });
  std::thread timer([this] { TimerLoop(); });
  statuses[0] = ServeLoop();
  // One thread's epoll failure stops them all.
  Stop();
  for (auto& t : threads) t.join();
  {
    std::lock_guard<std::mutex> lock(timer_mutex);
    timer_stop = true;
  }
  timer_cv.notify_all();
  timer.join();
  {
    std::lock_guard<std::mutex> lock(registry_mutex);
    for (auto& [key, c] : registry) ::close(c->fd);
    registry.clear();
    per_address.clear();
  }
  for (Status& s : statuses)
    if (!s) return s;
  return {};
}

Status WebServer::Impl::ServeLoop() {
  std::vector<char> buffer(kReadChunkBytes);
  while (!stop_requested.load()) {
    // One event at a time: the thread that takes it serves that
    // connection; the others keep waiting for the rest.
    epoll_event ev{};
    const int n = ::epoll_wait(epoll_fd, &ev, 1, -1);
    if (n < 0 && errno != EINTR)
      return IoError(std::string("gist serve: epoll_wait: ") +
                     std::strerror(errno));
    if (n <= 0 || ev.data.ptr == &wake_fd) continue;
    if (ev.data.ptr == &listen_fd) {
      AcceptAll(buffer);
      continue;
    }
    OnEvent(*static_cast<Connection*>(ev.data.ptr), ev.events, buffer);
  }
  return {};
}

void WebServer::Impl::TimerLoop() {
  std::unique_lock<std::mutex> lock(timer_mutex);
  while (!timer_stop) {
    timer_cv.wait_for(lock, kTick);
    if (accept_paused.exchange(false)) {
      epoll_event ev{};
      ev.events = EPOLLIN | EPOLLONESHOT;
      ev.data.ptr = &listen_fd;
      ::epoll_ctl(epoll_fd, EPOLL_CTL_MOD, listen_fd, &ev);
    }
    const int64_t now = Nanoseconds(Clock::now());
    std::lock_guard<std::mutex> registry_lock(registry_mutex);
    for (auto& [key, c] : registry)
      // Shutting the socket wakes its connection (EOF, or a hang-up), and
      // its thread, seeing `expired`, answers 408 or closes.
      if (now >= c->watched_deadline_ns.load() && !c->expired.exchange(true))
        ::shutdown(c->fd, c->close_on_expiry.load() ? SHUT_RDWR : SHUT_RD);
  }
}

void WebServer::Impl::AcceptAll(std::vector<char>& buffer) {
  // A bounded batch per turn, so that a flood of connections does not
  // starve the open ones; then the listening socket is armed again.
  for (int i = 0; i < 64; ++i) {
    sockaddr_storage sa{};
    socklen_t length = sizeof(sa);
    const int fd = ::accept4(listen_fd,
                             reinterpret_cast<sockaddr*>(&sa),
                             &length,
                             SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS ||
          errno == ENOMEM) {
        // Out of descriptors: new connections wait in the kernel's queue
        // until the timer arms the listening socket again.
        accept_paused.store(true);
        return;
      }
      break;
    }
    auto c = std::make_unique<Connection>();
    c->fd = fd;
    c->address = AddressKey(sa);
    {
      std::lock_guard<std::mutex> lock(registry_mutex);
      if (static_cast<int64_t>(registry.size()) >= limits.max_connections) {
        counters.refused_capacity.fetch_add(1);
        RefuseAtAccept(
            fd, 503, "too many connections: try again later", buffer);
        continue;
      }
      int& count = per_address[c->address];
      if (count >= limits.max_connections_per_address) {
        counters.refused_per_address.fetch_add(1);
        RefuseAtAccept(
            fd, 429, "too many connections from this address", buffer);
        continue;
      }
      ++count;
      const int yes = 1;
      // Without it, Nagle's algorithm meets the client's delayed ACK and
      // every keep-alive answer after the first waits ~40 ms.
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
      c->phase_deadline = Clock::now() + Seconds(limits.idle_timeout_s);
      c->watched_deadline_ns.store(Nanoseconds(c->phase_deadline));
      c->close_on_expiry.store(true);
      counters.connections_accepted.fetch_add(1);
      Connection* raw = c.get();
      registry.emplace(raw, std::move(c));
      // Last: from here on another thread may have it.
      epoll_event ev{};
      ev.events = EPOLLIN | EPOLLRDHUP | EPOLLONESHOT;
      ev.data.ptr = raw;
      if (::epoll_ctl(epoll_fd, EPOLL_CTL_ADD, fd, &ev) != 0) {
        if (--per_address[raw->address] <= 0) per_address.erase(raw->address);
        registry.erase(raw);
        ::close(fd);
      }
    }
  }
  epoll_event ev{};
  ev.events = EPOLLIN | EPOLLONESHOT;
  ev.data.ptr = &listen_fd;
  if (!accept_paused.load())
    ::epoll_ctl(epoll_fd, EPOLL_CTL_MOD, listen_fd, &ev);
}

void WebServer::Impl::RefuseAtAccept(int fd,
                                     int status,
                                     const char* message,
                                     std::vector<char>& buffer) {
  // Best effort, without waiting: take what the client already sent (so
  // that the close is not a reset), answer, close.
  [[maybe_unused]] const ssize_t r =
      ::recv(fd, buffer.data(), buffer.size(), MSG_DONTWAIT);
  const std::string bytes =
      SerializeResponse(JsonError(status, message), false, false, false);
  [[maybe_unused]] const ssize_t n =
      ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::shutdown(fd, SHUT_WR);
  ::close(fd);
}

size_t WebServer::Impl::ReadBound(const Connection& c) const {
  // A body is read whole; beyond the request at hand, at most one head's
  // worth of pipelined bytes is held, then TCP pushes back.
  const size_t beyond = kHeadLimits.max_head_bytes + 1;
  if (c.phase == Phase::kBody)
    return static_cast<size_t>(c.head.content_length) + beyond;
  return beyond;
}

bool WebServer::Impl::Read(Connection& c, std::vector<char>& buffer) {
  const bool discard =
      c.phase == Phase::kClosing || c.phase == Phase::kLingering;
  size_t taken = 0;
  // Level-triggered: what is left after this turn brings another event.
  while (taken < kReadTurnBytes && (discard || c.in.size() < ReadBound(c))) {
    const size_t want =
        discard ? buffer.size()
                : std::min(buffer.size(), ReadBound(c) - c.in.size());
    const ssize_t r = ::recv(c.fd, buffer.data(), want, 0);
    if (r > 0) {
      if (!discard) c.in.append(buffer.data(), static_cast<size_t>(r));
      taken += static_cast<size_t>(r);
      if (static_cast<size_t>(r) < want) return true;  // took all there was
      continue;
    }
    if (r == 0) {
      c.peer_closed = true;
      return true;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return true;
    return false;  // reset or another socket error
  }
  return true;
}

void WebServer::Impl::Send(Connection& c,
                           std::string bytes,
                           Clock::time_point now) {
  if (c.out.empty()) {
    c.write_deadline = now + Seconds(limits.write_timeout_s);
    c.out = std::move(bytes);
  } else {
    c.out += bytes;
  }
}

void WebServer::Impl::Refuse(Connection& c,
                             int status,
                             const std::string& message,
                             Clock::time_point now) {
  counters.requests_refused.fetch_add(1);
  Send(c,
       SerializeResponse(JsonError(status, message), false, false, false),
       now);
  c.phase = Phase::kClosing;
  c.in.clear();
}

void WebServer::Impl::Answer(Connection& c) {
  WebRequest request;
  request.method = c.head.method;
  request.path = std::move(c.head.path);
  request.params = std::move(c.head.params);
  request.content_type = std::string(c.head.Header("content-type"));
  const auto length = static_cast<size_t>(c.head.content_length);
  if (c.in.size() == length) {
    request.body = std::move(c.in);
    c.in.clear();
  } else {
    request.body = c.in.substr(0, length);
    c.in.erase(0, length);
  }
  WebResponse response;
  try {
    response = app.Handle(request);
  } catch (const std::exception& e) {
    response = JsonError(500, std::string("internal error: ") + e.what());
  } catch (...) {
    response = JsonError(500, "internal error");
  }
  counters.requests_answered.fetch_add(1);
  const bool keep_alive = c.head.keep_alive;
  // The write deadline starts once the answer is ready.
  Send(c,
       SerializeResponse(response,
                         c.head.method == "HEAD",
                         keep_alive,
                         c.head.minor_version == 0),
       Clock::now());
  c.phase = keep_alive ? Phase::kIdle : Phase::kClosing;
}

bool WebServer::Impl::Advance(Connection& c, Clock::time_point now) {
  switch (c.phase) {
    case Phase::kIdle:
      // The next request waits until the last answer is out: answers go
      // in order, and a client that does not read gets no more work done.
      if (!c.out.empty()) return false;
      if (c.in.empty()) {
        if (c.peer_closed) Close(c);
        return false;
      }
      c.phase = Phase::kHead;
      c.scanned = 0;
      c.phase_deadline = now + Seconds(limits.header_timeout_s);
      return true;
    case Phase::kHead: {
      HttpHeadParse p = ParseHttpHead(c.in, c.scanned, kHeadLimits);
      if (p.outcome == HttpHeadOutcome::kIncomplete) {
        c.scanned = p.scanned;
        if (c.peer_closed) Close(c);
        return false;
      }
      if (p.outcome == HttpHeadOutcome::kRefused) {
        Refuse(c, p.status, p.message, now);
        return true;
      }
      c.head = std::move(p.head);
      c.in.erase(0, p.head_bytes);
      if (c.head.content_length > limits.max_body_bytes) {
        Refuse(c,
               413,
               StrFormat("request body too large (the limit is %lld bytes)",
                         static_cast<long long>(limits.max_body_bytes)),
               now);
        return true;
      }
      if (c.head.expect_continue && c.head.content_length > 0 &&
          static_cast<int64_t>(c.in.size()) < c.head.content_length)
        Send(c, "HTTP/1.1 100 Continue\r\n\r\n", now);
      c.phase = Phase::kBody;
      c.phase_deadline = now + Seconds(limits.body_timeout_s);
      return true;
    }
    case Phase::kBody:
      if (static_cast<int64_t>(c.in.size()) < c.head.content_length) {
        if (c.peer_closed) Close(c);
        return false;
      }
      Answer(c);
      return true;
    case Phase::kClosing:
      return false;
    case Phase::kLingering:
      if (c.peer_closed) Close(c);
      return false;
  }
  return false;
}

bool WebServer::Impl::Write(Connection& c, Clock::time_point now) {
  while (c.sent < c.out.size()) {
    const ssize_t w = ::send(
        c.fd, c.out.data() + c.sent, c.out.size() - c.sent, MSG_NOSIGNAL);
    if (w > 0) {
      c.sent += static_cast<size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return false;
    Close(c);  // the client is gone
    return false;
  }
  c.out.clear();
  c.sent = 0;
  if (c.phase == Phase::kClosing) {
    ::shutdown(c.fd, SHUT_WR);
    c.phase = Phase::kLingering;
    c.phase_deadline = now + kLinger;
  } else if (c.phase == Phase::kIdle) {
    c.phase_deadline = now + Seconds(limits.idle_timeout_s);
  }
  return true;
}

void WebServer::Impl::Expire(Connection& c, Clock::time_point now) {
  if (!c.out.empty()) {
    counters.write_timeouts.fetch_add(1);
    Close(c);
    return;
  }
  switch (c.phase) {
    case Phase::kIdle:
      counters.idle_closes.fetch_add(1);
      Close(c);
      break;
    case Phase::kHead:
      counters.header_timeouts.fetch_add(1);
      Refuse(c,
             408,
             StrFormat("request head not complete within %g s",
                       limits.header_timeout_s),
             now);
      break;
    case Phase::kBody:
      counters.body_timeouts.fetch_add(1);
      Refuse(c,
             408,
             StrFormat("request body not complete within %g s",
                       limits.body_timeout_s),
             now);
      break;
    case Phase::kClosing:
    case Phase::kLingering:
      Close(c);
      break;
  }
}

void WebServer::Impl::OnEvent(Connection& c,
                              uint32_t events,
                              std::vector<char>& buffer) {
  Clock::time_point now = Clock::now();
  if (c.expired.exchange(false)) Expire(c, now);
  if (events & EPOLLERR) Close(c);  // reset
  if (events & (EPOLLRDHUP | EPOLLHUP)) c.hung_up = true;
  if (!c.dead && (events & (EPOLLIN | EPOLLRDHUP | EPOLLHUP | EPOLLERR)) &&
      !c.peer_closed &&
      (c.phase == Phase::kClosing || c.phase == Phase::kLingering ||
       c.in.size() < ReadBound(c)) &&
      !Read(c, buffer))
    Close(c);
  for (bool changed = true; changed && !c.dead; now = Clock::now()) {
    changed = Advance(c, now);
    if (!c.dead && !c.out.empty()) changed |= Write(c, now);
  }
  // Nothing left to wait for once the client has gone and nothing is
  // being sent.
  if (!c.dead && c.peer_closed && c.out.empty()) Close(c);
  if (c.dead)
    Free(&c);
  else
    Arm(c);
}

void WebServer::Impl::Arm(Connection& c) {
  // The deadline the timer watches until the next event.
  const bool writing = !c.out.empty();
  c.watched_deadline_ns.store(
      Nanoseconds(writing ? c.write_deadline : c.phase_deadline));
  c.close_on_expiry.store(writing || c.phase == Phase::kIdle ||
                          c.phase == Phase::kLingering);
  epoll_event ev{};
  // Level-triggered: a hang-up already seen would fire at once again.
  ev.events = (writing ? EPOLLOUT : EPOLLIN) | EPOLLONESHOT |
              (c.hung_up ? 0u : static_cast<uint32_t>(EPOLLRDHUP));
  ev.data.ptr = &c;
  if (::epoll_ctl(epoll_fd, EPOLL_CTL_MOD, c.fd, &ev) != 0) {
    Close(c);
    Free(&c);
  }
}

void WebServer::Impl::Close(Connection& c) { c.dead = true; }

void WebServer::Impl::Free(Connection* c) {
  std::unique_ptr<Connection> owned;
  {
    // Out of the registry first, then closed: the timer shuts sockets under
    // this lock, so never one whose descriptor was reused.
    std::lock_guard<std::mutex> lock(registry_mutex);
    if (auto it = per_address.find(c->address);
        it != per_address.end() && --it->second <= 0)
      per_address.erase(it);
    auto it = registry.find(c);
    if (it != registry.end()) {
      owned = std::move(it->second);
      registry.erase(it);
    }
  }
  ::close(c->fd);
}

WebServer::WebServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WebServer::~WebServer() = default;

int WebServer::port() const { return impl_->port; }
Status WebServer::Run() { return impl_->Run(); }
void WebServer::Stop() { impl_->Stop(); }

ServerCounters WebServer::counters() const {
  const Impl::Counters& c = impl_->counters;
  ServerCounters s;
  s.connections_accepted = c.connections_accepted.load();
  s.refused_per_address = c.refused_per_address.load();
  s.refused_capacity = c.refused_capacity.load();
  s.requests_answered = c.requests_answered.load();
  s.requests_refused = c.requests_refused.load();
  s.header_timeouts = c.header_timeouts.load();
  s.body_timeouts = c.body_timeouts.load();
  s.idle_closes = c.idle_closes.load();
  s.write_timeouts = c.write_timeouts.load();
  return s;
}

Result<std::unique_ptr<WebServer>> WebServer::Bind(const WebApp& app,
                                                   const ServerLimits& limits,
                                                   const std::string& host,
                                                   int port) {
  GIST_RETURN_IF_ERROR(limits.Validate());
  const auto cannot_bind = [&] {
    return port == 0 ? IoError("--host " + host + ": cannot bind")
                     : IoError(StrFormat("--host %s --port %d: cannot bind (in "
                                         "use, or not an address of this "
                                         "machine)",
                                         host.c_str(),
                                         port));
  };
  auto impl = std::make_unique<Impl>(app, limits);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (::getaddrinfo(host.empty() ? nullptr : host.c_str(),
                    std::to_string(port).c_str(),
                    &hints,
                    &found) != 0)
    return cannot_bind();
  for (addrinfo* a = found; a && impl->listen_fd < 0; a = a->ai_next) {
    const int fd = ::socket(
        a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) continue;
    // SO_REUSEADDR only: SO_REUSEPORT would let a second process bind the
    // same port and take half of its connections.
    const int yes = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 &&
        ::listen(fd, SOMAXCONN) == 0)
      impl->listen_fd = fd;
    else
      ::close(fd);
  }
  ::freeaddrinfo(found);
  if (impl->listen_fd < 0) return cannot_bind();
  sockaddr_storage bound{};
  socklen_t length = sizeof(bound);
  ::getsockname(impl->listen_fd, reinterpret_cast<sockaddr*>(&bound), &length);
  impl->port = ntohs(bound.ss_family == AF_INET6
                         ? reinterpret_cast<sockaddr_in6&>(bound).sin6_port
                         : reinterpret_cast<sockaddr_in&>(bound).sin_port);

  impl->epoll_fd = ::epoll_create1(EPOLL_CLOEXEC);
  impl->wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (impl->epoll_fd < 0 || impl->wake_fd < 0)
    return IoError(std::string("gist serve: ") + std::strerror(errno));
  epoll_event ev{};
  ev.events = EPOLLIN | EPOLLONESHOT;
  ev.data.ptr = &impl->listen_fd;
  ::epoll_ctl(impl->epoll_fd, EPOLL_CTL_ADD, impl->listen_fd, &ev);
  // Level-triggered and never read: once Stop wrote to it, every serving
  // thread sees it.
  ev.events = EPOLLIN;
  ev.data.ptr = &impl->wake_fd;
  ::epoll_ctl(impl->epoll_fd, EPOLL_CTL_ADD, impl->wake_fd, &ev);
  return std::unique_ptr<WebServer>(new WebServer(std::move(impl)));
}

namespace {

std::atomic<WebServer*> g_server{nullptr};

void StopOnSignal(int) {
  if (WebServer* s = g_server.load()) s->Stop();
}

// Room for max_connections sockets under the process's open-file limit,
// as far as its hard limit allows.
void RaiseOpenFileLimit(int max_connections) {
  rlimit rl{};
  if (::getrlimit(RLIMIT_NOFILE, &rl) != 0) return;
  const rlim_t wanted = static_cast<rlim_t>(max_connections) + 64;
  if (rl.rlim_cur >= wanted) return;
  rl.rlim_cur =
      rl.rlim_max == RLIM_INFINITY ? wanted : std::min(wanted, rl.rlim_max);
  ::setrlimit(RLIMIT_NOFILE, &rl);
}

}  // namespace

Status ServeUntilSignal(const WebApp& app,
                        const ServerLimits& limits,
                        const std::string& host,
                        int port,
                        const std::function<void(int port)>& on_bound) {
  GIST_ASSIGN_OR_RETURN(auto server, WebServer::Bind(app, limits, host, port));
  RaiseOpenFileLimit(limits.max_connections);
  on_bound(server->port());
  g_server.store(server.get());
  std::signal(SIGINT, StopOnSignal);
  std::signal(SIGTERM, StopOnSignal);
  Status served = server->Run();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  g_server.store(nullptr);
  return served;
}

}  // namespace gist::harness
