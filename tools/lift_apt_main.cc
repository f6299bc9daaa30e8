// lift-apt: tools of the APT baselines.
//   lift-apt train-vae --config FILE [--out PATH]   trains the `apt` VAE on
//   task-agnostic rollouts (apt.vae.rollout_policy: scripted "play", or the
//   behaviour "prior" at apt.vae.prior_path, as the paper) on the training
//   worlds and writes it to apt.vae_path (or --out).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "lift/apt/intrinsic_reward.h"
#include "lift/apt/vae.h"
#include "lift/common/cli.h"
#include "lift/common/compute_threads.h"
#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/progress.h"
#include "lift/policy/record.h"
#include "lift/world/setup.h"
#include "run_config.pb.h"

#include <filesystem>

namespace {

// Frames of the frozen prior acting in the training worlds (adapters at
// g = 0, zero instruction: the bare prior), every frame_stride-th frame of
// each environment, rollouts episodes spread over the 8 setups.
torch::Tensor CollectPriorFrames(const lift::apt::RolloutOptions& ro, const std::string& prior_path,
                                 int torch_threads) {
  auto loaded = lift::policy::LoadPolicy(prior_path);
  if (!loaded.ok()) throw std::runtime_error("apt.vae.prior_path " + prior_path + ": " + loaded.status().ToString());
  lift::policy::PolicyNet net = loaded.value();
  net->ResetAdapters();
  // Episodes spread over the 8 setups on the training seed's worlds, each to
  // its end (lift::policy::RecordRollouts); every frame_stride-th frame the
  // prior acted on is kept.
  const int per_setup = std::max(1, (ro.rollouts + lift::world::kNumSetups - 1) / lift::world::kNumSetups);
  std::vector<lift::policy::RecordJob> jobs;
  for (lift::world::Setup setup : lift::world::AllSetups()) {
    const auto& seeds = lift::world::TrainingWorldSeeds(ro.training_seed, setup);
    for (int e = 0; e < per_setup; ++e) {
      jobs.push_back({setup, seeds[size_t(e) % seeds.size()],
                      lift::Hash64("apt-prior/" + std::to_string(ro.seed) + "/" + lift::world::SetupName(setup) + "/" +
                                   std::to_string(e))});
    }
  }
  lift::world::WorldOptions world;
  world.height = ro.height;
  world.width = ro.width;
  world.max_steps = ro.max_steps;
  const auto t0 = std::chrono::steady_clock::now();
  const auto rollouts = lift::policy::RecordRollouts(net, jobs, world, /*num_envs=*/8, ro.seed);
  const size_t frame_bytes = size_t(ro.height) * ro.width * 3;
  std::vector<std::vector<uint8_t>> kept;
  int64_t steps = 0, successes = 0;
  for (const auto& r : rollouts) {
    for (int t = 0; t + 1 < r.num_frames; t += ro.frame_stride) {
      const uint8_t* f = r.frames.data() + size_t(t) * frame_bytes;
      kept.emplace_back(f, f + frame_bytes);
    }
    steps += r.num_frames - 1;
    successes += r.success ? 1 : 0;
  }
  lift::Log()->info(
      "prior rollouts: {} episodes, {} env steps in {:.1f} s ({} torch threads), {} succeeded", rollouts.size(), steps,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), torch_threads, successes);
  return lift::apt::StackFrames(kept, ro.height, ro.width);
}

}  // namespace

int main(int argc, char** argv) {
  return lift::RunMain("apt", [&]() -> int {
    CLI::App app{"lift-apt: tools of the APT baselines (see docs/evaluation.md)"};
    // Common flags (--config, --set, ...) before or after the subcommand,
    // as every other lift tool.
    app.require_subcommand(0, 1);
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    std::string out;
    auto* train = app.add_subcommand("train-vae", "train the apt VAE on task-agnostic rollouts");
    train->fallthrough();
    train->add_option("--out", out, "output file (default: apt.vae_path or <run_dir>/../models/apt_vae.blob)");
    LIFT_PARSE_CLI(app, argc, argv);
    lift::InitLogging({"apt", flags.id, flags.log_level, ""});
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }
    if (!*train) {
      std::fprintf(stderr, "%s\nlift-apt: a subcommand is required (train-vae)\n", app.help().c_str());
      return lift::kExitUsage;
    }
    lift::config::RunConfig cfg;
    auto source = lift::LoadRunConfig(flags, &cfg);
    lift::apt::ValidateAptConfig(cfg, &source);
    lift::SetComputeThreads(static_cast<int>(cfg.torch_threads()));
    const auto& v = cfg.apt().vae();
    if (out.empty()) out = lift::apt::VaePath(cfg);
    lift::apt::RolloutOptions ro;
    ro.rollouts = static_cast<int>(v.rollouts());
    ro.frame_stride = static_cast<int>(v.frame_stride());
    ro.height = static_cast<int>(cfg.world().height());
    ro.width = static_cast<int>(cfg.world().width());
    ro.max_steps = static_cast<int>(cfg.world().max_steps());
    ro.training_seed = static_cast<int>(cfg.world().training_seed());
    ro.seed = v.seed();
    lift::Log()->info("collecting {} {} rollouts ({}x{}, every {}th frame)", ro.rollouts, v.rollout_policy(), ro.height,
                      ro.width, ro.frame_stride);
    auto frames = v.rollout_policy() == "prior"
                      ? CollectPriorFrames(ro, v.prior_path(), static_cast<int>(cfg.torch_threads()))
                      : lift::apt::CollectPlayFrames(ro);
    lift::Log()->info("{} frames; training VAE (base {} latent {}x{}x{}) for {} epochs", frames.size(0),
                      v.base_channels(), v.latent_channels(), v.input_size() / 16, v.input_size() / 16, v.epochs());
    lift::apt::Vae vae(v);
    lift::Progress progress("vae", v.epochs(), "epoch", std::chrono::milliseconds(0));
    auto stats = lift::apt::TrainVae(vae, frames, [&](int epoch, const lift::apt::VaeTrainStats& s) {
      progress.Update(epoch + 1, "loss=" + std::to_string(s.epoch_loss.back()) +
                                     " mse=" + std::to_string(s.epoch_reconstruction.back()));
    });
    const auto parent = std::filesystem::path(out).parent_path();
    if (!parent.empty()) lift::MakeDirs(parent.string());
    lift::apt::SaveVae(vae, out);
    lift::Log()->info("VAE written to {}: loss {:.5f} -> {:.5f} in {:.1f} s", out, stats.initial_loss, stats.final_loss,
                      stats.seconds);
    return lift::kExitOk;
  });
}
