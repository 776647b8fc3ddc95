// The HTTP/1.1 layer of `gist serve`, event-driven: a pool of threads waits
// on one epoll set holding every connection, and the thread a ready socket
// goes to reads it, runs WebApp::Handle once a request is complete, and
// writes the answer (leader/followers; each socket is armed one-shot, so one
// thread has it at a time). A connection costs a thread only while it is
// being served: idle keep-alive sockets and clients that trickle their
// request one byte at a time hold none. Each request must arrive within
// total deadlines (its head, then its body, not just an idle timeout; a
// timer thread enforces them), each client address may hold a bounded
// number of connections, and pipelined requests are answered one after the
// other, in order. Every method and path goes to the app; its WebResponse is
// sent with security headers (no sniffing, no referrer, a same-origin
// content security policy, no caching of JSON answers). The server's own
// refusals are JSON errors too: 400 malformed, 408 too slow, 413 body too
// large, 414 URI too long, 417, 429 too many connections from one address,
// 431 head too large, 501 chunked bodies, 503 too many connections, 505
// HTTP version.
//
//   ServeUntilSignal(*app, limits, "127.0.0.1", 8080, [](int port) {...});
// or, in-process (tests):
//   GIST_ASSIGN_OR_RETURN(auto server,
//                         WebServer::Bind(*app, limits, "127.0.0.1", 0));
//   std::thread t([&] { server->Run(); });
//   ... http://127.0.0.1:server->port()/ ...
//   server->Stop();
//   t.join();
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "gist/common/status.h"
#include "web_app.h"

namespace gist::harness {

struct ServerLimits {
  // Request bodies above this are refused (413) from their Content-Length,
  // before they are read. Range [1, 2^40].
  int64_t max_body_bytes = 16 << 20;
  // Threads that serve ready sockets and run WebApp::Handle: how many
  // requests are answered at once. Open connections cost no thread.
  // Range [1, 256].
  int threads = 32;
  // Seconds from a request's first byte until its head (request line and
  // header fields) is complete; past it the client gets 408 and the
  // connection closes, however steadily bytes trickle in. Range (0, 3600].
  double header_timeout_s = 10;
  // Seconds from the end of the head until the whole body has arrived (408
  // past it). A 16 MiB frame at 4 Mbit/s takes about 34 s. Range (0, 3600].
  double body_timeout_s = 60;
  // Seconds a keep-alive connection may wait for its next request (from the
  // end of the last answer, or from the connection's opening) before it is
  // closed without an answer. Range (0, 3600].
  double idle_timeout_s = 5;
  // Seconds to send one answer; a client that does not read it is cut off.
  // Range (0, 3600].
  double write_timeout_s = 30;
  // Open connections in all; one more is answered 503 and closed. Range
  // [1, 65536]; the process's open-file limit is raised to fit when it can
  // be (ServeUntilSignal), and past that limit new connections wait in the
  // kernel's accept queue.
  int max_connections = 1024;
  // Open connections from one client address (IPv4, or IPv6 without port);
  // one more is answered 429 and closed. A browser opens up to 6. Range
  // [1, 65536].
  int max_connections_per_address = 32;

  // InvalidArgument naming the field, e.g.
  // "serve.header_timeout_s = 0: must be in (0, 3600]" (NaN is refused).
  Status Validate() const;
};

// What the server did, counted since Bind (a snapshot: every counter only
// grows).
struct ServerCounters {
  int64_t connections_accepted = 0;  // kept, not refused
  int64_t refused_per_address = 0;   // 429: the address's cap was reached
  int64_t refused_capacity = 0;      // 503: max_connections was reached
  int64_t requests_answered = 0;     // by WebApp::Handle
  int64_t requests_refused = 0;      // 4xx/5xx of the server's own (bad
                                     // head, body too large, ...)
  int64_t header_timeouts = 0;       // 408: head not complete in time
  int64_t body_timeouts = 0;         // 408: body not complete in time
  int64_t idle_closes = 0;           // keep-alive connections closed idle
  int64_t write_timeouts = 0;        // answers the client did not read
};

class WebServer {
 public:
  // Validates `limits`, binds host:port (port 0: any free port) and listens
  // (SO_REUSEADDR, never SO_REUSEPORT: a second server cannot share the
  // port). Nothing is served until Run. `app` must outlive the server.
  // Errors: invalid limits (InvalidArgument naming the field); the address
  // cannot be resolved or bound (kIo, naming --host and --port).
  static Result<std::unique_ptr<WebServer>> Bind(const WebApp& app,
                                                 const ServerLimits& limits,
                                                 const std::string& host,
                                                 int port);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  // The bound port (the chosen one when Bind was given 0).
  int port() const;

  // Serves on the calling thread and limits.threads - 1 more (started and
  // joined here) until Stop. On return every connection is closed and every
  // thread joined. Errors: epoll itself failed (kIo). Call at most once.
  Status Run();

  // Makes Run return soon; requests being answered are finished but not
  // sent. Safe from any thread and from a signal handler (it only writes
  // to an eventfd), before or during Run.
  void Stop();

  ServerCounters counters() const;

 private:
  struct Impl;
  explicit WebServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Binds host:port (port 0: any free port), calls on_bound(port), then serves
// until SIGINT or SIGTERM. Errors: as WebServer::Bind and Run.
Status ServeUntilSignal(const WebApp& app,
                        const ServerLimits& limits,
                        const std::string& host,
                        int port,
                        const std::function<void(int port)>& on_bound);

}  // namespace gist::harness
