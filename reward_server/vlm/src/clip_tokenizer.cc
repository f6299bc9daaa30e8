#include "lift/reward/clip_tokenizer.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <limits>
#include <stdexcept>

#include "lift/common/hash.h"

namespace lift::reward {
namespace {

const char* const kStartOfText = "<|startoftext|>";
const char* const kEndOfText = "<|endoftext|>";
const char* const kEndOfWord = "</w>";

// gzread also reads an uncompressed file as is, so both forms load.
std::string ReadMaybeGzip(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (f == nullptr) throw std::runtime_error("CLIP vocabulary '" + path + "': cannot open");
  std::string out;
  char buf[1 << 16];
  while (true) {
    const int n = gzread(f, buf, sizeof(buf));
    if (n < 0) {
      int err = 0;
      const std::string msg = gzerror(f, &err);
      gzclose(f);
      throw std::runtime_error("CLIP vocabulary '" + path + "': " + msg);
    }
    if (n == 0) break;
    out.append(buf, static_cast<size_t>(n));
  }
  gzclose(f);
  return out;
}

std::string Utf8(uint32_t cp) {
  std::string s;
  if (cp < 0x80) {
    s.push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    s.push_back(static_cast<char>(0xC0 | (cp >> 6)));
    s.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    s.push_back(static_cast<char>(0xE0 | (cp >> 12)));
    s.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    s.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
  return s;
}

bool IsSpace(unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
bool IsLetter(unsigned char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c >= 0x80; }
bool IsDigit(unsigned char c) { return c >= '0' && c <= '9'; }

bool StartsWith(const std::string& s, size_t i, const char* p) {
  return s.compare(i, std::char_traits<char>::length(p), p) == 0;
}

std::string Clean(const std::string& text) {
  std::string out;
  bool space = false;
  for (char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (IsSpace(c)) {
      space = true;
      continue;
    }
    if (space && !out.empty()) out.push_back(' ');
    space = false;
    out.push_back(c < 0x80 ? static_cast<char>(std::tolower(c)) : ch);
  }
  return out;
}

}  // namespace

ClipTokenizer::ClipTokenizer(const std::string& path) {
  // CLIP's byte order: printable bytes keep their code point, the other 68
  // are mapped to 256, 257, ... in byte order. Ids follow this order.
  std::vector<int> bytes;
  std::vector<uint32_t> points;
  for (int b = 0; b < 256; ++b) {
    if ((b >= 33 && b <= 126) || (b >= 161 && b <= 172) || (b >= 174 && b <= 255)) {
      bytes.push_back(b);
      points.push_back(static_cast<uint32_t>(b));
    }
  }
  uint32_t extra = 0;
  for (int b = 0; b < 256; ++b) {
    if (std::find(bytes.begin(), bytes.end(), b) == bytes.end()) {
      bytes.push_back(b);
      points.push_back(256 + extra++);
    }
  }
  byte_symbol_.assign(256, "");
  std::vector<std::string> vocab;
  for (size_t k = 0; k < bytes.size(); ++k) {
    byte_symbol_[static_cast<size_t>(bytes[k])] = Utf8(points[k]);
    vocab.push_back(Utf8(points[k]));
  }
  for (size_t k = 0; k < bytes.size(); ++k) vocab.push_back(Utf8(points[k]) + kEndOfWord);

  const std::string text = ReadMaybeGzip(path);
  Hasher h;
  size_t pos = text.find('\n');  // line 1 is the "#version" header
  int line_no = 1;
  while (pos != std::string::npos && pos + 1 < text.size() && static_cast<int>(ranks_.size()) < kMaxMerges) {
    const size_t start = pos + 1;
    pos = text.find('\n', start);
    std::string line = text.substr(start, pos == std::string::npos ? std::string::npos : pos - start);
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t sp = line.find(' ');
    if (sp == std::string::npos || sp == 0 || sp + 1 >= line.size() || line.find(' ', sp + 1) != std::string::npos) {
      throw std::runtime_error("CLIP vocabulary '" + path + "' line " + std::to_string(line_no) +
                               ": expected a merge \"a b\", got \"" + line.substr(0, 80) + "\"");
    }
    std::string a = line.substr(0, sp);
    std::string b = line.substr(sp + 1);
    h.Update(line);
    h.Update("\n");
    vocab.push_back(a + b);
    ranks_.emplace(std::make_pair(std::move(a), std::move(b)), static_cast<int>(ranks_.size()));
  }
  if (ranks_.empty()) throw std::runtime_error("CLIP vocabulary '" + path + "': no merges");
  vocab.push_back(kStartOfText);
  vocab.push_back(kEndOfText);
  // Like CLIP's dict(zip(vocab, range)): a repeated symbol keeps its last id.
  for (size_t k = 0; k < vocab.size(); ++k) encoder_[vocab[k]] = static_cast<int64_t>(k);
  bos_ = encoder_.at(kStartOfText);
  eos_ = encoder_.at(kEndOfText);
  content_hash_ = h.Digest();
}

std::vector<std::string> ClipTokenizer::PreTokenize(const std::string& raw) {
  const std::string s = Clean(raw);
  static const char* const kContractions[] = {"'s", "'t", "'re", "'ve", "'m", "'ll", "'d"};
  std::vector<std::string> pieces;
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (IsSpace(c)) {
      ++i;
      continue;
    }
    size_t j = i;
    if (StartsWith(s, i, kStartOfText)) {
      j = i + std::char_traits<char>::length(kStartOfText);
    } else if (StartsWith(s, i, kEndOfText)) {
      j = i + std::char_traits<char>::length(kEndOfText);
    } else {
      for (const char* k : kContractions) {
        if (StartsWith(s, i, k)) {
          j = i + std::char_traits<char>::length(k);
          break;
        }
      }
      if (j == i) {
        if (IsLetter(c)) {
          while (j < s.size() && IsLetter(static_cast<unsigned char>(s[j]))) ++j;
        } else if (IsDigit(c)) {
          j = i + 1;
        } else {
          while (j < s.size()) {
            const unsigned char d = static_cast<unsigned char>(s[j]);
            if (IsSpace(d) || IsLetter(d) || IsDigit(d)) break;
            ++j;
          }
        }
      }
    }
    pieces.push_back(s.substr(i, j - i));
    i = j;
  }
  return pieces;
}

std::vector<int64_t> ClipTokenizer::Bpe(const std::string& piece) const {
  if (piece == kStartOfText) return {bos_};
  if (piece == kEndOfText) return {eos_};
  if (piece.empty()) return {};
  {
    MutexLock lock(cache_mu_);
    auto it = cache_.find(piece);
    if (it != cache_.end()) return it->second;
  }
  std::vector<std::string> word;
  for (char ch : piece) word.push_back(byte_symbol_[static_cast<unsigned char>(ch)]);
  word.back() += kEndOfWord;
  while (word.size() > 1) {
    // The lowest-ranked adjacent pair, merged everywhere left to right.
    int best = std::numeric_limits<int>::max();
    const std::pair<std::string, std::string>* best_pair = nullptr;
    for (size_t k = 0; k + 1 < word.size(); ++k) {
      auto it = ranks_.find({word[k], word[k + 1]});
      if (it != ranks_.end() && it->second < best) {
        best = it->second;
        best_pair = &it->first;
      }
    }
    if (best_pair == nullptr) break;
    std::vector<std::string> merged;
    for (size_t k = 0; k < word.size(); ++k) {
      if (k + 1 < word.size() && word[k] == best_pair->first && word[k + 1] == best_pair->second) {
        merged.push_back(word[k] + word[k + 1]);
        ++k;
      } else {
        merged.push_back(word[k]);
      }
    }
    word = std::move(merged);
  }
  std::vector<int64_t> ids;
  for (const auto& sym : word) {
    auto it = encoder_.find(sym);
    if (it == encoder_.end()) throw std::logic_error("CLIP tokenizer: symbol without an id");
    ids.push_back(it->second);
  }
  MutexLock lock(cache_mu_);
  if (cache_.size() < 100000) cache_.emplace(piece, ids);
  return ids;
}

std::vector<int64_t> ClipTokenizer::EncodeIds(const std::string& text) const {
  std::vector<int64_t> ids;
  for (const auto& piece : PreTokenize(text)) {
    const auto part = Bpe(piece);
    ids.insert(ids.end(), part.begin(), part.end());
  }
  return ids;
}

std::vector<int64_t> ClipTokenizer::Encode(const std::string& text) const {
  std::vector<int64_t> ids = EncodeIds(text);
  if (ids.size() > static_cast<size_t>(kContextLength - 2)) ids.resize(kContextLength - 2);
  std::vector<int64_t> out(kContextLength, 0);
  out[0] = bos_;
  std::copy(ids.begin(), ids.end(), out.begin() + 1);
  out[ids.size() + 1] = eos_;
  return out;
}

}  // namespace lift::reward
