// The topics of the lift system: names, C types, QoS profiles, partitions.
// One place names every QoS decision (see docs/dds.md for the reasons).
#pragma once

#include <string>

#include "lift.h"  // idlc-generated C types (lift_msgs_*)
#include "lift/dds/participant.h"

namespace lift::dds {

// Topic kinds; each has one QoS profile.
enum class TopicKind {
  kScene,          // reliable, transient-local, keep-last 1 per start state
  kTask,           // reliable, transient-local, keep-last 1 per task id
  kTaskEmbedding,  // reliable, transient-local, keep-last 1 per task id
  kTrajectory,     // reliable, volatile, keep-all; reader bounded (back-pressure)
  kReward,         // reliable, volatile, keep-all; reader bounded
  kWeights,        // reliable, transient-local, keep-last 1 (newest version only)
  kModel,          // reliable, transient-local, keep-last 1
  kStatus,         // best-effort, volatile, keep-last 1 per (role, id)
};

const char* TopicKindName(TopicKind kind);

template <typename T>
struct TopicTraits;

#define LIFT_DDS_TOPIC(CType, Name, Kind)                                       \
  template <>                                                                   \
  struct TopicTraits<CType> {                                                   \
    static const dds_topic_descriptor_t* Descriptor() { return &CType##_desc; } \
    static constexpr const char* kName = Name;                                  \
    static constexpr TopicKind kKind = Kind;                                    \
  }

LIFT_DDS_TOPIC(lift_msgs_Scene, "lift_scene", TopicKind::kScene);
LIFT_DDS_TOPIC(lift_msgs_Task, "lift_task", TopicKind::kTask);
LIFT_DDS_TOPIC(lift_msgs_TaskEmbedding, "lift_task_embedding", TopicKind::kTaskEmbedding);
LIFT_DDS_TOPIC(lift_msgs_Trajectory, "lift_trajectory", TopicKind::kTrajectory);
LIFT_DDS_TOPIC(lift_msgs_Reward, "lift_reward", TopicKind::kReward);
LIFT_DDS_TOPIC(lift_msgs_Weights, "lift_weights", TopicKind::kWeights);
LIFT_DDS_TOPIC(lift_msgs_Model, "lift_model", TopicKind::kModel);
LIFT_DDS_TOPIC(lift_msgs_Status, "lift_status", TopicKind::kStatus);
#undef LIFT_DDS_TOPIC

// Partitions. Every topic of a run lives under the run id:
//   trajectories of actor i: "<run>.shard.<i mod M>"; reward server k reads
//   "<run>.shard.<k>" and writes its Rewards there too; the learner reads
//   both topics with "<run>.shard.*"; everything else is in "<run>".
std::string RunPartition(const std::string& run_id);
std::string ShardPartition(const std::string& run_id, uint32_t shard);
std::string AllShardsPattern(const std::string& run_id);

struct WriterOptions {
  // Keep-all writers block at most this long when readers are full, then
  // Write returns Timeout (the sample is not written).
  Duration max_blocking = std::chrono::milliseconds(200);
  // Override the profile's history depth (keep-last kinds only); 0 = profile.
  int history_depth = 0;
  // > 0: Cyclone's asynchronous write. dds_write serializes the sample into
  // the writer's history and queues its packets; the domain's "sendq" thread
  // sends them. The latency budget is request-offered: a reader matches only
  // if it requests at least this much (lift readers accept any budget).
  Duration latency_budget = Duration(0);
};

struct ReaderOptions {
  // Bound on samples held in the reader (keep-all kinds): the source of
  // back-pressure. 0 = profile default (64 trajectories, 1024 rewards).
  int max_samples = 0;
  // Override the history depth (keep-last kinds, Status included); 0 = profile.
  int history_depth = 0;
  // Best-effort reader even on reliable topics (monitors: never slow writers).
  bool best_effort = false;
  // Volatile reader on a transient-local topic: only samples written after
  // it matched (e.g. a monitor of new Weights). Late-joiner history can
  // still leak in (Cyclone #83): check versions.
  bool volatile_durability = false;
};

// Fills qos with the profile of `kind` for a writer / reader.
void ApplyWriterQos(TopicKind kind, const WriterOptions& options, dds_qos_t* qos);
void ApplyReaderQos(TopicKind kind, const ReaderOptions& options, dds_qos_t* qos);

}  // namespace lift::dds
