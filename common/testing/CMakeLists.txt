# Test support for the multi-process suites (child processes, shell, files).
if(LIFT_BUILD_TESTS)
  lift_add_library(NAME lift_testing
    SOURCES src/process.cc src/run_checks.cc
    DEPS Threads::Threads GTest::gtest)
endif()
