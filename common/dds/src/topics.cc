#include "lift/dds/topics.h"

namespace lift::dds {

const char* TopicKindName(TopicKind kind) {
  switch (kind) {
    case TopicKind::kScene: return "Scene";
    case TopicKind::kTask: return "Task";
    case TopicKind::kTaskEmbedding: return "TaskEmbedding";
    case TopicKind::kTrajectory: return "Trajectory";
    case TopicKind::kReward: return "Reward";
    case TopicKind::kWeights: return "Weights";
    case TopicKind::kModel: return "Model";
    case TopicKind::kStatus: return "Status";
  }
  return "?";
}

std::string RunPartition(const std::string& run_id) { return run_id; }
std::string ShardPartition(const std::string& run_id, uint32_t shard) {
  return run_id + ".shard." + std::to_string(shard);
}
std::string AllShardsPattern(const std::string& run_id) { return run_id + ".shard.*"; }

namespace {

bool IsState(TopicKind kind) {
  return kind == TopicKind::kScene || kind == TopicKind::kTask || kind == TopicKind::kTaskEmbedding ||
         kind == TopicKind::kWeights || kind == TopicKind::kModel;
}

void ApplyCommon(TopicKind kind, dds_qos_t* qos) {
  if (kind == TopicKind::kStatus) {
    dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
    return;
  }
  // Liveliness lease: a dead actor / reward server is noticed within ~3 s.
  dds_qset_liveliness(qos, DDS_LIVELINESS_AUTOMATIC, DDS_SECS(3));
  if (IsState(kind)) {
    dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
    // Late-joiner history comes from the durability service QoS (0.10).
    dds_qset_durability_service(qos, 0, DDS_HISTORY_KEEP_LAST, 1, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED);
  } else {
    dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  }
}

}  // namespace

void ApplyWriterQos(TopicKind kind, const WriterOptions& options, dds_qos_t* qos) {
  ApplyCommon(kind, qos);
  if (kind != TopicKind::kStatus) {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, ToDdsDuration(options.max_blocking));
  }
  if (options.history_depth > 0 && IsState(kind)) {
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, options.history_depth);
  }
  if (options.latency_budget.count() > 0) dds_qset_latency_budget(qos, ToDdsDuration(options.latency_budget));
  // Keep the writer (and its transient-local history) up when the
  // application deletes the last instance reference.
  dds_qset_writer_data_lifecycle(qos, false);
}

void ApplyReaderQos(TopicKind kind, const ReaderOptions& options, dds_qos_t* qos) {
  ApplyCommon(kind, qos);
  // Request-offered: an infinite request matches writers of any budget
  // (asynchronous ones included, WriterOptions::latency_budget).
  dds_qset_latency_budget(qos, DDS_INFINITY);
  if (kind == TopicKind::kStatus && options.history_depth > 0) {
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, options.history_depth);
  }
  if (kind != TopicKind::kStatus) {
    dds_qset_reliability(qos, options.best_effort ? DDS_RELIABILITY_BEST_EFFORT : DDS_RELIABILITY_RELIABLE,
                         DDS_MSECS(100));
  }
  if (kind == TopicKind::kTrajectory || kind == TopicKind::kReward) {
    int max_samples = options.max_samples;
    if (max_samples <= 0) max_samples = kind == TopicKind::kTrajectory ? 64 : 1024;
    dds_qset_resource_limits(qos, max_samples, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
    if (options.best_effort) dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, max_samples);
  }
  if (options.history_depth > 0 && IsState(kind)) {
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, options.history_depth);
  }
  if (options.volatile_durability) dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
}

}  // namespace lift::dds
