#include "lift/dds/endpoint.h"

#include <gtest/gtest.h>

#include <thread>

#include "lift/dds/seq.h"
#include "probe_samples.h"
#include "test_util.h"

namespace lift::dds {
namespace {

using testing::TestParticipant;
using testing::UniqueRun;

// Writes `count` probe Rewards over `keys` instances and takes them back
// (5 s at most); returns what was sent and what arrived, in order.
struct RoundTrip {
  std::vector<nlohmann::json> sent, got;
};
RoundTrip WriteAndTake(Writer<lift_msgs_Reward>& writer, Reader<lift_msgs_Reward>& reader, const std::string& run,
                       uint64_t count, uint32_t keys, uint32_t size) {
  RoundTrip out;
  probe::SampleStorage st;
  lift_msgs_Reward r;
  for (uint64_t i = 0; i < count; ++i) {
    probe::SampleSpec spec;
    spec.run_id = run;
    spec.index = i;
    spec.keys = keys;
    spec.size = size;
    probe::Fill(spec, &st, &r);
    EXPECT_TRUE(writer.Write(r).ok());
    out.sent.push_back(probe::Describe(r));
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (out.got.size() < count && std::chrono::steady_clock::now() < deadline) {
    Result<int> n =
        reader.Take([&](const lift_msgs_Reward& s, const dds_sample_info_t&) { out.got.push_back(probe::Describe(s)); },
                    std::chrono::milliseconds(100));
    EXPECT_TRUE(n.ok());
  }
  return out;
}

TEST(Endpoint, WriteAndTakeInOneProcess) {
  const std::string run = UniqueRun("rt");
  Writer<lift_msgs_Reward> writer(TestParticipant(), RunPartition(run));
  Reader<lift_msgs_Reward> reader(TestParticipant(), RunPartition(run));
  ASSERT_TRUE(writer.WaitForReaders(1, std::chrono::seconds(5)).ok());
  const RoundTrip trip = WriteAndTake(writer, reader, run, 5, 5, 256);
  EXPECT_EQ(trip.got, trip.sent);
}

// A writer with a latency budget writes asynchronously (Cyclone's sendq
// thread sends). The budget is request-offered, so this checks that lift's
// readers still match such a writer and get every sample, in order; and that
// a reader requesting less (an outside tool's default of 0) does not match.
TEST(Endpoint, AsynchronousWriterMatchesLiftReadersOnly) {
  const std::string run = UniqueRun("async");
  WriterOptions async;
  async.latency_budget = std::chrono::milliseconds(1);
  Writer<lift_msgs_Reward> writer(TestParticipant(), RunPartition(run), async);
  Reader<lift_msgs_Reward> reader(TestParticipant(), RunPartition(run));
  ASSERT_TRUE(writer.WaitForReaders(1, std::chrono::seconds(5)).ok());
  // One instance: its samples arrive in write order.
  const RoundTrip trip = WriteAndTake(writer, reader, run, 20, 1, 4096);
  EXPECT_EQ(trip.got, trip.sent);

  // A reader with Cyclone's default QoS (latency budget 0, as outside tools
  // create) matches a synchronous writer of the same partition, not this one.
  Writer<lift_msgs_Reward> synchronous(TestParticipant(), RunPartition(run));
  Entity topic = CreateTopic(*TestParticipant(), &lift_msgs_Reward_desc, "lift_reward");
  Qos sub_qos;
  const char* partitions[] = {writer.partition().c_str()};
  dds_qset_partition(sub_qos.get(), 1, partitions);
  Entity subscriber(CheckRc(dds_create_subscriber(TestParticipant()->handle(), sub_qos.get(), nullptr), "sub"));
  Entity plain(CheckRc(dds_create_reader(subscriber.get(), topic.get(), nullptr, nullptr), "plain reader"));
  ASSERT_TRUE(synchronous.WaitForReaders(2, std::chrono::seconds(5)).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(writer.MatchedReaders(), 1);
}

// Cyclone 0.10 keeps the reader loan at the largest max ever taken; takes
// with a smaller max afterwards must neither overflow nor lose samples.
TEST(Endpoint, TakesWithShrinkingMaxDeliverEverySample) {
  const std::string run = UniqueRun("shrink");
  Writer<lift_msgs_Reward> writer(TestParticipant(), RunPartition(run));
  Reader<lift_msgs_Reward> reader(TestParticipant(), RunPartition(run));
  ASSERT_TRUE(writer.WaitForReaders(1, std::chrono::seconds(5)).ok());
  probe::SampleStorage st;
  lift_msgs_Reward r;
  int got = 0;
  const auto take = [&](int max) {
    Result<int> n = reader.Take([&](const lift_msgs_Reward&, const dds_sample_info_t&) { ++got; },
                                std::chrono::milliseconds(100), max);
    EXPECT_TRUE(n.ok());
    EXPECT_LE(n.ok() ? *n : 0, max);
  };
  for (int round = 0; round < 3; ++round) {
    for (uint64_t i = 0; i < 32; ++i) {
      probe::SampleSpec spec;
      spec.run_id = run;
      spec.index = round * 32 + i;
      spec.keys = 4;
      spec.size = 64;
      probe::Fill(spec, &st, &r);
      ASSERT_TRUE(writer.Write(r).ok());
    }
    const int target = 32 * (round + 1);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    take(64);  // the largest max first, then smaller ones
    while (got < target && std::chrono::steady_clock::now() < deadline) take(1 + round);
    EXPECT_EQ(got, target);
  }
}

TEST(Endpoint, TakeTimesOutWithoutDataWithinItsDeadline) {
  Reader<lift_msgs_Task> reader(TestParticipant(), RunPartition(UniqueRun("to")));
  const auto start = std::chrono::steady_clock::now();
  Result<int> n = reader.Take([](const lift_msgs_Task&, const dds_sample_info_t&) {}, std::chrono::milliseconds(150));
  const auto elapsed = std::chrono::steady_clock::now() - start;
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 0);
  EXPECT_GE(elapsed, std::chrono::milliseconds(140));
  EXPECT_LT(elapsed, std::chrono::seconds(2));
  EXPECT_FALSE(
      reader.Take([](const lift_msgs_Task&, const dds_sample_info_t&) {}, std::chrono::milliseconds(0), 0).ok());
}

TEST(Endpoint, WaitForReadersTimesOutAndNamesTheTopic) {
  Writer<lift_msgs_Weights> writer(TestParticipant(), RunPartition(UniqueRun("nr")));
  const Status s = writer.WaitForReaders(1, std::chrono::milliseconds(100));
  EXPECT_TRUE(s.IsTimeout());
  EXPECT_NE(s.message().find("lift_weights"), std::string::npos) << s.message();
}

TEST(Endpoint, PartitionsIsolateAndShardWildcardMatches) {
  const std::string run = UniqueRun("part");
  Writer<lift_msgs_Reward> shard1(TestParticipant(), ShardPartition(run, 1));
  Reader<lift_msgs_Reward> all(TestParticipant(), AllShardsPattern(run));
  Reader<lift_msgs_Reward> shard0(TestParticipant(), ShardPartition(run, 0));
  Reader<lift_msgs_Reward> other(TestParticipant(), AllShardsPattern(run + "x"));
  ASSERT_TRUE(shard1.WaitForReaders(1, std::chrono::seconds(5)).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(shard1.MatchedReaders(), 1);  // only the wildcard reader
  EXPECT_EQ(shard0.MatchedWriters(), 0);
  EXPECT_EQ(other.MatchedWriters(), 0);
}

TEST(Endpoint, WaitSetWakesForAnyAttachedReader) {
  const std::string run = UniqueRun("ws");
  Reader<lift_msgs_Task> tasks(TestParticipant(), RunPartition(run));
  Reader<lift_msgs_Status> status(TestParticipant(), RunPartition(run));
  WaitSet waitset(TestParticipant());
  waitset.Attach(tasks);
  waitset.Attach(status);
  EXPECT_EQ(waitset.Wait(std::chrono::milliseconds(50)), 0);
  Writer<lift_msgs_Task> writer(TestParticipant(), RunPartition(run));
  ASSERT_TRUE(writer.WaitForReaders(1, std::chrono::seconds(5)).ok());
  probe::SampleStorage st;
  lift_msgs_Task t;
  probe::SampleSpec spec;
  spec.run_id = run;
  probe::Fill(spec, &st, &t);
  ASSERT_TRUE(writer.Write(t).ok());
  EXPECT_GE(waitset.Wait(std::chrono::seconds(5)), 1);
  int got = 0;
  ASSERT_TRUE(
      tasks.Take([&](const lift_msgs_Task&, const dds_sample_info_t&) { ++got; }, std::chrono::seconds(1)).ok());
  EXPECT_EQ(got, 1);
}

}  // namespace
}  // namespace lift::dds
