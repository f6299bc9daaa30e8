#include "probe_samples.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "lift/common/hash.h"
#include "lift/common/tensor_set.h"
#include "lift/dds/seq.h"

namespace lift::dds::probe {
namespace {

uint64_t SplitMix(uint64_t* state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

uint64_t SampleSeed(const SampleSpec& spec) {
  return spec.seed * 0x100000001B3ULL ^ (spec.index + 1) * 0x9E3779B97F4A7C15ULL;
}

uint32_t Key(const SampleSpec& spec) { return static_cast<uint32_t>(spec.index % (spec.keys == 0 ? 1 : spec.keys)); }

// Finite floats in [-1, 1).
void FillFloats(uint64_t seed, std::vector<float>* out, size_t n) {
  out->resize(n);
  uint64_t state = seed;
  for (size_t i = 0; i < n; ++i) {
    (*out)[i] = static_cast<float>(static_cast<double>(SplitMix(&state) >> 11) * 0x1.0p-52 - 1.0);
  }
}

std::string SeqHash(const void* data, size_t bytes) {
  return HashHex(data == nullptr ? Hash64("", 0) : Hash64(data, bytes));
}

template <typename Seq>
nlohmann::json SeqJson(const Seq& seq) {
  return {{"length", seq._length}, {"hash", SeqHash(seq._buffer, size_t{seq._length} * sizeof(*seq._buffer))}};
}

// Weights / Model payload: random bytes, or a forged TensorSet.
void FillBlob(const SampleSpec& spec, SampleStorage* st) {
  if (spec.corrupt == "overflow_shape") {
    // 2^33 x 2^31 floats: the product is 0 modulo 2^64, like the empty data.
    const std::string forged = ForgedTensorSet("policy.weight", "float32", {int64_t{1} << 33, int64_t{1} << 31}, "");
    st->bytes.assign(forged.begin(), forged.end());
    return;
  }
  st->bytes.resize(spec.size);
  FillBytes(SampleSeed(spec), st->bytes.data(), st->bytes.size());
}

}  // namespace

void FillBytes(uint64_t seed, uint8_t* data, size_t n) {
  uint64_t state = seed;
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const uint64_t v = SplitMix(&state);
    std::memcpy(data + i, &v, 8);
  }
  if (i < n) {
    const uint64_t v = SplitMix(&state);
    std::memcpy(data + i, &v, n - i);
  }
}

const std::vector<std::string>& PoisonKinds(const std::string& topic) {
  static const std::map<std::string, std::vector<std::string>> kinds = {
      {"trajectory", {"frames", "actions", "nan_bootstrap", "huge_value", "positive_log_prob"}},
      {"reward", {"nan_score", "huge_score"}},
      {"task_embedding", {"nan_embedding"}},
      {"weights", {"overflow_shape"}},
      {"model", {"overflow_shape"}},
  };
  static const std::vector<std::string> none;
  auto it = kinds.find(topic);
  return it == kinds.end() ? none : it->second;
}

const std::vector<std::string>& TopicNames() {
  static const std::vector<std::string> names = {"scene",  "task",    "task_embedding", "trajectory",
                                                 "reward", "weights", "model",          "status"};
  return names;
}

void Fill(const SampleSpec& spec, SampleStorage* st, lift_msgs_Scene* out) {
  *out = lift_msgs_Scene{};
  const uint32_t key = Key(spec);
  SetString(out->start_state, "milk_cow/" + std::to_string(key));
  SetString(out->run_id, spec.run_id);
  SetString(out->setup, "milk_cow");
  out->world_seed = static_cast<uint32_t>(spec.version);
  BorrowStrings(&out->blocks_seen, {"grass", "wheat", "block" + std::to_string(spec.index)}, &st->s32a);
  BorrowStrings(&out->entities_faced, {"cow"}, &st->s32b);
  SetString(out->item_in_hand, spec.index % 2 ? "bucket" : "");
  out->actor_id = static_cast<uint32_t>(spec.index);
  out->incarnation = SampleSeed(spec);
}

void Fill(const SampleSpec& spec, SampleStorage* st, lift_msgs_Task* out) {
  *out = lift_msgs_Task{};
  const uint32_t key = Key(spec);
  SetString(out->task_id, "milk_cow/" + std::to_string(key));
  SetString(out->run_id, spec.run_id);
  SetString(out->setup, "milk_cow");
  out->world_seed = key;
  SetString(out->instruction,
            "milk the cow, sample " + std::to_string(spec.index) + " v" + std::to_string(spec.version));
  std::vector<std::string> negatives;
  for (int i = 0; i < 3; ++i) negatives.push_back("negative " + std::to_string(spec.index * 3 + i));
  BorrowStrings(&out->negatives, negatives, &st->s256);
  SetString(out->backend, "builtin");
  out->prompt_hash = SampleSeed(spec);
  out->revision = static_cast<uint32_t>(spec.version);
}

void Fill(const SampleSpec& spec, SampleStorage* st, lift_msgs_TaskEmbedding* out) {
  *out = lift_msgs_TaskEmbedding{};
  SetString(out->task_id, "milk_cow/" + std::to_string(Key(spec)));
  SetString(out->run_id, spec.run_id);
  SetString(out->instruction, "milk the cow " + std::to_string(spec.index));
  out->reward_model_hash = spec.version;
  FillFloats(SampleSeed(spec), &st->f1, std::max<size_t>(1, spec.size / 4));
  double norm2 = 0;
  for (float v : st->f1) norm2 += double{v} * v;
  const double inv = norm2 > 0 ? 1.0 / std::sqrt(norm2) : 1.0;
  for (float& v : st->f1) v = static_cast<float>(v * inv);
  if (norm2 == 0) st->f1[0] = 1;
  if (spec.corrupt == "nan_embedding") st->f1[0] = std::numeric_limits<float>::quiet_NaN();
  Borrow(&out->embedding, st->f1);
}

void Fill(const SampleSpec& spec, SampleStorage* st, lift_msgs_Trajectory* out) {
  *out = lift_msgs_Trajectory{};
  out->actor_id = 0;
  out->env_id = Key(spec);
  SetString(out->run_id, spec.run_id);
  out->incarnation = spec.seed;
  out->seq = spec.index;
  SetString(out->task_id, "milk_cow/0");
  out->episode_id = spec.index / 4;
  out->segment_index = static_cast<uint32_t>(spec.index % 4);
  out->last_segment = spec.index % 4 == 3;
  out->context_frames = spec.context_frames;
  out->height = spec.height;
  out->width = spec.width;
  const size_t frame_bytes = size_t{spec.height} * spec.width * 3;
  const size_t frames = std::max<size_t>(spec.context_frames + 1, spec.size / frame_bytes);
  const uint32_t steps = static_cast<uint32_t>(frames - spec.context_frames);
  out->num_steps = steps;
  out->first_step = out->segment_index * steps;
  st->bytes.resize(frames * frame_bytes);
  FillBytes(SampleSeed(spec), st->bytes.data(), st->bytes.size());
  st->u16.resize(steps);
  for (uint32_t i = 0; i < steps; ++i) st->u16[i] = static_cast<uint16_t>((spec.index + i) % 23);
  FillFloats(SampleSeed(spec) + 1, &st->f1, steps);
  for (float& v : st->f1) v = -std::abs(v);  // log-probs: <= 0
  FillFloats(SampleSeed(spec) + 2, &st->f2, steps);
  if (spec.corrupt == "positive_log_prob") st->f1[0] = 0.5f;
  if (spec.corrupt == "huge_value") st->f2[0] = 1e30f;
  st->flags.assign(steps, lift_msgs_kStepContinues);
  if (out->last_segment) st->flags.back() = lift_msgs_kStepTruncated;
  st->i32.assign(4, static_cast<int32_t>(spec.index));
  Borrow(&out->frames, st->bytes.data(), st->bytes.size() - (spec.corrupt == "frames" ? 1 : 0));
  Borrow(&out->actions, st->u16.data(), st->u16.size() - (spec.corrupt == "actions" ? 1 : 0));
  Borrow(&out->log_probs, st->f1);
  Borrow(&out->values, st->f2);
  Borrow(&out->done, st->flags);
  out->bootstrap_value = spec.corrupt == "nan_bootstrap" ? std::numeric_limits<float>::quiet_NaN() : 0.5f;
  out->policy_version = spec.version;
  Borrow(&out->success_counters, st->i32);
}

void Fill(const SampleSpec& spec, SampleStorage* st, lift_msgs_Reward* out) {
  *out = lift_msgs_Reward{};
  out->actor_id = 0;
  out->env_id = Key(spec);
  SetString(out->run_id, spec.run_id);
  out->incarnation = spec.seed;
  out->seq = spec.index;
  out->episode_id = spec.version;
  out->segment_index = static_cast<uint32_t>(spec.index % 4);
  out->reward_server_id = 1;
  out->reward_model_hash = SampleSeed(spec);
  FillFloats(SampleSeed(spec), &st->f1, std::max<size_t>(1, spec.size / 4));
  if (spec.corrupt == "nan_score") st->f1[0] = std::numeric_limits<float>::quiet_NaN();
  if (spec.corrupt == "huge_score") st->f1[0] = 1e30f;
  Borrow(&out->scores, st->f1);
}

void Fill(const SampleSpec& spec, SampleStorage* st, lift_msgs_Weights* out) {
  *out = lift_msgs_Weights{};
  SetString(out->model_name, "policy" + std::to_string(Key(spec)));
  SetString(out->run_id, spec.run_id);
  out->version = spec.version;
  out->learner_incarnation = spec.seed;
  FillBlob(spec, st);
  out->content_hash = Hash64(st->bytes.data(), st->bytes.size());
  Borrow(&out->blob, st->bytes);
}

void Fill(const SampleSpec& spec, SampleStorage* st, lift_msgs_Model* out) {
  *out = lift_msgs_Model{};
  SetString(out->model_name, "policy" + std::to_string(Key(spec)));
  SetString(out->run_id, spec.run_id);
  SetString(out->architecture, "hidden: 256 layers: 2 version: " + std::to_string(spec.version));
  FillBlob(spec, st);
  out->content_hash = Hash64(st->bytes.data(), st->bytes.size());
  Borrow(&out->blob, st->bytes);
}

void Fill(const SampleSpec& spec, SampleStorage* st, lift_msgs_Status* out) {
  *out = lift_msgs_Status{};
  SetString(out->role, "probe");
  out->id = Key(spec);
  SetString(out->run_id, spec.run_id);
  SetString(out->host, "localhost");
  out->pid = static_cast<uint32_t>(spec.index);
  out->incarnation = spec.seed;
  out->policy_version = spec.version;
  out->uptime_s = 0.25 * static_cast<double>(spec.index);
  SetString(out->state, "running");
  const size_t n = std::min<size_t>(64, std::max<size_t>(1, spec.size / sizeof(lift_msgs_StatusValue)));
  st->values.assign(n, lift_msgs_StatusValue{});
  for (size_t i = 0; i < n; ++i) {
    SetString(st->values[i].name, "value" + std::to_string(i));
    st->values[i].value = static_cast<double>(spec.index) + 0.125 * static_cast<double>(i);
  }
  Borrow(&out->values, st->values);
}

nlohmann::json Describe(const lift_msgs_Scene& s) {
  return {{"start_state", GetString(s.start_state)},
          {"run_id", GetString(s.run_id)},
          {"setup", GetString(s.setup)},
          {"world_seed", s.world_seed},
          {"blocks_seen", StringsToVector(s.blocks_seen)},
          {"entities_faced", StringsToVector(s.entities_faced)},
          {"item_in_hand", GetString(s.item_in_hand)},
          {"actor_id", s.actor_id},
          {"incarnation", s.incarnation}};
}

nlohmann::json Describe(const lift_msgs_Task& s) {
  return {{"task_id", GetString(s.task_id)},
          {"run_id", GetString(s.run_id)},
          {"setup", GetString(s.setup)},
          {"world_seed", s.world_seed},
          {"instruction", GetString(s.instruction)},
          {"negatives", StringsToVector(s.negatives)},
          {"backend", GetString(s.backend)},
          {"prompt_hash", s.prompt_hash},
          {"revision", s.revision}};
}

nlohmann::json Describe(const lift_msgs_TaskEmbedding& s) {
  return {{"task_id", GetString(s.task_id)},
          {"run_id", GetString(s.run_id)},
          {"instruction", GetString(s.instruction)},
          {"reward_model_hash", s.reward_model_hash},
          {"embedding", SeqJson(s.embedding)}};
}

nlohmann::json Describe(const lift_msgs_Trajectory& s) {
  return {{"actor_id", s.actor_id},
          {"env_id", s.env_id},
          {"run_id", GetString(s.run_id)},
          {"incarnation", s.incarnation},
          {"seq", s.seq},
          {"task_id", GetString(s.task_id)},
          {"episode_id", s.episode_id},
          {"segment_index", s.segment_index},
          {"last_segment", s.last_segment},
          {"first_step", s.first_step},
          {"num_steps", s.num_steps},
          {"context_frames", s.context_frames},
          {"height", s.height},
          {"width", s.width},
          {"frames", SeqJson(s.frames)},
          {"actions", SeqJson(s.actions)},
          {"log_probs", SeqJson(s.log_probs)},
          {"values", SeqJson(s.values)},
          {"done", SeqJson(s.done)},
          {"bootstrap_value", s.bootstrap_value},
          {"policy_version", s.policy_version},
          {"success_counters", SeqToVector(s.success_counters)}};
}

nlohmann::json Describe(const lift_msgs_Reward& s) {
  return {{"actor_id", s.actor_id},
          {"env_id", s.env_id},
          {"run_id", GetString(s.run_id)},
          {"incarnation", s.incarnation},
          {"seq", s.seq},
          {"episode_id", s.episode_id},
          {"segment_index", s.segment_index},
          {"reward_server_id", s.reward_server_id},
          {"reward_model_hash", s.reward_model_hash},
          {"scores", SeqJson(s.scores)}};
}

nlohmann::json Describe(const lift_msgs_Weights& s) {
  const bool intact = Hash64(s.blob._buffer, s.blob._length) == s.content_hash;
  return {{"model_name", GetString(s.model_name)},        {"run_id", GetString(s.run_id)},  {"version", s.version},
          {"learner_incarnation", s.learner_incarnation}, {"content_hash", s.content_hash}, {"blob", SeqJson(s.blob)},
          {"blob_matches_content_hash", intact}};
}

nlohmann::json Describe(const lift_msgs_Model& s) {
  const bool intact = Hash64(s.blob._buffer, s.blob._length) == s.content_hash;
  return {{"model_name", GetString(s.model_name)},
          {"run_id", GetString(s.run_id)},
          {"architecture", GetString(s.architecture)},
          {"content_hash", s.content_hash},
          {"blob", SeqJson(s.blob)},
          {"blob_matches_content_hash", intact}};
}

nlohmann::json Describe(const lift_msgs_Status& s) {
  nlohmann::json values = nlohmann::json::array();
  for (uint32_t i = 0; i < s.values._length; ++i) {
    values.push_back({GetString(s.values._buffer[i].name), s.values._buffer[i].value});
  }
  return {{"role", GetString(s.role)},
          {"id", s.id},
          {"run_id", GetString(s.run_id)},
          {"host", GetString(s.host)},
          {"pid", s.pid},
          {"incarnation", s.incarnation},
          {"policy_version", s.policy_version},
          {"uptime_s", s.uptime_s},
          {"state", GetString(s.state)},
          {"values", values}};
}

uint64_t VersionOf(const lift_msgs_Scene& s) { return s.world_seed; }
uint64_t VersionOf(const lift_msgs_Task& s) { return s.revision; }
uint64_t VersionOf(const lift_msgs_TaskEmbedding& s) { return s.reward_model_hash; }
uint64_t VersionOf(const lift_msgs_Trajectory& s) { return s.policy_version; }
uint64_t VersionOf(const lift_msgs_Reward& s) { return s.episode_id; }
uint64_t VersionOf(const lift_msgs_Weights& s) { return s.version; }
uint64_t VersionOf(const lift_msgs_Model& s) {
  const std::string arch = GetString(s.architecture);
  const auto pos = arch.rfind("version: ");
  return pos == std::string::npos ? 0 : std::stoull(arch.substr(pos + 9));
}
uint64_t VersionOf(const lift_msgs_Status& s) { return s.policy_version; }

}  // namespace lift::dds::probe
