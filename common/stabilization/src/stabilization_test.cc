#include "lift/reward/stabilization.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

namespace lift::reward {
namespace {

StabilizationOptions Opts(double a, double b, int window, bool enabled = true) {
  StabilizationOptions o;
  o.a = a;
  o.b = b;
  o.window = window;
  o.enabled = enabled;
  return o;
}

void ExpectSeq(const std::vector<float>& got, const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i], want[i], 1e-6) << "step " << i;
  }
}

TEST(Stabilization, HandComputedWindowTwo) {
  // a = 1, b = 1, W = 2.
  // raw   : 2    4    0    6    6    1
  // mean  : 2    3    2    3    6    3.5
  // level : 1    2    1    2    5    2.5
  // best  : 1    2    2    2    5    5
  // paid  : 1    2    0    0    5    0   (2 == best is not strictly above)
  ExpectSeq(StabilizeEpisode({2, 4, 0, 6, 6, 1}, Opts(1, 1, 2)), {1, 2, 0, 0, 5, 0});
}

TEST(Stabilization, ScaleOffsetAndClip) {
  // a = 0.5, b = 10, W = 3.
  // raw   : 4     16    22    28    10
  // mean  : 4     10    14    22    20
  // level : 0     0     2     6     5
  // paid  : 0     0     2     6     0    (step 0 paid d_0 = 0; 0 == 0 not a record)
  ExpectSeq(StabilizeEpisode({4, 16, 22, 28, 10}, Opts(0.5, 10, 3)), {0, 0, 2, 6, 0});
}

TEST(Stabilization, FirstStepIsPaidItsLevel) {
  // First step is paid d_0 even when it is the only step.
  ExpectSeq(StabilizeEpisode({5}, Opts(2, 1, 50)), {8});
  ExpectSeq(StabilizeEpisode({0.5}, Opts(2, 1, 50)), {0});
}

TEST(Stabilization, TrailingWindowShorterAtEpisodeStart) {
  // W = 50 but only 3 steps so far: the mean covers what exists.
  // raw 30, 0, 60 -> means 30, 15, 30 -> levels (a=1,b=0) 30, 15, 30
  // paid 30, 0, 0 (30 equals the record).
  ExpectSeq(StabilizeEpisode({30, 0, 60}, Opts(1, 0, 50)), {30, 0, 0});
}

TEST(Stabilization, WindowSlidesOut) {
  // W = 1: the mean is the raw score itself.
  ExpectSeq(StabilizeEpisode({1, 3, 2, 4, 4, 5}, Opts(1, 0, 1)), {1, 3, 0, 4, 0, 5});
}

TEST(Stabilization, ResetStartsANewEpisode) {
  EpisodeStabilizer s(Opts(1, 0, 2));
  EXPECT_FLOAT_EQ(s.Push(10), 10);
  EXPECT_FLOAT_EQ(s.Push(4), 0);  // mean 7 < 10
  EXPECT_EQ(s.steps(), 2);
  EXPECT_DOUBLE_EQ(s.best(), 10);
  s.Reset();
  EXPECT_EQ(s.steps(), 0);
  // The old record and the old window are gone.
  EXPECT_FLOAT_EQ(s.Push(3), 3);
  EXPECT_FLOAT_EQ(s.Push(5), 4);  // mean(3,5) = 4 > 3
}

TEST(Stabilization, IncrementalEqualsWholeEpisode) {
  std::vector<float> raw;
  for (int i = 0; i < 300; ++i) raw.push_back(static_cast<float>(10 + 8 * std::sin(i * 0.07) + i * 0.03));
  const auto opts = Opts(0.005, 12, 50);
  const auto whole = StabilizeEpisode(raw, opts);
  EpisodeStabilizer s(opts);
  for (size_t i = 0; i < raw.size(); ++i) EXPECT_FLOAT_EQ(s.Push(raw[i]), whole[i]) << i;
  // The return is the sum of record levels, and the records increase.
  double last = -1;
  for (float r : whole) {
    if (r > 0) {
      EXPECT_GT(r, last);
      last = r;
    }
  }
  EXPECT_GT(last, 0);
}

TEST(Stabilization, DisabledIsScaledRaw) {
  ExpectSeq(StabilizeEpisode({2, 4, 1, -3}, Opts(0.5, 100, 2, false)), {1, 2, 0.5, -1.5});
}

TEST(Stabilization, NonFiniteRawNeverLeaks) {
  EpisodeStabilizer s(Opts(1, 0, 3));
  EXPECT_FLOAT_EQ(s.Push(std::numeric_limits<float>::quiet_NaN()), 0);  // replaced by 0
  EXPECT_FLOAT_EQ(s.Push(6), 3);                                        // mean(0, 6)
  EXPECT_FLOAT_EQ(s.Push(std::numeric_limits<float>::infinity()), 0);   // replaced by mean 3
  EXPECT_EQ(s.non_finite(), 2);
  const float next = s.Push(9);  // mean(6, 3, 9) = 6 > 3
  EXPECT_FLOAT_EQ(next, 6);
}

TEST(Stabilization, RejectsBadOptions) {
  EXPECT_THROW(EpisodeStabilizer(Opts(1, 0, 0)), std::invalid_argument);
  EXPECT_THROW(EpisodeStabilizer(Opts(-1, 0, 5)), std::invalid_argument);
  EXPECT_THROW(EpisodeStabilizer(Opts(1, std::nan(""), 5)), std::invalid_argument);
  EXPECT_EQ(ValidateStabilization(Opts(1, 0, 5)), "");
}

}  // namespace
}  // namespace lift::reward

#include "lift/reward/stabilization_config.h"

namespace lift::reward {
namespace {

TEST(StabilizationConfig, DefaultsAndErrors) {
  config::StabilizationConfig c;
  ConfigSource source;
  const auto o = StabilizationFromConfig(c, source);
  EXPECT_TRUE(o.enabled);
  EXPECT_DOUBLE_EQ(o.a, 0.005);
  EXPECT_EQ(o.window, 50);
  c.set_window(0);
  try {
    StabilizationFromConfig(c, source);
    FAIL() << "window 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("reward.stabilization.window"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lift::reward
