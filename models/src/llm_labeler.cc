#include "gist/models/llm_labeler.h"

#include <opencv2/imgcodecs.hpp>

#include "gist/common/strings.h"

namespace gist::models {

using nlohmann::json;

Result<std::vector<semantic::ProductLabel>> ParseLabelReply(
    const std::string& content, int cells) {
  const json j = json::parse(content, nullptr, false);
  if (j.is_discarded()) return ParseError("the reply is not JSON");
  if (!j.is_object() || !j.contains("cells") || !j["cells"].is_array())
    return ParseError("the reply has no \"cells\" array");
  const json& a = j["cells"];
  if (static_cast<int>(a.size()) != cells)
    return ParseError(
        StrFormat("\"cells\" has %zu entries, expected %d", a.size(), cells));
  std::vector<semantic::ProductLabel> out(cells);
  for (int i = 0; i < cells; ++i) {
    const json& c = a[i];
    const std::string at = StrFormat("cells[%d]", i);
    if (!c.is_object()) return ParseError(at + ": must be an object");
    if (!c.contains("cell") || !c["cell"].is_number_integer() ||
        c["cell"].get<int>() != i)
      return ParseError(StrFormat("%s.cell: must be %d", at.c_str(), i));
    semantic::ProductLabel& l = out[i];
    for (auto [key, field] : {std::pair{"is_product", &l.is_product},
                              std::pair{"blurry", &l.blurry}}) {
      if (!c.contains(key) || !c[key].is_boolean())
        return ParseError(at + "." + key + ": must be true or false");
      *field = c[key].get<bool>();
    }
    for (auto [key, field] : {std::pair{"name", &l.name},
                              std::pair{"brand", &l.brand},
                              std::pair{"packaging", &l.packaging},
                              std::pair{"category", &l.category}}) {
      if (!c.contains(key) || !c[key].is_string())
        return ParseError(at + "." + key + ": must be a string");
      *field = c[key].get<std::string>();
    }
    if (!l.is_product) l = semantic::ProductLabel{false, "", "", "", "", false};
  }
  return out;
}

LlmLabeler::LlmLabeler(ChatClient* client, int grid)
    : client_(client), grid_(grid) {
  auto p = LoadPrompt("labeler_v1");
  GIST_CHECK(p.has_value(), p ? "" : p.error().message);
  prompt_ = *std::move(p);
}

std::string LlmLabeler::name() const {
  return "llm:" + client_->options().model + "/" + prompt_.file;
}

Result<std::vector<semantic::ProductLabel>> LlmLabeler::Label(
    const semantic::LabelRequest& request) {
  if (request.mosaic == nullptr || request.mosaic->image.empty())
    return InvalidArgument("LlmLabeler: the request has no mosaic image");
  ++calls_;
  const int cells = static_cast<int>(request.mosaic->crops.size());
  const int grid = grid_;
  std::vector<uchar> png;
  if (!cv::imencode(".png", request.mosaic->image, png))
    return IoError(
        StrFormat("mosaic %d: PNG encoding failed", request.mosaic->index));
  GIST_ASSIGN_OR_RETURN(std::string user,
                        prompt_.Fill(prompt_.user,
                                     {{"grid", std::to_string(grid)},
                                      {"cells", std::to_string(cells)},
                                      {"last", std::to_string(cells - 1)}}));
  ChatRequest r;
  r.messages = {
      {"system", {Text(prompt_.system)}},
      {"user",
       {Text(std::move(user)), Png(std::string(png.begin(), png.end()))}}};
  auto reply = client_->Complete(r);
  if (!reply)
    return std::unexpected(reply.error().WithContext(
        StrFormat("labeller, mosaic %d", request.mosaic->index)));
  auto labels = ParseLabelReply(reply->content, cells);
  if (!labels) {
    failures_.push_back(StrFormat("mosaic %d: %s",
                                  request.mosaic->index,
                                  labels.error().message.c_str()));
    return std::vector<semantic::ProductLabel>(
        cells, semantic::ProductLabel{false, "", "", "", "", false});
  }
  return labels;
}

}  // namespace gist::models
