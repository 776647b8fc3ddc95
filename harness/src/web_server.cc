#include "web_server.h"

#include <httplib.h>
#include <sys/socket.h>

#include <csignal>
#include <exception>

#include "gist/common/strings.h"

namespace gist::harness {
namespace {

void Send(const WebResponse& w, httplib::Response& res) {
  res.status = w.status;
  res.set_content(w.body, w.content_type.c_str());
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Referrer-Policy", "no-referrer");
  res.set_header("Content-Security-Policy",
                 "default-src 'self'; img-src 'self' data:; "
                 "frame-ancestors 'none'; base-uri 'none'; form-action 'self'");
  if (w.content_type == "application/json")
    res.set_header("Cache-Control", "no-store");
}

httplib::Server* g_server = nullptr;

void StopOnSignal(int) {
  if (g_server) g_server->stop();
}

}  // namespace

void MountWebApp(const WebApp& app,
                 const ServerLimits& limits,
                 httplib::Server* server) {
  const int threads = limits.threads;
  server->new_task_queue = [threads] {
    return new httplib::ThreadPool(static_cast<size_t>(threads));
  };
  server->set_payload_max_length(static_cast<size_t>(limits.max_body_bytes));
  server->set_read_timeout(limits.read_timeout_s, 0);
  // httplib gives a keep-alive connection its worker thread until it closes:
  // a bounded number of requests and a short idle time keep connections
  // beyond the pool's size from starving.
  server->set_keep_alive_max_count(100);
  server->set_keep_alive_timeout(2);
  // Without it, Nagle's algorithm meets the client's delayed ACK and every
  // keep-alive answer after the first waits ~40 ms.
  server->set_tcp_nodelay(true);
  // SO_REUSEADDR only: httplib's default also sets SO_REUSEPORT, which lets
  // a second process bind the same port and take half of its connections.
  server->set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  const auto handler = [&app](const httplib::Request& req,
                              httplib::Response& res) {
    WebRequest w;
    w.method = req.method;
    w.path = req.path;
    for (const auto& [k, v] : req.params) w.params.emplace_back(k, v);
    w.content_type = req.get_header_value("Content-Type");
    w.body = req.body;
    Send(app.Handle(w), res);
  };
  // Every path of every method goes to the app, which knows its few files
  // and endpoints; nothing is served from the file system.
  server->Get(".*", handler);
  server->Post(".*", handler);
  server->Put(".*", handler);
  server->Patch(".*", handler);
  server->Delete(".*", handler);
  server->Options(".*", handler);
  // httplib's own refusals (a malformed request line, a body or URI too
  // large) get a JSON body too.
  server->set_error_handler(httplib::Server::HandlerWithResponse(
      [](const httplib::Request&, httplib::Response& res) {
        if (!res.body.empty())
          return httplib::Server::HandlerResponse::Unhandled;
        const char* message = res.status == 413   ? "request body too large"
                              : res.status == 414 ? "request URI too long"
                              : res.status == 404 ? "not found"
                              : res.status == 405 ? "method not allowed"
                                                  : "bad request";
        Send(JsonError(res.status, message), res);
        return httplib::Server::HandlerResponse::Handled;
      }));
  server->set_exception_handler([](const httplib::Request&,
                                   httplib::Response& res,
                                   std::exception_ptr ep) {
    std::string what = "internal error";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what += std::string(": ") + e.what();
    } catch (...) {
    }
    Send(JsonError(500, what), res);
  });
}

Status ServeUntilSignal(const WebApp& app,
                        const ServerLimits& limits,
                        const std::string& host,
                        int port,
                        const std::function<void(int port)>& on_bound) {
  httplib::Server server;
  MountWebApp(app, limits, &server);
  if (port == 0) {
    port = server.bind_to_any_port(host);
    if (port < 0)
      return MakeError(ErrorCode::kIo, "--host " + host + ": cannot bind");
  } else if (!server.bind_to_port(host, port)) {
    return MakeError(ErrorCode::kIo,
                     StrFormat("--host %s --port %d: cannot bind (in use, or "
                               "not an address of this machine)",
                               host.c_str(),
                               port));
  }
  on_bound(port);
  g_server = &server;
  std::signal(SIGINT, StopOnSignal);
  std::signal(SIGTERM, StopOnSignal);
  const bool ok = server.listen_after_bind();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  g_server = nullptr;
  if (!ok) return MakeError(ErrorCode::kIo, "the server stopped on an error");
  return {};
}

}  // namespace gist::harness
