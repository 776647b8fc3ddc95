// The grocery ontology (paper §4.1–4.2): the store's zone vocabulary, product
// categories with their spelling variants, zones and attribute tags,
// product-type words that imply a category, transliteration rules, and dishes
// decomposed into ingredients. It is data, shipped as
// gist_core/data/ontology.json and loaded by path, so it can grow without a
// rebuild and a model-backed resolver can replace it later (ZoneAssigner).
//
//   GIST_ASSIGN_OR_RETURN(Ontology onto,
//   Ontology::Load(Ontology::DefaultPath())); CategoryMatch m =
//   onto.Resolve("Lentils & Pulses");  // → lentils, exact
//   onto.Resolve("daal").category;                       // → lentils
//   onto.zones()[m.zone].name;                  // "Lentils, beans & pulses"
//   auto assigner = MakeOntologyZoneAssigner(onto);
//   assigner->ZoneOf(label);                    // "lentils_beans_pulses"
//
// Text matching works on *canonical words*: NormaliseLabelText (lower case,
// ASCII letters and digits), the word "and" dropped (so "&" and "and" agree),
// whole-word transliteration variants replaced by their canonical spelling
// (daal → dal), simple plurals folded (pickles → pickle, curries → curry).
// The *phonetic key* of a word applies the transliteration rules (aa → a,
// dh → d, w → v, doubled consonants, ...) so spellings the variant list does
// not know still meet. Fuzzy matching is the optimal-string-alignment edit
// distance (a transposition costs 1) on canonical words: 0 edits up to 3
// letters, 1 up to 6, 2 beyond.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "gist/common/status.h"
#include "gist/semantic/labeler.h"

namespace gist::semantic {

inline constexpr int kOntologyFormatVersion = 1;

struct OntologyZone {
  std::string id;    // "lentils_beans_pulses"
  std::string name;  // "Lentils, beans & pulses"
  std::vector<std::string> synonyms;
};

struct OntologyAttribute {
  std::string id;  // "vegan", "gluten-free"
  std::string name;
  std::vector<std::string> synonyms;  // "plant based", ...
};

struct ProductType {
  std::string name;             // "Chana Dal", "basmati"
  std::vector<int> attributes;  // extra to the category's, attribute indices
};

struct OntologyCategory {
  std::string id;    // "lentils"
  std::string name;  // "Lentils & dals"
  int zone = 0;      // index into Ontology::zones()
  std::vector<std::string> synonyms;
  std::vector<int> attributes;  // attribute indices
  std::vector<ProductType> product_types;
};

struct Dish {
  std::string id;  // "biryani"
  std::string name;
  std::vector<std::string> synonyms;
  std::vector<std::string> ingredients;    // category or product-type phrases
  std::vector<int> ingredient_categories;  // parallel; resolved at load
};

// How a text met the ontology, strongest first.
enum class MatchKind {
  kNone,
  kExact,            // a category's id or display name
  kSynonym,          // one of its synonyms (or a zone's name / synonym)
  kProductType,      // a product-type phrase ("chana dal" → lentils)
  kTransliteration,  // after a transliteration variant or the phonetic key
  kContained,        // a phrase of the ontology inside a longer text
  kFuzzy,            // after correcting misspelt words by edit distance
};
std::string_view MatchKindName(MatchKind kind);  // "exact", "synonym", ...

struct CategoryMatch {
  MatchKind kind = MatchKind::kNone;
  int category = -1;      // -1: none, or only the zone is known ("Spices")
  int zone = -1;          // -1: unknown
  int product_type = -1;  // into the category's product_types, when one matched
  std::string matched;    // the ontology phrase, canonical words
  // Misspelt words and their corrections, "basmtai → basmati" (kFuzzy only).
  std::vector<std::pair<std::string, std::string>> corrections;
  // 1 for an exact id or name, lower for weaker kinds; 0 when unmatched.
  double score = 0.0;
  bool ok() const { return zone >= 0; }
};

// A phrase of words found inside a longer text.
struct PhraseSpan {
  int begin = 0;  // word indices, [begin, end)
  int end = 0;
  int index = -1;  // what it names (an attribute, a dish, ...)
};

class Ontology {
 public:
  // Reads and validates the file. Errors name the file and the entry:
  // "ontology.json: categories[12] (namkeen).product_types[6] 'Chana Dal':
  // phrase 'chana dal' already belongs to category lentils". Every dish
  // ingredient must resolve to a category without fuzzy matching.
  static Result<Ontology> Load(const std::filesystem::path& path);
  static Result<Ontology> FromJson(const nlohmann::json& j,
                                   std::string_view source);
  // GIST_CORE_DATA_DIR/ontology.json (the shipped file).
  static std::filesystem::path DefaultPath();

  const std::vector<OntologyZone>& zones() const { return zones_; }
  const std::vector<OntologyCategory>& categories() const {
    return categories_;
  }
  const std::vector<OntologyAttribute>& attributes() const {
    return attributes_;
  }
  const std::vector<Dish>& dishes() const { return dishes_; }

  // Index by id, −1 when absent.
  int FindZone(std::string_view id) const;
  int FindCategory(std::string_view id) const;
  int FindAttribute(std::string_view id) const;

  // Canonical words of a text (see the file comment).
  std::vector<std::string> CanonicalWords(std::string_view text) const;
  // The phonetic key of one canonical word.
  std::string PhoneticKey(std::string_view word) const;
  bool IsStopWord(std::string_view canonical_word) const;
  // Canonical words of the ontology's own phrases (for fuzzy correction).
  const std::vector<std::string>& vocabulary() const { return vocabulary_; }

  // Free text → category (or zone only). Tries, in order: the whole text as a
  // category phrase (id, name, synonym, product type), as a zone phrase, the
  // same on phonetic keys, the longest category phrase inside the text
  // (rightmost on ties: English puts the head noun last), then all of these
  // after fuzzy correction of unknown words. Cost O(words² + words ×
  // vocabulary) for the fuzzy step, a few µs for a label.
  CategoryMatch Resolve(std::string_view text) const;
  CategoryMatch ResolveWords(const std::vector<std::string>& words) const;

  // A label's category: its category text first, then its name (product-type
  // words). kNone when neither resolves.
  CategoryMatch CategoryOfLabel(const ProductLabel& label) const;
  // The zone a label's words force whatever the category (zone_keywords:
  // "organic" → the Organic section); −1 when none.
  int ZoneKeyword(const std::vector<std::string>& words) const;

  // Attribute phrases inside the words (longest first, non-overlapping).
  std::vector<PhraseSpan> FindAttributes(
      const std::vector<std::string>& words) const;
  // Attributes of a category, and of one of its product types (−1: none).
  std::vector<int> AttributesOf(int category, int product_type) const;

  // Dish cue phrases inside the words ("ingredients", "what do i need for").
  std::vector<PhraseSpan> FindDishCues(
      const std::vector<std::string>& words) const;
  // The dish the words name (name, id words or synonym; whole phrase, then
  // phonetic key, then fuzzy), −1 when none.
  int ResolveDish(const std::vector<std::string>& words) const;

 private:
  struct PhraseTarget {
    int category = -1;
    int zone = -1;
    int product_type = -1;
    MatchKind kind = MatchKind::kNone;
  };
  CategoryMatch LookUp(const std::vector<std::string>& words,
                       bool transliterated) const;
  std::string PhoneticPhrase(const std::vector<std::string>& words) const;

  std::vector<OntologyZone> zones_;
  std::vector<OntologyCategory> categories_;
  std::vector<OntologyAttribute> attributes_;
  std::vector<Dish> dishes_;
  std::vector<std::pair<std::string, int>> zone_keywords_;  // word → zone
  std::unordered_map<std::string, std::string> variants_;  // word → canonical
  std::vector<std::pair<std::string, std::string>> rules_;  // from → to
  std::vector<std::string> stop_words_;
  std::vector<std::vector<std::string>> dish_cues_;  // canonical words

  // Canonical phrase → target; phonetic phrase → target (first wins).
  std::unordered_map<std::string, PhraseTarget> phrases_;
  std::unordered_map<std::string, PhraseTarget> phonetic_phrases_;
  std::unordered_map<std::string, int> attribute_phrases_;  // → attribute
  std::unordered_map<std::string, int> dish_phrases_;       // → dish
  std::unordered_map<std::string, int> dish_phonetic_;
  int max_phrase_words_ = 1;
  std::vector<std::string> vocabulary_;  // sorted, unique
};

// Which zone a product belongs to: the interface the zone map (§4.1) and
// search use, so a model-backed classifier (one VLM prompt over the labels,
// as in the paper) can replace the ontology's rules.
class ZoneAssigner {
 public:
  virtual ~ZoneAssigner();
  // A zone id of the ontology, "" when unknown.
  virtual std::string ZoneOf(const ProductLabel& label) const = 0;
};

// The ontology-backed default: a zone keyword in the label ("organic") first,
// then the category text, then name and product-type words; "" when none
// resolves. `ontology` must outlive the assigner. Thread-safe.
std::unique_ptr<ZoneAssigner> MakeOntologyZoneAssigner(
    const Ontology& ontology);

// Optimal-string-alignment edit distance (insert, delete, substitute,
// transpose adjacent), stopping early above `max_distance` (returns
// max_distance + 1 then). O(|a|·|b|).
int EditDistance(std::string_view a, std::string_view b, int max_distance);
// Edits a word of this length may take and still match: 0 up to 3 letters,
// 1 up to 6, 2 beyond.
int MaxEditsFor(size_t length);

}  // namespace gist::semantic
