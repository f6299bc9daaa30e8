// One finished episode as PPO consumes it, and GAE per episode.
//
// Contract:
// - observations hold L frames s_0..s_{L-1} (the policy inputs of the L
//   steps), L*height*width*3 uint8 RGB; actions, behaviour_log_probs, values,
//   raw_rewards and rewards hold L entries each.
// - GAE never crosses an episode boundary. V(s_L) is 0 when terminal (death
//   or success ended it), bootstrap_value when truncated (time limit), and 0
//   when neither flag is set (treated as terminal; documented in
//   docs/policy.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lift/common/status.h"

namespace lift::ppo {

struct Episode {
  std::string task_id;
  std::vector<float> instruction;  // D, L2-normalized (TaskEmbedding)
  int height = 0, width = 0;
  std::vector<uint8_t> observations;       // L*H*W*3
  std::vector<uint16_t> actions;           // L (flat, lift::world::EncodeAction)
  std::vector<float> behaviour_log_probs;  // L
  std::vector<float> values;               // L (behaviour values)
  std::vector<float> raw_rewards;          // L (reward model scores)
  std::vector<float> rewards;              // L (after stabilization: what PPO optimizes)
  bool terminal = false;                   // ended by the world: bootstrap 0
  bool truncated = false;                  // ended by the time limit: bootstrap_value
  float bootstrap_value = 0;
  uint64_t policy_version = 0;
  bool success = false;  // simulator diagnostic only, never a reward

  int length() const { return static_cast<int>(actions.size()); }
};

// InvalidArgument naming the first inconsistent field (sizes, empty episode,
// terminal and truncated both set, non-finite values).
Status ValidateEpisode(const Episode& e, int instruction_dim, int height, int width);

// GAE over one episode: delta_t = r_t + gamma V(s_{t+1}) - V(s_t),
// A_t = delta_t + gamma lambda A_{t+1}, with V(s_L) = bootstrap as above;
// returns_t = A_t + V(s_t). Outputs are resized to L.
void ComputeGae(const std::vector<float>& rewards, const std::vector<float>& values, bool truncated,
                float bootstrap_value, double gamma, double lambda, std::vector<float>* advantages,
                std::vector<float>* returns);
void ComputeGae(const Episode& e, double gamma, double lambda, std::vector<float>* advantages,
                std::vector<float>* returns);

// GAE for a batch: each episode on its own (nothing flows across episode
// boundaries), with values[i] as episode i's V(s_t) (null: each episode's
// behaviour values), then, when `normalize`, advantages standardised over
// all steps of the batch. A batch whose rewards are all exactly zero (no
// task signal: e.g. no stabilized reward anywhere) gets zero advantages when
// `normalize`: standardising would blow the value function's errors up to
// unit scale and push the policy along noise.
struct BatchGae {
  std::vector<std::vector<float>> advantages, returns;
  double mean = 0, stddev = 0;    // of the raw advantages
  double explained_variance = 0;  // 1 - Var(returns - V) / Var(returns)
  bool no_reward = false;         // every reward of the batch was 0
};
BatchGae ComputeBatchGae(const std::vector<Episode>& episodes, const std::vector<std::vector<float>>* values,
                         double gamma, double lambda, bool normalize);

}  // namespace lift::ppo
