// lift-reward: the batched reward server of one shard (docs/reward.md).
#include <filesystem>

#include <torch/torch.h>

#include "lift/common/cli.h"
#include "lift/common/logging.h"
#include "lift/common/stop.h"
#include "lift/dds/participant.h"
#include "lift/reward/server.h"
#include "run_config.pb.h"

int main(int argc, char** argv) {
  return lift::RunMain("reward", [&]() -> int {
    CLI::App app{"lift-reward: scores trajectory segments of one shard with the video-text model"};
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    std::string model_path;
    app.add_option("--model", model_path, "video-text model checkpoint (overrides reward.model_path)");
    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }
    lift::config::RunConfig cfg;
    const lift::ConfigSource source = lift::LoadRunConfig(flags, &cfg);
    lift::reward::ValidateServerConfig(cfg, source);
    if (flags.id < 0 || static_cast<uint32_t>(flags.id) >= cfg.reward_shards()) {
      throw lift::ConfigError("--id", "shard " + std::to_string(flags.id) + " outside 0.." +
                                          std::to_string(cfg.reward_shards() - 1) +
                                          " (reward_shards)");
    }
    lift::InitLogging({"reward", flags.id, flags.log_level, ""});
    torch::set_num_threads(static_cast<int>(cfg.torch_threads()));
    if (model_path.empty()) model_path = cfg.reward().model_path();
    if (model_path.empty()) {
      model_path = (std::filesystem::path(cfg.run_dir()).parent_path() / "models" / "vlm.pt").string();
    }
    if (!std::filesystem::exists(model_path)) {
      throw std::runtime_error("no video-text model at '" + model_path +
                               "': train one with `lift-vlm train --out " + model_path +
                               "` or set reward.model_path");
    }
    auto model = lift::reward::LoadRewardModel(model_path, cfg.reward());
    lift::Log()->info("loaded {} from {} (logit scale {:.2f})", model->name(), model_path,
                      model->LogitScale());
    lift::InstallStopSignals();
    auto participant = lift::dds::MakeParticipant({cfg.dds().domain(), cfg.dds().cyclone_config()});
    lift::reward::RewardServer server(participant, cfg, static_cast<uint32_t>(flags.id),
                                      std::move(model));
    server.Run(lift::ProcessStop());
    return lift::kExitOk;
  });
}
