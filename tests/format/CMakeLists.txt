# Every tracked .cc/.h follows .clang-format (a shell test, no build needed).
if(LIFT_BUILD_TESTS)
  add_test(NAME lift_format_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/format_check.sh)
  set_tests_properties(lift_format_check PROPERTIES
    TIMEOUT 120
    LABELS format
    ENVIRONMENT "LIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
