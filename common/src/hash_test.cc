#include "lift/common/hash.h"

#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <string>
#include <vector>

namespace lift {
namespace {

// Published XXH64 (seed 0) vectors: lift-hash64-v1 is XXH64.
TEST(Hash64, MatchesXxh64Vectors) {
  EXPECT_EQ(Hash64("", 0), 0xEF46DB3751D8E999ULL);
  EXPECT_EQ(Hash64(std::string_view("abc")), 0x44BC2CF5AD770999ULL);
  EXPECT_EQ(Hash64(std::string_view("xxhash")), 0x32DD38952C4BC720ULL);
  // 43 bytes: the 32-byte stripes plus the 8-byte and 1-byte tails.
  EXPECT_EQ(Hash64(std::string_view("The quick brown fox jumps over the lazy dog")), 0x0B242D361FDA71BCULL);
  // xxhsum's sanity buffer (byte i = top byte of PRIME32 * PRIME64^i).
  std::vector<unsigned char> sanity(222);
  uint64_t generator = 2654435761ULL;
  for (auto& b : sanity) {
    b = static_cast<unsigned char>(generator >> 56);
    generator *= 11400714785074694797ULL;
  }
  EXPECT_EQ(Hash64(sanity.data(), 14), 0x8282DCC4994E35C8ULL);
  EXPECT_EQ(Hash64(sanity.data(), 222), 0xB641AE8CB691C174ULL);
}

TEST(Hash64, StreamingEqualsOneShotForAnyChunking) {
  std::mt19937_64 rng(7);
  std::vector<unsigned char> data(5000);
  for (auto& b : data) b = static_cast<unsigned char>(rng());
  for (size_t n :
       {size_t{0}, size_t{1}, size_t{7}, size_t{31}, size_t{32}, size_t{33}, size_t{64}, size_t{100}, size_t{5000}}) {
    const uint64_t expected = Hash64(data.data(), n);
    for (int trial = 0; trial < 20; ++trial) {
      Hasher hasher;
      size_t pos = 0;
      while (pos < n) {
        const size_t chunk = std::min(n - pos, static_cast<size_t>(rng() % 70));
        hasher.Update(data.data() + pos, chunk);
        pos += chunk;
      }
      ASSERT_EQ(hasher.Digest(), expected) << "n=" << n << " trial=" << trial;
    }
  }
}

TEST(Hash64, DigestDoesNotConsumeState) {
  Hasher hasher;
  hasher.Update("hello ");
  const uint64_t partial = hasher.Digest();
  EXPECT_EQ(partial, Hash64(std::string_view("hello ")));
  hasher.Update("world");
  EXPECT_EQ(hasher.Digest(), Hash64(std::string_view("hello world")));
}

TEST(Hash64, EveryBitFlipChangesTheHash) {
  std::string data(257, 'x');
  const uint64_t base = Hash64(data);
  for (size_t i = 0; i < data.size(); i += 13) {
    for (int bit = 0; bit < 8; ++bit) {
      std::string copy = data;
      copy[i] = static_cast<char>(copy[i] ^ (1 << bit));
      EXPECT_NE(Hash64(copy), base) << "byte " << i << " bit " << bit;
    }
  }
}

TEST(Hash64, HexIsSixteenLowercaseDigits) {
  EXPECT_EQ(HashHex(0), "0000000000000000");
  EXPECT_EQ(HashHex(0xEF46DB3751D8E999ULL), "ef46db3751d8e999");
}

// Throughput sanity: the target is >= 2 GB/s on an idle core; the bound
// here is loose because ctest runs many tests on 2 shared cores. It catches
// a byte-at-a-time regression (~0.3 GB/s), not small slowdowns.
TEST(Hash64, HashesFasterThanOneGigabytePerSecond) {
  std::vector<unsigned char> data(64 << 20, 0x5A);
  double best = 0;
  for (int i = 0; i < 3; ++i) {
    const auto start = std::chrono::steady_clock::now();
    volatile uint64_t h = Hash64(data.data(), data.size());
    (void)h;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    best = std::max(best, static_cast<double>(data.size()) / s / 1e9);
  }
  std::printf("Hash64: %.2f GB/s\n", best);
  EXPECT_GT(best, 1.0);
}

}  // namespace
}  // namespace lift
