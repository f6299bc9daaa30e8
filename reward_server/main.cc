// lift-reward: the batched reward server of one shard (docs/reward.md).
#include <chrono>
#include <filesystem>

#include <torch/torch.h>

#include "lift/common/cli.h"
#include "lift/common/compute_threads.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/process.h"
#include "lift/common/stop.h"
#include "lift/common/time.h"
#include "lift/dds/participant.h"
#include "lift/dds/status_publisher.h"
#include "lift/reward/mineclip.h"
#include "lift/reward/server.h"
#include "run_config.pb.h"

int main(int argc, char** argv) {
  return lift::RunMain("reward", [&]() -> int {
    CLI::App app{"lift-reward: scores trajectory segments of one shard with the video-text model"};
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    std::string model_path;
    app.add_option("--model", model_path, "video-text model checkpoint (overrides reward.model_path)");
    std::string device;
    app.add_option("--device", device,
                   "MineCLIP device: cpu, cuda or cuda:N (overrides reward.mineclip.device; needs a CUDA "
                   "libtorch)");
    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }
    lift::config::RunConfig cfg;
    const lift::ConfigSource source = lift::LoadRunConfig(flags, &cfg);
    if (!model_path.empty()) cfg.mutable_reward()->set_model_path(model_path);
    lift::reward::ValidateServerConfig(cfg, source);
    const bool mineclip = cfg.reward().model() == lift::config::MINECLIP;
    if (device.empty()) device = cfg.reward().mineclip().device();
    if (!mineclip && !device.empty() && device != "cpu") {
      throw lift::ConfigError("--device", "only reward.model MINECLIP runs off the CPU");
    }
    try {
      lift::reward::ParseTorchDevice(device);
    } catch (const std::invalid_argument& e) {
      throw lift::ConfigError("--device", e.what());
    }
    if (flags.id < 0 || static_cast<uint32_t>(flags.id) >= cfg.reward_shards()) {
      throw lift::ConfigError("--id", "shard " + std::to_string(flags.id) + " outside 0.." +
                                          std::to_string(cfg.reward_shards() - 1) + " (reward_shards)");
    }
    // Before any thread starts: threads inherit it.
    const lift::Status nice = lift::SetNiceness(static_cast<int>(cfg.reward().server().niceness()));
    lift::InitLogging({"reward", flags.id, flags.log_level, ""});
    lift::LogNiceness(nice, "reward.server.niceness", static_cast<int>(cfg.reward().server().niceness()));
    lift::reward::ValidateRewardModelConfig(cfg, source);
    lift::SetComputeThreads(static_cast<int>(cfg.torch_threads()));
    model_path = cfg.reward().model_path();
    if (model_path.empty()) {
      model_path = (std::filesystem::path(cfg.run_dir()).parent_path() / "models" / "vlm.pt").string();
    }
    if (!std::filesystem::exists(model_path)) {
      throw std::runtime_error("no video-text model at '" + model_path + "': train one with `lift-vlm train --out " +
                               model_path + "` or set reward.model_path");
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto model = lift::reward::LoadRewardModel(model_path, cfg.reward(), mineclip ? device : "cpu");
    lift::Log()->info("loaded {} from {} on {} in {:.1f} s (logit scale {:.2f}, hash {})", model->name(), model_path,
                      mineclip ? device : "cpu",
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), model->LogitScale(),
                      lift::HashHex(model->content_hash()));
    lift::InstallStopSignals();
    auto participant = lift::dds::MakeParticipant({cfg.dds().domain(), cfg.dds().cyclone_config()});
    lift::dds::RefuseIfTwin(participant, cfg.run_id(), "reward", static_cast<uint32_t>(flags.id),
                            lift::FromSeconds(cfg.dds().status_period_s()));
    lift::reward::RewardServer server(participant, cfg, static_cast<uint32_t>(flags.id), std::move(model));
    server.Run(lift::ProcessStop());
    return lift::kExitOk;
  });
}
