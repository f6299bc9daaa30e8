// The video-text reward model interface (MineCLIP-shaped) and the tiny
// model this project trains itself (TinyClip).
//
// Contract:
//  * EncodeFrames: uint8 RGB frames [N, h, w, 3] -> per-frame features
//    [N, F]. Frames are independent, so a reward server encodes each frame of
//    a segment once and reuses the features for every window containing it.
//  * EncodeVideo: per-frame features of H-frame windows [B, H, F] (window
//    order oldest first; the last frame is s_{t+1}) -> [B, D], L2-normalized.
//  * EncodeText: instructions -> [B, D], L2-normalized. Any wording is valid
//    input (free LLM text); empty strings encode to a fixed vector.
//  * LogitScale(): exp(logit_scale), the factor of the raw reward
//    score = LogitScale() * cos (the LiFT reference's choice).
//  * content_hash(): identifies architecture + weights; it travels as
//    Reward.reward_model_hash and TaskEmbedding.reward_model_hash.
// All methods run without autograd when called under torch::NoGradGuard
// (callers' responsibility); implementations keep eval mode unless trained.
// A model is used by one thread at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "lift/common/config.h"
#include "reward_config.pb.h"
#include "run_config.pb.h"

namespace lift::reward {

class VideoTextModel {
 public:
  virtual ~VideoTextModel() = default;
  virtual torch::Tensor EncodeFrames(const torch::Tensor& frames_u8) = 0;
  virtual torch::Tensor EncodeVideo(const torch::Tensor& frame_features) = 0;
  virtual torch::Tensor EncodeText(const std::vector<std::string>& texts) = 0;
  virtual double LogitScale() const = 0;
  virtual int window() const = 0;          // H
  virtual int embed_dim() const = 0;       // D
  virtual int frame_features() const = 0;  // F
  virtual int frame_height() const = 0;
  virtual int frame_width() const = 0;
  virtual uint64_t content_hash() const = 0;
  virtual std::string name() const = 0;  // "tiny-clip", "mineclip", ...
};

// Words and hashed features of free text (lower-case ASCII words; each word
// is its own hash bucket plus the buckets of its character trigrams, so an
// unseen word still shares most features with its relatives: "shearing" ~
// "shear", "zombies" ~ "zombie").
std::vector<std::string> TextWords(const std::string& text);
std::vector<int64_t> WordFeatureIds(const std::string& word, int buckets);

struct TinyClipImpl;

// The tiny MineCLIP-shaped model: 4 strided convs per frame, one temporal
// transformer layer over `temporal_frames` frames subsampled from the H
// window (+ learned positions, mean pool and last-minus-first), a hashed
// word/trigram text encoder with a GRU, projections to D, a learned logit
// scale (init ln(1/0.07), clamped to ln 100). See docs/reward.md.
class TinyClip : public VideoTextModel {
 public:
  // Throws std::invalid_argument naming the field on an inconsistent
  // architecture (e.g. window not divisible by temporal_frames).
  TinyClip(const config::VlmArchitecture& arch, int window, uint64_t seed);
  ~TinyClip() override;

  torch::Tensor EncodeFrames(const torch::Tensor& frames_u8) override;
  torch::Tensor EncodeVideo(const torch::Tensor& frame_features) override;
  torch::Tensor EncodeText(const std::vector<std::string>& texts) override;
  double LogitScale() const override;
  int window() const override { return window_; }
  int embed_dim() const override;
  int frame_features() const override;
  int frame_height() const override;
  int frame_width() const override;
  uint64_t content_hash() const override { return content_hash_; }
  std::string name() const override { return "tiny-clip"; }

  // Indices (0..H-1) of the window frames the temporal encoder uses.
  const std::vector<int64_t>& temporal_indices() const { return temporal_indices_; }
  // Raw logit-scale parameter (trainable; LogitScale() = exp(clamped)).
  torch::Tensor logit_scale_param();
  // Auxiliary class head over the video embedding (training only).
  torch::Tensor ClassLogits(const torch::Tensor& video_embeddings);
  void SetNumClasses(int n);

  torch::nn::Module& module();
  void Train(bool on);
  const config::VlmArchitecture& architecture() const { return arch_; }
  // Recomputes content_hash() from the current weights (after training or
  // loading).
  void RehashWeights();

 private:
  config::VlmArchitecture arch_;
  int window_;
  std::vector<int64_t> temporal_indices_;
  std::unique_ptr<TinyClipImpl> impl_;
  uint64_t content_hash_ = 0;
};

// Checkpoints: a lift tensor blob (tensor_blob.h) of every parameter with
// metadata {format, architecture (textproto), window, classes, note,
// storage}. Written atomically. Storage::kHalf stores the float32
// parameters rounded to float16 (half the file; the shipped model files,
// docs/models.md): loading widens them back to float32, so the loaded
// model computes with the rounded weights and has their content hash.
enum class Storage { kFloat32, kHalf };
void SaveTinyClip(TinyClip& model, const std::string& path, const std::string& note = "",
                  Storage storage = Storage::kFloat32);

// Loads a checkpoint. When `expected` is non-null its architecture and
// window must equal the checkpoint's: any difference throws
// std::runtime_error naming the path and every differing field. A corrupt
// file, a wrong format or missing tensors throw as well.
struct ExpectedModel {
  config::VlmArchitecture arch;
  int window = 16;
};
std::unique_ptr<TinyClip> LoadTinyClip(const std::string& path, const ExpectedModel* expected = nullptr);

// The model a process should use for a RewardConfig, by reward.model:
// TINY_CLIP loads the lift checkpoint at `path` (required to exist)
// checking it against reward.architecture / window; MINECLIP loads the
// released MineCLIP checkpoint at `path` with reward.mineclip.vocabulary
// (mineclip.h) on `device` ("cpu" unless the caller is the reward server,
// which passes reward.mineclip.device or its --device flag).
std::unique_ptr<VideoTextModel> LoadRewardModel(const std::string& path, const config::RewardConfig& cfg,
                                                const std::string& device = "cpu");

// The reward-model part of a run config, checked before loading: for
// MINECLIP the checkpoint (reward.model_path) and vocabulary files exist,
// reward.mineclip.device names a usable device, the window fits the
// positional table (1..32), world frames are 160x256 and
// learner.policy.instruction_dim is 512. Throws ConfigError (file:line and
// the reason). Logs a warning when reward.stabilization differs from the
// paper's values for MineCLIP's score scale (a 0.005, b 21, window 50).
void ValidateRewardModelConfig(const config::RunConfig& cfg, const ConfigSource& source);

}  // namespace lift::reward
