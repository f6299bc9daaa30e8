#include "lift/reward/stabilization_config.h"

#include <cmath>

namespace lift::reward {

StabilizationOptions StabilizationFromConfig(const config::StabilizationConfig& c, const ConfigSource& source,
                                             const std::string& path) {
  if (c.window() < 1 || c.window() > 100000) {
    throw ConfigError(source.Where(path + ".window"), "must be in 1..100000");
  }
  if (!std::isfinite(c.a()) || c.a() < 0) throw ConfigError(source.Where(path + ".a"), "must be finite and >= 0");
  if (!std::isfinite(c.b())) throw ConfigError(source.Where(path + ".b"), "must be finite");
  StabilizationOptions o;
  o.a = c.a();
  o.b = c.b();
  o.window = static_cast<int>(c.window());
  o.enabled = c.enabled();
  return o;
}

}  // namespace lift::reward
