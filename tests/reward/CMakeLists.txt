# Multi-process tests of the reward server: real lift-reward processes.
lift_add_test(NAME lift_reward_multiprocess_tests TORCH
  SOURCES reward_server_test.cc
  DEPS lift::reward lift::vlm lift::dds_probe_samples lift::testing
  NEEDS lift-reward
  TIMEOUT 180
  LABELS reward integration)
