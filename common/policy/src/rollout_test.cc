#include "lift/policy/rollout.h"

#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "lift/policy/testing.h"
#include "lift/world/action.h"
#include "lift/world/setup.h"

namespace lift::policy {
namespace {

namespace w = lift::world;
using testing::PerturbAdapters;
using testing::TinyConfig;

constexpr int kEnvs = 3;

// A net whose adapters act, so the instruction changes the actions.
PolicyNet AdaptedNet() {
  PolicyNet net(TinyConfig());
  net->eval();
  PerturbAdapters(net, 0.5, 7);
  return net;
}

std::vector<float> InstructionOf(int episode, int dim) {
  auto t = testing::Instructions(1, dim, 100 + uint64_t(episode))[0].contiguous();
  return std::vector<float>(t.data_ptr<float>(), t.data_ptr<float>() + dim);
}

// Episode e of the schedule both loops follow: its setup and seeds.
w::Setup SetupOf(int e) { return w::AllSetups()[size_t(e) % w::AllSetups().size()]; }
uint32_t WorldSeedOf(int e) { return w::TrainingWorldSeeds(1, SetupOf(e))[size_t(e) % 5]; }
uint64_t EpisodeSeedOf(int e) { return 9000 + uint64_t(e); }

// Everything a step shows a caller, per env: what the actor, the bench and
// the evaluators read.
struct Observed {
  std::vector<bool> stepped;
  std::vector<uint16_t> actions;
  std::vector<float> log_probs, values, bootstrap;
  std::vector<uint8_t> done;
  std::vector<std::vector<uint8_t>> frames;
  bool operator==(const Observed& o) const {
    return stepped == o.stepped && actions == o.actions && log_probs == o.log_probs && values == o.values &&
           bootstrap == o.bootstrap && done == o.done && frames == o.frames;
  }
};

// After step t: env 1 is stopped early at step 2 and idles until step 5;
// every other idle env begins the next episode of the schedule.
bool StopEarly(int t, int env) { return t == 2 && env == 1; }
bool MayBegin(int t, int env) { return env != 1 || t >= 5; }

// The loop as the four call sites wrote it before BatchedRollout: worlds,
// frames, an ActingPolicy and an instruction tensor, by hand.
std::vector<Observed> ReferenceLoop(PolicyNet net, int steps, int max_steps) {
  const w::WorldOptions wo = testing::TinyWorld(max_steps);
  std::vector<w::World> worlds(kEnvs, w::World(wo));
  std::vector<std::vector<uint8_t>> frames(kEnvs, std::vector<uint8_t>(16 * 16 * 3));
  std::vector<bool> active(kEnvs, false);
  ActingPolicy acting(net, kEnvs);
  auto instructions = torch::zeros({kEnvs, net->instruction_dim()});
  int next_episode = 0;
  auto begin = [&](int k) {
    const int e = next_episode++;
    worlds[k].Reset(SetupOf(e), WorldSeedOf(e), EpisodeSeedOf(e));
    worlds[k].Render(frames[k].data());
    acting.ResetEnv(k);
    instructions[k].copy_(torch::tensor(InstructionOf(e, net->instruction_dim())));
    active[k] = true;
  };
  for (int k = 0; k < kEnvs; ++k) begin(k);
  std::vector<Observed> out;
  for (int t = 0; t < steps; ++t) {
    std::vector<const uint8_t*> ptrs(kEnvs, nullptr);
    for (int k = 0; k < kEnvs; ++k) ptrs[k] = active[k] ? frames[k].data() : nullptr;
    const auto step = acting.Act(ptrs, instructions, active, true, 500 + uint64_t(t));
    Observed o{std::vector<bool>(kEnvs, false),
               std::vector<uint16_t>(kEnvs, 0),
               std::vector<float>(kEnvs, 0),
               std::vector<float>(kEnvs, 0),
               {},
               std::vector<uint8_t>(kEnvs, 0),
               {}};
    std::vector<bool> truncated(kEnvs, false);
    std::vector<const uint8_t*> last(kEnvs, nullptr);
    for (int k = 0; k < kEnvs; ++k) {
      if (!active[k]) continue;
      auto r = worlds[k].Step(step.actions[k]);
      EXPECT_TRUE(r.ok());
      worlds[k].Render(frames[k].data());
      o.stepped[k] = true;
      o.actions[k] = step.actions[k];
      o.log_probs[k] = step.log_probs[k];
      o.values[k] = step.values[k];
      o.done[k] = r->terminal ? 1 : r->truncated ? 2 : 0;
      if (o.done[k] == 2) {
        truncated[k] = true;
        last[k] = frames[k].data();
      }
      if (o.done[k] != 0) active[k] = false;
    }
    o.bootstrap = acting.Values(last, instructions, truncated);
    o.frames = frames;
    out.push_back(o);
    for (int k = 0; k < kEnvs; ++k) {
      if (StopEarly(t, k)) active[k] = false;
      if (!active[k] && MayBegin(t, k)) begin(k);
    }
  }
  return out;
}

std::vector<Observed> WithRollout(PolicyNet net, int steps, int max_steps) {
  BatchedRollout envs(net, {kEnvs, testing::TinyWorld(max_steps), /*sample=*/true});
  int next_episode = 0;
  auto begin = [&](int k) {
    const int e = next_episode++;
    envs.Begin(k, SetupOf(e), WorldSeedOf(e), EpisodeSeedOf(e), InstructionOf(e, net->instruction_dim()));
  };
  for (int k = 0; k < kEnvs; ++k) begin(k);
  std::vector<Observed> out;
  for (int t = 0; t < steps; ++t) {
    const auto& steps_now = envs.Step(500 + uint64_t(t));
    Observed o;
    for (int k = 0; k < kEnvs; ++k) {
      const EnvStep& s = steps_now[k];
      o.stepped.push_back(s.stepped);
      o.actions.push_back(s.action);
      o.log_probs.push_back(s.log_prob);
      o.values.push_back(s.value);
      o.done.push_back(s.done_flag());
      o.frames.emplace_back(envs.frame(k), envs.frame(k) + 16 * 16 * 3);
    }
    o.bootstrap = envs.TruncatedValues();
    out.push_back(o);
    for (int k = 0; k < kEnvs; ++k) {
      if (StopEarly(t, k)) envs.End(k);
      if (!envs.active(k) && MayBegin(t, k)) begin(k);
    }
  }
  return out;
}

TEST(BatchedRollout, SameActionsLogProbsValuesAndFramesAsAStraightforwardLoop) {
  PolicyNet net = AdaptedNet();
  const int steps = 14, max_steps = 4;  // several truncations and restarts
  const auto expected = ReferenceLoop(net, steps, max_steps);
  const auto got = WithRollout(net, steps, max_steps);
  ASSERT_EQ(got.size(), expected.size());
  int truncations = 0, idle_steps = 0;
  for (size_t t = 0; t < got.size(); ++t) {
    EXPECT_TRUE(got[t] == expected[t]) << "step " << t;
    for (int k = 0; k < kEnvs; ++k) {
      truncations += got[t].done[k] == 2 ? 1 : 0;
      idle_steps += got[t].stepped[k] ? 0 : 1;
      if (got[t].done[k] == 2) {
        EXPECT_NE(got[t].bootstrap[k], 0.f) << "V(s_L) of a truncated episode";
      }
    }
  }
  EXPECT_GE(truncations, 6);  // the schedule really exercised episode ends
  EXPECT_GE(idle_steps, 2);   // and an idle env
}

TEST(BatchedRollout, AnEndedEpisodeIdlesItsEnvUntilBegin) {
  BatchedRollout envs(AdaptedNet(), {2, testing::TinyWorld(3), true});
  const std::vector<float> instruction = InstructionOf(0, TinyConfig().instruction_dim());
  EXPECT_EQ(envs.num_active(), 0);
  envs.Begin(0, w::Setup::kMilkCow, WorldSeedOf(0), 1, instruction);
  EXPECT_TRUE(envs.active(0));
  EXPECT_FALSE(envs.active(1));
  for (int t = 0; t < 3; ++t) {
    const auto& s = envs.Step(uint64_t(t));
    EXPECT_TRUE(s[0].stepped);
    EXPECT_FALSE(s[1].stepped);  // never begun
    EXPECT_EQ(s[0].truncated, t == 2);
  }
  EXPECT_EQ(envs.num_active(), 0);  // truncated at max_steps
  const std::vector<uint8_t> last(envs.frame(0), envs.frame(0) + 16 * 16 * 3);
  EXPECT_FALSE(envs.Step(3)[0].stepped);
  EXPECT_EQ(std::vector<uint8_t>(envs.frame(0), envs.frame(0) + 16 * 16 * 3), last);  // untouched
  envs.Begin(0, w::Setup::kShearSheep, WorldSeedOf(1), 2, instruction);
  EXPECT_EQ(envs.world(0).step(), 0);
  EXPECT_TRUE(envs.Step(4)[0].stepped);
  envs.End(0);
  envs.End(0);  // idempotent
  EXPECT_EQ(envs.num_active(), 0);
}

TEST(BatchedRollout, GivenActionsStepTheWorldsAsWorldStepDoes) {
  BatchedRollout envs(PolicyNet(nullptr), {2, testing::TinyWorld(20), true});
  w::World reference(testing::TinyWorld(20));
  envs.Begin(0, w::Setup::kHuntChicken, WorldSeedOf(2), 5, {});  // no net: no instruction
  reference.Reset(w::Setup::kHuntChicken, WorldSeedOf(2), 5);
  std::vector<uint16_t> actions = {0, 0};
  for (int t = 0; t < 6; ++t) {
    actions[0] = static_cast<uint16_t>((t * 37) % w::NumActions());
    actions[1] = 1;  // ignored: env 1 is idle
    const auto& s = envs.Step(actions);
    ASSERT_TRUE(reference.Step(actions[0]).ok());
    EXPECT_TRUE(s[0].stepped);
    EXPECT_EQ(s[0].action, actions[0]);
    EXPECT_EQ(s[0].log_prob, 0.f);
    EXPECT_FALSE(s[1].stepped);
    EXPECT_EQ(std::vector<uint8_t>(envs.frame(0), envs.frame(0) + 16 * 16 * 3), reference.RenderFrame());
  }
  EXPECT_EQ(envs.world(0).step(), 6);
}

TEST(BatchedRollout, SetNetIdlesEveryEnv) {
  BatchedRollout envs(PolicyNet(nullptr), {2, testing::TinyWorld(20), true});
  envs.Begin(0, w::Setup::kMilkCow, WorldSeedOf(0), 1, {});
  envs.Begin(1, w::Setup::kMilkCow, WorldSeedOf(0), 2, {});
  PolicyNet net = AdaptedNet();
  envs.SetNet(net);
  EXPECT_EQ(envs.num_active(), 0);  // those episodes ran without this net
  EXPECT_EQ(envs.net().get(), net.get());
  envs.Begin(1, w::Setup::kMilkCow, WorldSeedOf(0), 2, InstructionOf(0, net->instruction_dim()));
  const auto& s = envs.Step(1);
  EXPECT_FALSE(s[0].stepped);
  EXPECT_TRUE(s[1].stepped);
  EXPECT_LT(s[1].log_prob, 0.f);
}

TEST(BatchedRollout, RejectsBadOptionsFrameSizesAndInstructions) {
  EXPECT_THROW({ BatchedRollout r(PolicyNet(nullptr), {0, testing::TinyWorld(20), true}); }, std::invalid_argument);
  w::WorldOptions bad = testing::TinyWorld(20);
  bad.height = 1;
  EXPECT_THROW({ BatchedRollout r(PolicyNet(nullptr), {1, bad, true}); }, std::invalid_argument);
  w::WorldOptions big = testing::TinyWorld(20);
  big.height = big.width = 32;  // the policy wants 16x16
  EXPECT_THROW({ BatchedRollout r(AdaptedNet(), {1, big, true}); }, std::invalid_argument);
  BatchedRollout other(PolicyNet(nullptr), {1, big, true});
  EXPECT_THROW(other.SetNet(AdaptedNet()), std::invalid_argument);
  BatchedRollout envs(AdaptedNet(), {1, testing::TinyWorld(20), true});
  EXPECT_THROW(envs.Begin(0, w::Setup::kMilkCow, WorldSeedOf(0), 1, std::vector<float>(3, 0.f)), std::invalid_argument);
  EXPECT_FALSE(envs.active(0));
}

}  // namespace
}  // namespace lift::policy
