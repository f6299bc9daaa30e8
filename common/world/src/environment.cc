#include "lift/world/environment.h"

#include <stdexcept>

#include "lift/common/check.h"

namespace lift::world {

EmbeddedEnvironments::EmbeddedEnvironments(int num_envs, const WorldOptions& options) : options_(options) {
  if (num_envs < 1) throw std::invalid_argument("environments: num_envs must be >= 1");
  if (Status s = options.Validate(); !s.ok()) throw std::invalid_argument("world: " + s.message());
  const size_t frame_bytes = static_cast<size_t>(options.height) * options.width * 3;
  envs_.reserve(static_cast<size_t>(num_envs));
  for (int k = 0; k < num_envs; ++k) envs_.push_back(Env{World(options), std::vector<uint8_t>(frame_bytes)});
}

size_t EmbeddedEnvironments::Index(int env) const {
  LIFT_CHECK_MSG(env >= 0 && env < num_envs(), "env " << env << " of " << num_envs());
  return static_cast<size_t>(env);
}

void EmbeddedEnvironments::Reset(int env, Setup setup, uint32_t world_seed, uint64_t episode_seed) {
  Env& e = envs_[Index(env)];
  e.world.Reset(setup, world_seed, episode_seed);
  e.world.Render(e.frame.data());
}

void EmbeddedEnvironments::Step(const std::vector<uint16_t>& actions, const std::vector<bool>& active,
                                std::vector<EnvOutcome>* out) {
  LIFT_CHECK(actions.size() == envs_.size() && active.size() == envs_.size());
  out->assign(envs_.size(), EnvOutcome{});
  for (size_t k = 0; k < envs_.size(); ++k) {
    if (!active[k]) continue;
    Env& env = envs_[k];
    auto result = env.world.Step(actions[k]);
    if (!result.ok()) throw std::runtime_error("World::Step: " + result.status().ToString());
    env.world.Render(env.frame.data());
    EnvOutcome& o = (*out)[k];
    o.stepped = true;
    o.terminal = result->terminal;
    o.truncated = result->truncated;
    o.events = std::move(result->events);  // allocates only when there are events
  }
}

SceneDescription EmbeddedEnvironments::DescribeStartState(Setup setup, uint32_t world_seed) {
  // A world of its own: the envs' worlds stay as they are (bit-for-bit the
  // behaviour before the Environments interface).
  if (!scene_world_) scene_world_ = std::make_unique<World>(options_);
  scene_world_->Reset(setup, world_seed, 0);
  return scene_world_->DescribeScene();
}

}  // namespace lift::world
