#include "lift/apt/intrinsic_reward.h"

#include <cmath>

#include <gtest/gtest.h>

#include "run_config.pb.h"

namespace lift::apt {
namespace {

// The fields of lift::ppo::Episode that Relabel uses.
struct FakeEpisode {
  std::string task_id = "t";
  int height = 1, width = 1;
  std::vector<uint8_t> observations;
  std::vector<uint16_t> actions;
  std::vector<float> raw_rewards;
  std::vector<float> rewards;
};

// 1-D representation: the red value of pixel (0, 0).
class RedPixel : public Representation {
 public:
  std::string name() const override { return "red"; }
  int64_t dim() const override { return 1; }
  torch::Tensor Encode(const torch::Tensor& f) override {
    return f.index({torch::indexing::Slice(), 0, 0, 0}).to(torch::kFloat32).unsqueeze(1);
  }
};

FakeEpisode Episode(const std::vector<uint8_t>& reds) {
  FakeEpisode e;
  for (uint8_t r : reds) e.observations.insert(e.observations.end(), {r, 0, 0});
  e.actions.assign(reds.size(), 0);
  e.raw_rewards.assign(reds.size(), 7.0f);
  e.rewards.assign(reds.size(), 7.0f);
  return e;
}

lift::config::AptConfig Plain(int k) {
  lift::config::AptConfig cfg;
  cfg.set_enabled(true);
  cfg.set_k(k);
  cfg.set_normalize(false);
  cfg.set_clip(0);
  cfg.set_scale(0.01);
  cfg.set_particles(64);
  cfg.set_buffer_size(100);
  return cfg;
}

TEST(IntrinsicRewardTest, RelabelsWithNextObservationKnn) {
  IntrinsicReward apt(std::make_unique<RedPixel>(), Plain(2));
  // Frames 0, 1, 3, 6: steps score the next frame: 1, 3, 6, and 6 again for
  // the last step. kNN (k=2 incl. self): 1 -> {0,2}, 3 -> {0,2}, 6 -> {0,0}.
  std::vector<FakeEpisode> eps{Episode({0, 1, 3, 6})};
  apt.Relabel(&eps);
  ASSERT_EQ(eps[0].rewards.size(), 4u);
  EXPECT_NEAR(eps[0].rewards[0], 0.01 * std::log(2.0), 1e-7);
  EXPECT_NEAR(eps[0].rewards[1], 0.01 * std::log(2.0), 1e-7);
  EXPECT_NEAR(eps[0].rewards[2], 0.0, 1e-7);
  EXPECT_NEAR(eps[0].rewards[3], 0.0, 1e-7);
  EXPECT_EQ(eps[0].raw_rewards, std::vector<float>(4, 7.0f));  // diagnostics kept
  EXPECT_EQ(apt.last_stats().steps, 4);
  EXPECT_EQ(apt.buffered(), 4);
}

TEST(IntrinsicRewardTest, ParticlesSpanEpisodesAndTheBuffer) {
  IntrinsicReward apt(std::make_unique<RedPixel>(), Plain(2));
  // Two one-step episodes: reps 10 and 13 see each other: {0, 3} each.
  std::vector<FakeEpisode> eps{Episode({10}), Episode({13})};
  apt.Relabel(&eps);
  EXPECT_NEAR(eps[0].rewards[0], 0.01 * std::log(1 + 1.5), 1e-7);
  EXPECT_NEAR(eps[1].rewards[0], 0.01 * std::log(1 + 1.5), 1e-7);
  // Next iteration: rep 12 alone; the buffer holds 10 and 13 -> {0, 1}.
  std::vector<FakeEpisode> next{Episode({12})};
  apt.Relabel(&next);
  EXPECT_NEAR(next[0].rewards[0], 0.01 * std::log(1 + 0.5), 1e-7);
  EXPECT_EQ(apt.buffered(), 3);
}

TEST(IntrinsicRewardTest, BufferIsBoundedFifo) {
  auto cfg = Plain(2);
  cfg.set_buffer_size(3);
  IntrinsicReward apt(std::make_unique<RedPixel>(), cfg);
  for (int i = 0; i < 4; ++i) {
    std::vector<FakeEpisode> eps{Episode({static_cast<uint8_t>(i * 50), static_cast<uint8_t>(i * 50)})};
    apt.Relabel(&eps);
  }
  EXPECT_EQ(apt.buffered(), 3);
  // Only the newest remain (150, 150, 100): 151 -> {0 (itself), 1}.
  std::vector<FakeEpisode> probe{Episode({151})};
  apt.Relabel(&probe);
  EXPECT_NEAR(probe[0].rewards[0], 0.01 * std::log(1 + 0.5), 1e-6);
}

TEST(IntrinsicRewardTest, RejectsFrameActionMismatch) {
  IntrinsicReward apt(std::make_unique<RedPixel>(), Plain(2));
  std::vector<FakeEpisode> eps{Episode({1, 2})};
  eps[0].actions.push_back(0);
  EXPECT_THROW(apt.Relabel(&eps), std::invalid_argument);
}

TEST(IntrinsicRewardTest, MakeReturnsNullWhenDisabledAndValidates) {
  lift::config::RunConfig cfg;
  EXPECT_EQ(MakeIntrinsicReward(cfg), nullptr);
  cfg.mutable_apt()->set_representation("pixels");
  EXPECT_THROW(ValidateAptConfig(cfg), ConfigError);
  cfg.mutable_apt()->set_representation("vae");
  cfg.mutable_apt()->set_k(50);
  cfg.mutable_apt()->set_particles(10);
  EXPECT_THROW(ValidateAptConfig(cfg), ConfigError);
  cfg.mutable_apt()->set_particles(100);
  cfg.mutable_apt()->set_enabled(true);
  cfg.mutable_apt()->set_vae_path("/nonexistent/vae.blob");
  EXPECT_THROW(MakeIntrinsicReward(cfg), std::runtime_error);
}

}  // namespace
}  // namespace lift::apt
