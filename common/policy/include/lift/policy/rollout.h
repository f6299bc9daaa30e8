// BatchedRollout: K environments stepped together through one ActingPolicy,
// the acting loop of the actor, the local bench and the evaluators. The
// environments are the embedded worlds (the default) or any
// lift::world::Environments (the environment bridge, lift/bridge/bridge.h).
//
// Data flow: Begin(env) resets a world and renders its first observation ->
// Step(seed) acts on every active env's current observation in one batched
// forward, steps each active world with its action and renders the next
// observation -> one EnvStep record per env. An env whose episode the world
// ended (terminal or truncated) goes idle after that Step; End(env) idles one
// early (e.g. at success). Idle envs are skipped until the caller Begins them
// again: the caller owns the episode policy (which task next, when to stop).
//
// An env the environment failed to step (EnvStep::failed: a bridge that
// died, hung or sent a malformed observation) goes idle too; its episode has
// no last observation.
//
// Ownership: the rollout owns its environments, their current frames and the
// ActingPolicy (per-env memory and instructions). The PolicyNet is shared
// with the caller: parameters loaded into it (Weights) act from the next Step.
// Thread-safety: none; one thread drives a rollout (a thread per rollout).
//
// Determinism: a Step's actions depend only on the active envs' frames,
// memories and instructions and on its seeds (ActingPolicy::Act), so the same
// seeds give the same actions, log-probs and frames.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "lift/policy/policy.h"
#include "lift/world/environment.h"
#include "lift/world/world.h"

namespace lift::policy {

struct RolloutOptions {
  int num_envs = 1;                 // worlds stepped together, >= 1
  lift::world::WorldOptions world;  // every world's frame size and time limit
  bool sample = true;               // false: the per-head argmax (ActingPolicy::Act)
};

// What one Step did to one env.
struct EnvStep {
  bool stepped = false;    // the env was active and its world took a step
  uint16_t action = 0;     // the flat action taken
  float log_prob = 0.f;    // log pi(action); 0 when the caller chose the action
  float value = 0.f;       // V(observation acted on); 0 when the caller chose
  bool terminal = false;   // the agent died
  bool truncated = false;  // the time limit
  // The environment could not step it (world::EnvOutcome::failed): stepped is
  // false, the episode is over without a last observation.
  bool failed = false;
  // The step's world events (EnvOutcome::events; embedded worlds only).
  std::vector<lift::world::Event> events;
  bool ended() const { return terminal || truncated; }
  // The Trajectory `done` flag: 0 running, 1 terminal, 2 truncated.
  uint8_t done_flag() const { return terminal ? 1 : truncated ? 2 : 0; }
};

class BatchedRollout {
 public:
  // net may be null (PolicyNet(nullptr)): the caller then picks every action
  // (Step(actions)) until SetNet. Throws std::invalid_argument on bad options
  // or when the net's frame size is not the world's.
  BatchedRollout(PolicyNet net, const RolloutOptions& options);
  // The same over given environments (options.num_envs and options.world's
  // frame size must be theirs; throws std::invalid_argument otherwise).
  BatchedRollout(PolicyNet net, const RolloutOptions& options, std::unique_ptr<lift::world::Environments> environments);

  int num_envs() const { return static_cast<int>(active_.size()); }
  const PolicyNet& net() const { return net_; }
  // Acts with another network from now on (a new Model): a fresh
  // ActingPolicy, so every env goes idle (its episode ran the old network).
  // Throws as the constructor.
  void SetNet(PolicyNet net);

  // Starts an episode in env: resets its world, renders the first
  // observation, clears the policy's memory of env and sets its instruction
  // (net()->instruction_dim() floats, L2-normalized; ignored without a net).
  // The env becomes active. Throws std::invalid_argument on a wrong size.
  void Begin(int env, lift::world::Setup setup, uint32_t world_seed, uint64_t episode_seed,
             const std::vector<float>& instruction);
  // env goes idle until the next Begin (no-op when idle). Its world, frame
  // and memory stay as they are (Values still sees them).
  void End(int env);

  bool active(int env) const { return active_[Index(env)]; }
  int num_active() const;
  // The embedded world of env (REQUIRES: embedded environments).
  const lift::world::World& world(int env) const;
  lift::world::Environments& environments() { return *environments_; }
  const lift::world::Environments& environments() const { return *environments_; }
  // The current observation: height*width*3 RGB bytes, row-major.
  const uint8_t* frame(int env) const { return environments_->frame(static_cast<int>(Index(env))); }
  const lift::world::Counters& counters(int env) const { return environments_->counters(static_cast<int>(Index(env))); }

  // One step of every active env: the acting policy picks the actions in
  // one forward (REQUIRES: a net), each world steps and renders its next
  // observation. Returns one record per env (stepped=false for idle ones),
  // valid until the next Step. Throws std::runtime_error when a world
  // rejects a step or the environments are beyond recovery.
  const std::vector<EnvStep>& Step(uint64_t seed) { return Step(SampleSeeds::Shared(seed)); }
  // The same with the sampling seeds given per env (SampleSeeds::PerEnv:
  // an env's actions then do not depend on which envs share its Step).
  const std::vector<EnvStep>& Step(const SampleSeeds& seeds);
  // The same with the caller's actions (scripted agents): actions[env] for
  // every active env; log_prob and value are 0.
  const std::vector<EnvStep>& Step(const std::vector<uint16_t>& actions);

  // V(current observation) of every env the last Step truncated, 0 elsewhere:
  // the bootstrap values V(s_L) of truncated episodes, in one forward that
  // leaves the memories unchanged. Call before those envs Begin again.
  // REQUIRES: a net.
  std::vector<float> TruncatedValues();

 private:
  size_t Index(int env) const;
  void CheckNet(const PolicyNet& net) const;
  // Steps every active world with actions[env] (log_probs/values may be
  // null: the caller chose) and renders the next observations.
  const std::vector<EnvStep>& StepWorlds(const std::vector<uint16_t>& actions, const std::vector<float>* log_probs,
                                         const std::vector<float>* values);

  RolloutOptions options_;
  PolicyNet net_{nullptr};
  std::unique_ptr<ActingPolicy> acting_;  // null without a net
  torch::Tensor instructions_;            // [K, D], row env = its instruction
  std::unique_ptr<lift::world::Environments> environments_;
  std::vector<bool> active_;
  std::vector<lift::world::EnvOutcome> outcomes_;  // the last Step's, reused
  std::vector<EnvStep> steps_;                     // the last Step's records
};

}  // namespace lift::policy
