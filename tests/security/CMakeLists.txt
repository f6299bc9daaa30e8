# DDS Security end to end (security_test.sh, a shell test): a secure tiny
# run launched with `launch.sh --security`, attacked by participants without
# a valid identity and with the actor's identity; the run must not notice.
# Runs the prebuilt binaries (ctest runs it after the full build); needs
# openssl (skips, code 77, without it). Serial: it trains a tiny run.
lift_add_shell_test(NAME lift_security_test SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh
  TIMEOUT 900 LABELS security SERIAL SKIP_RETURN_CODE 77)
