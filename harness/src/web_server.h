// The HTTP layer of `gist serve` (cpp-httplib): every request is turned into
// a WebRequest, answered by WebApp::Handle on httplib's thread pool, and its
// WebResponse sent back with security headers (no sniffing, a same-origin
// content security policy, no caching of API answers).
//
//   httplib::Server server;
//   MountWebApp(*app, limits, &server);
//   server.listen("127.0.0.1", 8080);
#pragma once

#include <cstdint>

#include "web_app.h"

namespace httplib {
class Server;
}

namespace gist::harness {

struct ServerLimits {
  // Request bodies above this are refused (413) before they are read.
  int64_t max_body_bytes = 16 << 20;
  // Worker threads of httplib's pool. Range [1, 256].
  int threads = 8;
  // Seconds a connection may idle or take to send a request.
  int read_timeout_s = 5;
};

// Routes every method and path of `server` to `app` (which must outlive it).
void MountWebApp(const WebApp& app,
                 const ServerLimits& limits,
                 httplib::Server* server);

}  // namespace gist::harness
