// Named monotonically increasing counters ("dropped.bad_size", ...), safe
// to bump from any thread; snapshots feed Status samples and metrics.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace lift {

class Counters {
 public:
  void Add(const std::string& name, uint64_t n = 1) {
    std::lock_guard<std::mutex> lock(mutex_);
    values_[name] += n;
  }
  uint64_t Get(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = values_.find(name);
    return it == values_.end() ? 0 : it->second;
  }
  std::map<std::string, uint64_t> Snapshot() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return values_;
  }
  // Sum of all counters whose name starts with prefix.
  uint64_t SumPrefix(const std::string& prefix) const {
    std::lock_guard<std::mutex> lock(mutex_);
    uint64_t sum = 0;
    for (auto it = values_.lower_bound(prefix); it != values_.end() && it->first.compare(0, prefix.size(), prefix) == 0;
         ++it) {
      sum += it->second;
    }
    return sum;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, uint64_t> values_;
};

}  // namespace lift
