// Publishes this process's Status (role, id, incarnation, state, counters)
// every period from a background thread it owns, best-effort; and finds a
// twin: another process of the same role and id in the run (two actors
// started with one --id, two launches of one --run-id).
//
//   StatusPublisher status(pp, run_id, "actor", 3, std::chrono::seconds(1));
//   status.SetProvider([&](StatusReport* r) {
//     r->policy_version = version; r->values["steps_per_s"] = rate; });
//   status.SetState("waiting for Model");
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "lift/common/counters.h"
#include "lift/common/thread_annotations.h"
#include "lift/dds/endpoint.h"

namespace lift::dds {

// What a twin's Status says about it.
struct StatusTwin {
  std::string host;
  uint32_t pid = 0;
  uint64_t incarnation = 0;
  double uptime_s = 0;
  std::string state;
};

struct StatusReport {
  uint64_t policy_version = 0;
  std::map<std::string, double> values;  // at most 64 are published
};

class StatusPublisher {
 public:
  StatusPublisher(ParticipantPtr participant, const std::string& run_id, const std::string& role, uint32_t id,
                  Duration period);
  ~StatusPublisher();  // stops and joins the thread
  StatusPublisher(const StatusPublisher&) = delete;
  StatusPublisher& operator=(const StatusPublisher&) = delete;

  // Called on the publisher thread before each sample; must be thread-safe
  // with respect to the caller's state.
  void SetProvider(std::function<void(StatusReport*)> provider);
  // The provider of a process core's heartbeat (actor, learner): the core's
  // policy version and status values, then the counters the core and its
  // transport share, while the report has room (60 values).
  void ProvideCoreStatus(std::function<uint64_t()> policy_version,
                         std::function<std::map<std::string, double>()> values, const Counters& counters);
  // A process's last words: lets `writer`'s readers acknowledge what it
  // wrote (up to 2 s), then publishes the state "stopped" at once.
  void StopAfterAcks(const WriterBase& writer);
  void SetState(const std::string& state);
  // Publishes right away (e.g. on a state change).
  void PublishNow();

  // Listens for `window` for the Status of another process with this role
  // and id in the run that started before this one (by uptime; within half
  // a second, the smaller incarnation counts as older) and returns it.
  // A twin that started later is not returned: it finds this process and
  // refuses itself. `window` should span two or more Status periods
  // (RefuseIfTwin uses 2.5).
  std::optional<StatusTwin> FindOlderTwin(Duration window);
  const std::string& role() const { return role_; }
  uint32_t id() const { return id_; }

 private:
  void Run();
  void Publish();

  ParticipantPtr participant_;
  std::string run_id_;
  std::string role_;
  uint32_t id_;
  Duration period_;
  Writer<lift_msgs_Status> writer_;
  std::chrono::steady_clock::time_point start_;
  std::string host_;  // gethostname, once
  Mutex mutex_;
  std::condition_variable_any wake_;
  std::function<void(StatusReport*)> provider_ GUARDED_BY(mutex_);
  std::string state_ GUARDED_BY(mutex_) = "starting";
  bool stop_ GUARDED_BY(mutex_) = false;
  bool publish_now_ GUARDED_BY(mutex_) = false;
  std::thread thread_;
};

// Called by every process right after it makes its participant, before it
// makes any reader (an idle Trajectory reader would hold up the actors'
// writers): publishes this process's Status for 2.5 periods (`period` is
// the run's dds.status_period_s) and throws ConfigError (exit 2, never
// restarted by the supervisor) naming the twin when FindOlderTwin sees one.
void RefuseIfTwin(ParticipantPtr participant, const std::string& run_id, const std::string& role, uint32_t id,
                  Duration period);

}  // namespace lift::dds
