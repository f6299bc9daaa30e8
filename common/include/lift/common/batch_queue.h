// A bounded FIFO that hands out batches: the reward server's batching policy
// as a reusable, separately tested piece (batch_queue_test.cc).
//
// A batch is due when the queue holds max_batch items, or when its oldest
// item has waited max_wait and at least min_batch items are there, or when
// the queue is closed and not empty. Batches are FIFO, at most max_batch.
// Push fails when `capacity` items are held (bounded: the producer must
// back off or count a drop); after Close() Push fails and the items still
// held drain as due batches.
//
// Thread-safe. Blocking calls (PushWait, PopBatch) take a timeout, so no
// caller can hang on it; TryPopBatch and NextDue serve a caller that owns
// its own wait (the reward server's scorer).
#pragma once

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "lift/common/thread_annotations.h"

namespace lift {

struct BatchOptions {
  size_t min_batch = 1;
  size_t max_batch = 1;
  std::chrono::microseconds max_wait{0};
  size_t capacity = 1;  // items held at most
};

template <typename T>
class BatchQueue {
 public:
  using Clock = std::chrono::steady_clock;

  // Throws std::invalid_argument unless 1 <= min_batch <= max_batch <= capacity.
  explicit BatchQueue(const BatchOptions& options) : options_(options) {
    if (options.min_batch < 1 || options.min_batch > options.max_batch || options.max_batch > options.capacity) {
      throw std::invalid_argument("batch queue: need 1 <= min_batch <= max_batch <= capacity");
    }
  }

  // False (item not taken) when full or closed.
  bool TryPush(T item, Clock::time_point arrived = Clock::now()) EXCLUDES(mu_) {
    {
      MutexLock lock(mu_);
      if (closed_ || items_.size() >= options_.capacity) return false;
      items_.push_back({std::move(item), arrived});
    }
    changed_.notify_all();
    return true;
  }

  // Waits up to `timeout` for room. False when still full or closed.
  bool PushWait(T item, std::chrono::milliseconds timeout, Clock::time_point arrived = Clock::now()) EXCLUDES(mu_) {
    {
      MutexLock lock(mu_);
      const auto give_up = Clock::now() + timeout;
      while (!closed_ && items_.size() >= options_.capacity && Clock::now() < give_up) {
        changed_.wait_until(mu_, give_up);
      }
      if (closed_ || items_.size() >= options_.capacity) return false;
      items_.push_back({std::move(item), arrived});
    }
    changed_.notify_all();
    return true;
  }

  // A due batch, or nothing (not due yet, or empty).
  std::optional<std::vector<T>> TryPopBatch(Clock::time_point now = Clock::now()) EXCLUDES(mu_) {
    std::optional<std::vector<T>> batch;
    {
      MutexLock lock(mu_);
      if (!DueLocked(now)) return std::nullopt;
      batch = TakeLocked();
    }
    changed_.notify_all();  // room for producers
    return batch;
  }

  // Waits up to `timeout` for a due batch; nothing when none came due (or
  // the queue is closed and drained).
  std::optional<std::vector<T>> PopBatch(std::chrono::milliseconds timeout) EXCLUDES(mu_) {
    const auto give_up = Clock::now() + timeout;
    std::optional<std::vector<T>> batch;
    {
      MutexLock lock(mu_);
      while (true) {
        const auto now = Clock::now();
        if (DueLocked(now)) break;
        if (now >= give_up || (closed_ && items_.empty())) return std::nullopt;
        auto wake = give_up;
        // The oldest item's wait may have run out with fewer than min_batch
        // items: then only a push, Close() or the timeout can help.
        if (auto due = NextDueLocked(); due && *due > now) wake = std::min(wake, *due);
        changed_.wait_until(mu_, wake);
      }
      batch = TakeLocked();
    }
    changed_.notify_all();
    return batch;
  }

  // When the oldest item's wait runs out (a due batch may come earlier, by
  // count); nothing when empty.
  std::optional<Clock::time_point> NextDue() const EXCLUDES(mu_) {
    MutexLock lock(mu_);
    return NextDueLocked();
  }

  void Close() EXCLUDES(mu_) {
    {
      MutexLock lock(mu_);
      closed_ = true;
    }
    changed_.notify_all();
  }

  size_t size() const EXCLUDES(mu_) {
    MutexLock lock(mu_);
    return items_.size();
  }
  bool closed() const EXCLUDES(mu_) {
    MutexLock lock(mu_);
    return closed_;
  }
  const BatchOptions& options() const { return options_; }

 private:
  struct Entry {
    T item;
    Clock::time_point arrived;
  };

  bool DueLocked(Clock::time_point now) const REQUIRES(mu_) {
    if (items_.empty()) return false;
    if (closed_ || items_.size() >= options_.max_batch) return true;
    return items_.size() >= options_.min_batch && now - items_.front().arrived >= options_.max_wait;
  }
  std::optional<Clock::time_point> NextDueLocked() const REQUIRES(mu_) {
    if (items_.empty()) return std::nullopt;
    return items_.front().arrived + options_.max_wait;
  }
  std::vector<T> TakeLocked() REQUIRES(mu_) {
    std::vector<T> batch;
    const size_t n = std::min(options_.max_batch, items_.size());
    batch.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      batch.push_back(std::move(items_.front().item));
      items_.pop_front();
    }
    return batch;
  }

  const BatchOptions options_;
  mutable Mutex mu_;
  std::condition_variable_any changed_;
  std::deque<Entry> items_ GUARDED_BY(mu_);
  bool closed_ GUARDED_BY(mu_) = false;
};

}  // namespace lift
