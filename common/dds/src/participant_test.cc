// The allocator settings the first Participant applies for large samples.
#include "lift/dds/participant.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <cstdlib>
#include <cstring>

#include "test_util.h"

namespace lift::dds {
namespace {

// mmapped blocks in use (glibc counts them in hblks).
size_t MmappedBlocks() { return mallinfo2().hblks; }

TEST(Participant, LargeBlocksComeFromTheHeapOnceAParticipantExists) {
#ifdef LIFT_SANITIZED_MALLOC
  GTEST_SKIP() << "malloc is the sanitizer's here, not glibc's: nothing to tune";
#endif
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const bool user_tuned = tunables != nullptr && std::strstr(tunables, "glibc.malloc.") != nullptr;
  ParticipantPtr pp = testing::TestParticipant();
  EXPECT_EQ(TuneAllocatorForLargeSamples(), !user_tuned);
  if (user_tuned) return;  // the user's settings are left alone (checked above)
  // A trajectory-sized (4 MB) block: under glibc's default 128 KiB threshold
  // it would be mmapped fresh on every sample.
  const size_t before = MmappedBlocks();
  void* block = std::malloc(4 << 20);
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, 4 << 20);
  EXPECT_EQ(MmappedBlocks(), before);
  std::free(block);
  // Above the 32 MiB cap glibc still maps the block on its own.
  void* huge = std::malloc(40 << 20);
  ASSERT_NE(huge, nullptr);
  EXPECT_EQ(MmappedBlocks(), before + 1);
  std::free(huge);
}

}  // namespace
}  // namespace lift::dds
