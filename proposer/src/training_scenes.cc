#include "lift/proposer/training_scenes.h"

#include <limits>

#include "lift/tasks/tasks.h"
#include "lift/world/setup.h"

namespace lift::proposer {

SceneText SceneFromWorld(const lift::world::SceneDescription& d) {
  return SceneText{d.blocks_seen, d.entities_faced, d.item_in_hand};
}

std::vector<StartStateScene> TrainingScenes(const ProposerSettings& s) {
  lift::world::WorldOptions options;
  options.height = s.world_height;
  options.width = s.world_width;
  options.max_steps = s.world_max_steps;
  lift::world::World world(options);
  std::vector<StartStateScene> out;
  // Every seed of the table: the learner may train on any prefix of it.
  for (const lift::world::StartState& start :
       tasks::StartStates(s.setups, s.training_seed, std::numeric_limits<size_t>::max())) {
    world.Reset(start.setup, start.world_seed, s.precompute_episode_seed);
    StartStateScene scene;
    scene.setup = lift::world::SetupName(start.setup);
    scene.world_seed = start.world_seed;
    scene.start_state = tasks::TaskId(start);
    scene.scene = SceneFromWorld(world.DescribeScene());
    out.push_back(std::move(scene));
  }
  return out;
}

}  // namespace lift::proposer
