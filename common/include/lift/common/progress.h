// Progress lines for long work: "train vlm: step 120/1000 (12.0%) 35.2 it/s
// ETA 0:00:25 loss=1.23". Prints at most every `min_interval` (log line via
// the process logger), and always on the last step.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace lift {

class Progress {
 public:
  Progress(std::string label, int64_t total, std::string unit = "it",
           std::chrono::milliseconds min_interval = std::chrono::milliseconds(2000));
  // Advances to `done` units; `extra` is appended ("loss=1.23").
  void Update(int64_t done, const std::string& extra = "");
  double Rate() const;        // units per second since start
  double EtaSeconds() const;  // remaining / rate; -1 when unknown
  std::string Line(const std::string& extra = "") const;

 private:
  std::string label_;
  int64_t total_;
  std::string unit_;
  std::chrono::milliseconds min_interval_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
  int64_t done_ = 0;
};

// "1:02:03" / "0:00:25"; "?" for negative.
std::string FormatDuration(double seconds);

}  // namespace lift
