// Scripted demonstrators, near-miss variants, play, RunEpisode.
#include "lift/world/scripted_agent.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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
    EpisodeOptions close = Options(task, AgentKind::kNearMiss, seeds[i], i);
    close.agent_style = AgentStyle::kClose;
    EXPECT_FALSE(RunEpisode(close).success) << SetupName(task) << " close near-miss seed " << seeds[i];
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

// Kill distances (horizontal, to the killed entity, at the blow) and how
// many steps after each kill the agent's camera moved away from the carcass
// direction a watchful demonstrator keeps.
struct KillStats {
  std::vector<float> distances;
  int successes = 0;
  int steps_after_kill = 0;
  int steps_carcass_centred = 0;  // |yaw error| to the carcass < 20 degrees
};

KillStats RunKills(world::Setup task, AgentStyle style, int episodes) {
  KillStats out;
  const auto seeds = EvaluationWorldSeeds(episodes, 1234);
  for (int i = 0; i < episodes; ++i) {
    World w;
    w.Reset(task, seeds[i], i);
    ScriptedAgent agent(AgentKind::kDemo, task, i, style);
    int dead = -1;
    while (!w.done()) {
      std::vector<float> d(w.entities().size());
      for (size_t k = 0; k < d.size(); ++k) {
        d[k] = std::hypot(w.entities()[k].x - w.agent().x, w.entities()[k].z - w.agent().z);
      }
      std::vector<bool> alive_before;
      for (const EntityState& e : w.entities()) alive_before.push_back(e.alive);
      Result<StepResult> r = w.Step(agent.Act(w));
      if (!r.ok()) break;
      for (size_t k = 0; k < d.size() && dead < 0; ++k) {
        if (alive_before[k] && !w.entities()[k].alive) {
          out.distances.push_back(d[k]);
          dead = static_cast<int>(k);
        }
      }
      if (dead >= 0 && !w.entities()[dead].removed()) {
        const EntityState& e = w.entities()[dead];
        const float want = std::atan2(e.x - w.agent().x, e.z - w.agent().z) * 180.0f / 3.14159265f;
        float err = std::fmod(std::fabs(want - w.agent().yaw_deg), 360.0f);
        err = std::min(err, 360.0f - err);
        ++out.steps_after_kill;
        out.steps_carcass_centred += err < 20.0f;
      }
      if (dead >= 0 && w.entities()[dead].removed()) break;
    }
    out.successes += w.Success(task);
  }
  std::sort(out.distances.begin(), out.distances.end());
  return out;
}

// The close style kills from nearer than the watchful demonstrator and does
// not keep the carcass in the middle of the view; it succeeds as often.
TEST(ScriptedAgent, CloseDemonstratorKillsAtPointBlankAndLooksAway) {
  for (world::Setup task : {Setup::kKillCow, Setup::kKillSpider, Setup::kKillZombie}) {
    const KillStats watchful = RunKills(task, AgentStyle::kWatchful, 12);
    const KillStats close = RunKills(task, AgentStyle::kClose, 12);
    ASSERT_GE(close.distances.size(), 6u) << SetupName(task);
    ASSERT_GE(watchful.distances.size(), 6u) << SetupName(task);
    const float close_median = close.distances[close.distances.size() / 2];
    const float watchful_median = watchful.distances[watchful.distances.size() / 2];
    std::printf("%s: kill distance median watchful %.2f close %.2f; successes %d %d; carcass centred %d/%d %d/%d\n",
                SetupName(task).c_str(), watchful_median, close_median, watchful.successes, close.successes,
                watchful.steps_carcass_centred, watchful.steps_after_kill, close.steps_carcass_centred,
                close.steps_after_kill);
    EXPECT_LT(close_median, watchful_median - 0.4f) << SetupName(task);
    EXPECT_GE(close.successes, 10) << SetupName(task);
    EXPECT_GE(watchful.steps_carcass_centred, watchful.steps_after_kill * 8 / 10) << SetupName(task);
    EXPECT_LT(close.steps_carcass_centred, close.steps_after_kill * 8 / 10) << SetupName(task);
  }
  EXPECT_EQ(ScriptedAgent(AgentKind::kDemo, Setup::kKillZombie, 0, AgentStyle::kClose).Name(),
            "demo-close:kill_zombie");
}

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
  EXPECT_EQ(ParseScriptedPolicy("demo-close").kind, AgentKind::kDemo);
  EXPECT_EQ(ParseScriptedPolicy("demo-close").style, AgentStyle::kClose);
  EXPECT_EQ(ParseScriptedPolicy("demo").style, AgentStyle::kWatchful);
  EXPECT_EQ(ParseScriptedPolicy("play").kind, AgentKind::kPlay);
  EXPECT_EQ(ParseScriptedPolicy("near-miss-close").kind, AgentKind::kNearMiss);
  EXPECT_EQ(ParseScriptedPolicy("near-miss-close").style, AgentStyle::kClose);
  EXPECT_THROW(ParseScriptedPolicy("expert"), std::invalid_argument);
  EXPECT_EQ(ScriptedAgent(AgentKind::kPlay, Setup::kKillCow, 0).Name(), "play");
  EXPECT_EQ(ScriptedAgent(AgentKind::kNearMiss, Setup::kKillZombie, 0).Name(), "near-miss:kill_zombie");
}

}  // namespace
}  // namespace lift::world
