#include "lift/dds/seq.h"

#include <gtest/gtest.h>

#include "lift/dds/topics.h"

namespace lift::dds {
namespace {

TEST(Seq, BoundedStringsTruncateAndReport) {
  char s[9];
  EXPECT_TRUE(SetString(s, "12345678"));
  EXPECT_EQ(GetString(s), "12345678");
  EXPECT_FALSE(SetString(s, "123456789"));
  EXPECT_EQ(GetString(s), "12345678");
  EXPECT_TRUE(SetString(s, ""));
  EXPECT_EQ(GetString(s), "");
}

TEST(Seq, BorrowPointsAtAppMemoryWithoutOwnership) {
  std::vector<float> values = {1.f, 2.f, 3.f};
  lift_msgs_Reward r{};
  Borrow(&r.scores, values);
  EXPECT_EQ(r.scores._buffer, values.data());
  EXPECT_EQ(r.scores._length, 3u);
  EXPECT_FALSE(r.scores._release);
  EXPECT_EQ(SeqToVector(r.scores), values);
}

TEST(Seq, StringSequencesRoundTrip) {
  lift_msgs_Scene scene{};
  std::vector<std::array<char, 33>> storage;
  const std::vector<std::string> in = {"grass", "", std::string(40, 'x')};
  BorrowStrings(&scene.blocks_seen, in, &storage);
  const std::vector<std::string> out = StringsToVector(scene.blocks_seen);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0], "grass");
  EXPECT_EQ(out[1], "");
  EXPECT_EQ(out[2], std::string(32, 'x'));  // bounded to string<32>
}

}  // namespace
}  // namespace lift::dds
