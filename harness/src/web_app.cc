#include "web_app.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "backends.h"
#include "gist/capture/capture.h"
#include "gist/common/strings.h"
#include "gist/instructions/instructions.h"
#include "gist/io/bounded_read.h"
#include "gist/localize/localizer.h"
#include "gist/localize/pose_map.h"
#include "gist/localize/text_encoder.h"
#include "gist/routing/route.h"
#include "gist_web_assets.h"  // generated: kWebAssets

namespace gist::harness {

namespace fs = std::filesystem;

bool IsValidUtf8(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    int extra = 0;
    uint32_t cp = 0;
    if (c >= 0xC2 && c <= 0xDF) {
      extra = 1;
      cp = c & 0x1F;
    } else if (c >= 0xE0 && c <= 0xEF) {
      extra = 2;
      cp = c & 0x0F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      extra = 3;
      cp = c & 0x07;
    } else {
      return false;  // a continuation byte, C0/C1 (overlong) or F5..FF
    }
    if (i + extra >= s.size()) return false;  // cut short
    for (int k = 1; k <= extra; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3F);
    }
    if ((extra == 2 && cp < 0x800) || (extra == 3 && cp < 0x10000) ||
        (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF)
      return false;
    i += extra + 1;
  }
  return true;
}

WebResponse JsonError(int status, std::string_view message) {
  // Replace: a message may quote the request's method or path, which no one
  // checked for UTF-8 (dump() would throw on them).
  return {status,
          "application/json",
          nlohmann::json{{"error", std::string(message)}}.dump(
              -1, ' ', false, nlohmann::json::error_handler_t::replace)};
}

namespace {

WebResponse Json(const nlohmann::json& j) {
  // Replace: answers echo the query, which was validated, but JSON text of
  // labels from a scan may carry any bytes.
  return {200,
          "application/json",
          j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)};
}

// "X,Y" in metres → a point; nullopt for anything else.
std::optional<Eigen::Vector2d> ParsePoint(const std::string& s) {
  const size_t comma = s.find(',');
  if (comma == std::string::npos || s.find(',', comma + 1) != std::string::npos)
    return std::nullopt;
  const std::string a = s.substr(0, comma), b = s.substr(comma + 1);
  char* end = nullptr;
  const double x = std::strtod(a.c_str(), &end);
  if (a.empty() || *end != '\0') return std::nullopt;
  const double y = std::strtod(b.c_str(), &end);
  if (b.empty() || *end != '\0') return std::nullopt;
  if (!std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
  return Eigen::Vector2d(x, y);
}

// The request's parameters checked against the endpoint's: every one known,
// none repeated, each valid UTF-8 and at most max_bytes long. The error
// response, or nullopt when they are fine.
std::optional<WebResponse> CheckParams(
    const WebRequest& r,
    std::initializer_list<std::string_view> allowed,
    int max_bytes) {
  std::vector<std::string_view> seen;
  for (const auto& [key, value] : r.params) {
    if (!IsValidUtf8(key))
      return JsonError(400, "a parameter name is not valid UTF-8");
    bool known = false;
    for (std::string_view a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (std::string_view a : allowed)
        list += (list.empty() ? "" : ", ") + std::string(a);
      return JsonError(400,
                       StrFormat("unknown parameter '%.40s' (known: %s)",
                                 key.c_str(),
                                 list.c_str()));
    }
    for (std::string_view s : seen)
      if (s == key)
        return JsonError(400, "parameter " + key + " is given twice");
    seen.push_back(key);
    if (static_cast<int>(value.size()) > max_bytes)
      return JsonError(400,
                       StrFormat("parameter %s: %zu bytes, at most %d",
                                 key.c_str(),
                                 value.size(),
                                 max_bytes));
    if (!IsValidUtf8(value))
      return JsonError(400, "parameter " + key + ": not valid UTF-8");
  }
  return std::nullopt;
}

const std::string* Param(const WebRequest& r, std::string_view key) {
  for (const auto& [k, v] : r.params)
    if (k == key) return &v;
  return nullptr;
}

// The instruction's sentences, one step each ("Walk ... then turn right.").
std::vector<std::string> Sentences(const std::string& text) {
  std::vector<std::string> out;
  std::string current;
  for (size_t i = 0; i < text.size(); ++i) {
    current += text[i];
    const bool stop = text[i] == '.' || text[i] == '!' || text[i] == '?';
    const bool next_starts =
        i + 2 < text.size() && text[i + 1] == ' ' &&
        std::isupper(static_cast<unsigned char>(text[i + 2]));
    if (stop && (i + 1 == text.size() || next_starts)) {
      while (!current.empty() && current.front() == ' ') current.erase(0, 1);
      if (!current.empty()) out.push_back(current);
      current.clear();
    }
  }
  while (!current.empty() && current.front() == ' ') current.erase(0, 1);
  if (!current.empty()) out.push_back(current);
  return out;
}

// Strict base64 (RFC 4648, padding optional, no whitespace).
std::optional<std::string> DecodeBase64(std::string_view in) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  while (!in.empty() && in.back() == '=') in.remove_suffix(1);
  if (in.size() % 4 == 1) return std::nullopt;
  std::string out;
  out.reserve(in.size() * 3 / 4);
  uint32_t acc = 0;
  int bits = 0;
  for (char c : in) {
    const int v = value(c);
    if (v < 0) return std::nullopt;
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

}  // namespace

Status WebApp::Options::Validate() const {
  if (max_param_bytes < 16 || max_param_bytes > 65536)
    return MakeError(
        ErrorCode::kInvalidArgument,
        StrFormat("serve.max_param_bytes = %d: must be in [16, 65536]",
                  max_param_bytes));
  if (max_body_bytes < 1024 || max_body_bytes > (int64_t{256} << 20))
    return MakeError(ErrorCode::kInvalidArgument,
                     StrFormat("serve.max_body_bytes = %lld: must be in "
                               "[1024, 268435456]",
                               static_cast<long long>(max_body_bytes)));
  if (max_results < 1 || max_results > 100)
    return MakeError(
        ErrorCode::kInvalidArgument,
        StrFormat("serve.max_results = %d: must be in [1, 100]", max_results));
  if (localize_k < 1 || localize_k > 100)
    return MakeError(
        ErrorCode::kInvalidArgument,
        StrFormat("serve.localize_k = %d: must be in [1, 100]", localize_k));
  return {};
}

// The localizer and its perception, set up on first use (building the pose
// map takes a while) and used one request at a time: the labeller keeps
// state.
struct WebApp::Localization {
  std::mutex mu;
  std::string unavailable;  // why there is no localization, "" when there is
  std::optional<capture::Capture> capture;
  SensorBackends sensors;
  localize::LocalizerOptions options;
  std::unique_ptr<localize::HashedTfIdfEncoder> encoder;
  std::optional<localize::PoseMap> pose_map;
  std::string pose_map_error;
};

WebApp::~WebApp() = default;

Result<std::unique_ptr<WebApp>> WebApp::Create(const fs::path& map_dir,
                                               const Options& options,
                                               const fs::path& ontology) {
  GIST_RETURN_IF_ERROR(options.Validate());
  std::unique_ptr<WebApp> app(new WebApp());
  app->map_dir_ = map_dir;
  app->options_ = options;
  GIST_ASSIGN_OR_RETURN(app->map_, bundle::ReadMapBundle(map_dir));
  GIST_ASSIGN_OR_RETURN(
      semantic::Ontology onto,
      semantic::Ontology::Load(
          ontology.empty() ? semantic::Ontology::DefaultPath() : ontology));
  app->ontology_ = std::make_unique<semantic::Ontology>(std::move(onto));
  app->search_ = std::make_unique<semantic::ProductSearch>(
      *app->ontology_,
      app->map_.products,
      app->map_.has_zones ? &app->map_.zones : nullptr);
  app->landmark_categories_ =
      instructions::LandmarkCategories(app->map_.products, *app->ontology_);
  GIST_ASSIGN_OR_RETURN(app->start_, FindRouteStart(map_dir, app->map_));
  std::vector<uchar> png;
  if (!cv::imencode(".png", app->map_.grid.ToImage(), png))
    return MakeError(ErrorCode::kIo,
                     map_dir.string() + ": the occupancy map does not encode");
  app->map_png_.assign(png.begin(), png.end());

  auto loc = std::make_unique<Localization>();
  const std::optional<fs::path> capture_dir =
      options.capture_dir.empty()
          ? CaptureDir(map_dir)
          : std::optional(fs::path(options.capture_dir));
  if (!app->map_.has_products) {
    loc->unavailable =
        "the map has no product map (geometry only); localization needs the "
        "semantic stages";
  } else if (capture_dir) {
    GIST_ASSIGN_OR_RETURN(loc->capture, capture::Capture::Open(*capture_dir));
    GIST_ASSIGN_OR_RETURN(loc->sensors,
                          MakeSensorBackends(*capture_dir,
                                             options.detector,
                                             options.labeler,
                                             nlohmann::json::object(),
                                             1));
    if (!loc->sensors.detector || !loc->sensors.labeler)
      loc->unavailable =
          capture_dir->string() + ": no detector or labeller for this capture";
  }
  loc->encoder =
      std::make_unique<localize::HashedTfIdfEncoder>(loc->options.encoder);
  app->localization_ = std::move(loc);
  return app;
}

WebResponse WebApp::Handle(const WebRequest& r) const {
  const bool api = r.path.starts_with("/api/");
  if (api) {
    const std::string_view name = std::string_view(r.path).substr(5);
    const bool post = name == "localize";
    if (name != "search" && name != "route" && name != "map" && !post)
      return JsonError(404, "not found: no endpoint " + r.path.substr(0, 64));
    if (r.method != (post ? "POST" : "GET"))
      return JsonError(405,
                       r.path + " takes " + (post ? "POST" : "GET") + ", not " +
                           r.method.substr(0, 16));
    if (name == "search") return Search(r);
    if (name == "route") return Route(r);
    if (name == "map") return MapInfo();
    return Localize(r);
  }
  if (r.method != "GET" && r.method != "HEAD")
    return JsonError(405, "the page takes GET, not " + r.method.substr(0, 16));
  if (r.path == "/map.png") return {200, "image/png", map_png_};
  const std::string path = r.path == "/" ? "/index.html" : r.path;
  for (const WebAsset& a : kWebAssets)
    if (path == a.path)
      return {200, std::string(a.content_type), std::string(a.data)};
  return JsonError(404, "not found");
}

WebResponse WebApp::MapInfo() const {
  const map::OccupancyGrid& g = map_.grid;
  // Zone ids with their display names (the ontology's), for the page.
  nlohmann::json zones = nlohmann::json::object();
  if (map_.has_zones) {
    for (const std::string& id : map_.zones.zone_ids) {
      const int z = ontology_->FindZone(id);
      zones[id] = z >= 0 ? ontology_->zones()[z].name : id;
    }
  }
  return Json({{"width", g.width()},
               {"height", g.height()},
               {"resolution_m", g.resolution_m()},
               {"origin_m", {g.origin_m().x(), g.origin_m().y()}},
               {"products", map_.products.size()},
               {"has_products", map_.has_products},
               {"zones", zones},
               {"start",
                {{"position_m", {start_.p_m.x(), start_.p_m.y()}},
                 {"heading_deg",
                  start_.heading_deg ? nlohmann::json(*start_.heading_deg)
                                     : nlohmann::json()},
                 {"source", start_.source}}}});
}

WebResponse WebApp::Search(const WebRequest& r) const {
  if (auto bad = CheckParams(r, {"q", "from"}, options_.max_param_bytes))
    return *bad;
  const std::string* q = Param(r, "q");
  if (!q) return JsonError(400, "missing parameter q (what to look for)");
  std::optional<Eigen::Vector2d> from = start_.p_m;
  if (const std::string* f = Param(r, "from")) {
    from = ParsePoint(*f);
    if (!from) return JsonError(400, "parameter from: must be X,Y in metres");
  }
  semantic::SearchOptions options;
  options.max_results = options_.max_results;
  auto reply = SearchAndRoute(map_, *search_, *q, from, options);
  if (!reply) return JsonError(500, reply.error().message);
  if (reply->answer.status == semantic::SearchStatus::kInvalidQuery)
    return JsonError(400, "parameter q: " + reply->answer.message);
  return Json(ToJson(*reply));
}

WebResponse WebApp::Route(const WebRequest& r) const {
  if (auto bad = CheckParams(r, {"to", "from"}, options_.max_param_bytes))
    return *bad;
  const std::string* to = Param(r, "to");
  if (!to) return JsonError(400, "missing parameter to (a product name)");
  RouteStart start = start_;
  if (const std::string* f = Param(r, "from")) {
    const auto p = ParsePoint(*f);
    if (!p) return JsonError(400, "parameter from: must be X,Y in metres");
    start.p_m = *p;
    start.heading_deg.reset();
    start.source = "from";
  }
  instructions::MapView view = MakeMapView(map_, *ontology_, map_.params.route);
  view.search = search_.get();
  view.landmark_categories = &landmark_categories_;
  auto product = PrepareProductRoute(view, *to, start, {});
  if (!product) {
    const ErrorCode c = product.error().code;
    return JsonError(c == ErrorCode::kNotFound          ? 404
                     : c == ErrorCode::kInvalidArgument ? 400
                                                        : 500,
                     "to: " + product.error().message);
  }
  std::string text;
  if (product->prep.route.ok()) {
    auto t =
        instructions::TemplateLanguageModel({}).Write(product->prep.prompt);
    if (!t) return JsonError(500, t.error().message);
    text = *t;
  }
  nlohmann::json j = ToJson(*product, start, "gist", text);
  j["steps"] = Sentences(text);
  return Json(j);
}

WebResponse WebApp::Localize(const WebRequest& r) const {
  if (!r.params.empty())
    return JsonError(400, "/api/localize takes no parameters, only a body");
  if (static_cast<int64_t>(r.body.size()) > options_.max_body_bytes)
    return JsonError(
        413,
        StrFormat("body: %zu bytes, at most %lld",
                  r.body.size(),
                  static_cast<long long>(options_.max_body_bytes)));
  const std::string type = r.content_type.substr(0, r.content_type.find(';'));
  std::string image;
  std::optional<int> frame;
  if (type == "image/jpeg" || type == "image/png") {
    image = r.body;
  } else if (type == "application/json") {
    auto j = nlohmann::json::parse(r.body, nullptr, false);
    if (j.is_discarded() || !j.is_object())
      return JsonError(400, "body: not a JSON object");
    for (const auto& [key, value] : j.items()) {
      if (key == "frame" && value.is_number_integer()) {
        frame = value.get<int>();
      } else if (key == "image_base64" && value.is_string()) {
        auto decoded = DecodeBase64(value.get_ref<const std::string&>());
        if (!decoded) return JsonError(400, "body.image_base64: not base64");
        image = std::move(*decoded);
      } else {
        return JsonError(400,
                         "body: unknown key or wrong type '" +
                             (IsValidUtf8(key) ? key.substr(0, 40) : "?") +
                             "' (known: frame (integer), image_base64 "
                             "(string))");
      }
    }
    if (frame.has_value() == !image.empty())
      return JsonError(400, "body: give exactly one of frame, image_base64");
  } else {
    return JsonError(415,
                     "body: must be image/jpeg, image/png or application/json, "
                     "not '" +
                         (IsValidUtf8(type) ? type.substr(0, 40) : "?") + "'");
  }

  if (!image.empty()) {
    // The header first: a small upload may claim a huge picture.
    constexpr int kMaxSide = 8192;
    const std::optional<io::ImageHeader> header = io::ImageHeaderOf(image);
    if (!header) return JsonError(400, "body: not a JPEG or PNG image");
    if (header->width < 1 || header->height < 1 || header->width > kMaxSide ||
        header->height > kMaxSide) {
      return JsonError(413,
                       StrFormat("body: a %d × %d image: sides must be in "
                                 "[1, %d]",
                                 header->width,
                                 header->height,
                                 kMaxSide));
    }
    const std::vector<uchar> bytes(image.begin(), image.end());
    cv::Mat bgr;
    try {
      bgr = cv::imdecode(bytes, cv::IMREAD_COLOR);
    } catch (const cv::Exception&) {
    }
    if (bgr.empty()) return JsonError(400, "body: not a JPEG or PNG image");
    // The labellers gist has offline are the simulator's, which read a
    // capture's ground truth by frame index; a frame from elsewhere has no
    // one to read its labels.
    return {422,
            "application/json",
            nlohmann::json{
                {"error",
                 StrFormat("no labels: a %dx%d frame was received, but gist "
                           "serve has no labeller for a frame outside a "
                           "capture (the offline labeller is the simulator's, "
                           "which reads the capture's ground truth); POST "
                           "{\"frame\": N} to localize frame N of the map's "
                           "capture",
                           bgr.cols,
                           bgr.rows)},
                {"status", "no_labels"}}
                .dump()};
  }

  Localization& loc = *localization_;
  std::lock_guard lock(loc.mu);
  if (!loc.capture)
    return JsonError(503,
                     "localization of a capture frame needs a capture: the "
                     "map's capture is not found (start with --capture DIR)");
  if (!loc.unavailable.empty()) return JsonError(503, loc.unavailable);
  if (*frame < 0 || *frame >= loc.capture->size())
    return JsonError(
        400,
        StrFormat("body.frame = %d: the capture has frames 0 to %d",
                  *frame,
                  loc.capture->size() - 1));
  if (!loc.pose_map && loc.pose_map_error.empty()) {
    bool rebuilt = false;
    auto pm = localize::LoadOrBuildPoseMap(map_dir_ / "posemap.bin",
                                           map_.grid,
                                           map_.products,
                                           *loc.encoder,
                                           loc.options,
                                           false,
                                           &rebuilt);
    if (pm) {
      loc.pose_map = std::move(*pm);
    } else {
      loc.pose_map_error = pm.error().message;
    }
  }
  if (!loc.pose_map) return JsonError(503, loc.pose_map_error);
  auto labels = localize::PerceiveFrame(*loc.capture,
                                        *frame,
                                        *loc.sensors.detector,
                                        *loc.sensors.labeler,
                                        loc.options);
  if (!labels) return JsonError(500, labels.error().message);
  localize::Localizer localizer(*loc.pose_map, *loc.encoder);
  const localize::QueryResult q = localizer.Query(*labels, options_.localize_k);
  nlohmann::json doc = {{"frame", *frame},
                        {"status", localize::QueryStatusName(q.status)},
                        {"labels", labels->size()},
                        {"query", q.text},
                        {"hypotheses", HypothesesJson(q, *loc.pose_map, map_)}};
  if (q.status != localize::QueryStatus::kOk) {
    doc["error"] = "no labels: the frame shows nothing the map can match";
    return {422,
            "application/json",
            doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)};
  }
  return Json(doc);
}

}  // namespace gist::harness
