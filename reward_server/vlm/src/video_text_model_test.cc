#include "lift/reward/video_text_model.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "lift/common/files.h"
#include "lift/reward/scoring.h"
#include "lift/reward/vlm_tools.h"

namespace lift::reward {
namespace {

config::VlmArchitecture SmallArch() {
  config::VlmArchitecture a;
  a.set_base_channels(4);
  a.set_frame_features(16);
  a.set_embed_dim(8);
  a.set_text_dim(8);
  a.set_text_buckets(512);
  a.set_ff_dim(16);
  a.set_attention_heads(2);
  a.set_temporal_frames(4);
  return a;
}

std::vector<uint8_t> RandomFrames(int n, int h, int w, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> f(static_cast<size_t>(n) * h * w * 3);
  for (auto& v : f) v = static_cast<uint8_t>(rng() & 0xff);
  return f;
}

std::string TempPath(const std::string& name) { return "/tmp/lift_vlm_test_" + std::to_string(getpid()) + "_" + name; }

TEST(TextFeatures, WordsAndTrigrams) {
  EXPECT_EQ(TextWords("Shear the SHEEP!"), (std::vector<std::string>{"shear", "the", "sheep"}));
  EXPECT_TRUE(TextWords("  ,. ").empty());
  const auto a = WordFeatureIds("zombie", 1000);
  const auto b = WordFeatureIds("zombies", 1000);
  ASSERT_EQ(a.size(), 7u);  // word + 6 trigrams of "<zombie>"
  // "zombies" shares every trigram of "zombie" but the last one.
  int shared = 0;
  for (size_t i = 1; i < a.size(); ++i) {
    for (size_t j = 1; j < b.size(); ++j) shared += a[i] == b[j];
  }
  EXPECT_GE(shared, 5);
  for (auto id : b) {
    EXPECT_GE(id, 1);
    EXPECT_LT(id, 1000);
  }
}

TEST(TinyClip, ShapesAndNormalization) {
  torch::NoGradGuard g;
  TinyClip m(SmallArch(), 8, 1);
  EXPECT_EQ(m.temporal_indices(), (std::vector<int64_t>{1, 3, 5, 7}));
  auto frames = RandomFrames(5, 64, 64, 3);
  auto feats = m.EncodeFrames(torch::from_blob(frames.data(), {5, 64, 64, 3}, torch::kUInt8));
  EXPECT_EQ(feats.sizes(), (std::vector<int64_t>{5, 16}));
  auto video = m.EncodeVideo(torch::randn({3, 8, 16}));
  EXPECT_EQ(video.sizes(), (std::vector<int64_t>{3, 8}));
  EXPECT_NEAR(video.norm(2, 1).min().item<float>(), 1.0f, 1e-5);
  auto text = m.EncodeText({"milk a cow", "", "Shear the sheep please now"});
  EXPECT_EQ(text.sizes(), (std::vector<int64_t>{3, 8}));
  EXPECT_NEAR(text.norm(2, 1).max().item<float>(), 1.0f, 1e-5);
  // A text's embedding does not depend on what else is in the batch.
  auto alone = m.EncodeText({"Shear the sheep please now"});
  EXPECT_TRUE(torch::allclose(alone[0], text[2], 1e-5, 1e-6));
  EXPECT_NEAR(m.LogitScale(), 1.0 / 0.07, 1e-3);
  EXPECT_THROW(m.EncodeVideo(torch::randn({3, 7, 16})), std::invalid_argument);
}

TEST(TinyClip, RejectsBadArchitecture) {
  auto a = SmallArch();
  a.set_temporal_frames(3);
  EXPECT_THROW(TinyClip(a, 8, 0), std::invalid_argument);  // 3 does not divide 8
  a = SmallArch();
  a.set_frame_height(60);
  EXPECT_THROW(TinyClip(a, 8, 0), std::invalid_argument);
}

TEST(TinyClip, CheckpointRoundTrip) {
  torch::NoGradGuard g;
  TinyClip m(SmallArch(), 8, 42);
  const std::string path = TempPath("rt.vlm");
  SaveTinyClip(m, path, "test");
  ExpectedModel expected{SmallArch(), 8};
  auto loaded = LoadTinyClip(path, &expected);
  EXPECT_EQ(loaded->content_hash(), m.content_hash());
  auto frames = RandomFrames(9, 64, 64, 5);
  SegmentView seg{frames.data(), 2, 64, 64};
  EXPECT_EQ(ScoreSegment(m, seg, "kill a zombie"), ScoreSegment(*loaded, seg, "kill a zombie"));
  // Another seed is another model with another hash.
  TinyClip other(SmallArch(), 8, 43);
  EXPECT_NE(other.content_hash(), m.content_hash());
  std::remove(path.c_str());
}

// Storage::kHalf: half the file; the loaded model holds exactly the
// float16-rounded weights and scores like the float32 one within rounding.
TEST(TinyClip, HalfPrecisionCheckpointLoadsTheRoundedWeights) {
  torch::NoGradGuard g;
  TinyClip m(SmallArch(), 8, 42);
  const std::string full = TempPath("full.vlm"), half = TempPath("half.vlm");
  SaveTinyClip(m, full);
  SaveTinyClip(m, half, "", Storage::kHalf);
  EXPECT_LT(std::filesystem::file_size(half), std::filesystem::file_size(full) * 6 / 10);
  ExpectedModel expected{SmallArch(), 8};
  auto loaded = LoadTinyClip(half, &expected);
  auto want = m.module().named_parameters(true);
  auto got = loaded->module().named_parameters(true);
  int compared = 0;
  for (const auto& item : got) {
    if (item.key().rfind("class_head.", 0) == 0) continue;  // not saved
    ASSERT_EQ(item.value().scalar_type(), torch::kFloat32) << item.key();
    EXPECT_TRUE(torch::equal(item.value(), want[item.key()].to(torch::kFloat16).to(torch::kFloat32))) << item.key();
    ++compared;
  }
  EXPECT_GT(compared, 0);
  EXPECT_NE(loaded->content_hash(), m.content_hash());  // other weights, other hash
  auto frames = RandomFrames(9, 64, 64, 5);
  SegmentView seg{frames.data(), 2, 64, 64};
  const std::vector<float> a = ScoreSegment(m, seg, "kill a zombie"), b = ScoreSegment(*loaded, seg, "kill a zombie");
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 0.05) << i;
  std::remove(full.c_str());
  std::remove(half.c_str());
}

TEST(TinyClip, MismatchOnLoadNamesTheField) {
  TinyClip m(SmallArch(), 8, 1);
  const std::string path = TempPath("mm.vlm");
  SaveTinyClip(m, path);
  ExpectedModel expected{SmallArch(), 16};
  expected.arch.set_embed_dim(32);
  try {
    LoadTinyClip(path, &expected);
    FAIL() << "mismatch not detected";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("window: checkpoint 8, config 16"), std::string::npos) << what;
    EXPECT_NE(what.find("architecture.embed_dim: checkpoint 8, config 32"), std::string::npos) << what;
  }
  // A corrupted file is refused.
  auto bytes = ReadFile(path);
  ASSERT_TRUE(bytes.ok());
  std::string corrupt = *bytes;
  corrupt[corrupt.size() / 2] ^= 0x5a;
  WriteFileAtomic(path, corrupt);
  EXPECT_THROW(LoadTinyClip(path), std::runtime_error);
  std::remove(path.c_str());
  EXPECT_THROW(LoadTinyClip(path), std::runtime_error);
}

// Text tuning moves the text tower only, deterministically: composed
// rewordings read as their task afterwards, the 8 human instructions keep
// their embeddings, and the video tower stays bit for bit.
TEST(TinyClip, TextTuningMovesOnlyTheTextTowerAndReadsRewordingsAsTheirTask) {
  config::VlmArchitecture arch = SmallArch();
  arch.set_embed_dim(32);
  arch.set_text_dim(32);
  TinyClip a(arch, 16, 3), b(arch, 16, 3);
  std::map<std::string, torch::Tensor> video_before;
  for (const auto& item : a.module().named_parameters(true)) {
    if (item.key().rfind("text_", 0) != 0) video_before[item.key()] = item.value().clone();
  }
  ASSERT_FALSE(video_before.empty());
  const TextTuningResult r = TuneTextTower(a, 150, 3e-3, 11);
  EXPECT_EQ(r.steps, 150);
  // A random-init tower's prototypes are poor (0.44 of chance 0.125 here);
  // tuning must still add much.
  EXPECT_GT(r.composed_r1_after, r.composed_r1_before + 0.15);
  EXPECT_GE(r.min_instruction_cosine, 0.95);
  for (const auto& item : a.module().named_parameters(true)) {
    if (item.key().rfind("text_", 0) == 0) continue;
    EXPECT_TRUE(torch::equal(item.value(), video_before.at(item.key()))) << item.key();
  }
  TuneTextTower(b, 150, 3e-3, 11);
  EXPECT_EQ(a.content_hash(), b.content_hash());
}

// `lift-vlm train` with text tuning writes the file `tune-text` makes of the
// untuned half file: the shipped recipe and the two-step one agree.
TEST(TinyClip, TrainingWithTextTuningEqualsTuningTheSavedModel) {
  config::RewardConfig cfg;
  cfg.set_window(16);
  *cfg.mutable_architecture() = SmallArch();
  auto* t = cfg.mutable_training();
  t->set_steps(3);
  t->set_batch_size(8);
  t->set_world_seeds(1);
  t->set_demo_episodes(1);
  t->set_near_miss_episodes(0);
  t->set_play_episodes(0);
  t->set_cross_task_episodes(0);
  t->set_max_episode_steps(60);
  t->set_data_threads(1);
  t->set_texts_per_batch(8);
  t->set_text_tuning_steps(20);
  TrainOptions o;
  o.half = true;
  o.out_path = TempPath("tuned_in_training.pt");
  const auto tuned = TrainVlm(cfg, o);
  t->set_text_tuning_steps(0);
  o.out_path = TempPath("untuned.pt");
  TrainVlm(cfg, o);
  auto model = LoadTinyClip(o.out_path);
  TuneTextTower(*model, 20, t->text_tuning_learning_rate(), t->seed());
  SaveTinyClip(*model, TempPath("tuned_after.pt"), "", Storage::kHalf);
  EXPECT_EQ(LoadTinyClip(TempPath("tuned_after.pt"))->content_hash(), tuned.content_hash);
  for (const char* f : {"tuned_in_training.pt", "untuned.pt", "tuned_after.pt"}) std::filesystem::remove(TempPath(f));
}

TEST(Scoring, FrameOnceEqualsNaiveAndAnyBatchComposition) {
  torch::NoGradGuard g;
  TinyClip m(SmallArch(), 8, 7);
  const int h = 8;
  std::vector<std::vector<uint8_t>> data;
  std::vector<SegmentView> segs;
  const int steps[] = {5, 1, 12};
  for (int i = 0; i < 3; ++i) {
    data.push_back(RandomFrames(steps[i] + h - 1, 64, 64, 100 + i));
  }
  for (int i = 0; i < 3; ++i) segs.push_back({data[i].data(), steps[i], 64, 64});
  const torch::Tensor all = EncodeSegmentWindows(m, segs, 7);  // chunks straddle segments
  ASSERT_EQ(all.size(0), 18);
  const torch::Tensor naive = EncodeSegmentWindowsNaive(m, segs, 4);
  EXPECT_TRUE(torch::allclose(all, naive, 1e-4, 1e-5)) << (all - naive).abs().max();
  const torch::Tensor naive_used = EncodeSegmentWindowsNaive(m, segs, 3, m.temporal_indices());
  EXPECT_TRUE(torch::allclose(all, naive_used, 1e-4, 1e-5));
  // Each segment alone gives the same rows as inside the batch.
  int64_t off = 0;
  for (int i = 0; i < 3; ++i) {
    const torch::Tensor alone = EncodeSegmentWindows(m, {segs[i]}, 512);
    EXPECT_TRUE(torch::allclose(alone, all.narrow(0, off, steps[i]), 1e-4, 1e-5)) << i;
    off += steps[i];
  }
  // Window alignment: step t's window ends at frame t+H-1; changing only
  // the last frame of segment 0 changes only its last step's score.
  auto changed = data[0];
  const size_t fb = 64 * 64 * 3;
  for (size_t k = 0; k < fb; ++k) changed[(steps[0] + h - 2) * fb + k] ^= 0xff;
  const torch::Tensor a = EncodeSegmentWindows(m, {segs[0]});
  const torch::Tensor b = EncodeSegmentWindows(m, {{changed.data(), steps[0], 64, 64}});
  for (int t = 0; t < steps[0] - 1; ++t) EXPECT_TRUE(torch::allclose(a[t], b[t], 1e-5, 1e-6)) << t;
  EXPECT_FALSE(torch::allclose(a[steps[0] - 1], b[steps[0] - 1], 1e-5, 1e-6));
}

TEST(Scoring, SoftmaxVariant) {
  const torch::Tensor video = torch::nn::functional::normalize(torch::tensor({{1.0f, 0.0f}, {0.0f, 1.0f}}),
                                                               torch::nn::functional::NormalizeFuncOptions().dim(1));
  const torch::Tensor cands = torch::tensor({{1.0f, 0.0f}, {0.0f, 1.0f}});
  const torch::Tensor s = SoftmaxScores(video, cands, 10.0);
  // Row 0 matches the instruction: p = e^10 / (e^10 + 1) - 1/2.
  EXPECT_NEAR(s[0].item<float>(), 1.0 / (1.0 + std::exp(-10.0)) - 0.5, 1e-5);
  EXPECT_FLOAT_EQ(s[1].item<float>(), 0.0f);  // p < 1/N clips to 0
  EXPECT_FLOAT_EQ(SoftmaxScores(video, cands.narrow(0, 0, 1), 10.0)[0].item<float>(), 0.0f);
  const torch::Tensor l = LogitScores(video, cands[0], 10.0);
  EXPECT_FLOAT_EQ(l[0].item<float>(), 10.0f);
  EXPECT_FLOAT_EQ(l[1].item<float>(), 0.0f);
}

}  // namespace
}  // namespace lift::reward
