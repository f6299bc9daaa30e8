#include "lift/policy/prior.h"
#include "lift/common/check.h"
#include "lift/common/workers.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "lift/common/config.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/progress.h"
#include "lift/world/action.h"
#include "lift/world/scripted_agent.h"
#include "lift/world/setup.h"
#include "run_config.pb.h"

namespace lift::policy {

int64_t PlayData::steps() const {
  int64_t n = 0;
  for (const auto& a : actions) n += int64_t(a.size());
  return n;
}

std::vector<uint32_t> PlayWorldSeeds(lift::world::Setup setup, int count, uint64_t seed) {
  std::vector<uint32_t> seeds = lift::world::TrainingWorldSeeds(1, setup);
  if (count <= int(seeds.size())) {
    seeds.resize(size_t(std::max(count, 1)));
    return seeds;
  }
  // Never a seed `lift-eval` evaluates on by default (eval.seed 20240).
  const auto eval = lift::world::EvaluationWorldSeeds(200, 20240);
  for (uint64_t i = 0; int(seeds.size()) < count; ++i) {
    const uint64_t key[3] = {seed, uint64_t(setup), i};
    const uint32_t s = uint32_t(lift::Hash64(key, sizeof(key)) % 1000000007ull);
    if (lift::world::IsTrainingWorldSeed(s)) continue;
    if (std::find(eval.begin(), eval.end(), s) != eval.end()) continue;
    if (std::find(seeds.begin(), seeds.end(), s) != seeds.end()) continue;
    seeds.push_back(s);
  }
  return seeds;
}

PlayData GeneratePlayData(const lift::config::PriorConfig& cfg, const lift::world::WorldOptions& world, int threads) {
  if (cfg.episodes() == 0) throw std::invalid_argument("prior.episodes must be > 0");
  PlayData data;
  data.height = world.height;
  data.width = world.width;
  const int n = int(cfg.episodes());
  data.frames.resize(n);
  data.actions.resize(n);
  const auto& setups = lift::world::AllSetups();
  std::vector<std::vector<uint32_t>> world_seeds;
  for (auto setup : setups) {
    world_seeds.push_back(PlayWorldSeeds(setup, int(cfg.world_seeds_per_setup()), cfg.seed()));
  }
  auto run = [&](int first, int stride) {
    for (int e = first; e < n; e += stride) {
      lift::world::EpisodeOptions o;
      o.setup = setups[e % setups.size()];
      o.task = o.setup;
      o.kind = lift::world::AgentKind::kPlay;
      const auto& seeds = world_seeds[e % setups.size()];
      o.world_seed = seeds[(e / setups.size()) % seeds.size()];
      const uint64_t key[2] = {cfg.seed(), uint64_t(e)};
      o.episode_seed = lift::Hash64(key, sizeof(key));
      o.agent_seed = o.episode_seed ^ 0x5bd1e995ull;
      o.record_frames = true;
      o.steps_after_success = -1;  // play has no task: run to the end
      o.world = world;
      auto rec = lift::world::RunEpisode(o);
      const size_t steps = rec.actions.size();
      const size_t bytes = size_t(world.height) * world.width * 3;
      LIFT_CHECK(rec.frames.size() == steps + 1);
      auto& f = data.frames[e];
      f.resize(steps * bytes);
      for (size_t i = 0; i < steps; ++i) std::memcpy(f.data() + i * bytes, rec.frames[i].data(), bytes);
      data.actions[e] = std::move(rec.actions);
    }
  };
  threads = std::max(1, std::min(threads, n));
  RunOnThreads(threads, [&](int t) { run(t, threads); });
  return data;
}

torch::Tensor BcLoss(PolicyNet& net, const torch::Tensor& frames, const torch::Tensor& actions, double* accuracy) {
  const int64_t b = frames.size(0), t = frames.size(1);
  auto features =
      net->EncodeFrames(frames.reshape({b * t, frames.size(2), frames.size(3), 3})).view({b, t, net->hidden()});
  // The prior never sees an instruction (no task labels): zeros, adapters off.
  auto out = net->Forward(features, torch::zeros({b, net->instruction_dim()}), /*use_adapters=*/false);
  auto parts = SplitActions(actions);
  torch::Tensor loss;
  double correct = 0;
  for (size_t h = 0; h < out.logits.size(); ++h) {
    auto logits = out.logits[h].reshape({b * t, -1});
    auto target = parts[h].reshape({b * t});
    auto ce = torch::nn::functional::cross_entropy(logits, target);
    loss = loss.defined() ? loss + ce : ce;
    if (accuracy != nullptr) {
      correct += logits.argmax(-1).eq(target).to(torch::kFloat64).mean().item<double>();
    }
  }
  if (accuracy != nullptr) *accuracy = correct / double(out.logits.size());
  return loss / double(out.logits.size());
}

std::vector<double> MarginalActionEntropy(const PlayData& data) {
  const auto& sizes = lift::world::ActionHeadSizes();
  std::vector<std::vector<double>> counts(sizes.size());
  for (size_t h = 0; h < sizes.size(); ++h) counts[h].assign(size_t(sizes[h]), 0.0);
  double n = 0;
  for (const auto& episode : data.actions) {
    for (uint16_t flat : episode) {
      auto a = lift::world::DecodeAction(flat);
      if (!a.ok()) continue;
      const int parts[] = {a->move, a->jump, a->yaw, a->pitch, a->functional};
      for (size_t h = 0; h < sizes.size(); ++h) counts[h][size_t(parts[h])] += 1;
      n += 1;
    }
  }
  std::vector<double> entropy(sizes.size(), 0.0);
  if (n == 0) return entropy;
  for (size_t h = 0; h < sizes.size(); ++h) {
    for (double c : counts[h]) {
      if (c > 0) entropy[h] -= (c / n) * std::log(c / n);
    }
  }
  return entropy;
}

namespace {

// The resumable state of a cloning run: the network, Adam's moments and the
// number of steps done, tagged with the fingerprint of what defines the run.
struct TrainState {
  std::string dir;
  std::string tag;
  std::string policy_path() const { return dir + "/policy.blob"; }
  std::string optimizer_path() const { return dir + "/optimizer.pt"; }
  std::string state_path() const { return dir + "/state.txt"; }

  // Steps done when dir holds a state with the same tag, else 0 (and the
  // network and optimizer are untouched).
  uint32_t Load(PolicyNet& net, torch::optim::Adam& optimizer) const {
    std::ifstream in(state_path());
    std::string tag_read;
    uint32_t steps = 0;
    if (!(in >> tag_read >> steps) || tag_read != tag) return 0;
    auto loaded = LoadPolicy(policy_path());
    if (!loaded.ok()) {
      lift::Log("prior")->warn("ignoring the cloning state in {}: {}", dir, loaded.status().ToString());
      return 0;
    }
    torch::NoGradGuard no_grad;
    auto src = (*loaded)->named_parameters();
    for (auto& p : net->named_parameters()) p.value().copy_(src[p.key()]);
    torch::load(optimizer, optimizer_path());
    return steps;
  }

  void Save(PolicyNet& net, torch::optim::Adam& optimizer, uint32_t steps) const {
    std::filesystem::create_directories(dir);
    SavePolicy(net, policy_path() + ".tmp", {{"kind_detail", "prior cloning state"}});
    std::filesystem::rename(policy_path() + ".tmp", policy_path());
    torch::save(optimizer, optimizer_path() + ".tmp");
    std::filesystem::rename(optimizer_path() + ".tmp", optimizer_path());
    {
      std::ofstream out(state_path() + ".tmp", std::ios::trunc);
      out << tag << " " << steps << "\n";
      out.flush();
      if (!out) throw std::runtime_error("cannot write " + state_path() + ".tmp");
    }
    // Written last: a kill before this line resumes from the previous state.
    std::filesystem::rename(state_path() + ".tmp", state_path());
  }
};

}  // namespace

BcStats TrainPrior(PolicyNet& net, const PlayData& data, const lift::config::PriorConfig& cfg,
                   lift::MetricsWriter* metrics, const std::string& state_dir, const std::string& state_tag) {
  if (cfg.steps() == 0 || cfg.batch() == 0 || cfg.sequence() == 0) {
    throw std::invalid_argument("prior.steps, prior.batch and prior.sequence must be > 0");
  }
  if (data.height != int(net->config().height()) || data.width != int(net->config().width())) {
    throw std::invalid_argument("play frames do not match the policy's input size");
  }
  int64_t longest = 0;
  for (const auto& a : data.actions) longest = std::max<int64_t>(longest, int64_t(a.size()));
  if (longest == 0) throw std::invalid_argument("no play steps to clone");
  const int64_t seq = std::min<int64_t>(cfg.sequence(), longest);
  std::vector<int> usable;  // episodes that hold a whole window
  for (size_t e = 0; e < data.actions.size(); ++e) {
    if (int64_t(data.actions[e].size()) >= seq) usable.push_back(int(e));
  }
  const int64_t bytes = int64_t(data.height) * data.width * 3;
  const int64_t batch = cfg.batch();

  net->train();
  net->SetPriorRequiresGrad(true);
  torch::optim::Adam optimizer(net->PriorParameters(), torch::optim::AdamOptions(cfg.learning_rate()));
  const TrainState state{state_dir, state_tag};
  const bool resumable = !state_dir.empty() && cfg.checkpoint_every() > 0;
  const uint32_t first_step = resumable ? state.Load(net, optimizer) : 0;
  if (first_step > 0) {
    lift::Log("prior")->info("resuming behaviour cloning at step {} of {} from {}", first_step, cfg.steps(), state_dir);
  }
  BcStats stats;
  stats.resumed_at = int(first_step);
  stats.marginal_entropy = MarginalActionEntropy(data);
  const int window = std::max(1, int(cfg.steps()) / 20);
  std::vector<double> losses, accs;
  lift::Progress progress("train prior", cfg.steps(), "step");
  const auto start = std::chrono::steady_clock::now();
  auto frames = torch::empty({batch, seq, data.height, data.width, 3}, torch::kUInt8);
  auto actions = torch::empty({batch, seq}, torch::kInt64);
  for (uint32_t step = first_step; step < cfg.steps(); ++step) {
    // One generator per step: a resumed run draws the batches an unbroken
    // run would have drawn.
    const uint64_t key[2] = {cfg.seed(), uint64_t(step)};
    std::mt19937_64 rng(lift::Hash64(key, sizeof(key)));
    const double progress_fraction = double(step) / double(cfg.steps());
    const double lr_scale =
        cfg.final_lr_fraction() + (1.0 - cfg.final_lr_fraction()) * 0.5 * (1.0 + std::cos(M_PI * progress_fraction));
    for (auto& group : optimizer.param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(cfg.learning_rate() * lr_scale);
    }
    uint8_t* fdst = frames.data_ptr<uint8_t>();
    int64_t* adst = actions.data_ptr<int64_t>();
    for (int64_t i = 0; i < batch; ++i) {
      const int e = usable[rng() % usable.size()];
      const int64_t len = int64_t(data.actions[e].size());
      const int64_t first = int64_t(rng() % uint64_t(len - seq + 1));
      std::memcpy(fdst + i * seq * bytes, data.frames[e].data() + first * bytes, seq * bytes);
      for (int64_t t = 0; t < seq; ++t) adst[i * seq + t] = data.actions[e][first + t];
    }
    double acc = 0;
    auto loss = BcLoss(net, frames, actions, &acc);
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
    const double l = loss.item<double>();
    losses.push_back(l);
    accs.push_back(acc);
    ++stats.steps;
    char extra[96];
    std::snprintf(extra, sizeof(extra), "loss=%.4f acc=%.3f", l, acc);
    progress.Update(step + 1, extra);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (metrics != nullptr && ((step + 1) % 50 == 0 || step + 1 == cfg.steps())) {
      double ml = 0, ma = 0;
      const int n = std::min<int>(50, int(losses.size()));
      for (int j = int(losses.size()) - n; j < int(losses.size()); ++j) {
        ml += losses[j];
        ma += accs[j];
      }
      metrics->Write(step + 1, {{"prior/loss", ml / n},
                                {"prior/accuracy", ma / n},
                                {"prior/steps_per_s", stats.steps / std::max(elapsed, 1e-9)},
                                {"prior/learning_rate", cfg.learning_rate() * lr_scale}});
    }
    if (resumable && (step + 1) % cfg.checkpoint_every() == 0 && step + 1 < cfg.steps()) {
      state.Save(net, optimizer, step + 1);
    }
    if (cfg.time_budget_s() > 0 && elapsed > cfg.time_budget_s() && step + 1 < cfg.steps()) {
      lift::Log("prior")->warn("time budget {:.0f} s spent after {} of {} steps: stopping early", cfg.time_budget_s(),
                               step + 1, cfg.steps());
      stats.budget_stopped = true;
      if (resumable) state.Save(net, optimizer, step + 1);
      break;
    }
  }
  net->SetPriorRequiresGrad(false);
  net->eval();
  const int w = std::min<int>(window, int(losses.size()));
  for (int j = 0; j < w; ++j) stats.first_loss += losses[j] / w;
  for (int j = int(losses.size()) - w; j < int(losses.size()); ++j) {
    stats.last_loss += losses[j] / w;
    stats.last_accuracy += accs[j] / w;
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

std::string PriorFingerprint(const lift::config::RunConfig& cfg) {
  lift::config::RunConfig defining;
  defining.mutable_world()->set_height(cfg.world().height());
  defining.mutable_world()->set_width(cfg.world().width());
  defining.mutable_world()->set_max_steps(cfg.world().max_steps());
  *defining.mutable_learner()->mutable_policy() = cfg.learner().policy();
  defining.mutable_learner()->mutable_policy()->clear_no_prior();  // not read by training
  *defining.mutable_learner()->mutable_prior() = cfg.learner().prior();
  // The key spells out the whole RunConfig, so fields added after the
  // shipped prior (none of them read by training) are left out to keep its
  // key; tests/models fails when a new one changes it.
  return lift::ConfigFingerprint(
      defining, {"actor.bridge", "reward.model", "reward.mineclip", "reward.training.prior_episodes",
                 "reward.training.prior_max_episode_steps", "learner.prepare_ahead", "learner.sync_rounds_ahead",
                 "actor.niceness", "reward.server.niceness", "learner.ppo.behaviour_weight_clip",
                 "reward.training.positive_frames", "reward.training.prior_positive_fraction",
                 "reward.training.close_demo_episodes", "reward.training.close_near_miss_episodes",
                 "reward.training.text_tuning_steps", "reward.training.text_tuning_learning_rate"});
}

}  // namespace lift::policy
