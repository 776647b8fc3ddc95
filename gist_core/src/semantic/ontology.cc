#include "gist/semantic/ontology.h"

#include <algorithm>
#include <set>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/semantic/product_map.h"

#ifndef GIST_CORE_DATA_DIR
#define GIST_CORE_DATA_DIR "gist_core/data"
#endif

namespace gist::semantic {
namespace {

std::vector<std::string> SplitWords(const std::string& normalised) {
  std::vector<std::string> words;
  size_t at = 0;
  while (at < normalised.size()) {
    size_t end = normalised.find(' ', at);
    if (end == std::string::npos) end = normalised.size();
    if (end > at) words.push_back(normalised.substr(at, end - at));
    at = end + 1;
  }
  return words;
}

std::string Join(const std::vector<std::string>& words,
                 size_t begin,
                 size_t end) {
  std::string out;
  for (size_t i = begin; i < end; ++i) {
    if (i > begin) out.push_back(' ');
    out += words[i];
  }
  return out;
}
std::string Join(const std::vector<std::string>& words) {
  return Join(words, 0, words.size());
}

bool EndsWith(const std::string& s, std::string_view e) {
  return s.size() >= e.size() &&
         s.compare(s.size() - e.size(), e.size(), e) == 0;
}

// Simple English plural folding, applied to both sides of every comparison
// (so it needs to be consistent, not linguistically right).
std::string FoldPlural(std::string w) {
  if (w.size() <= 3 || std::isdigit(static_cast<unsigned char>(w.back())))
    return w;
  if (EndsWith(w, "ies")) {
    w.resize(w.size() - 3);
    w += "y";
  } else if (EndsWith(w, "oes") || EndsWith(w, "ches") || EndsWith(w, "shes") ||
             EndsWith(w, "xes") || EndsWith(w, "sses")) {
    w.resize(w.size() - 2);
  } else if (EndsWith(w, "s") && !EndsWith(w, "ss") && !EndsWith(w, "us")) {
    w.resize(w.size() - 1);
  }
  if (w.size() > 3 && EndsWith(w, "ie")) {
    w.resize(w.size() - 2);
    w += "y";
  }
  return w;
}

// Ranks phrase kinds for "first wins" decisions among equal phrases.
int KindRank(MatchKind k) { return static_cast<int>(k); }

double KindScore(MatchKind k) {
  switch (k) {
    case MatchKind::kExact:
      return 1.0;
    case MatchKind::kSynonym:
      return 0.95;
    case MatchKind::kProductType:
      return 0.9;
    case MatchKind::kTransliteration:
      return 0.85;
    case MatchKind::kContained:
      return 0.7;
    case MatchKind::kFuzzy:
      return 0.6;
    case MatchKind::kNone:
      break;
  }
  return 0.0;
}

Result<std::vector<std::string>> ReadStrings(const nlohmann::json& j,
                                             const std::string& where) {
  std::vector<std::string> out;
  if (!j.is_array())
    return InvalidArgument(where + ": must be an array of strings");
  for (size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_string() || j[i].get<std::string>().empty())
      return InvalidArgument(
          StrFormat("%s[%zu]: must be a non-empty string", where.c_str(), i));
    out.push_back(j[i].get<std::string>());
  }
  return out;
}

}  // namespace

std::string_view MatchKindName(MatchKind kind) {
  switch (kind) {
    case MatchKind::kNone:
      return "none";
    case MatchKind::kExact:
      return "exact";
    case MatchKind::kSynonym:
      return "synonym";
    case MatchKind::kProductType:
      return "product_type";
    case MatchKind::kTransliteration:
      return "transliteration";
    case MatchKind::kContained:
      return "contained";
    case MatchKind::kFuzzy:
      return "fuzzy";
  }
  return "none";
}

int MaxEditsFor(size_t length) {
  if (length <= 3) return 0;
  if (length <= 6) return 1;
  return 2;
}

int EditDistance(std::string_view a, std::string_view b, int max_distance) {
  const int n = static_cast<int>(a.size());
  const int m = static_cast<int>(b.size());
  if (std::abs(n - m) > max_distance) return max_distance + 1;
  // Three rows: i−2, i−1, i (the transposition looks two rows back).
  std::vector<int> prev2(m + 1), prev(m + 1), cur(m + 1);
  for (int j = 0; j <= m; ++j) prev[j] = j;
  for (int i = 1; i <= n; ++i) {
    cur[0] = i;
    int row_min = cur[0];
    for (int j = 1; j <= m; ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      int v = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        v = std::min(v, prev2[j - 2] + 1);
      cur[j] = v;
      row_min = std::min(row_min, v);
    }
    if (row_min > max_distance) return max_distance + 1;
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return std::min(prev[m], max_distance + 1);
}

std::filesystem::path Ontology::DefaultPath() {
  return std::filesystem::path(GIST_CORE_DATA_DIR) / "ontology.json";
}

Result<Ontology> Ontology::Load(const std::filesystem::path& path) {
  GIST_ASSIGN_OR_RETURN(nlohmann::json j, ReadJsonFile(path.string()));
  return FromJson(j, path.string());
}

Result<Ontology> Ontology::FromJson(const nlohmann::json& j,
                                    std::string_view source) {
  const std::string src(source);
  auto fail = [&](const std::string& what) {
    return InvalidArgument(src + ": " + what);
  };
  Ontology o;
  JsonReader r(j, "");
  int version = 0;
  std::string about;
  nlohmann::json zones, categories, zone_keywords, attributes, translit,
      stop_words, dish_cues, dishes;
  r.Required("format_version", version);
  r.Optional("about", about);
  r.Required("zones", zones);
  r.Required("categories", categories);
  r.Optional("zone_keywords", zone_keywords);
  r.Optional("attributes", attributes);
  r.Optional("transliterations", translit);
  r.Optional("stop_words", stop_words);
  r.Optional("dish_cues", dish_cues);
  r.Optional("dishes", dishes);
  if (auto s = r.Finish(); !s)
    return std::unexpected(s.error().WithContext(src));
  if (version != kOntologyFormatVersion)
    return fail(StrFormat("format_version = %d: only %d is supported",
                          version,
                          kOntologyFormatVersion));
  for (const char* key : {"zones", "categories"}) {
    const nlohmann::json& a = std::string(key) == "zones" ? zones : categories;
    if (!a.is_array() || a.empty())
      return fail(std::string(key) + ": must be a non-empty array");
  }

  // Transliterations first: canonical words depend on them.
  if (!translit.is_null()) {
    nlohmann::json variants, rules;
    JsonReader t(translit, "transliterations");
    t.Optional("variants", variants);
    t.Optional("rules", rules);
    if (auto s = t.Finish(); !s)
      return std::unexpected(s.error().WithContext(src));
    if (!variants.is_null()) {
      if (!variants.is_array())
        return fail("transliterations.variants: must be an array");
      for (size_t i = 0; i < variants.size(); ++i) {
        const std::string where =
            StrFormat("transliterations.variants[%zu]", i);
        std::string canonical;
        nlohmann::json list;
        JsonReader v(variants[i], where);
        v.Required("canonical", canonical);
        v.Required("variants", list);
        if (auto s = v.Finish(); !s)
          return std::unexpected(s.error().WithContext(src));
        auto words = ReadStrings(list, where + ".variants");
        if (!words) return std::unexpected(words.error().WithContext(src));
        const std::string c = NormaliseLabelText(canonical);
        if (c.empty() || c.find(' ') != std::string::npos)
          return fail(where + ".canonical '" + canonical +
                      "': must be one word");
        for (const std::string& w : *words) {
          const std::string n = NormaliseLabelText(w);
          if (n.empty() || n.find(' ') != std::string::npos)
            return fail(where + ".variants '" + w + "': must be one word");
          auto [it, inserted] = o.variants_.emplace(n, c);
          if (!inserted && it->second != c)
            return fail(where + ".variants '" + w +
                        "': already a variant of '" + it->second + "'");
        }
      }
    }
    if (!rules.is_null()) {
      if (!rules.is_array())
        return fail("transliterations.rules: must be an array");
      for (size_t i = 0; i < rules.size(); ++i) {
        const std::string where = StrFormat("transliterations.rules[%zu]", i);
        std::string from, to;
        JsonReader v(rules[i], where);
        v.Required("from", from);
        v.Required("to", to);
        if (auto s = v.Finish(); !s)
          return std::unexpected(s.error().WithContext(src));
        if (from.empty() || NormaliseLabelText(from) != from ||
            from.find(' ') != std::string::npos)
          return fail(where + ".from '" + from +
                      "': must be lower-case letters or digits");
        if (NormaliseLabelText(to) != to || to.find(' ') != std::string::npos)
          return fail(where + ".to '" + to +
                      "': must be lower-case letters or digits");
        o.rules_.emplace_back(from, to);
      }
    }
  }
  if (!stop_words.is_null()) {
    auto words = ReadStrings(stop_words, "stop_words");
    if (!words) return std::unexpected(words.error().WithContext(src));
    for (const auto& w : *words)
      for (const auto& c : o.CanonicalWords(w)) o.stop_words_.push_back(c);
    std::sort(o.stop_words_.begin(), o.stop_words_.end());
  }
  if (!dish_cues.is_null()) {
    auto cues = ReadStrings(dish_cues, "dish_cues");
    if (!cues) return std::unexpected(cues.error().WithContext(src));
    for (const auto& c : *cues) o.dish_cues_.push_back(o.CanonicalWords(c));
    // Longest first, so "ingredients for" wins over "ingredients".
    std::stable_sort(
        o.dish_cues_.begin(),
        o.dish_cues_.end(),
        [](const auto& a, const auto& b) { return a.size() > b.size(); });
  }

  // Zones.
  std::set<std::string> ids;
  for (size_t i = 0; i < zones.size(); ++i) {
    const std::string where = StrFormat("zones[%zu]", i);
    OntologyZone z;
    nlohmann::json syn = nlohmann::json::array();
    JsonReader v(zones[i], where);
    v.Required("id", z.id);
    v.Required("name", z.name);
    v.Optional("synonyms", syn);
    if (auto s = v.Finish(); !s)
      return std::unexpected(s.error().WithContext(src));
    if (z.id.empty() || z.name.empty())
      return fail(where + ": id and name must be non-empty");
    if (!ids.insert(z.id).second)
      return fail(where + ": duplicate zone id '" + z.id + "'");
    auto words = ReadStrings(syn, where + ".synonyms");
    if (!words) return std::unexpected(words.error().WithContext(src));
    z.synonyms = *words;
    o.zones_.push_back(std::move(z));
  }

  // Attributes.
  if (!attributes.is_null()) {
    if (!attributes.is_array()) return fail("attributes: must be an array");
    std::set<std::string> attr_ids;
    for (size_t i = 0; i < attributes.size(); ++i) {
      const std::string where = StrFormat("attributes[%zu]", i);
      OntologyAttribute a;
      nlohmann::json syn = nlohmann::json::array();
      JsonReader v(attributes[i], where);
      v.Required("id", a.id);
      v.Optional("name", a.name);
      v.Optional("synonyms", syn);
      if (auto s = v.Finish(); !s)
        return std::unexpected(s.error().WithContext(src));
      if (a.id.empty()) return fail(where + ": id must be non-empty");
      if (a.name.empty()) a.name = a.id;
      if (!attr_ids.insert(a.id).second)
        return fail(where + ": duplicate attribute id '" + a.id + "'");
      auto words = ReadStrings(syn, where + ".synonyms");
      if (!words) return std::unexpected(words.error().WithContext(src));
      a.synonyms = *words;
      const int index = static_cast<int>(o.attributes_.size());
      std::vector<std::string> phrases = a.synonyms;
      phrases.push_back(a.id);
      phrases.push_back(a.name);
      for (const auto& p : phrases) {
        const std::string key = Join(o.CanonicalWords(p));
        if (key.empty()) continue;
        auto [it, inserted] = o.attribute_phrases_.emplace(key, index);
        if (!inserted && it->second != index)
          return fail(where + " (" + a.id + "): phrase '" + p +
                      "' already names attribute " +
                      o.attributes_[it->second].id);
      }
      o.attributes_.push_back(std::move(a));
    }
  }
  auto attribute_list =
      [&](const nlohmann::json& list,
          const std::string& where) -> Result<std::vector<int>> {
    GIST_ASSIGN_OR_RETURN(std::vector<std::string> names,
                          ReadStrings(list, where));
    std::vector<int> out;
    for (const auto& n : names) {
      const int a = o.FindAttribute(n);
      if (a < 0)
        return InvalidArgument(where + ": unknown attribute '" + n + "'");
      out.push_back(a);
    }
    return out;
  };

  // Phrases of zones (names, synonyms, id words): zone-only targets.
  auto add_phrase = [&](const std::string& text,
                        PhraseTarget target,
                        const std::string& where) -> Status {
    const std::vector<std::string> words = o.CanonicalWords(text);
    if (words.empty()) return Ok();
    const std::string key = Join(words);
    auto it = o.phrases_.find(key);
    if (it != o.phrases_.end()) {
      PhraseTarget& old = it->second;
      if (target.category >= 0 && old.category >= 0 &&
          old.category != target.category)
        return InvalidArgument(where + " '" + text + "': phrase '" + key +
                               "' already belongs to category " +
                               o.categories_[old.category].id);
      // A category phrase takes over a zone-only one (more specific).
      if (old.category < 0 && target.category >= 0)
        old = target;
      else if (old.category == target.category &&
               KindRank(target.kind) < KindRank(old.kind))
        old = target;
    } else {
      o.phrases_.emplace(key, target);
    }
    o.phonetic_phrases_.emplace(o.PhoneticPhrase(words), target);
    o.max_phrase_words_ =
        std::max(o.max_phrase_words_, static_cast<int>(words.size()));
    return Ok();
  };

  // Categories.
  std::set<std::string> cat_ids;
  for (size_t i = 0; i < categories.size(); ++i) {
    std::string where = StrFormat("categories[%zu]", i);
    OntologyCategory c;
    std::string zone;
    nlohmann::json syn = nlohmann::json::array(),
                   attrs = nlohmann::json::array(),
                   types = nlohmann::json::array();
    JsonReader v(categories[i], where);
    v.Required("id", c.id);
    v.Required("name", c.name);
    v.Required("zone", zone);
    v.Optional("synonyms", syn);
    v.Optional("attributes", attrs);
    v.Optional("product_types", types);
    if (auto s = v.Finish(); !s)
      return std::unexpected(s.error().WithContext(src));
    if (c.id.empty() || c.name.empty())
      return fail(where + ": id and name must be non-empty");
    where += " (" + c.id + ")";
    if (!cat_ids.insert(c.id).second)
      return fail(where + ": duplicate category id");
    c.zone = o.FindZone(zone);
    if (c.zone < 0) return fail(where + ".zone: unknown zone '" + zone + "'");
    auto words = ReadStrings(syn, where + ".synonyms");
    if (!words) return std::unexpected(words.error().WithContext(src));
    c.synonyms = *words;
    auto al = attribute_list(attrs, where + ".attributes");
    if (!al) return std::unexpected(al.error().WithContext(src));
    c.attributes = *al;
    if (!types.is_array())
      return fail(where + ".product_types: must be an array");
    for (size_t t = 0; t < types.size(); ++t) {
      const std::string tw =
          StrFormat("%s.product_types[%zu]", where.c_str(), t);
      ProductType pt;
      if (types[t].is_string()) {
        pt.name = types[t].get<std::string>();
      } else {
        nlohmann::json ta = nlohmann::json::array();
        JsonReader tr(types[t], tw);
        tr.Required("name", pt.name);
        tr.Optional("attributes", ta);
        if (auto s = tr.Finish(); !s)
          return std::unexpected(s.error().WithContext(src));
        auto tal = attribute_list(ta, tw + ".attributes");
        if (!tal) return std::unexpected(tal.error().WithContext(src));
        pt.attributes = *tal;
      }
      if (NormaliseLabelText(pt.name).empty())
        return fail(tw + ": name must have letters or digits");
      c.product_types.push_back(std::move(pt));
    }
    o.categories_.push_back(std::move(c));
  }
  for (size_t z = 0; z < o.zones_.size(); ++z) {
    const OntologyZone& zone = o.zones_[z];
    PhraseTarget target{-1, static_cast<int>(z), -1, MatchKind::kSynonym};
    std::vector<std::string> phrases = zone.synonyms;
    phrases.push_back(zone.name);
    for (const auto& p : phrases)
      if (auto s = add_phrase(
              p, target, StrFormat("zones[%zu] (%s)", z, zone.id.c_str()));
          !s)
        return std::unexpected(s.error().WithContext(src));
  }
  for (size_t i = 0; i < o.categories_.size(); ++i) {
    const OntologyCategory& c = o.categories_[i];
    const std::string where =
        StrFormat("categories[%zu] (%s)", i, c.id.c_str());
    const int ci = static_cast<int>(i);
    auto add = [&](const std::string& text,
                   MatchKind kind,
                   int type,
                   const std::string& w) -> Status {
      return add_phrase(text, PhraseTarget{ci, c.zone, type, kind}, w);
    };
    std::string id_words = c.id;
    std::replace(id_words.begin(), id_words.end(), '_', ' ');
    if (auto s = add(c.name, MatchKind::kExact, -1, where + ".name"); !s)
      return std::unexpected(s.error().WithContext(src));
    if (auto s = add(id_words, MatchKind::kExact, -1, where + ".id"); !s)
      return std::unexpected(s.error().WithContext(src));
    for (size_t k = 0; k < c.synonyms.size(); ++k)
      if (auto s = add(c.synonyms[k],
                       MatchKind::kSynonym,
                       -1,
                       StrFormat("%s.synonyms[%zu]", where.c_str(), k));
          !s)
        return std::unexpected(s.error().WithContext(src));
    for (size_t k = 0; k < c.product_types.size(); ++k)
      if (auto s = add(c.product_types[k].name,
                       MatchKind::kProductType,
                       static_cast<int>(k),
                       StrFormat("%s.product_types[%zu]", where.c_str(), k));
          !s)
        return std::unexpected(s.error().WithContext(src));
  }

  // Zone keywords.
  if (!zone_keywords.is_null()) {
    if (!zone_keywords.is_array())
      return fail("zone_keywords: must be an array");
    for (size_t i = 0; i < zone_keywords.size(); ++i) {
      const std::string where = StrFormat("zone_keywords[%zu]", i);
      std::string word, zone;
      JsonReader v(zone_keywords[i], where);
      v.Required("word", word);
      v.Required("zone", zone);
      if (auto s = v.Finish(); !s)
        return std::unexpected(s.error().WithContext(src));
      const int z = o.FindZone(zone);
      if (z < 0) return fail(where + ".zone: unknown zone '" + zone + "'");
      const auto w = o.CanonicalWords(word);
      if (w.size() != 1)
        return fail(where + ".word '" + word + "': must be one word");
      o.zone_keywords_.emplace_back(w[0], z);
    }
  }

  // Vocabulary for fuzzy correction.
  std::set<std::string> vocab;
  for (const auto& [key, target] : o.phrases_)
    for (auto& w : SplitWords(key)) vocab.insert(w);
  for (const auto& [key, a] : o.attribute_phrases_)
    for (auto& w : SplitWords(key)) vocab.insert(w);

  // Dishes (after the categories: ingredients must resolve).
  if (!dishes.is_null()) {
    if (!dishes.is_array()) return fail("dishes: must be an array");
    std::set<std::string> dish_ids;
    for (size_t i = 0; i < dishes.size(); ++i) {
      std::string where = StrFormat("dishes[%zu]", i);
      Dish d;
      nlohmann::json syn = nlohmann::json::array(), ingredients;
      JsonReader v(dishes[i], where);
      v.Required("id", d.id);
      v.Required("name", d.name);
      v.Optional("synonyms", syn);
      v.Required("ingredients", ingredients);
      if (auto s = v.Finish(); !s)
        return std::unexpected(s.error().WithContext(src));
      where += " (" + d.id + ")";
      if (!dish_ids.insert(d.id).second)
        return fail(where + ": duplicate dish id");
      auto words = ReadStrings(syn, where + ".synonyms");
      if (!words) return std::unexpected(words.error().WithContext(src));
      d.synonyms = *words;
      auto ing = ReadStrings(ingredients, where + ".ingredients");
      if (!ing) return std::unexpected(ing.error().WithContext(src));
      if (ing->empty()) return fail(where + ".ingredients: must not be empty");
      d.ingredients = *ing;
      for (size_t k = 0; k < d.ingredients.size(); ++k) {
        const CategoryMatch m = o.Resolve(d.ingredients[k]);
        if (m.category < 0 || m.kind == MatchKind::kFuzzy ||
            m.kind == MatchKind::kContained)
          return fail(
              StrFormat("%s.ingredients[%zu] '%s': not a category or "
                        "product-type phrase of the ontology",
                        where.c_str(),
                        k,
                        d.ingredients[k].c_str()));
        d.ingredient_categories.push_back(m.category);
      }
      const int index = static_cast<int>(o.dishes_.size());
      std::vector<std::string> phrases = d.synonyms;
      phrases.push_back(d.name);
      std::string id_words = d.id;
      std::replace(id_words.begin(), id_words.end(), '_', ' ');
      phrases.push_back(id_words);
      for (const auto& p : phrases) {
        const auto cw = o.CanonicalWords(p);
        if (cw.empty()) continue;
        auto [it, inserted] = o.dish_phrases_.emplace(Join(cw), index);
        if (!inserted && it->second != index)
          return fail(where + ": phrase '" + p + "' already names dish " +
                      o.dishes_[it->second].id);
        o.dish_phonetic_.emplace(o.PhoneticPhrase(cw), index);
        for (auto& w : cw) vocab.insert(w);
      }
      o.dishes_.push_back(std::move(d));
    }
  }
  o.vocabulary_.assign(vocab.begin(), vocab.end());
  return o;
}

int Ontology::FindZone(std::string_view id) const {
  for (size_t i = 0; i < zones_.size(); ++i)
    if (zones_[i].id == id) return static_cast<int>(i);
  return -1;
}
int Ontology::FindCategory(std::string_view id) const {
  for (size_t i = 0; i < categories_.size(); ++i)
    if (categories_[i].id == id) return static_cast<int>(i);
  return -1;
}
int Ontology::FindAttribute(std::string_view id) const {
  for (size_t i = 0; i < attributes_.size(); ++i)
    if (attributes_[i].id == id) return static_cast<int>(i);
  return -1;
}

std::vector<std::string> Ontology::CanonicalWords(std::string_view text) const {
  std::vector<std::string> words = SplitWords(NormaliseLabelText(text));
  std::vector<std::string> out;
  out.reserve(words.size());
  for (std::string& w : words) {
    if (w == "and" || w == "n") continue;
    if (auto it = variants_.find(w); it != variants_.end()) {
      out.push_back(it->second);
      continue;
    }
    std::string folded = FoldPlural(w);
    if (auto it = variants_.find(folded); it != variants_.end())
      folded = it->second;
    out.push_back(std::move(folded));
  }
  return out;
}

std::string Ontology::PhoneticKey(std::string_view word) const {
  std::string w(word);
  for (const auto& [from, to] : rules_) {
    size_t at = 0;
    while ((at = w.find(from, at)) != std::string::npos) {
      w.replace(at, from.size(), to);
      at += to.size();
    }
  }
  return w;
}

std::string Ontology::PhoneticPhrase(
    const std::vector<std::string>& words) const {
  std::string out;
  for (size_t i = 0; i < words.size(); ++i) {
    if (i) out.push_back(' ');
    out += PhoneticKey(words[i]);
  }
  return out;
}

bool Ontology::IsStopWord(std::string_view w) const {
  return std::binary_search(stop_words_.begin(), stop_words_.end(), w);
}

CategoryMatch Ontology::LookUp(const std::vector<std::string>& words,
                               bool transliterated) const {
  CategoryMatch m;
  if (words.empty()) return m;
  auto fill =
      [&](const PhraseTarget& t, MatchKind kind, const std::string& key) {
        m.kind = kind;
        m.category = t.category;
        m.zone = t.zone;
        m.product_type = t.product_type;
        m.matched = key;
        m.score = KindScore(kind);
      };
  const std::string whole = Join(words);
  if (auto it = phrases_.find(whole); it != phrases_.end()) {
    fill(it->second,
         transliterated ? MatchKind::kTransliteration : it->second.kind,
         whole);
    return m;
  }
  if (auto it = phonetic_phrases_.find(PhoneticPhrase(words));
      it != phonetic_phrases_.end()) {
    fill(it->second, MatchKind::kTransliteration, whole);
    return m;
  }
  // Longest phrase inside; a category phrase beats a zone-only one of the
  // same length; rightmost on ties.
  const int n = static_cast<int>(words.size());
  for (int len = std::min(n - 1, max_phrase_words_); len >= 1; --len) {
    const PhraseTarget* best = nullptr;
    std::string best_key;
    for (int begin = n - len; begin >= 0; --begin) {
      const std::string key = Join(words, begin, begin + len);
      const PhraseTarget* t = nullptr;
      if (auto it = phrases_.find(key); it != phrases_.end()) {
        t = &it->second;
      } else if (auto pit = phonetic_phrases_.find(PhoneticPhrase(
                     {words.begin() + begin, words.begin() + begin + len}));
                 pit != phonetic_phrases_.end()) {
        t = &pit->second;
      }
      if (!t) continue;
      if (!best || (best->category < 0 && t->category >= 0)) {
        best = t;
        best_key = key;
      }
    }
    if (best) {
      fill(*best, MatchKind::kContained, best_key);
      m.score = KindScore(MatchKind::kContained) * (0.5 + 0.5 * len / n);
      return m;
    }
  }
  return m;
}

CategoryMatch Ontology::ResolveWords(
    const std::vector<std::string>& raw) const {
  std::vector<std::string> words;
  for (const auto& w : raw)
    if (!IsStopWord(w)) words.push_back(w);
  // The text as it is first ("Good Day", "Jackfruit in Syrup" hold stop
  // words), then without its stop words.
  CategoryMatch m = LookUp(raw, false);
  if (m.ok() && m.kind != MatchKind::kContained) return m;
  if (words.empty() || words.size() == raw.size()) {
    if (m.ok()) return m;
    words = raw;
  } else {
    CategoryMatch without = LookUp(words, false);
    if (without.ok()) return without;
    if (m.ok()) return m;
  }
  // Fuzzy: correct each word unknown to the vocabulary to its nearest word.
  std::vector<std::string> corrected = words;
  std::vector<std::pair<std::string, std::string>> corrections;
  for (std::string& w : corrected) {
    if (std::binary_search(vocabulary_.begin(), vocabulary_.end(), w)) continue;
    const int max_edits = MaxEditsFor(w.size());
    if (max_edits == 0) continue;
    int best = max_edits + 1;
    const std::string* best_word = nullptr;
    for (const std::string& v : vocabulary_) {
      const int d =
          EditDistance(w, v, best - 1 < max_edits ? best - 1 : max_edits);
      if (d < best) {
        best = d;
        best_word = &v;
        if (d == 1) break;  // closest possible for an unknown word
      }
    }
    if (best_word) {
      corrections.emplace_back(w, *best_word);
      w = *best_word;
    }
  }
  if (corrections.empty()) return m;
  m = LookUp(corrected, false);
  if (!m.ok()) return m;
  m.kind = MatchKind::kFuzzy;
  m.score = std::min(m.score, KindScore(MatchKind::kFuzzy));
  m.corrections = std::move(corrections);
  return m;
}

CategoryMatch Ontology::Resolve(std::string_view text) const {
  const std::vector<std::string> words = CanonicalWords(text);
  CategoryMatch m = ResolveWords(words);
  // A transliteration variant changed a word on the way: say so, unless the
  // match is weaker anyway.
  if (m.ok() && KindRank(m.kind) < KindRank(MatchKind::kTransliteration)) {
    const std::vector<std::string> plain = SplitWords(NormaliseLabelText(text));
    for (const auto& w : plain) {
      if (variants_.count(w) || variants_.count(FoldPlural(w))) {
        m.kind = MatchKind::kTransliteration;
        m.score = KindScore(MatchKind::kTransliteration);
        break;
      }
    }
  }
  return m;
}

CategoryMatch Ontology::CategoryOfLabel(const ProductLabel& label) const {
  CategoryMatch m = Resolve(label.category);
  if (m.category >= 0) return m;
  // The category text named only a zone ("Spices", "Frozen"): the name may
  // say which category; keep the category text's zone when it does not.
  CategoryMatch by_name = Resolve(label.name);
  if (by_name.category >= 0 && (m.zone < 0 || by_name.zone == m.zone))
    return by_name;
  if (m.ok()) return m;
  return by_name;
}

int Ontology::ZoneKeyword(const std::vector<std::string>& words) const {
  for (const auto& [word, zone] : zone_keywords_)
    if (std::find(words.begin(), words.end(), word) != words.end()) return zone;
  return -1;
}

std::vector<PhraseSpan> Ontology::FindAttributes(
    const std::vector<std::string>& words) const {
  std::vector<PhraseSpan> spans;
  const int n = static_cast<int>(words.size());
  std::vector<bool> used(n, false);
  for (int len = std::min(n, 4); len >= 1; --len) {
    for (int b = 0; b + len <= n; ++b) {
      bool free = true;
      for (int k = b; k < b + len; ++k) free = free && !used[k];
      if (!free) continue;
      auto it = attribute_phrases_.find(Join(words, b, b + len));
      if (it == attribute_phrases_.end()) continue;
      for (int k = b; k < b + len; ++k) used[k] = true;
      spans.push_back({b, b + len, it->second});
    }
  }
  std::sort(
      spans.begin(), spans.end(), [](const PhraseSpan& a, const PhraseSpan& b) {
        return a.begin < b.begin;
      });
  return spans;
}

std::vector<int> Ontology::AttributesOf(int category, int product_type) const {
  std::vector<int> out;
  if (category < 0 || category >= static_cast<int>(categories_.size()))
    return out;
  const OntologyCategory& c = categories_[category];
  out = c.attributes;
  if (product_type >= 0 &&
      product_type < static_cast<int>(c.product_types.size()))
    for (int a : c.product_types[product_type].attributes)
      if (std::find(out.begin(), out.end(), a) == out.end()) out.push_back(a);
  return out;
}

std::vector<PhraseSpan> Ontology::FindDishCues(
    const std::vector<std::string>& words) const {
  std::vector<PhraseSpan> spans;
  const int n = static_cast<int>(words.size());
  std::vector<bool> used(n, false);
  for (size_t c = 0; c < dish_cues_.size(); ++c) {
    const auto& cue = dish_cues_[c];
    const int len = static_cast<int>(cue.size());
    if (len == 0) continue;
    for (int b = 0; b + len <= n; ++b) {
      bool match = true;
      for (int k = 0; k < len && match; ++k)
        match = !used[b + k] && words[b + k] == cue[k];
      if (!match) continue;
      for (int k = 0; k < len; ++k) used[b + k] = true;
      spans.push_back({b, b + len, static_cast<int>(c)});
    }
  }
  std::sort(
      spans.begin(), spans.end(), [](const PhraseSpan& a, const PhraseSpan& b) {
        return a.begin < b.begin;
      });
  return spans;
}

int Ontology::ResolveDish(const std::vector<std::string>& raw) const {
  std::vector<std::string> words;
  for (const auto& w : raw)
    if (!IsStopWord(w)) words.push_back(w);
  if (words.empty()) return -1;
  if (auto it = dish_phrases_.find(Join(words)); it != dish_phrases_.end())
    return it->second;
  if (auto it = dish_phonetic_.find(PhoneticPhrase(words));
      it != dish_phonetic_.end())
    return it->second;
  // Fuzzy on the whole phrase against every dish phrase.
  const std::string whole = Join(words);
  const int max_edits = MaxEditsFor(whole.size());
  int best = max_edits + 1, best_dish = -1;
  for (const auto& [phrase, dish] : dish_phrases_) {
    const int d = EditDistance(whole, phrase, max_edits);
    if (d < best || (d == best && dish < best_dish)) {
      best = d;
      best_dish = dish;
    }
  }
  return best <= max_edits ? best_dish : -1;
}

ZoneAssigner::~ZoneAssigner() = default;

namespace {

class OntologyZoneAssigner final : public ZoneAssigner {
 public:
  explicit OntologyZoneAssigner(const Ontology& o) : o_(o) {}
  std::string ZoneOf(const ProductLabel& label) const override {
    std::vector<std::string> words = o_.CanonicalWords(label.name);
    for (auto& w : o_.CanonicalWords(label.category)) words.push_back(w);
    if (int z = o_.ZoneKeyword(words); z >= 0) return o_.zones()[z].id;
    const CategoryMatch m = o_.CategoryOfLabel(label);
    return m.ok() ? o_.zones()[m.zone].id : std::string();
  }

 private:
  const Ontology& o_;
};

}  // namespace

std::unique_ptr<ZoneAssigner> MakeOntologyZoneAssigner(
    const Ontology& ontology) {
  return std::make_unique<OntologyZoneAssigner>(ontology);
}

}  // namespace gist::semantic
