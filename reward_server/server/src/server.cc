#include "lift/reward/server.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <mutex>

#include "lift/common/logging.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/ports.h"
#include "lift/dds/status_publisher.h"
#include "lift/dds/validating_reader.h"
#include "lift/dds/wire.h"

namespace lift::reward {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

void ValidateServerConfig(const config::RunConfig& cfg, const ConfigSource& source) {
  const auto& r = cfg.reward();
  const auto& s = r.server();
  if (r.window() < 1 || r.window() > 64) {
    throw ConfigError(source.Where("reward.window"), "must be in 1..64");
  }
  if (s.max_batch_segments() < 1 || s.max_batch_segments() > 1024) {
    throw ConfigError(source.Where("reward.server.max_batch_segments"), "must be in 1..1024");
  }
  if (!(s.max_wait_ms() >= 0 && s.max_wait_ms() <= 60000)) {
    throw ConfigError(source.Where("reward.server.max_wait_ms"), "must be in 0..60000");
  }
  if (s.queue_segments() < s.max_batch_segments()) {
    throw ConfigError(source.Where("reward.server.queue_segments"),
                      "must be >= reward.server.max_batch_segments (" + std::to_string(s.max_batch_segments()) + ")");
  }
  if (s.reader_max_samples() > 100000) {
    throw ConfigError(source.Where("reward.server.reader_max_samples"), "must be <= 100000");
  }
  if (!(s.unknown_task_deadline_s() > 0)) {
    throw ConfigError(source.Where("reward.server.unknown_task_deadline_s"), "must be > 0");
  }
  if (s.frame_chunk() < 1) throw ConfigError(source.Where("reward.server.frame_chunk"), "must be >= 1");
  if (s.niceness() > 19) throw ConfigError(source.Where("reward.server.niceness"), "must be in 0-19");
  if (!(s.write_deadline_s() > 0)) {
    throw ConfigError(source.Where("reward.server.write_deadline_s"), "must be > 0");
  }
}

// The DDS adapter: the shard's Trajectory reader (checked by
// lift/dds/checks.h), the run's Task reader, the Reward and TaskEmbedding
// writers -> ports -> RewardCore, and the Status heartbeat.
struct RewardServer::Impl {
  Impl(dds::ParticipantPtr pp, const config::RunConfig& c, uint32_t k, std::unique_ptr<VideoTextModel> m)
      : participant(std::move(pp)),
        cfg(c),
        shard(k),
        run_id(c.run_id()),
        trajectory_reader(participant, dds::ShardPartition(run_id, shard), ReaderOpts()),
        task_reader(participant, dds::RunPartition(run_id)),
        reward_writer(participant, dds::ShardPartition(run_id, shard)),
        embedding_writer(participant, dds::RunPartition(run_id)),
        trajectories(trajectory_reader, counters, {},
                     [](const lift_msgs_Trajectory& t, const dds_sample_info_t& info) {
                       return ReceivedSegment{wire::FromSample(t), info.source_timestamp};
                     }),
        tasks(task_reader, counters),
        rewards(reward_writer),
        embeddings(embedding_writer),
        core(c, k, std::move(m), RewardPorts{trajectories, tasks, rewards, embeddings, counters}) {}

  dds::ValidatingReaderOptions ReaderOpts() {
    dds::ValidatingReaderOptions o;
    o.run_id = cfg.run_id();
    o.counters = &counters;
    o.reader.max_samples = static_cast<int>(cfg.reward().server().reader_max_samples());
    return o;
  }

  dds::ParticipantPtr participant;
  config::RunConfig cfg;
  uint32_t shard;
  std::string run_id;
  Counters counters;
  dds::ValidatingReader<lift_msgs_Trajectory> trajectory_reader;
  dds::Reader<lift_msgs_Task> task_reader;
  dds::Writer<lift_msgs_Reward> reward_writer;
  dds::Writer<lift_msgs_TaskEmbedding> embedding_writer;
  dds::ReaderSource<lift_msgs_Trajectory, ReceivedSegment, dds::ValidatingReader<lift_msgs_Trajectory>> trajectories;
  dds::ReaderSource<lift_msgs_Task, wire::Task> tasks;
  dds::WriterSink<lift_msgs_Reward, wire::Reward> rewards;
  dds::WriterSink<lift_msgs_TaskEmbedding, wire::TaskEmbedding> embeddings;
  RewardCore core;
};

RewardServer::RewardServer(dds::ParticipantPtr participant, const config::RunConfig& cfg, uint32_t shard,
                           std::unique_ptr<VideoTextModel> model)
    : impl_(std::make_unique<Impl>(std::move(participant), cfg, shard, std::move(model))) {}

RewardServer::~RewardServer() = default;

uint64_t RewardServer::model_hash() const { return impl_->core.model_hash(); }
ServerStats RewardServer::Stats() const { return impl_->core.Stats(); }

void RewardServer::Run(const StopToken& stop) {
  Impl& m = *impl_;
  const auto period = std::chrono::duration<double>(m.cfg.dds().status_period_s());
  dds::StatusPublisher status(m.participant, m.run_id, "reward", m.shard,
                              std::chrono::duration_cast<dds::Duration>(period));
  struct Rates {
    Clock::time_point t = Clock::now();
    ServerStats last;
  };
  auto rates = std::make_shared<Rates>();
  auto rates_mutex = std::make_shared<std::mutex>();
  status.SetProvider([&m, rates, rates_mutex](dds::StatusReport* r) {
    const ServerStats s = m.core.Stats();
    std::lock_guard<std::mutex> lock(*rates_mutex);
    const auto now = Clock::now();
    const double dt = std::max(1e-3, std::chrono::duration<double>(now - rates->t).count());
    r->values["segments_per_s"] = static_cast<double>(s.segments_scored - rates->last.segments_scored) / dt;
    r->values["steps_per_s"] = static_cast<double>(s.steps_scored - rates->last.steps_scored) / dt;
    r->values["frames_per_s"] = static_cast<double>(s.frames_encoded - rates->last.frames_encoded) / dt;
    r->values["batch_fill"] = s.mean_batch_fill;
    r->values["queue_depth"] = s.queue_depth;
    r->values["latency_p50_ms"] = s.latency_p50_ms;
    r->values["latency_p99_ms"] = s.latency_p99_ms;
    r->values["segments_scored"] = static_cast<double>(s.segments_scored);
    r->values["embeddings_published"] = static_cast<double>(s.embeddings_published);
    for (const auto& [name, v] : s.counters) {
      if (name.rfind("dropped.", 0) == 0) r->values[name] = static_cast<double>(v);
    }
    rates->t = now;
    rates->last = s;
  });
  status.SetState("running");
  m.core.Run(stop);  // rethrows a failure of its threads; the heartbeat stops with `status`
  status.SetState("stopped");
  status.PublishNow();
}

}  // namespace lift::reward
