// The factored discrete action space (MineDojo-like, reduced). One flat
// uint16 index per step travels in Trajectory.actions.
//
// Heads (sizes {5, 2, 3, 3, 3}, 270 flat actions):
//   move        0 noop, 1 forward, 2 back, 3 left (strafe), 4 right (strafe)
//   jump        0 no, 1 jump
//   yaw         0 none, 1 turn left, 2 turn right     (kYawStepDeg per step)
//   pitch       0 none, 1 look up, 2 look down        (kPitchStepDeg per step)
//   functional  0 noop, 1 attack, 2 use
// flat = (((move * 2 + jump) * 3 + yaw) * 3 + pitch) * 3 + functional,
// so flat 0 is the all-noop action. See docs/world.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lift/common/status.h"

namespace lift::world {

struct Action {
  uint8_t move = 0;
  uint8_t jump = 0;
  uint8_t yaw = 0;
  uint8_t pitch = 0;
  uint8_t functional = 0;
  bool operator==(const Action& o) const {
    return move == o.move && jump == o.jump && yaw == o.yaw && pitch == o.pitch && functional == o.functional;
  }
};

inline constexpr int kNumActionHeads = 5;
inline constexpr float kYawStepDeg = 15.0f;
inline constexpr float kPitchStepDeg = 15.0f;
inline constexpr float kMaxPitchDeg = 60.0f;  // pitch is clamped to +-60

// Named head values.
enum Move : uint8_t { kMoveNoop = 0, kMoveForward, kMoveBack, kMoveLeft, kMoveRight };
enum Yaw : uint8_t { kYawNone = 0, kYawLeft, kYawRight };
enum Pitch : uint8_t { kPitchNone = 0, kPitchUp, kPitchDown };
enum Functional : uint8_t { kFunctionalNoop = 0, kFunctionalAttack, kFunctionalUse };

const std::vector<int>& ActionHeadSizes();          // {5, 2, 3, 3, 3}
const std::vector<std::string>& ActionHeadNames();  // {"move","jump","yaw","pitch","functional"}
int NumActions();                                   // 270
inline constexpr uint16_t kNoopAction = 0;
// Throws std::out_of_range naming the head when a component is out of range.
uint16_t EncodeAction(const Action& action);
// InvalidArgument when flat >= NumActions().
Result<Action> DecodeAction(uint16_t flat);
// "move=forward jump=0 yaw=left pitch=none functional=attack"
std::string ActionToString(const Action& action);

}  // namespace lift::world
