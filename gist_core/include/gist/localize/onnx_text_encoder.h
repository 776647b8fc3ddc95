// A DistilBERT-style TextEncoder from an ONNX export, run by OpenCV DNN (the
// paper encodes label texts with DistilBERT, §4.3), and the WordPiece
// tokenizer it needs.
//
//   OnnxTextEncoderOptions o;
//   o.model = "distilbert.onnx";       // vocab.txt beside it by default
//   GIST_ASSIGN_OR_RETURN(auto encoder, MakeOnnxTextEncoder(o));
//   std::vector<float> e(encoder->dim());
//   encoder->Encode("laxmi lentils, tata salt", e);  // ‖e‖ = 1 (or all 0)
//
// The model. Inputs "input_ids" and "attention_mask", int64 [1, L] (OpenCV
// DNN feeds them as float32 holding the integers, exact below 2^24), where
// L = max_length: [CLS] the word pieces [SEP], then [PAD] with mask 0. One
// output, either [1, L, D] (a last_hidden_state: mean-pooled over the
// tokens whose mask is 1, [CLS] and [SEP] included, as sentence-transformers
// do) or [1, D] (already pooled). The vector is then L2-normalised; a text
// with no word pieces encodes to zeros without running the model. Export a
// Hugging Face model with e.g. `optimum-cli export onnx --model
// distilbert-base-uncased out/` (its vocab.txt comes with it).
//
// Limitation of the OpenCV build: Debian 12's OpenCV 4.6 imports Gather only
// with constant indices, so a stock BERT export, whose embedding lookup is a
// Gather over input_ids, fails to load there (MakeOnnxTextEncoder's error
// names the file and the node); newer OpenCV releases import it. The tests'
// tiny model computes its token features elementwise for that reason.
//
// The tokenizer is BERT's, uncased: the text is cleaned (control characters
// dropped, whitespace runs become one space), ASCII letters lower-cased,
// split at whitespace, and every ASCII punctuation character becomes a token
// of its own; non-ASCII bytes stay inside words (no accent stripping). Each
// word is split greedily longest-match-first into vocabulary pieces, pieces
// after the first spelled "##piece"; a word with no complete split, or
// longer than 100 bytes, is [UNK]. Token ids are line numbers of vocab.txt
// (from 0); [CLS], [SEP], [PAD] and [UNK] must be in it. Sequences longer
// than max_length − 2 pieces are truncated.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "gist/common/status.h"
#include "gist/localize/text_encoder.h"

namespace gist::localize {

class WordPieceTokenizer {
 public:
  // One token per line; errors name the file (missing, empty, a duplicate
  // token, no [CLS]/[SEP]/[PAD]/[UNK]).
  static Result<WordPieceTokenizer> Load(const std::filesystem::path& vocab);
  static Result<WordPieceTokenizer> FromTokens(std::vector<std::string> tokens,
                                               const std::string& source);

  // The basic tokenizer's words ("Tata's salt" → tata ' s salt).
  static std::vector<std::string> BasicTokens(std::string_view text);
  // Word pieces of the text, without [CLS]/[SEP] ("lentils" → lent ##ils).
  std::vector<std::string> Pieces(std::string_view text) const;
  // [CLS] pieces [SEP] [PAD]...: exactly max_length ids (max_length >= 2),
  // and the number of real tokens (mask 1).
  std::vector<int64_t> Encode(std::string_view text,
                              int max_length,
                              int* real_tokens) const;
  int Id(std::string_view token) const;  // -1 when not in the vocabulary
  int size() const { return static_cast<int>(tokens_.size()); }
  int cls() const { return cls_; }
  int sep() const { return sep_; }
  int pad() const { return pad_; }
  int unk() const { return unk_; }

 private:
  std::vector<std::string> tokens_;
  std::unordered_map<std::string, int> ids_;
  int cls_ = -1, sep_ = -1, pad_ = -1, unk_ = -1;
};

struct OnnxTextEncoderOptions {
  // The ONNX file. Required.
  std::filesystem::path model;
  // WordPiece vocabulary; empty = vocab.txt in the model's folder.
  std::filesystem::path vocab;
  // Sequence length L fed to the model, [CLS] and [SEP] included. Range
  // [2, 4096]; DistilBERT takes up to 512.
  int max_length = 128;
};

// Loads the vocabulary and the model and runs it once on an empty sequence
// to learn D; errors name the file and what is wrong (not found, not ONNX,
// inputs not accepted, output not [1, L, D] or [1, D]).
Result<std::unique_ptr<TextEncoder>> MakeOnnxTextEncoder(
    const OnnxTextEncoderOptions& options);

}  // namespace gist::localize
