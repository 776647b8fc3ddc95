#include "gist/models/llm_search.h"

#include <map>
#include <set>

#include "gist/common/strings.h"

namespace gist::models {

using nlohmann::json;

LlmSearch::LlmSearch(ChatClient* client, const semantic::ProductSearch& search)
    : client_(client), search_(search) {
  auto p = LoadPrompt("search_v1");
  GIST_CHECK(p.has_value(), p ? "" : p.error().message);
  prompt_ = *std::move(p);
  std::set<std::string> names;
  for (const semantic::Product& product : search_.products())
    if (product.label.is_product && !product.label.name.empty())
      names.insert(product.label.name);
  for (const std::string& n : names) product_list_ += n + "\n";
}

std::string LlmSearch::name() const {
  return "llm:" + client_->options().model + "/" + prompt_.file;
}

Result<semantic::SearchAnswer> LlmSearch::ParseReply(const std::string& content,
                                                     std::string_view query,
                                                     int max_results) const {
  semantic::SearchAnswer a;
  a.query = std::string(query);
  auto failed = [&](const std::string& why) -> Result<semantic::SearchAnswer> {
    a.status = semantic::SearchStatus::kNotFound;
    a.message = "the model's answer did not parse: " + why;
    a.notes.push_back("llm failure: " + why);
    return a;
  };
  const json j = json::parse(content, nullptr, false);
  if (j.is_discarded()) return failed("the reply is not JSON");
  if (!j.is_object()) return failed("the reply is not an object");
  for (const char* key : {"intent", "dish"})
    if (!j.contains(key) || !j[key].is_string())
      return failed(std::string("\"") + key + "\" must be a string");
  for (const char* key : {"ingredients", "exact", "alternative", "related"})
    if (!j.contains(key) || !j[key].is_array())
      return failed(std::string("\"") + key + "\" must be an array");
  const std::string intent = j["intent"];
  const std::map<std::string, semantic::SearchIntent> intents = {
      {"product", semantic::SearchIntent::kProduct},
      {"category", semantic::SearchIntent::kCategory},
      {"attribute", semantic::SearchIntent::kAttribute},
      {"dish", semantic::SearchIntent::kDish}};
  if (!intents.contains(intent))
    return failed("\"intent\" = \"" + intent +
                  "\": must be product, category, attribute or dish");
  a.intent = intents.at(intent);
  a.dish = j["dish"];
  std::vector<std::string> ingredients;
  for (const json& i : j["ingredients"]) {
    if (!i.is_string()) return failed("\"ingredients\" must hold strings");
    ingredients.push_back(i);
  }
  // The first product of each name (the map may hold a name twice).
  std::map<std::string, int> by_name;
  const auto& products = search_.products();
  for (int i = 0; i < static_cast<int>(products.size()); ++i)
    by_name.emplace(products[i].label.name, i);
  const std::pair<const char*, semantic::HitClass> classes[] = {
      {"exact", semantic::HitClass::kExact},
      {"alternative", semantic::HitClass::kAlternative},
      {"related", semantic::HitClass::kRelated}};
  double score = 1.0;
  for (const auto& [key, cls] : classes) {
    for (const json& h : j[key]) {
      if (!h.is_object() || !h.contains("name") || !h["name"].is_string() ||
          !h.contains("reason") || !h["reason"].is_string())
        return failed(std::string("\"") + key +
                      "\" entries must have string name and reason");
      const std::string name = h["name"];
      auto it = by_name.find(name);
      if (it == by_name.end()) {
        a.notes.push_back("the model named \"" + name +
                          "\", which is not on the map");
        continue;
      }
      if (static_cast<int>(a.hits.size()) >= max_results) continue;
      const semantic::Product& p = products[it->second];
      semantic::SearchHit hit;
      hit.hit_class = cls;
      hit.product = it->second;
      hit.product_id = p.id;
      hit.name = p.label.name;
      hit.brand = p.label.brand;
      hit.zone = search_.ZoneOfProduct(it->second);
      hit.position_m = p.position_m;
      hit.access_m = p.access_m;
      hit.score = score;
      score *= 0.95;  // the model's order ranks the hits
      hit.reason = h["reason"];
      if (h.contains("ingredient") && h["ingredient"].is_string())
        hit.ingredient = h["ingredient"];
      a.hits.push_back(std::move(hit));
    }
  }
  std::vector<std::string> labels =
      a.intent == semantic::SearchIntent::kDish && !ingredients.empty()
          ? ingredients
          : std::vector<std::string>{a.query};
  int found = 0;
  for (const std::string& label : labels) {
    semantic::SearchTarget t;
    t.label = label;
    const bool dish =
        labels.size() > 1 || a.intent == semantic::SearchIntent::kDish;
    for (int pass = 0; pass < 2 && t.hit < 0; ++pass) {
      const auto want = pass == 0 ? semantic::HitClass::kExact
                                  : semantic::HitClass::kAlternative;
      for (int i = 0; i < static_cast<int>(a.hits.size()); ++i) {
        const auto& h = a.hits[i];
        if (h.hit_class == want && (!dish || h.ingredient == label)) {
          t.hit = i;
          break;
        }
      }
    }
    if (t.hit >= 0) {
      const auto& h = a.hits[t.hit];
      t.kind = semantic::TargetKind::kProduct;
      t.position_m = h.access_m;
      t.zone = h.zone;
      t.reason = h.reason;
      ++found;
    } else {
      t.kind = semantic::TargetKind::kNone;
      t.reason = "the model chose no product on the map";
    }
    a.targets.push_back(std::move(t));
  }
  a.status = found == static_cast<int>(labels.size())
                 ? semantic::SearchStatus::kFound
             : found > 0 ? semantic::SearchStatus::kPartial
                         : semantic::SearchStatus::kNotFound;
  a.message = StrFormat("%zu hits; %d of %zu targets on the map (%s)",
                        a.hits.size(),
                        found,
                        labels.size(),
                        name().c_str());
  return a;
}

Result<semantic::SearchAnswer> LlmSearch::Search(std::string_view query,
                                                 int max_results) const {
  if (query.find_first_not_of(" \t\r\n") == std::string_view::npos) {
    semantic::SearchAnswer a;
    a.status = semantic::SearchStatus::kInvalidQuery;
    a.message = "the query is empty";
    return a;
  }
  GIST_ASSIGN_OR_RETURN(std::string user,
                        prompt_.Fill(prompt_.user,
                                     {{"products", product_list_},
                                      {"query", std::string(query)}}));
  ChatRequest r;
  r.messages = {{"system", {Text(prompt_.system)}},
                {"user", {Text(std::move(user))}}};
  auto reply = client_->Complete(r);
  if (!reply) return std::unexpected(reply.error().WithContext("search"));
  return ParseReply(reply->content, query, max_results);
}

}  // namespace gist::models
