# lift_reward_core: the reward server's behaviour behind ports, no DDS
# (reward_core.h, unit-tested on in-memory ports). lift_reward: its DDS
# adapter (server.h) and synthetic segments for tests and the load generator
# lift-reward-load in tools/.
lift_add_library(NAME lift_reward_core TORCH
  SOURCES src/reward_core.cc
  DEPS lift::vlm lift::wire lift::common)

lift_add_library(NAME lift_reward TORCH
  SOURCES src/server.cc src/synthetic.cc
  DEPS lift::reward_core lift::vlm lift::dds lift::common)

lift_add_test(NAME lift_reward_core_tests TORCH
  SOURCES src/reward_core_test.cc
  DEPS lift::reward_core
  TIMEOUT 120)
