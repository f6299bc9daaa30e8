// lift-prior: the behaviour prior. `train` clones task-agnostic scripted play
// into a policy checkpoint, `eval` runs a checkpoint in the world (the
// "prior only" success table), `bench-act` measures acting cost per env-step.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <random>

#include <torch/torch.h>

#include "lift/common/cli.h"
#include "lift/common/compute_threads.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/metrics.h"
#include "lift/eval/evaluator.h"
#include "lift/eval/net_policy.h"
#include "lift/eval/tasks.h"
#include "lift/policy/config_check.h"
#include "lift/policy/policy.h"
#include "lift/policy/prior.h"
#include "lift/world/action.h"
#include "run_config.pb.h"

namespace {

lift::world::WorldOptions WorldFromConfig(const lift::config::RunConfig& cfg) {
  lift::world::WorldOptions w;
  w.height = int(cfg.world().height());
  w.width = int(cfg.world().width());
  w.max_steps = int(cfg.world().max_steps());
  return w;
}

void CheckSizes(const lift::config::RunConfig& cfg, const lift::ConfigSource& source) {
  const auto& p = cfg.learner().policy();
  if (p.height() != cfg.world().height() || p.width() != cfg.world().width()) {
    throw lift::ConfigError(source.Where("learner.policy.height"),
                            "policy input " + std::to_string(p.height()) + "x" + std::to_string(p.width()) +
                                " must equal world frames " + std::to_string(cfg.world().height()) + "x" +
                                std::to_string(cfg.world().width()));
  }
}

int Train(const lift::config::RunConfig& cfg, const std::string& out) {
  auto log = lift::Log();
  const auto& pc = cfg.learner().prior();
  const auto t0 = std::chrono::steady_clock::now();
  log->info("generating {} scripted play episodes ({}x{}, {} steps max, {} threads)", pc.episodes(),
            cfg.world().height(), cfg.world().width(), cfg.world().max_steps(), cfg.torch_threads());
  auto data = lift::policy::GeneratePlayData(pc, WorldFromConfig(cfg), int(cfg.torch_threads()));
  const double gen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log->info("play data: {} episodes, {} steps in {:.1f} s", data.actions.size(), data.steps(), gen_s);
  // The prior is the cloned behaviour whatever the run's ablation flag:
  // no_prior only tells the learner not to start from it.
  auto prior_cfg = cfg.learner().policy();
  prior_cfg.clear_no_prior();
  lift::policy::PolicyNet net(prior_cfg);
  lift::MetricsWriter metrics(cfg.run_dir() + "/prior", "prior");
  const auto entropy = lift::policy::MarginalActionEntropy(data);
  double mean_entropy = 0;
  std::string per_head;
  for (size_t h = 0; h < entropy.size(); ++h) {
    mean_entropy += entropy[h] / double(entropy.size());
    per_head += fmt::format("{}{} {:.3f}", h ? ", " : "", lift::world::ActionHeadNames()[h], entropy[h]);
  }
  log->info("marginal action entropy (the loss of a prior blind to its frames): mean {:.4f} ({})", mean_entropy,
            per_head);
  const std::string state_dir = out + ".train";
  auto stats = lift::policy::TrainPrior(net, data, pc, &metrics, state_dir, lift::policy::PriorFingerprint(cfg));
  log->info(
      "behaviour cloning: {} steps{} in {:.1f} s, loss {:.4f} -> {:.4f} ({:.2f}x the marginal "
      "entropy {:.4f}), accuracy {:.3f}{}",
      stats.steps, stats.resumed_at ? fmt::format(" (resumed at {})", stats.resumed_at) : "", stats.seconds,
      stats.first_loss, stats.last_loss, stats.last_loss / std::max(mean_entropy, 1e-9), mean_entropy,
      stats.last_accuracy, stats.budget_stopped ? " (time budget)" : "");
  char buf[64];
  std::map<std::string, std::string> meta;
  meta["trained_by"] = "lift-prior train";
  meta["play_episodes"] = std::to_string(data.actions.size());
  meta["play_steps"] = std::to_string(data.steps());
  meta["bc_steps"] = std::to_string(stats.steps);
  std::snprintf(buf, sizeof(buf), "%.6f", stats.last_loss);
  meta["bc_final_loss"] = buf;
  std::snprintf(buf, sizeof(buf), "%.6f", mean_entropy);
  meta["bc_marginal_entropy"] = buf;
  auto blob = lift::policy::EncodePolicy(net, meta);
  lift::WriteBlobFile(out, blob);
  std::filesystem::remove_all(state_dir);  // done: nothing left to resume
  log->info("wrote prior {} ({} bytes, content hash {}); total {:.1f} s", out, blob.bytes.size(),
            lift::HashHex(blob.content_hash),
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return 0;
}

// The prior alone on the 8 target tasks through the one evaluator
// (lift::eval::Evaluate, as `lift-eval --policy prior`): the evaluation
// world seeds of eval.seed, adapters at g = 0, no instruction.
int Eval(const lift::config::RunConfig& cfg, const std::string& model, int episodes, int envs, bool argmax) {
  const auto tasks = lift::eval::DefaultTasks();
  const auto probe = lift::eval::LoadPolicyCheckpoint(model);
  lift::eval::EvalOptions o;
  o.episodes = episodes;
  o.parallel_envs = envs;
  o.seed = cfg.eval().seed();
  o.world = WorldFromConfig(cfg);
  o.progress = false;
  lift::Log()->info("evaluating {} on {} tasks x {} episodes ({} envs, {}, eval.seed {})", model, tasks.size(),
                    episodes, envs, argmax ? "argmax" : "sampled", o.seed);
  const auto run = lift::eval::Evaluate(
      lift::eval::NetPolicyFactory(model, lift::eval::ZeroEmbeddings(tasks, probe.net->instruction_dim()), !argmax,
                                   o.seed, /*reset_adapters=*/true),
      tasks, o);
  std::printf("%-14s %9s %7s %8s\n", "task", "success", "rate", "length");
  for (const auto& t : run.tasks) {
    std::printf("%-14s %4d/%-4d %7.2f %8.1f\n", t.task.c_str(), t.successes, t.episodes, t.rate(), t.mean_steps);
  }
  std::printf("%-14s %9s %7.3f\n", "mean", "", run.mean());
  std::printf("%lld env steps in %.1f s (%.0f steps/s)\n", static_cast<long long>(run.env_steps), run.seconds,
              run.env_steps / std::max(run.seconds, 1e-9));
  return 0;
}

int BenchAct(const lift::config::RunConfig& cfg, const std::string& model, const std::vector<int>& env_counts,
             int steps) {
  lift::policy::PolicyNet net(cfg.learner().policy());
  if (!model.empty()) {
    auto loaded = lift::policy::LoadPolicy(model);
    if (!loaded.ok()) throw std::runtime_error(loaded.status().ToString());
    net = *loaded;
  }
  const auto& pc = net->config();
  std::mt19937 rng(1);
  std::printf("acting cost (policy hidden %u, layers %u, context %u, %ux%u, cnn_width %u, %d torch threads)\n",
              pc.hidden(), pc.layers(), pc.context(), pc.height(), pc.width(), pc.cnn_width(), lift::ComputeThreads());
  std::printf("%6s %12s %16s %20s\n", "envs", "ms/step", "ms/env-step", "cpu ms/env-step");
  for (int k : env_counts) {
    lift::policy::ActingPolicy acting(net, k);
    std::vector<std::vector<uint8_t>> frames(k, std::vector<uint8_t>(size_t(pc.height()) * pc.width() * 3));
    for (auto& f : frames)
      for (auto& b : f) b = uint8_t(rng());
    std::vector<const uint8_t*> ptrs;
    for (auto& f : frames) ptrs.push_back(f.data());
    auto tau = torch::zeros({k, net->instruction_dim()});
    std::vector<bool> active(k, true);
    for (int i = 0; i < 20; ++i) acting.Act(ptrs, tau, active, true, i);  // warm-up, fills memory
    // Wall time and process CPU time (the latter is robust to other
    // processes sharing the cores), median of 3.
    std::vector<double> runs, cpu;
    for (int r = 0; r < 3; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const std::clock_t c0 = std::clock();
      for (int i = 0; i < steps; ++i) acting.Act(ptrs, tau, active, true, 1000 + i);
      cpu.push_back(1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC / steps);
      runs.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / steps);
    }
    std::sort(runs.begin(), runs.end());
    std::sort(cpu.begin(), cpu.end());
    std::printf("%6d %12.3f %16.3f %20.3f\n", k, runs[1], runs[1] / k, cpu[1] / k);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return lift::RunMain("prior", [&]() -> int {
    CLI::App app{"lift-prior: behaviour prior by cloning task-agnostic scripted play"};
    app.fallthrough();
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    std::string out, model;
    int episodes = 0, envs = 8, steps = 200;
    bool argmax = false;
    std::vector<int> env_counts = {1, 4, 8};
    auto* train = app.add_subcommand("train", "clone scripted play into a prior checkpoint");
    train->add_option("--out", out, "output checkpoint (policy blob)")->required();
    auto* eval = app.add_subcommand("eval", "success per setup of a checkpoint in the world");
    eval->add_option("--model", model, "policy checkpoint")->required();
    eval->add_option("--episodes", episodes, "episodes per setup (default learner.prior.eval_episodes)");
    eval->add_option("--envs", envs, "environments stepped together");
    eval->add_flag("--argmax", argmax, "greedy actions (default: sampled, as the paper)");
    auto* bench = app.add_subcommand("bench-act", "acting cost per env-step");
    bench->add_option("--model", model, "policy checkpoint (default: untrained learner.policy)");
    bench->add_option("--envs", env_counts, "env counts to measure");
    bench->add_option("--steps", steps, "steps per measurement");
    auto* fingerprint = app.add_subcommand(
        "fingerprint",
        "print the cache key of the prior the config defines (learner.policy, learner.prior, world size)");
    app.require_subcommand(0, 1);
    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      lift::PrintConfigFields();
      return 0;
    }
    if (app.get_subcommands().empty()) {
      std::cerr << app.help();
      return lift::kExitUsage;
    }
    lift::InitLogging({"prior", flags.id, flags.log_level, ""});
    lift::config::RunConfig cfg;
    auto source = lift::LoadRunConfig(flags, &cfg);
    lift::policy::ThrowIfInvalid(lift::policy::ValidatePolicyConfig(cfg.learner().policy()), source, "learner.policy");
    lift::policy::ThrowIfInvalid(lift::policy::ValidatePriorConfig(cfg.learner().prior()), source, "learner.prior");
    CheckSizes(cfg, source);
    if (*fingerprint) {
      std::printf("%s\n", lift::policy::PriorFingerprint(cfg).c_str());
      return lift::kExitOk;
    }
    lift::SetComputeThreads(int(cfg.torch_threads()));
    if (*train) return Train(cfg, out);
    if (*eval) {
      if (episodes <= 0) episodes = int(cfg.learner().prior().eval_episodes());
      return Eval(cfg, model, episodes, envs, argmax);
    }
    return BenchAct(cfg, model, env_counts, steps);
  });
}
