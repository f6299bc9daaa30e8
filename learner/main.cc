// lift-learner --config FILE [--resume]: the PPO learner process.
// lift-learner bench-local --config FILE: the same models in one process
// with no DDS (the end-to-end benchmark's reference). See docs/training.md.
#include <torch/torch.h>

#include "lift/common/cli.h"
#include "lift/common/compute_threads.h"
#include "lift/common/logging.h"
#include "lift/learner/bench_local.h"
#include "lift/learner/learner.h"
#include "run_config.pb.h"

int main(int argc, char** argv) {
  return lift::RunMain("learner", [&]() -> int {
    CLI::App app{"lift-learner: PPO learner (joins trajectories and rewards, trains, publishes weights)"};
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    bool resume = false;
    app.add_flag("--resume", resume, "continue from the latest checkpoint of the run (if any)");
    auto* bench = app.add_subcommand("bench-local", "single-process loop (worlds, policy, reward model, PPO), no DDS");
    lift::learner::BenchLocalOptions bench_options;
    bench->add_option("--reward-model", bench_options.reward_model_path,
                      "video-text model checkpoint (default: reward.model_path or <run_dir>/../models/vlm.pt)");
    bench->add_option("--envs", bench_options.num_envs,
                      "environments stepped together (default: num_actors * actor.envs_per_actor)");
    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }
    lift::config::RunConfig cfg;
    const lift::ConfigSource source = lift::LoadRunConfig(flags, &cfg);
    lift::learner::ValidateLearnerConfig(cfg, source);
    lift::InitLogging({"learner", flags.id, flags.log_level, ""});
    lift::SetComputeThreads(static_cast<int>(cfg.torch_threads()));
    lift::InstallStopSignals();
    if (bench->parsed()) {
      const auto r = lift::learner::RunBenchLocal(cfg, bench_options);
      return r.iterations > 0 ? lift::kExitOk : lift::kExitFailure;
    }
    lift::learner::Learner learner(cfg, {resume});
    const auto result = learner.Run();
    lift::Log()->info("done: iteration {}, version {}", result.iterations, result.policy_version);
    return lift::kExitOk;
  });
}
