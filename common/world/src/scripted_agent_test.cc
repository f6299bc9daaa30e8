// Scripted demonstrators, near-miss variants, play, RunEpisode.
#include "lift/world/scripted_agent.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>

namespace lift::world {
namespace {

EpisodeOptions Options(world::Setup task, AgentKind kind, uint32_t world_seed, uint64_t seed) {
  EpisodeOptions o;
  o.setup = task;
  o.task = task;
  o.kind = kind;
  o.world_seed = world_seed;
  o.episode_seed = seed;
  o.agent_seed = seed;
  o.record_frames = false;
  o.steps_after_success = kind == AgentKind::kDemo ? 0 : -1;
  return o;
}

class PerTask : public ::testing::TestWithParam<world::Setup> {};

// >= 90% success over 20 evaluation seeds of the setup; the near-miss
// variant never triggers the success check on the same seeds.
TEST_P(PerTask, DemoSucceedsAndNearMissDoesNot) {
  const world::Setup task = GetParam();
  const auto seeds = EvaluationWorldSeeds(20, 1234);
  int ok = 0;
  for (int i = 0; i < 20; ++i) {
    const EpisodeRecord demo = RunEpisode(Options(task, AgentKind::kDemo, seeds[i], i));
    ok += demo.success;
    if (demo.success) {
      EXPECT_EQ(demo.first_success_step, static_cast<int>(demo.actions.size()));
    }
    const EpisodeRecord miss = RunEpisode(Options(task, AgentKind::kNearMiss, seeds[i], i));
    EXPECT_FALSE(miss.success) << SetupName(task) << " near-miss seed " << seeds[i];
    EXPECT_EQ(miss.first_success_step, -1);
    // Runs to the time limit (or until a hostile kills the agent) without success.
    EXPECT_TRUE(miss.actions.size() == 200u || miss.terminal) << miss.actions.size();
  }
  EXPECT_GE(ok, 18) << SetupName(task) << ": " << ok << "/20";
}

TEST_P(PerTask, DemoSucceedsOnTheTrainingStartStates) {
  const world::Setup task = GetParam();
  for (int training_seed = 1; training_seed <= 3; ++training_seed) {
    for (uint32_t seed : TrainingWorldSeeds(training_seed, task)) {
      const EpisodeRecord r = RunEpisode(Options(task, AgentKind::kDemo, seed, 0));
      EXPECT_TRUE(r.success) << SetupName(task) << " seed " << seed;
    }
  }
}

TEST_P(PerTask, DemoEventsNameTheInteraction) {
  const world::Setup task = GetParam();
  const EpisodeRecord r = RunEpisode(Options(task, AgentKind::kDemo, 171529, 0));
  ASSERT_TRUE(r.success);
  auto has = [&](const std::string& kind, const std::string& subject, const std::string& object) {
    for (const Event& e : r.events) {
      if (e.kind == kind && e.subject == subject && e.object == object) return true;
    }
    return false;
  };
  switch (task) {
    case Setup::kMilkCow: EXPECT_TRUE(has("use", "bucket", "cow")); break;
    case Setup::kShearSheep:
      EXPECT_TRUE(has("use", "shears", "sheep"));
      EXPECT_TRUE(has("pickup", "wool", ""));
      break;
    case Setup::kHuntChicken:
      EXPECT_TRUE(has("kill", "diamond_sword", "chicken"));
      EXPECT_TRUE(has("pickup", "raw_chicken", ""));
      break;
    case Setup::kCollectLogs:
      EXPECT_TRUE(has("collect", "hand", "log"));
      EXPECT_TRUE(has("pickup", "log", ""));
      break;
    case Setup::kKillCow: EXPECT_TRUE(has("kill", "diamond_sword", "cow")); break;
    case Setup::kKillSheep: EXPECT_TRUE(has("kill", "diamond_sword", "sheep")); break;
    case Setup::kKillSpider: EXPECT_TRUE(has("kill", "diamond_sword", "spider")); break;
    case Setup::kKillZombie: EXPECT_TRUE(has("kill", "diamond_sword", "zombie")); break;
  }
}

INSTANTIATE_TEST_SUITE_P(AllTasks, PerTask, ::testing::ValuesIn(AllSetups()),
                         [](const ::testing::TestParamInfo<world::Setup>& info) { return SetupName(info.param); });

TEST(ScriptedAgent, NearMissesComeClose) {
  // The near-miss approaches: it ends near its target with the item in hand.
  for (world::Setup task : {Setup::kMilkCow, Setup::kShearSheep, Setup::kHuntChicken}) {
    World w;
    w.Reset(task, 171529, 0);
    ScriptedAgent agent(AgentKind::kNearMiss, task, 0);
    float closest = 1e9f;
    while (!w.done()) {
      ASSERT_TRUE(w.Step(agent.Act(w)).ok());
      const EntityState& e = w.entities()[w.target_entity()];
      closest = std::min(closest, std::hypot(e.x - w.agent().x, e.z - w.agent().z));
    }
    EXPECT_LT(closest, 3.0f) << SetupName(task);
    EXPECT_FALSE(w.Success(task));
  }
}

TEST(ScriptedAgent, PlayIsVariedAndDeterministic) {
  EpisodeOptions o = Options(Setup::kMilkCow, AgentKind::kPlay, 171529, 4);
  o.steps_after_success = -1;
  const EpisodeRecord a = RunEpisode(o);
  const EpisodeRecord b = RunEpisode(o);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.actions.size(), 200u);
  std::set<uint16_t> distinct(a.actions.begin(), a.actions.end());
  EXPECT_GE(distinct.size(), 15u);
  int attacks = 0, uses = 0, moves = 0;
  for (uint16_t f : a.actions) {
    const Action act = *DecodeAction(f);
    attacks += act.functional == kFunctionalAttack;
    uses += act.functional == kFunctionalUse;
    moves += act.move != kMoveNoop;
  }
  EXPECT_GT(moves, 40);
  EXPECT_GT(attacks + uses, 3);
  o.agent_seed = 5;
  EXPECT_NE(RunEpisode(o).actions, a.actions);
}

TEST(ScriptedAgent, RunEpisodeRecordsFramesActionsAndScene) {
  EpisodeOptions o = Options(Setup::kKillCow, AgentKind::kDemo, 171529, 0);
  o.record_frames = true;
  o.steps_after_success = 8;
  const EpisodeRecord r = RunEpisode(o);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.frames.size(), r.actions.size() + 1);
  EXPECT_EQ(r.frames[0].size(), 64u * 64u * 3u);
  EXPECT_EQ(static_cast<int>(r.actions.size()), r.first_success_step + 8);
  EXPECT_EQ(r.agent_name, "demo:kill_cow");
  EXPECT_FALSE(r.initial_scene.entities_faced.empty());
  EXPECT_TRUE(TaskSuccess(Setup::kKillCow, r.counters));
}

TEST(ScriptedAgent, Names) {
  EXPECT_EQ(ParseAgentKind("demo"), AgentKind::kDemo);
  EXPECT_EQ(ParseAgentKind("play"), AgentKind::kPlay);
  EXPECT_EQ(ParseAgentKind("near-miss"), AgentKind::kNearMiss);
  EXPECT_EQ(ParseAgentKind("near_miss"), AgentKind::kNearMiss);
  EXPECT_THROW(ParseAgentKind("expert"), std::invalid_argument);
  EXPECT_EQ(ScriptedAgent(AgentKind::kPlay, Setup::kKillCow, 0).Name(), "play");
  EXPECT_EQ(ScriptedAgent(AgentKind::kNearMiss, Setup::kKillZombie, 0).Name(), "near-miss:kill_zombie");
}

}  // namespace
}  // namespace lift::world
