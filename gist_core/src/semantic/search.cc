#include "gist/semantic/search.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"

namespace gist::semantic {
namespace {

std::string Join(const std::vector<std::string>& w) {
  std::string out;
  for (size_t i = 0; i < w.size(); ++i) {
    if (i) out.push_back(' ');
    out += w[i];
  }
  return out;
}

nlohmann::json Point(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

}  // namespace

// ---------------------------------------------------------------------------
// Options

Status SearchOptions::Validate() const {
  if (max_results < 1 || max_results > 1000)
    return InvalidArgument(StrFormat(
        "search.max_results = %d: must be in [1, 1000]", max_results));
  if (max_query_chars < 16 || max_query_chars > 4096)
    return InvalidArgument(StrFormat(
        "search.max_query_chars = %d: must be in [16, 4096]", max_query_chars));
  if (max_hits_per_ingredient < 1 || max_hits_per_ingredient > 50)
    return InvalidArgument(
        StrFormat("search.max_hits_per_ingredient = %d: must be in [1, 50]",
                  max_hits_per_ingredient));
  return Ok();
}

nlohmann::json ToJson(const SearchOptions& o) {
  return {{"max_results", o.max_results},
          {"max_query_chars", o.max_query_chars},
          {"max_hits_per_ingredient", o.max_hits_per_ingredient},
          {"include_related", o.include_related}};
}

Result<SearchOptions> SearchOptionsFromJson(const nlohmann::json& j,
                                            std::string_view source) {
  SearchOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("max_results", o.max_results);
  r.Optional("max_query_chars", o.max_query_chars);
  r.Optional("max_hits_per_ingredient", o.max_hits_per_ingredient);
  r.Optional("include_related", o.include_related);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(o.Validate());
  return o;
}

std::string_view HitClassName(HitClass c) {
  switch (c) {
    case HitClass::kExact:
      return "exact";
    case HitClass::kAlternative:
      return "alternative";
    case HitClass::kRelated:
      return "related";
  }
  return "related";
}

std::string_view TargetKindName(TargetKind k) {
  switch (k) {
    case TargetKind::kProduct:
      return "product";
    case TargetKind::kZone:
      return "zone";
    case TargetKind::kNone:
      return "none";
  }
  return "none";
}

std::string_view SearchStatusName(SearchStatus s) {
  switch (s) {
    case SearchStatus::kNotRun:
      return "not_run";
    case SearchStatus::kFound:
      return "found";
    case SearchStatus::kZoneEstimate:
      return "zone_estimate";
    case SearchStatus::kPartial:
      return "partial";
    case SearchStatus::kNotFound:
      return "not_found";
    case SearchStatus::kInvalidQuery:
      return "invalid_query";
  }
  return "not_run";
}

std::string_view SearchIntentName(SearchIntent i) {
  switch (i) {
    case SearchIntent::kNone:
      return "none";
    case SearchIntent::kProduct:
      return "product";
    case SearchIntent::kBrand:
      return "brand";
    case SearchIntent::kCategory:
      return "category";
    case SearchIntent::kAttribute:
      return "attribute";
    case SearchIntent::kDish:
      return "dish";
  }
  return "none";
}

nlohmann::json ToJson(const SearchAnswer& a) {
  nlohmann::json hits = nlohmann::json::array();
  for (const SearchHit& h : a.hits) {
    nlohmann::json j = {{"class", HitClassName(h.hit_class)},
                        {"product", h.product_id},
                        {"name", h.name},
                        {"brand", h.brand},
                        {"category", h.category},
                        {"zone", h.zone},
                        {"position_m", Point(h.position_m)},
                        {"access_m", Point(h.access_m)},
                        {"score", std::round(h.score * 1000) / 1000},
                        {"reason", h.reason}};
    if (!h.ingredient.empty()) j["ingredient"] = h.ingredient;
    hits.push_back(std::move(j));
  }
  nlohmann::json targets = nlohmann::json::array();
  for (const SearchTarget& t : a.targets) {
    nlohmann::json j = {{"label", t.label},
                        {"kind", TargetKindName(t.kind)},
                        {"zone", t.zone},
                        {"zone_name", t.zone_name},
                        {"reason", t.reason}};
    if (t.kind != TargetKind::kNone) j["position_m"] = Point(t.position_m);
    if (t.hit >= 0) j["hit"] = t.hit;
    targets.push_back(std::move(j));
  }
  return {{"status", SearchStatusName(a.status)},
          {"message", a.message},
          {"query", a.query},
          {"truncated", a.truncated},
          {"notes", a.notes},
          {"intent", SearchIntentName(a.intent)},
          {"dish", a.dish},
          {"attributes", a.attributes},
          {"category", a.category},
          {"zone", a.zone},
          {"zone_name", a.zone_name},
          {"hits", hits},
          {"targets", targets}};
}

// ---------------------------------------------------------------------------
// Preparation

struct ProductSearch::Query {
  // How one query word met one product word.
  struct WordHit {
    double score = 0.0;  // 1 exact, 0.95 phonetic, 0.8 fuzzy
    int kind = 0;        // 0 exact, 1 phonetic, 2 fuzzy
  };
  std::string label;                    // what is sought
  std::vector<std::string> brand;       // brand words found
  std::vector<std::string> type_words;  // the other content words
  std::vector<int> attributes;
  SearchIntent intent = SearchIntent::kNone;
  CategoryMatch category;
  int zone = -1;  // predicted
  // Per type word: product vocabulary word → how it matched.
  std::vector<std::unordered_map<std::string, WordHit>> word_hits;
};

ProductSearch::ProductSearch(const Ontology& ontology,
                             std::vector<Product> products,
                             const ZoneMap* zones)
    : ontology_(ontology), zones_(zones) {
  const bool any_sharp = std::any_of(products.begin(),
                                     products.end(),
                                     [](const Product& p) { return p.sharp; });
  for (Product& p : products)
    if (p.sharp || !any_sharp) products_.push_back(std::move(p));
  const int veg = ontology_.FindAttribute("vegetarian");
  const int vegan = ontology_.FindAttribute("vegan");
  const int nonveg = ontology_.FindAttribute("non-vegetarian");
  const int organic = ontology_.FindAttribute("organic");
  std::set<std::string> vocab;
  std::set<std::vector<std::string>> brands;
  for (const Product& p : products_) {
    Entry e;
    e.name_words = ontology_.CanonicalWords(p.label.name);
    e.brand_words = ontology_.CanonicalWords(p.label.brand);
    e.name_phrase = Join(e.name_words);
    std::vector<std::string> type = e.name_words;
    if (!e.brand_words.empty() && type.size() >= e.brand_words.size() &&
        std::equal(e.brand_words.begin(), e.brand_words.end(), type.begin()))
      type.erase(type.begin(), type.begin() + e.brand_words.size());
    e.type_phrase = Join(type);
    for (const auto& w : e.name_words)
      e.name_phonetic.push_back(ontology_.PhoneticKey(w));
    CategoryMatch m = ontology_.CategoryOfLabel(p.label);
    e.category = m.category;
    int product_type = m.product_type;
    if (e.category >= 0 && product_type < 0) {
      const CategoryMatch by_name = ontology_.ResolveWords(e.name_words);
      if (by_name.category == e.category) product_type = by_name.product_type;
    }
    std::vector<std::string> all = e.name_words;
    for (auto& w : ontology_.CanonicalWords(p.label.category)) all.push_back(w);
    const int keyword_zone = ontology_.ZoneKeyword(all);
    e.zone = keyword_zone >= 0 ? keyword_zone : m.zone;
    if (e.zone >= 0) e.zone_id = ontology_.zones()[e.zone].id;
    auto set_bit = [&](int a) {
      if (a >= 0 && a < 64) e.attributes |= uint64_t{1} << a;
    };
    for (int a : ontology_.AttributesOf(e.category, product_type)) set_bit(a);
    for (const PhraseSpan& s : ontology_.FindAttributes(e.name_words))
      set_bit(s.index);
    if (keyword_zone >= 0 && ontology_.zones()[keyword_zone].id == "organic")
      set_bit(organic);
    if (nonveg >= 0 && nonveg < 64 && (e.attributes >> nonveg & 1)) {
      if (veg >= 0 && veg < 64) e.attributes &= ~(uint64_t{1} << veg);
      if (vegan >= 0 && vegan < 64) e.attributes &= ~(uint64_t{1} << vegan);
    }
    for (const auto& w : e.name_words) vocab.insert(w);
    for (const auto& w : e.brand_words) vocab.insert(w);
    if (!e.brand_words.empty()) brands.insert(e.brand_words);
    entries_.push_back(std::move(e));
  }
  vocabulary_.assign(vocab.begin(), vocab.end());
  for (const auto& v : vocabulary_)
    vocabulary_phonetic_.push_back(ontology_.PhoneticKey(v));
  brands_.assign(brands.begin(), brands.end());
  // Longest brands first, so "india gate" is found before "india".
  std::stable_sort(
      brands_.begin(), brands_.end(), [](const auto& a, const auto& b) {
        return a.size() > b.size();
      });
}

bool ProductSearch::ZoneFallback(int zone,
                                 Eigen::Vector2d* p_m,
                                 std::string* how) const {
  if (zone < 0) return false;
  const std::string& id = ontology_.zones()[zone].id;
  if (zones_) {
    for (const ZoneSummary& z : zones_->zones) {
      if (z.id == id && z.has_fallback) {
        *p_m = z.fallback_m;
        *how = "is here";
        return true;
      }
    }
  }
  // No zone map: the zone's mapped product nearest to its products' median.
  std::vector<int> members;
  for (size_t i = 0; i < entries_.size(); ++i)
    if (entries_[i].zone == zone) members.push_back(static_cast<int>(i));
  if (members.empty()) return false;
  std::vector<double> xs, ys;
  for (int i : members) {
    xs.push_back(products_[i].position_m.x());
    ys.push_back(products_[i].position_m.y());
  }
  std::nth_element(xs.begin(), xs.begin() + xs.size() / 2, xs.end());
  std::nth_element(ys.begin(), ys.begin() + ys.size() / 2, ys.end());
  const Eigen::Vector2d median(xs[xs.size() / 2], ys[ys.size() / 2]);
  int best = members[0];
  for (int i : members)
    if ((products_[i].position_m - median).squaredNorm() <
        (products_[best].position_m - median).squaredNorm())
      best = i;
  *p_m = products_[best].position_m;
  *how = StrFormat("is around here (near its %zu mapped products)",
                   members.size());
  return true;
}

// ---------------------------------------------------------------------------
// Scoring

std::vector<ProductSearch::Scored> ProductSearch::Score(
    const Query& q, const SearchOptions& options) const {
  std::vector<Scored> out;
  const std::string type_phrase = Join(q.type_words);
  const int n_attr = static_cast<int>(q.attributes.size());
  std::string attr_names;
  for (int a : q.attributes) {
    if (!attr_names.empty()) attr_names += " + ";
    attr_names += ontology_.attributes()[a].id;
  }
  const std::string category_name =
      q.category.category >= 0
          ? ontology_.categories()[q.category.category].name
          : std::string();
  for (size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    Scored best;
    best.product = static_cast<int>(i);
    auto offer = [&](HitClass c, double score, std::string reason) {
      if (c == HitClass::kRelated && !options.include_related) return;
      if (score > best.score) {
        best.hit_class = c;
        best.score = score;
        best.reason = std::move(reason);
      }
    };
    const bool brand_match = !q.brand.empty() && e.brand_words == q.brand;
    // Word matching: every type word against the name and brand words.
    int matched = 0;
    double sum = 0.0;
    int worst_kind = 0;
    std::string worst_word;
    for (size_t w = 0; w < q.type_words.size(); ++w) {
      double b = 0.0;
      int kind = 0;
      auto look = [&](const std::string& pw) {
        auto it = q.word_hits[w].find(pw);
        if (it != q.word_hits[w].end() && it->second.score > b) {
          b = it->second.score;
          kind = it->second.kind;
        }
      };
      for (const auto& pw : e.name_words) look(pw);
      for (const auto& pw : e.brand_words) look(pw);
      if (b > 0) {
        ++matched;
        sum += b;
        if (kind > worst_kind) {
          worst_kind = kind;
          worst_word = q.type_words[w];
        }
      }
    }
    const bool all_words = !q.type_words.empty() &&
                           matched == static_cast<int>(q.type_words.size());
    const int extra =
        std::max(0,
                 static_cast<int>(e.name_words.size()) - matched -
                     static_cast<int>(brand_match ? q.brand.size() : 0));
    int attr_hits = 0;
    for (int a : q.attributes)
      if (a < 64 && (e.attributes >> a & 1)) ++attr_hits;

    switch (q.intent) {
      case SearchIntent::kBrand:
        if (brand_match)
          offer(HitClass::kExact,
                0.85,
                "brand match: " + products_[i].label.brand);
        break;
      case SearchIntent::kAttribute:
        if (n_attr > 0 && attr_hits == n_attr)
          offer(HitClass::kAlternative,
                0.55 + 0.02 * n_attr + (e.zone == q.zone ? 0.05 : 0.0),
                "attribute: " + attr_names);
        else if (attr_hits > 0)
          offer(
              HitClass::kRelated,
              0.25 * attr_hits / n_attr,
              "attribute: " + [&] {
                std::string s;
                for (int a : q.attributes)
                  if (a < 64 && (e.attributes >> a & 1))
                    s +=
                        (s.empty() ? "" : " + ") + ontology_.attributes()[a].id;
                return s;
              }());
        break;
      case SearchIntent::kCategory:
      case SearchIntent::kProduct:
      case SearchIntent::kDish:
      case SearchIntent::kNone: {
        if (all_words) {
          const double ws = sum / matched;
          if (q.brand.empty() || brand_match) {
            const bool exact_phrase =
                worst_kind == 0 &&
                (e.type_phrase == type_phrase || e.name_phrase == type_phrase);
            std::string reason =
                exact_phrase ? "exact name match" : "name match";
            if (worst_kind == 1)
              reason = "transliteration match for '" + worst_word + "'";
            if (worst_kind == 2)
              reason = "fuzzy match for '" + worst_word + "'";
            double s =
                exact_phrase ? 1.0 : 0.9 * ws - 0.01 * std::min(extra, 10);
            s -= 0.02 * worst_kind;  // exact words before phonetic, fuzzy
            if (q.intent == SearchIntent::kCategory && !exact_phrase)
              s = std::min(s, 0.8);
            offer(HitClass::kExact, s, reason);
          } else {
            offer(HitClass::kAlternative,
                  0.6 * sum / matched,
                  "same product, different brand");
          }
        } else if (brand_match) {
          offer(HitClass::kRelated, 0.35, "same brand, different product");
        }
        if (q.category.category >= 0 && e.category == q.category.category) {
          if (q.intent == SearchIntent::kCategory)
            offer(HitClass::kExact, 0.75, "category match: " + category_name);
          else
            offer(HitClass::kAlternative,
                  0.45 +
                      0.05 * matched / std::max<size_t>(1, q.type_words.size()),
                  "same category: " + category_name);
        } else if (q.zone >= 0 && e.zone == q.zone) {
          const std::string& zn = ontology_.zones()[q.zone].name;
          if (q.intent == SearchIntent::kCategory && q.category.category < 0)
            offer(HitClass::kExact, 0.7, "zone match: " + zn);
          else
            offer(HitClass::kRelated, 0.2, "same zone: " + zn);
        }
        if (best.score > 0 && attr_hits > 0) best.score += 0.03 * attr_hits;
        break;
      }
    }
    if (best.score > 0) out.push_back(std::move(best));
  }
  std::sort(out.begin(), out.end(), [](const Scored& a, const Scored& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.hit_class != b.hit_class) return a.hit_class < b.hit_class;
    return a.product < b.product;
  });
  return out;
}

SearchHit ProductSearch::MakeHit(const Scored& s) const {
  const Product& p = products_[s.product];
  const Entry& e = entries_[s.product];
  SearchHit h;
  h.hit_class = s.hit_class;
  h.product = s.product;
  h.product_id = p.id;
  // A label without a name (unreadable text): its category text names it.
  h.name = !p.label.name.empty()       ? p.label.name
           : !p.label.category.empty() ? "(unnamed " + p.label.category + ")"
                                       : "(unnamed)";
  h.brand = p.label.brand;
  if (e.category >= 0) h.category = ontology_.categories()[e.category].id;
  h.zone = e.zone_id;
  h.position_m = p.position_m;
  h.access_m = p.access_m;
  h.score = std::min(1.0, s.score);
  h.reason = s.reason;
  return h;
}

SearchTarget ProductSearch::Target(const Query& q,
                                   const std::vector<SearchHit>& hits,
                                   int first,
                                   int end) const {
  SearchTarget t;
  t.label = q.label;
  if (q.zone >= 0) {
    t.zone = ontology_.zones()[q.zone].id;
    t.zone_name = ontology_.zones()[q.zone].name;
  }
  auto take = [&](int i, std::string reason) {
    t.kind = TargetKind::kProduct;
    t.hit = i;
    t.position_m = hits[i].position_m;
    t.reason = std::move(reason);
  };
  for (int i = first; i < end; ++i)
    if (hits[i].hit_class == HitClass::kExact) {
      take(i, hits[i].reason);
      return t;
    }
  // A strong stand-in for a product, but only one in the product's own zone:
  // an organic variant (the organic zone) or a look-alike shelved elsewhere
  // would send the shopper away from where the product belongs, and the
  // zone's fallback does better then. Attribute queries ("sugar free
  // sweets") take any product with the attributes, wherever it stands.
  for (int i = first; i < end; ++i)
    if (hits[i].hit_class == HitClass::kAlternative && hits[i].score >= 0.55 &&
        (!q.attributes.empty() || t.zone.empty() || hits[i].zone.empty() ||
         hits[i].zone == t.zone)) {
      take(i, hits[i].reason);
      return t;
    }
  Eigen::Vector2d p;
  std::string how;
  const bool has_zone_map_fallback =
      zones_ && q.zone >= 0 &&
      std::any_of(zones_->zones.begin(),
                  zones_->zones.end(),
                  [&](const ZoneSummary& z) {
                    return z.id == t.zone && z.has_fallback;
                  });
  if (has_zone_map_fallback && ZoneFallback(q.zone, &p, &how)) {
    t.kind = TargetKind::kZone;
    t.position_m = p;
    t.reason = "not on the map; its zone " + t.zone_name + " " + how;
    return t;
  }
  for (int i = first; i < end; ++i)
    if (hits[i].hit_class == HitClass::kAlternative) {
      take(i, "not on the map; stand-in (" + hits[i].reason + ")");
      return t;
    }
  if (ZoneFallback(q.zone, &p, &how)) {
    t.kind = TargetKind::kZone;
    t.position_m = p;
    t.reason = "not on the map; its zone " + t.zone_name + " " + how;
    return t;
  }
  t.reason = q.zone >= 0
                 ? "not on the map, and its zone (" + t.zone_name +
                       ") is not mapped either"
                 : "not on the map, and the ontology does not know its zone";
  return t;
}

// ---------------------------------------------------------------------------
// Search

Result<SearchAnswer> ProductSearch::Search(std::string_view query,
                                           const SearchOptions& options) const {
  GIST_RETURN_IF_ERROR(options.Validate());
  SearchAnswer a;
  // Sanitise: bounded length, no control characters, ASCII only.
  const size_t limit = static_cast<size_t>(options.max_query_chars);
  if (query.size() > limit) {
    a.truncated = true;
    a.notes.push_back(StrFormat(
        "query truncated to %zu of %zu characters", limit, query.size()));
    query = query.substr(0, limit);
  }
  bool control = false, non_ascii = false;
  a.query.reserve(query.size());
  for (unsigned char c : query) {
    if (c < 0x20 || c == 0x7f) {
      control = true;
      a.query.push_back(' ');
    } else if (c >= 0x80) {
      non_ascii = true;
      a.query.push_back('?');
    } else {
      a.query.push_back(static_cast<char>(c));
    }
  }
  if (control) a.notes.push_back("control characters read as blanks");
  if (non_ascii) a.notes.push_back("non-ASCII characters ignored");

  const std::vector<std::string> words = ontology_.CanonicalWords(a.query);
  if (words.empty()) {
    a.status = SearchStatus::kInvalidQuery;
    a.message = a.query.find_first_not_of(' ') == std::string::npos
                    ? "empty query: nothing to search for"
                    : "the query has no letters or digits to search for";
    return a;
  }

  // Per query word: which product words it meets, and how.
  auto match_words = [&](Query& q) {
    q.word_hits.assign(q.type_words.size(), {});
    for (size_t w = 0; w < q.type_words.size(); ++w) {
      const std::string& qw = q.type_words[w];
      const std::string qp = ontology_.PhoneticKey(qw);
      const int max_edits = MaxEditsFor(qw.size());
      for (size_t k = 0; k < vocabulary_.size(); ++k) {
        const std::string& v = vocabulary_[k];
        Query::WordHit h;
        if (v == qw) {
          h = {1.0, 0};
        } else if (qw.size() >= 4 && vocabulary_phonetic_[k] == qp) {
          // (Short words collide too easily: "gud" and "good".)
          h = {0.95, 1};
        } else if (max_edits > 0 &&
                   EditDistance(qw, v, max_edits) <= max_edits) {
          h = {0.8, 2};
        } else {
          continue;
        }
        q.word_hits[w].emplace(v, h);
      }
    }
  };

  // Builds a query from canonical words (stop words dropped).
  auto parse = [&](const std::vector<std::string>& all, std::string label) {
    Query q;
    q.label = std::move(label);
    std::vector<std::string> content;
    // Stop words go, unless a product on the map uses them ("Good Day").
    for (const auto& w : all)
      if (!ontology_.IsStopWord(w) ||
          std::binary_search(vocabulary_.begin(), vocabulary_.end(), w))
        content.push_back(w);
    if (content.empty()) content = all;
    for (const auto& brand : brands_) {
      auto it = std::search(
          content.begin(), content.end(), brand.begin(), brand.end());
      if (it != content.end()) {
        q.brand = brand;
        content.erase(it, it + brand.size());
        break;
      }
    }
    q.type_words = content;
    const CategoryMatch whole = ontology_.ResolveWords(content);
    const bool tier1 =
        whole.ok() &&
        (whole.kind == MatchKind::kExact || whole.kind == MatchKind::kSynonym ||
         whole.kind == MatchKind::kTransliteration) &&
        whole.product_type < 0;
    std::vector<std::string> residual;
    if (!tier1) {
      const auto spans = ontology_.FindAttributes(content);
      std::vector<bool> used(content.size(), false);
      for (const auto& s : spans) {
        q.attributes.push_back(s.index);
        for (int k = s.begin; k < s.end; ++k) used[k] = true;
      }
      for (size_t k = 0; k < content.size(); ++k)
        if (!used[k]) residual.push_back(content[k]);
    }
    if (content.empty() && !q.brand.empty()) {
      q.intent = SearchIntent::kBrand;
    } else if (tier1) {
      q.intent = SearchIntent::kCategory;
      q.category = whole;
    } else if (!q.attributes.empty() && residual.empty()) {
      q.intent = SearchIntent::kAttribute;
      // The category that has most of the asked attributes (first on ties).
      int best = -1, best_n = 0;
      for (size_t c = 0; c < ontology_.categories().size(); ++c) {
        int n = 0;
        for (int at : q.attributes) {
          const auto& ca = ontology_.categories()[c].attributes;
          if (std::find(ca.begin(), ca.end(), at) != ca.end()) ++n;
        }
        if (n > best_n) {
          best_n = n;
          best = static_cast<int>(c);
        }
      }
      if (best >= 0) {
        q.category.category = best;
        q.category.zone = ontology_.categories()[best].zone;
        q.category.kind = MatchKind::kSynonym;
      }
    } else {
      q.intent = SearchIntent::kProduct;
      q.category = whole;
    }
    q.zone = q.category.zone;
    if (const int kz = ontology_.ZoneKeyword(content); kz >= 0) q.zone = kz;
    match_words(q);
    return q;
  };

  auto describe = [&](const Query& q) {
    if (q.category.category >= 0)
      a.category = ontology_.categories()[q.category.category].id;
    if (q.zone >= 0) {
      a.zone = ontology_.zones()[q.zone].id;
      a.zone_name = ontology_.zones()[q.zone].name;
    }
    for (int at : q.attributes)
      a.attributes.push_back(ontology_.attributes()[at].id);
    if (q.category.kind == MatchKind::kFuzzy)
      for (const auto& [from, to] : q.category.corrections)
        a.notes.push_back("read '" + from + "' as '" + to + "'");
  };

  // Dish cues ("ingredients", "what do i need for").
  int dish = -1;
  std::vector<std::string> rest = words;
  const auto cues = ontology_.FindDishCues(words);
  if (!cues.empty()) {
    rest.clear();
    std::vector<bool> used(words.size(), false);
    for (const auto& s : cues)
      for (int k = s.begin; k < s.end; ++k) used[k] = true;
    for (size_t k = 0; k < words.size(); ++k)
      if (!used[k]) rest.push_back(words[k]);
    dish = ontology_.ResolveDish(rest);
    if (dish < 0 && !rest.empty())
      a.notes.push_back("no dish '" + Join(rest) +
                        "' in the ontology; searched as a product");
    if (rest.empty()) rest = words;
  }

  int answered_dish = -1;
  auto run_dish = [&](int d) {
    answered_dish = d;
    const Dish& dd = ontology_.dishes()[d];
    a.intent = SearchIntent::kDish;
    a.dish = dd.id;
    a.hits.clear();
    a.targets.clear();
    for (const std::string& ingredient : dd.ingredients) {
      Query q = parse(ontology_.CanonicalWords(ingredient), ingredient);
      std::vector<Scored> scored = Score(q, options);
      const int first = static_cast<int>(a.hits.size());
      int kept = 0;
      for (const Scored& s : scored) {
        if (kept >= options.max_hits_per_ingredient) break;
        if (s.hit_class == HitClass::kRelated) continue;
        SearchHit h = MakeHit(s);
        h.ingredient = ingredient;
        a.hits.push_back(std::move(h));
        ++kept;
      }
      a.targets.push_back(
          Target(q, a.hits, first, static_cast<int>(a.hits.size())));
    }
  };

  if (dish >= 0) {
    run_dish(dish);
  } else {
    Query q = parse(rest, a.query);
    std::vector<Scored> scored = Score(q, options);
    const bool has_exact =
        std::any_of(scored.begin(), scored.end(), [](const Scored& s) {
          return s.hit_class == HitClass::kExact;
        });
    const int bare_dish = has_exact ? -1 : ontology_.ResolveDish(rest);
    if (bare_dish >= 0) {
      a.notes.push_back("no product matches; read as the dish '" +
                        ontology_.dishes()[bare_dish].name + "'");
      run_dish(bare_dish);
    } else {
      a.intent = q.intent;
      describe(q);
      for (const Scored& s : scored) {
        if (static_cast<int>(a.hits.size()) >= options.max_results) break;
        a.hits.push_back(MakeHit(s));
      }
      a.targets.push_back(
          Target(q, a.hits, 0, static_cast<int>(a.hits.size())));
    }
  }

  int products = 0, zones = 0, none = 0;
  for (const SearchTarget& t : a.targets) {
    if (t.kind == TargetKind::kProduct) ++products;
    if (t.kind == TargetKind::kZone) ++zones;
    if (t.kind == TargetKind::kNone) ++none;
  }
  if (none == static_cast<int>(a.targets.size()))
    a.status = SearchStatus::kNotFound;
  else if (none > 0)
    a.status = SearchStatus::kPartial;
  else if (zones > 0)
    a.status = SearchStatus::kZoneEstimate;
  else
    a.status = SearchStatus::kFound;
  if (a.intent == SearchIntent::kDish) {
    a.message = StrFormat(
        "dish %s: %zu ingredients, %d located, %d zone estimates, %d unknown",
        ontology_.dishes()[answered_dish].name.c_str(),
        a.targets.size(),
        products,
        zones,
        none);
  } else {
    const SearchTarget& t = a.targets.front();
    std::string where = t.kind == TargetKind::kProduct ? a.hits[t.hit].name
                        : t.kind == TargetKind::kZone  ? "zone " + t.zone_name
                                                       : "nothing";
    a.message = StrFormat("%zu hits; target: %s (%s)",
                          a.hits.size(),
                          where.c_str(),
                          t.reason.c_str());
  }
  return a;
}

}  // namespace gist::semantic
