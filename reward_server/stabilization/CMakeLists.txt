# lift_reward_stabilization: the paper's Eq. 2 (plain C++, no torch).
lift_add_library(NAME lift_reward_stabilization
  SOURCES src/stabilization.cc)

lift_add_test(NAME lift_reward_stabilization_tests
  SOURCES src/stabilization_test.cc
  DEPS lift::reward_stabilization
  TIMEOUT 30)
