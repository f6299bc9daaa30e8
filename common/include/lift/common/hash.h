// A fast non-cryptographic 64-bit content hash for blobs, checkpoints and
// caches. Stable across runs and machines (little-endian), not across
// releases if the algorithm is ever changed (it is versioned in kHashName).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace lift {

inline constexpr const char* kHashName = "lift-hash64-v1";

// Streaming hash: Update in any chunking gives the same Digest as one call.
class Hasher {
 public:
  Hasher();
  void Update(const void* data, size_t n);
  void Update(std::string_view s) { Update(s.data(), s.size()); }
  uint64_t Digest() const;

 private:
  uint64_t state_[4];
  unsigned char tail_[32];
  size_t tail_size_ = 0;
  uint64_t total_ = 0;
};

uint64_t Hash64(const void* data, size_t n);
inline uint64_t Hash64(std::string_view s) { return Hash64(s.data(), s.size()); }
// 16 lowercase hex digits.
std::string HashHex(uint64_t hash);

}  // namespace lift
