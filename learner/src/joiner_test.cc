#include "lift/learner/joiner.h"

#include <algorithm>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

namespace lift::learner {
namespace {

constexpr int kH = 4, kW = 4;
constexpr size_t kFrame = kH * kW * 3;

// Segment `index` of an episode of `lengths` steps per segment.
Segment MakeSegment(uint32_t actor, uint32_t env, uint64_t inc, uint64_t seq, uint64_t episode, uint32_t index,
                    const std::vector<uint32_t>& lengths, uint64_t version = 0, const std::string& task = "milk_cow/1",
                    uint8_t final_flag = 2) {
  Segment s;
  s.key = {actor, env, inc, seq};
  s.task_id = task;
  s.episode_id = episode;
  s.segment_index = index;
  s.last_segment = index + 1 == lengths.size();
  s.first_step = std::accumulate(lengths.begin(), lengths.begin() + index, 0u);
  s.num_steps = lengths[index];
  s.height = kH;
  s.width = kW;
  for (uint32_t t = 0; t < s.num_steps; ++t) {
    const uint32_t step = s.first_step + t;
    s.observations.insert(s.observations.end(), kFrame, static_cast<uint8_t>(step));
    s.actions.push_back(static_cast<uint16_t>(step));
    s.log_probs.push_back(-1.0f);
    s.values.push_back(0.5f);
    s.done.push_back(0);
  }
  if (s.last_segment) s.done.back() = final_flag;
  s.bootstrap_value = 0.25f;
  s.policy_version = version;
  return s;
}

SegmentReward MakeReward(const Segment& s) {
  SegmentReward r;
  r.key = s.key;
  r.episode_id = s.episode_id;
  r.segment_index = s.segment_index;
  for (uint32_t t = 0; t < s.num_steps; ++t) r.scores.push_back(float(s.first_step + t));
  return r;
}

uint64_t Dropped(const Counters& c) { return c.SumPrefix("dropped."); }

void ExpectBalanced(const Counters& c, const Joiner& j, const IterationBatch* b = nullptr) {
  const uint64_t pending = j.PendingSegments() + (b ? b->PendingSegments() : 0);
  EXPECT_EQ(c.Get(kReceived), c.Get(kUsed) + Dropped(c) + pending);
}

TEST(Joiner, SegmentsAndRewardsInAnyOrderMakeOneEpisode) {
  const std::vector<uint32_t> lengths = {3, 3, 2};
  std::vector<int> order = {0, 1, 2, 3, 4, 5};  // 0..2 segments, 3..5 rewards
  std::mt19937 rng(7);
  auto t0 = Clock::now();
  for (int trial = 0; trial < 30; ++trial) {
    std::shuffle(order.begin(), order.end(), rng);
    Counters c;
    Joiner j({}, &c);
    for (int o : order) {
      const uint32_t i = static_cast<uint32_t>(o % 3);
      Segment s = MakeSegment(1, 2, 99, i, 5, i, lengths);
      if (o < 3) {
        j.AddSegment(std::move(s), t0);
      } else {
        j.AddReward(MakeReward(s), t0);
      }
      ExpectBalanced(c, j);
    }
    auto eps = j.TakeEpisodes();
    ASSERT_EQ(eps.size(), 1u) << "trial " << trial;
    const JoinedEpisode& e = eps[0];
    ASSERT_EQ(e.length(), 8u);
    EXPECT_EQ(e.num_segments, 3u);
    EXPECT_TRUE(e.truncated);
    EXPECT_FALSE(e.terminal);
    EXPECT_FLOAT_EQ(e.bootstrap_value, 0.25f);
    ASSERT_EQ(e.observations.size(), 8 * kFrame);
    for (int t = 0; t < 8; ++t) {
      EXPECT_EQ(e.actions[t], t);
      EXPECT_EQ(e.raw_rewards[t], float(t));
      EXPECT_EQ(e.observations[t * kFrame], t);
    }
    EXPECT_EQ(c.Get(kReceived), 3u);
    EXPECT_EQ(Dropped(c), 0u);
  }
}

TEST(Joiner, MissingRewardDropsSegmentAndEpisodeAfterDeadline) {
  Counters c;
  JoinerOptions o;
  o.join_deadline = std::chrono::seconds(5);
  Joiner j(o, &c);
  const std::vector<uint32_t> lengths = {2, 2, 2};
  auto t0 = Clock::now();
  for (uint32_t i = 0; i < 3; ++i) {
    Segment s = MakeSegment(0, 0, 1, i, 1, i, lengths);
    if (i != 1) j.AddReward(MakeReward(s), t0);
    j.AddSegment(std::move(s), t0);
  }
  j.Expire(t0 + std::chrono::seconds(4));
  EXPECT_EQ(Dropped(c), 0u);
  EXPECT_EQ(j.PendingSegments(), 3u);
  j.Expire(t0 + std::chrono::seconds(6));
  EXPECT_TRUE(j.TakeEpisodes().empty());
  EXPECT_EQ(c.Get(DroppedCounter("no_reward")), 1u);
  EXPECT_EQ(c.Get(DroppedCounter("episode_gap")), 2u);
  EXPECT_EQ(j.PendingSegments(), 0u);
  ExpectBalanced(c, j);
  // The reward arriving late is ignored, not joined.
  j.AddReward(MakeReward(MakeSegment(0, 0, 1, 1, 1, 1, lengths)), t0 + std::chrono::seconds(7));
  EXPECT_EQ(c.Get("ignored.late_reward"), 1u);
  ExpectBalanced(c, j);
}

TEST(Joiner, LaterSegmentsOfABrokenEpisodeAreDropped) {
  Counters c;
  JoinerOptions o;
  o.join_deadline = std::chrono::seconds(1);
  Joiner j(o, &c);
  const std::vector<uint32_t> lengths = {2, 2};
  auto t0 = Clock::now();
  j.AddSegment(MakeSegment(0, 0, 1, 0, 1, 0, lengths), t0);
  j.Expire(t0 + std::chrono::seconds(2));
  Segment late = MakeSegment(0, 0, 1, 1, 1, 1, lengths);
  j.AddReward(MakeReward(late), t0 + std::chrono::seconds(2));
  j.AddSegment(std::move(late), t0 + std::chrono::seconds(2));
  EXPECT_TRUE(j.TakeEpisodes().empty());
  EXPECT_EQ(c.Get(DroppedCounter("episode_gap")), 1u);
  EXPECT_EQ(c.Get(DroppedCounter("no_reward")), 1u);
  ExpectBalanced(c, j);
}

TEST(Joiner, DuplicatesAreIgnored) {
  Counters c;
  Joiner j({}, &c);
  const std::vector<uint32_t> lengths = {2, 2};
  auto t0 = Clock::now();
  Segment s0 = MakeSegment(0, 0, 1, 0, 1, 0, lengths);
  j.AddSegment(s0, t0);
  j.AddSegment(s0, t0);  // duplicate while pending
  j.AddReward(MakeReward(s0), t0);
  j.AddReward(MakeReward(s0), t0);  // duplicate after the join
  j.AddSegment(s0, t0);             // duplicate after the join
  Segment s1 = MakeSegment(0, 0, 1, 1, 1, 1, lengths);
  j.AddReward(MakeReward(s1), t0);
  j.AddReward(MakeReward(s1), t0);  // duplicate while pending (two reward servers)
  j.AddSegment(s1, t0);
  auto eps = j.TakeEpisodes();
  ASSERT_EQ(eps.size(), 1u);
  EXPECT_EQ(eps[0].length(), 4u);
  EXPECT_EQ(c.Get(kReceived), 2u);
  EXPECT_EQ(c.Get("ignored.duplicate_segment"), 2u);
  EXPECT_EQ(c.Get("ignored.duplicate_reward"), 2u);
  EXPECT_EQ(Dropped(c), 0u);
}

TEST(Joiner, StaleVersionDroppedInAsyncMode) {
  Counters c;
  JoinerOptions o;
  o.max_policy_lag = 2;
  Joiner j(o, &c);
  j.SetPolicyVersion(10);
  auto t0 = Clock::now();
  const std::vector<uint32_t> one = {3};
  Segment ok = MakeSegment(0, 0, 1, 0, 1, 0, one, 8);
  Segment stale = MakeSegment(0, 0, 1, 1, 2, 0, one, 7);
  Segment ahead = MakeSegment(0, 0, 1, 2, 3, 0, one, 11);
  for (Segment* s : {&ok, &stale, &ahead}) {
    j.AddReward(MakeReward(*s), t0);
    j.AddSegment(*s, t0);
  }
  ExpectBalanced(c, j);
  auto eps = j.TakeEpisodes();
  ASSERT_EQ(eps.size(), 1u);
  EXPECT_EQ(eps[0].policy_version, 8u);
  EXPECT_EQ(c.Get(DroppedCounter("stale")), 1u);
  EXPECT_EQ(c.Get(DroppedCounter("version_ahead")), 1u);
  // The stale segment's reward was consumed: nothing waits for it.
  EXPECT_EQ(j.unjoined_rewards(), 0u);
}

TEST(Joiner, SyncModeDropsAnyOlderVersion) {
  Counters c;
  Joiner j({}, &c);  // max_policy_lag 0
  j.SetPolicyVersion(3);
  auto t0 = Clock::now();
  Segment s = MakeSegment(0, 0, 1, 0, 1, 0, {2}, 2);
  j.AddSegment(s, t0);
  EXPECT_EQ(c.Get(DroppedCounter("stale")), 1u);
  ExpectBalanced(c, j);
}

TEST(Joiner, ActorRestartDropsTheOldIncarnation) {
  Counters c;
  Joiner j({}, &c);
  auto t0 = Clock::now();
  const std::vector<uint32_t> lengths = {2, 2};
  Segment a = MakeSegment(4, 0, 111, 0, 1, 0, lengths);
  j.AddReward(MakeReward(a), t0);
  j.AddSegment(a, t0);                                         // joined, waits for segment 1
  j.AddSegment(MakeSegment(4, 1, 111, 0, 2, 0, lengths), t0);  // unjoined
  EXPECT_EQ(j.PendingSegments(), 2u);
  j.AddSegment(MakeSegment(4, 0, 222, 0, 1, 0, lengths), t0);  // new process
  EXPECT_EQ(c.Get(DroppedCounter("actor_restarted")), 2u);
  EXPECT_EQ(j.PendingSegments(), 1u);
  ExpectBalanced(c, j);
}

TEST(Joiner, EpisodeTimeoutWhenTheRestNeverComes) {
  Counters c;
  JoinerOptions o;
  o.episode_deadline = std::chrono::seconds(10);
  Joiner j(o, &c);
  auto t0 = Clock::now();
  Segment a = MakeSegment(0, 0, 1, 0, 1, 0, {2, 2});
  j.AddReward(MakeReward(a), t0);
  j.AddSegment(a, t0);
  j.Expire(t0 + std::chrono::seconds(9));
  EXPECT_EQ(j.PendingSegments(), 1u);
  j.Expire(t0 + std::chrono::seconds(11));
  EXPECT_EQ(c.Get(DroppedCounter("episode_timeout")), 1u);
  ExpectBalanced(c, j);
}

TEST(Joiner, InconsistentStepsAreBadEpisodes) {
  Counters c;
  Joiner j({}, &c);
  auto t0 = Clock::now();
  Segment a = MakeSegment(0, 0, 1, 0, 1, 0, {2, 2});
  Segment b = MakeSegment(0, 0, 1, 1, 1, 1, {2, 2});
  b.first_step = 3;  // a hole between the segments
  for (Segment* s : {&a, &b}) {
    j.AddReward(MakeReward(*s), t0);
    j.AddSegment(*s, t0);
  }
  EXPECT_TRUE(j.TakeEpisodes().empty());
  EXPECT_EQ(c.Get(DroppedCounter("bad_episode")), 2u);
  ExpectBalanced(c, j);
}

TEST(Joiner, RewardOfWrongLengthIsDropped) {
  Counters c;
  Joiner j({}, &c);
  auto t0 = Clock::now();
  Segment a = MakeSegment(0, 0, 1, 0, 1, 0, {3});
  SegmentReward r = MakeReward(a);
  r.scores.pop_back();
  j.AddSegment(a, t0);
  j.AddReward(r, t0);
  EXPECT_EQ(c.Get(DroppedCounter("bad_size")), 1u);
  ExpectBalanced(c, j);
}

JoinedEpisode Episode(const std::string& task, uint64_t version, uint32_t segments = 2) {
  JoinedEpisode e;
  e.task_id = task;
  e.policy_version = version;
  e.num_segments = segments;
  e.actions = {0};
  return e;
}

TEST(IterationBatch, SyncKeepsTheFirstEpisodePerTask) {
  Counters c;
  IterationBatch b({"a", "b"}, /*async=*/false, &c);
  b.Offer(Episode("a", 1), 1, 0);
  b.Offer(Episode("a", 1), 1, 0);
  EXPECT_EQ(c.Get(DroppedCounter("surplus")), 2u);
  b.Offer(Episode("zz", 1), 1, 0);
  EXPECT_EQ(c.Get(DroppedCounter("unknown_task")), 2u);
  b.Offer(Episode("b", 0), 1, 0);
  EXPECT_EQ(c.Get(DroppedCounter("stale")), 2u);
  EXPECT_FALSE(b.Complete());
  b.Offer(Episode("b", 1, 3), 1, 0);
  EXPECT_TRUE(b.Complete());
  EXPECT_EQ(b.PendingSegments(), 5u);
  auto eps = b.TakeAndMarkUsed();
  ASSERT_EQ(eps.size(), 2u);
  EXPECT_EQ(eps[0].task_id, "a");
  EXPECT_EQ(eps[1].task_id, "b");
  EXPECT_EQ(c.Get(kUsed), 5u);
  EXPECT_TRUE(b.empty());
}

TEST(IterationBatch, SyncWithRoundsAheadTakesALaggingEpisodeUntilANewerOneComes) {
  Counters c;
  IterationBatch b({"a", "b"}, /*async=*/false, &c);
  b.Offer(Episode("a", 3), 4, 1);  // acted during the update of v4: lag 1
  ASSERT_NE(b.Held("a"), nullptr);
  EXPECT_EQ(b.Held("a")->policy_version, 3u);
  b.Offer(Episode("a", 4), 4, 1);  // the current version supersedes it
  EXPECT_EQ(c.Get(DroppedCounter("superseded")), 2u);
  EXPECT_EQ(b.Held("a")->policy_version, 4u);
  b.Offer(Episode("a", 4), 4, 1);  // same version: the first stays
  b.Offer(Episode("a", 3), 4, 1);
  EXPECT_EQ(c.Get(DroppedCounter("surplus")), 4u);
  b.Offer(Episode("b", 2), 4, 1);  // lag 2
  EXPECT_EQ(c.Get(DroppedCounter("stale")), 2u);
  EXPECT_EQ(b.Held("b"), nullptr);
}

TEST(IterationBatch, AsyncReplacesAndDropsStale) {
  Counters c;
  IterationBatch b({"a", "b"}, /*async=*/true, &c);
  b.Offer(Episode("a", 3), 4, 2);
  b.Offer(Episode("a", 4), 4, 2);
  EXPECT_EQ(c.Get(DroppedCounter("superseded")), 2u);
  b.Offer(Episode("b", 2), 4, 2);
  EXPECT_TRUE(b.Complete());
  b.DropStale(5, 2);
  EXPECT_EQ(c.Get(DroppedCounter("stale")), 2u);
  EXPECT_EQ(b.size(), 1u);
}

}  // namespace
}  // namespace lift::learner
