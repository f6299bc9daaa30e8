#include "lift/learner/episodes.h"

#include <cstring>

#include "lift/tasks/tasks.h"
#include "lift/world/setup.h"

namespace lift::learner {

reward::StabilizationOptions StabilizationFromConfig(const config::StabilizationConfig& cfg) {
  reward::StabilizationOptions o;
  o.a = cfg.a();
  o.b = cfg.b();
  o.window = static_cast<int>(cfg.window());
  o.enabled = cfg.enabled();
  return o;
}

Result<world::Counters> CountersFromFlat(const std::vector<int32_t>& flat) {
  const auto& names = world::Counters::FlatNames();
  if (flat.size() != names.size()) {
    return Status::InvalidArgument("success_counters has " + std::to_string(flat.size()) + " entries, expected " +
                                   std::to_string(names.size()));
  }
  world::Counters c;
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    const size_t dot = n.find('.');
    const std::string group = n.substr(0, dot), name = n.substr(dot + 1);
    if (group == "inventory") {
      c.inventory[static_cast<size_t>(world::ParseItem(name))] = flat[i];
    } else if (group == "kill_entity") {
      c.kill_entity[static_cast<size_t>(world::ParseSpecies(name))] = flat[i];
    } else if (group == "use_item") {
      c.use_item[static_cast<size_t>(world::ParseItem(name))] = flat[i];
    } else if (group == "mine_block") {
      c.mine_block[static_cast<size_t>(world::ParseBlock(name))] = flat[i];
    } else {
      return Status::InvalidArgument("unknown counter group in '" + n + "'");
    }
  }
  return c;
}

ppo::Episode MakePpoEpisode(JoinedEpisode&& e, const std::vector<float>& instruction,
                            const reward::StabilizationOptions& stabilization) {
  ppo::Episode p;
  p.task_id = e.task_id;
  p.instruction = instruction;
  p.height = e.height;
  p.width = e.width;
  p.observations = std::move(e.observations);
  p.actions = std::move(e.actions);
  p.behaviour_log_probs = std::move(e.log_probs);
  p.values = std::move(e.values);
  p.rewards = reward::StabilizeEpisode(e.raw_rewards, stabilization);
  p.raw_rewards = std::move(e.raw_rewards);
  p.terminal = e.terminal;
  p.truncated = e.truncated;
  p.bootstrap_value = e.bootstrap_value;
  p.policy_version = e.policy_version;
  auto start = tasks::ParseTaskId(p.task_id);
  auto counters = CountersFromFlat(e.success_counters);
  p.success = start.ok() && counters.ok() && world::TaskSuccess(start->setup, *counters);
  return p;
}

}  // namespace lift::learner
