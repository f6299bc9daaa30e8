#include "lift/actors/tasks.h"

#include <stdexcept>

#include "run_config.pb.h"

namespace lift::actors {

std::string TaskId(const world::StartState& start) {
  return world::SetupName(start.setup) + "/" + std::to_string(start.world_seed);
}

std::vector<world::StartState> TrainingStartStates(const config::RunConfig& cfg) {
  std::vector<world::Setup> setups;
  for (const auto& name : cfg.world().setups()) setups.push_back(world::ParseSetup(name));
  if (setups.empty()) setups = world::AllSetups();
  const uint32_t per_setup = cfg.learner().training_seeds_per_setup();
  std::vector<world::StartState> out;
  for (world::Setup setup : setups) {
    const auto& seeds = world::TrainingWorldSeeds(static_cast<int>(cfg.world().training_seed()), setup);
    const size_t n = std::min<size_t>(per_setup, seeds.size());
    for (size_t i = 0; i < n; ++i) out.push_back({setup, seeds[i]});
  }
  return out;
}

std::vector<std::string> TrainingTaskIds(const config::RunConfig& cfg) {
  std::vector<std::string> ids;
  for (const auto& s : TrainingStartStates(cfg)) ids.push_back(TaskId(s));
  return ids;
}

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
  if (rounds_ && next_ >= num_tasks_) return std::nullopt;
  const size_t task = next_ % num_tasks_;
  ++next_;
  if (!rounds_ && next_ == num_tasks_) {
    next_ = 0;
    ++round_;
  }
  return task;
}

void TaskScheduler::NewRound() {
  next_ = 0;
  ++round_;
}

bool TaskScheduler::RoundHandedOut() const { return rounds_ && next_ >= num_tasks_; }

}  // namespace lift::actors
