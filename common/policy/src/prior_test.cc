#include "lift/policy/prior.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>

#include "lift/policy/testing.h"
#include "lift/world/action.h"

namespace lift::policy {
namespace {

// Frames of one flat colour whose red level decides the action: a policy
// that looks at the frame can clone it, a constant one cannot.
PlayData SyntheticData(int episodes, int steps, uint64_t seed) {
  std::mt19937 rng(seed);
  PlayData d;
  d.height = d.width = 16;
  for (int e = 0; e < episodes; ++e) {
    std::vector<uint8_t> frames;
    std::vector<uint16_t> actions;
    for (int t = 0; t < steps; ++t) {
      const int bucket = int(rng() % 3);
      const uint8_t red = uint8_t(bucket * 100 + rng() % 40), green = uint8_t(rng() % 256);
      for (int p = 0; p < 16 * 16; ++p) {
        frames.push_back(red);
        frames.push_back(green);
        frames.push_back(uint8_t(rng() % 256));
      }
      lift::world::Action a;
      a.move = uint8_t(bucket + 1);
      a.functional = uint8_t(bucket == 2 ? 1 : 0);
      actions.push_back(lift::world::EncodeAction(a));
    }
    d.frames.push_back(std::move(frames));
    d.actions.push_back(std::move(actions));
  }
  return d;
}

TEST(Prior, BehaviourCloningReducesLossAndLeavesAdaptersAlone) {
  PolicyNet net(testing::TinyConfig());
  auto data = SyntheticData(4, 40, 1);
  lift::config::PriorConfig cfg;
  cfg.set_steps(120);
  cfg.set_batch(4);
  cfg.set_sequence(8);
  cfg.set_learning_rate(3e-3);
  auto before = net->TrainableNamed();
  std::vector<torch::Tensor> copies;
  for (auto& [n, t] : before) copies.push_back(t.clone());
  auto stats = TrainPrior(net, data, cfg, nullptr);
  EXPECT_EQ(stats.steps, 120);
  EXPECT_LT(stats.last_loss, 0.6 * stats.first_loss) << "first " << stats.first_loss << " last " << stats.last_loss;
  EXPECT_GT(stats.last_accuracy, 0.8);
  // Adapters and value head are untouched; the prior is frozen again.
  auto after = net->TrainableNamed();
  for (size_t i = 0; i < after.size(); ++i) EXPECT_TRUE(torch::equal(after[i].second, copies[i])) << after[i].first;
  for (auto& p : net->PriorParameters()) EXPECT_FALSE(p.requires_grad());
}

TEST(Prior, AnInterruptedCloningResumesWhereAnUnbrokenOneWouldBe) {
  auto data = SyntheticData(4, 40, 2);
  lift::config::PriorConfig cfg;
  cfg.set_steps(12);
  cfg.set_batch(4);
  cfg.set_sequence(8);
  cfg.set_learning_rate(3e-3);
  cfg.set_final_lr_fraction(0.1);
  cfg.set_checkpoint_every(5);
  cfg.set_time_budget_s(0);
  const std::string dir = ::testing::TempDir() + "/lift_prior_resume_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  PolicyNet unbroken(testing::TinyConfig());
  PolicyNet resumed(testing::TinyConfig());  // the same initialisation (init_seed)
  {
    auto a = unbroken->named_parameters();
    for (auto& p : resumed->named_parameters()) ASSERT_TRUE(torch::equal(p.value(), a[p.key()]));
  }
  TrainPrior(unbroken, data, cfg, nullptr);
  // The first call is stopped by its budget after one step (the state is
  // saved there); the second continues from it.
  auto stopped = cfg;
  stopped.set_time_budget_s(1e-9);
  const BcStats first = TrainPrior(resumed, data, stopped, nullptr, dir, "tag");
  EXPECT_TRUE(first.budget_stopped);
  const BcStats second = TrainPrior(resumed, data, cfg, nullptr, dir, "tag");
  EXPECT_EQ(second.resumed_at, first.steps);
  EXPECT_EQ(first.steps + second.steps, 12);
  auto a = unbroken->named_parameters();
  for (auto& p : resumed->named_parameters()) {
    EXPECT_TRUE(torch::allclose(p.value(), a[p.key()], 1e-5, 1e-6)) << p.key();
  }
  // Another tag (another recipe) never resumes that state.
  PolicyNet fresh(testing::TinyConfig());
  EXPECT_EQ(TrainPrior(fresh, data, cfg, nullptr, dir, "other").resumed_at, 0);
  std::filesystem::remove_all(dir);
}

TEST(Prior, MarginalActionEntropyIsPerHead) {
  // Moves 1..3 equally often, functional 1 a third of the time, the other
  // heads constant.
  auto data = SyntheticData(8, 300, 4);
  const auto h = MarginalActionEntropy(data);
  ASSERT_EQ(h.size(), 5u);
  EXPECT_NEAR(h[0], std::log(3.0), 0.02);
  EXPECT_NEAR(h[4], -(1.0 / 3) * std::log(1.0 / 3) - (2.0 / 3) * std::log(2.0 / 3), 0.02);
  EXPECT_DOUBLE_EQ(h[1], 0.0);
}

TEST(Prior, PlayDataIsDeterministicAndShaped) {
  lift::config::PriorConfig cfg;
  cfg.set_episodes(3);
  lift::world::WorldOptions w;
  w.height = w.width = 16;
  w.max_steps = 12;
  auto a = GeneratePlayData(cfg, w, 1);
  auto b = GeneratePlayData(cfg, w, 2);
  ASSERT_EQ(a.actions.size(), 3u);
  for (size_t e = 0; e < 3; ++e) {
    EXPECT_GT(a.actions[e].size(), 0u);
    EXPECT_LE(a.actions[e].size(), 12u);
    EXPECT_EQ(a.frames[e].size(), a.actions[e].size() * 16 * 16 * 3);
    EXPECT_EQ(a.actions[e], b.actions[e]);
    EXPECT_EQ(a.frames[e], b.frames[e]);
  }
  EXPECT_EQ(a.steps(), b.steps());
}

}  // namespace
}  // namespace lift::policy
