// RecordRollouts: whole episodes of a policy with every frame and world
// event kept, for the reward model's training data (lift::reward clip data)
// and its calibration (lift-eval calibrate). Both record the behaviour prior
// the learner starts from, so the reward is fitted and judged on the kind of
// behaviour PPO sees first.
//
// Each job runs from Reset to the world's end (death or the time limit):
// success does not end it, as in a learner's episode. The policy acts through
// one BatchedRollout of num_envs embedded worlds with sampled actions and a
// zero instruction (the prior's adapters are 0, so the instruction cannot
// change what it does). Deterministic for the same net, jobs and seed.
#pragma once

#include <cstdint>
#include <vector>

#include "lift/policy/policy.h"
#include "lift/world/world.h"

namespace lift::policy {

struct RecordJob {
  lift::world::Setup setup = lift::world::Setup::kMilkCow;
  uint32_t world_seed = 0;
  uint64_t episode_seed = 0;
};

struct RecordedRollout {
  RecordJob job;
  int num_frames = 0;           // frames[0] after Reset, frames[t+1] after action t
  std::vector<uint8_t> frames;  // num_frames * height * width * 3, RGB
  std::vector<lift::world::Event> events;
  bool success = false;         // the setup's task succeeded at some step
  int first_success_step = -1;  // the step after which it first did
};

// One RecordedRollout per job, in job order. Throws std::invalid_argument
// when the net's frame size is not the world's, std::runtime_error when a
// world rejects a step.
std::vector<RecordedRollout> RecordRollouts(PolicyNet net, const std::vector<RecordJob>& jobs,
                                            const lift::world::WorldOptions& world, int num_envs, uint64_t seed);

}  // namespace lift::policy
