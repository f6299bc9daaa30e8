#include "lift/policy/policy.h"

#include <cstdlib>
#include <filesystem>
#include <set>

#include <gtest/gtest.h>

#include "lift/policy/testing.h"
#include "lift/world/action.h"

namespace lift::policy {
namespace {

using testing::Instructions;
using testing::PerturbAdapters;
using testing::TinyConfig;

void ExpectOutputsEqual(const PolicyOutput& a, const PolicyOutput& b) {
  ASSERT_EQ(a.logits.size(), b.logits.size());
  for (size_t i = 0; i < a.logits.size(); ++i) EXPECT_TRUE(torch::equal(a.logits[i], b.logits[i]));
  EXPECT_TRUE(torch::equal(a.value, b.value));
}

void ExpectOutputsClose(const PolicyOutput& a, const PolicyOutput& b, double atol) {
  ASSERT_EQ(a.logits.size(), b.logits.size());
  for (size_t i = 0; i < a.logits.size(); ++i) {
    EXPECT_TRUE(torch::allclose(a.logits[i], b.logits[i], 1e-4, atol))
        << "head " << i << " max diff " << (a.logits[i] - b.logits[i]).abs().max().item<float>();
  }
  EXPECT_TRUE(torch::allclose(a.value, b.value, 1e-4, atol))
      << "value max diff " << (a.value - b.value).abs().max().item<float>();
}

TEST(PolicyNet, HeadsMatchWorldActionSpace) {
  PolicyNet net(TinyConfig());
  auto out = net->Forward(torch::randn({2, 5, 32}), Instructions(2, 8, 1));
  const auto& sizes = lift::world::ActionHeadSizes();
  ASSERT_EQ(out.logits.size(), sizes.size());
  for (size_t i = 0; i < sizes.size(); ++i) {
    EXPECT_EQ(out.logits[i].sizes(), torch::IntArrayRef({2, 5, sizes[i]}));
  }
  EXPECT_EQ(out.value.sizes(), torch::IntArrayRef({2, 5}));
}

TEST(PolicyNet, AdaptersAtInitGiveExactlyThePrior) {
  PolicyNet net(TinyConfig());
  torch::NoGradGuard no_grad;
  auto frames = torch::randint(0, 256, {12, 16, 16, 3}, torch::kUInt8);
  auto features = net->EncodeFrames(frames).view({2, 6, 32});
  auto tau = Instructions(2, 8, 3);
  ExpectOutputsEqual(net->Forward(features, tau, true), net->Forward(features, tau, false));
  // After training-like changes they differ, and ResetAdapters restores equality.
  PerturbAdapters(net, 0.1, 4);
  auto adapted = net->Forward(features, tau, true);
  auto prior = net->Forward(features, tau, false);
  EXPECT_FALSE(torch::allclose(adapted.logits[0], prior.logits[0]));
  net->ResetAdapters();
  ExpectOutputsEqual(net->Forward(features, tau, true), prior);
}

TEST(PolicyNet, OnlyAdaptersAndValueHeadTrainAndGetGradients) {
  PolicyNet net(TinyConfig());
  PerturbAdapters(net, 0.1, 5);  // g != 0 so f receives gradient too
  std::set<std::string> trainable;
  for (auto& [name, t] : net->TrainableNamed()) trainable.insert(name);
  EXPECT_EQ(net->TrainableParameters().size(), trainable.size());
  int adapters = 0;
  for (auto& p : net->named_parameters(true)) {
    const bool should = p.key().find("adapter") != std::string::npos || p.key().rfind("value_head", 0) == 0;
    adapters += p.key().find("adapter") != std::string::npos;
    EXPECT_EQ(p.value().requires_grad(), should) << p.key();
    EXPECT_EQ(trainable.count(p.key()) == 1, should) << p.key();
  }
  EXPECT_EQ(adapters, 2 * 2 * 2 * 2);  // layers x {att,mlp} x {f,g} x {weight,bias}
  auto frames = torch::randint(0, 256, {8, 16, 16, 3}, torch::kUInt8);
  auto features = net->EncodeFrames(frames).view({2, 4, 32});
  auto out = net->Forward(features, Instructions(2, 8, 6), true);
  auto loss = out.value.pow(2).sum();
  for (auto& l : out.logits) loss = loss + l.pow(2).sum();
  loss.backward();
  for (auto& p : net->named_parameters(true)) {
    if (trainable.count(p.key())) {
      ASSERT_TRUE(p.value().grad().defined()) << p.key();
      EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
    } else {
      EXPECT_FALSE(p.value().grad().defined()) << p.key();
    }
  }
  EXPECT_EQ(net->TrainableNamed().size() + net->FrozenNamed().size(), net->named_parameters(true).size());
}

TEST(PolicyNet, NoPriorTrainsEverything) {
  auto cfg = TinyConfig();
  cfg.set_no_prior(true);
  PolicyNet net(cfg);
  EXPECT_TRUE(net->encoder_trainable());
  for (auto& p : net->named_parameters(true)) EXPECT_TRUE(p.value().requires_grad()) << p.key();
  EXPECT_TRUE(net->FrozenNamed().empty());
  EXPECT_EQ(net->TrainableNamed().size(), net->named_parameters(true).size());
}

TEST(PolicyNet, InitIsDeterministicPerSeed) {
  PolicyNet a(TinyConfig()), b(TinyConfig());
  auto cfg = TinyConfig();
  cfg.set_init_seed(7);
  PolicyNet c(cfg);
  auto pa = a->named_parameters(true), pb = b->named_parameters(true), pc = c->named_parameters(true);
  EXPECT_TRUE(torch::equal(pa["cnn_fc.weight"], pb["cnn_fc.weight"]));
  EXPECT_FALSE(torch::equal(pa["cnn_fc.weight"], pc["cnn_fc.weight"]));
}

TEST(PolicyNet, BandedMaskLimitsMemoryToReceptiveField) {
  PolicyNet net(TinyConfig());  // layers 2, context 4: receptive field 6 steps back
  PerturbAdapters(net, 0.1, 8);
  torch::NoGradGuard no_grad;
  auto tau = Instructions(1, 8, 9);
  auto f = torch::randn({1, 12, 32});
  auto g = f.clone();
  g.index_put_({0, 4}, torch::randn({32}));  // change step 4
  auto a = net->Forward(f, tau), b = net->Forward(g, tau);
  // Steps 0..3 never see step 4; steps 4..10 do (4 + 6 = 10); step 11 does not.
  for (int t = 0; t < 12; ++t) {
    const bool same = torch::equal(a.logits[0].select(1, t), b.logits[0].select(1, t));
    EXPECT_EQ(same, t < 4 || t > 10) << "step " << t;
  }
}

TEST(PolicyNet, FrontPaddingIsInvisible) {
  PolicyNet net(TinyConfig());
  PerturbAdapters(net, 0.1, 10);
  torch::NoGradGuard no_grad;
  auto tau = Instructions(1, 8, 11);
  auto f = torch::randn({1, 5, 32});
  auto padded = torch::cat({torch::randn({1, 3, 32}) * 100, f}, 1);
  auto valid = torch::cat({torch::zeros({1, 3}, torch::kBool), torch::ones({1, 5}, torch::kBool)}, 1);
  auto a = net->Forward(f, tau);
  auto b = net->Forward(padded, tau, true, valid);
  PolicyOutput tail;
  for (auto& l : b.logits) tail.logits.push_back(l.slice(1, 3));
  tail.value = b.value.slice(1, 3);
  ExpectOutputsClose(a, tail, 1e-5);
}

// Steps K envs one frame at a time, with an episode reset and an inactive
// step, and checks every output against one Forward over each episode.
TEST(ActingPolicy, StepByStepEqualsFullSequenceForward) {
  auto cfg = TinyConfig();
  PolicyNet net(cfg);
  PerturbAdapters(net, 0.2, 12);
  const int k = 3, steps = 14;  // > receptive field: the memory window slides
  torch::manual_seed(13);
  auto features = torch::randn({k, steps, 32});
  auto tau = Instructions(k, 8, 14);
  ActingPolicy acting(net, k);
  // Env 1 starts a new episode at step 8; env 2 is inactive at step 5.
  std::vector<std::vector<int>> episode_steps(k + 1);  // env 0, 1 (ep A), 2, 1 (ep B)
  std::vector<std::vector<PolicyOutput>> outs(k + 1);
  std::vector<std::vector<float>> logps(k + 1), values(k + 1);
  std::vector<std::vector<int64_t>> actions(k + 1);
  for (int t = 0; t < steps; ++t) {
    if (t == 8) acting.ResetEnv(1);
    std::vector<bool> active = {true, true, t != 5};
    std::vector<int64_t> envs;
    for (int e = 0; e < k; ++e) {
      if (active[e]) envs.push_back(e);
    }
    auto f = features.select(1, t).index_select(0, torch::tensor(envs));
    PolicyOutput raw;
    auto step = acting.ActFeatures(f, tau, active, /*sample=*/true, 100 + t, &raw);
    for (size_t i = 0; i < envs.size(); ++i) {
      const int e = int(envs[i]);
      const int slot = (e == 1 && t >= 8) ? 3 : e;
      PolicyOutput one;
      for (auto& l : raw.logits) one.logits.push_back(l.select(0, int64_t(i)).unsqueeze(0));
      one.value = raw.value.select(0, int64_t(i)).unsqueeze(0);
      outs[slot].push_back(one);
      episode_steps[slot].push_back(t);
      logps[slot].push_back(step.log_probs[e]);
      values[slot].push_back(step.values[e]);
      actions[slot].push_back(step.actions[e]);
    }
    if (!active[2]) {
      EXPECT_EQ(step.actions[2], 0);
      EXPECT_EQ(step.log_probs[2], 0.f);
    }
  }
  torch::NoGradGuard no_grad;
  for (int slot = 0; slot <= k; ++slot) {
    const int env = slot == 3 ? 1 : slot;
    auto idx = torch::tensor(std::vector<int64_t>(episode_steps[slot].begin(), episode_steps[slot].end()));
    auto seq = features.select(0, env).index_select(0, idx).unsqueeze(0);
    auto full = net->Forward(seq, tau.slice(0, env, env + 1));
    ASSERT_EQ(int64_t(outs[slot].size()), seq.size(1));
    auto acts = torch::tensor(actions[slot]).unsqueeze(0);
    auto lp = ActionLogProb(full, acts);
    for (size_t i = 0; i < outs[slot].size(); ++i) {
      PolicyOutput at;
      for (auto& l : full.logits) at.logits.push_back(l.select(1, int64_t(i)));
      at.value = full.value.select(1, int64_t(i));
      ExpectOutputsClose(outs[slot][i], at, 2e-5);
      EXPECT_NEAR(lp[0][i].item<float>(), logps[slot][i], 1e-4) << "slot " << slot << " step " << i;
      EXPECT_NEAR(full.value[0][i].item<float>(), values[slot][i], 1e-4);
    }
  }
}

TEST(ActingPolicy, FramesPathMatchesEncodeAndForward) {
  PolicyNet net(TinyConfig());
  PerturbAdapters(net, 0.2, 15);
  const int k = 2, steps = 9;
  auto frames = torch::randint(0, 256, {k, steps, 16, 16, 3}, torch::kUInt8);
  auto tau = Instructions(k, 8, 16);
  ActingPolicy acting(net, k);
  std::vector<std::vector<float>> values(k);
  std::vector<float> boot;
  for (int t = 0; t < steps; ++t) {
    std::vector<const uint8_t*> ptrs;
    std::vector<torch::Tensor> keep;
    for (int e = 0; e < k; ++e) {
      keep.push_back(frames[e][t].contiguous());
      ptrs.push_back(keep.back().data_ptr<uint8_t>());
    }
    if (t == steps - 1) {
      // Values() peeks without advancing: the following Act sees the same memory.
      boot = acting.Values(ptrs, tau, {true, true});
    }
    auto step = acting.Act(ptrs, tau, {true, true}, false, t);
    for (int e = 0; e < k; ++e) values[e].push_back(step.values[e]);
  }
  torch::NoGradGuard no_grad;
  auto features = net->EncodeFrames(frames.view({k * steps, 16, 16, 3})).view({k, steps, 32});
  auto full = net->Forward(features, tau);
  for (int e = 0; e < k; ++e) {
    for (int t = 0; t < steps; ++t) EXPECT_NEAR(full.value[e][t].item<float>(), values[e][t], 1e-4);
    EXPECT_NEAR(boot[e], values[e][steps - 1], 1e-5);
  }
}

TEST(ActingPolicy, SamplingIsDeterministicAndArgmaxIsGreedy) {
  PolicyNet net(TinyConfig());
  PerturbAdapters(net, 0.5, 17);
  auto tau = Instructions(4, 8, 18);
  auto f = torch::randn({4, 32});
  ActingPolicy a(net, 4), b(net, 4), c(net, 4);
  auto sa = a.ActFeatures(f, tau, {true, true, true, true}, true, 42);
  auto sb = b.ActFeatures(f, tau, {true, true, true, true}, true, 42);
  EXPECT_EQ(sa.actions, sb.actions);
  EXPECT_EQ(sa.log_probs, sb.log_probs);
  PolicyOutput raw;
  auto sc = c.ActFeatures(f, tau, {true, true, true, true}, false, 0, &raw);
  for (int e = 0; e < 4; ++e) {
    int64_t flat = 0;
    for (size_t h = 0; h < raw.logits.size(); ++h) {
      flat = flat * raw.logits[h].size(-1) + raw.logits[h][e][0].argmax().item<int64_t>();
    }
    EXPECT_EQ(sc.actions[e], flat);
    EXPECT_LT(sc.actions[e], lift::world::NumActions());
  }
  // Many sampled draws cover more than one action (it does sample).
  std::set<uint16_t> seen;
  for (uint64_t s = 0; s < 50; ++s) {
    ActingPolicy d(net, 4);
    seen.insert(d.ActFeatures(f, tau, {true, true, true, true}, true, s).actions[0]);
  }
  EXPECT_GT(seen.size(), 3u);
}

// Per-env seeds: an env's draw depends on its own seed, not on its slot or
// on which other envs share the call; a shared seed gives each slot its own
// stream (the same features in two slots draw differently).
TEST(ActingPolicy, PerEnvSeedsMakeAnEnvsDrawIndependentOfItsSlot) {
  PolicyNet net(TinyConfig());
  PerturbAdapters(net, 0.5, 17);
  auto tau = Instructions(1, 8, 18).repeat({4, 1});
  auto one = torch::randn({1, 32});
  auto f = one.repeat({4, 1});
  int differing_slots = 0, differing_seeds = 0;
  for (uint64_t s = 0; s < 40; ++s) {
    ActingPolicy alone(net, 4), crowd(net, 4), shared(net, 4);
    const auto a = alone.ActFeatures(one, tau, {false, false, true, false}, true, SampleSeeds::PerEnv({0, 0, s, 0}));
    const auto b = crowd.ActFeatures(f, tau, {true, true, true, true}, true, SampleSeeds::PerEnv({s + 1, s + 2, s, s}));
    EXPECT_EQ(a.actions[2], b.actions[2]) << "seed " << s;
    EXPECT_EQ(a.actions[2], b.actions[3]) << "seed " << s;
    EXPECT_FLOAT_EQ(a.log_probs[2], b.log_probs[3]);
    differing_seeds += b.actions[0] != b.actions[2] ? 1 : 0;
    const auto c = shared.ActFeatures(f, tau, {true, true, true, true}, true, s);
    differing_slots += c.actions[0] != c.actions[1] ? 1 : 0;
  }
  EXPECT_GT(differing_seeds, 10);
  EXPECT_GT(differing_slots, 10);
}

TEST(Distributions, LogProbEntropyKl) {
  PolicyOutput uniform;
  for (int n : lift::world::ActionHeadSizes()) uniform.logits.push_back(torch::zeros({1, 1, n}));
  uniform.value = torch::zeros({1, 1});
  double log_n = 0;
  for (int n : lift::world::ActionHeadSizes()) log_n += std::log(double(n));
  EXPECT_NEAR(Entropy(uniform).item<double>(), log_n, 1e-5);
  EXPECT_NEAR(ActionLogProb(uniform, torch::full({1, 1}, 123, torch::kInt64)).item<double>(), -log_n, 1e-5);
  EXPECT_NEAR(KlDivergence(uniform, uniform).item<double>(), 0.0, 1e-7);
  PolicyOutput peaked = uniform;
  peaked.logits[0] = torch::tensor({{{5.f, 0.f, 0.f, 0.f, 0.f}}});
  auto p = torch::softmax(peaked.logits[0].flatten(), 0);
  const double expected = (p * (p.log() - std::log(1.0 / 5))).sum().item<double>();
  EXPECT_NEAR(KlDivergence(peaked, uniform).item<double>(), expected, 1e-5);
  // Split / encode round trip against the world's encoding.
  lift::world::Action a;
  a.move = 3;
  a.jump = 1;
  a.yaw = 2;
  a.pitch = 0;
  a.functional = 1;
  auto parts = SplitActions(torch::tensor({int64_t(lift::world::EncodeAction(a))}));
  EXPECT_EQ(parts[0].item<int64_t>(), 3);
  EXPECT_EQ(parts[1].item<int64_t>(), 1);
  EXPECT_EQ(parts[2].item<int64_t>(), 2);
  EXPECT_EQ(parts[3].item<int64_t>(), 0);
  EXPECT_EQ(parts[4].item<int64_t>(), 1);
}

TEST(Serialize, SaveLoadAndBuildFromPriorRoundTrip) {
  PolicyNet net(TinyConfig());
  PerturbAdapters(net, 0.3, 19);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("policy_test_" + std::to_string(getpid()) + ".blob")).string();
  SavePolicy(net, path, {{"note", "x"}});
  std::map<std::string, std::string> meta;
  auto loaded = LoadPolicy(path, &meta);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(meta["note"], "x");
  torch::NoGradGuard no_grad;
  auto f = torch::randn({1, 6, 32});
  auto tau = Instructions(1, 8, 20);
  ExpectOutputsEqual(net->Forward(f, tau), (*loaded)->Forward(f, tau));
  // Model sample path: architecture text + frozen prior, then Weights.
  auto rebuilt = BuildFromPrior(PolicyConfigToText(net->config()), net->FrozenNamed());
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.status().ToString();
  ExpectOutputsEqual(net->Forward(f, tau, false), (*rebuilt)->Forward(f, tau, false));
  ASSERT_TRUE((*rebuilt)->LoadTrainable(net->TrainableNamed()).ok());
  ExpectOutputsEqual(net->Forward(f, tau), (*rebuilt)->Forward(f, tau));
  // Wrong groups and shapes are refused.
  EXPECT_FALSE((*rebuilt)->LoadTrainable(net->FrozenNamed()).ok());
  auto other = TinyConfig();
  other.set_hidden(48);
  other.set_heads(3);
  EXPECT_FALSE(BuildFromPrior(PolicyConfigToText(other), net->FrozenNamed()).ok());
  std::filesystem::remove(path);
}

TEST(Serialize, ConfigTextRoundTripAndValidation) {
  auto cfg = TinyConfig();
  auto back = PolicyConfigFromText(PolicyConfigToText(cfg));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->SerializeAsString(), PolicyConfigFromText(PolicyConfigToText(*back))->SerializeAsString());
  EXPECT_EQ(back->hidden(), 32u);
  cfg.set_heads(5);
  EXPECT_FALSE(ValidatePolicyConfig(cfg).ok());
  EXPECT_THROW(PolicyNet{cfg}, std::invalid_argument);
  EXPECT_FALSE(PolicyConfigFromText("hidden: \"x\"").ok());
}

}  // namespace
}  // namespace lift::policy
