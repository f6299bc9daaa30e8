#include "lift/policy/evaluate.h"

#include <chrono>
#include <cstdio>
#include <deque>
#include <stdexcept>

#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/policy/rollout.h"

namespace lift::policy {

namespace {

struct Job {
  int setup_index;
  lift::world::Setup setup;
  uint32_t world_seed;
  uint64_t episode_seed;
};

}  // namespace

EvalResult EvaluateInWorld(PolicyNet net, const EvalOptions& options,
                           const std::function<std::vector<float>(lift::world::Setup)>& instruction) {
  if (options.episodes_per_setup < 1) throw std::invalid_argument("episodes_per_setup must be >= 1");
  if (options.num_envs < 1) throw std::invalid_argument("num_envs must be >= 1");
  if (Status s = options.world.Validate(); !s.ok()) throw std::invalid_argument(s.message());
  const auto start = std::chrono::steady_clock::now();
  const int k = options.num_envs;
  BatchedRollout envs(net, {k, options.world, options.sample});  // throws on a frame-size mismatch
  const int d = net->instruction_dim();
  EvalResult result;
  std::deque<Job> jobs;
  std::vector<std::vector<float>> embeddings;
  for (size_t i = 0; i < options.setups.size(); ++i) {
    const auto setup = options.setups[i];
    SetupResult r;
    r.setup = setup;
    result.per_setup.push_back(r);
    std::vector<float> emb = instruction(setup);
    if (int(emb.size()) != d) {
      throw std::invalid_argument("instruction for " + lift::world::SetupName(setup) + " has " +
                                  std::to_string(emb.size()) + " floats, policy wants " + std::to_string(d));
    }
    embeddings.push_back(std::move(emb));
    const auto seeds = options.training_seed > 0 ? lift::world::TrainingWorldSeeds(options.training_seed, setup)
                                                 : lift::world::EvaluationWorldSeeds(options.episodes_per_setup,
                                                                                     options.seed * 1000003ull + i);
    for (int e = 0; e < options.episodes_per_setup; ++e) {
      const uint64_t key[3] = {options.seed, uint64_t(i), uint64_t(e)};
      jobs.push_back({int(i), setup, seeds[size_t(e) % seeds.size()], lift::Hash64(key, sizeof(key))});
    }
  }
  std::vector<Job> running(k);
  std::vector<double> length_sum(options.setups.size(), 0);
  auto start_next = [&](int env) {
    if (jobs.empty()) return;
    running[env] = jobs.front();
    jobs.pop_front();
    const Job& j = running[env];
    envs.Begin(env, j.setup, j.world_seed, j.episode_seed, embeddings[j.setup_index]);
  };
  for (int env = 0; env < k; ++env) start_next(env);
  uint64_t tick = 0;
  while (envs.num_active() > 0) {
    for (int env = 0; env < k && options.on_frame; ++env) {
      if (envs.active(env)) options.on_frame(env, envs.frame(env));
    }
    const auto& steps = envs.Step(options.seed * 0x9E3779B97F4A7C15ull + tick++);
    for (int env = 0; env < k; ++env) {
      if (!steps[env].stepped) continue;
      ++result.env_steps;
      const Job& j = running[env];
      const bool success = envs.world(env).Success(j.setup);
      if (success || steps[env].ended()) {
        auto& sr = result.per_setup[j.setup_index];
        ++sr.episodes;
        sr.successes += success ? 1 : 0;
        length_sum[j.setup_index] += envs.world(env).step();
        envs.End(env);
        start_next(env);
      }
    }
  }
  double total = 0;
  for (size_t i = 0; i < result.per_setup.size(); ++i) {
    auto& sr = result.per_setup[i];
    sr.mean_length = sr.episodes ? length_sum[i] / sr.episodes : 0;
    total += sr.success_rate();
  }
  result.mean_success = result.per_setup.empty() ? 0 : total / result.per_setup.size();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::string FormatEvalTable(const EvalResult& result) {
  std::string out;
  char line[160];
  std::snprintf(line, sizeof(line), "%-14s %9s %7s %8s\n", "task", "success", "rate", "length");
  out += line;
  for (const auto& r : result.per_setup) {
    std::snprintf(line, sizeof(line), "%-14s %4d/%-4d %7.2f %8.1f\n", lift::world::SetupName(r.setup).c_str(),
                  r.successes, r.episodes, r.success_rate(), r.mean_length);
    out += line;
  }
  std::snprintf(line, sizeof(line), "%-14s %9s %7.3f\n", "mean", "", result.mean_success);
  out += line;
  return out;
}

}  // namespace lift::policy
