// The HTTP layer of `gist serve` (cpp-httplib): every request is turned into
// a WebRequest, answered by WebApp::Handle on httplib's thread pool, and its
// WebResponse sent back with security headers (no sniffing, a same-origin
// content security policy, no caching of API answers).
//
//   ServeUntilSignal(*app, limits, "127.0.0.1", 8080, [](int port) {...});
// or, in-process (tests):
//   httplib::Server server;
//   MountWebApp(*app, limits, &server);
//   int port = server.bind_to_any_port("127.0.0.1");
//   server.listen_after_bind();
// (Include <httplib.h> after Eigen: glibc's <resolv.h>, which it includes,
// defines a macro _res that breaks Eigen's headers.)
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "web_app.h"

namespace httplib {
class Server;
}

namespace gist::harness {

struct ServerLimits {
  // Request bodies above this are refused (413) before they are read.
  int64_t max_body_bytes = 16 << 20;
  // Worker threads of httplib's pool; each serves one connection at a time
  // (for its keep-alive requests), so more connections than threads wait.
  // Range [1, 256].
  int threads = 32;
  // Seconds a connection may idle or take to send a request.
  int read_timeout_s = 5;
};

// Routes every method and path of `server` to `app` (which must outlive it).
void MountWebApp(const WebApp& app,
                 const ServerLimits& limits,
                 httplib::Server* server);

// Binds host:port (port 0: any free port), calls on_bound(port), then serves
// until SIGINT or SIGTERM. Errors: the address cannot be bound, or the
// server stops on a socket error.
Status ServeUntilSignal(const WebApp& app,
                        const ServerLimits& limits,
                        const std::string& host,
                        int port,
                        const std::function<void(int port)>& on_bound);

}  // namespace gist::harness
