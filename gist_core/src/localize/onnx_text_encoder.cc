#include "gist/localize/onnx_text_encoder.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <mutex>
#include <opencv2/dnn.hpp>
#include <sstream>

#include "gist/common/strings.h"
#include "gist/io/bounded_read.h"

namespace gist::localize {
namespace {

namespace fs = std::filesystem;

bool IsAsciiPunctuation(unsigned char c) {
  return (c >= 33 && c <= 47) || (c >= 58 && c <= 64) || (c >= 91 && c <= 96) ||
         (c >= 123 && c <= 126);
}

constexpr size_t kMaxWordBytes = 100;

class OnnxTextEncoder : public TextEncoder {
 public:
  OnnxTextEncoder(WordPieceTokenizer tokenizer,
                  cv::dnn::Net net,
                  std::string name,
                  int max_length)
      : tokenizer_(std::move(tokenizer)),
        net_(std::move(net)),
        name_(std::move(name)),
        max_length_(max_length) {}

  std::string name() const override {
    return StrFormat("%s-d%d-L%d", name_.c_str(), dim_, max_length_);
  }
  int dim() const override { return dim_; }

  void Encode(std::string_view text, std::span<float> out) const override {
    std::fill(out.begin(), out.end(), 0.0f);
    int real = 0;
    const std::vector<int64_t> ids =
        tokenizer_.Encode(text, max_length_, &real);
    if (real <= 2) return;  // no word pieces: nothing to encode
    auto v = Run(ids, real);
    if (!v || static_cast<int>(v->size()) != dim_) return;
    double norm = 0.0;
    for (float x : *v) norm += static_cast<double>(x) * x;
    norm = std::sqrt(norm);
    if (!(norm > 0.0) || !std::isfinite(norm)) return;
    for (int i = 0; i < dim_ && i < static_cast<int>(out.size()); ++i)
      out[i] = static_cast<float>((*v)[i] / norm);
  }

  // The pooled, unnormalised vector of a token sequence.
  Result<std::vector<float>> Run(const std::vector<int64_t>& ids,
                                 int real) const {
    const int sizes[] = {1, static_cast<int>(ids.size())};
    cv::Mat input_ids(2, sizes, CV_32F), mask(2, sizes, CV_32F);
    for (size_t i = 0; i < ids.size(); ++i) {
      input_ids.ptr<float>()[i] = static_cast<float>(ids[i]);
      mask.ptr<float>()[i] = static_cast<int>(i) < real ? 1.0f : 0.0f;
    }
    cv::Mat out;
    try {
      std::lock_guard<std::mutex> lock(mu_);  // Net::forward is not reentrant
      net_.setInput(input_ids, "input_ids");
      net_.setInput(mask, "attention_mask");
      out = net_.forward().clone();
    } catch (const cv::Exception& e) {
      return FailedPrecondition(name_ +
                                ": running the ONNX model failed: " + e.what());
    }
    if (out.type() != CV_32F)
      return FailedPrecondition(name_ + ": the output is not float32");
    std::vector<float> v;
    if (out.dims == 3 && out.size[0] == 1 &&
        out.size[1] == static_cast<int>(ids.size())) {
      const int d = out.size[2];
      v.assign(d, 0.0f);
      for (int t = 0; t < real; ++t) {
        const float* row = out.ptr<float>() + static_cast<size_t>(t) * d;
        for (int k = 0; k < d; ++k) v[k] += row[k];
      }
      for (float& x : v) x /= static_cast<float>(real);
    } else if (out.dims == 2 && out.size[0] == 1) {
      v.assign(out.ptr<float>(), out.ptr<float>() + out.size[1]);
    } else {
      std::string shape = "[";
      for (int i = 0; i < out.dims; ++i)
        shape += (i ? ", " : "") + std::to_string(out.size[i]);
      return FailedPrecondition(
          StrFormat("%s: output shape %s]: expected [1, %zu, D] or [1, D]",
                    name_.c_str(),
                    shape.c_str(),
                    ids.size()));
    }
    return v;
  }

  const WordPieceTokenizer& tokenizer() const { return tokenizer_; }

  int dim_ = 0;

 private:
  WordPieceTokenizer tokenizer_;
  mutable cv::dnn::Net net_;
  mutable std::mutex mu_;
  std::string name_;
  int max_length_;
};

}  // namespace

Result<WordPieceTokenizer> WordPieceTokenizer::FromTokens(
    std::vector<std::string> tokens, const std::string& source) {
  if (tokens.empty()) return ParseError(source + ": the vocabulary is empty");
  WordPieceTokenizer t;
  for (size_t i = 0; i < tokens.size(); ++i) {
    if (tokens[i].empty())
      return ParseError(
          StrFormat("%s:%zu: empty token", source.c_str(), i + 1));
    if (!t.ids_.emplace(tokens[i], static_cast<int>(i)).second)
      return ParseError(StrFormat("%s:%zu: duplicate token \"%s\"",
                                  source.c_str(),
                                  i + 1,
                                  tokens[i].c_str()));
  }
  t.tokens_ = std::move(tokens);
  for (auto [name, id] : {std::pair{"[CLS]", &t.cls_},
                          std::pair{"[SEP]", &t.sep_},
                          std::pair{"[PAD]", &t.pad_},
                          std::pair{"[UNK]", &t.unk_}}) {
    *id = t.Id(name);
    if (*id < 0)
      return ParseError(source + ": the vocabulary has no " + name + " token");
  }
  return t;
}

Result<WordPieceTokenizer> WordPieceTokenizer::Load(const fs::path& vocab) {
  GIST_ASSIGN_OR_RETURN(
      const std::string text,
      io::ReadFileBounded(vocab, 64 << 20, "a WordPiece vocabulary"));
  std::istringstream in(text);
  std::vector<std::string> tokens;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    tokens.push_back(line);
  }
  // A final newline does not make an empty last token.
  while (!tokens.empty() && tokens.back().empty()) tokens.pop_back();
  return FromTokens(std::move(tokens), vocab.string());
}

int WordPieceTokenizer::Id(std::string_view token) const {
  auto it = ids_.find(std::string(token));
  return it == ids_.end() ? -1 : it->second;
}

std::vector<std::string> WordPieceTokenizer::BasicTokens(
    std::string_view text) {
  std::vector<std::string> words;
  std::string word;
  auto flush = [&] {
    if (!word.empty()) words.push_back(std::move(word));
    word.clear();
  };
  for (unsigned char c : text) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
      flush();
    } else if (c < 32 || c == 127) {
      // Control characters are dropped.
    } else if (IsAsciiPunctuation(c)) {
      flush();
      words.emplace_back(1, static_cast<char>(c));
    } else if (c < 128) {
      word += static_cast<char>(std::tolower(c));
    } else {
      word += static_cast<char>(c);
    }
  }
  flush();
  return words;
}

std::vector<std::string> WordPieceTokenizer::Pieces(
    std::string_view text) const {
  std::vector<std::string> out;
  for (const std::string& word : BasicTokens(text)) {
    if (word.size() > kMaxWordBytes) {
      out.push_back("[UNK]");
      continue;
    }
    std::vector<std::string> pieces;
    size_t start = 0;
    bool bad = false;
    while (start < word.size()) {
      size_t end = word.size();
      std::string found;
      while (end > start) {
        std::string sub = word.substr(start, end - start);
        if (start > 0) sub = "##" + sub;
        if (ids_.contains(sub)) {
          found = std::move(sub);
          break;
        }
        --end;
      }
      if (found.empty()) {
        bad = true;
        break;
      }
      pieces.push_back(std::move(found));
      start = end;
    }
    if (bad) {
      out.push_back("[UNK]");
    } else {
      for (std::string& p : pieces) out.push_back(std::move(p));
    }
  }
  return out;
}

std::vector<int64_t> WordPieceTokenizer::Encode(std::string_view text,
                                                int max_length,
                                                int* real_tokens) const {
  std::vector<int64_t> ids;
  ids.reserve(max_length);
  ids.push_back(cls_);
  for (const std::string& p : Pieces(text)) {
    if (static_cast<int>(ids.size()) >= max_length - 1) break;
    ids.push_back(Id(p));
  }
  ids.push_back(sep_);
  if (real_tokens) *real_tokens = static_cast<int>(ids.size());
  while (static_cast<int>(ids.size()) < max_length) ids.push_back(pad_);
  return ids;
}

Result<std::unique_ptr<TextEncoder>> MakeOnnxTextEncoder(
    const OnnxTextEncoderOptions& options) {
  if (options.max_length < 2 || options.max_length > 4096)
    return InvalidArgument(StrFormat(
        "OnnxTextEncoderOptions.max_length = %d: must be in [2, 4096]",
        options.max_length));
  std::error_code ec;
  if (!fs::is_regular_file(options.model, ec))
    return NotFound(options.model.string() + ": ONNX model file not found");
  const fs::path vocab = options.vocab.empty()
                             ? options.model.parent_path() / "vocab.txt"
                             : options.vocab;
  GIST_ASSIGN_OR_RETURN(WordPieceTokenizer tokenizer,
                        WordPieceTokenizer::Load(vocab));
  GIST_ASSIGN_OR_RETURN(
      const std::string model_bytes,
      io::ReadFileBounded(options.model, io::kMaxModelBytes, "an ONNX model"));
  std::vector<uchar> bytes(model_bytes.begin(), model_bytes.end());
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(bytes);
  } catch (const cv::Exception& e) {
    return ParseError(options.model.string() +
                      ": not a loadable ONNX model: " + e.what());
  }
  if (net.empty())
    return ParseError(options.model.string() + ": not a loadable ONNX model");
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  // The name says which model and vocabulary made the pose map's vectors.
  GIST_ASSIGN_OR_RETURN(
      const std::string vocab_text,
      io::ReadFileBounded(vocab, 64 << 20, "a WordPiece vocabulary"));
  const std::string name = StrFormat(
      "onnx-%s-%08llx",
      options.model.stem().string().c_str(),
      static_cast<unsigned long long>(
          Fnv1a64(std::string_view(reinterpret_cast<const char*>(bytes.data()),
                                   bytes.size()),
                  Fnv1a64(vocab_text)) &
          0xffffffffull));
  auto encoder = std::make_unique<OnnxTextEncoder>(
      std::move(tokenizer), std::move(net), name, options.max_length);
  // One run on "[CLS] [SEP]" learns D and proves the inputs are accepted.
  int real = 0;
  const std::vector<int64_t> ids =
      encoder->tokenizer().Encode("", options.max_length, &real);
  auto v = encoder->Run(ids, real);
  if (!v)
    return std::unexpected(
        v.error().WithContext(options.model.string() + " (a first run)"));
  if (v->empty())
    return FailedPrecondition(options.model.string() + ": the output is empty");
  encoder->dim_ = static_cast<int>(v->size());
  return std::unique_ptr<TextEncoder>(std::move(encoder));
}

}  // namespace gist::localize
