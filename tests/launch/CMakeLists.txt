# Launch, supervision, status and stop (deploy/scripts/*.sh) with stand-in
# role binaries (same supervisor code path, fast) and with the real ones.
lift_add_test(NAME lift_launch_tests
  SOURCES launch_test.cc
  DEPS lift::testing
  NEEDS lift-actor lift-learner lift-proposer lift-reward lift-vlm lift-monitor
  TIMEOUT 300
  LABELS launch)
