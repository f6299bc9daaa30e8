#include "lift/common/workers.h"

#include <algorithm>

#include "lift/common/logging.h"

namespace lift {

WorkerThreads::~WorkerThreads() {
  stop_.Request();
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
}

void WorkerThreads::Spawn(std::string name, std::function<void()> body) {
  threads_.emplace_back([this, name = std::move(name), body = std::move(body)]() {
    std::exception_ptr error;
    std::string what = "a non-standard exception";
    try {
      body();
    } catch (const std::exception& e) {
      error = std::current_exception();
      what = e.what();
    } catch (...) {
      error = std::current_exception();
    }
    if (!error) return;
    Log()->error("worker thread '{}' failed: {}; stopping", name, what);
    {
      MutexLock lock(mu_);
      if (!first_error_) {
        first_error_ = error;
        first_name_ = name;
      }
    }
    stop_.Request();
  });
}

void WorkerThreads::Join() {
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
  std::exception_ptr error;
  {
    MutexLock lock(mu_);
    error = first_error_;
  }
  if (error) std::rethrow_exception(error);
}

std::string WorkerThreads::first_failure() const {
  MutexLock lock(mu_);
  return first_name_;
}

void RunOnThreads(int workers, const std::function<void(int worker)>& body) {
  StopToken stop;
  WorkerThreads threads(stop);
  for (int w = 0; w < std::max(1, workers); ++w) {
    threads.Spawn("worker " + std::to_string(w), [&body, w] { body(w); });
  }
  threads.Join();
}

}  // namespace lift
