#include "lift/learner/episodes.h"

#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "lift/actors/segments.h"
#include "lift/common/files.h"
#include "lift/dds/seq.h"
#include "lift/learner/arrivals.h"
#include "lift/learner/checkpoint.h"

namespace lift::learner {
namespace {

TEST(Episodes, CountersRoundTripThroughTheFlatForm) {
  world::Counters c;
  c.inventory[static_cast<size_t>(world::Item::kMilkBucket)] = 1;
  c.kill_entity[static_cast<size_t>(world::Species::kZombie)] = 2;
  c.mine_block[static_cast<size_t>(world::Block::kLog)] = 3;
  c.use_item[static_cast<size_t>(world::Item::kShears)] = 4;
  auto back = CountersFromFlat(c.Flatten());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(*back == c);
  EXPECT_TRUE(world::TaskSuccess(world::Setup::kMilkCow, *back));
  EXPECT_FALSE(CountersFromFlat({1, 2, 3}).ok());
}

// A segment from the actors' builder, through the DDS sample, to the
// learner's Segment: the observations are s_first .. s_{first+T-1}.
TEST(Episodes, SegmentFromWireTakesThePolicyObservations) {
  constexpr int kH = 2, kW = 2, kWindow = 4;
  const size_t frame = kH * kW * 3;
  actors::SegmentBuilder b(1, kH, kW, kWindow, 3);
  std::vector<uint8_t> f(frame, 0);
  b.BeginEpisode(9, "milk_cow/1", f.data());
  std::vector<actors::SegmentData> out;
  for (int t = 0; t < 5; ++t) {
    std::fill(f.begin(), f.end(), static_cast<uint8_t>(t + 1));
    for (auto& s : b.Step(static_cast<uint16_t>(t), 0, 0, 0, t == 4 ? 2 : 0, f.data())) {
      out.push_back(std::move(s));
    }
  }
  out.push_back(b.EndEpisode(0));
  ASSERT_EQ(out.size(), 2u);
  for (const auto& s : out) {
    const uint32_t steps = s.num_steps, first = s.first_step;
    Segment seg = SegmentFromWire(wire::FromSample(wire::ToSample(s).sample));  // the real hop
    ASSERT_EQ(seg.observations.size(), steps * frame);
    for (uint32_t i = 0; i < steps; ++i) {
      EXPECT_EQ(seg.observations[i * frame], first + i) << "step " << first + i;
    }
  }
}

TEST(Episodes, MakePpoEpisodeStabilizesAndChecksSuccess) {
  JoinedEpisode e;
  e.task_id = "milk_cow/1";
  e.height = 1;
  e.width = 1;
  e.observations.assign(4 * 3, 0);
  e.actions = {0, 1, 2, 3};
  e.log_probs = {-1, -1, -1, -1};
  e.values = {0, 0, 0, 0};
  e.raw_rewards = {10, 30, 20, 40};
  e.truncated = true;
  world::Counters c;
  c.inventory[static_cast<size_t>(world::Item::kMilkBucket)] = 1;
  e.success_counters = c.Flatten();
  reward::StabilizationOptions o;
  o.a = 0.5;
  o.b = 12;
  o.window = 2;
  const auto expected = reward::StabilizeEpisode(e.raw_rewards, o);
  ppo::Episode p = MakePpoEpisode(std::move(e), std::vector<float>(4, 0.5f), o);
  EXPECT_EQ(p.rewards, expected);
  EXPECT_EQ(p.raw_rewards, (std::vector<float>{10, 30, 20, 40}));
  EXPECT_TRUE(p.success);
  EXPECT_TRUE(p.truncated);
  EXPECT_EQ(p.instruction.size(), 4u);
}

config::PolicyConfig TinyPolicy() {
  config::PolicyConfig pc;
  pc.set_height(16);
  pc.set_width(16);
  pc.set_hidden(16);
  pc.set_layers(1);
  pc.set_heads(2);
  pc.set_context(4);
  pc.set_adapter_factor(4);
  pc.set_instruction_dim(8);
  pc.set_cnn_width(2);
  return pc;
}

TEST(Checkpoint, WriteThenLoadLatestRestoresEverything) {
  const std::string dir = ::testing::TempDir() + "/lift_ckpt_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  policy::PolicyNet net(TinyPolicy());
  // Make the trainable part non-trivial so the round trip is visible.
  {
    torch::NoGradGuard g;
    for (auto& p : net->TrainableParameters()) p.uniform_(-0.1, 0.1);
  }
  config::PpoConfig ppo_cfg;
  ppo::PpoTrainer trainer(net, ppo_cfg);
  CheckpointState st;
  st.run_id = "t";
  st.iteration = 7;
  st.policy_version = 7;
  st.env_steps = 1234;
  st.kl_coefficient = trainer.kl_coefficient();
  for (uint64_t it : {5u, 6u, 7u}) {
    st.iteration = it;
    WriteCheckpoint(dir, st, net, trainer, 2);
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/iter_000005"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/iter_000006"));
  auto loaded = LoadLatestCheckpoint(dir);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->state.iteration, 7u);
  EXPECT_EQ(loaded->state.policy_version, 7u);
  EXPECT_EQ(loaded->state.env_steps, 1234u);
  auto a = net->TrainableNamed();
  auto b = loaded->net->TrainableNamed();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first);
    EXPECT_TRUE(torch::equal(a[i].second, b[i].second)) << a[i].first;
  }
  ppo::PpoTrainer resumed(loaded->net, ppo_cfg);
  EXPECT_NO_THROW(resumed.Load(loaded->path));
  // A corrupted latest is passed over for the older kept one; when none
  // verifies, the latest's failure names the file.
  const auto corrupt = [](const std::string& path) {
    std::string bytes = *ReadFile(path + "/policy.blob");
    bytes[bytes.size() / 2] ^= 0x5a;
    WriteFileAtomic(path + "/policy.blob", bytes);
  };
  corrupt(loaded->path);
  auto older = LoadLatestCheckpoint(dir);
  ASSERT_TRUE(older.ok()) << older.status().ToString();
  EXPECT_EQ(older->state.iteration, 6u);
  corrupt(older->path);
  auto bad = LoadLatestCheckpoint(dir);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("iter_000007/policy.blob"), std::string::npos) << bad.status().message();
  EXPECT_TRUE(LoadLatestCheckpoint(dir + "/nothing").status().IsNotFound());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lift::learner
