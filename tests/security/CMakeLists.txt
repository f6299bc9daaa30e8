# DDS Security end to end (security_test.sh, a shell test): a secure tiny
# run launched with `launch.sh --security`, attacked by participants without
# a valid identity and with the actor's identity; the run must not notice.
# Runs the prebuilt binaries (ctest runs it after the full build); needs
# openssl (skips, code 77, without it). Serial: it trains a tiny run.
if(LIFT_BUILD_TESTS)
  add_test(NAME lift_security_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh)
  set_tests_properties(lift_security_test PROPERTIES
    TIMEOUT 900
    LABELS security
    RUN_SERIAL TRUE
    SKIP_RETURN_CODE 77
    ENVIRONMENT "LIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR};LIFT_BIN_DIR=${CMAKE_BINARY_DIR}/bin;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1")
endif()
