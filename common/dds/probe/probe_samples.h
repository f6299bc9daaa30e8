// Deterministic test samples for every lift topic, and a JSON description
// of a received sample (scalar fields verbatim, each sequence as length +
// Hash64), so two processes can compare what was sent with what arrived.
// Used by lift-dds-probe, lift-bench-dds and the DDS tests.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lift/dds/topics.h"

namespace lift::dds::probe {

// What to put in sample number `index`.
struct SampleSpec {
  std::string run_id;
  uint64_t index = 0;
  uint64_t version = 1;  // the type's version field (see VersionOf)
  size_t size = 1000;    // payload bytes (frames, blob, scores, ...), approximately
  uint64_t seed = 1;
  uint32_t keys = 1;  // instances: key = index % keys
  // Poison (samples every receiver must drop and count, see PoisonKinds):
  // Trajectory "frames" (one byte short), "actions" (one short),
  // "nan_bootstrap", "huge_value" (1e30), "positive_log_prob"; Reward
  // "nan_score", "huge_score"; TaskEmbedding "nan_embedding"; Weights and
  // Model "overflow_shape" (a well-hashed TensorSet whose shape product
  // wraps around 64 bits). "" = a valid sample.
  std::string corrupt;
  uint16_t height = 64;
  uint16_t width = 64;
  uint32_t context_frames = 15;
};

// Owns the buffers a filled sample borrows; reused between samples.
struct SampleStorage {
  std::vector<uint8_t> bytes;
  std::vector<uint16_t> u16;
  std::vector<float> f1;
  std::vector<float> f2;
  std::vector<uint8_t> flags;
  std::vector<int32_t> i32;
  std::vector<std::array<char, 33>> s32a;
  std::vector<std::array<char, 33>> s32b;
  std::vector<std::array<char, 257>> s256;
  std::vector<lift_msgs_StatusValue> values;
};

// Fills `out` (zeroed first); sequences borrow `storage`.
void Fill(const SampleSpec& spec, SampleStorage* storage, lift_msgs_Scene* out);
void Fill(const SampleSpec& spec, SampleStorage* storage, lift_msgs_Task* out);
void Fill(const SampleSpec& spec, SampleStorage* storage, lift_msgs_TaskEmbedding* out);
void Fill(const SampleSpec& spec, SampleStorage* storage, lift_msgs_Trajectory* out);
void Fill(const SampleSpec& spec, SampleStorage* storage, lift_msgs_Reward* out);
void Fill(const SampleSpec& spec, SampleStorage* storage, lift_msgs_Weights* out);
void Fill(const SampleSpec& spec, SampleStorage* storage, lift_msgs_Model* out);
void Fill(const SampleSpec& spec, SampleStorage* storage, lift_msgs_Status* out);

nlohmann::json Describe(const lift_msgs_Scene& s);
nlohmann::json Describe(const lift_msgs_Task& s);
nlohmann::json Describe(const lift_msgs_TaskEmbedding& s);
nlohmann::json Describe(const lift_msgs_Trajectory& s);
nlohmann::json Describe(const lift_msgs_Reward& s);
nlohmann::json Describe(const lift_msgs_Weights& s);
nlohmann::json Describe(const lift_msgs_Model& s);
nlohmann::json Describe(const lift_msgs_Status& s);

// The field that carries SampleSpec::version for each type (policy_version,
// version, revision, ...).
uint64_t VersionOf(const lift_msgs_Scene& s);
uint64_t VersionOf(const lift_msgs_Task& s);
uint64_t VersionOf(const lift_msgs_TaskEmbedding& s);
uint64_t VersionOf(const lift_msgs_Trajectory& s);
uint64_t VersionOf(const lift_msgs_Reward& s);
uint64_t VersionOf(const lift_msgs_Weights& s);
uint64_t VersionOf(const lift_msgs_Model& s);
uint64_t VersionOf(const lift_msgs_Status& s);

// The poison kinds Fill understands for a topic (empty: none).
const std::vector<std::string>& PoisonKinds(const std::string& topic);

// Topic names accepted on the command line: scene, task, task_embedding,
// trajectory, reward, weights, model, status.
const std::vector<std::string>& TopicNames();

// Deterministic pseudo-random bytes (splitmix64) for payloads.
void FillBytes(uint64_t seed, uint8_t* data, size_t n);

}  // namespace lift::dds::probe
