// The end-to-end benchmark's reference: the same models as the distributed
// run (worlds, ActingPolicy, the video-text reward model, stabilization,
// PPO) in one process with no DDS and no copies between processes. Each
// iteration runs one episode per training task over `num_envs` batched
// environments, cuts them into the same segments the actors send, scores
// them as the reward server does (frame-once windows, logit scores), and
// runs one PPO update: the ceiling the multi-process system is compared to.
// Instructions are the setups' human task descriptions (their wording does
// not change the cost).
#pragma once

#include <cstdint>
#include <string>

#include "lift/common/stop.h"

#include "run_config.pb.h"

namespace lift::learner {

struct BenchLocalOptions {
  std::string reward_model_path;  // empty: reward.model_path, else <run_dir>/../models/vlm.pt
  int num_envs = 0;               // 0: num_actors * actor.envs_per_actor
};

struct BenchLocalResult {
  int iterations = 0;
  int64_t env_steps = 0;
  double seconds = 0;
  double env_steps_per_s = 0;
  double act_seconds = 0, reward_seconds = 0, update_seconds = 0;
};

// Runs cfg.learner().iterations iterations (stops early when `stop` is requested).
BenchLocalResult RunBenchLocal(const config::RunConfig& cfg, const BenchLocalOptions& options,
                               const StopToken& stop = ProcessStop());

}  // namespace lift::learner
