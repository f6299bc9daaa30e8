// One way to stop a process: a StopToken that signal handlers, the owner
// and failing worker threads set, and that every loop polls.
//
// ProcessStop() is the process's token; InstallStopSignals() makes SIGINT and
// SIGTERM request it (the handler only stores an atomic: async-signal-safe).
// Components take a `StopToken&` (or `const StopToken&` when they only
// observe it) instead of their own flags, so tests pass a token of their own.
#pragma once

#include <atomic>
#include <chrono>

namespace lift {

class StopToken {
 public:
  StopToken() = default;
  StopToken(const StopToken&) = delete;
  StopToken& operator=(const StopToken&) = delete;

  void Request() noexcept { requested_.store(true, std::memory_order_release); }
  bool requested() const noexcept { return requested_.load(std::memory_order_acquire); }
  // Sleeps up to `timeout` in short slices; true when stop was requested.
  bool SleepFor(std::chrono::milliseconds timeout) const;
  // For C callbacks that take a flag (libcurl's progress abort).
  const std::atomic<bool>& flag() const noexcept { return requested_; }

 private:
  std::atomic<bool> requested_{false};
};

// The process-wide token (SIGINT, SIGTERM, a worker's failure).
StopToken& ProcessStop();

// SIGINT and SIGTERM request ProcessStop(). Idempotent.
void InstallStopSignals();

}  // namespace lift
