// The VAE of the `apt` baseline (LiFT appendix "Baseline Implementation"):
// encoder and decoder of ResNet blocks (two 3x3 conv layers, batch norm after
// each, ELU), 4 stride-2 stages (input S -> S/16), a Gaussian latent of
// latent_channels x S/16 x S/16, MSE reconstruction. Its encoder mean is
// APT's representation. Channel widths are config (eval_config.proto
// AptVaeConfig): the defaults are scaled down from the paper's for a CPU.
//
// File format: tensor blob (lift/common/tensor_blob.h) of every parameter
// and buffer, meta "apt_vae_config" = the AptVaeConfig text it was built
// with, so LoadVae rebuilds the same network.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "eval_config.pb.h"

namespace lift::apt {

class ResBlockImpl : public torch::nn::Module {
 public:
  explicit ResBlockImpl(int channels);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr};
};
TORCH_MODULE(ResBlock);

struct VaeOutput {
  torch::Tensor reconstruction;  // [N,3,S,S] in [0,1]
  torch::Tensor mu, logvar;      // [N,latent,S/16,S/16]
};

struct VaeLoss {
  torch::Tensor total, reconstruction, kl;
};

class VaeImpl : public torch::nn::Module {
 public:
  // Throws std::invalid_argument when input_size is not a multiple of 16 or
  // a width is 0.
  explicit VaeImpl(const lift::config::AptVaeConfig& cfg);
  // uint8 frames [N,H,W,3] -> float [N,3,S,S] in [0,1] (area resize when
  // H,W != S).
  torch::Tensor Preprocess(const torch::Tensor& frames_u8) const;
  VaeOutput forward(const torch::Tensor& x, bool sample);
  // Encoder mean, flattened: [N, representation_dim()].
  torch::Tensor EncodeMean(const torch::Tensor& x);
  VaeLoss Loss(const torch::Tensor& x, const VaeOutput& out) const;
  int64_t representation_dim() const;
  const lift::config::AptVaeConfig& config() const { return cfg_; }

 private:
  lift::config::AptVaeConfig cfg_;
  torch::nn::Sequential encoder_{nullptr}, decoder_{nullptr};
  torch::nn::Conv2d to_latent_{nullptr}, from_latent_{nullptr};
};
TORCH_MODULE(Vae);

void SaveVae(Vae& vae, const std::string& path);
// Throws std::runtime_error naming the path on a missing/corrupt file.
Vae LoadVae(const std::string& path);

// Frames of task-agnostic rollouts for VAE training, uint8 [N,H,W,3].
// policy "play": scripted play (lift::world::ScriptedAgent kPlay) in the 8
// setups on the training world seeds of `training_seed`, round robin.
struct RolloutOptions {
  int rollouts = 48;
  int frame_stride = 2;
  int height = 64, width = 64;
  int max_steps = 200;
  int training_seed = 1;
  uint64_t seed = 11;
};
torch::Tensor CollectPlayFrames(const RolloutOptions& options);
// The frames (each height*width*3 bytes) as one uint8 tensor [N,H,W,3].
torch::Tensor StackFrames(const std::vector<std::vector<uint8_t>>& frames, int height, int width);

struct VaeTrainStats {
  std::vector<double> epoch_loss;            // mean total loss per epoch
  std::vector<double> epoch_reconstruction;  // mean MSE per epoch
  double initial_loss = 0;                   // mean total loss before training (eval mode)
  double final_loss = 0;                     // mean total loss after training (eval mode)
  int64_t frames = 0;
  double seconds = 0;
};
// Adam over `epochs` shuffled passes of `frames` (uint8 [N,H,W,3]);
// on_epoch(epoch, stats) after each epoch (may be empty).
VaeTrainStats TrainVae(Vae& vae, const torch::Tensor& frames,
                       const std::function<void(int, const VaeTrainStats&)>& on_epoch = {});
// Mean loss of the frames in eval mode (no update).
double EvaluateVae(Vae& vae, const torch::Tensor& frames);

}  // namespace lift::apt
