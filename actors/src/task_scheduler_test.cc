#include "lift/actors/task_scheduler.h"

#include <set>
#include <stdexcept>

#include <gtest/gtest.h>

namespace lift::actors {
namespace {

TEST(Tasks, ActorSharesPartitionTheStartStates) {
  for (uint32_t n : {1u, 2u, 3u, 7u}) {
    std::multiset<size_t> all;
    for (uint32_t i = 0; i < n; ++i) {
      auto share = ActorShare(40, i, n);
      for (size_t j : share) {
        EXPECT_EQ(j % n, i);
        all.insert(j);
      }
      EXPECT_GE(share.size(), 40 / n);
      EXPECT_LE(share.size(), 40 / n + 1);
    }
    ASSERT_EQ(all.size(), 40u);
    for (size_t j = 0; j < 40; ++j) EXPECT_EQ(all.count(j), 1u);
  }
  EXPECT_THROW(ActorShare(40, 2, 2), std::invalid_argument);
}

TEST(Tasks, SyncSchedulerHandsEachTaskOncePerRound) {
  TaskScheduler s(3, true);
  for (int round = 0; round < 3; ++round) {
    std::vector<size_t> got;
    while (auto t = s.Next()) got.push_back(*t);
    EXPECT_EQ(got, (std::vector<size_t>{0, 1, 2}));
    EXPECT_TRUE(s.RoundHandedOut());
    EXPECT_FALSE(s.Next().has_value());
    s.NewRound();
    EXPECT_FALSE(s.RoundHandedOut());
  }
}

TEST(Tasks, RoundsAheadAreCreditsTheLearnersVersionsReplenish) {
  TaskScheduler s(3, true, /*rounds_ahead=*/1);
  std::vector<size_t> got;
  while (auto t = s.Next()) got.push_back(*t);
  EXPECT_EQ(got, (std::vector<size_t>{0, 1, 2, 0, 1, 2}));  // the round and one ahead
  EXPECT_TRUE(s.RoundHandedOut());
  s.Grant();  // a new version: one more episode per task
  got.clear();
  while (auto t = s.Next()) got.push_back(*t);
  EXPECT_EQ(got, (std::vector<size_t>{0, 1, 2}));
  EXPECT_EQ(*(s.Grant(), s.Next()), 0u);  // a version while task 0 runs
  s.Grant(5);                             // never more than 1 + rounds_ahead
  got.clear();
  while (auto t = s.Next()) got.push_back(*t);
  EXPECT_EQ(got, (std::vector<size_t>{1, 2, 0, 1, 2, 0}));
  s.NewRound();
  EXPECT_EQ(*s.Next(), 0u);
}

TEST(Tasks, AsyncSchedulerIsRoundRobin) {
  TaskScheduler s(3, false);
  std::vector<size_t> got;
  for (int i = 0; i < 7; ++i) got.push_back(*s.Next());
  EXPECT_EQ(got, (std::vector<size_t>{0, 1, 2, 0, 1, 2, 0}));
  EXPECT_FALSE(s.RoundHandedOut());
  TaskScheduler empty(0, false);
  EXPECT_FALSE(empty.Next().has_value());
}

TEST(Tasks, ALostEpisodesTaskIsHandedOutAgainFirst) {
  TaskScheduler s(2, true);
  EXPECT_EQ(*s.Next(), 0u);
  EXPECT_EQ(*s.Next(), 1u);
  EXPECT_TRUE(s.RoundHandedOut());
  s.Retry(1);  // its episode was lost: the round is not done
  EXPECT_FALSE(s.RoundHandedOut());
  EXPECT_EQ(*s.Next(), 1u);
  EXPECT_FALSE(s.Next().has_value());
  s.Retry(0);
  s.NewRound();  // a new round forgets retries (the task is in it anyway)
  EXPECT_EQ(*s.Next(), 0u);
  EXPECT_EQ(*s.Next(), 1u);
  EXPECT_FALSE(s.Next().has_value());
}

}  // namespace
}  // namespace lift::actors
