// A tiny HTTP/1.1 server on 127.0.0.1 for the model back-end tests: it
// speaks just enough of the protocol for POST {path} with a Content-Length
// body, answers one connection at a time (Connection: close) from a handler
// the test gives, and counts the requests. Started by the constructor on a
// free port, stopped by the destructor.
//
//   LoopbackServer server([](const LoopbackServer::Request& r) {
//     return LoopbackServer::Reply{200, ChatCompletion("{\"x\": 1}")};
//   });
//   options.endpoint = server.url();  // "http://127.0.0.1:PORT"
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace gist::models::testing {

class LoopbackServer {
 public:
  struct Request {
    std::string method, path, body;
    std::vector<std::string> headers;  // "Name: value" lines as received
    int index = 0;                     // 0 for the first request
  };
  struct Reply {
    int status = 200;
    std::string body;
    std::vector<std::string> headers;  // extra "Name: value" lines
    int delay_ms = 0;                  // wait before answering
  };
  using Handler = std::function<Reply(const Request&)>;

  explicit LoopbackServer(Handler handler) : handler_(std::move(handler)) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    ::listen(fd_, 16);
    socklen_t len = sizeof(addr);
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] { Serve(); });
  }
  ~LoopbackServer() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  LoopbackServer(const LoopbackServer&) = delete;
  LoopbackServer& operator=(const LoopbackServer&) = delete;

  std::string url() const {
    return "http://127.0.0.1:" + std::to_string(port_);
  }
  int requests() const { return count_; }
  std::vector<Request> received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }

 private:
  void Serve() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const int c = ::accept(fd_, nullptr, nullptr);
      if (c < 0) continue;
      Handle(c);
      ::close(c);
    }
  }

  void Handle(int c) {
    std::string data;
    char buf[65536];
    size_t header_end = std::string::npos;
    size_t content_length = 0;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < deadline) {
      pollfd p{c, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) {
        if (stop_) return;
        continue;
      }
      const ssize_t n = ::recv(c, buf, sizeof(buf), 0);
      if (n <= 0) return;
      data.append(buf, static_cast<size_t>(n));
      if (header_end == std::string::npos) {
        header_end = data.find("\r\n\r\n");
        if (header_end != std::string::npos) {
          const std::string head = data.substr(0, header_end);
          std::string lower = head;
          for (char& ch : lower) ch = static_cast<char>(std::tolower(ch));
          const size_t k = lower.find("content-length:");
          if (k != std::string::npos)
            content_length = std::stoul(head.substr(k + 15));
        }
      }
      if (header_end != std::string::npos &&
          data.size() >= header_end + 4 + content_length)
        break;
    }
    if (header_end == std::string::npos) return;
    Request r;
    const std::string head = data.substr(0, header_end);
    size_t line_end = head.find("\r\n");
    const std::string first = head.substr(0, line_end);
    const size_t sp1 = first.find(' '), sp2 = first.find(' ', sp1 + 1);
    r.method = first.substr(0, sp1);
    r.path = first.substr(sp1 + 1, sp2 - sp1 - 1);
    while (line_end != std::string::npos && line_end < head.size()) {
      const size_t next = head.find("\r\n", line_end + 2);
      r.headers.push_back(head.substr(
          line_end + 2,
          next == std::string::npos ? std::string::npos : next - line_end - 2));
      line_end = next;
    }
    r.body = data.substr(header_end + 4, content_length);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      r.index = count_;
      received_.push_back(r);
    }
    ++count_;
    const Reply reply = handler_(r);
    if (reply.delay_ms > 0) {
      const auto until = std::chrono::steady_clock::now() +
                         std::chrono::milliseconds(reply.delay_ms);
      while (!stop_ && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::string out = "HTTP/1.1 " + std::to_string(reply.status) + " X\r\n" +
                      "Content-Type: application/json\r\n" +
                      "Content-Length: " + std::to_string(reply.body.size()) +
                      "\r\nConnection: close\r\n";
    for (const std::string& h : reply.headers) out += h + "\r\n";
    out += "\r\n" + reply.body;
    size_t sent = 0;
    while (sent < out.size()) {
      const ssize_t n =
          ::send(c, out.data() + sent, out.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return;
      sent += static_cast<size_t>(n);
    }
  }

  Handler handler_;
  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> count_{0};
  mutable std::mutex mutex_;
  std::vector<Request> received_;
  std::thread thread_;
};

// A chat-completions reply whose message content is `content`.
inline std::string ChatCompletion(const std::string& content) {
  return nlohmann::json{
      {"id", "chatcmpl-test"},
      {"object", "chat.completion"},
      {"choices",
       {{{"index", 0},
         {"message", {{"role", "assistant"}, {"content", content}}},
         {"finish_reason", "stop"}}}}}
      .dump();
}

// The text of the last user message of a request body (all its text parts).
inline std::string UserText(const std::string& body) {
  const auto j = nlohmann::json::parse(body);
  std::string text;
  for (const auto& m : j["messages"]) {
    if (m["role"] != "user") continue;
    text.clear();
    if (m["content"].is_string()) {
      text = m["content"];
    } else {
      for (const auto& p : m["content"])
        if (p["type"] == "text") text += p["text"].get<std::string>();
    }
  }
  return text;
}

}  // namespace gist::models::testing
