#include "lift/apt/vae.h"

#include <unistd.h>
#include <filesystem>

#include <gtest/gtest.h>

namespace lift::apt {
namespace {

lift::config::AptVaeConfig TinyConfig() {
  lift::config::AptVaeConfig cfg;
  cfg.set_input_size(32);
  cfg.set_base_channels(4);
  cfg.set_latent_channels(4);
  cfg.set_batch_size(8);
  cfg.set_epochs(12);
  cfg.set_learning_rate(2e-3);
  cfg.set_seed(3);
  return cfg;
}

torch::Tensor TinyFrames() {
  RolloutOptions ro;
  ro.rollouts = 3;
  ro.frame_stride = 1;
  ro.height = 32;
  ro.width = 32;
  ro.max_steps = 16;
  return CollectPlayFrames(ro);
}

TEST(VaeTest, ShapesAndRepresentationDim) {
  Vae vae(TinyConfig());
  auto x = vae->Preprocess(torch::zeros({2, 64, 64, 3}, torch::kUInt8));  // resized to 32
  EXPECT_EQ(x.sizes(), (std::vector<int64_t>{2, 3, 32, 32}));
  auto out = vae->forward(x, false);
  EXPECT_EQ(out.reconstruction.sizes(), x.sizes());
  EXPECT_EQ(out.mu.sizes(), (std::vector<int64_t>{2, 4, 2, 2}));
  EXPECT_EQ(vae->EncodeMean(x).sizes(), (std::vector<int64_t>{2, 16}));
  EXPECT_EQ(vae->representation_dim(), 16);
  auto bad = TinyConfig();
  bad.set_input_size(40);
  EXPECT_THROW(Vae{bad}, std::invalid_argument);
}

TEST(VaeTest, PlayFramesComeFromTheWorld) {
  auto frames = TinyFrames();
  ASSERT_EQ(frames.dim(), 4);
  EXPECT_EQ(frames.size(0), 3 * 17);  // frame after Reset + one per step
  EXPECT_EQ(frames.size(3), 3);
  EXPECT_GT(frames.to(torch::kFloat32).std().item<float>(), 1.0f);  // not blank
}

TEST(VaeTest, TrainingReducesLossAndRoundTrips) {
  auto frames = TinyFrames();
  Vae vae(TinyConfig());
  auto stats = TrainVae(vae, frames);
  ASSERT_EQ(stats.epoch_loss.size(), 12u);
  EXPECT_LT(stats.final_loss, 0.7 * stats.initial_loss)
      << "initial " << stats.initial_loss << " final " << stats.final_loss;
  EXPECT_LT(stats.epoch_loss.back(), stats.epoch_loss.front());

  const std::string path =
      (std::filesystem::temp_directory_path() / ("apt_vae_test_" + std::to_string(::getpid()) + ".blob")).string();
  SaveVae(vae, path);
  Vae loaded = LoadVae(path);
  std::filesystem::remove(path);
  torch::NoGradGuard no_grad;
  vae->eval();
  auto x = vae->Preprocess(frames.slice(0, 0, 4));
  EXPECT_TRUE(torch::allclose(vae->EncodeMean(x), loaded->EncodeMean(x)));
  EXPECT_NEAR(EvaluateVae(loaded, frames), stats.final_loss, 1e-6);
}

TEST(VaeTest, LoadRejectsMissingFile) { EXPECT_THROW(LoadVae("/nonexistent/apt_vae.blob"), std::runtime_error); }

}  // namespace
}  // namespace lift::apt
