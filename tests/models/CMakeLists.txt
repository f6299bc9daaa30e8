# The shipped models' fingerprints against the default config (a shell
# test over the prebuilt lift-vlm and lift-prior).
if(LIFT_BUILD_TESTS)
  add_test(NAME lift_shipped_models_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/shipped_models_test.sh)
  set_tests_properties(lift_shipped_models_test PROPERTIES
    TIMEOUT 60
    LABELS models
    ENVIRONMENT "LIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR};LIFT_BIN_DIR=${CMAKE_BINARY_DIR}/bin")
endif()
