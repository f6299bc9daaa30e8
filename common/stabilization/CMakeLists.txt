# lift_reward_stabilization: the paper's Eq. 2 (plain C++, no torch; the
# learner applies it to the reward server's raw scores), its options from
# reward.stabilization, and the calibration of W, b and a against the
# simulator's success (calibration.h, used by lift-eval calibrate).
lift_add_library(NAME lift_reward_stabilization
  SOURCES src/stabilization.cc src/stabilization_config.cc src/calibration.cc
  DEPS lift::common lift::proto)

lift_add_test(NAME lift_reward_stabilization_tests
  SOURCES src/stabilization_test.cc src/calibration_test.cc
  DEPS lift::reward_stabilization
  TIMEOUT 30)
