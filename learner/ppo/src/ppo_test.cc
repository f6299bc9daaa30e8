#include "lift/ppo/ppo.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "lift/policy/testing.h"
#include "lift/world/action.h"

namespace lift::ppo {
namespace {

lift::config::PolicyConfig Tiny() {
  lift::config::PolicyConfig c = lift::policy::testing::TinyConfig();
  c.set_adapter_factor(2);  // 16 adapter units: a 4-unit adapter can start all-dead
  return c;
}

// A PPO config for the tiny test batches: 20-step minibatches of 10-step
// segments, a learning rate and a KL stop the test chooses.
lift::config::PpoConfig SmallPpo(double learning_rate, double target_kl) {
  lift::config::PpoConfig cfg;
  cfg.set_learning_rate(learning_rate);
  cfg.set_minibatch(20);
  cfg.set_segment(10);
  cfg.set_target_kl(target_kl);
  return cfg;
}

std::vector<float> Instruction() {
  std::vector<float> v(8, 0.f);
  v[0] = 0.6f;
  v[3] = 0.8f;
  return v;
}

// Episodes acted by the current policy (sampled, as an actor would), reward
// `reward` on every step whose move head chose "forward" (LiFT-sized
// rewards: the value loss shares the adapters with the policy).
std::vector<Episode> Collect(lift::policy::PolicyNet net, int episodes, int steps, uint64_t seed,
                             float reward = 0.05f) {
  std::mt19937 rng(seed);
  const int k = episodes;
  lift::policy::ActingPolicy acting(net, k);
  auto tau = torch::tensor(Instruction()).unsqueeze(0).repeat({k, 1});
  std::vector<Episode> out(k);
  const size_t frame = 16 * 16 * 3;
  for (auto& e : out) {
    e.task_id = "t";
    e.instruction = Instruction();
    e.height = e.width = 16;
    e.observations.resize(size_t(steps) * frame);
    // Frames of a random colour plus noise: varied like real observations
    // (pure noise frames all look alike to a CNN).
    for (int t = 0; t < steps; ++t) {
      const uint8_t base[3] = {uint8_t(rng()), uint8_t(rng()), uint8_t(rng())};
      for (size_t i = 0; i < frame; ++i) {
        e.observations[t * frame + i] = uint8_t(std::min<unsigned>(255u, unsigned(base[i % 3]) + unsigned(rng() % 48)));
      }
    }
    e.truncated = true;
  }
  for (int t = 0; t < steps; ++t) {
    std::vector<const uint8_t*> ptrs;
    for (auto& e : out) ptrs.push_back(e.observations.data() + t * frame);
    auto step = acting.Act(ptrs, tau, std::vector<bool>(k, true), true, seed * 1000 + t);
    for (int i = 0; i < k; ++i) {
      auto a = lift::world::DecodeAction(step.actions[i]);
      out[i].actions.push_back(step.actions[i]);
      out[i].behaviour_log_probs.push_back(step.log_probs[i]);
      out[i].values.push_back(step.values[i]);
      const float r = a->move == lift::world::kMoveForward ? reward : 0.f;
      out[i].raw_rewards.push_back(r);
      out[i].rewards.push_back(r);
    }
  }
  for (auto& e : out) e.bootstrap_value = e.values.back();
  return out;
}

// Mean probability of move=forward over the steps of the episodes.
double ForwardProbability(lift::policy::PolicyNet net, const std::vector<Episode>& episodes) {
  torch::NoGradGuard no_grad;
  double total = 0;
  int64_t n = 0;
  for (const auto& e : episodes) {
    auto frames = torch::from_blob(const_cast<uint8_t*>(e.observations.data()), {e.length(), 16, 16, 3}, torch::kUInt8);
    auto out = net->Forward(net->EncodeFrames(frames).unsqueeze(0), torch::tensor(e.instruction).unsqueeze(0));
    total += torch::softmax(out.logits[0], -1).select(-1, lift::world::kMoveForward).sum().item<double>();
    n += e.length();
  }
  return total / double(n);
}

TEST(Ppo, RewardedActionBecomesMoreLikely) {
  lift::policy::PolicyNet net(Tiny());
  const lift::config::PpoConfig cfg = SmallPpo(3e-3, 1.0);
  PpoTrainer trainer(net, cfg);
  auto eval = Collect(net, 2, 30, 99);
  const double before = ForwardProbability(net, eval);
  for (int it = 0; it < 5; ++it) {
    auto stats = trainer.Update(Collect(net, 4, 30, it + 1));
    EXPECT_GT(stats.minibatches, 0);
  }
  const double after = ForwardProbability(net, eval);
  EXPECT_GT(after, before + 0.05) << "before " << before << " after " << after;
}

TEST(Ppo, FirstMinibatchRatioIsOneAndEarlyStopWorks) {
  // With the behaviour log-probs from ActingPolicy, the first minibatch's
  // approx-KL is float noise only if training sees exactly the actor's
  // memory, so a tiny target still lets it train.
  lift::policy::PolicyNet net(Tiny());
  lift::config::PpoConfig cfg;
  cfg.set_minibatch(10);
  cfg.set_segment(10);
  cfg.set_target_kl(1e-9);
  PpoTrainer trainer(net, cfg);
  auto episodes = Collect(net, 3, 25, 5);
  auto stats = trainer.Update(episodes);
  EXPECT_GE(stats.minibatches, 1);
  // A policy far from the one that acted stops before its first step.
  torch::manual_seed(3);
  {
    torch::NoGradGuard no_grad;
    for (auto& [name, t] : net->TrainableNamed()) {
      if (name.find("adapter_g") != std::string::npos) t.copy_(torch::randn(t.sizes()));
    }
  }
  cfg.set_target_kl(0.01);
  PpoTrainer far(net, cfg);
  auto far_stats = far.Update(episodes);
  EXPECT_EQ(far_stats.minibatches, 0);
  EXPECT_TRUE(far_stats.early_stopped);
  EXPECT_EQ(far_stats.samples, 0);
  EXPECT_GT(far_stats.kl_old, 0.01);
}

TEST(Ppo, FullRunStatsAreConsistent) {
  lift::policy::PolicyNet net(Tiny());
  lift::config::PpoConfig cfg;
  cfg.set_minibatch(20);
  cfg.set_segment(10);
  cfg.set_max_epochs(2);
  cfg.set_target_kl(10);
  PpoTrainer trainer(net, cfg);
  auto episodes = Collect(net, 2, 25, 6);  // 3 segments each (10, 10, 5)
  auto stats = trainer.Update(episodes);
  EXPECT_EQ(stats.steps, 50);
  EXPECT_EQ(stats.epochs, 2);
  EXPECT_EQ(stats.minibatches, 2 * 3);  // 6 segments, 2 per minibatch
  EXPECT_EQ(stats.samples, 100);
  EXPECT_FALSE(stats.early_stopped);
  EXPECT_GE(stats.kl_prior, 0.0);
  EXPECT_GT(stats.entropy, 0.0);
  EXPECT_GE(stats.clip_fraction, 0.0);
  EXPECT_LE(stats.clip_fraction, 1.0);
  EXPECT_GT(stats.seconds, stats.encode_seconds);
}

TEST(Ppo, KlCoefficientDecaysOncePerIteration) {
  lift::policy::PolicyNet net(Tiny());
  lift::config::PpoConfig cfg;  // paper defaults: 0.3, decay 0.999
  cfg.set_max_epochs(1);
  PpoTrainer trainer(net, cfg);
  EXPECT_DOUBLE_EQ(trainer.kl_coefficient(), 0.3);
  auto episodes = Collect(net, 1, 12, 7);
  double expected = 0.3;
  for (int it = 0; it < 3; ++it) {
    auto stats = trainer.Update(episodes);
    EXPECT_DOUBLE_EQ(stats.kl_coefficient, expected);
    expected *= 0.999;
    EXPECT_DOUBLE_EQ(trainer.kl_coefficient(), expected);
  }
  EXPECT_EQ(trainer.iteration(), 3);
}

TEST(Ppo, OnlyTrainableParametersChange) {
  lift::policy::PolicyNet net(Tiny());
  auto frozen_before = net->FrozenNamed();
  std::vector<torch::Tensor> copies;
  for (auto& [n, t] : frozen_before) copies.push_back(t.clone());
  auto trainable_before = net->TrainableNamed();
  std::vector<torch::Tensor> tcopies;
  for (auto& [n, t] : trainable_before) tcopies.push_back(t.clone());
  lift::config::PpoConfig cfg;
  cfg.set_learning_rate(1e-3);
  cfg.set_target_kl(10);
  PpoTrainer trainer(net, cfg);
  trainer.Update(Collect(net, 2, 20, 8));
  auto frozen_after = net->FrozenNamed();
  for (size_t i = 0; i < frozen_after.size(); ++i) {
    EXPECT_TRUE(torch::equal(frozen_after[i].second, copies[i])) << frozen_after[i].first;
  }
  int changed = 0;
  auto trainable_after = net->TrainableNamed();
  for (size_t i = 0; i < trainable_after.size(); ++i) {
    const bool diff = !torch::equal(trainable_after[i].second, tcopies[i]);
    changed += diff;
    if (!diff) ADD_FAILURE() << "unchanged: " << trainable_after[i].first;
  }
  EXPECT_EQ(changed, int(trainable_after.size()));
}

TEST(Ppo, AnUpdateThatBlowsUpIsRolledBack) {
  // Finite but huge rewards pass ValidateEpisode; their value gradients
  // square to infinity in Adam's second moment, after which every step is
  // zero (measured: parameters finite, the learner silently dead).
  lift::policy::PolicyNet net(Tiny());
  lift::config::PpoConfig cfg;
  cfg.set_learning_rate(1e-3);
  cfg.set_target_kl(10);
  PpoTrainer trainer(net, cfg);
  auto before = net->TrainableNamed();
  std::vector<torch::Tensor> copies;
  for (auto& [n, t] : before) copies.push_back(t.clone());
  auto poisoned = Collect(net, 2, 20, 8, /*reward=*/1e30f);
  for (auto& e : poisoned) ASSERT_TRUE(ValidateEpisode(e, 8, 16, 16).ok());
  const UpdateStats bad = trainer.Update(poisoned);
  EXPECT_TRUE(bad.rolled_back);
  EXPECT_GT(bad.minibatches, 0);
  auto after = net->TrainableNamed();
  for (size_t i = 0; i < after.size(); ++i) {
    EXPECT_TRUE(torch::equal(after[i].second, copies[i])) << after[i].first;
  }
  EXPECT_EQ(trainer.iteration(), 1);
  // The optimizer state came back too: the next, sane update trains
  // normally and leaves finite, changed parameters.
  const UpdateStats good = trainer.Update(Collect(net, 2, 20, 9));
  EXPECT_FALSE(good.rolled_back);
  auto trained = net->TrainableNamed();
  int changed = 0;
  for (size_t i = 0; i < trained.size(); ++i) {
    EXPECT_TRUE(torch::isfinite(trained[i].second).all().item<bool>()) << trained[i].first;
    changed += !torch::equal(trained[i].second, copies[i]);
  }
  EXPECT_GT(changed, 0);
}

TEST(Ppo, SaveLoadContinuesIdentically) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("ppo_test_" + std::to_string(getpid()))).string();
  const lift::config::PpoConfig cfg = SmallPpo(1e-3, 10);
  lift::policy::PolicyNet a(Tiny());
  PpoTrainer ta(a, cfg);
  ta.Update(Collect(a, 2, 20, 9));
  ta.Save(dir);
  lift::NamedTensors snapshot;
  for (auto& [n, t] : a->TrainableNamed()) snapshot.emplace_back(n, t.clone());
  // A restarted learner: fresh network from the same prior, trainable
  // parameters from the checkpoint, trainer state from Save.
  lift::policy::PolicyNet b(Tiny());
  ASSERT_TRUE(b->LoadTrainable(a->TrainableNamed()).ok());
  PpoTrainer tb(b, cfg);
  tb.Load(dir);
  EXPECT_DOUBLE_EQ(tb.kl_coefficient(), ta.kl_coefficient());
  EXPECT_EQ(tb.iteration(), ta.iteration());
  auto batch = Collect(a, 2, 20, 10);
  auto sa = ta.Update(batch);
  auto sb = tb.Update(batch);
  EXPECT_EQ(sa.policy_loss, sb.policy_loss);
  EXPECT_EQ(sa.value_loss, sb.value_loss);
  EXPECT_EQ(sa.minibatches, sb.minibatches);
  auto pa = a->TrainableNamed(), pb = b->TrainableNamed();
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(torch::equal(pa[i].second, pb[i].second)) << pa[i].first;
  // Without the trainer state (Adam moments, iteration) the continuation
  // differs: the round trip above is what made it identical.
  lift::policy::PolicyNet c(Tiny());
  ASSERT_TRUE(c->LoadTrainable(snapshot).ok());
  PpoTrainer tc(c, cfg);
  tc.Update(batch);
  bool all_equal = true;
  auto pc = c->TrainableNamed();
  for (size_t i = 0; i < pa.size(); ++i) all_equal = all_equal && torch::equal(pa[i].second, pc[i].second);
  EXPECT_FALSE(all_equal);
  std::filesystem::remove_all(dir);
  EXPECT_THROW(tb.Load(dir), std::runtime_error);
}

// The learner prepares episodes while the rest of the batch is acted: the
// update must be the one it would have been, bit for bit, and a preparation
// that no longer holds (other content; made before an update that changed
// what it read) must be redone, not used.
TEST(Ppo, PreparedAheadGivesTheSameUpdateBitForBit) {
  for (const bool recompute : {false, true}) {
    SCOPED_TRACE(recompute ? "recompute_old_policy" : "behaviour log-probs");
    lift::config::PpoConfig cfg = SmallPpo(1e-3, 10);
    cfg.set_recompute_old_policy(recompute);
    lift::policy::PolicyNet a(Tiny());
    lift::policy::PolicyNet b(Tiny());
    ASSERT_TRUE(b->LoadTrainable(a->TrainableNamed()).ok());
    PpoTrainer ta(a, cfg), tb(b, cfg);
    auto first = Collect(a, 3, 20, 20);
    auto second = Collect(a, 3, 20, 21);
    std::vector<PreparedEpisodePtr> first_ahead, second_ahead;
    for (const auto& e : first) first_ahead.push_back(tb.PrepareEpisode(e));
    first_ahead[1] = tb.PrepareEpisode(Collect(a, 1, 20, 99)[0]);  // another episode's
    first_ahead[2] = nullptr;                                      // none
    // Made before the first update: the adapters it read change there.
    for (const auto& e : second) second_ahead.push_back(tb.PrepareEpisode(e));

    const UpdateStats a1 = ta.Update(first), b1 = tb.Update(first, first_ahead);
    EXPECT_EQ(b1.prepared_ahead, 1);
    const UpdateStats a2 = ta.Update(second), b2 = tb.Update(second, second_ahead);
    EXPECT_EQ(b2.prepared_ahead, recompute ? 0 : 3);
    for (const auto& [x, y] : {std::pair{a1, b1}, std::pair{a2, b2}}) {
      EXPECT_EQ(x.policy_loss, y.policy_loss);
      EXPECT_EQ(x.value_loss, y.value_loss);
      EXPECT_EQ(x.kl_prior, y.kl_prior);
      EXPECT_EQ(x.explained_variance, y.explained_variance);
      EXPECT_EQ(x.minibatches, y.minibatches);
    }
    auto pa = a->TrainableNamed(), pb = b->TrainableNamed();
    for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(torch::equal(pa[i].second, pb[i].second)) << pa[i].first;
    EXPECT_THROW(tb.Update(first, {first_ahead[0]}), std::invalid_argument);  // one per episode
    auto bad = first[0];
    bad.actions.pop_back();
    EXPECT_THROW(tb.PrepareEpisode(bad), std::invalid_argument);
  }
}

// ppo.behaviour_weight_clip: on episodes the policy itself acted the weights
// are 1 (the update is the unweighted one); on episodes of an older version
// they differ from 1 and the truncation caps them.
TEST(Ppo, BehaviourWeightsCorrectEpisodesOfAnOlderVersion) {
  lift::config::PpoConfig base = SmallPpo(3e-3, 10);
  base.set_recompute_old_policy(true);
  lift::config::PpoConfig weighted = base;
  weighted.set_behaviour_weight_clip(2.0);
  lift::policy::PolicyNet a(Tiny()), b(Tiny());
  ASSERT_TRUE(b->LoadTrainable(a->TrainableNamed()).ok());
  PpoTrainer plain(a, base), corrected(b, weighted);

  const auto fresh = Collect(a, 3, 20, 31);
  const UpdateStats p1 = plain.Update(fresh), c1 = corrected.Update(fresh);
  EXPECT_NEAR(c1.behaviour_weight, 1.0, 1e-4);
  EXPECT_EQ(c1.behaviour_weight_truncated, 0.0);
  EXPECT_EQ(p1.behaviour_weight, 1.0);
  EXPECT_NEAR(c1.policy_loss, p1.policy_loss, 1e-4);
  EXPECT_EQ(c1.minibatches, p1.minibatches);

  // Acted before both trainers' first update: one version old.
  lift::policy::PolicyNet old_net(Tiny());
  const auto stale = Collect(old_net, 3, 20, 32);
  lift::config::PpoConfig capped = weighted;
  capped.set_behaviour_weight_clip(1.0);
  lift::policy::PolicyNet d(Tiny());
  ASSERT_TRUE(d->LoadTrainable(b->TrainableNamed()).ok());
  PpoTrainer capped_trainer(d, capped);
  const UpdateStats c2 = corrected.Update(stale), d2 = capped_trainer.Update(stale);
  EXPECT_GT(std::abs(c2.behaviour_weight - 1.0), 1e-3) << "weights of another policy's episodes";
  EXPECT_GT(d2.behaviour_weight_truncated, 0.0);
  EXPECT_LE(d2.behaviour_weight, 1.0);
  EXPECT_TRUE(std::isfinite(c2.policy_loss));

  lift::config::PpoConfig bad = weighted;
  bad.set_recompute_old_policy(false);
  EXPECT_FALSE(ValidatePpoConfig(bad).ok()) << "weights need the recomputed old policy";
  bad = weighted;
  bad.set_behaviour_weight_clip(-1);
  EXPECT_FALSE(ValidatePpoConfig(bad).ok());
}

TEST(Ppo, NoPriorTrainsTheEncoderWithoutKl) {
  auto pc = Tiny();
  pc.set_no_prior(true);
  lift::policy::PolicyNet net(pc);
  auto before = net->named_parameters(true)["cnn_fc.weight"].clone();
  lift::config::PpoConfig cfg;
  cfg.set_learning_rate(1e-3);
  cfg.set_target_kl(10);
  PpoTrainer trainer(net, cfg);
  auto stats = trainer.Update(Collect(net, 2, 15, 11));
  EXPECT_EQ(stats.kl_coefficient, 0.0);
  EXPECT_EQ(stats.kl_prior, 0.0);
  EXPECT_FALSE(torch::equal(before, net->named_parameters(true)["cnn_fc.weight"]));
}

TEST(Ppo, BadInputIsRefused) {
  lift::policy::PolicyNet net(Tiny());
  lift::config::PpoConfig cfg;
  PpoTrainer trainer(net, cfg);
  EXPECT_THROW(trainer.Update({}), std::invalid_argument);
  auto episodes = Collect(net, 1, 5, 12);
  episodes[0].instruction.pop_back();
  EXPECT_THROW(trainer.Update(episodes), std::invalid_argument);
  lift::config::PpoConfig bad;
  bad.set_clip(0);
  EXPECT_THROW(PpoTrainer(net, bad), std::invalid_argument);
  EXPECT_FALSE(ValidatePpoConfig(bad).ok());
}

}  // namespace
}  // namespace lift::ppo
