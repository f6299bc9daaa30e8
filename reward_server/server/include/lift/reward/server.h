// The batched reward server (lift-reward): reads Trajectory segments of one
// shard, scores every step with the video-text model (frame-once, dynamic
// batching across segments of many actors), publishes Reward (keyed like the
// segment) and TaskEmbedding (one per task id, transient-local,
// republished when the Task's revision changes).
//
// Threads (both owned here): the intake thread takes Tasks and
// Trajectories from DDS and validates them; the scorer thread owns the
// model, batches, scores and publishes. At most
// reward.server.queue_segments segments are held; when full, the intake
// stops taking trajectories, so the bounded DDS reader pushes back on the
// actors. Every wait has a deadline; Run returns within ~0.2 s of `stop`.
//
// Drops (counted "dropped.<reason>", logged rate-limited): the checks of
// lift/dds/checks.h (bad_size, bad_value, wrong_run), bad_window (context
// frames != H-1), bad_frame_size, unknown_task (no Task within
// unknown_task_deadline_s), non_finite (NaN never leaves the server),
// write_failed (the Reward write failed past write_deadline_s).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "lift/common/config.h"
#include "lift/common/counters.h"
#include "lift/common/stop.h"
#include "lift/dds/participant.h"
#include "lift/reward/video_text_model.h"
#include "run_config.pb.h"

namespace lift::reward {

struct ServerStats {
  uint64_t segments_scored = 0;
  uint64_t steps_scored = 0;
  uint64_t frames_encoded = 0;
  uint64_t batches = 0;
  uint64_t embeddings_published = 0;
  double mean_batch_fill = 0;  // segments per batch / max_batch_segments
  int queue_depth = 0;         // segments held now
  double latency_p50_ms = 0;   // DDS source timestamp -> Reward written
  double latency_p99_ms = 0;
  std::map<std::string, uint64_t> counters;  // "dropped.<reason>", ...
};

class RewardServer {
 public:
  // Creates the DDS entities at once (throws DdsError); call
  // ValidateServerConfig first. `model` must match reward.window.
  RewardServer(dds::ParticipantPtr participant, const config::RunConfig& cfg, uint32_t shard,
               std::unique_ptr<VideoTextModel> model);
  ~RewardServer();
  RewardServer(const RewardServer&) = delete;
  RewardServer& operator=(const RewardServer&) = delete;

  // Serves until `stop` is requested; publishes Status (role "reward", id
  // shard) meanwhile. Throws on setup failures, and rethrows a failure of
  // its scoring or intake thread after stopping both.
  void Run(const StopToken& stop);
  ServerStats Stats() const;
  uint64_t model_hash() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Throws ConfigError(source.Where("reward.server.<field>"), reason) when a
// reward.server / reward.window value is out of range.
void ValidateServerConfig(const config::RunConfig& cfg, const ConfigSource& source);

}  // namespace lift::reward
