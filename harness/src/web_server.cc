#include "web_server.h"

#include <httplib.h>

#include <exception>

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
  server->set_keep_alive_max_count(1000);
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
  server->set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const char* message = res.status == 413   ? "request body too large"
                          : res.status == 414 ? "request URI too long"
                          : res.status == 404 ? "not found"
                          : res.status == 405 ? "method not allowed"
                                              : "bad request";
    Send(JsonError(res.status, message), res);
    return httplib::Server::HandlerResponse::Handled;
  });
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

}  // namespace gist::harness
