#include "gist/localize/text_encoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"

namespace gist::localize {
namespace {

constexpr uint64_t kFnvPrime = 0x100000001b3ull;

Status ValidateFields(std::string_view prefix, const HashedTfIdfOptions& o) {
  const std::string p = std::string(prefix) + (prefix.empty() ? "" : ".");
  auto range = [&](const char* name, double v, double lo, double hi) -> Status {
    if (v >= lo && v <= hi) return Ok();
    return InvalidArgument(StrFormat(
        "%s%s = %g: must be in [%g, %g]", p.c_str(), name, v, lo, hi));
  };
  GIST_RETURN_IF_ERROR(range("dim", o.dim, 16, 65536));
  GIST_RETURN_IF_ERROR(range("min_ngram", o.min_ngram, 0, 8));
  GIST_RETURN_IF_ERROR(range("max_ngram", o.max_ngram, 0, 8));
  if (o.min_ngram > 0 && o.max_ngram < o.min_ngram) {
    return InvalidArgument(
        StrFormat("%smax_ngram = %d: must be >= min_ngram (%d)",
                  p.c_str(),
                  o.max_ngram,
                  o.min_ngram));
  }
  GIST_RETURN_IF_ERROR(range("word_weight", o.word_weight, 0, 100));
  GIST_RETURN_IF_ERROR(range("char_ngram_weight", o.char_ngram_weight, 0, 100));
  if (o.word_weight == 0 && (o.char_ngram_weight == 0 || o.min_ngram == 0)) {
    return InvalidArgument(p +
                           "word_weight: no feature group left (words weigh 0 "
                           "and character n-grams are off)");
  }
  return Ok();
}

// Appends bytes to a running FNV-1a state.
uint64_t Mix(uint64_t h, std::string_view bytes) {
  for (char c : bytes) h = (h ^ static_cast<uint8_t>(c)) * kFnvPrime;
  return h;
}

}  // namespace

uint64_t Fnv1a64(std::string_view bytes, uint64_t seed) {
  return Mix(seed, bytes);
}

std::vector<std::string> EncoderWords(std::string_view text) {
  std::vector<std::string> words;
  std::string cur;
  for (char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) && c < 128) {
      cur.push_back(static_cast<char>(std::tolower(c)));
    } else if (!cur.empty()) {
      words.push_back(std::move(cur));
      cur.clear();
    }
  }
  if (!cur.empty()) words.push_back(std::move(cur));
  return words;
}

Status HashedTfIdfOptions::Validate() const {
  return ValidateFields("HashedTfIdfOptions", *this);
}

nlohmann::json ToJson(const HashedTfIdfOptions& o) {
  return {{"dim", o.dim},
          {"min_ngram", o.min_ngram},
          {"max_ngram", o.max_ngram},
          {"word_weight", o.word_weight},
          {"char_ngram_weight", o.char_ngram_weight}};
}

Result<HashedTfIdfOptions> HashedTfIdfOptionsFromJson(const nlohmann::json& j,
                                                      std::string_view source) {
  HashedTfIdfOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("dim", o.dim);
  r.Optional("min_ngram", o.min_ngram);
  r.Optional("max_ngram", o.max_ngram);
  r.Optional("word_weight", o.word_weight);
  r.Optional("char_ngram_weight", o.char_ngram_weight);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

HashedTfIdfEncoder::HashedTfIdfEncoder(HashedTfIdfOptions options)
    : options_(options) {
  const Status s = options_.Validate();
  GIST_CHECK(s.has_value(), s ? "" : s.error().message);
}

std::string HashedTfIdfEncoder::name() const {
  return StrFormat("tfidf-d%d-n%d-%d-w%g-c%g",
                   options_.dim,
                   options_.min_ngram,
                   options_.max_ngram,
                   options_.word_weight,
                   options_.char_ngram_weight);
}

std::vector<HashedTfIdfEncoder::Feature> HashedTfIdfEncoder::Features(
    std::string_view text) const {
  std::vector<Feature> raw;
  const uint64_t word_seed = Mix(0xcbf29ce484222325ull, "w:");
  const uint64_t gram_seed = Mix(0xcbf29ce484222325ull, "c:");
  for (const std::string& w : EncoderWords(text)) {
    if (options_.word_weight > 0) raw.push_back({Mix(word_seed, w), true, 1});
    if (options_.min_ngram == 0 || options_.char_ngram_weight <= 0) continue;
    const std::string padded = "<" + w + ">";
    const int len = static_cast<int>(padded.size());
    for (int n = options_.min_ngram; n <= options_.max_ngram; ++n) {
      for (int i = 0; i + n <= len; ++i) {
        raw.push_back(
            {Mix(gram_seed, std::string_view(padded).substr(i, n)), false, 1});
      }
    }
  }
  std::sort(raw.begin(), raw.end(), [](const Feature& a, const Feature& b) {
    return a.hash != b.hash ? a.hash < b.hash : a.word > b.word;
  });
  std::vector<Feature> out;
  for (const Feature& f : raw) {
    if (!out.empty() && out.back().hash == f.hash &&
        out.back().word == f.word) {
      ++out.back().count;
    } else {
      out.push_back(f);
    }
  }
  return out;
}

double HashedTfIdfEncoder::Idf(uint64_t hash) const {
  if (documents_ == 0) return 1.0;
  auto it = std::lower_bound(
      df_.begin(), df_.end(), hash, [](const auto& e, uint64_t h) {
        return e.first < h;
      });
  const double df = (it != df_.end() && it->first == hash) ? it->second : 0.0;
  return std::log((1.0 + documents_) / (1.0 + df)) + 1.0;
}

Status HashedTfIdfEncoder::Fit(const std::vector<std::string>& corpus) {
  std::vector<uint64_t> all;
  for (const std::string& doc : corpus) {
    std::vector<Feature> f = Features(doc);
    uint64_t last = 0;
    bool first = true;
    for (const Feature& x : f) {  // distinct hashes per document
      if (!first && x.hash == last) continue;
      all.push_back(x.hash);
      last = x.hash;
      first = false;
    }
  }
  std::sort(all.begin(), all.end());
  df_.clear();
  for (uint64_t h : all) {
    if (!df_.empty() && df_.back().first == h) {
      ++df_.back().second;
    } else {
      df_.push_back({h, 1});
    }
  }
  documents_ = static_cast<int>(corpus.size());
  return Ok();
}

// Little-endian: uint32 documents, uint32 entries, then (uint64 hash,
// uint32 df) per entry.
std::string HashedTfIdfEncoder::SaveState() const {
  std::string out;
  auto put = [&out](const void* p, size_t n) {
    out.append(static_cast<const char*>(p), n);
  };
  const uint32_t docs = static_cast<uint32_t>(documents_);
  const uint32_t n = static_cast<uint32_t>(df_.size());
  put(&docs, 4);
  put(&n, 4);
  for (const auto& [h, df] : df_) {
    put(&h, 8);
    put(&df, 4);
  }
  return out;
}

Status HashedTfIdfEncoder::LoadState(std::string_view bytes) {
  if (bytes.size() < 8) return ParseError("tf-idf state: truncated header");
  uint32_t docs = 0, n = 0;
  std::memcpy(&docs, bytes.data(), 4);
  std::memcpy(&n, bytes.data() + 4, 4);
  if (bytes.size() != 8 + 12 * static_cast<size_t>(n)) {
    return ParseError(
        StrFormat("tf-idf state: %zu bytes for %u entries (expected %zu)",
                  bytes.size(),
                  n,
                  8 + 12 * static_cast<size_t>(n)));
  }
  std::vector<std::pair<uint64_t, uint32_t>> df(n);
  for (uint32_t i = 0; i < n; ++i) {
    std::memcpy(&df[i].first, bytes.data() + 8 + 12 * i, 8);
    std::memcpy(&df[i].second, bytes.data() + 16 + 12 * i, 4);
    if (df[i].second == 0 || df[i].second > docs ||
        (i > 0 && df[i].first <= df[i - 1].first)) {
      return ParseError(
          StrFormat("tf-idf state: entry %u is out of order or has df %u of %u "
                    "documents",
                    i,
                    df[i].second,
                    docs));
    }
  }
  documents_ = static_cast<int>(docs);
  df_ = std::move(df);
  return Ok();
}

void HashedTfIdfEncoder::Encode(std::string_view text,
                                std::span<float> out) const {
  GIST_CHECK(static_cast<int>(out.size()) == options_.dim,
             "HashedTfIdfEncoder::Encode: output size differs from dim");
  std::vector<double> acc(out.size(), 0.0);
  for (const Feature& f : Features(text)) {
    const double w = f.word ? options_.word_weight : options_.char_ngram_weight;
    const double v =
        w * (1.0 + std::log(static_cast<double>(f.count))) * Idf(f.hash);
    const double sign = (f.hash >> 63) ? -1.0 : 1.0;
    acc[f.hash % static_cast<uint64_t>(options_.dim)] += sign * v;
  }
  double norm = 0;
  for (double v : acc) norm += v * v;
  norm = std::sqrt(norm);
  for (size_t i = 0; i < out.size(); ++i)
    out[i] = norm > 0 ? static_cast<float>(acc[i] / norm) : 0.0f;
}

}  // namespace gist::localize
