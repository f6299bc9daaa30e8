# The five-process end-to-end test (proposer, reward server, learner, 2
# actors) on loopback with deploy/configs/tiny.textproto. Needs every
# binary built (ctest runs it after the full build).
lift_add_test(NAME lift_e2e_tests
  SOURCES training_e2e_test.cc
  DEPS lift::testing lift::segment_ledger
  NEEDS lift-proposer lift-reward lift-learner lift-actor lift-vlm lift-eval lift-apt lift-dds-probe
  TIMEOUT 300
  LABELS e2e
  SERIAL)
