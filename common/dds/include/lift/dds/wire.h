// The wire codec: one plain C++ value per message of msgs/lift.idl and its
// two conversions, the only code that knows the IDL structs field by field.
//
//   Encoded<C> e = ToSample(value)   the C sample points into `value`'s
//                                    buffers (no copy of frames, blobs,
//                                    scores): valid while `value` lives
//                                    unchanged; e.truncated names the first
//                                    field cut to its IDL bound ("" if none)
//   Value v = FromSample(sample)     an owning copy of a checked sample
//
// Producers fill a value and write ToSample(value).sample; consumers run the
// arrival checks (checks.h) on the sample, then FromSample. Round trips are
// exact for values within the IDL bounds (wire_test.cc). Status is not here:
// it is built only by StatusPublisher.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "lift.h"  // idlc-generated C types (lift_msgs_*)

namespace lift::wire {

struct Scene {
  std::string start_state;  // task id "<setup>/<world_seed>"
  std::string run_id;
  std::string setup;
  uint32_t world_seed = 0;
  std::vector<std::string> blocks_seen;     // at most 64 travel
  std::vector<std::string> entities_faced;  // at most 64 travel
  std::string item_in_hand;
  uint32_t actor_id = 0;
  uint64_t incarnation = 0;
};

struct Task {
  std::string task_id;
  std::string run_id;
  std::string setup;
  uint32_t world_seed = 0;
  std::string instruction;
  std::vector<std::string> negatives;  // at most 16 travel
  std::string backend;
  uint64_t prompt_hash = 0;
  uint32_t revision = 0;
};

struct TaskEmbedding {
  std::string task_id;
  std::string run_id;
  std::string instruction;
  uint64_t reward_model_hash = 0;
  std::vector<float> embedding;
};

struct Trajectory {
  uint32_t actor_id = 0;
  uint32_t env_id = 0;
  std::string run_id;
  uint64_t incarnation = 0;
  uint64_t seq = 0;
  std::string task_id;
  uint64_t episode_id = 0;
  uint32_t segment_index = 0;
  bool last_segment = false;
  uint32_t first_step = 0;
  uint32_t num_steps = 0;       // T
  uint32_t context_frames = 0;  // H - 1
  uint16_t height = 0;
  uint16_t width = 0;
  std::vector<uint8_t> frames;  // (T + H - 1) * height * width * 3
  std::vector<uint16_t> actions;
  std::vector<float> log_probs;
  std::vector<float> values;
  std::vector<uint8_t> done;  // lift_msgs_kStep*
  float bootstrap_value = 0;
  uint64_t policy_version = 0;
  std::vector<int32_t> success_counters;
};

struct Reward {
  uint32_t actor_id = 0;
  uint32_t env_id = 0;
  std::string run_id;
  uint64_t incarnation = 0;
  uint64_t seq = 0;
  uint64_t episode_id = 0;
  uint32_t segment_index = 0;
  uint32_t reward_server_id = 0;
  uint64_t reward_model_hash = 0;
  std::vector<float> scores;
};

// The blob's metadata on the Weights of the learner's last iteration (the
// learner.iterations-th or its stop_after): SYNC actors act no round at it.
inline constexpr char kLastWeightsKey[] = "last";

struct Weights {
  std::string model_name;
  std::string run_id;
  uint64_t version = 0;
  uint64_t learner_incarnation = 0;
  uint64_t content_hash = 0;
  std::vector<uint8_t> blob;
};

struct Model {
  std::string model_name;
  std::string run_id;
  std::string architecture;
  uint64_t content_hash = 0;
  std::vector<uint8_t> blob;
};

// A C sample and the storage its string sequences point into.
template <typename C>
struct Encoded {
  C sample{};
  std::string truncated;  // first field cut to its IDL bound, "" when none
  std::vector<std::array<char, 33>> strings32_a, strings32_b;
  std::vector<std::array<char, 257>> strings256;
};

Encoded<lift_msgs_Scene> ToSample(const Scene& v);
Encoded<lift_msgs_Task> ToSample(const Task& v);
Encoded<lift_msgs_TaskEmbedding> ToSample(const TaskEmbedding& v);
Encoded<lift_msgs_Trajectory> ToSample(const Trajectory& v);
Encoded<lift_msgs_Reward> ToSample(const Reward& v);
Encoded<lift_msgs_Weights> ToSample(const Weights& v);
Encoded<lift_msgs_Model> ToSample(const Model& v);

Scene FromSample(const lift_msgs_Scene& s);
Task FromSample(const lift_msgs_Task& s);
TaskEmbedding FromSample(const lift_msgs_TaskEmbedding& s);
Trajectory FromSample(const lift_msgs_Trajectory& s);
Reward FromSample(const lift_msgs_Reward& s);
Weights FromSample(const lift_msgs_Weights& s);
Model FromSample(const lift_msgs_Model& s);

}  // namespace lift::wire
