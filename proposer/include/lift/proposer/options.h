// The proposer's settings resolved from the run configuration
// (msgs/proposer_config.proto), and the configured backend.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "lift/common/config.h"
#include "lift/common/counters.h"
#include "lift/common/stop.h"
#include "lift/proposer/backend.h"
#include "lift/proposer/openai_client.h"
#include "lift/proposer/proposer.h"

namespace lift::config {
class RunConfig;
}

namespace lift::proposer {

struct ProposerSettings {
  std::string run_id;
  std::string run_dir;
  std::string cache_path;  // absolute or relative to the working directory
  std::string backend;     // "builtin" | "openai" | "file"
  std::string file_path;
  std::string on_unreachable;  // "fallback" | "exit"
  ProposerOptions proposer;
  BuiltinOptions builtin;
  OpenAiOptions openai;
  std::string api_key_env;
  bool prepublish = true;
  uint64_t precompute_episode_seed = 0;
  int queue_capacity = 1024;
  int workers = 1;
  // Training start states (lift::world).
  int training_seed = 1;
  std::vector<std::string> setups;  // empty = all 8
  int world_height = 64;
  int world_width = 64;
  int world_max_steps = 200;
};

// Validates and converts; throws ConfigError(source.Where("proposer.x"), ...).
// The API key is read from the environment variable named by api_key_env.
ProposerSettings SettingsFromConfig(const config::RunConfig& cfg, const ConfigSource& source);

// The configured backend. openai: runs the health check first; when the
// server is unreachable, logs an error and returns the builtin backend
// (on_unreachable "fallback"; counted "health_check_failed") or throws
// std::runtime_error ("exit"). file: throws when the file is unusable.
// A requested *stop (may be null) interrupts the health check: throws std::runtime_error.
std::unique_ptr<Backend> MakeBackend(const ProposerSettings& settings, Counters* counters,
                                     const StopToken* stop = nullptr);

}  // namespace lift::proposer
