#include "lift/policy/rollout.h"

#include <stdexcept>
#include <string>

#include "lift/common/check.h"

namespace lift::policy {

BatchedRollout::BatchedRollout(PolicyNet net, const RolloutOptions& options) : options_(options) {
  if (options.num_envs < 1) throw std::invalid_argument("rollout: num_envs must be >= 1");
  if (Status s = options.world.Validate(); !s.ok()) throw std::invalid_argument("rollout: world: " + s.message());
  const size_t frame_bytes = static_cast<size_t>(options.world.height) * options.world.width * 3;
  envs_.reserve(static_cast<size_t>(options.num_envs));
  for (int k = 0; k < options.num_envs; ++k) {
    envs_.push_back(Env{lift::world::World(options.world), std::vector<uint8_t>(frame_bytes), false});
  }
  steps_.resize(envs_.size());
  if (net) SetNet(std::move(net));
}

void BatchedRollout::CheckNet(const PolicyNet& net) const {
  const auto& pc = net->config();
  if (static_cast<int>(pc.height()) != options_.world.height ||
      static_cast<int>(pc.width()) != options_.world.width) {
    throw std::invalid_argument("rollout: world frames " + std::to_string(options_.world.height) + "x" +
                                std::to_string(options_.world.width) + " but the policy wants " +
                                std::to_string(pc.height()) + "x" + std::to_string(pc.width()));
  }
}

void BatchedRollout::SetNet(PolicyNet net) {
  LIFT_CHECK(net);
  CheckNet(net);
  net_ = std::move(net);
  acting_ = std::make_unique<ActingPolicy>(net_, num_envs());
  instructions_ = torch::zeros({num_envs(), net_->instruction_dim()});
  for (Env& env : envs_) env.active = false;
}

size_t BatchedRollout::Index(int env) const {
  LIFT_CHECK_MSG(env >= 0 && env < num_envs(), "env " << env << " of " << num_envs());
  return static_cast<size_t>(env);
}

int BatchedRollout::num_active() const {
  int n = 0;
  for (const Env& env : envs_) n += env.active ? 1 : 0;
  return n;
}

void BatchedRollout::Begin(int env, lift::world::Setup setup, uint32_t world_seed,
                           uint64_t episode_seed, const std::vector<float>& instruction) {
  Env& e = envs_[Index(env)];
  if (acting_) {
    if (static_cast<int64_t>(instruction.size()) != instructions_.size(1)) {
      throw std::invalid_argument("rollout: instruction of " + std::to_string(instruction.size()) +
                                  " floats, the policy wants " + std::to_string(instructions_.size(1)));
    }
    instructions_[env].copy_(torch::from_blob(const_cast<float*>(instruction.data()),
                                              {static_cast<int64_t>(instruction.size())},
                                              torch::kFloat32));
    acting_->ResetEnv(env);
  }
  e.world.Reset(setup, world_seed, episode_seed);
  e.world.Render(e.frame.data());
  e.active = true;
}

void BatchedRollout::End(int env) { envs_[Index(env)].active = false; }

const std::vector<EnvStep>& BatchedRollout::Step(uint64_t seed) {
  LIFT_CHECK_MSG(acting_ != nullptr, "BatchedRollout::Step(seed) without a net");
  std::vector<const uint8_t*> frames(envs_.size(), nullptr);
  std::vector<bool> active(envs_.size(), false);
  for (size_t k = 0; k < envs_.size(); ++k) {
    if (!envs_[k].active) continue;
    frames[k] = envs_[k].frame.data();
    active[k] = true;
  }
  const ActingPolicy::Step step = acting_->Act(frames, instructions_, active, options_.sample, seed);
  return StepWorlds(step.actions, &step.log_probs, &step.values);
}

const std::vector<EnvStep>& BatchedRollout::Step(const std::vector<uint16_t>& actions) {
  LIFT_CHECK_MSG(actions.size() == envs_.size(), actions.size() << " actions for " << envs_.size() << " envs");
  return StepWorlds(actions, nullptr, nullptr);
}

const std::vector<EnvStep>& BatchedRollout::StepWorlds(const std::vector<uint16_t>& actions,
                                                       const std::vector<float>* log_probs,
                                                       const std::vector<float>* values) {
  for (size_t k = 0; k < envs_.size(); ++k) {
    Env& env = envs_[k];
    EnvStep& s = steps_[k];
    s = EnvStep{};
    if (!env.active) continue;
    auto result = env.world.Step(actions[k]);
    if (!result.ok()) throw std::runtime_error("World::Step: " + result.status().ToString());
    env.world.Render(env.frame.data());
    s.stepped = true;
    s.action = actions[k];
    s.log_prob = log_probs ? (*log_probs)[k] : 0.f;
    s.value = values ? (*values)[k] : 0.f;
    s.terminal = result->terminal;
    s.truncated = result->truncated;
    if (s.ended()) env.active = false;  // the world is closed until Reset
  }
  return steps_;
}

std::vector<float> BatchedRollout::TruncatedValues() {
  LIFT_CHECK_MSG(acting_ != nullptr, "BatchedRollout::TruncatedValues without a net");
  std::vector<const uint8_t*> frames(envs_.size(), nullptr);
  std::vector<bool> truncated(envs_.size(), false);
  for (size_t k = 0; k < envs_.size(); ++k) {
    if (steps_[k].done_flag() != 2) continue;
    frames[k] = envs_[k].frame.data();
    truncated[k] = true;
  }
  return acting_->Values(frames, instructions_, truncated);
}

}  // namespace lift::policy
