// Zero-shot evaluation in the embedded world: every task is rolled out
// `episodes` times in its own setup on world seeds that never appear in the
// training seed table (lift::world::EvaluationWorldSeeds), with the task's
// instruction given to the policy. Success is the simulator's counter check
// (lift::world::World::Success), tested after every step; an episode ends at
// the first success, at death or at the time limit.
//
// `parallel_envs` environments are stepped together (one BatchedRollout per
// thread) so a network policy batches them in one forward; with `threads` > 1
// each thread runs its own policy (from the factory) on its own
// environments, taking the next (task, episode) job from a shared counter. With one thread the result is
// deterministic given the seed.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lift/eval/tasks.h"
#include "lift/policy/rollout.h"
#include "lift/world/world.h"

namespace lift::eval {

// A policy acting in the environment slots of one evaluation thread, all
// stepped together in one lift::policy::BatchedRollout.
class EvalPolicy {
 public:
  virtual ~EvalPolicy() = default;
  virtual std::string Name() const = 0;
  // The thread's environments. The default has no network (Step picks every
  // action); a network policy acts through the rollout's ActingPolicy.
  virtual lift::policy::BatchedRollout MakeEnvs(const lift::policy::RolloutOptions& options) {
    return lift::policy::BatchedRollout(lift::policy::PolicyNet(nullptr), options);
  }
  // A new episode of `task` starts in slot `env`; returns the instruction
  // embedding the rollout gives its network (empty without one).
  virtual std::vector<float> Begin(int env, const TaskSpec& task, uint64_t episode_seed) = 0;
  // Steps every active slot of `envs` once: envs.Step(seed) through the
  // network, or envs.Step(actions) with actions of its own.
  virtual const std::vector<lift::policy::EnvStep>& Step(lift::policy::BatchedRollout& envs) = 0;
};

// Makes the policy of one evaluation thread.
using PolicyFactory = std::function<std::unique_ptr<EvalPolicy>(int num_envs, int thread)>;

// The scripted demonstrator of each task (lift::world::ScriptedAgent kDemo):
// a sanity row that should succeed almost always.
PolicyFactory ScriptedDemoFactory();
// Always the all-noop action: should never succeed.
PolicyFactory NoopFactory();

struct EvalOptions {
  int episodes = 20;      // per task
  uint64_t seed = 20240;  // evaluation world seeds and episode randomness
  int parallel_envs = 8;
  int threads = 1;
  int max_steps = 0;  // 0: world.max_steps
  lift::world::WorldOptions world;
  int record = 0;          // episodes per task saved as GIF
  std::string gif_dir;     // where GIFs go (required when record > 0)
  std::string gif_prefix;  // file name prefix, e.g. "lift_"
  int gif_delay_cs = 10;
  bool progress = true;  // log a progress line every few seconds
};

struct EpisodeResult {
  int task = 0;     // index into the task list
  int episode = 0;  // 0..episodes-1
  uint32_t world_seed = 0;
  uint64_t episode_seed = 0;
  bool success = false;
  bool terminal = false;  // died
  int steps = 0;
  std::string gif;  // path, when recorded
};

struct TaskResult {
  std::string task;
  std::string instruction;
  int episodes = 0;
  int successes = 0;
  double mean_steps = 0;
  double rate() const { return episodes ? static_cast<double>(successes) / episodes : 0.0; }
};

struct RunResult {
  std::string policy;                   // EvalPolicy::Name()
  std::string label;                    // e.g. the checkpoint path
  std::vector<TaskResult> tasks;        // in task-list order
  std::vector<EpisodeResult> episodes;  // sorted by (task, episode)
  int64_t env_steps = 0;
  double seconds = 0;
  double mean() const;  // mean over tasks of the success rate
};

// The world seeds of the evaluation episodes (the same list for every task):
// EvaluationWorldSeeds(episodes, seed); never a training seed.
std::vector<uint32_t> EvaluationSeeds(const EvalOptions& options);

// Throws std::invalid_argument on bad options (episodes < 1, ...).
RunResult Evaluate(const PolicyFactory& factory, const std::vector<TaskSpec>& tasks, const EvalOptions& options);

}  // namespace lift::eval
