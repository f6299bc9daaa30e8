// How actors share the run's training start states (lift/tasks/tasks.h).
//
// Actor i of N takes the start states j with j mod N == i (round robin over
// the setup-major list), and hands them to its K environments in round-robin
// order as they free up.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

namespace lift::actors {

// Indices into `num_states` start states that actor `actor_id` of
// `num_actors` serves (j mod num_actors == actor_id). Throws
// std::invalid_argument when actor_id >= num_actors.
std::vector<size_t> ActorShare(size_t num_states, uint32_t actor_id, uint32_t num_actors);

// Hands the actor's tasks to free environments.
//  * sync (one_round_per_version): every task exactly once per round; Next()
//    returns nullopt when the round is handed out; NewRound() starts the
//    next one (on a new policy version).
//  * async: endless round robin.
class TaskScheduler {
 public:
  TaskScheduler(size_t num_tasks, bool one_round_per_version);
  std::optional<size_t> Next();
  // Hands `task` out again before the others (its episode was lost), also
  // when the sync round is already handed out; a new round forgets it.
  void Retry(size_t task);
  void NewRound();
  bool RoundHandedOut() const;
  size_t num_tasks() const { return num_tasks_; }
  uint64_t round() const { return round_; }

 private:
  size_t num_tasks_;
  bool rounds_;
  size_t next_ = 0;
  std::deque<size_t> retries_;
  uint64_t round_ = 0;
};

}  // namespace lift::actors
