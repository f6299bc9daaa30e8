// Process-wide settings a role applies to itself at start.
#pragma once

#include "lift/common/status.h"

namespace lift {

// Lowers this process's CPU priority to `niceness` (0-19; 0 leaves it),
// so that on a machine it shares with the learner the PPO update keeps
// its core (actor.niceness, reward.server.niceness). Call it before any
// thread is started: on Linux a thread's niceness is its own, inherited by
// the threads it starts. Unavailable on failure (the errno text).
Status SetNiceness(int niceness);

// Says in the log (once logging is up) what SetNiceness did: a warning
// naming `field` (the config key) when it failed, the niceness when set.
void LogNiceness(const Status& applied, const char* field, int niceness);

}  // namespace lift
