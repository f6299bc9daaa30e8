// From joined episodes to what PPO trains on: reward stabilization (the
// reward engineer's lift::reward::StabilizeEpisode, a/b/W from
// cfg.reward().stabilization()), the instruction embedding, and the
// simulator success diagnostic (never a reward). The sample -> Segment
// conversion is arrivals.h's.
#pragma once

#include <string>
#include <vector>

#include "lift/common/status.h"
#include "lift/learner/joiner.h"
#include "lift/ppo/episode.h"
#include "lift/reward/stabilization.h"
#include "lift/world/world.h"
#include "reward_config.pb.h"

namespace lift::learner {

reward::StabilizationOptions StabilizationFromConfig(const config::StabilizationConfig& cfg);

// world::Counters from Trajectory.success_counters (Counters::Flatten order);
// InvalidArgument on a wrong length.
Result<world::Counters> CountersFromFlat(const std::vector<int32_t>& flat);

// Moves the episode's data into a ppo::Episode with stabilized rewards.
ppo::Episode MakePpoEpisode(JoinedEpisode&& e, const std::vector<float>& instruction,
                            const reward::StabilizationOptions& stabilization);

}  // namespace lift::learner
