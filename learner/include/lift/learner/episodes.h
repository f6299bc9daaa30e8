// From joined episodes to what PPO trains on: reward stabilization (the
// reward engineer's lift::reward::StabilizeEpisode, a/b/W from
// cfg.reward().stabilization()), the instruction embedding, and the
// simulator success diagnostic (never a reward). Also the DDS sample ->
// Segment conversion shared by the learner process and tests.
#pragma once

#include <string>
#include <vector>

#include "lift.h"
#include "lift/common/status.h"
#include "lift/dds/wire.h"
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

// A checked Trajectory (wire::FromSample) as a Segment: the T policy
// observations, not the reward context. REQUIRES: dds::CheckTrajectory
// passed on its sample, context >= 1.
Segment SegmentFromWire(wire::Trajectory&& t);
SegmentReward RewardFromWire(wire::Reward&& r);

}  // namespace lift::learner
