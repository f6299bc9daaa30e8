// Narrow ports between a process core and its transport: a core reads from
// Source<T> and writes to Sink<T> (plain values, e.g. lift::wire::Trajectory)
// and never sees DDS, so its unit tests run on the in-memory ports below
// (the leveldb Env / memenv pattern) and its DDS adapter stays small.
//
// MemorySource and MemorySink are thread-safe; the interfaces say nothing
// about threads (a DDS reader or writer is used by one thread at a time).
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <vector>

#include "lift/common/status.h"

namespace lift {

template <typename T>
class Source {
 public:
  virtual ~Source() = default;
  // Hands up to max_items available items to on_item, oldest first, waiting
  // up to timeout for the first (0: only what is there). Returns how many it
  // handed over (0 on timeout), or the transport's failure. Items a transport
  // rejects (malformed samples) are its own to count; they never arrive.
  virtual Result<int> Take(const std::function<void(T&&)>& on_item, std::chrono::nanoseconds timeout,
                           int max_items) = 0;
};

template <typename T>
class Sink {
 public:
  virtual ~Sink() = default;
  // Writes item, retrying while the readers push back until deadline (0:
  // once). Timeout when it is still refused then, another Status when the
  // transport failed; the item is not written in either case.
  virtual Status Write(const T& item, std::chrono::nanoseconds deadline) = 0;
};

// A Source fed by Push (tests, in-process wiring).
template <typename T>
class MemorySource : public Source<T> {
 public:
  void Push(T item) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      items_.push_back(std::move(item));
    }
    ready_.notify_all();
  }
  size_t pending() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }
  Result<int> Take(const std::function<void(T&&)>& on_item, std::chrono::nanoseconds timeout, int max_items) override {
    std::vector<T> taken;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait_for(lock, timeout, [&] { return !items_.empty(); });
      while (!items_.empty() && static_cast<int>(taken.size()) < max_items) {
        taken.push_back(std::move(items_.front()));
        items_.pop_front();
      }
    }
    for (T& item : taken) on_item(std::move(item));  // outside the lock: on_item may Push
    return static_cast<int>(taken.size());
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<T> items_;
};

// A Sink that keeps what is written; FailNext makes the next writes fail
// (fault injection: a full reader queue, a lost transport).
template <typename T>
class MemorySink : public Sink<T> {
 public:
  Status Write(const T& item, std::chrono::nanoseconds) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (failures_ > 0) {
      --failures_;
      return failure_;
    }
    items_.push_back(item);
    return Status::Ok();
  }
  void FailNext(int writes, Status status) {
    std::lock_guard<std::mutex> lock(mutex_);
    failures_ = writes;
    failure_ = std::move(status);
  }
  std::vector<T> items() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<T> items_;
  int failures_ = 0;
  Status failure_;
};

}  // namespace lift
