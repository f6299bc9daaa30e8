#include "lift/learner/arrivals.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace lift::learner {
namespace {

constexpr int kH = 2, kW = 2, kActions = 12;

// A consistent one-segment episode of `steps` steps with one context frame.
wire::Trajectory GoodTrajectory(uint64_t seq = 0, uint32_t steps = 3) {
  wire::Trajectory t;
  t.actor_id = 1;
  t.run_id = "run";
  t.seq = seq;
  t.task_id = "milk_cow/1";
  t.episode_id = seq;
  t.last_segment = true;
  t.num_steps = steps;
  t.context_frames = 1;
  t.height = kH;
  t.width = kW;
  t.frames.assign((steps + 1) * kH * kW * 3, 7);
  t.actions.assign(steps, 3);
  t.log_probs.assign(steps, -1.0f);
  t.values.assign(steps, 0.5f);
  t.done.assign(steps, 0);
  t.done.back() = 2;
  return t;
}

wire::Reward RewardFor(const wire::Trajectory& t) {
  wire::Reward r;
  r.actor_id = t.actor_id;
  r.env_id = t.env_id;
  r.run_id = t.run_id;
  r.incarnation = t.incarnation;
  r.seq = t.seq;
  r.episode_id = t.episode_id;
  r.scores.assign(t.num_steps, 0.25f);
  return r;
}

class ArrivalsTest : public ::testing::Test {
 protected:
  Counters counters;
  Joiner joiner{JoinerOptions{}, &counters};
  Arrivals arrivals{{"run", kActions, kH, kW}, &counters};
  Clock::time_point now{};

  // Accepted samples go on to the joiner, as in the learner.
  bool Offer(const wire::Trajectory& t) {
    auto segment = arrivals.AcceptTrajectory(wire::ToSample(t).sample);
    if (segment) joiner.AddSegment(std::move(*segment), now);
    return segment.has_value();
  }
  bool OfferReward(const wire::Reward& r) {
    auto reward = arrivals.AcceptReward(wire::ToSample(r).sample);
    if (reward) joiner.AddReward(std::move(*reward), now);
    return reward.has_value();
  }
  void ExpectDropped(const std::string& reason, uint64_t n) {
    EXPECT_EQ(counters.Get(DroppedCounter(reason)), n) << reason;
  }
};

TEST_F(ArrivalsTest, AGoodSegmentAndItsRewardMakeAnEpisode) {
  const wire::Trajectory t = GoodTrajectory();
  EXPECT_TRUE(Offer(t));
  EXPECT_TRUE(OfferReward(RewardFor(t)));
  const auto episodes = joiner.TakeEpisodes();
  ASSERT_EQ(episodes.size(), 1u);
  EXPECT_EQ(episodes[0].length(), 3u);
  EXPECT_EQ(counters.Get(kReceived), 1u);
  EXPECT_EQ(counters.Get("env_steps.received"), 3u);
  // The policy observation of step 0 is the frame after the context.
  EXPECT_EQ(episodes[0].observations.size(), 3u * kH * kW * 3);
}

TEST_F(ArrivalsTest, EveryRefusedTrajectoryIsCountedReceivedAndDroppedByReason) {
  wire::Trajectory no_context = GoodTrajectory(1);
  no_context.context_frames = 0;
  no_context.frames.resize(3 * kH * kW * 3);  // sizes consistent with zero context
  EXPECT_FALSE(Offer(no_context));
  ExpectDropped("bad_size", 1);

  wire::Trajectory other_size = GoodTrajectory(2);
  other_size.height = 1;
  other_size.frames.resize(4 * 1 * kW * 3);
  EXPECT_FALSE(Offer(other_size));
  ExpectDropped("bad_size", 2);

  wire::Trajectory other_run = GoodTrajectory(3);
  other_run.run_id = "intruder";
  EXPECT_FALSE(Offer(other_run));
  ExpectDropped("wrong_run", 1);

  wire::Trajectory nan_bootstrap = GoodTrajectory(4);
  nan_bootstrap.bootstrap_value = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(Offer(nan_bootstrap));
  wire::Trajectory bad_action = GoodTrajectory(5);
  bad_action.actions[0] = kActions;
  EXPECT_FALSE(Offer(bad_action));
  ExpectDropped("bad_value", 2);

  EXPECT_EQ(counters.Get(kReceived), 5u);
  EXPECT_EQ(joiner.PendingSegments(), 0u);
  EXPECT_EQ(counters.Get("env_steps.received"), 0u);
}

TEST_F(ArrivalsTest, ABadRewardIsIgnoredAndTheSegmentWaitsForAGoodOne) {
  const wire::Trajectory t = GoodTrajectory();
  ASSERT_TRUE(Offer(t));
  wire::Reward bad = RewardFor(t);
  bad.scores[1] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(OfferReward(bad));
  EXPECT_EQ(counters.Get("ignored.bad_reward"), 1u);
  EXPECT_TRUE(joiner.TakeEpisodes().empty());
  EXPECT_TRUE(OfferReward(RewardFor(t)));
  EXPECT_EQ(joiner.TakeEpisodes().size(), 1u);
}

TEST_F(ArrivalsTest, MissingSequenceNumbersAreCountedAsGapsPerStream) {
  EXPECT_TRUE(Offer(GoodTrajectory(0)));
  EXPECT_TRUE(Offer(GoodTrajectory(1)));
  EXPECT_TRUE(Offer(GoodTrajectory(4)));  // 2 and 3 never came
  EXPECT_EQ(counters.Get(kSeqGapCounter), 2u);
  // A refused segment was received: no gap for it, none for the next one.
  wire::Trajectory bad = GoodTrajectory(5);
  bad.actions[0] = kActions;
  EXPECT_FALSE(Offer(bad));
  EXPECT_TRUE(Offer(GoodTrajectory(6)));
  EXPECT_EQ(counters.Get(kSeqGapCounter), 2u);
  // A duplicate or an old seq is no gap (the joiner ignores the duplicate).
  Offer(GoodTrajectory(6));
  Offer(GoodTrajectory(3));
  EXPECT_EQ(counters.Get(kSeqGapCounter), 2u);
  EXPECT_EQ(counters.Get(kSeqBeforeFirstCounter), 0u);
  EXPECT_EQ(counters.Get("ignored.duplicate_segment"), 1u);

  // Streams are per (actor, env, incarnation): another env starting at seq 3
  // (its first three went to a learner before this one) and a new
  // incarnation from 0.
  wire::Trajectory other_env = GoodTrajectory(3);
  other_env.env_id = 1;
  other_env.episode_id = 100;
  EXPECT_TRUE(Offer(other_env));
  wire::Trajectory restarted = GoodTrajectory(0);
  restarted.incarnation = 9;
  EXPECT_TRUE(Offer(restarted));
  EXPECT_EQ(counters.Get(kSeqBeforeFirstCounter), 3u);
  EXPECT_EQ(counters.Get(kSeqGapCounter), 2u);

  // A sample of another run says nothing about this run's streams.
  wire::Trajectory other_run = GoodTrajectory(50);
  other_run.run_id = "intruder";
  EXPECT_FALSE(Offer(other_run));
  EXPECT_EQ(counters.Get(kSeqGapCounter), 2u);
}

TEST_F(ArrivalsTest, TheStreamTableSaysWhatEachStreamDelivered) {
  EXPECT_TRUE(Offer(GoodTrajectory(0)));
  EXPECT_TRUE(Offer(GoodTrajectory(1)));
  EXPECT_TRUE(Offer(GoodTrajectory(4)));
  Offer(GoodTrajectory(4));  // a duplicate
  wire::Trajectory refused = GoodTrajectory(5);
  refused.actions[0] = kActions;
  EXPECT_FALSE(Offer(refused));
  const auto streams = arrivals.Streams();
  ASSERT_EQ(streams.size(), 1u);
  EXPECT_EQ(streams[0].first_seq, 0u);
  EXPECT_EQ(streams[0].last_seq, 5u);
  EXPECT_EQ(streams[0].received, 4u);  // 0, 1, 4 and the refused 5
  // received + gaps + before first = the stream's span, last seq + 1.
  EXPECT_EQ(streams[0].received + counters.Get(kSeqGapCounter) + counters.Get(kSeqBeforeFirstCounter),
            streams[0].last_seq + 1);
  EXPECT_EQ(counters.Get(kReceived), streams[0].received);
  const std::string csv = StreamsCsv(streams);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "actor,env,incarnation,first_seq,last_seq,received");
  EXPECT_NE(csv.find(",0,5,4\n"), std::string::npos) << csv;
}

}  // namespace
}  // namespace lift::learner
