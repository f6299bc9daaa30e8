#include "lift/apt/intrinsic_reward.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <unordered_set>

#include "lift/apt/vae.h"
#include "lift/common/logging.h"
#include "lift/reward/video_text_model.h"
#include "run_config.pb.h"

namespace lift::apt {
namespace {

class VaeRepresentation : public Representation {
 public:
  VaeRepresentation(Vae vae, int chunk) : vae_(std::move(vae)), chunk_(std::max(1, chunk)) { vae_->eval(); }
  std::string name() const override { return "vae"; }
  int64_t dim() const override { return vae_->representation_dim(); }
  torch::Tensor Encode(const torch::Tensor& frames_u8) override {
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> parts;
    const int64_t n = frames_u8.size(0);
    for (int64_t i = 0; i < n; i += chunk_) {
      parts.push_back(vae_->EncodeMean(vae_->Preprocess(frames_u8.slice(0, i, std::min(n, i + chunk_)))));
    }
    if (parts.empty()) return torch::zeros({0, dim()});
    return torch::cat(parts, 0);
  }

 private:
  Vae vae_;
  int chunk_;
};

// The video-text model's per-frame image features (`apt_vlm`).
class VlmRepresentation : public Representation {
 public:
  VlmRepresentation(std::unique_ptr<lift::reward::VideoTextModel> model, int chunk)
      : model_(std::move(model)), chunk_(std::max(1, chunk)) {}
  std::string name() const override { return "vlm:" + model_->name(); }
  int64_t dim() const override { return model_->frame_features(); }
  torch::Tensor Encode(const torch::Tensor& frames_u8) override {
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> parts;
    const int64_t n = frames_u8.size(0);
    for (int64_t i = 0; i < n; i += chunk_) {
      parts.push_back(model_->EncodeFrames(frames_u8.slice(0, i, std::min(n, i + chunk_))).to(torch::kFloat32));
    }
    if (parts.empty()) return torch::zeros({0, dim()});
    return torch::cat(parts, 0);
  }

 private:
  std::unique_ptr<lift::reward::VideoTextModel> model_;
  int chunk_;
};

}  // namespace

std::unique_ptr<Representation> MakeVaeRepresentation(const std::string& vae_path, int encode_chunk) {
  return std::make_unique<VaeRepresentation>(LoadVae(vae_path), encode_chunk);
}

IntrinsicReward::IntrinsicReward(std::unique_ptr<Representation> representation, const lift::config::AptConfig& cfg)
    : representation_(std::move(representation)),
      cfg_(cfg),
      pbe_(PbeOptions{static_cast<int>(cfg.k()), cfg.clip(), cfg.normalize()}),
      rng_(cfg.seed()) {
  if (!representation_) throw std::invalid_argument("apt: no representation");
  if (cfg.particles() < cfg.k()) throw std::invalid_argument("apt: particles must be >= k");
  if (cfg.buffer_size() > 0) buffer_ = torch::zeros({static_cast<int64_t>(cfg.buffer_size()), representation_->dim()});
}

torch::Tensor IntrinsicReward::SampleOthers(const torch::Tensor& current, int64_t begin, int64_t end, int64_t count) {
  const int64_t n = current.size(0);
  const int64_t outside = n - (end - begin);
  const int64_t pool = outside + buffer_count_;
  if (count <= 0 || pool <= 0) return torch::zeros({0, current.size(1)});
  std::vector<int64_t> picks;
  if (pool <= count) {
    picks.resize(pool);
    for (int64_t i = 0; i < pool; ++i) picks[i] = i;
  } else {
    // Floyd's sampling without replacement: O(count), whatever the pool size.
    std::unordered_set<int64_t> chosen;
    for (int64_t j = pool - count; j < pool; ++j) {
      int64_t t = std::uniform_int_distribution<int64_t>(0, j)(rng_);
      if (!chosen.insert(t).second) chosen.insert(j);
    }
    picks.assign(chosen.begin(), chosen.end());
    std::sort(picks.begin(), picks.end());
  }
  std::vector<int64_t> cur_rows, buf_rows;
  for (int64_t p : picks) {
    if (p < outside) {
      cur_rows.push_back(p < begin ? p : p + (end - begin));
    } else {
      buf_rows.push_back(p - outside);
    }
  }
  std::vector<torch::Tensor> parts;
  if (!cur_rows.empty()) {
    parts.push_back(current.index_select(0, torch::tensor(cur_rows, torch::kInt64)));
  }
  if (!buf_rows.empty()) {
    parts.push_back(buffer_.index_select(0, torch::tensor(buf_rows, torch::kInt64)));
  }
  return torch::cat(parts, 0);
}

void IntrinsicReward::PushBuffer(const torch::Tensor& reps) {
  if (!buffer_.defined()) return;
  const int64_t cap = buffer_.size(0);
  torch::Tensor src = reps;
  if (src.size(0) > cap) src = src.slice(0, src.size(0) - cap);  // keep the newest
  for (int64_t i = 0; i < src.size(0);) {
    const int64_t n = std::min(src.size(0) - i, cap - buffer_next_);
    buffer_.slice(0, buffer_next_, buffer_next_ + n).copy_(src.slice(0, i, i + n));
    buffer_next_ = (buffer_next_ + n) % cap;
    buffer_count_ = std::min(cap, buffer_count_ + n);
    i += n;
  }
}

void IntrinsicReward::RelabelFrames(const std::vector<EpisodeFrames>& episodes) {
  const auto start = std::chrono::steady_clock::now();
  torch::NoGradGuard no_grad;
  stats_ = RelabelStats{};
  // The representation of each step's next observation, all episodes stacked.
  std::vector<torch::Tensor> reps;
  for (const auto& e : episodes) {
    if (e.frames <= 0) {
      e.rewards->clear();
      continue;
    }
    auto frames =
        torch::from_blob(const_cast<uint8_t*>(e.observations), {e.frames, e.height, e.width, 3}, torch::kUInt8);
    auto next = torch::arange(1, e.frames + 1, torch::kInt64).clamp_max(e.frames - 1);
    auto enc = representation_->Encode(frames);
    reps.push_back(enc.index_select(0, next));
  }
  if (reps.empty()) return;
  const auto all = torch::cat(reps, 0).to(torch::kFloat32).contiguous();
  const int64_t n = all.size(0);
  const int64_t particles = cfg_.particles();
  const int64_t chunk = std::max<int64_t>(1, particles / 2);
  std::vector<torch::Tensor> rewards;
  double dist_sum = 0;
  for (int64_t b = 0; b < n; b += chunk) {
    const int64_t e = std::min(n, b + chunk);
    auto src = all.slice(0, b, e);
    auto others = SampleOthers(all, b, e, particles - (e - b));
    auto set = torch::cat({src, others}, 0);
    stats_.particles = set.size(0);
    rewards.push_back(pbe_.Reward(src, set) * cfg_.scale());
    dist_sum += pbe_.last_mean_distance() * (e - b);
  }
  const auto r = torch::cat(rewards, 0).contiguous();
  const float* rp = r.data_ptr<float>();
  int64_t offset = 0;
  for (const auto& e : episodes) {
    if (e.frames <= 0) continue;
    e.rewards->assign(rp + offset, rp + offset + e.frames);
    offset += e.frames;
  }
  PushBuffer(all);
  stats_.steps = n;
  stats_.mean_reward = r.mean().item<double>();
  stats_.mean_distance = dist_sum / n;
  stats_.running_mean = pbe_.rms().mean();
  stats_.buffer = buffer_count_;
  stats_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string VaePath(const lift::config::RunConfig& cfg) {
  if (!cfg.apt().vae_path().empty()) return cfg.apt().vae_path();
  return (std::filesystem::path(cfg.run_dir()) / ".." / "models" / "apt_vae.blob").lexically_normal().string();
}

void ValidateAptConfig(const lift::config::RunConfig& cfg, const ConfigSource* source) {
  auto where = [&](const std::string& path) { return source ? source->Where(path) : path; };
  const auto& a = cfg.apt();
  if (a.representation() != "vae" && a.representation() != "vlm") {
    throw ConfigError(where("apt.representation"), "must be \"vae\" or \"vlm\", got \"" + a.representation() + "\"");
  }
  if (a.k() < 1) throw ConfigError(where("apt.k"), "must be >= 1");
  if (a.particles() < a.k()) throw ConfigError(where("apt.particles"), "must be >= apt.k");
  if (!(a.scale() > 0)) throw ConfigError(where("apt.scale"), "must be > 0");
  if (a.clip() < 0) throw ConfigError(where("apt.clip"), "must be >= 0");
  if (a.encode_chunk() < 1) throw ConfigError(where("apt.encode_chunk"), "must be >= 1");
  const auto& v = a.vae();
  if (v.input_size() < 16 || v.input_size() % 16 != 0) {
    throw ConfigError(where("apt.vae.input_size"), "must be a positive multiple of 16");
  }
  if (v.base_channels() < 1) throw ConfigError(where("apt.vae.base_channels"), "must be >= 1");
  if (v.latent_channels() < 1) throw ConfigError(where("apt.vae.latent_channels"), "must be >= 1");
  if (v.beta() < 0) throw ConfigError(where("apt.vae.beta"), "must be >= 0");
  if (!(v.learning_rate() > 0)) throw ConfigError(where("apt.vae.learning_rate"), "must be > 0");
  if (v.epochs() < 1) throw ConfigError(where("apt.vae.epochs"), "must be >= 1");
  if (v.batch_size() < 2) throw ConfigError(where("apt.vae.batch_size"), "must be >= 2 (batch norm)");
  if (v.rollouts() < 1) throw ConfigError(where("apt.vae.rollouts"), "must be >= 1");
  if (v.frame_stride() < 1) throw ConfigError(where("apt.vae.frame_stride"), "must be >= 1");
  if (v.rollout_policy() != "play" && v.rollout_policy() != "prior") {
    throw ConfigError(where("apt.vae.rollout_policy"), "must be \"play\" or \"prior\"");
  }
  if (v.rollout_policy() == "prior" && v.prior_path().empty()) {
    throw ConfigError(where("apt.vae.prior_path"), "needed with rollout_policy \"prior\"");
  }
}

std::unique_ptr<IntrinsicReward> MakeIntrinsicReward(const lift::config::RunConfig& cfg, const ConfigSource* source) {
  ValidateAptConfig(cfg, source);
  if (!cfg.apt().enabled()) return nullptr;
  std::unique_ptr<Representation> rep;
  if (cfg.apt().representation() == "vae") {
    const std::string path = VaePath(cfg);
    if (!std::filesystem::exists(path)) {
      throw std::runtime_error("apt: no VAE at " + path + " (train it first: lift-apt train-vae --config FILE)");
    }
    rep = MakeVaeRepresentation(path, static_cast<int>(cfg.apt().encode_chunk()));
  } else {
    const std::string path =
        !cfg.reward().model_path().empty()
            ? cfg.reward().model_path()
            : (std::filesystem::path(cfg.run_dir()) / ".." / "models" / "vlm.pt").lexically_normal().string();
    if (!std::filesystem::exists(path)) {
      throw std::runtime_error("apt: no video-text model at " + path + " (reward.model_path)");
    }
    rep = std::make_unique<VlmRepresentation>(lift::reward::LoadRewardModel(path, cfg.reward()),
                                              static_cast<int>(cfg.apt().encode_chunk()));
  }
  Log("apt")->info("intrinsic reward: APT in {} space (dim {}), k={} particles={} buffer={} scale={}", rep->name(),
                   rep->dim(), cfg.apt().k(), cfg.apt().particles(), cfg.apt().buffer_size(), cfg.apt().scale());
  return std::make_unique<IntrinsicReward>(std::move(rep), cfg.apt());
}

}  // namespace lift::apt
