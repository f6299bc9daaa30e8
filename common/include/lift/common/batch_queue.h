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
  bool TryPush(T item, Clock::time_point arrived = Clock::now()) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (closed_ || items_.size() >= options_.capacity) return false;
      items_.push_back({std::move(item), arrived});
    }
    changed_.notify_all();
    return true;
  }

  // Waits up to `timeout` for room. False when still full or closed.
  bool PushWait(T item, std::chrono::milliseconds timeout, Clock::time_point arrived = Clock::now()) {
    std::unique_lock<std::mutex> lock(mu_);
    changed_.wait_for(lock, timeout, [&] { return closed_ || items_.size() < options_.capacity; });
    if (closed_ || items_.size() >= options_.capacity) return false;
    items_.push_back({std::move(item), arrived});
    lock.unlock();
    changed_.notify_all();
    return true;
  }

  // A due batch, or nothing (not due yet, or empty).
  std::optional<std::vector<T>> TryPopBatch(Clock::time_point now = Clock::now()) {
    std::optional<std::vector<T>> batch;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!DueLocked(now)) return std::nullopt;
      batch = TakeLocked();
    }
    changed_.notify_all();  // room for producers
    return batch;
  }

  // Waits up to `timeout` for a due batch; nothing when none came due (or
  // the queue is closed and drained).
  std::optional<std::vector<T>> PopBatch(std::chrono::milliseconds timeout) {
    const auto give_up = Clock::now() + timeout;
    std::unique_lock<std::mutex> lock(mu_);
    while (true) {
      const auto now = Clock::now();
      if (DueLocked(now)) break;
      if (now >= give_up || (closed_ && items_.empty())) return std::nullopt;
      auto wake = give_up;
      // The oldest item's wait may have run out with fewer than min_batch
      // items: then only a push, Close() or the timeout can help.
      if (auto due = NextDueLocked(); due && *due > now) wake = std::min(wake, *due);
      changed_.wait_until(lock, wake);
    }
    std::optional<std::vector<T>> batch = TakeLocked();
    lock.unlock();
    changed_.notify_all();
    return batch;
  }

  // When the oldest item's wait runs out (a due batch may come earlier, by
  // count); nothing when empty.
  std::optional<Clock::time_point> NextDue() const {
    std::lock_guard<std::mutex> lock(mu_);
    return NextDueLocked();
  }

  void Close() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      closed_ = true;
    }
    changed_.notify_all();
  }

  size_t size() const {
    std::lock_guard<std::mutex> lock(mu_);
    return items_.size();
  }
  bool closed() const {
    std::lock_guard<std::mutex> lock(mu_);
    return closed_;
  }
  const BatchOptions& options() const { return options_; }

 private:
  struct Entry {
    T item;
    Clock::time_point arrived;
  };

  bool DueLocked(Clock::time_point now) const {
    if (items_.empty()) return false;
    if (closed_ || items_.size() >= options_.max_batch) return true;
    return items_.size() >= options_.min_batch && now - items_.front().arrived >= options_.max_wait;
  }
  std::optional<Clock::time_point> NextDueLocked() const {
    if (items_.empty()) return std::nullopt;
    return items_.front().arrived + options_.max_wait;
  }
  std::vector<T> TakeLocked() {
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
  mutable std::mutex mu_;
  std::condition_variable changed_;
  std::deque<Entry> items_;  // guarded by mu_
  bool closed_ = false;      // guarded by mu_
};

}  // namespace lift
