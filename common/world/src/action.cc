#include "lift/world/action.h"

#include <stdexcept>

namespace lift::world {

const std::vector<int>& ActionHeadSizes() {
  static const std::vector<int> sizes = {5, 2, 3, 3, 3};
  return sizes;
}

const std::vector<std::string>& ActionHeadNames() {
  static const std::vector<std::string> names = {"move", "jump", "yaw", "pitch", "functional"};
  return names;
}

int NumActions() { return 5 * 2 * 3 * 3 * 3; }

uint16_t EncodeAction(const Action& a) {
  const uint8_t v[kNumActionHeads] = {a.move, a.jump, a.yaw, a.pitch, a.functional};
  const auto& sizes = ActionHeadSizes();
  int flat = 0;
  for (int i = 0; i < kNumActionHeads; ++i) {
    if (v[i] >= sizes[i]) {
      throw std::out_of_range("action head '" + ActionHeadNames()[i] + "' = " + std::to_string(v[i]) +
                              " out of range [0, " + std::to_string(sizes[i]) + ")");
    }
    flat = flat * sizes[i] + v[i];
  }
  return static_cast<uint16_t>(flat);
}

Result<Action> DecodeAction(uint16_t flat) {
  if (flat >= NumActions()) {
    return Status::InvalidArgument("action " + std::to_string(flat) + " out of range [0, " +
                                   std::to_string(NumActions()) + ")");
  }
  int f = flat;
  Action a;
  a.functional = static_cast<uint8_t>(f % 3);
  f /= 3;
  a.pitch = static_cast<uint8_t>(f % 3);
  f /= 3;
  a.yaw = static_cast<uint8_t>(f % 3);
  f /= 3;
  a.jump = static_cast<uint8_t>(f % 2);
  f /= 2;
  a.move = static_cast<uint8_t>(f);
  return a;
}

std::string ActionToString(const Action& a) {
  static const char* kMove[] = {"noop", "forward", "back", "left", "right"};
  static const char* kYaw[] = {"none", "left", "right"};
  static const char* kPitch[] = {"none", "up", "down"};
  static const char* kFunc[] = {"noop", "attack", "use"};
  auto pick = [](const char* const* names, int n, int v) -> std::string {
    return v < n ? names[v] : std::to_string(v) + "?";
  };
  return "move=" + pick(kMove, 5, a.move) + " jump=" + std::to_string(a.jump) + " yaw=" + pick(kYaw, 3, a.yaw) +
         " pitch=" + pick(kPitch, 3, a.pitch) + " functional=" + pick(kFunc, 3, a.functional);
}

}  // namespace lift::world
