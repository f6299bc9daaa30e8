// Training tasks (start states) and how actors share them.
//
// A training task is a start state "<setup>/<world_seed>" (its task_id is
// the start state, as in msgs/lift.idl Task). Actor i of N takes the start
// states j with j mod N == i (round robin over the setup-major list), and
// hands them to its K environments in round-robin order as they free up.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "lift/world/setup.h"

namespace lift::config {
class RunConfig;
}

namespace lift::actors {

// "<setup>/<world_seed>", e.g. "milk_cow/12345".
std::string TaskId(const world::StartState& start);

// The training start states of a run: world.setups (empty: all 8) x the
// first learner.training_seeds_per_setup seeds of world.training_seed's
// seed table, setup-major. Throws std::invalid_argument on a bad setup name
// or training seed.
std::vector<world::StartState> TrainingStartStates(const config::RunConfig& cfg);
std::vector<std::string> TrainingTaskIds(const config::RunConfig& cfg);

// Indices into `num_states` start states that actor `actor_id` of
// `num_actors` serves (j mod num_actors == actor_id).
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
  void NewRound();
  bool RoundHandedOut() const;
  size_t num_tasks() const { return num_tasks_; }
  uint64_t round() const { return round_; }

 private:
  size_t num_tasks_;
  bool rounds_;
  size_t next_ = 0;
  uint64_t round_ = 0;
};

}  // namespace lift::actors
