// Environments: K environments stepped together, wherever they live. The
// embedded world (EmbeddedEnvironments, K lift::world::World values in this
// process) and the environment bridge (lift/bridge/bridge.h: K environments
// in another process, e.g. MineDojo) both implement it, so the batched
// rollout and the actor step either with the same batching, segments and
// accounting.
//
// Contract:
// - Reset(k, ...) starts an episode in env k and makes its first
//   observation the current frame(k); Step(actions, active) steps every env
//   with active[k] once with the flat lift action actions[k] and makes the
//   next observation current.
// - frame(k) is height()*width()*3 RGB bytes, row-major, top row first;
//   counters(k) are the episode's counters since its Reset; scene(k) what the
//   proposer sees now. All stay valid until the next Reset/Step of env k.
// - Expected failures of an out-of-process environment (it died, hung or
//   sent a malformed observation) are not exceptions: Step reports them per
//   env (EnvOutcome::failed, the episode is lost) and the environment
//   recovers for the next Reset; a failure it cannot recover from throws
//   std::runtime_error naming the cause.
// Thread-safety: none; one thread drives it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lift/world/world.h"

namespace lift::world {

// What one Step did to one env.
struct EnvOutcome {
  bool stepped = false;    // the env was active and took the step
  bool terminal = false;   // the agent died
  bool truncated = false;  // the time limit
  // The environment could not take the step (a bridge that died, hung or
  // answered malformed): the episode is over without a last observation;
  // frame(k) and counters(k) are still the last good ones.
  bool failed = false;
  // What happened in the step (World::Step's events); the embedded worlds
  // report them, bridged environments leave this empty.
  std::vector<Event> events;
};

class Environments {
 public:
  virtual ~Environments() = default;
  virtual int num_envs() const = 0;
  virtual int height() const = 0;
  virtual int width() const = 0;
  virtual int max_steps() const = 0;
  // "embedded" or "bridge:<environment name>" (logs).
  virtual std::string Name() const = 0;

  // Throws std::runtime_error when the env cannot be reset (a bridge that
  // cannot be restarted).
  virtual void Reset(int env, Setup setup, uint32_t world_seed, uint64_t episode_seed) = 0;
  // actions.size() == active.size() == num_envs(). Fills out (resized to
  // num_envs()); throws std::runtime_error when a world rejects a step or the
  // environment is beyond recovery.
  virtual void Step(const std::vector<uint16_t>& actions, const std::vector<bool>& active,
                    std::vector<EnvOutcome>* out) = 0;

  virtual const uint8_t* frame(int env) const = 0;
  virtual const Counters& counters(int env) const = 0;
  virtual SceneDescription scene(int env) const = 0;
  // The scene of a start state (setup, world_seed, episode seed 0), for the
  // proposer before any episode runs. May use env 0 (REQUIRES: no episode is
  // running).
  virtual SceneDescription DescribeStartState(Setup setup, uint32_t world_seed) = 0;

  // The embedded worlds, or null for environments in another process.
  virtual const World* world(int env) const {
    (void)env;
    return nullptr;
  }
};

// K embedded worlds of the same options.
class EmbeddedEnvironments : public Environments {
 public:
  // Throws std::invalid_argument on num_envs < 1 or bad options.
  EmbeddedEnvironments(int num_envs, const WorldOptions& options);

  int num_envs() const override { return static_cast<int>(envs_.size()); }
  int height() const override { return options_.height; }
  int width() const override { return options_.width; }
  int max_steps() const override { return options_.max_steps; }
  std::string Name() const override { return "embedded"; }
  void Reset(int env, Setup setup, uint32_t world_seed, uint64_t episode_seed) override;
  void Step(const std::vector<uint16_t>& actions, const std::vector<bool>& active,
            std::vector<EnvOutcome>* out) override;
  const uint8_t* frame(int env) const override { return envs_[Index(env)].frame.data(); }
  const Counters& counters(int env) const override { return envs_[Index(env)].world.counters(); }
  SceneDescription scene(int env) const override { return envs_[Index(env)].world.DescribeScene(); }
  SceneDescription DescribeStartState(Setup setup, uint32_t world_seed) override;
  const World* world(int env) const override { return &envs_[Index(env)].world; }

 private:
  struct Env {
    World world;
    std::vector<uint8_t> frame;  // current observation
  };
  size_t Index(int env) const;

  WorldOptions options_;
  std::vector<Env> envs_;
  std::unique_ptr<World> scene_world_;  // DescribeStartState's, made on first use
};

}  // namespace lift::world
