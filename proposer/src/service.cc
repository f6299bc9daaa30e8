#include "lift/proposer/service.h"

#include <chrono>

#include "lift/common/logging.h"
#include "lift/common/time.h"
#include "lift/dds/topics.h"
#include "lift/dds/validating_reader.h"
#include "lift/proposer/training_scenes.h"
#include "lift/tasks/tasks.h"

namespace lift::proposer {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

wire::Task TaskFromProposal(const Proposal& p, const std::string& run_id) {
  return wire::Task{p.start_state, run_id,    p.setup,       p.world_seed, p.instruction,
                    p.negatives,   p.backend, p.prompt_hash, p.revision};
}

Service::Service(const ProposerSettings& settings, const ServiceDds& dds, const StopToken& stop)
    : settings_(settings), stop_(stop) {
  participant_ = dds::MakeParticipant({dds.domain, dds.cyclone_config});
  const auto status_period = FromSeconds(dds.status_period_s);
  dds::RefuseIfTwin(participant_, settings_.run_id, "proposer", dds.id, status_period);
  status_ = std::make_unique<dds::StatusPublisher>(participant_, settings_.run_id, "proposer", dds.id, status_period);
  status_->SetState("checking backend " + settings_.backend);
  std::unique_ptr<Backend> backend = MakeBackend(settings_, &counters_, &stop_);
  store_ = std::make_unique<ProposalStore>(settings_.cache_path, backend->Key());
  Log()->info("backend {} ({}); cache {}: {} current proposals, {} lines of other backends", backend->Name(),
              backend->Key(), settings_.cache_path, store_->Current().size(), store_->other_backend_lines());
  proposer_ =
      std::make_unique<Proposer>(std::move(backend), settings_.builtin, settings_.proposer, store_.get(), &counters_);
  writer_ = std::make_unique<dds::Writer<lift_msgs_Task>>(participant_, dds::RunPartition(settings_.run_id));
  // Installed last: the provider reads members built above.
  status_->SetProvider([this](dds::StatusReport* r) { Provide(r); });
}

Service::~Service() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  wake_.notify_all();
  if (proposer_) proposer_->Cancel();
  halt_.Request();
  // Its thread calls Provide(), which reads members destroyed before it.
  status_.reset();
}

void Service::Provide(dds::StatusReport* report) {
  for (const auto& [name, value] : counters_.Snapshot()) {
    report->values[name] = static_cast<double>(value);
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    report->values["queue_depth"] = static_cast<double>(order_.size() + in_flight_.size());
  }
  report->values["tasks"] = static_cast<double>(store_->Current().size());
}

void Service::Publish(const Proposal& p) {
  const auto task = wire::ToSample(TaskFromProposal(p, settings_.run_id));
  if (!task.truncated.empty()) {
    counters_.Add("truncated");
    Log()->warn("{}: task field {} truncated to its IDL bound", p.start_state, task.truncated);
  }
  const Status s = writer_->WriteWithRetry(task.sample, std::chrono::seconds(2));
  if (!s.ok()) {
    counters_.Add("publish_errors");
    Log()->error("{}: publishing the task failed: {}", p.start_state, s.ToString());
    return;
  }
  counters_.Add("published");
  Log()->info("task {} rev {} [{}{}]: '{}'", p.start_state, p.revision, p.backend, p.fallback ? ", fallback" : "",
              p.instruction);
}

void Service::Enqueue(StartStateScene scene, bool count_scene) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string key = scene.start_state;
  auto it = pending_.find(key);
  if (it != pending_.end()) {
    // The newest scene of a waiting start state wins, unless it would lose
    // the right to re-propose of a first scene.
    if (it->second.may_repropose && !scene.may_repropose) {
      counters_.Add("scenes.repeat_skipped");
      return;
    }
    it->second = std::move(scene);
    if (count_scene) counters_.Add("scenes.superseded");
    return;
  }
  if (static_cast<int>(order_.size()) >= settings_.queue_capacity) {
    counters_.Add("dropped.queue_full");
    return;
  }
  pending_.emplace(key, std::move(scene));
  order_.push_back(key);
  wake_.notify_one();
}

void Service::Worker() {
  while (true) {
    StartStateScene job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // Take the first waiting start state that no other worker holds.
      auto ready = [&] {
        for (auto it = order_.begin(); it != order_.end(); ++it) {
          if (!in_flight_.count(*it)) return it;
        }
        return order_.end();
      };
      wake_.wait(lock, [&] { return closing_ || ready() != order_.end(); });
      if (closing_) return;
      auto it = ready();
      const std::string key = *it;
      order_.erase(it);
      job = std::move(pending_.at(key));
      pending_.erase(key);
      in_flight_.insert(key);
    }
    const Resolution r = proposer_->Resolve(job);
    switch (r.outcome) {
      case Resolution::Outcome::kUnchanged: break;
      case Resolution::Outcome::kCached:
      case Resolution::Outcome::kProposed: Publish(r.proposal); break;
      case Resolution::Outcome::kFailed:
        if (!r.status.IsClosed()) {
          Log()->error("{}: no task: {}", job.start_state, r.status.ToString());
        }
        break;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      in_flight_.erase(job.start_state);
    }
    wake_.notify_all();  // a newer scene of the same start state may wait
  }
}

int Service::Run() {
  status_->SetState("republishing");
  const auto cached = store_->Current();
  for (const Proposal& p : cached) {
    Publish(p);
    counters_.Add("republished");
  }
  Log()->info("republished {} cached proposals from {} without asking the backend", cached.size(),
              settings_.cache_path);

  dds::ValidatingReaderOptions ro;
  ro.run_id = settings_.run_id;
  ro.counters = &counters_;
  dds::ValidatingReader<lift_msgs_Scene> scenes(participant_, dds::RunPartition(settings_.run_id), ro);
  for (int i = 0; i < settings_.workers; ++i) workers_.Spawn("worker " + std::to_string(i), [this] { Worker(); });

  if (settings_.prepublish) {
    status_->SetState("prepublishing training start states");
    const auto t0 = Clock::now();
    const std::vector<StartStateScene> training = TrainingScenes(settings_);
    Log()->info("described {} training start states in {:.2f} s", training.size(), Seconds(Clock::now() - t0));
    for (const auto& s : training) Enqueue(s, false);
  }
  status_->SetState("running");
  Log()->info("serving scenes of run '{}' with {} worker(s)", settings_.run_id, settings_.workers);
  while (!stop_.requested() && !halt_.requested()) {
    Result<int> n = scenes.Take(
        [&](const lift_msgs_Scene& sample, const dds_sample_info_t&) {
          wire::Scene s = wire::FromSample(sample);
          StartStateScene job;
          job.start_state = std::move(s.start_state);
          job.setup = std::move(s.setup);
          job.world_seed = s.world_seed;
          job.scene.objects = std::move(s.blocks_seen);
          job.scene.entities = std::move(s.entities_faced);
          job.scene.item = std::move(s.item_in_hand);
          if (job.start_state.empty() || job.start_state != tasks::TaskId(job.setup, job.world_seed)) {
            counters_.Add("dropped.bad_key");
            Log()->warn(
                "scene with start_state '{}' for setup '{}' seed {} dropped (expected "
                "'<setup>/<world_seed>')",
                job.start_state, job.setup, job.world_seed);
            return;
          }
          counters_.Add("scenes");
          // Only the first Scene of this start state from an actor
          // incarnation describes the start state; later ones are episode
          // starts with other entity placements.
          job.may_repropose = sources_[job.start_state].emplace(s.actor_id, s.incarnation).second;
          if (!job.may_repropose) counters_.Add("scenes.repeat");
          Enqueue(std::move(job), true);
        },
        std::chrono::milliseconds(200));
    if (!n.ok()) {
      counters_.Add("take_errors");
      Log()->error("taking scenes failed: {}", n.status().ToString());
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  Log()->info("stopping: {} start states still waiting", [&] {
    std::lock_guard<std::mutex> lock(mutex_);
    return order_.size();
  }());
  status_->SetState("stopping");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  wake_.notify_all();
  proposer_->Cancel();
  status_->PublishNow();
  workers_.Join();  // rethrows the first worker's failure
  return 0;
}

}  // namespace lift::proposer
