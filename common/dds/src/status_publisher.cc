#include "lift/dds/status_publisher.h"

#include <unistd.h>

#include <vector>

#include "lift/common/logging.h"
#include "lift/dds/seq.h"

namespace lift::dds {

StatusPublisher::StatusPublisher(ParticipantPtr participant, const std::string& run_id,
                                 const std::string& role, uint32_t id, Duration period)
    : run_id_(run_id),
      role_(role),
      id_(id),
      period_(period),
      writer_(std::move(participant), RunPartition(run_id)),
      start_(std::chrono::steady_clock::now()) {
  thread_ = std::thread([this] { Run(); });
}

StatusPublisher::~StatusPublisher() {
  {
    MutexLock lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void StatusPublisher::SetProvider(std::function<void(StatusReport*)> provider) {
  MutexLock lock(mutex_);
  provider_ = std::move(provider);
}

void StatusPublisher::SetState(const std::string& state) {
  {
    MutexLock lock(mutex_);
    if (state_ == state) return;
    state_ = state;
    publish_now_ = true;
  }
  wake_.notify_all();
}

void StatusPublisher::PublishNow() {
  {
    MutexLock lock(mutex_);
    publish_now_ = true;
  }
  wake_.notify_all();
}

void StatusPublisher::Run() {
  uint64_t failures = 0;
  while (true) {
    // A heartbeat is a diagnostic: its failure (a provider that throws, a
    // write error) is logged and counted, never the end of the process.
    try {
      Publish();
    } catch (const std::exception& e) {
      if (failures++ % 100 == 0) {
        Log()->warn("status heartbeat of {}.{} failed ({} so far): {}", role_, id_, failures, e.what());
      }
    }
    MutexLock lock(mutex_);
    const auto until = std::chrono::steady_clock::now() + period_;
    while (!stop_ && !publish_now_ && std::chrono::steady_clock::now() < until) wake_.wait_until(mutex_, until);
    if (stop_) return;
    publish_now_ = false;
  }
}

void StatusPublisher::Publish() {
  StatusReport report;
  std::string state;
  {
    MutexLock lock(mutex_);
    if (provider_) provider_(&report);
    state = state_;
  }
  lift_msgs_Status sample{};
  SetString(sample.role, role_);
  sample.id = id_;
  SetString(sample.run_id, run_id_);
  char host[65] = {0};
  gethostname(host, sizeof(host) - 1);
  SetString(sample.host, host);
  sample.pid = static_cast<uint32_t>(getpid());
  sample.incarnation = ProcessIncarnation();
  sample.policy_version = report.policy_version;
  sample.uptime_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  SetString(sample.state, state);
  std::vector<lift_msgs_StatusValue> values;
  for (const auto& [name, value] : report.values) {
    if (values.size() == 64) break;
    lift_msgs_StatusValue v{};
    SetString(v.name, name);
    v.value = value;
    values.push_back(v);
  }
  Borrow(&sample.values, values);
  if (Status s = writer_.Write(sample); !s.ok()) {
    Log("status")->warn("status publish failed: {}", s.ToString());
  }
}

}  // namespace lift::dds
