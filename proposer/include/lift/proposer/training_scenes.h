// Scene descriptions of the training start states, from the embedded world:
// for each setup of world.setups (all 8 when empty) and each of the 5 world
// seeds of world.training_seed, World::Reset(setup, seed,
// precompute_episode_seed) then DescribeScene(). Deterministic.
#pragma once

#include <vector>

#include "lift/proposer/options.h"
#include "lift/proposer/proposer.h"
#include "lift/world/world.h"

namespace lift::proposer {

SceneText SceneFromWorld(const lift::world::SceneDescription& description);

// Throws std::invalid_argument on an unknown setup name.
std::vector<StartStateScene> TrainingScenes(const ProposerSettings& settings);

}  // namespace lift::proposer
