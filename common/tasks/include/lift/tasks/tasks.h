// Training tasks: the start states of a run and their task id, the one
// spelling every process uses (actors, proposer, learner, tools).
//
// A training task is a start state (setup, world seed); its task id on every
// topic is "<setup>/<world_seed>" (msgs/lift.idl Task.task_id, Trajectory.
// task_id), e.g. "milk_cow/12345". The start-state list is setup-major:
// world.setups (empty: all 8) x the world seeds of world.training_seed's seed
// table.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lift/common/status.h"
#include "lift/world/setup.h"

namespace lift::config {
class RunConfig;
}

namespace lift::tasks {

// "<setup>/<world_seed>". The string form takes the setup's name as it
// travels (e.g. in a Scene sample), unchecked.
std::string TaskId(const world::StartState& start);
std::string TaskId(const std::string& setup_name, uint32_t world_seed);

// The start state of a task id; NotFound when it is not "<known setup>/<uint32>".
Result<world::StartState> ParseTaskId(const std::string& task_id);

// Setup-major: each setup of `setup_names` (empty: all 8) x the first
// `per_setup` seeds (at most the table's 5) of `training_seed`'s seed table.
// Throws std::invalid_argument on an unknown setup name or training seed.
std::vector<world::StartState> StartStates(const std::vector<std::string>& setup_names, int training_seed,
                                           size_t per_setup);

// The run's training start states: StartStates(world.setups,
// world.training_seed, learner.training_seeds_per_setup). Throws like it.
std::vector<world::StartState> TrainingStartStates(const config::RunConfig& cfg);
std::vector<std::string> TrainingTaskIds(const config::RunConfig& cfg);

}  // namespace lift::tasks
