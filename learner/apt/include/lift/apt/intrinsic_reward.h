// The APT baselines' intrinsic reward, replacing the reward model's reward
// in the learner. The learner makes one call after assembling an
// iteration's episodes, before PPO:
//
//   auto intrinsic = lift::apt::MakeIntrinsicReward(cfg);   // once; nullptr: VLM reward
//   ...
//   if (intrinsic) intrinsic->Relabel(&episodes);           // per iteration
//
// Relabel overwrites every episode's `rewards` (one value per action) with
// scale * PBE(representation of the frame after the action); `raw_rewards`
// (the reward model's scores) stay as diagnostics. The step's "next
// observation" is frame t+1; the last step of an episode has no next frame
// in the Episode and uses frame L-1. Each step is scored against a particle
// set made of its own iteration's steps and samples of a FIFO buffer of
// earlier iterations' representations (AptConfig: k, particles,
// buffer_size); the iteration's representations enter the buffer after
// scoring. Not thread-safe: call from the learner's training thread.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "eval_config.pb.h"
#include "lift/apt/pbe.h"
#include "lift/common/config.h"

namespace lift::config {
class RunConfig;
}

namespace lift::apt {

// A frozen representation of single frames.
class Representation {
 public:
  virtual ~Representation() = default;
  virtual std::string name() const = 0;
  // uint8 [N,H,W,3] -> float [N, dim()], no grad.
  virtual torch::Tensor Encode(const torch::Tensor& frames_u8) = 0;
  virtual int64_t dim() const = 0;
};

// The VAE encoder mean (`apt`). Throws std::runtime_error naming the path.
std::unique_ptr<Representation> MakeVaeRepresentation(const std::string& vae_path, int encode_chunk = 256);

// What Relabel needs from one episode (lift::ppo::Episode has these fields).
struct EpisodeFrames {
  const uint8_t* observations = nullptr;  // frames * height * width * 3
  int64_t frames = 0;
  int height = 0, width = 0;
  std::vector<float>* rewards = nullptr;  // resized to `frames`, overwritten
};

struct RelabelStats {
  int64_t steps = 0;
  int64_t particles = 0;     // particle set size of the last chunk
  double mean_reward = 0;    // after scale
  double mean_distance = 0;  // mean kNN distance before normalization
  double running_mean = 0;   // normalizer after this iteration
  int64_t buffer = 0;        // buffered representations after this iteration
  double seconds = 0;
};

class IntrinsicReward {
 public:
  // Throws std::invalid_argument on a bad option (MakeIntrinsicReward
  // validates the config first, with file:line).
  IntrinsicReward(std::unique_ptr<Representation> representation, const lift::config::AptConfig& cfg);

  // Works with any episode type that has observations (uint8), height,
  // width, actions and rewards like lift::ppo::Episode.
  template <typename Episode>
  void Relabel(std::vector<Episode>* episodes) {
    std::vector<EpisodeFrames> views;
    views.reserve(episodes->size());
    for (auto& e : *episodes) {
      EpisodeFrames v;
      v.observations = e.observations.data();
      v.height = e.height;
      v.width = e.width;
      const int64_t frame_bytes = static_cast<int64_t>(e.height) * e.width * 3;
      v.frames = frame_bytes > 0 ? static_cast<int64_t>(e.observations.size()) / frame_bytes : 0;
      if (v.frames != static_cast<int64_t>(e.actions.size())) {
        throw std::invalid_argument("apt: episode " + e.task_id + " has " + std::to_string(v.frames) + " frames for " +
                                    std::to_string(e.actions.size()) + " actions");
      }
      v.rewards = &e.rewards;
      views.push_back(v);
    }
    RelabelFrames(views);
  }
  void RelabelFrames(const std::vector<EpisodeFrames>& episodes);

  const RelabelStats& last_stats() const { return stats_; }
  const Representation& representation() const { return *representation_; }
  const lift::config::AptConfig& config() const { return cfg_; }

  // For tests and checkpoints: the normalizer and the buffer.
  const ParticleEntropy& estimator() const { return pbe_; }
  int64_t buffered() const { return buffer_count_; }

 private:
  torch::Tensor SampleOthers(const torch::Tensor& current, int64_t begin, int64_t end, int64_t count);
  void PushBuffer(const torch::Tensor& reps);

  std::unique_ptr<Representation> representation_;
  lift::config::AptConfig cfg_;
  ParticleEntropy pbe_;
  torch::Tensor buffer_;  // [buffer_size, D], ring
  int64_t buffer_count_ = 0;
  int64_t buffer_next_ = 0;
  std::mt19937_64 rng_;
  RelabelStats stats_;
};

// Checks cfg.apt() (errors name the field via `source`, when given) and
// builds the intrinsic reward of the method: nullptr when apt.enabled is
// false (the learner keeps the reward model's reward). Throws ConfigError
// on a bad value, std::runtime_error when the representation cannot load.
void ValidateAptConfig(const lift::config::RunConfig& cfg, const ConfigSource* source = nullptr);
std::unique_ptr<IntrinsicReward> MakeIntrinsicReward(const lift::config::RunConfig& cfg,
                                                     const ConfigSource* source = nullptr);
// apt.vae_path, or <run_dir>/../models/apt_vae.blob when empty.
std::string VaePath(const lift::config::RunConfig& cfg);

}  // namespace lift::apt
