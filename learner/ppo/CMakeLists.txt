# lift_ppo: episodes, GAE per episode, the PPO trainer (lift-bench-ppo in tools/).
lift_add_library(NAME lift_ppo TORCH
  SOURCES src/episode.cc src/ppo.cc
  DEPS lift::policy)

lift_add_test(NAME lift_ppo_tests TORCH
  SOURCES src/gae_test.cc src/ppo_test.cc
  DEPS lift::ppo
  TIMEOUT 180)
