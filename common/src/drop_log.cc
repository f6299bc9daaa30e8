#include "lift/common/drop_log.h"

#include "lift/common/logging.h"

namespace lift {

std::string DropReason(const Status& status) {
  const std::string& m = status.message();
  const auto colon = m.find(':');
  if (colon == std::string::npos) return "invalid";
  return m.substr(0, colon);
}

DropLog::DropLog(std::string topic, Counters* counters, std::chrono::nanoseconds log_interval)
    : topic_(std::move(topic)), counters_(counters), log_interval_(log_interval) {}

void DropLog::Drop(const Status& why) {
  const std::string reason = DropReason(why);
  counters_->Add("dropped." + reason);
  const auto now = std::chrono::steady_clock::now();
  uint64_t suppressed = 0;
  bool first = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++total_;
    PerReason& r = reasons_[reason];
    if (r.logged && now - r.last_log < log_interval_) {
      ++r.suppressed;
      return;
    }
    first = !r.logged;
    suppressed = r.suppressed;
    r.logged = true;
    r.suppressed = 0;
    r.last_log = now;
  }
  if (first) {
    Log("dds")->error("dropped a {} sample ({}): {}", topic_, reason, why.message());
  } else {
    Log("dds")->error("dropped a {} sample ({}): {} (+{} more with this reason since the last report)", topic_, reason,
                      why.message(), suppressed);
  }
}

uint64_t DropLog::total() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return total_;
}

}  // namespace lift
