// Command-line conventions shared by every lift binary.
//
//   int main(int argc, char** argv) {
//     return lift::RunMain("learner", [&]() -> int {
//       CLI::App app{"lift-learner: PPO learner"};
//       lift::CommonFlags flags;
//       lift::AddCommonFlags(app, &flags);
//       LIFT_PARSE_CLI(app, argc, argv);
//       lift::config::RunConfig cfg;
//       auto source = lift::LoadRunConfig(flags, &cfg);
//       ...
//     });
//   }
//
// Exit codes: 0 ok, 1 runtime failure, 2 bad command line or config
// (ConfigError: "file:line: reason").
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lift/common/config.h"

namespace lift {

namespace config {
class RunConfig;
}

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

struct CommonFlags {
  std::string config_path;             // --config FILE
  std::vector<std::string> overrides;  // --set a.b=value (repeatable)
  std::string log_level;               // --log-level (else $LIFT_LOG_LEVEL)
  int id = 0;                          // --id N (instance id: actor id, shard)
  bool help_config = false;            // --help-config: list every config field
};

// Adds --config, --set, --log-level, --id, --help-config and --version.
void AddCommonFlags(CLI::App& app, CommonFlags* flags);

// Loads the RunConfig named by --config with the --set overrides and checks
// the fields every process relies on. Throws ConfigError.
ConfigSource LoadRunConfig(const CommonFlags& flags, config::RunConfig* cfg);
// Checks run-level fields (run_id, shards, dds); throws ConfigError.
void ValidateRunConfigCommon(const config::RunConfig& cfg, const ConfigSource& source);

// Prints every RunConfig field with its default (for --help-config).
void PrintConfigFields();

// Stopping on SIGINT / SIGTERM: InstallStopSignals() and ProcessStop() in
// lift/common/stop.h, the one way every long-running process learns it
// should stop cleanly.

// Runs body, turning exceptions into exit codes with a clear message on
// stderr: ConfigError and CLI11 errors -> 2; anything else -> 1.
int RunMain(const std::string& role, const std::function<int()>& body);

}  // namespace lift

// Parses argv; on --help/--version/parse error returns from the enclosing
// function with CLI11's exit code (0 for --help, 2 for a bad flag).
#define LIFT_PARSE_CLI(app, argc, argv)      \
  do {                                       \
    try {                                    \
      (app).parse((argc), (argv));           \
    } catch (const CLI::CallForHelp& e) {    \
      return (app).exit(e);                  \
    } catch (const CLI::CallForAllHelp& e) { \
      return (app).exit(e);                  \
    } catch (const CLI::CallForVersion& e) { \
      return (app).exit(e);                  \
    } catch (const CLI::ParseError& e) {     \
      (app).exit(e);                         \
      return ::lift::kExitUsage;             \
    }                                        \
  } while (0)
