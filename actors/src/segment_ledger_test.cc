#include "lift/actors/segment_ledger.h"

#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "lift/common/files.h"

namespace lift::actors {
namespace {

class SegmentLedgerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (std::filesystem::temp_directory_path() / ("lift_ledger_test_" + std::to_string(getpid()))).string();
    std::filesystem::remove_all(dir_);
    MakeDirs(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  static wire::Trajectory Segment(uint32_t env, uint64_t seq) {
    wire::Trajectory t;
    t.env_id = env;
    t.seq = seq;
    return t;
  }
  Ledger Read(const std::string& path) {
    auto text = ReadFile(path);
    EXPECT_TRUE(text.ok()) << text.status().ToString();
    auto parsed = ParseLedger(text.ok() ? *text : "");
    EXPECT_TRUE(parsed.ok()) << parsed.status().ToString();
    return parsed.ok() ? *parsed : Ledger{};
  }
  std::string dir_;
  MemorySink<wire::Trajectory> inner_;
};

TEST_F(SegmentLedgerTest, KeepsBuiltWrittenAndFailedPerEnvInTheFileAtEveryWrite) {
  const std::string path = LedgerPath(dir_, 3, 0xabcdef0123456789ULL);
  EXPECT_EQ(path, dir_ + "/actor-3-abcdef0123456789.segments");
  SegmentLedger ledger(inner_, path, 3, 0xabcdef0123456789ULL, 2);
  Ledger empty = Read(path);
  EXPECT_EQ(empty.actor_id, 3u);
  EXPECT_EQ(empty.incarnation, 0xabcdef0123456789ULL);
  ASSERT_EQ(empty.envs.size(), 2u);
  EXPECT_EQ(empty.envs[0].built, 0u);

  EXPECT_TRUE(ledger.Write(Segment(0, 0), std::chrono::nanoseconds(0)).ok());
  EXPECT_TRUE(ledger.Write(Segment(0, 1), std::chrono::nanoseconds(0)).ok());
  inner_.FailNext(1, Status::Timeout("readers push back"));
  EXPECT_FALSE(ledger.Write(Segment(1, 0), std::chrono::nanoseconds(0)).ok());
  EXPECT_TRUE(ledger.Write(Segment(1, 4), std::chrono::nanoseconds(0)).ok());  // 1..3 never reached the sink

  const Ledger l = Read(path);
  ASSERT_EQ(l.envs.size(), 2u);
  EXPECT_EQ(l.envs[0].built, 2u);
  EXPECT_EQ(l.envs[0].written, 2u);
  EXPECT_EQ(l.envs[0].failed, 0u);
  EXPECT_EQ(l.envs[1].built, 5u);
  EXPECT_EQ(l.envs[1].written, 1u);
  EXPECT_EQ(l.envs[1].failed, 1u);
  EXPECT_EQ(inner_.items().size(), 3u);
  EXPECT_EQ(ledger.Snapshot().envs[1].built, 5u);
}

TEST_F(SegmentLedgerTest, AFileThatCannotBeKeptNeverStopsTheWrites) {
  SegmentLedger ledger(inner_, dir_ + "/no/such/dir/actor.segments", 0, 1, 1);
  EXPECT_TRUE(ledger.Write(Segment(0, 0), std::chrono::nanoseconds(0)).ok());
  EXPECT_EQ(inner_.items().size(), 1u);
  EXPECT_EQ(ledger.Snapshot().envs[0].written, 1u);
}

TEST(ParseLedger, RefusesWhatIsNotALedger) {
  EXPECT_FALSE(ParseLedger("").ok());
  EXPECT_FALSE(ParseLedger("actor x incarnation 1 envs 1\n").ok());
  EXPECT_FALSE(ParseLedger("actor 1 incarnation 1 envs 2\n   0 1 1 0\n").ok());  // one env line missing
  EXPECT_FALSE(ParseLedger("actor 1 incarnation 1 envs 1\n   1 1 1 0\n").ok());  // env out of order
  auto ok = ParseLedger("actor 1 incarnation 00000000000000ff envs 1\n   0 7 6 1\n");
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->incarnation, 255u);
  EXPECT_EQ(ok->envs[0].built, 7u);
}

}  // namespace
}  // namespace lift::actors
