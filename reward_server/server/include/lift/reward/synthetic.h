// Synthetic Trajectory segments and Tasks for the reward server's tests and
// load generator: an owned lift_msgs_Trajectory whose sequences point at
// buffers this struct keeps alive (msgs/lift.idl frame layout).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "lift/dds/topics.h"

namespace lift::reward {

struct OwnedTrajectory {
  lift_msgs_Trajectory msg{};
  std::vector<uint8_t> frames;  // (T + H - 1) * h * w * 3
  std::vector<uint16_t> actions;
  std::vector<float> log_probs;
  std::vector<float> values;
  std::vector<uint8_t> done;
  // Re-points msg's sequences at the buffers (after a copy or a resize).
  void Bind();
};

struct SyntheticSegment {
  std::string run_id;
  std::string task_id;
  uint32_t actor_id = 0;
  uint32_t env_id = 0;
  uint64_t incarnation = 1;
  uint64_t seq = 0;
  uint64_t episode_id = 0;
  uint32_t segment_index = 0;
  int num_steps = 50;
  int window = 16;  // H: H-1 context frames
  int height = 64;
  int width = 64;
  uint64_t pixel_seed = 0;  // frames are a deterministic function of it
};

// Random-looking frames with smooth structure (so models see varied input).
OwnedTrajectory MakeSyntheticTrajectory(const SyntheticSegment& s);

struct OwnedTask {
  lift_msgs_Task msg{};
  std::vector<std::array<char, 257>> negatives_storage;
};
OwnedTask MakeTask(const std::string& run_id, const std::string& task_id, const std::string& instruction,
                   const std::vector<std::string>& negatives = {}, uint32_t revision = 1);

}  // namespace lift::reward
