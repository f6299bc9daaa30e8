// Worker threads whose failure stops the process instead of terminating it.
//
// Each thread runs its body inside a catch: the first exception of any
// worker is recorded (with the worker's name), logged, and requests the
// group's StopToken, so every other loop winds down; the owner then calls
// Join(), which joins all and rethrows that first exception, so exit codes
// (RunMain: 2 for configuration errors, 1 otherwise) hold. Without this an
// exception in a thread ends the process through std::terminate.
//
// Thread-safe: Spawn and Join from the owner thread only; bodies run
// concurrently. The destructor requests stop and joins (never throws).
#pragma once

#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "lift/common/stop.h"
#include "lift/common/thread_annotations.h"

namespace lift {

class WorkerThreads {
 public:
  explicit WorkerThreads(StopToken& stop) : stop_(stop) {}
  WorkerThreads(const WorkerThreads&) = delete;
  WorkerThreads& operator=(const WorkerThreads&) = delete;
  ~WorkerThreads();

  void Spawn(std::string name, std::function<void()> body);
  // Joins every worker; rethrows the first worker's exception, if any.
  void Join();
  // The name of the first worker that failed ("" if none).
  std::string first_failure() const;
  StopToken& stop() { return stop_; }

 private:
  StopToken& stop_;
  std::vector<std::thread> threads_;
  mutable Mutex mu_;
  std::exception_ptr first_error_ GUARDED_BY(mu_);
  std::string first_name_ GUARDED_BY(mu_);
};

// Runs body(worker) for worker = 0 .. workers - 1 on `workers` threads (at
// least 1) and returns when all have ended, rethrowing the first exception.
void RunOnThreads(int workers, const std::function<void(int worker)>& body);

}  // namespace lift
