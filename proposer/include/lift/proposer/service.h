// lift-proposer serve: Scene in, Task out, over DDS.
//
//   start:  participant, Status ("proposer"), backend (+ health check),
//           cache -> republish every current cached proposal as a Task;
//           optionally enqueue the training start states (prepublish).
//   loop:   Scene (run partition, transient-local); only the first Scene of
//           a start state from each actor incarnation may re-propose (later
//           ones are its episode starts, with other entity placements)
//           -> work queue keyed by
//           start state (one job per start state at a time, newest scene
//           wins, bounded) -> N workers: Proposer::Resolve -> Task
//           (transient-local, key task_id = start_state) when new or changed.
//   stop:   the stop flag (SIGINT/SIGTERM in main): cancel the backend,
//           drain nothing, join the workers, exit 0.
//
// Status values: the Proposer counters (requests, successes, retries,
// rejected.*, fallbacks, cache_hits, unchanged, ...), scenes, republished,
// published, publish_errors, dropped.*, queue_depth, tasks.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "lift/common/counters.h"
#include "lift/common/workers.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/participant.h"
#include "lift/dds/status_publisher.h"
#include "lift/dds/wire.h"
#include "lift/proposer/options.h"
#include "lift/proposer/proposer.h"

namespace lift::proposer {

struct ServiceDds {
  uint32_t domain = 0;
  std::string cyclone_config;
  double status_period_s = 1;
  uint32_t id = 0;  // Status id (--id)
};

// The Task message of a proposal (written with wire::ToSample, which names
// a field that had to be cut to its IDL bound).
wire::Task TaskFromProposal(const Proposal& p, const std::string& run_id);

class Service {
 public:
  // Throws on setup failures (DDS, unreadable cache, bad file backend,
  // unreachable LLM with on_unreachable=exit, stop requested during the
  // health check). stop must outlive the Service.
  Service(const ProposerSettings& settings, const ServiceDds& dds, const StopToken& stop);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // Serves until stop is requested (checked every 200 ms). Returns 0;
  // rethrows a worker thread's failure after stopping the others.
  int Run();

  const Counters& counters() const { return counters_; }

 private:
  void Enqueue(StartStateScene scene, bool count_scene);
  void Worker();
  void Publish(const Proposal& p);
  void Provide(dds::StatusReport* report);

  ProposerSettings settings_;
  const StopToken& stop_;
  StopToken halt_;  // a worker failed
  Counters counters_;
  dds::ParticipantPtr participant_;
  std::unique_ptr<dds::StatusPublisher> status_;
  std::unique_ptr<ProposalStore> store_;
  std::unique_ptr<Proposer> proposer_;
  std::unique_ptr<dds::Writer<lift_msgs_Task>> writer_;

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::string> order_;                   // start states waiting, FIFO
  std::map<std::string, StartStateScene> pending_;  // newest scene per waiting start state
  std::set<std::string> in_flight_;
  // (actor_id, incarnation) that sent a Scene, per start state.
  std::map<std::string, std::set<std::pair<uint32_t, uint64_t>>> sources_;
  bool closing_ = false;
  WorkerThreads workers_{halt_};  // last: joined before the members they use go
};

}  // namespace lift::proposer
