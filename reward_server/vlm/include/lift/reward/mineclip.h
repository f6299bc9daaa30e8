// MineCLIP (MineDojo), the "attn" variant the LiFT paper rewards with, as a
// VideoTextModel. See docs/reward.md "MineCLIP" and docs/real_parts.md.
//
// Architecture (official sizes; MineClipArchitecture):
//  * image encoder: CLIP ViT-B/16 over 160x256 frames (10x16 patches + a
//    class token, learned positions [161, 768]), 12 pre-LN blocks of width
//    768 (12 heads, QuickGELU MLP 3072), ln_post on the class token,
//    projection 768 -> 512. Frames are normalized with MineCLIP's
//    statistics (mean 0.3331 0.3245 0.3051, std 0.2439 0.2493 0.2873 after
//    /255); they must already be 160x256 (MineDojo's 360x640 is cropped to
//    columns 32..607 and resized by the environment side, as LiFT does).
//  * temporal encoder (x-transformers 0.27 Encoder, "attn.d2.nh8.glusw"):
//    features + learned positions * 512^-0.5, [attention, GLU-SiLU
//    feed-forward 512 -> 2x2048 -> 512] x 2, pre-LN, final LayerNorm, mean
//    over the H frames.
//  * video adapter: s * v + (1 - s) * MLP(v), s = sigmoid(w), MLP 2 layers
//    512 with ReLU; the text adapter is the identity ("v0-2.t0").
//  * text encoder: CLIP's 12-layer causal transformer of width 512 (8 heads)
//    over 77 BPE tokens, ln_final, the end-of-text token's state, projection
//    512 -> 512.
//  * LogitScale() = exp(logit_scale) of the checkpoint (not clamped).
// EncodeFrames -> [N, 512] image features; EncodeVideo [B, H, 512] -> the
// adapted video embedding, EncodeText -> the text embedding, both
// L2-normalized (MineCLIP's reward head normalizes both before the cosine).
// H may be 1..32 (the positional table); MineCLIP was trained with 16.
//
// Checkpoint: the released attn.pth as is (a torch.save zip of a dict whose
// "state_dict" holds "model."-prefixed tensors; read by torch_checkpoint.h,
// no Python). The towers are stored more than once (image_encoder.* ==
// clip_model.vision_model.* == reward_head.clip_model.vision_model.*,
// clip_model.text_model.* == reward_head.clip_model.text_model.*): one copy
// is used and every other copy present must be equal. Loading throws
// std::runtime_error naming the path and the parameter when a parameter is
// missing, has another shape, or a key is unknown (strict, as MineCLIP's
// load_ckpt(strict=True)); the tokenizer's vocabulary must match the token
// embedding's rows.
//
// Inputs and outputs of the Encode* methods are CPU tensors; the weights
// and the computation live on the configured device. Not thread-safe (one
// caller at a time, as the interface says).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "lift/reward/clip_tokenizer.h"
#include "lift/reward/video_text_model.h"

namespace lift::reward {

// Sizes of the networks. Official() is the released model; tests build
// narrower ones with the same parameter names.
struct MineClipArchitecture {
  int frame_height = 160;
  int frame_width = 256;
  int patch = 16;
  int vision_width = 768;
  int vision_layers = 12;
  int vision_heads = 12;
  int embed_dim = 512;  // image features F = video/text embedding D
  int text_width = 512;
  int text_layers = 12;
  int text_heads = 8;
  int context_length = 77;
  int vocab_size = 49408;
  int temporal_depth = 2;  // attention + feed-forward pairs
  int temporal_heads = 8;
  int temporal_dim_head = 64;
  int temporal_max_len = 32;  // rows of the positional table
  int temporal_ff_mult = 4;
  static MineClipArchitecture Official() { return {}; }
};

// Every parameter the model needs, with its shape, unprefixed canonical
// names (the copies named in the header are extra).
std::vector<std::pair<std::string, std::vector<int64_t>>> MineClipParameterShapes(const MineClipArchitecture& arch);

struct MineClipOptions {
  std::string checkpoint;  // attn.pth
  std::string vocabulary;  // bpe_simple_vocab_16e6.txt.gz
  std::string device = "cpu";
  int frame_batch = 4;  // frames per image-encoder forward
  int window = 16;      // H
  MineClipArchitecture arch = MineClipArchitecture::Official();
};

// "cpu", "cuda", "cuda:N" -> a device; throws std::invalid_argument for a
// malformed name or when this libtorch has no CUDA / no such GPU.
torch::Device ParseTorchDevice(const std::string& name);

class MineClip : public VideoTextModel {
 public:
  // Loads and checks the checkpoint and the vocabulary (see the header).
  explicit MineClip(const MineClipOptions& options);
  ~MineClip() override;

  torch::Tensor EncodeFrames(const torch::Tensor& frames_u8) override;
  torch::Tensor EncodeVideo(const torch::Tensor& frame_features) override;
  torch::Tensor EncodeText(const std::vector<std::string>& texts) override;
  double LogitScale() const override { return logit_scale_; }
  int window() const override { return options_.window; }
  int embed_dim() const override { return options_.arch.embed_dim; }
  int frame_features() const override { return options_.arch.embed_dim; }
  int frame_height() const override { return options_.arch.frame_height; }
  int frame_width() const override { return options_.arch.frame_width; }
  uint64_t content_hash() const override { return content_hash_; }
  std::string name() const override { return "mineclip"; }

  const ClipTokenizer& tokenizer() const { return *tokenizer_; }
  torch::Device device() const { return device_; }
  // The video embedding before the adapter (MineCLIP's encode_video),
  // L2-normalized.
  torch::Tensor EncodeVideoUnadapted(const torch::Tensor& frame_features);

 private:
  struct Weights;
  torch::Tensor Image(const torch::Tensor& x);  // normalized [n,3,h,w] on device -> [n, F]
  torch::Tensor Temporal(const torch::Tensor& x);

  MineClipOptions options_;
  torch::Device device_;
  std::unique_ptr<ClipTokenizer> tokenizer_;
  std::unique_ptr<Weights> w_;
  torch::Tensor causal_mask_;
  torch::Tensor mean_, std_;
  double logit_scale_ = 1.0;
  uint64_t content_hash_ = 0;
};

}  // namespace lift::reward
