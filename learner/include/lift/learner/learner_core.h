// The learner's behaviour without DDS: what lift-learner does between its
// readers and writers, behind narrow ports (lift/common/ports.h), so it is
// unit-tested on in-memory ports (learner_core_test.cc) and the DDS adapter
// (learner.h) only wires topics to ports.
//
// Data flow: Segments and SegmentRewards (checked and converted by the
// transport: lift/learner/arrivals.h) and TaskEmbeddings (sources) -> the
// receive thread (Joiner: the key join, episode assembly and deadlines;
// IterationBatch: one episode per training task) -> the training thread
// (Run: collect -> stabilize and build the PPO batch -> update -> new
// version -> metrics -> checkpoint) -> the publish thread (the Model once,
// then always the newest Weights: big writes are synchronous in Cyclone, so
// never on the training thread).
//
// Contract:
// - Accounting (joiner.h): every unique segment is counted once received and
//   ends used, dropped by reason, or pending; the transport's refusals count
//   in the same Counters (LearnerPorts::counters).
// - A TaskEmbedding whose width is not the policy's is ignored
//   ("ignored.bad_embedding"); an episode without its task's embedding is
//   dropped ("dropped.no_embedding"); an invalid episode is dropped before
//   PPO ("ppo.invalid_episodes"). None of them ends the run.
// - SYNC (learner.sync_rounds_ahead lag) or ASYNC (learner.max_policy_lag):
//   see joiner.h's IterationBatch. Every version is published, the last one
//   (learner.iterations or stop_after) marked wire::kLastWeightsKey.
// - Waits have deadlines: an iteration trains on what came within
//   learner.iteration_deadline_s of its first episode; nothing is waited for
//   before the first. Run returns within ~0.3 s of `stop` (after the final
//   checkpoint) and rethrows a failure of the receive or publish thread.
// - Checkpoints every learner.checkpoint_every iterations, at the last one
//   and at exit; a failed write is counted, logged and retried next
//   iteration (the previous checkpoint stays the latest).
// Thread-safety: Run on one thread; StatusValues and policy_version from any
// thread (the Status heartbeat).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "lift/common/config.h"
#include "lift/common/counters.h"
#include "lift/common/ports.h"
#include "lift/common/stop.h"
#include "lift/dds/wire.h"
#include "lift/learner/joiner.h"
#include "lift/policy/policy.h"
#include "run_config.pb.h"

namespace lift::learner {

// The behaviour prior of a run: learner.prior_path (empty:
// <run_dir>/../models/prior.blob) with adapters reset, or a random network
// with learner.random_prior. Throws std::runtime_error when missing.
policy::PolicyNet LoadPrior(const config::RunConfig& cfg);

// Throws ConfigError with file:line for a bad learner section.
void ValidateLearnerConfig(const config::RunConfig& cfg, const ConfigSource& source);

// Where the learner writes its metrics: learner.metrics_dir, or
// <run_dir>/metrics.
std::string LearnerMetricsDir(const config::RunConfig& cfg);

struct LearnerOptions {
  bool resume = false;  // continue from the latest checkpoint (if any)
};

struct LearnerResult {
  uint64_t iterations = 0;  // iteration counter at exit
  uint64_t policy_version = 0;
};

// What the core reads and writes. The references must outlive the core.
struct LearnerPorts {
  Source<Segment>& segments;                // checked and converted by the transport
  Source<SegmentReward>& rewards;           // checked and converted by the transport
  Source<wire::TaskEmbedding>& embeddings;  // checked by the transport
  Sink<wire::Model>& models;
  Sink<wire::Weights>& weights;
  Counters& counters;  // shared with the transport (its refusals count here too)
  // Optional hooks into the transport. wait_for_actors: true once a Weights
  // reader is there (waited for up to the given time before the first
  // Weights; they are kept for late readers either way). set_state: the
  // Status state line. flush: once at the end, after the last write
  // (let the readers acknowledge it).
  std::function<bool(std::chrono::nanoseconds)> wait_for_actors;
  std::function<void(const std::string&)> set_state;
  std::function<void()> flush;
};

class LearnerCore {
 public:
  // Loads the prior (or with options.resume the latest checkpoint).
  // `incarnation` goes on every Weights (the actors tell a restarted learner
  // by it). Throws on a bad config or a missing prior.
  LearnerCore(const config::RunConfig& cfg, const LearnerOptions& options, uint64_t incarnation, LearnerPorts ports);
  ~LearnerCore();
  LearnerCore(const LearnerCore&) = delete;
  LearnerCore& operator=(const LearnerCore&) = delete;

  // Until learner.iterations, learner.stop_after or `stop` (see the contract).
  LearnerResult Run(const StopToken& stop);
  // For the Status heartbeat: iteration, rates, batch and pending sizes.
  std::map<std::string, double> StatusValues() const;
  uint64_t policy_version() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lift::learner
