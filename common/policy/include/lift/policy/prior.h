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

namespace lift::config {
class RunConfig;
}

namespace lift::policy {

// Play episodes: frames[e] holds L_e observations (L_e*H*W*3, the frame
// before each action), actions[e] the L_e actions.
struct PlayData {
  int height = 0, width = 0;
  std::vector<std::vector<uint8_t>> frames;
  std::vector<std::vector<uint16_t>> actions;
  int64_t steps() const;
};

// The world seeds play visits in a setup: the seed table's training seed 1
// row first, then seeds derived from `seed` that are neither in the seed
// table nor among lift-eval's default evaluation seeds; `count` in all.
std::vector<uint32_t> PlayWorldSeeds(lift::world::Setup setup, int count, uint64_t seed);

// cfg.episodes play episodes, round-robin over the 8 setups and their
// PlayWorldSeeds(setup, cfg.world_seeds_per_setup, cfg.seed), deterministic
// given cfg.seed (whatever `threads`, the number of generator threads).
PlayData GeneratePlayData(const lift::config::PriorConfig& cfg, const lift::world::WorldOptions& world,
                          int threads = 1);

struct BcStats {
  int steps = 0;       // steps run by this call (a resumed run: after resumed_at)
  int resumed_at = 0;  // steps done before this call (0: a fresh start)
  // Entropy (nats) of each head's marginal action distribution in the play
  // data: the loss of a prior that ignores what it sees. The mean over heads
  // is the loss to compare bc losses with.
  std::vector<double> marginal_entropy;
  double first_loss = 0;     // mean of the first 5% of the steps
  double last_loss = 0;      // mean of the last 5% of the steps
  double last_accuracy = 0;  // per-head argmax accuracy, last 5% of the steps
  double seconds = 0;
  bool budget_stopped = false;
};

// Cross-entropy (mean over heads and steps) of the prior (use_adapters=false)
// on sequences: frames uint8 [B,T,H,W,3], actions int64 [B,T] (flat).
// *accuracy (optional): mean per-head argmax accuracy.
torch::Tensor BcLoss(PolicyNet& net, const torch::Tensor& frames, const torch::Tensor& actions,
                     double* accuracy = nullptr);

// Per head (ActionHeadSizes order), the entropy in nats of the marginal
// distribution of the play data's actions.
std::vector<double> MarginalActionEntropy(const PlayData& data);

// Trains the prior in place: cfg.steps Adam steps on batches of cfg.batch
// random windows of cfg.sequence steps (batch of step s drawn from a
// generator seeded by (cfg.seed, s)), learning rate on a cosine to
// cfg.final_lr_fraction. Progress lines every few seconds; metrics (loss,
// accuracy, steps/s, learning rate) every 50 steps when `metrics` is set.
// With a state_dir and cfg.checkpoint_every > 0 the network, Adam state and
// step count are written there every checkpoint_every steps (each file temp +
// rename, the step file last), and a call that finds a state with the same
// state_tag continues from it: the result equals an unbroken run's up to
// float rounding. Throws std::invalid_argument on empty data or a bad config.
BcStats TrainPrior(PolicyNet& net, const PlayData& data, const lift::config::PriorConfig& cfg,
                   lift::MetricsWriter* metrics, const std::string& state_dir = "", const std::string& state_tag = "");

// The cache key of the prior a config defines (16 hex digits): exactly what
// lift-prior train reads (the world's frame size and time limit, the policy
// and prior sections); the shipped prior's file name.
std::string PriorFingerprint(const lift::config::RunConfig& cfg);

}  // namespace lift::policy
