#include "lift/eval/net_policy.h"

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <map>

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include "checkpoint.pb.h"
#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/reward/vlm_tools.h"
#include "run_config.pb.h"

namespace lift::eval {
namespace {
namespace fs = std::filesystem;

lift::config::PolicyConfig Tiny() {
  lift::config::PolicyConfig cfg;
  cfg.set_height(32);
  cfg.set_width(32);
  cfg.set_hidden(32);
  cfg.set_layers(1);
  cfg.set_heads(2);
  cfg.set_context(4);
  cfg.set_instruction_dim(8);
  cfg.set_cnn_width(4);
  return cfg;
}

class NetPolicyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lift_eval_net_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "iter_000003");
    lift::policy::PolicyNet net(Tiny());
    blob_ = (dir_ / "iter_000003" / "policy.blob").string();
    lift::policy::SavePolicy(net, blob_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void WriteManifest(uint64_t hash) {
    lift::checkpoint::CheckpointManifest m;
    m.set_iteration(3);
    auto* f = m.add_files();
    f->set_role("policy");
    f->set_path("policy.blob");
    f->set_content_hash(hash);
    std::string text;
    google::protobuf::TextFormat::PrintToString(m, &text);
    lift::WriteFileAtomic((dir_ / "iter_000003" / "manifest.textproto").string(), text);
    lift::WriteFileAtomic((dir_ / "latest").string(), "iter_000003\n");
  }
  fs::path dir_;
  std::string blob_;
};

// A run's config finds the reward model the run cached by its fingerprint;
// an explicit reward.model_path wins; without either, models/vlm.pt.
TEST_F(NetPolicyTest, RewardModelPathFindsTheRunsCachedModel) {
  lift::config::RunConfig cfg;
  cfg.set_run_dir((dir_ / "runs" / "r1").string());
  const fs::path models = dir_ / "runs" / "models";
  EXPECT_EQ(RewardModelPath(cfg), (models / "vlm.pt").string());
  fs::create_directories(models);
  const fs::path cached = models / ("vlm-" + lift::reward::VlmFingerprint(cfg) + ".pt");
  lift::WriteFileAtomic(cached.string(), "model");
  EXPECT_EQ(RewardModelPath(cfg), cached.string());
  cfg.mutable_reward()->set_model(lift::config::MINECLIP);
  EXPECT_EQ(RewardModelPath(cfg), (models / "vlm.pt").string()) << "MineCLIP is never a cached TinyClip";
  cfg.mutable_reward()->set_model(lift::config::TINY_CLIP);
  cfg.mutable_reward()->mutable_training()->set_world_seeds(cfg.reward().training().world_seeds() + 1);
  EXPECT_EQ(RewardModelPath(cfg), (models / "vlm.pt").string()) << "another recipe, another key";
  cfg.mutable_reward()->set_model_path("elsewhere.pt");
  EXPECT_EQ(RewardModelPath(cfg), "elsewhere.pt");
}

TEST_F(NetPolicyTest, LoadsBlobCheckpointDirAndLatest) {
  auto bytes = lift::ReadFile(blob_);
  ASSERT_TRUE(bytes.ok());
  WriteManifest(lift::Hash64(*bytes));
  EXPECT_EQ(LoadPolicyCheckpoint(blob_).path, blob_);
  auto d = LoadPolicyCheckpoint((dir_ / "iter_000003").string());
  EXPECT_EQ(d.iteration, 3u);
  EXPECT_EQ(d.path, blob_);
  EXPECT_EQ(LoadPolicyCheckpoint(dir_.string()).path, blob_);
  EXPECT_EQ(d.net->instruction_dim(), 8);
}

TEST_F(NetPolicyTest, RejectsHashMismatchAndMissing) {
  WriteManifest(12345);
  EXPECT_THROW(LoadPolicyCheckpoint((dir_ / "iter_000003").string()), std::runtime_error);
  EXPECT_THROW(LoadPolicyCheckpoint((dir_ / "nothing").string()), std::runtime_error);
}

TEST_F(NetPolicyTest, EvaluatesANetworkInTheWorld) {
  auto tasks = DefaultTasks({"milk_cow", "kill_zombie"});
  EvalOptions o;
  o.episodes = 3;
  o.parallel_envs = 2;
  o.max_steps = 12;
  o.world.height = 32;
  o.world.width = 32;
  o.progress = false;
  auto r = Evaluate(NetPolicyFactory(blob_, ZeroEmbeddings(tasks, 8), true, 1, true), tasks, o);
  ASSERT_EQ(r.episodes.size(), 6u);
  for (const auto& e : r.episodes) EXPECT_LE(e.steps, 12);
  EXPECT_GT(r.env_steps, 0);
  // A wrong embedding size is refused, not silently used.
  EXPECT_THROW(Evaluate(NetPolicyFactory(blob_, ZeroEmbeddings(tasks, 5), true, 1, false), tasks, o),
               std::runtime_error);
}

// A rewording nearest its own task's reference instruction is matched; one
// nearer another task's is named with that task.
TEST(MatchWordingsTest, NamesTheNearestReferenceInstruction) {
  const InstructionEmbeddings reference{{"milk_cow", {1, 0, 0}}, {"kill_cow", {0, 1, 0}}, {"kill_zombie", {0, 0, 1}}};
  const InstructionEmbeddings reworded{
      {"milk_cow", {0.9f, 0.1f, 0}}, {"kill_zombie", {0, 0.8f, 0.6f}}, {"collect_logs", {1, 1, 1}}};
  const auto m = MatchWordings(reworded, reference);
  ASSERT_EQ(m.size(), 2u);  // collect_logs has no reference
  EXPECT_EQ(m[0].task, "kill_zombie");
  EXPECT_FALSE(m[0].nearest_is_own());
  EXPECT_EQ(m[0].nearest_task, "kill_cow");
  EXPECT_NEAR(m[0].own_cosine, 0.6, 1e-6);
  EXPECT_NEAR(m[0].nearest_cosine, 0.8, 1e-6);
  EXPECT_EQ(m[1].task, "milk_cow");
  EXPECT_TRUE(m[1].nearest_is_own());
  EXPECT_NEAR(m[1].own_cosine, 0.9 / std::sqrt(0.82), 1e-6);
  EXPECT_THROW(MatchWordings({{"milk_cow", {1, 0}}}, reference), std::invalid_argument);
}

// An episode's sampled actions are keyed by the episode, not by the slot,
// batch, thread or episode count: its GIF (every frame, so every camera
// move) is byte for byte the same whatever the evaluation's layout, and
// another sampling seed changes them.
TEST_F(NetPolicyTest, AnEpisodePlaysTheSameWhateverTheBatching) {
  auto tasks = DefaultTasks({"milk_cow", "kill_zombie"});
  auto gifs = [&](int episodes, int envs, int threads, uint64_t seed, const std::string& name) {
    EvalOptions o;
    o.episodes = episodes;
    o.parallel_envs = envs;
    o.threads = threads;
    o.max_steps = 12;
    o.world.height = 32;
    o.world.width = 32;
    o.progress = false;
    o.record = 2;
    o.gif_dir = (dir_ / name).string();
    auto r = Evaluate(NetPolicyFactory(blob_, ZeroEmbeddings(tasks, 8), true, seed, true), tasks, o);
    std::map<std::string, std::string> out;  // "task/episode" -> GIF bytes
    for (const auto& e : r.episodes) {
      if (e.gif.empty()) continue;
      auto bytes = lift::ReadFile(e.gif);
      EXPECT_TRUE(bytes.ok()) << e.gif;
      out[std::to_string(e.task) + "/" + std::to_string(e.episode)] = bytes.ok() ? *bytes : "";
    }
    return out;
  };
  const auto one_by_one = gifs(2, 1, 1, 5, "a");
  const auto batched = gifs(3, 3, 2, 5, "b");
  const auto reseeded = gifs(2, 1, 1, 6, "c");
  ASSERT_EQ(one_by_one.size(), 4u);
  EXPECT_EQ(one_by_one, batched);
  int differ = 0;
  for (const auto& [key, bytes] : one_by_one) differ += reseeded.at(key) != bytes ? 1 : 0;
  EXPECT_GT(differ, 0);
}

}  // namespace
}  // namespace lift::eval
