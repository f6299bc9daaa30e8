// Publishes this process's Status (role, id, incarnation, state, counters)
// every period from a background thread it owns, best-effort.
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
#include <string>
#include <thread>

#include "lift/common/thread_annotations.h"
#include "lift/dds/endpoint.h"

namespace lift::dds {

struct StatusReport {
  uint64_t policy_version = 0;
  std::map<std::string, double> values;  // at most 64 are published
};

class StatusPublisher {
 public:
  StatusPublisher(ParticipantPtr participant, const std::string& run_id, const std::string& role,
                  uint32_t id, Duration period);
  ~StatusPublisher();  // stops and joins the thread
  StatusPublisher(const StatusPublisher&) = delete;
  StatusPublisher& operator=(const StatusPublisher&) = delete;

  // Called on the publisher thread before each sample; must be thread-safe
  // with respect to the caller's state.
  void SetProvider(std::function<void(StatusReport*)> provider);
  void SetState(const std::string& state);
  // Publishes right away (e.g. on a state change).
  void PublishNow();

 private:
  void Run();
  void Publish();

  std::string run_id_;
  std::string role_;
  uint32_t id_;
  Duration period_;
  Writer<lift_msgs_Status> writer_;
  std::chrono::steady_clock::time_point start_;
  Mutex mutex_;
  std::condition_variable_any wake_;
  std::function<void(StatusReport*)> provider_ GUARDED_BY(mutex_);
  std::string state_ GUARDED_BY(mutex_) = "starting";
  bool stop_ GUARDED_BY(mutex_) = false;
  bool publish_now_ GUARDED_BY(mutex_) = false;
  std::thread thread_;
};

}  // namespace lift::dds
