// Seconds <-> std::chrono, the one conversion every deadline and timeout in
// lift goes through (configs give seconds as doubles; DDS, the ports and the
// condition variables take durations).
#pragma once

#include <algorithm>
#include <chrono>

namespace lift {

// A configured number of seconds as a duration; negative counts as 0.
inline std::chrono::nanoseconds FromSeconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(std::max(0.0, s)));
}

// A steady-clock duration in seconds.
inline double Seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace lift
