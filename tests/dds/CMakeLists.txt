# Multi-process DDS tests: real lift-dds-probe processes exchange samples.
lift_add_test(NAME lift_dds_multiprocess_tests
  SOURCES dds_multiprocess_test.cc
  DEPS lift::dds_probe_samples lift::testing
  NEEDS lift-dds-probe lift-bench-dds
  TIMEOUT 120
  LABELS dds integration)
