// The learner process (lift-learner): LearnerCore (learner_core.h: the join,
// PPO, publishing, checkpoints and metrics, behind ports) wired to DDS.
//
// Topics: Trajectory (every shard; each sample checked and converted by
// lift/learner/arrivals.h before the core sees it), Reward (every shard,
// checked the same way) and TaskEmbedding (checked by lift/dds/checks.h,
// "ignored.bad_embedding") in; Model (once per incarnation) and Weights
// (every version) out, transient-local so late actors get them. Plus the
// Status heartbeat (StatusPublisher) with the core's status values and
// counters, and a refusal to start beside a live learner of the same run
// (dds::RefuseIfTwin).
#pragma once

#include <memory>

#include "lift/common/stop.h"
#include "lift/learner/learner_core.h"
#include "run_config.pb.h"

namespace lift::learner {

class Learner {
 public:
  // Loads the prior (or the checkpoint with resume), creates DDS entities.
  // Throws on a bad config, a missing prior or a DDS failure.
  Learner(const config::RunConfig& cfg, const LearnerOptions& options, StopToken& stop = ProcessStop());
  ~Learner();
  // LearnerCore::Run with this process's stop token.
  LearnerResult Run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lift::learner
