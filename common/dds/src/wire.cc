#include "lift/dds/wire.h"

#include "lift/dds/seq.h"

namespace lift::wire {
namespace {

// Copies a bounded string and remembers the first field that did not fit.
template <typename C, size_t N>
void Put(Encoded<C>* e, const char* field, char (&dst)[N], const std::string& value) {
  if (!dds::SetString(dst, value) && e->truncated.empty()) e->truncated = field;
}

// A string sequence bounded to `max_items` of bounded strings.
template <typename C, typename Seq, size_t N>
void PutStrings(Encoded<C>* e, const char* field, Seq* seq, const std::vector<std::string>& values, size_t max_items,
                std::vector<std::array<char, N>>* storage) {
  std::vector<std::string> kept(values.begin(), values.begin() + std::min(max_items, values.size()));
  bool cut = kept.size() < values.size();
  for (const auto& s : kept) cut = cut || s.size() > N - 1;
  if (cut && e->truncated.empty()) e->truncated = field;
  dds::BorrowStrings(seq, kept, storage);
}

}  // namespace

Encoded<lift_msgs_Scene> ToSample(const Scene& v) {
  Encoded<lift_msgs_Scene> e;
  auto& s = e.sample;
  Put(&e, "start_state", s.start_state, v.start_state);
  Put(&e, "run_id", s.run_id, v.run_id);
  Put(&e, "setup", s.setup, v.setup);
  s.world_seed = v.world_seed;
  PutStrings(&e, "blocks_seen", &s.blocks_seen, v.blocks_seen, 64, &e.strings32_a);
  PutStrings(&e, "entities_faced", &s.entities_faced, v.entities_faced, 64, &e.strings32_b);
  Put(&e, "item_in_hand", s.item_in_hand, v.item_in_hand);
  s.actor_id = v.actor_id;
  s.incarnation = v.incarnation;
  return e;
}

Scene FromSample(const lift_msgs_Scene& s) {
  Scene v;
  v.start_state = dds::GetString(s.start_state);
  v.run_id = dds::GetString(s.run_id);
  v.setup = dds::GetString(s.setup);
  v.world_seed = s.world_seed;
  v.blocks_seen = dds::StringsToVector(s.blocks_seen);
  v.entities_faced = dds::StringsToVector(s.entities_faced);
  v.item_in_hand = dds::GetString(s.item_in_hand);
  v.actor_id = s.actor_id;
  v.incarnation = s.incarnation;
  return v;
}

Encoded<lift_msgs_Task> ToSample(const Task& v) {
  Encoded<lift_msgs_Task> e;
  auto& s = e.sample;
  Put(&e, "task_id", s.task_id, v.task_id);
  Put(&e, "run_id", s.run_id, v.run_id);
  Put(&e, "setup", s.setup, v.setup);
  s.world_seed = v.world_seed;
  Put(&e, "instruction", s.instruction, v.instruction);
  PutStrings(&e, "negatives", &s.negatives, v.negatives, 16, &e.strings256);
  Put(&e, "backend", s.backend, v.backend);
  s.prompt_hash = v.prompt_hash;
  s.revision = v.revision;
  return e;
}

Task FromSample(const lift_msgs_Task& s) {
  Task v;
  v.task_id = dds::GetString(s.task_id);
  v.run_id = dds::GetString(s.run_id);
  v.setup = dds::GetString(s.setup);
  v.world_seed = s.world_seed;
  v.instruction = dds::GetString(s.instruction);
  v.negatives = dds::StringsToVector(s.negatives);
  v.backend = dds::GetString(s.backend);
  v.prompt_hash = s.prompt_hash;
  v.revision = s.revision;
  return v;
}

Encoded<lift_msgs_TaskEmbedding> ToSample(const TaskEmbedding& v) {
  Encoded<lift_msgs_TaskEmbedding> e;
  auto& s = e.sample;
  Put(&e, "task_id", s.task_id, v.task_id);
  Put(&e, "run_id", s.run_id, v.run_id);
  Put(&e, "instruction", s.instruction, v.instruction);
  s.reward_model_hash = v.reward_model_hash;
  dds::Borrow(&s.embedding, v.embedding);
  return e;
}

TaskEmbedding FromSample(const lift_msgs_TaskEmbedding& s) {
  TaskEmbedding v;
  v.task_id = dds::GetString(s.task_id);
  v.run_id = dds::GetString(s.run_id);
  v.instruction = dds::GetString(s.instruction);
  v.reward_model_hash = s.reward_model_hash;
  v.embedding = dds::SeqToVector(s.embedding);
  return v;
}

Encoded<lift_msgs_Trajectory> ToSample(const Trajectory& v) {
  Encoded<lift_msgs_Trajectory> e;
  auto& s = e.sample;
  s.actor_id = v.actor_id;
  s.env_id = v.env_id;
  Put(&e, "run_id", s.run_id, v.run_id);
  s.incarnation = v.incarnation;
  s.seq = v.seq;
  Put(&e, "task_id", s.task_id, v.task_id);
  s.episode_id = v.episode_id;
  s.segment_index = v.segment_index;
  s.last_segment = v.last_segment;
  s.first_step = v.first_step;
  s.num_steps = v.num_steps;
  s.context_frames = v.context_frames;
  s.height = v.height;
  s.width = v.width;
  dds::Borrow(&s.frames, v.frames);
  dds::Borrow(&s.actions, v.actions);
  dds::Borrow(&s.log_probs, v.log_probs);
  dds::Borrow(&s.values, v.values);
  dds::Borrow(&s.done, v.done);
  s.bootstrap_value = v.bootstrap_value;
  s.policy_version = v.policy_version;
  dds::Borrow(&s.success_counters, v.success_counters);
  return e;
}

Trajectory FromSample(const lift_msgs_Trajectory& s) {
  Trajectory v;
  v.actor_id = s.actor_id;
  v.env_id = s.env_id;
  v.run_id = dds::GetString(s.run_id);
  v.incarnation = s.incarnation;
  v.seq = s.seq;
  v.task_id = dds::GetString(s.task_id);
  v.episode_id = s.episode_id;
  v.segment_index = s.segment_index;
  v.last_segment = s.last_segment;
  v.first_step = s.first_step;
  v.num_steps = s.num_steps;
  v.context_frames = s.context_frames;
  v.height = s.height;
  v.width = s.width;
  v.frames = dds::SeqToVector(s.frames);
  v.actions = dds::SeqToVector(s.actions);
  v.log_probs = dds::SeqToVector(s.log_probs);
  v.values = dds::SeqToVector(s.values);
  v.done = dds::SeqToVector(s.done);
  v.bootstrap_value = s.bootstrap_value;
  v.policy_version = s.policy_version;
  v.success_counters = dds::SeqToVector(s.success_counters);
  return v;
}

Encoded<lift_msgs_Reward> ToSample(const Reward& v) {
  Encoded<lift_msgs_Reward> e;
  auto& s = e.sample;
  s.actor_id = v.actor_id;
  s.env_id = v.env_id;
  Put(&e, "run_id", s.run_id, v.run_id);
  s.incarnation = v.incarnation;
  s.seq = v.seq;
  s.episode_id = v.episode_id;
  s.segment_index = v.segment_index;
  s.reward_server_id = v.reward_server_id;
  s.reward_model_hash = v.reward_model_hash;
  dds::Borrow(&s.scores, v.scores);
  return e;
}

Reward FromSample(const lift_msgs_Reward& s) {
  Reward v;
  v.actor_id = s.actor_id;
  v.env_id = s.env_id;
  v.run_id = dds::GetString(s.run_id);
  v.incarnation = s.incarnation;
  v.seq = s.seq;
  v.episode_id = s.episode_id;
  v.segment_index = s.segment_index;
  v.reward_server_id = s.reward_server_id;
  v.reward_model_hash = s.reward_model_hash;
  v.scores = dds::SeqToVector(s.scores);
  return v;
}

Encoded<lift_msgs_Weights> ToSample(const Weights& v) {
  Encoded<lift_msgs_Weights> e;
  auto& s = e.sample;
  Put(&e, "model_name", s.model_name, v.model_name);
  Put(&e, "run_id", s.run_id, v.run_id);
  s.version = v.version;
  s.learner_incarnation = v.learner_incarnation;
  s.content_hash = v.content_hash;
  dds::Borrow(&s.blob, v.blob);
  return e;
}

Weights FromSample(const lift_msgs_Weights& s) {
  Weights v;
  v.model_name = dds::GetString(s.model_name);
  v.run_id = dds::GetString(s.run_id);
  v.version = s.version;
  v.learner_incarnation = s.learner_incarnation;
  v.content_hash = s.content_hash;
  v.blob = dds::SeqToVector(s.blob);
  return v;
}

Encoded<lift_msgs_Model> ToSample(const Model& v) {
  Encoded<lift_msgs_Model> e;
  auto& s = e.sample;
  Put(&e, "model_name", s.model_name, v.model_name);
  Put(&e, "run_id", s.run_id, v.run_id);
  Put(&e, "architecture", s.architecture, v.architecture);
  s.content_hash = v.content_hash;
  dds::Borrow(&s.blob, v.blob);
  return e;
}

Model FromSample(const lift_msgs_Model& s) {
  Model v;
  v.model_name = dds::GetString(s.model_name);
  v.run_id = dds::GetString(s.run_id);
  v.architecture = dds::GetString(s.architecture);
  v.content_hash = s.content_hash;
  v.blob = dds::SeqToVector(s.blob);
  return v;
}

}  // namespace lift::wire
