// lift-apt: tools of the APT baselines.
//   lift-apt train-vae --config FILE [--out PATH]   trains the `apt` VAE on
//   task-agnostic rollouts and writes it to apt.vae_path (or --out).
#include <torch/torch.h>

#include "lift/apt/intrinsic_reward.h"
#include "lift/apt/vae.h"
#include "lift/common/cli.h"
#include "lift/common/files.h"
#include "lift/common/logging.h"
#include "lift/common/progress.h"
#include "run_config.pb.h"

#include <filesystem>

int main(int argc, char** argv) {
  return lift::RunMain("apt", [&]() -> int {
    CLI::App app{"lift-apt: tools of the APT baselines (see docs/evaluation.md)"};
    app.require_subcommand(1);
    lift::CommonFlags flags;
    std::string out;
    auto* train = app.add_subcommand("train-vae", "train the apt VAE on task-agnostic rollouts");
    lift::AddCommonFlags(*train, &flags);
    train->add_option("--out", out, "output file (default: apt.vae_path or <run_dir>/../models/apt_vae.blob)");
    LIFT_PARSE_CLI(app, argc, argv);
    lift::InitLogging({"apt", flags.id, flags.log_level, ""});
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }
    lift::config::RunConfig cfg;
    auto source = lift::LoadRunConfig(flags, &cfg);
    lift::apt::ValidateAptConfig(cfg, &source);
    torch::set_num_threads(static_cast<int>(cfg.torch_threads()));
    const auto& v = cfg.apt().vae();
    if (v.rollout_policy() != "play") {
      throw lift::ConfigError(source.Where("apt.vae.rollout_policy"),
                              "only \"play\" rollouts are implemented in this build");
    }
    if (out.empty()) out = lift::apt::VaePath(cfg);
    lift::apt::RolloutOptions ro;
    ro.rollouts = static_cast<int>(v.rollouts());
    ro.frame_stride = static_cast<int>(v.frame_stride());
    ro.height = static_cast<int>(cfg.world().height());
    ro.width = static_cast<int>(cfg.world().width());
    ro.max_steps = static_cast<int>(cfg.world().max_steps());
    ro.training_seed = static_cast<int>(cfg.world().training_seed());
    ro.seed = v.seed();
    lift::Log()->info("collecting {} play rollouts ({}x{}, every {}th frame)", ro.rollouts, ro.height,
                      ro.width, ro.frame_stride);
    auto frames = lift::apt::CollectPlayFrames(ro);
    lift::Log()->info("{} frames; training VAE (base {} latent {}x{}x{}) for {} epochs", frames.size(0),
                      v.base_channels(), v.latent_channels(), v.input_size() / 16, v.input_size() / 16,
                      v.epochs());
    lift::apt::Vae vae(v);
    lift::Progress progress("vae", v.epochs(), "epoch", std::chrono::milliseconds(0));
    auto stats = lift::apt::TrainVae(vae, frames, [&](int epoch, const lift::apt::VaeTrainStats& s) {
      progress.Update(epoch + 1, "loss=" + std::to_string(s.epoch_loss.back()) +
                                     " mse=" + std::to_string(s.epoch_reconstruction.back()));
    });
    const auto parent = std::filesystem::path(out).parent_path();
    if (!parent.empty()) lift::MakeDirs(parent.string());
    lift::apt::SaveVae(vae, out);
    lift::Log()->info("VAE written to {}: loss {:.5f} -> {:.5f} in {:.1f} s", out, stats.initial_loss,
                      stats.final_loss, stats.seconds);
    return lift::kExitOk;
  });
}
