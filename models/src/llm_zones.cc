#include "gist/models/llm_zones.h"

namespace gist::models {

using nlohmann::json;

Result<std::string> ParseZoneReply(const std::string& content,
                                   const semantic::Ontology& ontology) {
  const json j = json::parse(content, nullptr, false);
  if (j.is_discarded()) return ParseError("the reply is not JSON");
  if (!j.is_object() || !j.contains("zone") || !j["zone"].is_string())
    return ParseError("the reply has no string \"zone\"");
  const std::string id = j["zone"].get<std::string>();
  if (id.empty()) return id;
  for (const auto& z : ontology.zones())
    if (z.id == id) return id;
  return ParseError("\"zone\" = \"" + id + "\": not a zone id of the ontology");
}

LlmZoneAssigner::LlmZoneAssigner(ChatClient* client,
                                 const semantic::Ontology& ontology)
    : client_(client), ontology_(ontology) {
  auto p = LoadPrompt("zones_v1");
  GIST_CHECK(p.has_value(), p ? "" : p.error().message);
  prompt_ = *std::move(p);
  for (const auto& z : ontology_.zones())
    zone_list_ += z.id + ": " + z.name + "\n";
}

std::string LlmZoneAssigner::name() const {
  return "llm:" + client_->options().model + "/" + prompt_.file;
}

std::string LlmZoneAssigner::ZoneOf(const semantic::ProductLabel& label) const {
  if (!label.is_product) return "";
  const std::string key = label.name + "\x1f" + label.brand + "\x1f" +
                          label.category + "\x1f" + label.packaging;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = memo_.find(key); it != memo_.end()) return it->second;
  }
  auto user = prompt_.Fill(prompt_.user,
                           {{"zones", zone_list_},
                            {"name", label.name},
                            {"brand", label.brand},
                            {"category", label.category},
                            {"packaging", label.packaging}});
  std::string zone;
  if (!user) {
    std::lock_guard<std::mutex> lock(mutex_);
    errors_.push_back(user.error().message);
    return "";
  }
  ChatRequest r;
  r.messages = {{"system", {Text(prompt_.system)}},
                {"user", {Text(*std::move(user))}}};
  auto reply = client_->Complete(r);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!reply) {
    errors_.push_back("zones, \"" + label.name +
                      "\": " + reply.error().message);
    return "";
  }
  auto parsed = ParseZoneReply(reply->content, ontology_);
  if (parsed) {
    zone = *parsed;
  } else {
    failures_.push_back("\"" + label.name + "\": " + parsed.error().message);
  }
  memo_[key] = zone;
  return zone;
}

std::vector<std::string> LlmZoneAssigner::failures() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failures_;
}
std::vector<std::string> LlmZoneAssigner::errors() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return errors_;
}

}  // namespace gist::models
