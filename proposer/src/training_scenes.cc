#include "lift/proposer/training_scenes.h"

#include "lift/world/setup.h"

namespace lift::proposer {

SceneText SceneFromWorld(const lift::world::SceneDescription& d) {
  return SceneText{d.blocks_seen, d.entities_faced, d.item_in_hand};
}

std::vector<StartStateScene> TrainingScenes(const ProposerSettings& s) {
  std::vector<lift::world::Setup> setups;
  if (s.setups.empty()) {
    setups = lift::world::AllSetups();
  } else {
    for (const auto& name : s.setups) setups.push_back(lift::world::ParseSetup(name));
  }
  lift::world::WorldOptions options;
  options.height = s.world_height;
  options.width = s.world_width;
  options.max_steps = s.world_max_steps;
  lift::world::World world(options);
  std::vector<StartStateScene> out;
  for (lift::world::Setup setup : setups) {
    for (uint32_t seed : lift::world::TrainingWorldSeeds(s.training_seed, setup)) {
      world.Reset(setup, seed, s.precompute_episode_seed);
      StartStateScene scene;
      scene.setup = lift::world::SetupName(setup);
      scene.world_seed = seed;
      scene.start_state = StartStateKey(scene.setup, seed);
      scene.scene = SceneFromWorld(world.DescribeScene());
      out.push_back(std::move(scene));
    }
  }
  return out;
}

}  // namespace lift::proposer
