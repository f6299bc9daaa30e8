// StabilizationOptions from the run configuration (reward.stabilization),
// with ConfigError (file:line) on bad values. For the learner:
//
//   auto opts = lift::reward::StabilizationFromConfig(cfg.reward().stabilization(),
//                                                     source, "reward.stabilization");
//   lift::reward::EpisodeStabilizer stab(opts);
#pragma once

#include <string>

#include "lift/common/config.h"
#include "lift/reward/stabilization.h"
#include "reward_config.pb.h"

namespace lift::reward {

StabilizationOptions StabilizationFromConfig(const config::StabilizationConfig& c, const ConfigSource& source,
                                             const std::string& path = "reward.stabilization");

}  // namespace lift::reward
