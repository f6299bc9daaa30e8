// The transport side of one ActorCore for tests (test code only): a small
// run over TinyConfig's frames and in-memory ports fed as the learner,
// proposer and reward server would feed them. Used by actor_core_test.cc
// and the bridge suite (tests/bridge).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "lift/actors/actor_core.h"
#include "lift/common/ports.h"
#include "lift/common/tensor_blob.h"
#include "lift/policy/policy.h"
#include "lift/policy/testing.h"
#include "lift/tasks/tasks.h"

namespace lift::actors::testing {

inline std::vector<uint8_t> Bytes(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

// One actor, one setup (milk_cow) with 2 start states, ASYNC, 2 envs of
// 6-step episodes cut into 4-step segments, TinyConfig's 16x16 frames.
inline config::RunConfig SmallRun(const std::string& run_id, uint32_t max_episodes) {
  config::RunConfig c;
  c.set_run_id(run_id);
  c.set_num_actors(1);
  c.mutable_world()->set_height(16);  // TinyConfig's frames
  c.mutable_world()->set_width(16);
  c.mutable_world()->set_max_steps(6);
  c.mutable_world()->add_setups("milk_cow");
  c.mutable_learner()->set_training_seeds_per_setup(2);  // 2 start states
  c.mutable_learner()->set_mode(config::ASYNC);
  c.mutable_reward()->set_window(2);
  c.mutable_actor()->set_envs_per_actor(2);
  c.mutable_actor()->set_segment_steps(4);
  c.mutable_actor()->set_max_episodes(max_episodes);
  c.mutable_actor()->set_write_deadline_s(1);
  c.mutable_dds()->set_startup_deadline_s(5);
  return c;
}

struct ActorTransport {
  explicit ActorTransport(const config::RunConfig& c) : cfg(c) {}

  void PushModel(policy::PolicyNet net) {
    const TensorBlob frozen = EncodeTensors(net->FrozenNamed());
    models.Push(
        {"policy", cfg.run_id(), policy::PolicyConfigToText(net->config()), frozen.content_hash, Bytes(frozen.bytes)});
  }
  wire::Weights MakeWeights(policy::PolicyNet net, uint64_t version, uint64_t learner_incarnation,
                            bool last = false) const {
    std::map<std::string, std::string> meta;
    if (last) meta[wire::kLastWeightsKey] = "1";
    const TensorBlob trainable = EncodeTensors(net->TrainableNamed(), meta);
    return {"policy", cfg.run_id(), version, learner_incarnation, trainable.content_hash, Bytes(trainable.bytes)};
  }
  // A Task ("milk a cow") and its 8-wide one-hot TaskEmbedding per training
  // task; the hot index is hot_index(task id).
  template <typename HotIndex>
  void PushTasks(HotIndex hot_index) {
    for (const std::string& id : tasks::TrainingTaskIds(cfg)) {
      wire::Task t;
      t.task_id = id;
      t.run_id = cfg.run_id();
      t.instruction = "milk a cow";
      tasks.Push(t);
      wire::TaskEmbedding e;
      e.task_id = id;
      e.run_id = cfg.run_id();
      e.instruction = t.instruction;
      e.embedding.assign(8, 0.f);
      e.embedding[static_cast<size_t>(hot_index(id)) % 8] = 1.f;
      embeddings.Push(e);
    }
  }

  config::RunConfig cfg;
  MemorySource<wire::Model> models;
  MemorySource<wire::Weights> weights;
  MemorySource<wire::Task> tasks;
  MemorySource<wire::TaskEmbedding> embeddings;
  MemorySink<wire::Scene> scenes;
  MemorySink<wire::Trajectory> trajectories;
  Counters counters;
  StopToken stop;
};

}  // namespace lift::actors::testing
