// Text embeddings for the semantic localizer (paper §4.3): a pose's expected
// labels and a query frame's observed labels become 768-d L2-normalised
// vectors compared by cosine similarity. The paper encodes with DistilBERT;
// TextEncoder is the interface that model stands behind, and the offline
// default needs no weights:
//
//   HashedTfIdfEncoder encoder;                 // 768-d, word + char n-grams
//   GIST_RETURN_IF_ERROR(encoder.Fit(corpus));  // IDF from the corpus
//   std::vector<float> e(encoder.dim());
//   encoder.Encode("laxmi lentils, tata salt", e);  // ‖e‖ = 1 (or all 0)
//
// Hashed TF-IDF, precisely. The text is lower-cased and split into words at
// every character that is not an ASCII letter or digit. Its features are
//   "w:" + word                          for every word (weight word_weight)
//   "c:" + n-gram of "<" + word + ">"    for every n in [min_ngram, max_ngram]
//                                        (weight char_ngram_weight)
// each counted over the text (tf). A feature's hash is the 64-bit FNV-1a of
// its string; it adds sign · w_group · tf' · idf to dimension hash mod dim,
// where sign = +1 when bit 63 of the hash is 0, else −1 (signed feature
// hashing: collisions cancel in expectation rather than pile up), and tf' =
// 1 + ln(tf) (sublinear). IDF source: the corpus given to Fit — for the pose
// map, the pose documents themselves — with idf = ln((1 + N) / (1 + df)) + 1
// (N documents, df the documents containing the feature); a feature Fit never
// saw gets ln(1 + N) + 1, the rarest possible. Unfitted, every idf is 1. The
// vector is then L2-normalised; a text with no features encodes to zeros.
//
// Everything is in a fixed order (features sorted by hash), so the output is
// the same bit for bit on every run and thread count.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "gist/common/status.h"

namespace gist::localize {

// The paper's embedding size (DistilBERT's hidden size).
inline constexpr int kEmbeddingDim = 768;

class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  // Identifies the encoder and its settings in posemap.bin ("tfidf-...").
  virtual std::string name() const = 0;
  virtual int dim() const = 0;
  // Adapts the encoder to the documents it will compare (the pose-map
  // texts) before they are encoded; an encoder with nothing to learn (a
  // pretrained model) keeps the default no-op.
  virtual Status Fit(const std::vector<std::string>& /*corpus*/) {
    return Ok();
  }
  // What Fit learnt, as bytes stored in posemap.bin, and its inverse. An
  // encoder with nothing to learn stores "".
  virtual std::string SaveState() const { return {}; }
  virtual Status LoadState(std::string_view /*bytes*/) { return Ok(); }
  // Writes dim() floats to `out`: L2-normalised, or all zero when the text
  // has nothing to encode. Const and thread-safe.
  virtual void Encode(std::string_view text, std::span<float> out) const = 0;
};

struct HashedTfIdfOptions {
  // Output size. The paper's 768; range [16, 65536].
  int dim = kEmbeddingDim;
  // Character n-gram sizes, taken over "<word>". 3..5 catches shared word
  // stems ("lentil"/"lentils", "masala"/"masalas") and misspellings.
  // Range 1 <= min_ngram <= max_ngram <= 8; min_ngram = 0 turns n-grams off.
  int min_ngram = 3;
  int max_ngram = 5;
  // Weights of the two feature groups before normalisation. A word is worth
  // as much as its n-grams together at 1 : 1 only roughly (a 6-letter word
  // has 15 n-grams of 3..5), which is why words default heavier. Range
  // [0, 100], not both 0.
  double word_weight = 3.0;
  double char_ngram_weight = 1.0;

  Status Validate() const;
};
nlohmann::json ToJson(const HashedTfIdfOptions& o);
Result<HashedTfIdfOptions> HashedTfIdfOptionsFromJson(const nlohmann::json& j,
                                                      std::string_view source);

class HashedTfIdfEncoder : public TextEncoder {
 public:
  // GIST_CHECKs valid options (validate them first).
  explicit HashedTfIdfEncoder(HashedTfIdfOptions options = {});

  // "tfidf-d768-n3-5-w3-c1"
  std::string name() const override;
  int dim() const override { return options_.dim; }
  Status Fit(const std::vector<std::string>& corpus) override;
  std::string SaveState() const override;
  Status LoadState(std::string_view bytes) override;
  void Encode(std::string_view text, std::span<float> out) const override;

  // The features of `text` with their raw counts, sorted by hash (for
  // tests and for the metrics' explanations).
  struct Feature {
    uint64_t hash = 0;
    bool word = false;
    int count = 0;
  };
  std::vector<Feature> Features(std::string_view text) const;
  int documents() const { return documents_; }
  // ln((1 + N) / (1 + df)) + 1 for a feature hash (unfitted: 1).
  double Idf(uint64_t hash) const;

 private:
  HashedTfIdfOptions options_;
  int documents_ = 0;
  // (feature hash, document frequency), sorted by hash.
  std::vector<std::pair<uint64_t, uint32_t>> df_;
};

// Words of a label text as the encoder splits it: lower case, ASCII letters
// and digits.
std::vector<std::string> EncoderWords(std::string_view text);

// 64-bit FNV-1a.
uint64_t Fnv1a64(std::string_view bytes, uint64_t seed = 0xcbf29ce484222325ull);

}  // namespace gist::localize
