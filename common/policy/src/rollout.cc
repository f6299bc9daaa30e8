#include "lift/policy/rollout.h"

#include <stdexcept>
#include <string>

#include "lift/common/check.h"

namespace lift::policy {

namespace {

std::unique_ptr<lift::world::Environments> Embedded(const RolloutOptions& options) {
  if (options.num_envs < 1) throw std::invalid_argument("rollout: num_envs must be >= 1");
  if (Status s = options.world.Validate(); !s.ok()) throw std::invalid_argument("rollout: world: " + s.message());
  return std::make_unique<lift::world::EmbeddedEnvironments>(options.num_envs, options.world);
}

}  // namespace

BatchedRollout::BatchedRollout(PolicyNet net, const RolloutOptions& options)
    : BatchedRollout(std::move(net), options, Embedded(options)) {}

BatchedRollout::BatchedRollout(PolicyNet net, const RolloutOptions& options,
                               std::unique_ptr<lift::world::Environments> environments)
    : options_(options), environments_(std::move(environments)) {
  if (!environments_) throw std::invalid_argument("rollout: no environments");
  if (environments_->num_envs() != options.num_envs || environments_->height() != options.world.height ||
      environments_->width() != options.world.width) {
    throw std::invalid_argument("rollout: " + environments_->Name() + " environments are " +
                                std::to_string(environments_->num_envs()) + " of " +
                                std::to_string(environments_->height()) + "x" + std::to_string(environments_->width()) +
                                ", the options say " + std::to_string(options.num_envs) + " of " +
                                std::to_string(options.world.height) + "x" + std::to_string(options.world.width));
  }
  active_.assign(static_cast<size_t>(options.num_envs), false);
  steps_.resize(active_.size());
  if (net) SetNet(std::move(net));
}

const lift::world::World& BatchedRollout::world(int env) const {
  const lift::world::World* w = environments_->world(static_cast<int>(Index(env)));
  LIFT_CHECK_MSG(w != nullptr, "BatchedRollout::world on " << environments_->Name() << " environments");
  return *w;
}

void BatchedRollout::CheckNet(const PolicyNet& net) const {
  const auto& pc = net->config();
  if (static_cast<int>(pc.height()) != options_.world.height || static_cast<int>(pc.width()) != options_.world.width) {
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
  active_.assign(active_.size(), false);
}

size_t BatchedRollout::Index(int env) const {
  LIFT_CHECK_MSG(env >= 0 && env < num_envs(), "env " << env << " of " << num_envs());
  return static_cast<size_t>(env);
}

int BatchedRollout::num_active() const {
  int n = 0;
  for (bool a : active_) n += a ? 1 : 0;
  return n;
}

void BatchedRollout::Begin(int env, lift::world::Setup setup, uint32_t world_seed, uint64_t episode_seed,
                           const std::vector<float>& instruction) {
  const size_t e = Index(env);
  if (acting_) {
    if (static_cast<int64_t>(instruction.size()) != instructions_.size(1)) {
      throw std::invalid_argument("rollout: instruction of " + std::to_string(instruction.size()) +
                                  " floats, the policy wants " + std::to_string(instructions_.size(1)));
    }
    instructions_[env].copy_(torch::from_blob(const_cast<float*>(instruction.data()),
                                              {static_cast<int64_t>(instruction.size())}, torch::kFloat32));
    acting_->ResetEnv(env);
  }
  environments_->Reset(env, setup, world_seed, episode_seed);
  active_[e] = true;
}

void BatchedRollout::End(int env) { active_[Index(env)] = false; }

const std::vector<EnvStep>& BatchedRollout::Step(const SampleSeeds& seeds) {
  LIFT_CHECK_MSG(acting_ != nullptr, "BatchedRollout::Step(seeds) without a net");
  std::vector<const uint8_t*> frames(active_.size(), nullptr);
  for (size_t k = 0; k < active_.size(); ++k) {
    if (active_[k]) frames[k] = environments_->frame(static_cast<int>(k));
  }
  const ActingPolicy::Step step = acting_->Act(frames, instructions_, active_, options_.sample, seeds);
  return StepWorlds(step.actions, &step.log_probs, &step.values);
}

const std::vector<EnvStep>& BatchedRollout::Step(const std::vector<uint16_t>& actions) {
  LIFT_CHECK_MSG(actions.size() == active_.size(), actions.size() << " actions for " << active_.size() << " envs");
  return StepWorlds(actions, nullptr, nullptr);
}

const std::vector<EnvStep>& BatchedRollout::StepWorlds(const std::vector<uint16_t>& actions,
                                                       const std::vector<float>* log_probs,
                                                       const std::vector<float>* values) {
  environments_->Step(actions, active_, &outcomes_);
  for (size_t k = 0; k < active_.size(); ++k) {
    EnvStep& s = steps_[k];
    s = EnvStep{};
    if (!active_[k]) continue;
    const lift::world::EnvOutcome& o = outcomes_[k];
    if (o.failed || !o.stepped) {
      s.failed = true;
      active_[k] = false;  // the episode is lost; the env waits for Begin
      continue;
    }
    s.stepped = true;
    s.action = actions[k];
    s.log_prob = log_probs ? (*log_probs)[k] : 0.f;
    s.value = values ? (*values)[k] : 0.f;
    s.terminal = o.terminal;
    s.truncated = o.truncated;
    s.events.swap(outcomes_[k].events);
    if (s.ended()) active_[k] = false;  // the world is closed until Reset
  }
  return steps_;
}

std::vector<float> BatchedRollout::TruncatedValues() {
  LIFT_CHECK_MSG(acting_ != nullptr, "BatchedRollout::TruncatedValues without a net");
  std::vector<const uint8_t*> frames(active_.size(), nullptr);
  std::vector<bool> truncated(active_.size(), false);
  for (size_t k = 0; k < active_.size(); ++k) {
    if (steps_[k].done_flag() != 2) continue;
    frames[k] = environments_->frame(static_cast<int>(k));
    truncated[k] = true;
  }
  return acting_->Values(frames, instructions_, truncated);
}

}  // namespace lift::policy
