// The behaviour prior: behaviour cloning (cross-entropy on the factored
// action heads) of task-agnostic scripted play (lift::world AgentKind::kPlay,
// no task labels and no instruction, as VPT), with the whole network but the
// adapters and the value head trained. See docs/policy.md.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "lift/common/metrics.h"
#include "lift/policy/policy.h"
#include "lift/world/world.h"
#include "policy_config.pb.h"

namespace lift::policy {

// Play episodes: frames[e] holds L_e observations (L_e*H*W*3, the frame
// before each action), actions[e] the L_e actions.
struct PlayData {
  int height = 0, width = 0;
  std::vector<std::vector<uint8_t>> frames;
  std::vector<std::vector<uint16_t>> actions;
  int64_t steps() const;
};

// cfg.episodes play episodes, round-robin over the 8 setups and their
// training world seeds (seed 1 of the seed table), deterministic given
// cfg.seed (whatever `threads`, the number of generator threads).
PlayData GeneratePlayData(const lift::config::PriorConfig& cfg,
                          const lift::world::WorldOptions& world, int threads = 1);

struct BcStats {
  int steps = 0;
  double first_loss = 0;   // mean of the first 5% of the steps
  double last_loss = 0;    // mean of the last 5% of the steps
  double last_accuracy = 0;// per-head argmax accuracy, last 5% of the steps
  double seconds = 0;
  bool budget_stopped = false;
};

// Cross-entropy (mean over heads and steps) of the prior (use_adapters=false)
// on sequences: frames uint8 [B,T,H,W,3], actions int64 [B,T] (flat).
// *accuracy (optional): mean per-head argmax accuracy.
torch::Tensor BcLoss(PolicyNet& net, const torch::Tensor& frames, const torch::Tensor& actions,
                     double* accuracy = nullptr);

// Trains the prior in place: cfg.steps Adam steps on batches of cfg.batch
// random windows of cfg.sequence steps. Progress lines every few seconds;
// metrics (loss, accuracy, steps/s) every 50 steps when `metrics` is set.
// Throws std::invalid_argument on empty data or a bad config.
BcStats TrainPrior(PolicyNet& net, const PlayData& data, const lift::config::PriorConfig& cfg,
                   lift::MetricsWriter* metrics);

}  // namespace lift::policy
