// The actor's behaviour without DDS: what lift-actor does between its
// readers and writers, behind narrow ports (lift/common/ports.h), so it is
// unit-tested on in-memory ports (actor_core_test.cc) and the DDS adapter
// (actor.h) only wires topics to ports.
//
// Data flow: Model + Weights + Tasks + TaskEmbeddings (sources) -> one
// lift::policy::BatchedRollout (K worlds, the acting policy) -> a Scene per
// start state at startup and at each episode start, Trajectory segments
// (sinks), stamped with actor id, run id and incarnation.
//
// Contract:
// - Startup waits (cfg.dds().startup_deadline_s each, then throws
//   std::runtime_error) for a Model, its first Weights, the Task and the
//   TaskEmbedding of every start state of this actor's share, and for the
//   Trajectory readers (ActorPorts::trajectory_readers_ready).
// - Samples of another run are dropped and counted (`dropped.wrong_run`);
//   so are undecodable Model / Weights blobs (`dropped.bad_model`,
//   `dropped.bad_weights`). Only a newer Weights version (or a new learner
//   incarnation) is applied; a new Model restarts every episode.
// - A Trajectory write that fails is dropped and counted
//   (`dropped.write_timeout`, `dropped.write_error`); the actor goes on.
// - The K environments are the embedded worlds, or with actor.bridge the
//   environment bridge (lift/bridge/bridge.h, docs/bridge.md): an episode
//   the environment loses (it died, hung, sent a malformed frame) is
//   abandoned, counted `dropped.lost_episode` (bridge.* say why), and its
//   task is handed out again; a bridge beyond recovery throws.
// - SYNC: each task once per policy version, then wait for the next
//   version (actor.sync_wait_s, then the round runs again); with
//   learner.sync_rounds_ahead = n, up to n more rounds at a version before
//   waiting, new weights applying at an episode boundary and the round in
//   progress going on with them; ASYNC: weights apply when some env is
//   between episodes (or every step with weights_refresh PER_STEP).
// - Same config, incarnation and samples give the same trajectories.
// Thread-safety: Run on one thread; StatusValues and policy_version from
// any thread (the Status heartbeat).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "lift/common/counters.h"
#include "lift/common/ports.h"
#include "lift/common/stop.h"
#include "lift/dds/wire.h"
#include "run_config.pb.h"

namespace lift::actors {

struct ActorStats {
  int64_t env_steps = 0;
  int64_t episodes = 0;
  int64_t segments_written = 0;
  int64_t segments_dropped = 0;
  double seconds = 0;  // from the first step
};

// What the core reads and writes. The references must outlive the core.
struct ActorPorts {
  Source<wire::Model>& models;
  Source<wire::Weights>& weights;
  Source<wire::Task>& tasks;
  Source<wire::TaskEmbedding>& embeddings;  // checked by the transport
  Sink<wire::Scene>& scenes;
  Sink<wire::Trajectory>& trajectories;
  // True once the Trajectory readers this actor needs (the learner and its
  // shard's reward server) are there: segments written before are lost.
  std::function<bool()> trajectory_readers_ready;
  // The state line of the Status heartbeat ("running", "waiting for ...").
  std::function<void(const std::string&)> set_state;
  // Called once when Run ends after running (not when stopped during
  // startup): let the readers acknowledge what was written, say "stopped".
  std::function<void()> flush;
  // Where the core counts drops and faults (shared with the transport).
  Counters& counters;
};

class ActorCore {
 public:
  // Throws std::invalid_argument on a bad config (id >= num_actors, no start
  // state for this actor, world options).
  ActorCore(const config::RunConfig& cfg, uint32_t actor_id, uint64_t incarnation, ActorPorts ports, StopToken& stop);
  ~ActorCore();
  // Runs until stop is requested (returns what was done; an empty result
  // when stopped during startup), actor.max_episodes, or a fatal error
  // (throws std::runtime_error, e.g. a startup deadline passed).
  ActorStats Run();

  // For the Status heartbeat: steps_per_s, env_steps, episodes,
  // segments_written, segments_dropped, envs; the applied Weights version.
  std::map<std::string, double> StatusValues() const;
  uint64_t policy_version() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lift::actors
