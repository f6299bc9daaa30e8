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
