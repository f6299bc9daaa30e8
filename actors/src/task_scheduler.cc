#include "lift/actors/task_scheduler.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace lift::actors {

std::vector<size_t> ActorShare(size_t num_states, uint32_t actor_id, uint32_t num_actors) {
  if (num_actors == 0 || actor_id >= num_actors) {
    throw std::invalid_argument("actor id " + std::to_string(actor_id) + " not below num_actors " +
                                std::to_string(num_actors));
  }
  std::vector<size_t> share;
  for (size_t j = actor_id; j < num_states; j += num_actors) share.push_back(j);
  return share;
}

TaskScheduler::TaskScheduler(size_t num_tasks, bool one_round_per_version, uint32_t rounds_ahead)
    : num_tasks_(num_tasks), rounds_(one_round_per_version), cap_(1 + rounds_ahead), credits_(num_tasks, cap_) {}

std::optional<size_t> TaskScheduler::Next() {
  if (num_tasks_ == 0) return std::nullopt;
  if (!retries_.empty()) {
    const size_t task = retries_.front();
    retries_.pop_front();
    return task;
  }
  if (!rounds_) {
    const size_t task = next_;
    next_ = (next_ + 1) % num_tasks_;
    if (next_ == 0) ++round_;
    return task;
  }
  for (size_t i = 0; i < num_tasks_; ++i) {
    const size_t task = (next_ + i) % num_tasks_;
    if (credits_[task] == 0) continue;
    --credits_[task];
    next_ = (task + 1) % num_tasks_;
    return task;
  }
  return std::nullopt;
}

void TaskScheduler::Retry(size_t task) {
  if (task < num_tasks_) retries_.push_back(task);
}

void TaskScheduler::NewRound() {
  retries_.clear();
  credits_.assign(num_tasks_, cap_);
  next_ = 0;
  ++round_;
}

void TaskScheduler::Grant(uint64_t versions) {
  for (uint32_t& c : credits_) c = static_cast<uint32_t>(std::min<uint64_t>(cap_, c + versions));
  ++round_;
}

bool TaskScheduler::RoundHandedOut() const {
  if (!rounds_ || !retries_.empty()) return false;
  for (uint32_t c : credits_) {
    if (c > 0) return false;
  }
  return true;
}

}  // namespace lift::actors
