#include "lift/apt/vae.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <map>
#include <numeric>
#include <random>
#include <stdexcept>

#include <google/protobuf/text_format.h>

#include "lift/common/check.h"
#include "lift/common/logging.h"
#include "lift/common/tensor_blob.h"
#include "lift/world/scripted_agent.h"

namespace lift::apt {
namespace F = torch::nn::functional;

ResBlockImpl::ResBlockImpl(int channels) {
  auto conv = [&] { return torch::nn::Conv2d(torch::nn::Conv2dOptions(channels, channels, 3).padding(1).bias(false)); };
  conv1_ = register_module("conv1", conv());
  bn1_ = register_module("bn1", torch::nn::BatchNorm2d(channels));
  conv2_ = register_module("conv2", conv());
  bn2_ = register_module("bn2", torch::nn::BatchNorm2d(channels));
}

torch::Tensor ResBlockImpl::forward(const torch::Tensor& x) {
  auto y = F::elu(bn1_(conv1_(x)));
  y = bn2_(conv2_(y));
  return F::elu(x + y);
}

namespace {
constexpr int kStages = 4;

int StageChannels(const lift::config::AptVaeConfig& cfg, int stage) {
  return static_cast<int>(cfg.base_channels()) << stage;
}
}  // namespace

VaeImpl::VaeImpl(const lift::config::AptVaeConfig& cfg) : cfg_(cfg) {
  if (cfg.input_size() < 16 || cfg.input_size() % 16 != 0) {
    throw std::invalid_argument("apt.vae.input_size must be a positive multiple of 16, got " +
                                std::to_string(cfg.input_size()));
  }
  if (cfg.base_channels() == 0 || cfg.latent_channels() == 0) {
    throw std::invalid_argument("apt.vae.base_channels and latent_channels must be > 0");
  }
  encoder_ = torch::nn::Sequential();
  encoder_->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(3, StageChannels(cfg, 0), 3).padding(1)));
  encoder_->push_back(torch::nn::ELU());
  for (int s = 0; s < kStages; ++s) {
    const int c = StageChannels(cfg, s);
    const int next = StageChannels(cfg, std::min(s + 1, kStages - 1));
    encoder_->push_back(ResBlock(c));
    encoder_->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(c, next, 4).stride(2).padding(1)));
    encoder_->push_back(torch::nn::ELU());
  }
  register_module("encoder", encoder_);
  const int top = StageChannels(cfg, kStages - 1);
  to_latent_ =
      register_module("to_latent", torch::nn::Conv2d(torch::nn::Conv2dOptions(top, 2 * cfg.latent_channels(), 1)));
  from_latent_ =
      register_module("from_latent", torch::nn::Conv2d(torch::nn::Conv2dOptions(cfg.latent_channels(), top, 1)));
  decoder_ = torch::nn::Sequential();
  decoder_->push_back(torch::nn::ELU());
  for (int s = kStages - 1; s >= 0; --s) {
    const int c = StageChannels(cfg, s);
    const int next = StageChannels(cfg, std::max(s - 1, 0));
    decoder_->push_back(ResBlock(c));
    decoder_->push_back(torch::nn::ConvTranspose2d(torch::nn::ConvTranspose2dOptions(c, next, 4).stride(2).padding(1)));
    decoder_->push_back(torch::nn::ELU());
  }
  decoder_->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(StageChannels(cfg, 0), 3, 3).padding(1)));
  register_module("decoder", decoder_);
}

torch::Tensor VaeImpl::Preprocess(const torch::Tensor& frames_u8) const {
  if (frames_u8.dim() != 4 || frames_u8.size(3) != 3) {
    throw std::invalid_argument("apt: frames must be uint8 [N,H,W,3]");
  }
  auto x = frames_u8.permute({0, 3, 1, 2}).to(torch::kFloat32).div(255.0);
  const int64_t s = cfg_.input_size();
  if (x.size(2) != s || x.size(3) != s) {
    x = F::interpolate(x, F::InterpolateFuncOptions().size(std::vector<int64_t>{s, s}).mode(torch::kArea));
  }
  return x.contiguous();
}

VaeOutput VaeImpl::forward(const torch::Tensor& x, bool sample) {
  auto h = to_latent_(encoder_->forward(x));
  auto parts = h.chunk(2, 1);
  VaeOutput out;
  out.mu = parts[0];
  out.logvar = parts[1].clamp(-10.0, 10.0);
  auto z = out.mu;
  if (sample) z = out.mu + torch::randn_like(out.mu) * (0.5 * out.logvar).exp();
  out.reconstruction = torch::sigmoid(decoder_->forward(from_latent_(z)));
  return out;
}

torch::Tensor VaeImpl::EncodeMean(const torch::Tensor& x) {
  auto h = to_latent_(encoder_->forward(x));
  return h.chunk(2, 1)[0].flatten(1);
}

VaeLoss VaeImpl::Loss(const torch::Tensor& x, const VaeOutput& out) const {
  VaeLoss loss;
  loss.reconstruction = F::mse_loss(out.reconstruction, x);
  loss.kl = -0.5 * (1 + out.logvar - out.mu.pow(2) - out.logvar.exp()).mean();
  loss.total = loss.reconstruction + cfg_.beta() * loss.kl;
  return loss;
}

int64_t VaeImpl::representation_dim() const {
  const int64_t g = cfg_.input_size() / 16;
  return static_cast<int64_t>(cfg_.latent_channels()) * g * g;
}

void SaveVae(Vae& vae, const std::string& path) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(vae->config(), &text);
  WriteBlobFile(path, EncodeTensors(ModuleParameters(*vae, /*trainable_only=*/false), {{"apt_vae_config", text}}));
}

Vae LoadVae(const std::string& path) {
  std::map<std::string, std::string> meta;
  auto tensors = ReadBlobFile(path, &meta);
  if (!tensors.ok()) {
    throw std::runtime_error("apt: cannot load VAE " + path + ": " + tensors.status().ToString());
  }
  lift::config::AptVaeConfig cfg;
  auto it = meta.find("apt_vae_config");
  if (it == meta.end() || !google::protobuf::TextFormat::ParseFromString(it->second, &cfg)) {
    throw std::runtime_error("apt: " + path + " is not a VAE file (no apt_vae_config meta)");
  }
  Vae vae(cfg);
  Status st = LoadIntoModule(*tensors, vae.get(), /*require_all=*/true);
  if (!st.ok()) throw std::runtime_error("apt: cannot load VAE " + path + ": " + st.ToString());
  vae->eval();
  return vae;
}

torch::Tensor CollectPlayFrames(const RolloutOptions& options) {
  namespace w = lift::world;
  if (options.rollouts < 1 || options.frame_stride < 1) {
    throw std::invalid_argument("apt: rollouts and frame_stride must be >= 1");
  }
  std::vector<std::vector<uint8_t>> kept;
  for (int r = 0; r < options.rollouts; ++r) {
    const w::Setup setup = w::AllSetups()[r % w::kNumSetups];
    const auto& seeds = w::TrainingWorldSeeds(options.training_seed, setup);
    w::EpisodeOptions ep;
    ep.setup = setup;
    ep.task = setup;
    ep.kind = w::AgentKind::kPlay;
    ep.world_seed = seeds[(r / w::kNumSetups) % seeds.size()];
    ep.episode_seed = options.seed * 1000003ULL + r;
    ep.agent_seed = options.seed * 7919ULL + r;
    ep.record_frames = true;
    ep.steps_after_success = -1;
    ep.world.height = options.height;
    ep.world.width = options.width;
    ep.world.max_steps = options.max_steps;
    w::EpisodeRecord rec = w::RunEpisode(ep);
    for (size_t i = 0; i < rec.frames.size(); i += options.frame_stride) {
      kept.push_back(std::move(rec.frames[i]));
    }
  }
  return StackFrames(kept, options.height, options.width);
}

torch::Tensor StackFrames(const std::vector<std::vector<uint8_t>>& frames, int height, int width) {
  const size_t frame_bytes = static_cast<size_t>(height) * width * 3;
  auto out = torch::empty({static_cast<int64_t>(frames.size()), height, width, 3}, torch::kUInt8);
  for (size_t i = 0; i < frames.size(); ++i) {
    LIFT_CHECK(frames[i].size() == frame_bytes);
    std::memcpy(out.data_ptr<uint8_t>() + i * frame_bytes, frames[i].data(), frame_bytes);
  }
  return out;
}

double EvaluateVae(Vae& vae, const torch::Tensor& frames) {
  torch::NoGradGuard no_grad;
  const bool was_training = vae->is_training();
  vae->eval();
  const int64_t n = frames.size(0);
  const int64_t batch = std::max<int64_t>(1, vae->config().batch_size());
  double sum = 0;
  for (int64_t i = 0; i < n; i += batch) {
    auto x = vae->Preprocess(frames.slice(0, i, std::min(n, i + batch)));
    sum += vae->Loss(x, vae->forward(x, /*sample=*/false)).total.item<double>() * x.size(0);
  }
  vae->train(was_training);
  return n > 0 ? sum / n : 0.0;
}

VaeTrainStats TrainVae(Vae& vae, const torch::Tensor& frames,
                       const std::function<void(int, const VaeTrainStats&)>& on_epoch) {
  const auto start = std::chrono::steady_clock::now();
  const auto& cfg = vae->config();
  VaeTrainStats stats;
  stats.frames = frames.size(0);
  if (stats.frames == 0) throw std::invalid_argument("apt: no frames to train the VAE on");
  torch::manual_seed(cfg.seed());
  stats.initial_loss = EvaluateVae(vae, frames);
  torch::optim::Adam opt(vae->parameters(), torch::optim::AdamOptions(cfg.learning_rate()));
  std::mt19937_64 rng(cfg.seed());
  std::vector<int64_t> order(stats.frames);
  std::iota(order.begin(), order.end(), 0);
  const int64_t batch = std::max<int64_t>(2, cfg.batch_size());  // BN needs 2
  vae->train();
  for (uint32_t epoch = 0; epoch < cfg.epochs(); ++epoch) {
    std::shuffle(order.begin(), order.end(), rng);
    double sum = 0, sum_rec = 0;
    int64_t seen = 0;
    for (int64_t i = 0; i + 1 < stats.frames; i += batch) {
      const int64_t end = std::min(stats.frames, i + batch);
      if (end - i < 2) break;
      auto idx = torch::from_blob(order.data() + i, {end - i}, torch::kInt64);
      auto x = vae->Preprocess(frames.index_select(0, idx));
      auto loss = vae->Loss(x, vae->forward(x, /*sample=*/true));
      opt.zero_grad();
      loss.total.backward();
      opt.step();
      sum += loss.total.item<double>() * x.size(0);
      sum_rec += loss.reconstruction.item<double>() * x.size(0);
      seen += x.size(0);
    }
    stats.epoch_loss.push_back(seen ? sum / seen : 0.0);
    stats.epoch_reconstruction.push_back(seen ? sum_rec / seen : 0.0);
    if (on_epoch) on_epoch(static_cast<int>(epoch), stats);
  }
  vae->eval();
  stats.final_loss = EvaluateVae(vae, frames);
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

}  // namespace lift::apt
