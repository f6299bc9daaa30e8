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
//  * sync (one_round_per_version): every task has credits, one per episode
//    it may start: Next() hands out, round robin, a task with a credit left
//    (nullopt when none has); NewRound() gives every task 1 + rounds_ahead
//    credits and starts over at the first task (a new learner, a new model,
//    a round re-run); Grant() gives each task one more, capped at
//    1 + rounds_ahead (a new policy version: the learner took one episode
//    per task). With rounds_ahead 0 that is one round per version; with
//    more, the actor acts that many rounds beyond its newest version while
//    the learner updates, and never more than the learner will take.
//  * async: endless round robin.
class TaskScheduler {
 public:
  TaskScheduler(size_t num_tasks, bool one_round_per_version, uint32_t rounds_ahead = 0);

  std::optional<size_t> Next();
  // Hands `task` out again before the others (its episode was lost), also
  // when the sync round is already handed out; a new round forgets it.
  void Retry(size_t task);
  void NewRound();
  void Grant(uint64_t versions = 1);  // `versions` newer versions at once: that many more
  // Sync: no task has a credit left and no retry is queued.
  bool RoundHandedOut() const;
  size_t num_tasks() const { return num_tasks_; }
  uint64_t round() const { return round_; }

 private:
  size_t num_tasks_;
  bool rounds_;
  uint32_t cap_;                   // credits per task at most (sync)
  std::vector<uint32_t> credits_;  // sync: episodes each task may still start
  size_t next_ = 0;                // where the round robin goes on
  std::deque<size_t> retries_;
  uint64_t round_ = 0;
};

}  // namespace lift::actors
