# lift_monitor: generic DDS observer (type discovery); lift-monitor is in tools/.
lift_add_library(NAME lift_monitor
  SOURCES src/dynamic_type.cc src/monitor.cc
  DEPS lift::dds lift::common CycloneDDS::ddsc)

# Test publisher in its own process (type info only travels over SEDP).
lift_add_binary(NAME lift_monitor_testpub SOURCES src/testpub_main.cc
  DEPS lift::dds lift::common CLI11::CLI11)

lift_add_test(NAME lift_monitor_tests
  SOURCES src/monitor_test.cc
  DEPS lift::monitor lift::dds lift::testing
  NEEDS lift_monitor_testpub
  TIMEOUT 120)
