// The learner process (lift-learner): joins Trajectory segments with their
// Rewards, assembles whole episodes, stabilizes rewards, runs PPO on one
// episode per training task per iteration, publishes Weights, checkpoints,
// writes metrics.
//
// Threads (all owned here):
//  * receive: one WaitSet over the Trajectory (all shards), Reward and
//    TaskEmbedding readers; feeds the Joiner and the IterationBatch under
//    one mutex; expires overdue work every 100 ms.
//  * training (the caller of Run): waits for a complete batch (or the
//    iteration deadline), runs PpoTrainer::Update, bumps the version, writes
//    metrics and checkpoints.
//  * publish: writes the Model once and then the newest Weights (big
//    writes are synchronous in Cyclone, so never on the training thread).
//  * Status heartbeats (StatusPublisher).
#pragma once

#include <memory>

#include "lift/common/config.h"
#include "lift/common/stop.h"
#include "lift/policy/policy.h"
#include "run_config.pb.h"

namespace lift::learner {

// The behaviour prior of a run: learner.prior_path (empty:
// <run_dir>/../models/prior.blob) with adapters reset, or a random network
// with learner.random_prior. Throws std::runtime_error when missing.
policy::PolicyNet LoadPrior(const config::RunConfig& cfg);

// Throws ConfigError with file:line for a bad learner section.
void ValidateLearnerConfig(const config::RunConfig& cfg, const ConfigSource& source);

struct LearnerOptions {
  bool resume = false;  // continue from the latest checkpoint (if any)
};

struct LearnerResult {
  uint64_t iterations = 0;  // iteration counter at exit
  uint64_t policy_version = 0;
};

class Learner {
 public:
  // Loads the prior (or the checkpoint with resume), creates DDS entities.
  // Throws on a bad config, a missing prior or a DDS failure.
  Learner(const config::RunConfig& cfg, const LearnerOptions& options, StopToken& stop = ProcessStop());
  ~Learner();
  // Until learner.iterations, learner.stop_after or `stop` (then a final
  // checkpoint). A failure of its receive or publish thread stops the loop
  // and is rethrown here.
  LearnerResult Run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lift::learner
