// The environment bridge against tests/bridge/test_env.py, a real child
// process: the handshake and its refusals, the action mapping, frames and
// counters, and the faults (a malformed frame, a bridge that dies, hangs or
// sends garbage, one that keeps dying); BatchedRollout and ActorCore over
// it. Every wait is bounded by the bridge's deadlines (timeout_s,
// start_timeout_s) and every loop by a count.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "lift/actors/actor_core.h"
#include "lift/actors/testing.h"
#include "lift/bridge/bridge.h"
#include "lift/common/ports.h"
#include "lift/common/tensor_blob.h"
#include "lift/policy/rollout.h"
#include "lift/policy/testing.h"
#include "lift/tasks/tasks.h"
#include "lift/testing/process.h"
#include "lift/world/action.h"

namespace lift::bridge {
namespace {

using Clock = std::chrono::steady_clock;

std::string TestEnvCommand(const std::string& flags = "") {
  std::string root = testing::Env("LIFT_SOURCE_DIR");
  if (root.empty()) {  // run by hand: this file is <root>/tests/bridge/bridge_test.cc
    root = __FILE__;
    for (int i = 0; i < 3; ++i) root = root.substr(0, root.rfind('/'));
  }
  return "PYTHONPATH=" + testing::BinDir() + "/../python /usr/bin/python3 " + root + "/tests/bridge/test_env.py " +
         flags;
}

std::string TempFile(const std::string& name) {
  static int counter = 0;
  const std::string path =
      ::testing::TempDir() + "/bridge_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + "_" + name;
  std::remove(path.c_str());
  return path;
}

BridgeOptions Options(const std::string& flags = "", int num_envs = 2) {
  BridgeOptions o;
  o.command = TestEnvCommand(flags);
  o.num_envs = num_envs;
  o.height = 16;
  o.width = 16;
  o.max_steps = 50;
  o.timeout_s = 10;
  o.start_timeout_s = 30;
  o.max_restarts = 2;
  return o;
}

std::vector<uint32_t> Expected(uint16_t flat) {
  // tests/bridge/test_env.py's table written out by hand.
  const world::Action a = *world::DecodeAction(flat);
  std::vector<uint32_t> v(6, 0);
  if (a.move == 1) v[0] = 1;
  if (a.move == 2) v[0] = 2;
  if (a.move == 3) v[1] = 1;
  if (a.move == 4) v[1] = 2;
  v[2] = a.jump;
  v[3] = a.yaw;
  v[4] = a.pitch;
  v[5] = a.functional;
  return v;
}

uint16_t Use() { return world::EncodeAction({0, 0, 0, 0, world::kFunctionalUse}); }

TEST(Bridge, HandshakeMapsEveryLiftActionExplicitly) {
  Counters counters;
  BridgeEnvironments envs(Options(), &counters);
  EXPECT_EQ(envs.Name(), "bridge:lift test env");
  ASSERT_EQ(envs.action_table().components(), 6u);
  for (int flat = 0; flat < world::NumActions(); ++flat) {
    ASSERT_EQ(envs.action_table().Map(static_cast<uint16_t>(flat)), Expected(static_cast<uint16_t>(flat)))
        << envs.action_table().Describe(static_cast<uint16_t>(flat));
  }
}

TEST(Bridge, StepsFramesCountersAndScenesOfKEnvs) {
  Counters counters;
  BridgeEnvironments envs(Options(), &counters);
  envs.Reset(0, world::Setup::kMilkCow, 7, 1);
  envs.Reset(1, world::Setup::kShearSheep, 8, 2);
  EXPECT_EQ(envs.scene(0).entities_faced, std::vector<std::string>{"cow"});
  EXPECT_EQ(envs.scene(0).item_in_hand, "bucket");
  EXPECT_EQ(envs.scene(1).item_in_hand, "shears");
  const uint16_t forward_left = world::EncodeAction({world::kMoveForward, 1, world::kYawLeft, 0, 0});
  std::vector<world::EnvOutcome> out;
  envs.Step({Use(), forward_left}, {true, true}, &out);
  ASSERT_TRUE(out[0].stepped && out[1].stepped);
  EXPECT_FALSE(out[0].failed || out[0].terminal || out[0].truncated);
  // The test env writes the action it received into the first bytes.
  for (int k = 0; k < 2; ++k) {
    const std::vector<uint32_t> want = Expected(k == 0 ? Use() : forward_left);
    for (size_t c = 0; c < want.size(); ++c) EXPECT_EQ(envs.frame(k)[c], want[c]) << "env " << k;
  }
  EXPECT_EQ(envs.counters(0).Inventory(world::Item::kMilkBucket), 1);
  EXPECT_EQ(envs.counters(0).UseItem(world::Item::kBucket), 1);
  EXPECT_EQ(envs.counters(1).Inventory(world::Item::kMilkBucket), 0);
  EXPECT_TRUE(world::TaskSuccess(world::Setup::kMilkCow, envs.counters(0)));
  // Only active envs step.
  envs.Step({Use(), Use()}, {false, true}, &out);
  EXPECT_FALSE(out[0].stepped);
  EXPECT_TRUE(out[1].stepped);
  EXPECT_EQ(envs.counters(0).Inventory(world::Item::kMilkBucket), 1);
  EXPECT_EQ(counters.Get("bridge.restarts"), 0u);
}

TEST(Bridge, TheTimeLimitTruncatesEvenIfTheEnvironmentDoesNot) {
  Counters counters;
  BridgeOptions o = Options("", 1);
  o.max_steps = 3;
  BridgeEnvironments envs(o, &counters);
  envs.Reset(0, world::Setup::kMilkCow, 1, 1);
  std::vector<world::EnvOutcome> out;
  for (int i = 0; i < 3; ++i) envs.Step({0}, {true}, &out);
  EXPECT_TRUE(out[0].truncated);
}

TEST(Bridge, SameSeedsGiveTheSameFrames) {
  Counters counters;
  BridgeEnvironments envs(Options(), &counters);
  envs.Reset(0, world::Setup::kKillCow, 3, 9);
  envs.Reset(1, world::Setup::kKillCow, 3, 9);
  std::vector<world::EnvOutcome> out;
  envs.Step({5, 5}, {true, true}, &out);
  EXPECT_EQ(std::vector<uint8_t>(envs.frame(0), envs.frame(0) + 16 * 16 * 3),
            std::vector<uint8_t>(envs.frame(1), envs.frame(1) + 16 * 16 * 3));
}

TEST(Bridge, AMalformedFrameIsDroppedAndCountedAndTheOtherEnvsGoOn) {
  Counters counters;
  BridgeEnvironments envs(Options("--bad-frame-after 1"), &counters);
  envs.Reset(0, world::Setup::kMilkCow, 1, 1);
  envs.Reset(1, world::Setup::kMilkCow, 1, 2);
  std::vector<world::EnvOutcome> out;
  envs.Step({0, 0}, {true, true}, &out);
  envs.Step({Use(), Use()}, {true, true}, &out);  // step 2: env 0's frame is a byte short
  EXPECT_TRUE(out[0].failed);
  EXPECT_FALSE(out[0].stepped);
  EXPECT_TRUE(out[1].stepped);
  EXPECT_EQ(counters.Get("bridge.malformed_frame"), 1u);
  EXPECT_EQ(envs.counters(0).Inventory(world::Item::kMilkBucket), 0);  // the last good one
  EXPECT_EQ(counters.Get("bridge.restarts"), 0u);
  envs.Reset(0, world::Setup::kMilkCow, 1, 3);
  envs.Step({Use(), Use()}, {true, true}, &out);
  EXPECT_TRUE(out[0].stepped && out[1].stepped);
}

// One fault, then a healthy bridge: every running episode is lost, the
// bridge restarts, the next episodes run.
void ExpectRecovery(const std::string& fault, const std::string& counter, double timeout_s) {
  const std::string marker = TempFile("fault");
  Counters counters;
  BridgeOptions o = Options(fault + " --fault-once " + marker);
  o.timeout_s = timeout_s;
  BridgeEnvironments envs(o, &counters);
  envs.Reset(0, world::Setup::kMilkCow, 1, 1);
  envs.Reset(1, world::Setup::kMilkCow, 1, 2);
  std::vector<world::EnvOutcome> out;
  envs.Step({0, 0}, {true, true}, &out);
  ASSERT_TRUE(out[0].stepped);
  const auto start = Clock::now();
  envs.Step({0, 0}, {true, true}, &out);  // the fault
  const double took = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_TRUE(out[0].failed && out[1].failed);
  EXPECT_EQ(counters.Get(counter), 1u) << fault;
  EXPECT_EQ(counters.Get("bridge.restarts"), 1u);
  EXPECT_EQ(envs.restarts(), 1);
  EXPECT_LT(took, timeout_s + 20) << "deadline plus restart";
  envs.Reset(0, world::Setup::kMilkCow, 1, 3);
  envs.Reset(1, world::Setup::kMilkCow, 1, 4);
  for (int i = 0; i < 4; ++i) {
    envs.Step({Use(), 0}, {true, true}, &out);
    ASSERT_TRUE(out[0].stepped && out[1].stepped) << i;
  }
  EXPECT_EQ(envs.counters(0).Inventory(world::Item::kMilkBucket), 4);
  EXPECT_EQ(counters.Get("bridge.restarts"), 1u);
}

TEST(Bridge, ABridgeThatDiesIsRestarted) { ExpectRecovery("--die-after 1", "bridge.died", 10); }
TEST(Bridge, ABridgeThatHangsMeetsTheDeadlineAndIsRestarted) {
  ExpectRecovery("--hang-after 1", "bridge.timeout", 1.5);
}
TEST(Bridge, GarbageInsteadOfAReplyIsMalformedAndRestarts) {
  ExpectRecovery("--garbage-after 1", "bridge.malformed_reply", 10);
}

TEST(Bridge, ABridgeThatKeepsDyingEndsWithAClearError) {
  Counters counters;
  BridgeOptions o = Options("--die-after 0", 1);
  o.max_restarts = 2;
  BridgeEnvironments envs(o, &counters);
  std::vector<world::EnvOutcome> out;
  std::string error;
  for (int attempt = 0; attempt < 5 && error.empty(); ++attempt) {
    try {
      envs.Reset(0, world::Setup::kMilkCow, 1, static_cast<uint64_t>(attempt));
      envs.Step({0}, {true}, &out);
      EXPECT_TRUE(out[0].failed);
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
  }
  EXPECT_NE(error.find("gave up after 2 restarts in a row"), std::string::npos) << error;
  EXPECT_NE(error.find("exit code 3"), std::string::npos) << error;
  EXPECT_EQ(counters.Get("bridge.restarts"), 2u);
  EXPECT_EQ(counters.Get("bridge.died"), 3u);
}

std::string HandshakeError(const BridgeOptions& o) {
  Counters counters;
  try {
    BridgeEnvironments envs(o, &counters);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Bridge, HandshakesTheActorCannotAcceptAreRefusedNamingTheCause) {
  EXPECT_NE(HandshakeError(Options("--version 2")).find("protocol version 2, this actor speaks 1"), std::string::npos);
  EXPECT_NE(HandshakeError(Options("--bad-mapping")).find("yaw is set by two heads (yaw and pitch)"), std::string::npos)
      << HandshakeError(Options("--bad-mapping"));
  EXPECT_NE(HandshakeError(Options("--frame 32x32")).find("frames 32x32, world.height x width is 16x16"),
            std::string::npos);
  BridgeOptions missing = Options();
  missing.command = "/nonexistent/environment";
  missing.start_timeout_s = 10;
  const std::string e = HandshakeError(missing);
  EXPECT_NE(e.find("no hello from '/nonexistent/environment'"), std::string::npos) << e;
  EXPECT_NE(e.find("exit code 127"), std::string::npos) << e;
}

TEST(Bridge, BatchedRolloutStepsBridgedEnvironments) {
  Counters counters;
  const BridgeOptions o = Options();
  policy::RolloutOptions ro;
  ro.num_envs = 2;
  ro.world.height = 16;
  ro.world.width = 16;
  policy::BatchedRollout rollout(policy::PolicyNet(nullptr), ro, std::make_unique<BridgeEnvironments>(o, &counters));
  rollout.Begin(0, world::Setup::kMilkCow, 1, 1, {});
  rollout.Begin(1, world::Setup::kMilkCow, 1, 2, {});
  const auto& steps = rollout.Step(std::vector<uint16_t>{Use(), 0});
  EXPECT_TRUE(steps[0].stepped && steps[1].stepped);
  EXPECT_EQ(steps[0].action, Use());
  EXPECT_EQ(rollout.counters(0).Inventory(world::Item::kMilkBucket), 1);
  EXPECT_EQ(rollout.frame(0)[5], world::kFunctionalUse);
  // A size that is not the environments' is refused.
  ro.world.height = 32;
  EXPECT_THROW(
      policy::BatchedRollout(policy::PolicyNet(nullptr), ro, std::make_unique<BridgeEnvironments>(o, &counters)),
      std::invalid_argument);
}

// Steps per second of K envs, the embedded world against the bridge, with
// the same random actions (a figure for docs/bridge.md; the check is only
// that both run).
TEST(Bridge, ThroughputAgainstTheEmbeddedWorld) {
  constexpr int kEnvs = 4, kSteps = 500;
  auto run = [&](world::Environments& envs) {
    for (int k = 0; k < kEnvs; ++k) envs.Reset(k, world::Setup::kMilkCow, 1, static_cast<uint64_t>(k));
    std::vector<world::EnvOutcome> out;
    std::vector<uint16_t> actions(kEnvs);
    uint32_t x = 12345;
    const auto start = Clock::now();
    int stepped = 0;
    for (int i = 0; i < kSteps; ++i) {
      for (auto& a : actions) a = static_cast<uint16_t>((x = x * 1103515245u + 12345u) >> 16) % world::NumActions();
      envs.Step(actions, std::vector<bool>(kEnvs, true), &out);
      for (int k = 0; k < kEnvs; ++k) {
        stepped += out[k].stepped ? 1 : 0;
        if (out[k].truncated || out[k].terminal) envs.Reset(k, world::Setup::kMilkCow, 1, static_cast<uint64_t>(i));
      }
    }
    return stepped / std::chrono::duration<double>(Clock::now() - start).count();
  };
  world::WorldOptions wo;
  wo.height = 64;
  wo.width = 64;
  world::EmbeddedEnvironments embedded(kEnvs, wo);
  Counters counters;
  BridgeOptions o = Options("", kEnvs);
  o.height = o.width = 64;
  o.max_steps = 200;
  BridgeEnvironments bridged(o, &counters);
  const double e = run(embedded), b = run(bridged);
  std::printf(
      "[ figures  ] %d envs of 64x64, random actions: embedded %.0f env steps/s, bridge to "
      "tests/bridge/test_env.py %.0f env steps/s\n",
      kEnvs, e, b);
  EXPECT_GT(e, 0);
  EXPECT_GT(b, 0);
  EXPECT_EQ(counters.Get("bridge.restarts"), 0u);
}

// socket mode: an environment server started on its own (here by the test),
// the actor connects, and after garbage reconnects to the same server.
TEST(Bridge, ASocketServerIsReconnectedAfterAFailure) {
  const std::string path = TempFile("env.sock");
  const std::string marker = TempFile("socket_fault");
  testing::Child server(
      "test_env",
      {"/bin/sh", "-c", "exec env " + TestEnvCommand("--socket " + path + " --garbage-after 1 --fault-once " + marker)},
      TempFile("server.log"));
  Counters counters;
  BridgeOptions o = Options();
  o.command.clear();
  o.socket = path;  // ConnectUnix retries until start_timeout_s while the server starts
  BridgeEnvironments envs(o, &counters);
  envs.Reset(0, world::Setup::kMilkCow, 1, 1);
  envs.Reset(1, world::Setup::kMilkCow, 1, 2);
  std::vector<world::EnvOutcome> out;
  envs.Step({0, 0}, {true, true}, &out);
  envs.Step({0, 0}, {true, true}, &out);  // garbage
  EXPECT_TRUE(out[0].failed && out[1].failed);
  EXPECT_EQ(counters.Get("bridge.malformed_reply"), 1u);
  EXPECT_EQ(counters.Get("bridge.restarts"), 1u);
  envs.Reset(0, world::Setup::kMilkCow, 1, 3);
  envs.Reset(1, world::Setup::kMilkCow, 1, 4);
  envs.Step({Use(), Use()}, {true, true}, &out);
  EXPECT_TRUE(out[0].stepped && out[1].stepped);
  EXPECT_TRUE(server.Running()) << testing::Tail(server.log());
}

// tools/bridge/minedojo_bridge.py's table (MineDojo itself is not needed to
// build it): valid by the handshake's rules and the paper's mapping.
TEST(Bridge, TheMineDojoAdapterMapsLiftActionsOntoMineDojosNnActionSpace) {
  const std::string out = TempFile("minedojo_space.bin");
  std::string root = testing::Env("LIFT_SOURCE_DIR");
  if (root.empty()) {
    root = __FILE__;
    for (int i = 0; i < 3; ++i) root = root.substr(0, root.rfind('/'));
  }
  const testing::ShellResult r = testing::Shell(
      "PYTHONPATH=" + testing::BinDir() + "/../python:" + root +
      "/tools/bridge /usr/bin/python3 -c "
      "'import minedojo_bridge as m, sys; open(sys.argv[1], \"wb\").write(m.action_space().SerializeToString())' " +
      out);
  ASSERT_EQ(r.rc, 0) << r.out;
  const ActionTable t = ActionTable::FromActionSpace(testing::ReadFile(out));
  ASSERT_EQ(t.components(), 8u);
  EXPECT_EQ(t.Map(world::kNoopAction), (std::vector<uint32_t>{0, 0, 0, 12, 12, 0, 0, 0}));
  const uint16_t forward_jump_left_up_attack =
      world::EncodeAction({world::kMoveForward, 1, world::kYawLeft, world::kPitchUp, world::kFunctionalAttack});
  EXPECT_EQ(t.Map(forward_jump_left_up_attack), (std::vector<uint32_t>{1, 0, 1, 11, 11, 3, 0, 0}))
      << t.Describe(forward_jump_left_up_attack);
  const uint16_t right_down_use =
      world::EncodeAction({world::kMoveRight, 0, world::kYawRight, world::kPitchDown, world::kFunctionalUse});
  EXPECT_EQ(t.Map(right_down_use), (std::vector<uint32_t>{0, 2, 0, 13, 13, 1, 0, 0}));
}

// The actor over the bridge, on in-memory ports (as actors/src/
// actor_core_test.cc): segments as with the embedded world, scenes from the
// environment, and a bridge that dies mid-episode: its episodes are lost
// (nothing more of them is written), counted, their tasks run again, and the
// actor reaches max_episodes.
namespace harness {

config::RunConfig BridgedRun(const std::string& command) {
  config::RunConfig c = actors::testing::SmallRun("bridge-test", /*max_episodes=*/4);
  c.mutable_actor()->mutable_bridge()->set_command(command);
  c.mutable_actor()->mutable_bridge()->set_timeout_s(10);
  c.mutable_actor()->mutable_bridge()->set_start_timeout_s(30);
  return c;
}

struct Harness : actors::testing::ActorTransport {
  explicit Harness(const config::RunConfig& c) : ActorTransport(c) {
    policy::PolicyNet net(policy::testing::TinyConfig());
    PushModel(net);
    weights.Push(MakeWeights(net, 1, 77));
    PushTasks([](const std::string&) { return 0; });
  }
  actors::ActorStats Run() {
    actors::ActorPorts ports{
        models, weights, tasks, embeddings, scenes, trajectories, [] { return true; }, [](const std::string&) {},
        [] {},  counters};
    actors::ActorCore core(cfg, 0, 42, ports, stop);
    return core.Run();
  }
};

}  // namespace harness

TEST(Bridge, TheActorRecoversFromABridgeThatDiesMidEpisode) {
  const std::string marker = TempFile("actor_fault");
  harness::Harness h(harness::BridgedRun(TestEnvCommand("--die-after 3 --fault-once " + marker)));
  const actors::ActorStats stats = h.Run();
  EXPECT_EQ(stats.episodes, 4);
  EXPECT_EQ(h.counters.Get("bridge.died"), 1u);
  EXPECT_EQ(h.counters.Get("bridge.restarts"), 1u);
  EXPECT_EQ(h.counters.Get("dropped.lost_episode"), 2u);  // both envs were mid-episode
  // Written episodes are whole: 6 steps each, numbered segments, a last one.
  std::map<uint64_t, std::vector<wire::Trajectory>> episodes;
  for (const wire::Trajectory& t : h.trajectories.items()) episodes[t.episode_id].push_back(t);
  int whole = 0;
  for (const auto& [id, segments] : episodes) {
    uint32_t steps = 0;
    for (size_t i = 0; i < segments.size(); ++i) {
      EXPECT_EQ(segments[i].segment_index, i) << "episode " << id;
      EXPECT_EQ(segments[i].frames.size(), (segments[i].num_steps + 1) * 16 * 16 * 3u);
      steps += segments[i].num_steps;
    }
    if (segments.back().last_segment) {
      ++whole;
      EXPECT_EQ(steps, 6u) << "episode " << id;
    }
  }
  EXPECT_EQ(whole, 4);
  // The scenes are the environment's (the test env's cow and bucket).
  ASSERT_FALSE(h.scenes.items().empty());
  EXPECT_EQ(h.scenes.items().front().entities_faced, std::vector<std::string>{"cow"});
  EXPECT_EQ(h.scenes.items().front().item_in_hand, "bucket");
}

TEST(Bridge, TheActorExitsWithAClearErrorWhenTheBridgeCannotStart) {
  harness::Harness h(harness::BridgedRun("exit 5"));
  try {
    h.Run();
    ADD_FAILURE() << "the actor ran without its environment";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no hello from 'exit 5'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("exit code 5"), std::string::npos) << e.what();
  }
}
}  // namespace
}  // namespace lift::bridge
