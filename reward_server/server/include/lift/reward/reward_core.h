// The reward server's behaviour without DDS: what lift-reward does between
// its readers and writers, behind narrow ports (lift/common/ports.h), so it
// is unit-tested on in-memory ports (reward_core_test.cc) and the DDS
// adapter (server.h) only wires topics to ports.
//
// Data flow: Trajectory segments of one shard + Tasks (sources) -> the
// intake thread (window and frame-size checks, at most
// reward.server.queue_segments held: when full it stops taking, so a bounded
// transport pushes back on the actors) -> the scorer thread (segments wait
// for their Task, then a lift::BatchQueue: a batch is due at
// max_batch_segments or when its oldest segment has waited max_wait_ms) ->
// one frame-once scoring pass per batch -> a Reward per segment (keyed like
// it) and a TaskEmbedding per task id (again when its revision changes).
//
// Contract:
// - Drops are counted "dropped.<reason>" and logged rate-limited:
//   bad_window (context frames != H-1), bad_frame_size, unknown_task (no
//   Task within unknown_task_deadline_s), non_finite (NaN never leaves the
//   server), write_failed (a Reward write failed past write_deadline_s),
//   score_failed (the model threw on a batch; the server goes on). The
//   transport's own checks (lift/dds/checks.h) come before the source.
// - Tasks of another run are ignored; a Task seen again with the same
//   revision and instruction (a transient-local replay) changes nothing.
// - Every wait has a deadline: Run returns within ~0.2 s of `stop`, and
//   rethrows a failure of either thread after stopping both.
// Thread-safety: Run on one thread; Stats from any thread.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "lift/common/counters.h"
#include "lift/common/ports.h"
#include "lift/common/stop.h"
#include "lift/dds/wire.h"
#include "lift/reward/video_text_model.h"
#include "run_config.pb.h"

namespace lift::reward {

// A segment as it arrived: the decoded sample and when its writer wrote it
// (wall clock, ns since the epoch: the latency figures start there).
struct ReceivedSegment {
  wire::Trajectory segment;
  int64_t source_time_ns = 0;
};

struct ServerStats {
  uint64_t segments_scored = 0;
  uint64_t steps_scored = 0;
  uint64_t frames_encoded = 0;
  uint64_t batches = 0;
  uint64_t embeddings_published = 0;
  double mean_batch_fill = 0;  // segments per batch / max_batch_segments
  int queue_depth = 0;         // segments held now
  double latency_p50_ms = 0;   // source timestamp -> Reward written
  double latency_p99_ms = 0;
  std::map<std::string, uint64_t> counters;  // "dropped.<reason>", ...
};

// What the core reads and writes. The references must outlive the core.
struct RewardPorts {
  Source<ReceivedSegment>& trajectories;
  Source<wire::Task>& tasks;
  Sink<wire::Reward>& rewards;
  Sink<wire::TaskEmbedding>& embeddings;
  Counters& counters;  // shared with the transport (its drops count here too)
};

class RewardCore {
 public:
  // `model` must match reward.window (throws std::invalid_argument); call
  // ValidateServerConfig first.
  RewardCore(const config::RunConfig& cfg, uint32_t shard, std::unique_ptr<VideoTextModel> model, RewardPorts ports);
  ~RewardCore();
  RewardCore(const RewardCore&) = delete;
  RewardCore& operator=(const RewardCore&) = delete;

  // Serves until `stop` is requested (see the contract above).
  void Run(const StopToken& stop);
  ServerStats Stats() const;
  uint64_t model_hash() const;
  const VideoTextModel& model() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lift::reward
