#include "lift/reward/stabilization.h"

#include <cmath>
#include <stdexcept>

namespace lift::reward {

std::string ValidateStabilization(const StabilizationOptions& options) {
  if (options.window < 1) return "window must be >= 1";
  if (!std::isfinite(options.a) || options.a < 0) return "a must be finite and >= 0";
  if (!std::isfinite(options.b)) return "b must be finite";
  return "";
}

EpisodeStabilizer::EpisodeStabilizer(const StabilizationOptions& options) : options_(options) {
  const std::string error = ValidateStabilization(options);
  if (!error.empty()) throw std::invalid_argument("reward stabilization: " + error);
}

void EpisodeStabilizer::Reset() {
  recent_.clear();
  sum_ = 0;
  best_ = 0;
  steps_ = 0;
  non_finite_ = 0;
}

float EpisodeStabilizer::Push(float raw_in) {
  double raw = raw_in;
  if (!std::isfinite(raw)) {
    // Never let a bad score poison the trailing sum of the whole episode.
    ++non_finite_;
    raw = recent_.empty() ? 0.0 : sum_ / static_cast<double>(recent_.size());
  }
  if (!options_.enabled) {
    ++steps_;
    return static_cast<float>(options_.a * raw);
  }
  recent_.push_back(raw);
  sum_ += raw;
  if (static_cast<int>(recent_.size()) > options_.window) {
    sum_ -= recent_.front();
    recent_.pop_front();
  }
  // Recompute the sum now and then so rounding drift cannot build up over
  // long episodes.
  if (steps_ % 1024 == 1023) {
    sum_ = 0;
    for (double v : recent_) sum_ += v;
  }
  const double mean = sum_ / static_cast<double>(recent_.size());
  const double level = options_.a * std::max(mean - options_.b, 0.0);
  const bool first = steps_ == 0;
  ++steps_;
  if (first || level > best_) {
    best_ = level;
    return static_cast<float>(level);
  }
  return 0.0f;
}

std::vector<float> StabilizeEpisode(const std::vector<float>& raw, const StabilizationOptions& options) {
  EpisodeStabilizer stabilizer(options);
  std::vector<float> out;
  out.reserve(raw.size());
  for (float r : raw) out.push_back(stabilizer.Push(r));
  return out;
}

}  // namespace lift::reward
