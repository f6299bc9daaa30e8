# Launch, supervision, status and stop (deploy/scripts/*.sh) with stand-in
# role binaries (same supervisor code path, fast) and with the real ones.
lift_add_test(NAME lift_launch_tests
  SOURCES launch_test.cc
  DEPS lift::testing
  TIMEOUT 300
  LABELS launch)
