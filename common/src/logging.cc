#include "lift/common/logging.h"

#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <vector>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include "lift/common/check.h"

namespace lift {
namespace {

std::mutex g_mutex;
std::string g_name = "lift.0";

spdlog::level::level_enum ParseLevel(const std::string& name) {
  auto level = spdlog::level::from_str(name);
  // from_str maps unknown names to "off"; only accept "off" when asked.
  if (level == spdlog::level::off && name != "off") {
    throw std::invalid_argument("unknown log level '" + name + "' (trace, debug, info, warn, error, critical, off)");
  }
  return level;
}

}  // namespace

void InitLogging(const LogOptions& options) {
  std::string level_name = options.level;
  if (level_name.empty()) {
    const char* env = std::getenv("LIFT_LOG_LEVEL");
    level_name = env != nullptr && *env != '\0' ? env : "info";
  }
  const auto level = ParseLevel(level_name);
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!options.file.empty()) {
    sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(options.file));
  }
  std::lock_guard<std::mutex> lock(g_mutex);
  g_name = options.role + "." + std::to_string(options.id);
  auto logger = std::make_shared<spdlog::logger>(g_name, sinks.begin(), sinks.end());
  logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%L%$ [%n] pid=%P tid=%t %v");
  logger->set_level(level);
  logger->flush_on(spdlog::level::warn);
  spdlog::drop_all();
  spdlog::set_default_logger(logger);
  spdlog::flush_every(std::chrono::seconds(2));
}

std::shared_ptr<spdlog::logger> Log() { return spdlog::default_logger(); }

std::shared_ptr<spdlog::logger> Log(const std::string& component) {
  std::lock_guard<std::mutex> lock(g_mutex);
  const std::string name = g_name + "/" + component;
  if (auto existing = spdlog::get(name)) return existing;
  auto parent = spdlog::default_logger();
  auto child = std::make_shared<spdlog::logger>(name, parent->sinks().begin(), parent->sinks().end());
  child->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%L%$ [%n] pid=%P tid=%t %v");
  child->set_level(parent->level());
  child->flush_on(spdlog::level::warn);
  spdlog::register_logger(child);
  return child;
}

namespace internal {
void CheckFailed(const char* condition, const char* file, int line, const std::string& message) {
  Log()->critical("CHECK failed: {} at {}:{} {}", condition, file, line, message);
  Log()->flush();
  std::abort();
}
}  // namespace internal

}  // namespace lift
