#include "lift/common/progress.h"

#include <cmath>
#include <cstdio>

#include "lift/common/logging.h"

namespace lift {

std::string FormatDuration(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) return "?";
  const auto total = static_cast<long long>(std::llround(seconds));
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), "%lld:%02lld:%02lld", total / 3600, (total / 60) % 60, total % 60);
  return buffer;
}

Progress::Progress(std::string label, int64_t total, std::string unit, std::chrono::milliseconds min_interval)
    : label_(std::move(label)),
      total_(total),
      unit_(std::move(unit)),
      min_interval_(min_interval),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

void Progress::Update(int64_t done, const std::string& extra) {
  done_ = done;
  const auto now = std::chrono::steady_clock::now();
  const bool last = total_ > 0 && done_ >= total_;
  if (!last && now - last_print_ < min_interval_) return;
  last_print_ = now;
  Log()->info("{}", Line(extra));
}

double Progress::Rate() const {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (elapsed <= 0) return 0;
  return static_cast<double>(done_) / elapsed;
}

double Progress::EtaSeconds() const {
  if (total_ <= 0) return -1;
  if (done_ >= total_) return 0;
  const double rate = Rate();
  if (rate <= 0) return -1;
  return static_cast<double>(total_ - done_) / rate;
}

std::string Progress::Line(const std::string& extra) const {
  char buffer[160];
  std::string line = label_ + ": step " + std::to_string(done_);
  if (total_ > 0) {
    std::snprintf(buffer, sizeof(buffer), "/%lld (%.1f%%)", static_cast<long long>(total_),
                  100.0 * static_cast<double>(done_) / static_cast<double>(total_));
    line += buffer;
  }
  const double rate = Rate();
  // Slow work reads better as s/unit than as 0.0 units/s.
  if (rate > 0 && rate < 0.1) {
    std::snprintf(buffer, sizeof(buffer), " %.1f s/%s", 1.0 / rate, unit_.c_str());
  } else {
    std::snprintf(buffer, sizeof(buffer), " %.1f %s/s", rate, unit_.c_str());
  }
  line += buffer;
  if (total_ > 0) line += " ETA " + FormatDuration(EtaSeconds());
  if (!extra.empty()) line += " " + extra;
  return line;
}

}  // namespace lift
