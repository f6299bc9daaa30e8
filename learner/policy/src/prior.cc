#include "lift/common/check.h"
#include "lift/policy/prior.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/progress.h"
#include "lift/world/scripted_agent.h"

namespace lift::policy {

int64_t PlayData::steps() const {
  int64_t n = 0;
  for (const auto& a : actions) n += int64_t(a.size());
  return n;
}

PlayData GeneratePlayData(const lift::config::PriorConfig& cfg,
                          const lift::world::WorldOptions& world, int threads) {
  if (cfg.episodes() == 0) throw std::invalid_argument("prior.episodes must be > 0");
  PlayData data;
  data.height = world.height;
  data.width = world.width;
  const int n = int(cfg.episodes());
  data.frames.resize(n);
  data.actions.resize(n);
  const auto& setups = lift::world::AllSetups();
  auto run = [&](int first, int stride) {
    for (int e = first; e < n; e += stride) {
      lift::world::EpisodeOptions o;
      o.setup = setups[e % setups.size()];
      o.task = o.setup;
      o.kind = lift::world::AgentKind::kPlay;
      const auto& seeds = lift::world::TrainingWorldSeeds(1, o.setup);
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
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(run, t, threads);
  run(0, threads);
  for (auto& t : pool) t.join();
  return data;
}

torch::Tensor BcLoss(PolicyNet& net, const torch::Tensor& frames, const torch::Tensor& actions,
                     double* accuracy) {
  const int64_t b = frames.size(0), t = frames.size(1);
  auto features = net->EncodeFrames(frames.reshape({b * t, frames.size(2), frames.size(3), 3}))
                      .view({b, t, net->hidden()});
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

BcStats TrainPrior(PolicyNet& net, const PlayData& data, const lift::config::PriorConfig& cfg,
                   lift::MetricsWriter* metrics) {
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
  torch::optim::Adam optimizer(net->PriorParameters(),
                               torch::optim::AdamOptions(cfg.learning_rate()));
  std::mt19937_64 rng(cfg.seed());
  BcStats stats;
  const int window = std::max(1, int(cfg.steps()) / 20);
  std::vector<double> losses, accs;
  lift::Progress progress("train prior", cfg.steps(), "step");
  const auto start = std::chrono::steady_clock::now();
  auto frames = torch::empty({batch, seq, data.height, data.width, 3}, torch::kUInt8);
  auto actions = torch::empty({batch, seq}, torch::kInt64);
  for (uint32_t step = 0; step < cfg.steps(); ++step) {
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
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (metrics != nullptr && ((step + 1) % 50 == 0 || step + 1 == cfg.steps())) {
      double ml = 0, ma = 0;
      const int n = std::min<int>(50, int(losses.size()));
      for (int j = int(losses.size()) - n; j < int(losses.size()); ++j) {
        ml += losses[j];
        ma += accs[j];
      }
      metrics->Write(step + 1, {{"prior/loss", ml / n},
                                {"prior/accuracy", ma / n},
                                {"prior/steps_per_s", (step + 1) / std::max(elapsed, 1e-9)}});
    }
    if (cfg.time_budget_s() > 0 && elapsed > cfg.time_budget_s() && step + 1 < cfg.steps()) {
      lift::Log("prior")->warn("time budget {:.0f} s spent after {} of {} steps: stopping early",
                               cfg.time_budget_s(), step + 1, cfg.steps());
      stats.budget_stopped = true;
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

}  // namespace lift::policy
