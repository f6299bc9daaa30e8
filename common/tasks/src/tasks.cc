#include "lift/tasks/tasks.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "run_config.pb.h"

namespace lift::tasks {

std::string TaskId(const std::string& setup_name, uint32_t world_seed) {
  return setup_name + "/" + std::to_string(world_seed);
}

std::string TaskId(const world::StartState& start) { return TaskId(world::SetupName(start.setup), start.world_seed); }

Result<world::StartState> ParseTaskId(const std::string& task_id) {
  const size_t slash = task_id.find('/');
  if (slash == std::string::npos) return Status::NotFound("task id '" + task_id + "' has no '<setup>/'");
  const std::string seed_text = task_id.substr(slash + 1);
  if (seed_text.empty() || seed_text.size() > 10 ||
      !std::all_of(seed_text.begin(), seed_text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return Status::NotFound("task id '" + task_id + "' has no world seed after '/'");
  }
  const uint64_t seed = std::stoull(seed_text);
  if (seed > std::numeric_limits<uint32_t>::max()) {
    return Status::NotFound("task id '" + task_id + "': world seed out of range");
  }
  try {
    return world::StartState{world::ParseSetup(task_id.substr(0, slash)), static_cast<uint32_t>(seed)};
  } catch (const std::invalid_argument& e) {
    return Status::NotFound("task id '" + task_id + "': " + e.what());
  }
}

std::vector<world::StartState> StartStates(const std::vector<std::string>& setup_names, int training_seed,
                                           size_t per_setup) {
  std::vector<world::Setup> setups;
  for (const auto& name : setup_names) setups.push_back(world::ParseSetup(name));
  if (setups.empty()) setups = world::AllSetups();
  std::vector<world::StartState> out;
  for (world::Setup setup : setups) {
    const auto& seeds = world::TrainingWorldSeeds(training_seed, setup);
    const size_t n = std::min(per_setup, seeds.size());
    for (size_t i = 0; i < n; ++i) out.push_back({setup, seeds[i]});
  }
  return out;
}

std::vector<world::StartState> TrainingStartStates(const config::RunConfig& cfg) {
  const std::vector<std::string> names(cfg.world().setups().begin(), cfg.world().setups().end());
  return StartStates(names, static_cast<int>(cfg.world().training_seed()), cfg.learner().training_seeds_per_setup());
}

std::vector<std::string> TrainingTaskIds(const config::RunConfig& cfg) {
  std::vector<std::string> ids;
  for (const auto& s : TrainingStartStates(cfg)) ids.push_back(TaskId(s));
  return ids;
}

}  // namespace lift::tasks
