// Cutting one environment's episode into self-contained Trajectory segments
// (msgs/lift.idl): a segment of T steps carries T + H - 1 frames, frame i
// being s_{first_step + 1 - (H-1) + i} with the index clamped at 0 (frame 0
// replicated at episode start). So step t's reward window (H frames) ends at
// s_{t+1}, and the observation the policy acted on at step t is frame
// (H-2) + (t - first_step).
//
// A segment is cut when it reaches segment_steps, when the policy version
// changes (each segment has one version), and at episode end. Plain C++, one
// builder per environment, used by one thread.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "lift/dds/wire.h"

namespace lift::actors {

// A segment is the Trajectory message itself (lift/dds/wire.h): the builder
// fills the segment fields; the actor adds actor_id, run_id, incarnation and
// the success counters before it writes.
using SegmentData = wire::Trajectory;

class SegmentBuilder {
 public:
  // window_h = H >= 2; segment_steps >= 1.
  SegmentBuilder(uint32_t env_id, int height, int width, int window_h, int segment_steps);

  // Starts an episode whose first observation s_0 is `first_frame`.
  void BeginEpisode(uint64_t episode_id, const std::string& task_id, const uint8_t* first_frame);
  // Records one step: at observation s_t the policy (version) chose action
  // with log_prob and value; the world answered with `done` (kStep* flags)
  // and the next observation s_{t+1}. Returns the segments finished by this
  // step (full or version change); when `done` != 0 the final segment waits
  // for EndEpisode.
  std::vector<SegmentData> Step(uint16_t action, float log_prob, float value, uint64_t policy_version, uint8_t done,
                                const uint8_t* next_frame);
  // After a step with done != 0: the final segment, with the value of the
  // last observation (used by the learner when the episode was truncated).
  SegmentData EndEpisode(float bootstrap_value);
  // The environment lost the episode (a bridge that died or sent a malformed
  // observation): its open segment is discarded, nothing more is written;
  // the learner drops the episode's earlier segments as a gap.
  void AbandonEpisode();

  bool in_episode() const { return in_episode_; }
  bool awaiting_end() const { return awaiting_end_; }
  int episode_steps() const { return step_; }
  uint64_t next_seq() const { return seq_; }

 private:
  SegmentData Cut(bool last, float bootstrap_value);
  const uint8_t* FrameAt(int64_t index) const;  // s_index, clamped at 0

  uint32_t env_id_;
  int height_, width_, window_, segment_steps_;
  size_t frame_bytes_;
  bool in_episode_ = false;
  bool awaiting_end_ = false;
  uint64_t episode_id_ = 0;
  std::string task_id_;
  uint64_t seq_ = 0;
  uint32_t segment_index_ = 0;
  int step_ = 0;           // steps taken in the episode
  int segment_first_ = 0;  // first step of the open segment
  uint64_t segment_version_ = 0;
  std::vector<uint16_t> actions_;
  std::vector<float> log_probs_, values_;
  std::vector<uint8_t> done_;
  // Observations s_{frames_base_} .. s_{step_}.
  std::deque<std::vector<uint8_t>> frames_;
  int64_t frames_base_ = 0;
};

}  // namespace lift::actors
