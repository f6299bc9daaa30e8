#include "lift/actors/task_scheduler.h"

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

TaskScheduler::TaskScheduler(size_t num_tasks, bool one_round_per_version)
    : num_tasks_(num_tasks), rounds_(one_round_per_version) {}

std::optional<size_t> TaskScheduler::Next() {
  if (num_tasks_ == 0) return std::nullopt;
  if (!retries_.empty()) {
    const size_t task = retries_.front();
    retries_.pop_front();
    return task;
  }
  if (rounds_ && next_ >= num_tasks_) return std::nullopt;
  const size_t task = next_ % num_tasks_;
  ++next_;
  if (!rounds_ && next_ == num_tasks_) {
    next_ = 0;
    ++round_;
  }
  return task;
}

void TaskScheduler::Retry(size_t task) {
  if (task < num_tasks_) retries_.push_back(task);
}

void TaskScheduler::NewRound() {
  retries_.clear();
  next_ = 0;
  ++round_;
}

bool TaskScheduler::RoundHandedOut() const { return rounds_ && next_ >= num_tasks_ && retries_.empty(); }

}  // namespace lift::actors
