# Three network namespaces joined by veth pairs: discovery over unicast
# peers only (needs root; skips otherwise). Serial: it creates interfaces.
lift_add_test(NAME lift_netns_tests
  SOURCES netns_test.cc
  DEPS lift::testing
  NEEDS lift-actor lift-learner lift-proposer lift-reward lift-vlm lift-monitor
  TIMEOUT 900
  LABELS netns
  SERIAL)
