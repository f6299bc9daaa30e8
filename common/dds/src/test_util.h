// Helpers shared by the lift_dds unit tests.
#pragma once

#include <unistd.h>

#include <atomic>
#include <string>

#include "lift/dds/participant.h"

namespace lift::dds::testing {

// A run id no other test (in this or another process) uses.
inline std::string UniqueRun(const std::string& tag) {
  static std::atomic<int> counter{0};
  return "t" + std::to_string(getpid()) + "_" + tag + std::to_string(counter++);
}

// One participant per test binary (domain 0, embedded localhost config).
inline ParticipantPtr TestParticipant() {
  static ParticipantPtr pp = MakeParticipant({0, ""});
  return pp;
}

}  // namespace lift::dds::testing
