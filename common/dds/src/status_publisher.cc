#include "lift/dds/status_publisher.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "lift/common/config.h"
#include "lift/common/logging.h"
#include "lift/dds/seq.h"

namespace lift::dds {
namespace {

std::string HostName() {
  char host[65] = {0};
  gethostname(host, sizeof(host) - 1);
  return host;
}

}  // namespace

StatusPublisher::StatusPublisher(ParticipantPtr participant, const std::string& run_id, const std::string& role,
                                 uint32_t id, Duration period)
    : participant_(participant),
      run_id_(run_id),
      role_(role),
      id_(id),
      period_(period),
      writer_(std::move(participant), RunPartition(run_id)),
      start_(std::chrono::steady_clock::now()),
      host_(HostName()) {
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

void StatusPublisher::ProvideCoreStatus(std::function<uint64_t()> policy_version,
                                        std::function<std::map<std::string, double>()> values,
                                        const Counters& counters) {
  SetProvider([policy_version = std::move(policy_version), values = std::move(values), &counters](StatusReport* r) {
    r->policy_version = policy_version();
    for (const auto& [name, v] : values()) r->values[name] = v;
    for (const auto& [name, v] : counters.Snapshot()) {
      if (r->values.size() < 60) r->values[name] = static_cast<double>(v);
    }
  });
}

void StatusPublisher::StopAfterAcks(const WriterBase& writer) {
  if (Status s = writer.WaitForAcks(std::chrono::seconds(2)); !s.ok()) {
    Log()->debug("{} acks: {}", writer.topic_name(), s.ToString());
  }
  SetState("stopped");
  PublishNow();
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
  SetString(sample.host, host_);
  sample.pid = static_cast<uint32_t>(getpid());
  sample.incarnation = ProcessIncarnation();
  sample.policy_version = report.policy_version;
  sample.uptime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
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

std::optional<StatusTwin> StatusPublisher::FindOlderTwin(Duration window) {
  const uint32_t own_pid = static_cast<uint32_t>(getpid());
  const uint64_t own_incarnation = ProcessIncarnation();
  ReaderOptions options;
  options.history_depth = 16;  // the twin and this process write one instance (role, id)
  Reader<lift_msgs_Status> reader(participant_, RunPartition(run_id_), options);
  PublishNow();  // so a twin that is looking right now sees this one
  std::optional<StatusTwin> twin;
  const auto until = std::chrono::steady_clock::now() + window;
  while (!twin && std::chrono::steady_clock::now() < until) {
    const auto taken = reader.Take(
        [&](const lift_msgs_Status& s, const dds_sample_info_t&) {
          if (twin || GetString(s.role) != role_ || s.id != id_) return;
          const std::string host = GetString(s.host);
          if (host == host_ && s.pid == own_pid && s.incarnation == own_incarnation) return;  // itself
          const double own_uptime = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
          const bool older =
              std::fabs(s.uptime_s - own_uptime) > 0.5 ? s.uptime_s > own_uptime : s.incarnation < own_incarnation;
          if (!older) {
            Log()->warn("a younger {} {} of run '{}' is starting (host {}, pid {}): it will refuse to run", role_, id_,
                        run_id_, host, s.pid);
            return;
          }
          twin = StatusTwin{host, s.pid, s.incarnation, s.uptime_s, GetString(s.state)};
        },
        std::chrono::milliseconds(100));
    if (!taken.ok()) break;  // the reader failed: no check rather than a false refusal
  }
  return twin;
}

void RefuseIfTwin(ParticipantPtr participant, const std::string& run_id, const std::string& role, uint32_t id,
                  Duration period) {
  StatusPublisher status(std::move(participant), run_id, role, id, period);
  status.SetState("checking for a twin");
  // At least 1.5 s: discovery of the twin's participant comes first.
  const Duration window =
      std::max<Duration>(std::chrono::duration_cast<Duration>(period * 5 / 2), std::chrono::milliseconds(1500));
  const auto started = std::chrono::steady_clock::now();
  const std::optional<StatusTwin> twin = status.FindOlderTwin(window);
  if (!twin) {
    Log()->info("twin check: no other {} {} in run '{}' ({:.1f} s)", role, id, run_id,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    return;
  }
  const bool has_id = role == "actor" || role == "reward";
  throw ConfigError(has_id ? "--id" : "run_id",
                    "another " + role + " " + std::to_string(id) + " of run '" + run_id +
                        "' is already running (host " + twin->host + ", pid " + std::to_string(twin->pid) + ", up " +
                        std::to_string(static_cast<int>(twin->uptime_s)) + " s, " + twin->state +
                        "): refusing to run twice; give each actor and reward server its own --id and each run "
                        "its own run_id");
}

}  // namespace lift::dds
