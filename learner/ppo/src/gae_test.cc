#include <gtest/gtest.h>

#include "lift/ppo/episode.h"

namespace lift::ppo {
namespace {

// gamma 0.9, lambda 0.8 (gamma*lambda = 0.72); rewards [1, 0, 2], values
// [0.5, 0.2, 1.0]. Hand-computed:
//   terminal:  d2 = 2 - 1 = 1;  d1 = 0 + 0.9*1.0 - 0.2 = 0.7;  d0 = 1 + 0.9*0.2 - 0.5 = 0.68
//              A2 = 1, A1 = 0.7 + 0.72*1 = 1.42, A0 = 0.68 + 0.72*1.42 = 1.7024
//   truncated, V(s_3) = 3:  d2 = 2 + 0.9*3 - 1 = 3.7
//              A2 = 3.7, A1 = 0.7 + 0.72*3.7 = 3.364, A0 = 0.68 + 0.72*3.364 = 3.10208
const std::vector<float> kRewards = {1, 0, 2};
const std::vector<float> kValues = {0.5f, 0.2f, 1.0f};

void ExpectNear(const std::vector<float>& got, const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-5) << "step " << i;
}

Episode Make(const std::vector<float>& rewards, const std::vector<float>& values, bool terminal, bool truncated,
             float bootstrap) {
  Episode e;
  e.rewards = rewards;
  e.values = values;
  e.actions.assign(rewards.size(), 0);
  e.terminal = terminal;
  e.truncated = truncated;
  e.bootstrap_value = bootstrap;
  return e;
}

TEST(Gae, TerminalBootstrapsZero) {
  std::vector<float> adv, ret;
  ComputeGae(Make(kRewards, kValues, true, false, 99.f), 0.9, 0.8, &adv, &ret);
  ExpectNear(adv, {1.7024, 1.42, 1.0});
  ExpectNear(ret, {2.2024, 1.62, 2.0});
}

TEST(Gae, TruncationBootstrapsWithTheValue) {
  std::vector<float> adv, ret;
  ComputeGae(Make(kRewards, kValues, false, true, 3.f), 0.9, 0.8, &adv, &ret);
  ExpectNear(adv, {3.10208, 3.364, 3.7});
  ExpectNear(ret, {3.60208, 3.564, 4.7});
}

TEST(Gae, LambdaOneIsDiscountedReturnMinusValue) {
  std::vector<float> adv, ret;
  ComputeGae(Make(kRewards, kValues, true, false, 0.f), 0.9, 1.0, &adv, &ret);
  // G0 = 1 + 0.9*0 + 0.81*2 = 2.62; G1 = 1.8; G2 = 2.
  ExpectNear(ret, {2.62, 1.8, 2.0});
  ExpectNear(adv, {2.12, 1.6, 1.0});
}

TEST(Gae, TwoEpisodesBackToBackDoNotLeak) {
  // Episode A ends (terminal) with rewards 0; episode B right after pays 10
  // per step. A's advantages must be exactly those of A alone:
  //   values [1, 1]: d1 = 0 - 1 = -1, d0 = 0 + 0.9*1 - 1 = -0.1; A1 = -1, A0 = -0.1 + 0.72*(-1) = -0.82.
  // (Concatenated GAE without a boundary, as the reference, would give
  //  A1 = 0 + 0.9*V(B_0) - 1 + 0.72*A(B_0) > 0.)
  std::vector<Episode> batch = {Make({0, 0}, {1, 1}, true, false, 0.f), Make({10, 10}, {2, 2}, false, true, 5.f)};
  auto gae = ComputeBatchGae(batch, nullptr, 0.9, 0.8, /*normalize=*/false);
  ExpectNear(gae.advantages[0], {-0.82, -1.0});
  // B: d1 = 10 + 0.9*5 - 2 = 12.5; d0 = 10 + 0.9*2 - 2 = 9.8; A0 = 9.8 + 0.72*12.5 = 18.8.
  ExpectNear(gae.advantages[1], {18.8, 12.5});
  // Swapping the order changes nothing either way.
  auto swapped = ComputeBatchGae({batch[1], batch[0]}, nullptr, 0.9, 0.8, false);
  ExpectNear(swapped.advantages[1], {-0.82, -1.0});
  ExpectNear(swapped.advantages[0], {18.8, 12.5});
}

TEST(Gae, BatchNormalisationIsOverAllSteps) {
  std::vector<Episode> batch = {Make({0, 0}, {1, 1}, true, false, 0.f), Make({10, 10}, {2, 2}, false, true, 5.f)};
  auto gae = ComputeBatchGae(batch, nullptr, 0.9, 0.8, /*normalize=*/true);
  double sum = 0, sq = 0;
  for (auto& a : gae.advantages) {
    for (float x : a) {
      sum += x;
      sq += double(x) * x;
    }
  }
  EXPECT_NEAR(sum / 4, 0.0, 1e-6);
  EXPECT_NEAR(sq / 4, 1.0, 1e-5);
  EXPECT_NEAR(gae.mean, (-0.82 - 1.0 + 18.8 + 12.5) / 4, 1e-5);
  // The returns are never normalised.
  EXPECT_NEAR(gae.returns[1][1], 14.5, 1e-5);
}

TEST(Gae, NoRewardAnywhereGivesZeroNormalisedAdvantages) {
  // Values that differ (a value head's errors) but no reward at all: nothing
  // to learn, so no policy-gradient direction after normalisation.
  std::vector<Episode> batch = {Make({0, 0}, {0.3f, -0.2f}, true, false, 0.f),
                                Make({0, 0, 0}, {0.1f, 0.5f, -0.4f}, false, true, 0.7f)};
  auto gae = ComputeBatchGae(batch, nullptr, 0.9, 0.8, /*normalize=*/true);
  EXPECT_TRUE(gae.no_reward);
  for (auto& a : gae.advantages) {
    for (float x : a) EXPECT_EQ(x, 0.0f);
  }
  // Unnormalised, the raw GAE is kept (for diagnostics), and one non-zero
  // reward anywhere restores normal standardisation.
  auto raw = ComputeBatchGae(batch, nullptr, 0.9, 0.8, /*normalize=*/false);
  EXPECT_NE(raw.advantages[0][0], 0.0f);
  batch[1].rewards[2] = 0.01f;
  auto some = ComputeBatchGae(batch, nullptr, 0.9, 0.8, /*normalize=*/true);
  EXPECT_FALSE(some.no_reward);
  EXPECT_NE(some.advantages[0][0], 0.0f);
}

TEST(Gae, ValidateEpisodeCatchesInconsistencies) {
  Episode e = Make({1, 2}, {0, 0}, true, false, 0.f);
  e.instruction = {1.f, 0.f};
  e.height = e.width = 2;
  e.observations.assign(2 * 2 * 2 * 3, 0);
  e.behaviour_log_probs = {-1.f, -1.f};
  EXPECT_TRUE(ValidateEpisode(e, 2, 2, 2).ok());
  EXPECT_FALSE(ValidateEpisode(e, 3, 2, 2).ok());
  Episode both = e;
  both.truncated = true;
  EXPECT_FALSE(ValidateEpisode(both, 2, 2, 2).ok());
  Episode short_obs = e;
  short_obs.observations.pop_back();
  EXPECT_FALSE(ValidateEpisode(short_obs, 2, 2, 2).ok());
  Episode nan = e;
  nan.rewards[1] = std::nanf("");
  EXPECT_FALSE(ValidateEpisode(nan, 2, 2, 2).ok());
  Episode bad_action = e;
  bad_action.actions[0] = 270;
  EXPECT_FALSE(ValidateEpisode(bad_action, 2, 2, 2).ok());
}

}  // namespace
}  // namespace lift::ppo
