# The shipped models' fingerprints against the default config (a shell
# test over the prebuilt lift-vlm and lift-prior).
lift_add_shell_test(NAME lift_shipped_models_test SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/shipped_models_test.sh
  TIMEOUT 60 LABELS models)
