#include "lift/learner/learner.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "lift/common/counters.h"
#include "lift/common/files.h"
#include "lift/common/logging.h"
#include "lift/common/time.h"
#include "lift/dds/checks.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/ports.h"
#include "lift/dds/seq.h"
#include "lift/dds/status_publisher.h"
#include "lift/dds/wire.h"
#include "lift/learner/arrivals.h"
#include "lift/world/action.h"

namespace lift::learner {

// The DDS adapter: topics -> ports -> LearnerCore, and the Status heartbeat.
struct Learner::Impl {
  Impl(const config::RunConfig& c, const LearnerOptions& options, StopToken& stop_token)
      : stop(stop_token),
        cfg(c),
        run_id(c.run_id()),
        pp([&] {
          auto p = dds::MakeParticipant({c.dds().domain(), c.dds().cyclone_config()});
          dds::RefuseIfTwin(p, c.run_id(), "learner", 0, FromSeconds(c.dds().status_period_s()));
          return p;
        }()),
        trajectory_reader(pp, dds::AllShardsPattern(run_id),
                          [&] {
                            dds::ReaderOptions ro;
                            ro.max_samples = static_cast<int>(c.learner().reader_max_samples());
                            return ro;
                          }()),
        reward_reader(pp, dds::AllShardsPattern(run_id)),
        embedding_reader(pp, dds::RunPartition(run_id)),
        model_writer(pp, dds::RunPartition(run_id)),
        weights_writer(pp, dds::RunPartition(run_id)),
        // Frames must be the policy's size; the core refuses a prior whose
        // size is not the world's, so the world's is the policy's.
        arrivals(
            {run_id, world::NumActions(), static_cast<int>(c.world().height()), static_cast<int>(c.world().width())},
            &counters),
        segments(trajectory_reader, [this](const lift_msgs_Trajectory& t,
                                           const dds_sample_info_t&) { return arrivals.AcceptTrajectory(t); }),
        rewards(reward_reader,
                [this](const lift_msgs_Reward& r, const dds_sample_info_t&) { return arrivals.AcceptReward(r); }),
        embeddings(
            embedding_reader,
            [this](const lift_msgs_TaskEmbedding& e, const dds_sample_info_t&) -> std::optional<wire::TaskEmbedding> {
              if (Status s = dds::CheckTaskEmbedding(e, run_id); !s.ok()) {
                counters.Add("ignored.bad_embedding");
                Log()->warn("TaskEmbedding {} dropped: {}", dds::GetString(e.task_id), s.ToString());
                return std::nullopt;
              }
              return wire::FromSample(e);
            }),
        models(model_writer),
        weights(weights_writer),
        core(c, options, dds::ProcessIncarnation(),
             LearnerPorts{segments, rewards, embeddings, models, weights, counters,
                          [this](std::chrono::nanoseconds wait) { return weights_writer.WaitForReaders(1, wait).ok(); },
                          [this](const std::string& state) { status->SetState(state); }, [this] { Flush(); }}) {
    status = std::make_unique<dds::StatusPublisher>(pp, run_id, "learner", 0, FromSeconds(c.dds().status_period_s()));
    status->ProvideCoreStatus([this] { return core.policy_version(); }, [this] { return core.StatusValues(); },
                              counters);
  }

  // Let the readers acknowledge what was written before the participant goes.
  void Flush() { status->StopAfterAcks(weights_writer); }

  // The stream table beside the metrics (the other half of the actors'
  // segment ledgers): a diagnostic, so a failed write is only logged.
  void WriteStreams() {
    const std::string path = LearnerMetricsDir(cfg) + "/learner-streams.csv";
    try {
      WriteFileAtomic(path, StreamsCsv(arrivals.Streams()));
    } catch (const std::exception& e) {
      Log()->warn("{} not written: {}", path, e.what());
    }
  }

  StopToken& stop;
  config::RunConfig cfg;
  std::string run_id;
  Counters counters;
  std::shared_ptr<dds::Participant> pp;
  dds::Reader<lift_msgs_Trajectory> trajectory_reader;
  dds::Reader<lift_msgs_Reward> reward_reader;
  dds::Reader<lift_msgs_TaskEmbedding> embedding_reader;
  dds::Writer<lift_msgs_Model> model_writer;
  dds::Writer<lift_msgs_Weights> weights_writer;
  Arrivals arrivals;  // used by the core's receive thread only
  dds::AcceptingReaderSource<lift_msgs_Trajectory, Segment> segments;
  dds::AcceptingReaderSource<lift_msgs_Reward, SegmentReward> rewards;
  dds::AcceptingReaderSource<lift_msgs_TaskEmbedding, wire::TaskEmbedding> embeddings;
  dds::WriterSink<lift_msgs_Model, wire::Model> models;
  dds::WriterSink<lift_msgs_Weights, wire::Weights> weights;
  LearnerCore core;
  // After core: its heartbeat reads core, so it goes first at destruction.
  std::unique_ptr<dds::StatusPublisher> status;
};

Learner::Learner(const config::RunConfig& cfg, const LearnerOptions& options, StopToken& stop)
    : impl_(std::make_unique<Impl>(cfg, options, stop)) {}
Learner::~Learner() = default;
LearnerResult Learner::Run() {
  const LearnerResult result = impl_->core.Run(impl_->stop);
  impl_->WriteStreams();  // the receive thread has ended: Arrivals is ours now
  return result;
}

}  // namespace lift::learner
