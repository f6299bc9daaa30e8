# lift_reward_stabilization: the paper's Eq. 2 (plain C++, no torch; the
# learner links it) and its options from reward.stabilization.
lift_add_library(NAME lift_reward_stabilization
  SOURCES src/stabilization.cc src/stabilization_config.cc
  DEPS lift::common lift::proto)

lift_add_test(NAME lift_reward_stabilization_tests
  SOURCES src/stabilization_test.cc
  DEPS lift::reward_stabilization
  TIMEOUT 30)
