#include "lift/dds/validating_reader.h"

#include <gtest/gtest.h>

#include "probe_samples.h"
#include "test_util.h"

namespace lift::dds {
namespace {

using testing::TestParticipant;
using testing::UniqueRun;

TEST(ValidatingReader, DropsCountsAndKeepsDeliveringValidSamples) {
  const std::string run = UniqueRun("vr");
  Counters counters;
  ValidatingReaderOptions options;
  options.run_id = run;
  options.counters = &counters;
  ValidatingReader<lift_msgs_Trajectory> reader(TestParticipant(), ShardPartition(run, 0), options);
  Writer<lift_msgs_Trajectory> writer(TestParticipant(), ShardPartition(run, 0));
  ASSERT_TRUE(writer.WaitForReaders(1, std::chrono::seconds(5)).ok());
  probe::SampleStorage st;
  lift_msgs_Trajectory t;
  const std::vector<std::string> corrupt = {"", "frames", "actions", "", "frames", ""};
  for (size_t i = 0; i < corrupt.size(); ++i) {
    probe::SampleSpec spec;
    spec.run_id = run;
    spec.index = i;
    spec.keys = 1;
    spec.height = 8;
    spec.width = 8;
    spec.size = 20 * 8 * 8 * 3;
    spec.corrupt = corrupt[i];
    probe::Fill(spec, &st, &t);
    ASSERT_TRUE(writer.Write(t).ok());
  }
  // A sample of another run in the same partition.
  probe::SampleSpec foreign;
  foreign.run_id = "other";
  foreign.index = 99;
  foreign.height = 8;
  foreign.width = 8;
  foreign.size = 20 * 8 * 8 * 3;
  probe::Fill(foreign, &st, &t);
  ASSERT_TRUE(writer.Write(t).ok());

  std::vector<uint64_t> seqs;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (reader.dropped() + seqs.size() < 7 && std::chrono::steady_clock::now() < deadline) {
    Result<int> n = reader.Take(
        [&](const lift_msgs_Trajectory& s, const dds_sample_info_t&) {
          EXPECT_TRUE(CheckTrajectory(s, run).ok());
          seqs.push_back(s.seq);
        },
        std::chrono::milliseconds(100));
    ASSERT_TRUE(n.ok());
  }
  EXPECT_EQ(seqs, (std::vector<uint64_t>{0, 3, 5}));
  EXPECT_EQ(reader.dropped(), 4u);
  EXPECT_EQ(counters.Get("dropped.bad_size"), 3u);
  EXPECT_EQ(counters.Get("dropped.wrong_run"), 1u);
  EXPECT_EQ(counters.SumPrefix("dropped."), 4u);
}

TEST(DropLog, CountsEveryDropButRateLimitsPerReason) {
  Counters counters;
  DropLog log("lift_trajectory", &counters, std::chrono::hours(1));
  for (int i = 0; i < 100; ++i) log.Drop(Status::InvalidArgument("bad_size: frames length 1"));
  log.Drop(Status::InvalidArgument("bad_value: done flag"));
  log.Drop(Status::InvalidArgument("no colon here"));
  EXPECT_EQ(counters.Get("dropped.bad_size"), 100u);
  EXPECT_EQ(counters.Get("dropped.bad_value"), 1u);
  EXPECT_EQ(counters.Get("dropped.invalid"), 1u);
  EXPECT_EQ(log.total(), 102u);
}

TEST(ValidatingReader, OtherTopicsCheckTheRunId) {
  lift_msgs_Weights w{};
  SetString(w.run_id, "a");
  EXPECT_TRUE(CheckSample(w, "a", 0).ok());
  EXPECT_TRUE(CheckSample(w, "", 0).ok());
  EXPECT_EQ(DropReason(CheckSample(w, "b", 0)), "wrong_run");
}

}  // namespace
}  // namespace lift::dds
