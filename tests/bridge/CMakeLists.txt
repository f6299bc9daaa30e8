# Multi-process tests of the environment bridge: BridgeEnvironments and the
# actor against tests/bridge/test_env.py (Debian's /usr/bin/python3 with
# python3-protobuf), including a bridge that dies, hangs and sends malformed
# frames.
lift_add_test(NAME lift_bridge_tests TORCH
  SOURCES bridge_test.cc
  DEPS lift::bridge lift::policy lift::actors_core lift::testing
  NEEDS lift_bridge_python
  TIMEOUT 180
  LABELS integration)
