// `gist serve`'s request handling, apart from the socket: a WebRequest in, a
// WebResponse out, so every handler is testable without a server and the
// HTTP layer (web_server.h) only translates. One WebApp holds one map bundle,
// loaded once and read-only; Handle is const and safe to call from any number
// of threads at once (the localizer's labeller, which keeps state, is behind
// a mutex).
//
//   GIST_ASSIGN_OR_RETURN(auto app, WebApp::Create("out/map", {}));
//   WebResponse r = app->Handle({.method = "GET", .path = "/api/search",
//                                .params = {{"q", "basmati rice"}}});
//   r.status;  // 200; r.body is the JSON of `gist search --json`
//
// Endpoints (GET unless said):
//   /, /index.html, /app.js, /style.css  the page (embedded in the binary)
//   /map.png                             the occupancy map as a PNG
//   /api/map                             the map's size, frame, start and
//                                        zones (id → display name)
//   /api/search?q=Q[&from=X,Y]           gist search --json, routed from
//                                        the start (default: the map's start)
//   /api/route?to=PRODUCT[&from=X,Y]     gist route --to PRODUCT --json,
//                                        plus "steps": the instruction's
//                                        sentences
//   POST /api/localize                   a frame: image/jpeg or image/png
//                                        body, or JSON {"image_base64": ...}
//                                        or {"frame": N} (frame N of the
//                                        map's capture) → top-k poses
// Errors are JSON {"error": "..."} with 400 (bad parameter: missing,
// unknown, repeated, too long, not UTF-8), 404 (no such file or endpoint, no
// target), 405 (wrong method), 413 (body too large), 415 (body type), 422
// (a frame with no labels) and 503 (localization unavailable).
#pragma once

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "gist/bundle/map_bundle.h"
#include "gist/common/status.h"
#include "gist/semantic/ontology.h"
#include "gist/semantic/search.h"
#include "map_answers.h"

namespace gist::harness {

struct WebRequest {
  std::string method = "GET";
  std::string path = "/";
  // Decoded query parameters in order (repeats kept, so they can be refused).
  std::vector<std::pair<std::string, std::string>> params;
  std::string content_type;  // of the body
  std::string body;
};

struct WebResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

// True when `s` is well-formed UTF-8: no stray continuation bytes, no
// overlong forms, no surrogates (U+D800..DFFF), nothing above U+10FFFF.
bool IsValidUtf8(std::string_view s);

// {"error": message} as a response.
WebResponse JsonError(int status, std::string_view message);

class WebApp {
 public:
  struct Options {
    // Bytes of one query parameter's value (q, to, from) accepted; longer
    // ones are refused with 400 rather than truncated (search itself reads
    // at most 256 characters). Range [16, 65536].
    int max_param_bytes = 1024;
    // Bytes of a request body (a posted frame); the HTTP layer refuses
    // larger ones with 413 before reading them. Range [1024, 256 MiB].
    int64_t max_body_bytes = 16 << 20;
    // Search results per query. Range [1, 100].
    int max_results = 10;
    // Localization: the capture whose frames {"frame": N} names (default:
    // the map's own capture, from map.json), and the perception back ends
    // as `gist localize` takes them (auto: simulated for a rendered
    // capture).
    std::string capture_dir;
    std::string detector = "auto";
    std::string labeler = "auto";
    // Hypotheses returned by /api/localize. Range [1, 100].
    int localize_k = 5;

    // InvalidArgument naming the field, e.g.
    // "serve.max_results = 0: must be in [1, 100]".
    Status Validate() const;
  };

  // Loads the map bundle, the ontology (empty path: the shipped one) and the
  // start. Errors: invalid options, an unreadable bundle or ontology.
  static Result<std::unique_ptr<WebApp>> Create(
      const std::filesystem::path& map_dir,
      const Options& options,
      const std::filesystem::path& ontology = {});

  ~WebApp();

  WebResponse Handle(const WebRequest& request) const;

  const bundle::LoadedMap& map() const { return map_; }
  const RouteStart& start() const { return start_; }

 private:
  struct Localization;
  WebApp() = default;

  WebResponse Search(const WebRequest& r) const;
  WebResponse Route(const WebRequest& r) const;
  WebResponse Localize(const WebRequest& r) const;
  WebResponse MapInfo() const;

  std::filesystem::path map_dir_;
  Options options_;
  bundle::LoadedMap map_;
  std::unique_ptr<semantic::Ontology> ontology_;
  std::unique_ptr<semantic::ProductSearch> search_;
  std::vector<std::string> landmark_categories_;
  RouteStart start_;
  std::string map_png_;
  std::unique_ptr<Localization> localization_;
};

}  // namespace gist::harness
