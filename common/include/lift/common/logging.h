// Process-wide logging with spdlog. Every line carries the role and the
// instance id ("[actor.3]"), time, level, pid and tid.
//
// main() calls InitLogging once; libraries call Log() / Log("sub") and never
// configure sinks. The level comes from --log-level, else LIFT_LOG_LEVEL,
// else "info".
#pragma once

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace lift {

struct LogOptions {
  std::string role = "lift";  // "actor", "learner", "reward", "proposer", ...
  int id = 0;                 // instance id (actor id, shard number)
  std::string level;          // "", "trace", "debug", "info", "warn", "error"
  std::string file;           // also log to this file when non-empty
};

// Installs the default logger "<role>.<id>". Safe to call again (replaces).
// Throws std::invalid_argument on an unknown level name.
void InitLogging(const LogOptions& options);

// The process logger, or a child "<role>.<id>/<component>" sharing its sinks.
std::shared_ptr<spdlog::logger> Log();
std::shared_ptr<spdlog::logger> Log(const std::string& component);

}  // namespace lift
