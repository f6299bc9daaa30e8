#include "lift/apt/pbe.h"

#include <cmath>

#include <gtest/gtest.h>

namespace lift::apt {
namespace {

torch::Tensor Col(std::vector<float> v) { return torch::tensor(v).reshape({static_cast<int64_t>(v.size()), 1}); }

TEST(ParticleEntropyTest, HandCheckedKnnWithoutNormalization) {
  // 1-D particles 0, 1, 3, 6; k = 2 includes the point itself (distance 0).
  ParticleEntropy pbe({/*k=*/2, /*clip=*/0.0, /*normalize=*/false});
  auto p = Col({0, 1, 3, 6});
  auto r = pbe.Reward(p, p);
  ASSERT_EQ(r.size(0), 4);
  EXPECT_NEAR(r[0].item<float>(), std::log(1.5), 1e-6);  // {0, 1}
  EXPECT_NEAR(r[1].item<float>(), std::log(1.5), 1e-6);  // {0, 1}
  EXPECT_NEAR(r[2].item<float>(), std::log(2.0), 1e-6);  // {0, 2}
  EXPECT_NEAR(r[3].item<float>(), std::log(2.5), 1e-6);  // {0, 3}
  EXPECT_NEAR(pbe.last_mean_distance(), 7.0 / 8.0, 1e-9);
}

TEST(ParticleEntropyTest, HandCheckedKnnIn2D) {
  ParticleEntropy pbe({2, 0.0, false});
  auto p = torch::tensor({0.f, 0.f, 3.f, 4.f, 0.f, 1.f}).reshape({3, 2});
  auto r = pbe.Reward(p, p);
  EXPECT_NEAR(r[0].item<float>(), std::log(1 + 0.5), 1e-6);                  // {0, 1}
  EXPECT_NEAR(r[1].item<float>(), std::log(1 + std::sqrt(18.0) / 2), 1e-5);  // {0, |(3,3)|}
  EXPECT_NEAR(r[2].item<float>(), std::log(1 + 0.5), 1e-6);                  // {0, 1}
}

TEST(ParticleEntropyTest, NormalizesByRunningMeanAndClips) {
  const double clip = 1e-4;
  ParticleEntropy pbe({2, clip, true});
  auto p = Col({0, 1, 3, 6});
  auto r = pbe.Reward(p, p);
  // url_benchmark RMS: count starts at 1e-4, so the first batch's mean is
  // 0.875 * 8 / (8 + 1e-4).
  const double m = 0.875 * 8 / (8 + 1e-4);
  auto expect = [&](double a, double b) {
    return std::log(1 + (std::max(a / m - clip, 0.0) + std::max(b / m - clip, 0.0)) / 2);
  };
  EXPECT_NEAR(r[0].item<float>(), expect(0, 1), 1e-6);
  EXPECT_NEAR(r[2].item<float>(), expect(0, 2), 1e-6);
  EXPECT_NEAR(r[3].item<float>(), expect(0, 3), 1e-6);
  EXPECT_NEAR(pbe.rms().mean(), m, 1e-9);
}

TEST(ParticleEntropyTest, SourceScoredAgainstLargerParticleSet) {
  // The source point 10 has neighbours 10 (itself) and 7 among the particles.
  ParticleEntropy pbe({2, 0.0, false});
  auto r = pbe.Reward(Col({10}), Col({10, 0, 7, 1}));
  EXPECT_NEAR(r[0].item<float>(), std::log(1 + 1.5), 1e-6);
}

TEST(ParticleEntropyTest, KLargerThanParticlesUsesAll) {
  ParticleEntropy pbe({12, 0.0, false});
  auto p = Col({0, 2});
  auto r = pbe.Reward(p, p);
  EXPECT_NEAR(r[0].item<float>(), std::log(2.0), 1e-6);  // mean{0, 2}
}

TEST(RunningMeanStdTest, MatchesPbeFormula) {
  RunningMeanStd rms;
  rms.Update(torch::tensor({1.0, 3.0}));
  const double n0 = 1e-4, m1 = 2.0 * 2 / (n0 + 2);
  const double v1 = (1.0 * n0 + 2.0 * 2 + 4.0 * n0 * 2 / (n0 + 2)) / (n0 + 2);
  EXPECT_NEAR(rms.mean(), m1, 1e-12);
  EXPECT_NEAR(rms.var(), v1, 1e-12);
  rms.Update(torch::tensor({5.0}));
  const double n1 = n0 + 2, d = 5.0 - m1;
  EXPECT_NEAR(rms.mean(), m1 + d * 1 / (n1 + 1), 1e-12);
  EXPECT_NEAR(rms.count(), n1 + 1, 1e-12);
}

TEST(ParticleEntropyTest, RejectsBadOptions) {
  EXPECT_THROW(ParticleEntropy({0, 0.0, false}), std::invalid_argument);
  EXPECT_THROW(ParticleEntropy({1, -1.0, false}), std::invalid_argument);
}

}  // namespace
}  // namespace lift::apt
