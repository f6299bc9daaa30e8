#include "lift/common/stop.h"

#include <algorithm>
#include <csignal>
#include <thread>

namespace lift {

bool StopToken::SleepFor(std::chrono::milliseconds timeout) const {
  constexpr auto kSlice = std::chrono::milliseconds(20);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!requested()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(kSlice, deadline - now));
  }
  return true;
}

StopToken& ProcessStop() {
  static StopToken token;
  return token;
}

namespace {
void RequestProcessStop(int) { ProcessStop().Request(); }
}  // namespace

void InstallStopSignals() {
  (void)ProcessStop();  // constructed before any handler can run
  struct sigaction action {};
  action.sa_handler = RequestProcessStop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

}  // namespace lift
