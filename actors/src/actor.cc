#include "lift/actors/actor.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <string>

#include "lift/actors/actor_core.h"
#include "lift/actors/segment_ledger.h"
#include "lift/common/config.h"
#include "lift/common/counters.h"
#include "lift/common/files.h"
#include "lift/common/logging.h"
#include "lift/common/time.h"
#include "lift/dds/checks.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/ports.h"
#include "lift/dds/status_publisher.h"
#include "lift/dds/wire.h"

namespace lift::actors {

// The DDS adapter: topics -> ports -> ActorCore, and the Status heartbeat.
struct Actor::Impl {
  Impl(const config::RunConfig& c, uint32_t id, StopToken& stop)
      : run_id(c.run_id()),
        pp([&] {
          auto p = dds::MakeParticipant({c.dds().domain(), c.dds().cyclone_config()});
          dds::RefuseIfTwin(p, c.run_id(), "actor", id, FromSeconds(c.dds().status_period_s()));
          return p;
        }()),
        model_reader(pp, dds::RunPartition(run_id)),
        weights_reader(pp, dds::RunPartition(run_id)),
        task_reader(pp, dds::RunPartition(run_id)),
        embedding_reader(pp, dds::RunPartition(run_id)),
        scene_writer(pp, dds::RunPartition(run_id)),
        trajectory_writer(pp, dds::ShardPartition(run_id, id % std::max(1u, c.reward_shards()))),
        models(model_reader, counters),
        weights(weights_reader, counters),
        tasks(task_reader, counters),
        embeddings(embedding_reader, counters,
                   [this](const lift_msgs_TaskEmbedding& s) { return dds::CheckTaskEmbedding(s, run_id); }),
        scenes(scene_writer),
        trajectories(trajectory_writer),
        ledger(
            trajectories,
            [&] {
              // The ledger lives on the actor's machine, beside the run's
              // metrics; where the folder cannot be made the ledger says so.
              try {
                MakeDirs(c.run_dir() + "/metrics");
              } catch (const std::exception&) {
              }
              return LedgerPath(c.run_dir() + "/metrics", id, dds::ProcessIncarnation());
            }(),
            id, dds::ProcessIncarnation(), static_cast<int>(c.actor().envs_per_actor())),
        core(c, id, dds::ProcessIncarnation(),
             ActorPorts{models, weights, tasks, embeddings, scenes, ledger,
                        [this] { return trajectory_writer.MatchedReaders() >= 2; },
                        [this](const std::string& state) { status->SetState(state); }, [this] { Flush(); }, counters},
             stop) {
    status = std::make_unique<dds::StatusPublisher>(pp, run_id, "actor", id, FromSeconds(c.dds().status_period_s()));
    status->ProvideCoreStatus([this] { return core.policy_version(); }, [this] { return core.StatusValues(); },
                              counters);
  }

  // Let the readers acknowledge what was written before the participant goes.
  void Flush() { status->StopAfterAcks(trajectory_writer); }

  std::string run_id;
  Counters counters;
  std::shared_ptr<dds::Participant> pp;
  dds::Reader<lift_msgs_Model> model_reader;
  dds::Reader<lift_msgs_Weights> weights_reader;
  dds::Reader<lift_msgs_Task> task_reader;
  dds::Reader<lift_msgs_TaskEmbedding> embedding_reader;
  dds::Writer<lift_msgs_Scene> scene_writer;
  dds::Writer<lift_msgs_Trajectory> trajectory_writer;
  dds::ReaderSource<lift_msgs_Model, wire::Model> models;
  dds::ReaderSource<lift_msgs_Weights, wire::Weights> weights;
  dds::ReaderSource<lift_msgs_Task, wire::Task> tasks;
  dds::ReaderSource<lift_msgs_TaskEmbedding, wire::TaskEmbedding> embeddings;
  dds::WriterSink<lift_msgs_Scene, wire::Scene> scenes;
  dds::WriterSink<lift_msgs_Trajectory, wire::Trajectory> trajectories;
  SegmentLedger ledger;  // in front of `trajectories`: what was built, written, refused
  ActorCore core;
  // After core: its heartbeat reads core, so it goes first at destruction.
  std::unique_ptr<dds::StatusPublisher> status;
};

void ValidateActorConfig(const config::RunConfig& cfg, const ConfigSource& source) {
  const auto& a = cfg.actor();
  if (a.envs_per_actor() < 1 || a.envs_per_actor() > 256) {
    throw ConfigError(source.Where("actor.envs_per_actor"), "must be in 1..256");
  }
  if (a.segment_steps() < 1 || a.segment_steps() > 1000) {
    throw ConfigError(source.Where("actor.segment_steps"), "must be in 1..1000");
  }
  if (cfg.reward().window() < 2) {
    throw ConfigError(source.Where("reward.window"), "must be >= 2 (segments carry H-1 context frames)");
  }
  if (!(a.write_deadline_s() > 0)) {
    throw ConfigError(source.Where("actor.write_deadline_s"), "must be > 0");
  }
  if (!(a.sync_wait_s() > 0)) throw ConfigError(source.Where("actor.sync_wait_s"), "must be > 0");
  if (a.niceness() > 19) throw ConfigError(source.Where("actor.niceness"), "must be in 0-19");
  if (!(a.log_every_s() > 0)) throw ConfigError(source.Where("actor.log_every_s"), "must be > 0");
  if (cfg.num_actors() < 1) throw ConfigError(source.Where("num_actors"), "must be >= 1");
  if (a.has_bridge()) {
    const auto& b = a.bridge();
    if (b.command().empty() == b.socket().empty()) {
      throw ConfigError(source.Where(b.command().empty() ? "actor.bridge" : "actor.bridge.socket"),
                        "set exactly one of actor.bridge.command and actor.bridge.socket");
    }
    if (!(b.timeout_s() > 0)) throw ConfigError(source.Where("actor.bridge.timeout_s"), "must be > 0");
    if (!(b.start_timeout_s() > 0)) {
      throw ConfigError(source.Where("actor.bridge.start_timeout_s"), "must be > 0");
    }
  }
}

Actor::Actor(const config::RunConfig& cfg, uint32_t actor_id, StopToken& stop)
    : impl_(std::make_unique<Impl>(cfg, actor_id, stop)) {}
Actor::~Actor() = default;
ActorStats Actor::Run() { return impl_->core.Run(); }

}  // namespace lift::actors
