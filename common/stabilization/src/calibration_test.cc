// The calibration procedure and the reward/success agreement counts.
#include "lift/reward/calibration.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace lift::reward {
namespace {

TEST(Agreement, CountsRecallPrecisionAndF1) {
  Agreement a;
  a.Add(true, true);
  a.Add(true, true);
  a.Add(true, false);
  a.Add(false, true);
  a.Add(false, false);
  EXPECT_EQ(a.episodes(), 5);
  EXPECT_EQ(a.successes(), 3);
  EXPECT_EQ(a.rewarded(), 3);
  EXPECT_DOUBLE_EQ(a.recall(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(a.precision(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(a.f1(), 2.0 / 3.0);
  Agreement empty;
  EXPECT_TRUE(std::isnan(empty.recall()));
  EXPECT_TRUE(std::isnan(empty.precision()));
  EXPECT_EQ(empty.f1(), 0.0);
  empty.Merge(a);
  EXPECT_EQ(empty.rewarded_successes, 2);
}

TEST(Calibration, MaxTrailingMeanUsesTheShorterWindowAtTheStart) {
  EXPECT_DOUBLE_EQ(MaxTrailingMean({1, 0, 0, 0}, 2), 1.0);  // step 0 alone
  EXPECT_DOUBLE_EQ(MaxTrailingMean({0, 0, 4, 4, 0}, 2), 4.0);
  EXPECT_DOUBLE_EQ(MaxTrailingMean({0, 0, 4, 4, 0}, 4), 2.0);
  EXPECT_TRUE(std::isinf(MaxTrailingMean({}, 3)));
  // Where it peaks: the first step that reaches the maximum.
  EXPECT_EQ(PeakTrailingMean({0, 0, 4, 4, 0}, 2).index, 3);
  EXPECT_EQ(PeakTrailingMean({1, 0, 0, 0}, 2).index, 0);
  EXPECT_EQ(PeakTrailingMean({0, 3, 0, 3}, 1).index, 1);
  EXPECT_EQ(PeakTrailingMean({}, 3).index, -1);
}

TEST(Calibration, EarningRewardMatchesTheTrailingMeanAboveTheOffset) {
  StabilizationOptions o;
  o.a = 0.5;
  o.window = 3;
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.f, 2.f);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<float> raw(40);
    for (float& r : raw) r = noise(rng);
    o.b = noise(rng);
    EXPECT_EQ(EarnsReward(StabilizeEpisode(raw, o)), MaxTrailingMean(raw, o.window) > o.b) << trial;
  }
}

// Episodes whose success shows as a short burst of high scores late in the
// episode: a long window dilutes the burst below the failures' noise, a
// short one separates them.
std::vector<ScoredEpisode> BurstEpisodes(int per_task, uint64_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 1.f);
  std::vector<ScoredEpisode> out;
  for (int task = 0; task < 8; ++task) {
    for (int i = 0; i < per_task; ++i) {
      ScoredEpisode e;
      e.task = task;
      e.success = i % 3 == 0;
      e.raw.assign(150, 0.f);
      for (float& r : e.raw) r = -3.f + noise(rng);
      if (e.success) {
        for (int t = 140; t < 147; ++t) e.raw[t] = 8.f + noise(rng);
      }
      out.push_back(e);
    }
  }
  return out;
}

TEST(Calibration, ChoosesAShortWindowWhenSuccessIsABurst) {
  const auto episodes = BurstEpisodes(30, 1);
  CalibrationOptions o;
  const CalibrationResult r = CalibrateStabilization(episodes, o);
  EXPECT_LE(r.options.window, 8);
  EXPECT_TRUE(r.options.enabled);
  EXPECT_EQ(r.chosen.tasks_meeting_targets, 8);
  for (const Agreement& a : r.per_task) {
    EXPECT_GE(a.recall(), 0.8);
    EXPECT_GE(a.precision(), 0.7);
  }
  EXPECT_EQ(r.all.episodes(), int(episodes.size()));
  EXPECT_EQ(r.best_per_window.size(), o.windows.size());
  // The long window is worse at its best.
  for (const auto& c : r.best_per_window) {
    if (c.window == 50) {
      EXPECT_LT(c.mean_f1, r.chosen.mean_f1);
    }
  }
  // a scales the median rewarded success to the target return.
  std::vector<double> returns;
  for (const auto& e : episodes) {
    if (!e.success) continue;
    double ret = 0;
    for (float x : StabilizeEpisode(e.raw, r.options)) ret += x;
    if (ret > 0) returns.push_back(ret);
  }
  std::sort(returns.begin(), returns.end());
  ASSERT_FALSE(returns.empty());
  const double median = returns.size() % 2 ? returns[returns.size() / 2]
                                           : 0.5 * (returns[returns.size() / 2 - 1] + returns[returns.size() / 2]);
  EXPECT_NEAR(median, o.target_return, 1e-4);
  // Applying the chosen values reproduces the reported agreement.
  const auto again = MeasureAgreement(episodes, r.options, 8);
  for (int t = 0; t < 8; ++t) {
    EXPECT_EQ(again[size_t(t)].rewarded_successes, r.per_task[size_t(t)].rewarded_successes);
  }
}

TEST(Calibration, ReportsHonestlyWhenNothingSeparates) {
  // Scores carry no information about success: the best offset cannot meet
  // the targets on every task.
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.f, 1.f);
  std::vector<ScoredEpisode> episodes;
  for (int i = 0; i < 160; ++i) {
    ScoredEpisode e;
    e.task = i % 8;
    e.success = (i / 8) % 2 == 0;
    e.raw.assign(60, 0.f);
    for (float& r : e.raw) r = noise(rng);
    episodes.push_back(e);
  }
  const CalibrationResult r = CalibrateStabilization(episodes, {});
  EXPECT_LT(r.chosen.tasks_meeting_targets, 8);
}

TEST(Calibration, RefusesWhatItCannotCalibrate) {
  CalibrationOptions o;
  EXPECT_THROW(CalibrateStabilization({}, o), std::invalid_argument);
  ScoredEpisode failure;
  failure.raw = {1, 2, 3};
  EXPECT_THROW(CalibrateStabilization({failure}, o), std::invalid_argument);  // no success
  ScoredEpisode wrong = failure;
  wrong.success = true;
  wrong.task = 8;
  EXPECT_THROW(CalibrateStabilization({wrong}, o), std::invalid_argument);
  o.windows = {0};
  ScoredEpisode ok = failure;
  ok.success = true;
  EXPECT_THROW(CalibrateStabilization({ok, failure}, o), std::invalid_argument);
}

}  // namespace
}  // namespace lift::reward
