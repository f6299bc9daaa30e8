#include "lift/common/cli.h"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <regex>

#include "lift/common/logging.h"
#include "lift/common/version.h"
#include "run_config.pb.h"

namespace lift {

void AddCommonFlags(CLI::App& app, CommonFlags* flags) {
  app.add_option("--config", flags->config_path, "run configuration (protobuf text format)");
  // One value per --set, so positional arguments after it stay positional.
  app.add_option("--set", flags->overrides, "override a config field, e.g. --set learner.iterations=3 (repeatable)")
      ->allow_extra_args(false);
  app.add_option("--log-level", flags->log_level, "trace|debug|info|warn|error (default: $LIFT_LOG_LEVEL or info)");
  app.add_option("--id", flags->id, "instance id (actor id, reward shard)");
  app.add_flag("--help-config", flags->help_config, "list every config field with its default");
  app.set_version_flag("--version", std::string("lift ") + LIFT_VERSION);
}

void ValidateRunConfigCommon(const config::RunConfig& cfg, const ConfigSource& source) {
  static const std::regex kRunId("[A-Za-z0-9_-]{1,48}");
  if (!std::regex_match(cfg.run_id(), kRunId)) {
    throw ConfigError(source.Where("run_id"), "run_id '" + cfg.run_id() + "' must match [A-Za-z0-9_-]{1,48}");
  }
  if (cfg.reward_shards() < 1 || cfg.reward_shards() > 64) {
    throw ConfigError(source.Where("reward_shards"), "reward_shards must be in 1..64");
  }
  if (cfg.num_actors() < 1 || cfg.num_actors() > 256) {
    throw ConfigError(source.Where("num_actors"), "num_actors must be in 1..256");
  }
  if (cfg.torch_threads() < 1 || cfg.torch_threads() > 64) {
    throw ConfigError(source.Where("torch_threads"), "torch_threads must be in 1..64");
  }
  if (cfg.dds().domain() > 232) {
    throw ConfigError(source.Where("dds.domain"), "dds.domain must be in 0..232");
  }
  if (cfg.dds().startup_deadline_s() <= 0) {
    throw ConfigError(source.Where("dds.startup_deadline_s"), "must be > 0");
  }
  if (cfg.dds().status_period_s() <= 0) {
    throw ConfigError(source.Where("dds.status_period_s"), "must be > 0");
  }
  if (cfg.run_dir().empty()) throw ConfigError(source.Where("run_dir"), "must not be empty");
}

ConfigSource LoadRunConfig(const CommonFlags& flags, config::RunConfig* cfg) {
  ConfigSource source = LoadTextConfig(flags.config_path, flags.overrides, cfg);
  ValidateRunConfigCommon(*cfg, source);
  return source;
}

void PrintConfigFields() {
  for (const std::string& line : ListConfigFields(config::RunConfig::descriptor())) {
    std::cout << "  " << line << "\n";
  }
}

int RunMain(const std::string& role, const std::function<int()>& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "lift-%s: config error: %s\n", role.c_str(), e.what());
    return kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "lift-%s: invalid argument: %s\n", role.c_str(), e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    Log()->critical("fatal: {}", e.what());
    Log()->flush();
    std::fprintf(stderr, "lift-%s: fatal: %s\n", role.c_str(), e.what());
    return kExitFailure;
  }
}

}  // namespace lift
