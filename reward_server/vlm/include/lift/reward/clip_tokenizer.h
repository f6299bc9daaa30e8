// The CLIP byte-pair tokenizer (what MineCLIP's text encoder reads).
//
// Reads the vocabulary file of openai/CLIP (`bpe_simple_vocab_16e6.txt.gz`,
// gzip or plain text, or a Hugging Face `merges.txt`): line 1 is a header,
// each further line one merge "a b". Like CLIP, only the first 48894 merges
// are used; the ids are the 256 byte symbols, the same with the end-of-word
// mark "</w>", one per merge, then <|startoftext|> and <|endoftext|> (49406
// and 49407 with the released file, vocab_size() 49408).
//
// Text: whitespace runs collapse to one space, the ends are trimmed, ASCII is
// lower-cased, then CLIP's pre-tokenizer splits it into the special tokens,
// the contractions 's 't 're 've 'm 'll 'd, letter runs, single digits and
// runs of other non-space characters. Differences from CLIP's Python
// tokenizer (docs/reward.md): no ftfy/HTML-entity repair, and any non-ASCII
// UTF-8 character counts as a letter (\p{L} in CLIP; non-letter symbols
// outside ASCII are rare in instructions).
//
// Encode(text): [BOS, up to 75 ids, EOS], padded with 0 to 77 (MineCLIP's
// tokenize_batch: silent truncation, pad 0). Thread-safe after construction
// (the word cache is guarded).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "lift/common/thread_annotations.h"

namespace lift::reward {

class ClipTokenizer {
 public:
  static constexpr int kContextLength = 77;
  static constexpr int kMaxMerges = 49152 - 256 - 2;  // 48894, as in CLIP

  // Throws std::runtime_error naming the path when the file cannot be read,
  // is not valid gzip, or a merge line is not two symbols (line named).
  explicit ClipTokenizer(const std::string& vocabulary_path);

  // The BPE ids of the text (no BOS/EOS, no truncation).
  std::vector<int64_t> EncodeIds(const std::string& text) const;
  // [kContextLength] ids: BOS, the first 75 ids, EOS, zeros.
  std::vector<int64_t> Encode(const std::string& text) const;

  int64_t bos() const { return bos_; }
  int64_t eos() const { return eos_; }
  int64_t vocab_size() const { return eos_ + 1; }
  int merges() const { return static_cast<int>(ranks_.size()); }
  // Hash of the merges used (identifies the vocabulary in model hashes).
  uint64_t content_hash() const { return content_hash_; }

  // The pre-tokenizer's pieces of cleaned text (exposed for tests).
  static std::vector<std::string> PreTokenize(const std::string& text);

 private:
  std::vector<int64_t> Bpe(const std::string& piece) const;

  std::vector<std::string> byte_symbol_;  // byte -> its UTF-8 symbol
  std::unordered_map<std::string, int64_t> encoder_;
  std::map<std::pair<std::string, std::string>, int> ranks_;
  int64_t bos_ = 0;
  int64_t eos_ = 0;
  uint64_t content_hash_ = 0;
  mutable Mutex cache_mu_;
  mutable std::unordered_map<std::string, std::vector<int64_t>> cache_ GUARDED_BY(cache_mu_);
};

}  // namespace lift::reward
