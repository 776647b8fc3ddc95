#include "gist/scenes/queries.h"

#include <algorithm>
#include <set>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/scenes/embedded_data.h"

namespace gist::scenes {
namespace {

Result<SkuPredicate> PredicateFromJson(const nlohmann::json& j,
                                       const std::string& path) {
  if (!j.is_object()) return InvalidArgument(path + ": must be an object");
  SkuPredicate p;
  JsonReader r(j, path);
  std::string s;
  bool b = false;
  auto text = [&](std::string_view key, std::optional<std::string>& out) {
    if (!j.contains(key)) return r.Optional(key, s);
    r.Required(key, s);
    if (r.ok() && s.empty()) r.Fail(key, "must not be empty");
    out = s;
  };
  text("brand", p.brand);
  text("product_type", p.product_type);
  text("variant", p.variant);
  text("category", p.category);
  if (j.contains("organic")) {
    r.Required("organic", b);
    p.organic = b;
  }
  GIST_RETURN_IF_ERROR(r.Finish());
  if (!p.brand && !p.product_type && !p.variant && !p.category && !p.organic)
    return InvalidArgument(path + ": an answer needs at least one field");
  return p;
}

Result<QueryTarget> TargetFromJson(const nlohmann::json& answers,
                                   const nlohmann::json& zones,
                                   std::string label,
                                   const std::string& path) {
  QueryTarget t;
  t.label = std::move(label);
  if (!answers.is_array() || answers.empty())
    return InvalidArgument(path + ".answers: must be a non-empty array");
  for (size_t i = 0; i < answers.size(); ++i) {
    GIST_ASSIGN_OR_RETURN(
        SkuPredicate p,
        PredicateFromJson(answers[i],
                          StrFormat("%s.answers[%zu]", path.c_str(), i)));
    t.answers.push_back(std::move(p));
  }
  if (!zones.is_null()) {
    if (!zones.is_array())
      return InvalidArgument(path + ".zones: must be an array of zone ids");
    for (const auto& z : zones) {
      if (!z.is_string() || z.get<std::string>().empty())
        return InvalidArgument(path + ".zones: must be an array of zone ids");
      t.zones.push_back(z.get<std::string>());
    }
  }
  return t;
}

}  // namespace

bool SkuPredicate::Matches(const Sku& sku) const {
  return (!brand || *brand == sku.brand) &&
         (!product_type || *product_type == sku.product_type) &&
         (!variant || *variant == sku.variant) &&
         (!category || *category == sku.category) &&
         (!organic || *organic == sku.organic);
}

std::string SkuPredicate::ToString() const {
  std::string out;
  auto add = [&](const char* key, const std::string& v) {
    if (!out.empty()) out += ' ';
    out += key;
    out += '=';
    out += v;
  };
  if (brand) add("brand", *brand);
  if (product_type) add("product_type", *product_type);
  if (variant) add("variant", *variant);
  if (category) add("category", *category);
  if (organic) add("organic", *organic ? "true" : "false");
  return out;
}

const std::vector<std::string>& QueryTypes() {
  static const std::vector<std::string> kTypes = {"exact",
                                                  "bottom_shelf",
                                                  "misspelling",
                                                  "transliteration",
                                                  "brand",
                                                  "category",
                                                  "attribute",
                                                  "dish",
                                                  "unstocked",
                                                  "shopper"};
  return kTypes;
}

const std::vector<std::string>& QuerySplits() {
  static const std::vector<std::string> kSplits = {"dev", "test"};
  return kSplits;
}

Result<QuerySet> QuerySetFromJson(const nlohmann::json& j,
                                  std::string_view source) {
  const std::string src(source);
  if (!j.is_object()) return InvalidArgument(src + ": must be a JSON object");
  QuerySet set;
  std::string about;
  nlohmann::json queries;
  JsonReader r(j, src);
  r.Required("format_version", set.format_version);
  r.Optional("about", about);
  r.Required("queries", queries);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (set.format_version != kQuerySetFormatVersion) {
    return InvalidArgument(
        StrFormat("%s: format_version %d is not supported (this "
                  "build reads %d)",
                  src.c_str(),
                  set.format_version,
                  kQuerySetFormatVersion));
  }
  if (!queries.is_array() || queries.empty())
    return InvalidArgument(src + ".queries: must be a non-empty array");
  std::set<std::string> ids;
  const auto& types = QueryTypes();
  for (size_t i = 0; i < queries.size(); ++i) {
    const auto& qj = queries[i];
    std::string path = StrFormat("%s.queries[%zu]", src.c_str(), i);
    if (!qj.is_object()) return InvalidArgument(path + ": must be an object");
    SearchQuery q;
    nlohmann::json answers, zones, ingredients;
    if (qj.contains("id") && qj["id"].is_string())
      path += " (" + qj["id"].get<std::string>() + ")";
    JsonReader rr(qj, path);
    rr.Required("id", q.id);
    rr.Required("type", q.type);
    rr.Required("split", q.split);
    rr.Required("text", q.text);
    rr.Optional("source", q.source);
    rr.Optional("answers", answers);
    rr.Optional("zones", zones);
    rr.Optional("ingredients", ingredients);
    GIST_RETURN_IF_ERROR(rr.Finish());
    if (q.id.empty() || !ids.insert(q.id).second)
      return InvalidArgument(path + ": id is empty or repeated");
    if (std::find(types.begin(), types.end(), q.type) == types.end())
      return InvalidArgument(path + ": unknown type '" + q.type + "'");
    const auto& splits = QuerySplits();
    if (std::find(splits.begin(), splits.end(), q.split) == splits.end())
      return InvalidArgument(path + ": split '" + q.split +
                             "' must be \"dev\" or \"test\"");
    if (q.type == "dish") {
      if (!answers.is_null() || !zones.is_null())
        return InvalidArgument(
            path + ": a dish has ingredients, not answers or zones");
      if (!ingredients.is_array() || ingredients.empty())
        return InvalidArgument(path +
                               ".ingredients: must be a non-empty array");
      for (size_t k = 0; k < ingredients.size(); ++k) {
        const auto& ij = ingredients[k];
        const std::string ipath =
            StrFormat("%s.ingredients[%zu]", path.c_str(), k);
        std::string label;
        nlohmann::json ia, iz;
        JsonReader ir(ij, ipath);
        ir.Required("label", label);
        ir.Required("answers", ia);
        ir.Optional("zones", iz);
        GIST_RETURN_IF_ERROR(ir.Finish());
        GIST_ASSIGN_OR_RETURN(QueryTarget t,
                              TargetFromJson(ia, iz, std::move(label), ipath));
        q.targets.push_back(std::move(t));
      }
    } else {
      if (!ingredients.is_null())
        return InvalidArgument(path + ": only a dish has ingredients");
      GIST_ASSIGN_OR_RETURN(QueryTarget t,
                            TargetFromJson(answers, zones, q.text, path));
      q.targets.push_back(std::move(t));
    }
    set.queries.push_back(std::move(q));
  }
  return set;
}

Result<QuerySet> ReadQuerySet(const std::filesystem::path& path) {
  GIST_ASSIGN_OR_RETURN(auto j, ReadJsonFile(path.string()));
  return QuerySetFromJson(j, path.string());
}

Result<QuerySet> EmbeddedQuerySet(std::string_view kind) {
  const std::string name = "queries/" + std::string(kind) + ".json";
  auto text = EmbeddedFile(name);
  if (!text)
    return NotFound("no query set for stores of kind '" + std::string(kind) +
                    "' (" + name + ")");
  GIST_ASSIGN_OR_RETURN(auto j, ParseJson(*text, name));
  return QuerySetFromJson(j, name);
}

}  // namespace gist::scenes
