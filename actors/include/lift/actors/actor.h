// The actor process (lift-actor): K environments (the embedded world, or
// another process's over the environment bridge, docs/bridge.md),
// batched policy inference over them, Trajectory segments to the reward
// shard and the learner. The behaviour is ActorCore (actor_core.h, no DDS);
// Actor is its DDS adapter: topics as ports, the Status heartbeat.
//
// Data flow: Model + Weights + Tasks + TaskEmbeddings (DDS, transient-local)
// -> one lift::policy::BatchedRollout (K worlds, the acting policy) -> Scene
// at each episode start, Trajectory segments to ShardPartition(run, actor_id
// mod reward_shards), Status heartbeats. Starts with nothing but its config:
// every model comes over DDS, waited for with visible messages and
// cfg.dds().startup_deadline_s.
//
// Modes (learner.mode): SYNC runs each of the actor's tasks once per policy
// version, then waits for the next version (paper's on-policy loop); ASYNC
// never waits. A new learner incarnation (restart, --resume) is followed
// whatever its version.
//
// Run() owns its thread; requesting the StopToken (SIGINT/SIGTERM in
// lift-actor) ends it cleanly.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "lift/actors/actor_core.h"  // ActorStats
#include "lift/common/config.h"
#include "lift/common/stop.h"
#include "run_config.pb.h"

namespace lift::actors {

// Checks the actor section (and the fields the actor relies on); throws
// ConfigError with file:line.
void ValidateActorConfig(const config::RunConfig& cfg, const ConfigSource& source);

class Actor {
 public:
  // Throws ConfigError / std::invalid_argument on a bad config, DdsError
  // when DDS entities cannot be created.
  Actor(const config::RunConfig& cfg, uint32_t actor_id, StopToken& stop = ProcessStop());
  ~Actor();
  // Runs until stop is requested, actor.max_episodes, or a fatal error
  // (throws std::runtime_error, e.g. a startup deadline passed).
  ActorStats Run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lift::actors
