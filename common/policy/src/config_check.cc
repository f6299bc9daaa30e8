#include "lift/policy/config_check.h"

namespace lift::policy {

void ThrowIfInvalid(const Status& status, const lift::ConfigSource& source, const std::string& prefix) {
  if (status.ok()) return;
  const std::string& m = status.message();
  const size_t colon = m.find(": ");
  if (colon == std::string::npos) throw lift::ConfigError(source.Where(prefix), m);
  throw lift::ConfigError(source.Where(prefix + "." + m.substr(0, colon)), m.substr(colon + 2));
}

Status ValidatePriorConfig(const lift::config::PriorConfig& c) {
  if (c.episodes() < 1 || c.episodes() > 100000) return Status::InvalidArgument("episodes: must be in 1..100000");
  if (c.steps() < 1) return Status::InvalidArgument("steps: must be >= 1");
  if (c.batch() < 1 || c.batch() > 4096) return Status::InvalidArgument("batch: must be in 1..4096");
  if (!(c.learning_rate() > 0 && c.learning_rate() < 1))
    return Status::InvalidArgument("learning_rate: must be in (0, 1)");
  if (c.sequence() < 1 || c.sequence() > 4096) return Status::InvalidArgument("sequence: must be in 1..4096");
  if (c.time_budget_s() < 0) return Status::InvalidArgument("time_budget_s: must be >= 0");
  if (c.eval_episodes() < 1) return Status::InvalidArgument("eval_episodes: must be >= 1");
  if (c.world_seeds_per_setup() < 1 || c.world_seeds_per_setup() > 100000)
    return Status::InvalidArgument("world_seeds_per_setup: must be in 1..100000");
  if (!(c.final_lr_fraction() >= 0 && c.final_lr_fraction() <= 1))
    return Status::InvalidArgument("final_lr_fraction: must be in [0, 1]");
  return Status::Ok();
}

}  // namespace lift::policy
