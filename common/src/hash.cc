// lift-hash64-v1 is XXH64 (seed 0): four 64-bit lanes over 32-byte stripes,
// 8 bytes per multiply, well above the 2 GB/s the blobs need, and checkable
// against the published XXH64 test vectors.
#include "lift/common/hash.h"

#include <cstring>

namespace lift {
namespace {

constexpr uint64_t kP1 = 0x9E3779B185EBCA87ULL;
constexpr uint64_t kP2 = 0xC2B2AE3D27D4EB4FULL;
constexpr uint64_t kP3 = 0x165667B19E3779F9ULL;
constexpr uint64_t kP4 = 0x85EBCA77C2B2AE63ULL;
constexpr uint64_t kP5 = 0x27D4EB2F165667C5ULL;

inline uint64_t Rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }

// Little-endian loads (the project targets little-endian hosts; memcpy keeps
// unaligned access defined).
inline uint64_t Load64(const unsigned char* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}
inline uint32_t Load32(const unsigned char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

inline uint64_t Round(uint64_t acc, uint64_t input) {
  acc += input * kP2;
  acc = Rotl(acc, 31);
  return acc * kP1;
}

inline uint64_t MergeRound(uint64_t acc, uint64_t value) {
  acc ^= Round(0, value);
  return acc * kP1 + kP4;
}

// Consumes whole 32-byte stripes from p; returns the pointer after them.
inline const unsigned char* Stripes(uint64_t* v, const unsigned char* p, const unsigned char* end) {
  uint64_t v1 = v[0], v2 = v[1], v3 = v[2], v4 = v[3];
  while (end - p >= 32) {
    v1 = Round(v1, Load64(p));
    v2 = Round(v2, Load64(p + 8));
    v3 = Round(v3, Load64(p + 16));
    v4 = Round(v4, Load64(p + 24));
    p += 32;
  }
  v[0] = v1;
  v[1] = v2;
  v[2] = v3;
  v[3] = v4;
  return p;
}

uint64_t Finish(const uint64_t* v, uint64_t total, const unsigned char* p, size_t n) {
  uint64_t h;
  if (total >= 32) {
    h = Rotl(v[0], 1) + Rotl(v[1], 7) + Rotl(v[2], 12) + Rotl(v[3], 18);
    h = MergeRound(h, v[0]);
    h = MergeRound(h, v[1]);
    h = MergeRound(h, v[2]);
    h = MergeRound(h, v[3]);
  } else {
    h = kP5;  // seed 0
  }
  h += total;
  const unsigned char* end = p + n;
  while (end - p >= 8) {
    h ^= Round(0, Load64(p));
    h = Rotl(h, 27) * kP1 + kP4;
    p += 8;
  }
  if (end - p >= 4) {
    h ^= uint64_t{Load32(p)} * kP1;
    h = Rotl(h, 23) * kP2 + kP3;
    p += 4;
  }
  while (p < end) {
    h ^= uint64_t{*p} * kP5;
    h = Rotl(h, 11) * kP1;
    ++p;
  }
  h ^= h >> 33;
  h *= kP2;
  h ^= h >> 29;
  h *= kP3;
  h ^= h >> 32;
  return h;
}

}  // namespace

Hasher::Hasher() {
  state_[0] = kP1 + kP2;
  state_[1] = kP2;
  state_[2] = 0;
  state_[3] = 0 - kP1;
}

void Hasher::Update(const void* data, size_t n) {
  if (n == 0) return;
  const auto* p = static_cast<const unsigned char*>(data);
  const unsigned char* end = p + n;
  total_ += n;
  if (tail_size_ + n < 32) {
    std::memcpy(tail_ + tail_size_, p, n);
    tail_size_ += n;
    return;
  }
  if (tail_size_ > 0) {
    const size_t fill = 32 - tail_size_;
    std::memcpy(tail_ + tail_size_, p, fill);
    Stripes(state_, tail_, tail_ + 32);
    p += fill;
    tail_size_ = 0;
  }
  p = Stripes(state_, p, end);
  tail_size_ = static_cast<size_t>(end - p);
  if (tail_size_ > 0) std::memcpy(tail_, p, tail_size_);
}

uint64_t Hasher::Digest() const { return Finish(state_, total_, tail_, tail_size_); }

uint64_t Hash64(const void* data, size_t n) {
  uint64_t v[4] = {kP1 + kP2, kP2, 0, 0 - kP1};
  const auto* p = static_cast<const unsigned char*>(data);
  const unsigned char* rest = n == 0 ? p : Stripes(v, p, p + n);
  return Finish(v, n, rest, n == 0 ? 0 : static_cast<size_t>(p + n - rest));
}

std::string HashHex(uint64_t hash) {
  static const char* kHex = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i) {
    out[static_cast<size_t>(i)] = kHex[hash & 15];
    hash >>= 4;
  }
  return out;
}

}  // namespace lift
