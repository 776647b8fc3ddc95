// A raw-socket HTTP/1.1 client for the tests of gist serve's server
// (web_server.h), so that each byte a client sends, and when, is the test's;
// and a server run on its own thread. Every wait is bounded by a deadline.
//
//   test_support::RunningServer server(app, limits);
//   int fd = test_support::Connect(server.port());
//   test_support::SendAll(fd, "GET /api/map HTTP/1.1\r\n\r\n");
//   auto answers = test_support::ReadAnswers(fd, 1, deadline);
#pragma once

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "gist/common/status.h"
#include "web_server.h"

namespace gist::test_support {

using Clock = std::chrono::steady_clock;

// A socket connected to 127.0.0.1:port, from `source` (another loopback
// address stands for another client), or -1.
inline int Connect(int port, const char* source = nullptr) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  if (source) {
    sockaddr_in from{};
    from.sin_family = AF_INET;
    ::inet_pton(AF_INET, source, &from.sin_addr);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&from), sizeof(from)) != 0) {
      ::close(fd);
      return -1;
    }
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(port));
  ::inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&to), sizeof(to)) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

inline bool SendAll(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n <= 0) return false;
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return true;
}

// Appends what arrives within `wait_ms` to *into; false once the server has
// closed (or reset) the connection.
inline bool ReadSome(int fd, std::string* into, int wait_ms) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, wait_ms) <= 0) return true;
  char buffer[65536];
  const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
  if (n <= 0) return false;
  into->append(buffer, static_cast<size_t>(n));
  return true;
}

struct Answer {
  int status = 0;
  std::string head;  // status line and fields
  std::string body;
  bool HasField(const std::string& line) const {
    return head.find("\r\n" + line + "\r\n") != std::string::npos;
  }
};

// The first complete answer at the start of *stream (consumed), or none.
inline std::optional<Answer> TakeAnswer(std::string* stream) {
  const size_t end = stream->find("\r\n\r\n");
  if (end == std::string::npos) return std::nullopt;
  Answer a;
  a.head = stream->substr(0, end + 2);
  a.status = std::atoi(a.head.c_str() + 9);
  size_t length = 0;
  if (const size_t at = a.head.find("\r\nContent-Length: ");
      at != std::string::npos)
    length = std::stoul(a.head.substr(at + 18));
  if (stream->size() < end + 4 + length) return std::nullopt;
  a.body = stream->substr(end + 4, length);
  stream->erase(0, end + 4 + length);
  return a;
}

// Up to `count` answers read from fd before `deadline` or the close.
inline std::vector<Answer> ReadAnswers(int fd,
                                       size_t count,
                                       Clock::time_point deadline) {
  std::vector<Answer> answers;
  std::string stream;
  bool open = true;
  while (answers.size() < count) {
    if (auto a = TakeAnswer(&stream)) {
      answers.push_back(std::move(*a));
      continue;
    }
    if (!open || Clock::now() >= deadline) break;
    open = ReadSome(fd, &stream, 50);
  }
  return answers;
}

// What the server sent before it closed the connection, or "<open>" when
// it was still open at the deadline.
inline std::string ReadUntilClosed(int fd, Clock::time_point deadline) {
  std::string got;
  while (Clock::now() < deadline)
    if (!ReadSome(fd, &got, 50)) return got;
  return "<open>";
}

// A server on an ephemeral loopback port, run on its own thread.
class RunningServer {
 public:
  RunningServer(const harness::WebApp& app,
                const harness::ServerLimits& limits) {
    auto bound = harness::WebServer::Bind(app, limits, "127.0.0.1", 0);
    GIST_CHECK(bound.has_value(), bound ? "" : bound.error().message);
    server_ = std::move(*bound);
    thread_ = std::thread([this] { status_ = server_->Run(); });
  }
  ~RunningServer() {
    server_->Stop();
    thread_.join();
    EXPECT_TRUE(status_) << status_.error().message;
  }
  int port() const { return server_->port(); }
  harness::ServerCounters counters() const { return server_->counters(); }

 private:
  std::unique_ptr<harness::WebServer> server_;
  Status status_;
  std::thread thread_;
};

}  // namespace gist::test_support
