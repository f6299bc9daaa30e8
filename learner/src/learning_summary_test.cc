#include "lift/learner/learning_summary.h"

#include <gtest/gtest.h>

namespace lift::learner {
namespace {

TEST(LearningSummary, ComparesTheFirstAndLastQuarterUpToTenIterations) {
  LearningSummary s(1);
  EXPECT_EQ(s.ToString(), "learning: no iterations");
  for (int i = 0; i < 60; ++i) s.Add({-4.0 + 0.01 * i, 0.001 * i, i < 10 ? 0.0 : (i >= 50 ? 0.5 : 0.2)});
  EXPECT_EQ(s.Window(), 10u);
  EXPECT_NEAR(s.First().raw_reward, -4.0 + 0.01 * 4.5, 1e-9);
  EXPECT_NEAR(s.Last().raw_reward, -4.0 + 0.01 * 54.5, 1e-9);
  EXPECT_NEAR(s.First().stabilized_return, 0.0045, 1e-12);
  EXPECT_DOUBLE_EQ(s.First().success, 0.0);
  EXPECT_DOUBLE_EQ(s.Last().success, 0.5);
  const std::string line = s.ToString();
  EXPECT_NE(line.find("iterations 1-10 vs 51-60"), std::string::npos) << line;
  EXPECT_NE(line.find("success (train) 0.000 -> 0.500"), std::string::npos) << line;
}

TEST(LearningSummary, RewardRecallAndPrecisionSumTheWindowsCounts) {
  LearningSummary s(1);
  // First window: 1 of 4 successes rewarded, 1 of 2 rewarded episodes a
  // success; last window: 3 of 4 and 3 of 3.
  IterationOutcome early{0, 0, 0.1, 1, 2, 1};
  IterationOutcome early2{0, 0, 0.1, 0, 2, 1};
  IterationOutcome late{0, 0, 0.4, 2, 2, 2};
  IterationOutcome late2{0, 0, 0.4, 1, 2, 1};
  s.Add(early);
  s.Add(early2);
  for (int i = 0; i < 4; ++i) s.Add({});
  s.Add(late);
  s.Add(late2);
  EXPECT_EQ(s.Window(), 2u);
  EXPECT_EQ(s.First().successes, 4);
  EXPECT_EQ(s.Last().rewarded_successes, 3);
  const std::string line = s.ToString();
  EXPECT_NE(line.find("reward recall 0.25 -> 0.75 precision 0.50 -> 1.00"), std::string::npos) << line;
  LearningSummary none(1);
  none.Add({});
  EXPECT_NE(none.ToString().find("reward recall n/a -> n/a precision n/a -> n/a"), std::string::npos)
      << none.ToString();
}

TEST(LearningSummary, ShortAndResumedRuns) {
  LearningSummary s(31);  // resumed after iteration 30
  s.Add({1, 2, 0.25});
  EXPECT_EQ(s.Window(), 1u);
  EXPECT_NE(s.ToString().find("iterations 31-31 vs 31-31"), std::string::npos) << s.ToString();
  for (int i = 0; i < 7; ++i) s.Add({1, 2, 0.75});
  EXPECT_EQ(s.Window(), 2u);  // a quarter of 8
  EXPECT_DOUBLE_EQ(s.First().success, 0.5);
  EXPECT_DOUBLE_EQ(s.Last().success, 0.75);
  EXPECT_NE(s.ToString().find("iterations 31-32 vs 37-38"), std::string::npos) << s.ToString();
}

}  // namespace
}  // namespace lift::learner
