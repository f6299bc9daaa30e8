// Counting and logging dropped work: every process drops a malformed or
// inconsistent sample with a reason, counts it and keeps running. A reason
// is the text before the first ':' of the Status message ("bad_size:
// frames ..." -> "bad_size"); DropLog counts "dropped.<reason>" and logs the
// first drop of each reason at once, then at most one line per interval per
// reason with the number suppressed since. Thread-safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include "lift/common/counters.h"
#include "lift/common/status.h"

namespace lift {

// "bad_size" for "bad_size: ...", "invalid" when the message has no ':'.
std::string DropReason(const Status& status);

class DropLog {
 public:
  // `topic` names the samples' topic in the log ("dropped a lift_trajectory
  // sample (bad_size): ...").
  DropLog(std::string topic, Counters* counters, std::chrono::nanoseconds log_interval);
  // Counts "dropped.<reason>" and logs (rate-limited per reason).
  void Drop(const Status& why);
  uint64_t total() const;

 private:
  struct PerReason {
    std::chrono::steady_clock::time_point last_log{};
    uint64_t suppressed = 0;
    bool logged = false;
  };
  std::string topic_;
  Counters* counters_;
  std::chrono::nanoseconds log_interval_;
  mutable std::mutex mutex_;
  std::map<std::string, PerReason> reasons_;
  uint64_t total_ = 0;
};

}  // namespace lift
