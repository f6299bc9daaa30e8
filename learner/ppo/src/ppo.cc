#include "lift/ppo/ppo.h"
#include "lift/common/compute_threads.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "lift/common/check.h"
#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/tensor_blob.h"
#include "lift/world/action.h"

namespace lift::ppo {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr int64_t kEncodeChunk = 256;  // frames per no-grad encoder call

std::string Exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

}  // namespace

Status ValidatePpoConfig(const lift::config::PpoConfig& c) {
  auto bad = [](const char* field, const char* why) {
    return Status::InvalidArgument(std::string(field) + ": " + why);
  };
  if (!(c.clip() > 0 && c.clip() < 1)) return bad("clip", "must be in (0, 1)");
  if (!(c.learning_rate() > 0 && c.learning_rate() < 1)) return bad("learning_rate", "must be in (0, 1)");
  if (c.max_epochs() < 1 || c.max_epochs() > 100) return bad("max_epochs", "must be in 1..100");
  if (c.minibatch() < 1) return bad("minibatch", "must be >= 1");
  if (!(c.target_kl() > 0)) return bad("target_kl", "must be > 0");
  if (!(c.value_loss_scale() >= 0)) return bad("value_loss_scale", "must be >= 0");
  if (!(c.gamma() >= 0 && c.gamma() <= 1)) return bad("gamma", "must be in [0, 1]");
  if (!(c.gae_lambda() >= 0 && c.gae_lambda() <= 1)) return bad("gae_lambda", "must be in [0, 1]");
  if (!(c.kl_prior_coefficient() >= 0)) return bad("kl_prior_coefficient", "must be >= 0");
  if (!(c.kl_prior_decay() > 0 && c.kl_prior_decay() <= 1)) return bad("kl_prior_decay", "must be in (0, 1]");
  if (!(c.entropy_coefficient() >= 0)) return bad("entropy_coefficient", "must be >= 0");
  if (!(c.max_grad_norm() >= 0)) return bad("max_grad_norm", "must be >= 0");
  if (c.segment() < 1) return bad("segment", "must be >= 1");
  if (!(c.behaviour_weight_clip() >= 0)) return bad("behaviour_weight_clip", "must be >= 0");
  if (c.behaviour_weight_clip() > 0 && !c.recompute_old_policy()) {
    return bad("behaviour_weight_clip", "needs recompute_old_policy (it weights by pi_start / pi_behaviour)");
  }
  return Status::Ok();
}

// Everything an iteration needs, computed once per Update.
struct PpoTrainer::Prepared {
  struct Segment {
    int episode;
    int64_t first;  // first token (context before the loss steps)
    int64_t begin;  // first loss step
    int64_t end;    // one past the last loss step
  };
  std::vector<torch::Tensor> frames;                           // uint8 [L,H,W,3] views of the observations
  std::vector<torch::Tensor> features;                         // [L,hidden]; undefined when the encoder trains
  std::vector<torch::Tensor> instruction;                      // [D]
  std::vector<torch::Tensor> actions;                          // int64 [L]
  std::vector<torch::Tensor> old_log_prob, advantage, target;  // [L]
  std::vector<torch::Tensor> behaviour_weight;                 // [L], behaviour_weight_clip > 0 only
  std::vector<std::vector<torch::Tensor>> prior_log_probs;     // per head [L,n]
  std::vector<Segment> segments;
  int64_t steps = 0;
};

struct PpoTrainer::Minibatch {
  torch::Tensor features;  // [B,T,hidden] (computed with grad when the encoder trains)
  torch::Tensor frames;    // uint8 [B,T,H,W,3], only when the encoder trains
  torch::Tensor valid;     // bool [B,T]
  torch::Tensor mask;      // float [B,T]: loss steps
  torch::Tensor instruction, actions, old_log_prob, advantage, target;
  torch::Tensor behaviour_weight;  // [B,T], behaviour_weight_clip > 0 only
  std::vector<torch::Tensor> prior_log_probs;
  int64_t samples = 0;
};

PpoTrainer::PpoTrainer(lift::policy::PolicyNet net, const lift::config::PpoConfig& cfg)
    : net_(std::move(net)), cfg_(cfg), kl_coefficient_(cfg.kl_prior_coefficient()) {
  if (Status s = ValidatePpoConfig(cfg); !s.ok()) throw std::invalid_argument("ppo." + s.message());
  optimizer_ =
      std::make_unique<torch::optim::Adam>(net_->TrainableParameters(), torch::optim::AdamOptions(cfg.learning_rate()));
}

PpoTrainer::~PpoTrainer() = default;

struct PreparedEpisode {
  uint64_t content = 0;                        // EpisodeContent of the episode it was made from
  int64_t iteration = 0;                       // the trainer's update count when it was made
  torch::Tensor features;                      // [L,hidden]; undefined when the encoder trains
  std::vector<torch::Tensor> prior_log_probs;  // per head [L,n]; empty without the KL term
  torch::Tensor old_log_prob;                  // [L], recompute_old_policy only
  std::vector<float> values;                   // L, recompute_old_policy only
};

namespace {

// What the preparation reads of an episode: frames, actions, instruction.
uint64_t EpisodeContent(const Episode& e) {
  Hasher h;
  const int64_t len = e.length();
  h.Update(&len, sizeof(len));
  h.Update(e.observations.data(), e.observations.size());
  h.Update(e.actions.data(), e.actions.size() * sizeof(e.actions[0]));
  h.Update(e.instruction.data(), e.instruction.size() * sizeof(e.instruction[0]));
  return h.Digest();
}

}  // namespace

PreparedEpisodePtr PpoTrainer::PrepareOne(const Episode& e, const torch::Tensor& frames, uint64_t content) {
  torch::NoGradGuard no_grad;
  auto out = std::make_shared<PreparedEpisode>();
  out->content = content;
  out->iteration = iteration_;
  const int64_t len = e.length();
  const bool kl_on = !net_->no_prior();
  torch::Tensor feats;
  if (kl_on || cfg_.recompute_old_policy() || !net_->encoder_trainable()) {
    std::vector<torch::Tensor> chunks;
    for (int64_t s = 0; s < len; s += kEncodeChunk) {
      chunks.push_back(net_->EncodeFrames(frames.slice(0, s, std::min(len, s + kEncodeChunk))));
    }
    feats = torch::cat(chunks, 0);
  }
  if (!net_->encoder_trainable()) out->features = feats;
  // One full-episode pass: the banded mask gives every step exactly the
  // memory the actor had.
  auto seq = feats.defined() ? feats.unsqueeze(0) : torch::Tensor();
  auto tau = torch::tensor(e.instruction).unsqueeze(0);
  if (kl_on) {
    auto prior = net_->Forward(seq, tau, /*use_adapters=*/false);
    for (auto& l : prior.logits) out->prior_log_probs.push_back(torch::log_softmax(l.squeeze(0), -1));
  }
  if (cfg_.recompute_old_policy()) {
    std::vector<int64_t> acts(e.actions.begin(), e.actions.end());
    auto cur = net_->Forward(seq, tau, /*use_adapters=*/true);
    out->old_log_prob = lift::policy::ActionLogProb(cur, torch::tensor(acts).unsqueeze(0)).squeeze(0);
    auto v = cur.value.squeeze(0).contiguous();
    out->values.assign(v.data_ptr<float>(), v.data_ptr<float>() + len);
  }
  return out;
}

bool PpoTrainer::StillValid(const PreparedEpisode& ahead, uint64_t content) const {
  if (ahead.content != content) return false;
  // The prior and a frozen encoder never change; the adapters do, per update.
  const bool reads_trainable = cfg_.recompute_old_policy() || net_->encoder_trainable();
  return !reads_trainable || ahead.iteration == iteration_;
}

PreparedEpisodePtr PpoTrainer::PrepareEpisode(const Episode& e, int threads) {
  const auto& pc = net_->config();
  const int h = int(pc.height()), w = int(pc.width());
  if (Status s = ValidateEpisode(e, net_->instruction_dim(), h, w); !s.ok()) throw std::invalid_argument(s.message());
  struct Restore {
    lift::policy::PolicyNet& net;
    int threads = lift::ComputeThreads();
    int blas_threads = lift::BlasThreads();
    ~Restore() {
      lift::SetComputeThreads(threads, blas_threads);
      net->eval();
    }
  } restore{net_};
  if (threads <= 0) threads = prepare_threads_;
  if (threads > 0) lift::SetComputeThreads(threads);
  net_->train();  // the mode Update prepares in
  auto frames = torch::from_blob(const_cast<uint8_t*>(e.observations.data()), {e.length(), h, w, 3}, torch::kUInt8);
  return PrepareOne(e, frames, EpisodeContent(e));
}

std::unique_ptr<PpoTrainer::Prepared> PpoTrainer::Prepare(const std::vector<Episode>& episodes,
                                                          const std::vector<PreparedEpisodePtr>& ahead,
                                                          UpdateStats* stats) {
  if (episodes.empty()) throw std::invalid_argument("PPO update without episodes");
  if (!ahead.empty() && ahead.size() != episodes.size()) {
    throw std::invalid_argument("PPO update: " + std::to_string(ahead.size()) + " preparations for " +
                                std::to_string(episodes.size()) + " episodes");
  }
  const auto& pc = net_->config();
  const int h = int(pc.height()), w = int(pc.width());
  for (const Episode& e : episodes) {
    if (Status s = ValidateEpisode(e, net_->instruction_dim(), h, w); !s.ok()) {
      throw std::invalid_argument(s.message());
    }
  }
  auto p = std::make_unique<Prepared>();
  torch::NoGradGuard no_grad;
  const bool kl_on = !net_->no_prior();
  std::vector<std::vector<float>> values(episodes.size());
  double weight_sum = 0;
  int64_t truncated = 0;
  for (size_t i = 0; i < episodes.size(); ++i) {
    const Episode& e = episodes[i];
    const int64_t len = e.length();
    p->frames.push_back(torch::from_blob(const_cast<uint8_t*>(e.observations.data()), {len, h, w, 3}, torch::kUInt8));
    p->instruction.push_back(torch::tensor(e.instruction));
    std::vector<int64_t> acts(e.actions.begin(), e.actions.end());
    p->actions.push_back(torch::tensor(acts));
    const PreparedEpisode* pre = ahead.empty() ? nullptr : ahead[i].get();
    PreparedEpisodePtr own;
    if (pre != nullptr && StillValid(*pre, EpisodeContent(e))) {
      ++stats->prepared_ahead;
    } else {
      own = PrepareOne(e, p->frames.back(), 0);
      pre = own.get();
    }
    p->features.push_back(pre->features);
    if (kl_on) p->prior_log_probs.push_back(pre->prior_log_probs);
    if (cfg_.recompute_old_policy()) {
      p->old_log_prob.push_back(pre->old_log_prob);
      values[i] = pre->values;
      if (cfg_.behaviour_weight_clip() > 0) {
        auto w = (pre->old_log_prob - torch::tensor(e.behaviour_log_probs)).exp();
        truncated += w.gt(cfg_.behaviour_weight_clip()).sum().item<int64_t>();
        w = w.clamp_max(cfg_.behaviour_weight_clip());
        weight_sum += w.sum().item<double>();
        p->behaviour_weight.push_back(w);
      }
    } else {
      p->old_log_prob.push_back(torch::tensor(e.behaviour_log_probs));
      values[i] = e.values;
    }
    p->steps += len;
  }
  if (!p->behaviour_weight.empty()) {
    stats->behaviour_weight = weight_sum / double(p->steps);
    stats->behaviour_weight_truncated = double(truncated) / double(p->steps);
  }
  // GAE per episode, then advantages normalised over the whole iteration
  // (minibatches are contiguous segments, so per-minibatch statistics would
  // mostly measure which episodes landed together).
  BatchGae gae = ComputeBatchGae(episodes, &values, cfg_.gamma(), cfg_.gae_lambda(), cfg_.normalize_advantages());
  stats->explained_variance = gae.explained_variance;
  stats->no_reward = gae.no_reward;
  for (size_t i = 0; i < episodes.size(); ++i) {
    p->advantage.push_back(torch::tensor(gae.advantages[i]));
    p->target.push_back(torch::tensor(gae.returns[i]));
  }
  // Segments of `segment` loss steps, each with the receptive field of
  // context in front (clamped at the episode start).
  const int64_t seg = cfg_.segment();
  const int64_t field = net_->receptive_field();
  for (size_t i = 0; i < episodes.size(); ++i) {
    const int64_t len = episodes[i].length();
    for (int64_t b = 0; b < len; b += seg) {
      p->segments.push_back({int(i), std::max<int64_t>(0, b - field), b, std::min(len, b + seg)});
    }
  }
  return p;
}

std::vector<std::vector<int>> PpoTrainer::Schedule(const Prepared& p, std::mt19937_64* rng) const {
  std::vector<int> order(p.segments.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = int(i);
  // Fisher-Yates with our own draws: identical on every standard library.
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[(*rng)() % i]);
  const size_t per = std::max<size_t>(1, cfg_.minibatch() / cfg_.segment());
  std::vector<std::vector<int>> batches;
  for (size_t i = 0; i < order.size(); i += per) {
    batches.emplace_back(order.begin() + i, order.begin() + std::min(order.size(), i + per));
  }
  return batches;
}

PpoTrainer::Minibatch PpoTrainer::Build(const Prepared& p, const std::vector<int>& segments) const {
  Minibatch mb;
  const int64_t b = int64_t(segments.size());
  int64_t t = 0;
  for (int s : segments) t = std::max(t, p.segments[s].end - p.segments[s].first);
  const auto& pc = net_->config();
  const bool encode = net_->encoder_trainable();
  const int64_t hidden = net_->hidden();
  if (encode) {
    mb.frames = torch::zeros({b, t, int64_t(pc.height()), int64_t(pc.width()), 3}, torch::kUInt8);
  } else {
    mb.features = torch::zeros({b, t, hidden});
  }
  mb.valid = torch::zeros({b, t}, torch::kBool);
  mb.mask = torch::zeros({b, t});
  mb.instruction = torch::empty({b, int64_t(net_->instruction_dim())});
  mb.actions = torch::zeros({b, t}, torch::kInt64);
  mb.old_log_prob = torch::zeros({b, t});
  mb.advantage = torch::zeros({b, t});
  mb.target = torch::zeros({b, t});
  const bool weighted = !p.behaviour_weight.empty();
  if (weighted) mb.behaviour_weight = torch::zeros({b, t});
  const bool kl_on = !p.prior_log_probs.empty();
  if (kl_on) {
    for (auto& lp : p.prior_log_probs[0]) mb.prior_log_probs.push_back(torch::zeros({b, t, lp.size(1)}));
  }
  for (int64_t r = 0; r < b; ++r) {
    const auto& s = p.segments[segments[r]];
    const int64_t n = s.end - s.first, o = t - n;  // rows are padded at the front
    const int64_t lo = o + (s.begin - s.first);
    if (encode) {
      mb.frames[r].slice(0, o, t).copy_(p.frames[s.episode].slice(0, s.first, s.end));
    } else {
      mb.features[r].slice(0, o, t).copy_(p.features[s.episode].slice(0, s.first, s.end));
    }
    mb.valid[r].slice(0, o, t).fill_(true);
    mb.mask[r].slice(0, lo, t).fill_(1.f);
    mb.instruction[r].copy_(p.instruction[s.episode]);
    mb.actions[r].slice(0, o, t).copy_(p.actions[s.episode].slice(0, s.first, s.end));
    mb.old_log_prob[r].slice(0, o, t).copy_(p.old_log_prob[s.episode].slice(0, s.first, s.end));
    mb.advantage[r].slice(0, o, t).copy_(p.advantage[s.episode].slice(0, s.first, s.end));
    mb.target[r].slice(0, o, t).copy_(p.target[s.episode].slice(0, s.first, s.end));
    if (weighted) {
      mb.behaviour_weight[r].slice(0, o, t).copy_(p.behaviour_weight[s.episode].slice(0, s.first, s.end));
    }
    if (kl_on) {
      for (size_t k = 0; k < mb.prior_log_probs.size(); ++k) {
        mb.prior_log_probs[k][r].slice(0, o, t).copy_(p.prior_log_probs[s.episode][k].slice(0, s.first, s.end));
      }
    }
    mb.samples += s.end - s.begin;
  }
  return mb;
}

void PpoTrainer::SetPhaseThreads(int prepare_threads, int epoch_threads, int epoch_blas_threads) {
  prepare_threads_ = std::max(0, prepare_threads);
  epoch_threads_ = std::max(0, epoch_threads);
  epoch_blas_threads_ = std::max(0, epoch_blas_threads);
}

UpdateStats PpoTrainer::Update(const std::vector<Episode>& episodes) { return Update(episodes, {}); }

UpdateStats PpoTrainer::Update(const std::vector<Episode>& episodes, const std::vector<PreparedEpisodePtr>& ahead) {
  const auto start = Clock::now();
  UpdateStats stats;
  stats.kl_coefficient = net_->no_prior() ? 0.0 : kl_coefficient_;
  net_->train();
  // Threads per phase; the process's own count comes back on every exit.
  struct ThreadsRestore {
    int saved = lift::ComputeThreads();
    int saved_blas = lift::BlasThreads();
    ~ThreadsRestore() { lift::SetComputeThreads(saved, saved_blas); }
  } restore;
  if (prepare_threads_ > 0) lift::SetComputeThreads(prepare_threads_);
  auto prepared = Prepare(episodes, ahead, &stats);
  if (epoch_threads_ > 0) lift::SetComputeThreads(epoch_threads_, epoch_blas_threads_);
  stats.encode_seconds = Since(start);
  stats.steps = prepared->steps;
  const auto& pr = *prepared;
  std::mt19937_64 rng(lift::Hash64(std::to_string(cfg_.seed()) + ":" + std::to_string(iteration_)));
  auto params = net_->TrainableParameters();
  // What to roll back to: an update that leaves a non-finite parameter or
  // optimizer moment (a numerical blow-up, a batch no arrival check caught)
  // must never act, be published or be checkpointed. Small next to the
  // epochs: the adapters and their Adam moments, once per update.
  std::vector<torch::Tensor> saved_params;
  saved_params.reserve(params.size());
  for (const auto& p : params) saved_params.push_back(p.detach().clone());
  std::ostringstream saved_optimizer;
  torch::save(*optimizer_, saved_optimizer);
  const double clip = cfg_.clip();
  const double heads = double(lift::world::ActionHeadSizes().size());
  double sum_pg = 0, sum_vl = 0, sum_klp = 0, sum_clip = 0, sum_ent = 0;
  bool stop = false;
  for (uint32_t epoch = 0; epoch < cfg_.max_epochs() && !stop; ++epoch) {
    ++stats.epochs;
    for (const auto& batch : Schedule(pr, &rng)) {
      Minibatch mb = Build(pr, batch);
      auto features = mb.features;
      if (net_->encoder_trainable()) {
        const auto sz = mb.frames.sizes();
        features =
            net_->EncodeFrames(mb.frames.view({sz[0] * sz[1], sz[2], sz[3], 3})).view({sz[0], sz[1], net_->hidden()});
      }
      auto out = net_->Forward(features, mb.instruction, true, mb.valid);
      const auto n = mb.mask.sum();
      auto logp = lift::policy::ActionLogProb(out, mb.actions);
      auto log_ratio = (logp - mb.old_log_prob) * mb.mask;  // padding rows: ratio 1
      auto ratio = log_ratio.exp();
      {
        torch::NoGradGuard no_grad;
        const double approx_kl = (((ratio - 1) - log_ratio) * mb.mask).sum().item<double>() / n.item<double>();
        stats.kl_old = approx_kl;
        if (approx_kl > cfg_.target_kl()) {
          // This minibatch is already too far from the behaviour policy: do
          // not apply it, and end the iteration (both loops, as the reference).
          stats.early_stopped = true;
          stop = true;
          break;
        }
      }
      auto s1 = ratio * mb.advantage;
      auto s2 = ratio.clamp(1 - clip, 1 + clip) * mb.advantage;
      auto surrogate = torch::min(s1, s2);
      if (mb.behaviour_weight.defined()) surrogate = surrogate * mb.behaviour_weight;
      auto pg = -(surrogate * mb.mask).sum() / n;
      auto vl = ((out.value - mb.target).pow(2) * mb.mask).sum() / n;
      auto ent = (lift::policy::Entropy(out) * mb.mask).sum() / n;
      auto loss = pg + cfg_.value_loss_scale() * vl - cfg_.entropy_coefficient() * ent;
      torch::Tensor klp;
      if (!mb.prior_log_probs.empty()) {
        torch::Tensor kl;
        for (size_t k = 0; k < out.logits.size(); ++k) {
          auto lp = torch::log_softmax(out.logits[k], -1);
          auto term = (lp.exp() * (lp - mb.prior_log_probs[k])).sum(-1);
          kl = kl.defined() ? kl + term : term;
        }
        klp = (kl * mb.mask).sum() / n;  // joint KL (sum over heads)
        // The reference averages the KL over heads: coefficient * mean.
        loss = loss + (kl_coefficient_ / heads) * klp;
      }
      optimizer_->zero_grad();
      loss.backward();
      if (cfg_.max_grad_norm() > 0) torch::nn::utils::clip_grad_norm_(params, cfg_.max_grad_norm());
      optimizer_->step();
      ++stats.minibatches;
      stats.samples += mb.samples;
      sum_pg += pg.item<double>();
      sum_vl += vl.item<double>();
      sum_ent += ent.item<double>();
      if (klp.defined()) sum_klp += klp.item<double>();
      sum_clip += ((ratio - 1).abs().gt(clip).to(torch::kFloat32) * mb.mask).sum().item<double>() / n.item<double>();
    }
  }
  // The Adam moments too: a gradient whose square overflows leaves the
  // parameters finite but exp_avg_sq infinite, and every later step zero (a
  // learner that silently stops learning).
  auto all_finite = [](const torch::Tensor& t) { return torch::isfinite(t).all().item<bool>(); };
  bool finite = true;
  for (const auto& p : params) finite = finite && all_finite(p);
  for (const auto& entry : optimizer_->state()) {
    const auto& adam = static_cast<const torch::optim::AdamParamState&>(*entry.second);
    finite = finite && all_finite(adam.exp_avg()) && all_finite(adam.exp_avg_sq());
  }
  if (!finite) {
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < params.size(); ++i) params[i].copy_(saved_params[i]);
    std::istringstream in(saved_optimizer.str());
    optimizer_->state().clear();  // load only adds entries: a first update's snapshot is empty
    torch::load(*optimizer_, in);
    stats.rolled_back = true;
  }
  if (stats.minibatches > 0) {
    const double m = stats.minibatches;
    stats.policy_loss = sum_pg / m;
    stats.value_loss = sum_vl / m;
    stats.kl_prior = sum_klp / m;
    stats.clip_fraction = sum_clip / m;
    stats.entropy = sum_ent / m;
  }
  net_->eval();
  kl_coefficient_ *= cfg_.kl_prior_decay();
  ++iteration_;
  stats.seconds = Since(start);
  return stats;
}

double PpoTrainer::RawForwardBackward(const std::vector<Episode>& episodes, int passes, int64_t* samples) {
  UpdateStats unused;
  auto prepared = Prepare(episodes, {}, &unused);
  std::mt19937_64 rng(lift::Hash64(std::to_string(cfg_.seed()) + ":" + std::to_string(iteration_)));
  std::vector<Minibatch> batches;
  for (int pass = 0; pass < passes; ++pass) {
    for (const auto& b : Schedule(*prepared, &rng)) batches.push_back(Build(*prepared, b));
  }
  net_->train();
  *samples = 0;
  const auto start = Clock::now();
  for (auto& mb : batches) {
    auto features = mb.features;
    if (net_->encoder_trainable()) {
      const auto sz = mb.frames.sizes();
      features =
          net_->EncodeFrames(mb.frames.view({sz[0] * sz[1], sz[2], sz[3], 3})).view({sz[0], sz[1], net_->hidden()});
    }
    auto out = net_->Forward(features, mb.instruction, true, mb.valid);
    const auto n = mb.mask.sum();
    auto logp = lift::policy::ActionLogProb(out, mb.actions);
    auto loss = (-(logp * mb.mask).sum() + (out.value.pow(2) * mb.mask).sum()) / n;
    for (auto& p : net_->TrainableParameters()) p.mutable_grad() = torch::Tensor();
    loss.backward();
    *samples += mb.samples;
  }
  const double seconds = Since(start);
  for (auto& p : net_->TrainableParameters()) p.mutable_grad() = torch::Tensor();
  net_->eval();
  return seconds;
}

void PpoTrainer::Save(const std::string& dir) const {
  std::filesystem::create_directories(dir);
  // Through the atomic writer (fsync of file and directory), like every
  // other checkpoint file.
  std::ostringstream optimizer_bytes;
  torch::save(*optimizer_, optimizer_bytes);
  lift::WriteFileAtomic(dir + "/ppo_optimizer.pt", optimizer_bytes.str());
  lift::WriteBlobFile(dir + "/ppo_state.blob", lift::EncodeTensors({}, {{"kind", "lift.ppo.state"},
                                                                        {"kl_coefficient", Exact(kl_coefficient_)},
                                                                        {"iteration", std::to_string(iteration_)}}));
}

void PpoTrainer::Load(const std::string& dir) {
  std::map<std::string, std::string> meta;
  auto state = lift::ReadBlobFile(dir + "/ppo_state.blob", &meta);
  if (!state.ok()) throw std::runtime_error(dir + "/ppo_state.blob: " + state.status().ToString());
  if (meta["kind"] != "lift.ppo.state" || !meta.count("kl_coefficient") || !meta.count("iteration")) {
    throw std::runtime_error(dir + "/ppo_state.blob: not a PPO state");
  }
  const std::string opt = dir + "/ppo_optimizer.pt";
  if (!std::filesystem::exists(opt)) throw std::runtime_error(opt + ": missing");
  try {
    torch::load(*optimizer_, opt);
  } catch (const c10::Error& e) {
    throw std::runtime_error(opt + ": " + e.what_without_backtrace());
  }
  kl_coefficient_ = std::stod(meta["kl_coefficient"]);
  iteration_ = std::stoll(meta["iteration"]);
}

}  // namespace lift::ppo
