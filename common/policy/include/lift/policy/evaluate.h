// Runs a policy in the embedded world (lift::world) for N episodes per setup
// and counts simulator success, as the paper's zero-shot evaluation: K
// environments stepped together in one BatchedRollout (rollout.h), stochastic actions by
// default (the reference samples at evaluation too), an episode ends at
// success (checked after every step), death or the time limit.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lift/policy/policy.h"
#include "lift/world/setup.h"
#include "lift/world/world.h"

namespace lift::policy {

struct EvalOptions {
  int episodes_per_setup = 20;
  std::vector<lift::world::Setup> setups = lift::world::AllSetups();
  int num_envs = 8;    // environments stepped together
  bool sample = true;  // false: per-head argmax
  uint64_t seed = 1;   // world seeds (EvaluationWorldSeeds) and sampling
  lift::world::WorldOptions world;
  // 0: held-out evaluation worlds (EvaluationWorldSeeds). 1..3: the worlds of
  // that training seed (TrainingWorldSeeds, cycled), for collecting data on
  // training start states (the APT VAE's prior rollouts).
  int training_seed = 0;
  // Called with every rendered frame (env index, H*W*3 RGB) before the
  // policy acts on it; may be empty.
  std::function<void(int env, const uint8_t* rgb)> on_frame;
};

struct SetupResult {
  lift::world::Setup setup;
  int episodes = 0;
  int successes = 0;
  double mean_length = 0;
  double success_rate() const { return episodes ? double(successes) / episodes : 0.0; }
};

struct EvalResult {
  std::vector<SetupResult> per_setup;
  double mean_success = 0;  // mean over setups of the success rate
  int64_t env_steps = 0;
  double seconds = 0;
};

// instruction(setup): the L2-normalized instruction embedding (D floats)
// given to the policy for that setup (zeros for the bare prior, which ignores
// it). Throws std::invalid_argument on a bad option or a wrong embedding size.
EvalResult EvaluateInWorld(PolicyNet net, const EvalOptions& options,
                           const std::function<std::vector<float>(lift::world::Setup)>& instruction);

// "milk_cow 3/20 0.15 ..." one line per setup plus the mean.
std::string FormatEvalTable(const EvalResult& result);

}  // namespace lift::policy
