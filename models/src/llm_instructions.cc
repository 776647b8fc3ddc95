#include "gist/models/llm_instructions.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "gist/common/strings.h"
#include "gist/instructions/route_instructions.h"

namespace gist::models {
namespace {

using nlohmann::json;

double Round1(double v) { return std::round(v * 10.0) / 10.0; }

// Heading change from `from_deg` to `to_deg` in (−180, 180].
double Delta(double from_deg, double to_deg) {
  double d = std::fmod(to_deg - from_deg, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

}  // namespace

std::string_view VisualInputName(VisualInput v) {
  switch (v) {
    case VisualInput::kFull:
      return "full";
    case VisualInput::kTopologyOnly:
      return "topology_only";
    case VisualInput::kMapOnly:
      return "map_only";
    case VisualInput::kTextOnly:
      return "text_only";
    case VisualInput::kNaiveMap:
      return "naive_map";
  }
  return "full";
}

Result<VisualInput> ParseVisualInput(std::string_view name) {
  for (VisualInput v : {VisualInput::kFull,
                        VisualInput::kTopologyOnly,
                        VisualInput::kMapOnly,
                        VisualInput::kTextOnly,
                        VisualInput::kNaiveMap})
    if (VisualInputName(v) == name) return v;
  return InvalidArgument(
      "visual input " + std::string(name) +
      ": must be full, topology_only, map_only, text_only or naive_map");
}

bool HasCardinalWord(std::string_view text) {
  static const char* kWords[] = {"north",
                                 "south",
                                 "east",
                                 "west",
                                 "northeast",
                                 "northwest",
                                 "southeast",
                                 "southwest",
                                 "northward",
                                 "southward",
                                 "eastward",
                                 "westward",
                                 "northwards",
                                 "southwards",
                                 "eastwards",
                                 "westwards"};
  std::string word;
  auto check = [&] {
    for (const char* w : kWords)
      if (word == w) return true;
    return false;
  };
  for (char c : text) {
    if (std::isalpha(static_cast<unsigned char>(c))) {
      word += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else {
      if (check()) return true;
      word.clear();
    }
  }
  return check();
}

Result<std::string> ParseInstructionReply(const std::string& content) {
  const json j = json::parse(content, nullptr, false);
  if (j.is_discarded()) return ParseError("the reply is not JSON");
  if (!j.is_object() || !j.contains("instructions") ||
      !j["instructions"].is_string())
    return ParseError("the reply has no string \"instructions\"");
  std::string text = j["instructions"].get<std::string>();
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    return ParseError("the reply's \"instructions\" is empty");
  return text;
}

LlmLanguageModel::LlmLanguageModel(ChatClient* client,
                                   const map::OccupancyGrid* grid,
                                   const topology::Graph* graph,
                                   VisualInput visual)
    : client_(client), grid_(grid), graph_(graph), visual_(visual) {
  auto p = LoadPrompt("instructions_v1");
  GIST_CHECK(p.has_value(), p ? "" : p.error().message);
  prompt_ = *std::move(p);
}

std::string LlmLanguageModel::name() const {
  return "llm:" + client_->options().model + "/" + prompt_.file + "/" +
         std::string(VisualInputName(visual_));
}

cv::Mat LlmLanguageModel::Image(const instructions::RoutePrompt& prompt) const {
  if (visual_ == VisualInput::kTextOnly || grid_ == nullptr) return {};
  const int w = grid_->width(), h = grid_->height();
  // At least ~600 px on the long side, an integer scale.
  const int scale = std::max(1, 600 / std::max(1, std::max(w, h)));
  cv::Mat image(h * scale, w * scale, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](const Eigen::Vector2d& p_m) {
    const Eigen::Vector2d rel =
        (p_m - grid_->origin_m()) / grid_->resolution_m();
    return cv::Point(static_cast<int>(std::floor(rel.x() * scale)),
                     static_cast<int>(std::floor((h - rel.y()) * scale)));
  };
  const bool occupancy = visual_ != VisualInput::kTopologyOnly;
  if (occupancy) {
    for (int row = 0; row < h; ++row)
      for (int col = 0; col < w; ++col) {
        const map::Cell c = grid_->at(col, row);
        const cv::Scalar colour =
            c == map::Cell::kOccupied ? cv::Scalar(0, 0, 0)
            : c == map::Cell::kFree   ? cv::Scalar(255, 255, 255)
                                      : cv::Scalar(200, 200, 200);
        cv::rectangle(
            image,
            cv::Rect(col * scale, (h - 1 - row) * scale, scale, scale),
            colour,
            cv::FILLED);
      }
  }
  const bool graph =
      visual_ == VisualInput::kFull || visual_ == VisualInput::kTopologyOnly;
  if (graph && graph_ != nullptr) {
    for (const topology::Edge& e : graph_->edges())
      cv::line(image,
               px(graph_->node(e.a).position_m),
               px(graph_->node(e.b).position_m),
               cv::Scalar(150, 150, 150),
               std::max(1, scale / 2),
               cv::LINE_8);
  }
  const auto& path = prompt.route.path_m;
  if (visual_ != VisualInput::kNaiveMap) {
    for (size_t i = 1; i < path.size(); ++i)
      cv::line(image,
               px(path[i - 1]),
               px(path[i]),
               cv::Scalar(0, 0, 230),
               std::max(2, scale),
               cv::LINE_8);
  }
  if (graph) {
    for (size_t i = 0; i < prompt.landmarks.size(); ++i) {
      const cv::Point p = px(prompt.landmarks[i].position_m);
      cv::circle(image,
                 p,
                 std::max(3, 2 * scale),
                 cv::Scalar(0, 140, 255),
                 cv::FILLED,
                 cv::LINE_8);
      cv::putText(image,
                  std::to_string(i + 1),
                  p + cv::Point(4, -4),
                  cv::FONT_HERSHEY_SIMPLEX,
                  0.4,
                  cv::Scalar(0, 90, 200),
                  1,
                  cv::LINE_8);
    }
  }
  const Eigen::Vector2d start =
      path.empty() ? prompt.route.start_m : path.front();
  cv::circle(image,
             px(start),
             std::max(4, 3 * scale),
             cv::Scalar(0, 170, 0),
             cv::FILLED,
             cv::LINE_8);
  cv::circle(image,
             px(prompt.route.goal_m),
             std::max(4, 3 * scale),
             cv::Scalar(220, 80, 0),
             cv::FILLED,
             cv::LINE_8);
  return image;
}

Result<std::string> LlmLanguageModel::Inputs(
    const instructions::RoutePrompt& prompt) const {
  const auto& r = prompt.route;
  std::string image_text;
  switch (visual_) {
    case VisualInput::kFull:
      image_text = prompt_.texts.at("image_full");
      break;
    case VisualInput::kTopologyOnly:
      image_text = prompt_.texts.at("image_topology");
      break;
    case VisualInput::kMapOnly:
      image_text = prompt_.texts.at("image_map");
      break;
    case VisualInput::kNaiveMap:
      image_text = prompt_.texts.at("image_naive");
      break;
    case VisualInput::kTextOnly:
      break;
  }
  std::string out = image_text.empty() ? "" : image_text + "\n\n";
  if (visual_ == VisualInput::kNaiveMap) {
    const Eigen::Vector2d size =
        grid_ ? instructions::KnownExtent(*grid_) : Eigen::Vector2d::Zero();
    GIST_ASSIGN_OR_RETURN(
        std::string naive,
        prompt_.Fill(
            prompt_.texts.at("naive"),
            {{"target", prompt.target},
             {"distance", StrFormat("%.0f", (r.goal_m - r.start_m).norm())},
             {"width", StrFormat("%.0f", size.x())},
             {"depth", StrFormat("%.0f", size.y())}}));
    return out + naive;
  }
  for (size_t i = 0; i < r.segments.size(); ++i) {
    const routing::RouteSegment& s = r.segments[i];
    std::string turn;
    if (i == 0) {
      double d = 0.0;
      if (prompt.start_heading_deg)
        d = Delta(*prompt.start_heading_deg, s.heading_deg);
      if (std::abs(d) <= prompt.turn_threshold_deg) {
        turn = "straight ahead";
      } else {
        turn = StrFormat("after turning %s (%.0f degrees)",
                         std::abs(d) >= 150 ? "around"
                         : d > 0            ? "left"
                                            : "right",
                         std::abs(d));
      }
      out += StrFormat(
          "Segment 1: walk %.1f m %s.\n", Round1(s.length_m), turn.c_str());
    } else {
      out +=
          StrFormat("Segment %zu: turn %s (%.0f degrees), then walk %.1f m.\n",
                    i + 1,
                    std::string(routing::TurnName(s.turn)).c_str(),
                    std::abs(s.turn_angle_deg),
                    Round1(s.length_m));
    }
  }
  for (size_t i = 0; i < prompt.landmarks.size(); ++i) {
    const instructions::Landmark& l = prompt.landmarks[i];
    out += StrFormat(
        "Landmark %zu: %s, on your %s during segment %d, %.1f m into it.\n",
        i + 1,
        l.category.c_str(),
        std::string(routing::SideName(l.side)).c_str(),
        l.segment + 1,
        Round1(l.along_m));
  }
  out += "Target: " + prompt.target;
  if (!prompt.target_zone.empty())
    out += ", in the " + prompt.target_zone + " section";
  if (prompt.zone_estimate)
    out += " (its exact shelf is not mapped: lead the shopper to the section)";
  out += StrFormat(", on your %s at the end.",
                   std::string(routing::GoalSideName(r.goal_side)).c_str());
  return out;
}

Result<std::string> LlmLanguageModel::Write(
    const instructions::RoutePrompt& prompt) const {
  if (!prompt.route.ok())
    return InvalidArgument("LlmLanguageModel: the route is not ok: " +
                           prompt.route.message);
  if (prompt.target.empty())
    return InvalidArgument("LlmLanguageModel: the target is empty");
  GIST_ASSIGN_OR_RETURN(std::string inputs, Inputs(prompt));
  GIST_ASSIGN_OR_RETURN(std::string user,
                        prompt_.Fill(prompt_.user, {{"inputs", inputs}}));
  ChatRequest request;
  ChatMessage m{"user", {Text(std::move(user))}};
  const cv::Mat image = Image(prompt);
  if (!image.empty()) {
    std::vector<uchar> png;
    if (!cv::imencode(".png", image, png))
      return IoError("instructions: PNG encoding of the map image failed");
    m.parts.push_back(Png(std::string(png.begin(), png.end())));
  }
  request.messages = {{"system", {Text(prompt_.system)}}, std::move(m)};
  GIST_ASSIGN_OR_RETURN(ChatReply reply, client_->Complete(request));
  auto text = ParseInstructionReply(reply.content);
  if (!text)
    return std::unexpected(text.error().WithContext(
        "instructions (" + std::string(VisualInputName(visual_)) + ")"));
  if (HasCardinalWord(*text)) ++cardinal_replies_;
  return text;
}

}  // namespace gist::models
