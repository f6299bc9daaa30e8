// The batched reward server (lift-reward): reads Trajectory segments of one
// shard, scores every step with the video-text model (frame-once, dynamic
// batching across segments of many actors), publishes Reward (keyed like the
// segment) and TaskEmbedding (one per task id, transient-local,
// republished when the Task's revision changes).
//
// This is the DDS adapter: the shard's Trajectory reader (the checks of
// lift/dds/checks.h: bad_size, bad_value, wrong_run, counted as
// "dropped.<reason>"), the run's Task reader and the Reward and
// TaskEmbedding writers become the ports of lift::reward::RewardCore
// (reward_core.h: threads, batching, back-pressure, the other drops), plus
// the Status heartbeat. The bounded DDS reader is what pushes back on the
// actors when the core's queue is full.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "lift/common/config.h"
#include "lift/common/counters.h"
#include "lift/common/stop.h"
#include "lift/dds/participant.h"
#include "lift/reward/reward_core.h"
#include "lift/reward/video_text_model.h"
#include "run_config.pb.h"

namespace lift::reward {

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
